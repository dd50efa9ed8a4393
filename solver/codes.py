"""Integer codes the kernels branch on, each with its one map from the config's names, and
each contact law's closed forms.

Plain Python (no Numba): the config, the failure messages and the kernels share these.
"""

from typing import NamedTuple

from .closed_forms import HYSTERETIC, SPRING_DASHPOT, Hysteretic


class Choice(NamedTuple):
    """One choice of a config field the kernels branch on: its code, and what it is."""

    code: int
    description: str


class Law(NamedTuple):
    """A contact law: its code, what it is, and its closed forms (solver.closed_forms)."""

    code: int
    description: str
    forms: Hysteretic


#: contact laws (numerics.contact_law), each one entry; its force, stored energy and end of
#: contact are solver.contact's
CONTACT_LAWS = {
    "walton_braun": Law(0, "the documented Walton-Braun hysteretic spring", HYSTERETIC),
    "snoflo1988": Law(1, "the rule the thesis's program ran", HYSTERETIC),
    "linear_dashpot": Law(
        2,
        "a linear spring K1 with viscous normal damping set from the restitution, as in "
        "da Cruz et al. 2005 and LAMMPS's gran/hooke",
        SPRING_DASHPOT,
    ),
}
LAW_WALTON_BRAUN = CONTACT_LAWS["walton_braun"].code
LAW_SNOFLO1988 = CONTACT_LAWS["snoflo1988"].code
LAW_LINEAR_DASHPOT = CONTACT_LAWS["linear_dashpot"].code


def law_of(code: int) -> Law:
    """The contact law of code `code`."""
    return next(law for law in CONTACT_LAWS.values() if law.code == code)


#: integrators (numerics.integrator)
INTEGRATORS = {
    "verlet": Choice(0, "velocity Verlet"),
    "snoflo1988": Choice(1, "the thesis's x += v dt + a dt^2/2, v += a dt"),
}
INT_VERLET = INTEGRATORS["verlet"].code
INT_SNOFLO1988 = INTEGRATORS["snoflo1988"].code

#: kernel exit status
OK = 0
FAIL_OVERLAP = 1  # overlap beyond the soft-disk limit
FAIL_NONFINITE = 2  # NaN or inf in the state
FAIL_LEFT_CELL = 3  # a disk crossed a wall row
FAIL_FLEW_OFF = 4  # top block above the ceiling
FAIL_JUMP_OVERLAP = 5  # a free-flight jump landed in overlap
FAIL_LIST_OVERFLOW = 6  # neighbour list capacity exceeded
FAIL_COLLISION_RATE = 7  # event-driven: collisions too frequent for hard disks
FAIL_FORCED_ELASTIC = 8  # event-driven: the collapse guard made too many collisions elastic

#: the short cause of each failure status, as runs and the API report it
CAUSES = {
    FAIL_OVERLAP: "overlap",
    FAIL_NONFINITE: "nonfinite",
    FAIL_LEFT_CELL: "left_cell",
    FAIL_FLEW_OFF: "flew_off",
    FAIL_JUMP_OVERLAP: "jump_overlap",
    FAIL_LIST_OVERFLOW: "list_overflow",
    FAIL_COLLISION_RATE: "collision_rate",
    FAIL_FORCED_ELASTIC: "forced_elastic",
}
#: the failures of the event-driven method's collapse guard: the scene needs soft disks
COLLAPSE = (FAIL_COLLISION_RATE, FAIL_FORCED_ELASTIC)
#: the failures whose records.INFO index is a disk's slot (-1: the top block)
DISK_FAILURES = (FAIL_NONFINITE, FAIL_LEFT_CELL)
