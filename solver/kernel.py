"""The compiled time loop: events up to a boundary, with no Python per step.

The loop stops early, with a status code and its records.INFO record, when the run leaves
the model's validity.
"""

import math

from .codes import FAIL_LIST_OVERFLOW, INT_SNOFLO1988, INT_VERLET, OK
from .jit import inlined, kernel
from .neighbours import list_is_stale, rebuild_list
from .steps import snoflo1988_step, start_of_step_forces, verlet_step


@inlined
def _start_call(st, prm, ws):
    """The loop's flags at the start of a kernel call: whether the list is stale, no jump
    limit (unless a Verlet step is pending: it checks the limit its jump left)."""
    loop = ws.loop[0]
    loop.stale = prm.verlet_list and list_is_stale(st, prm)
    if not ws.pending[0].pending:
        loop.jump_limit = math.inf


@kernel
def advance_verlet(st, prm, ws, info, t_end, max_events):
    """`advance` with velocity Verlet."""
    _start_call(st, prm, ws)
    record = info[0]
    clock = st.clock[0]
    events = 0
    while clock.t < t_end and events < max_events:
        events += 1
        status = verlet_step(st, prm, ws, record, t_end)
        if status != OK:
            return status
    return OK


@kernel
def advance_snoflo1988(st, prm, ws, info, t_end, max_events):
    """`advance` with the 1988 scheme."""
    _start_call(st, prm, ws)
    record = info[0]
    clock = st.clock[0]
    events = 0
    while clock.t < t_end and events < max_events:
        events += 1
        status = snoflo1988_step(st, prm, ws, record, t_end)
        if status != OK:
            return status
    return OK


#: the compiled time loop of each integrator (codes.INT_*)
LOOPS = {INT_VERLET: advance_verlet, INT_SNOFLO1988: advance_snoflo1988}


def advance(st, prm, ws, info, t_end, max_events):
    """Run state `st` from its clock to t_end [s], or for max_events steps and jumps; returns
    a status code. Every array of `st` is updated in place; on a failure the loop stops where
    it failed and `info[0]` says where. The Verlet list is checked after every move, before
    forces are evaluated at the new positions, and rebuilt when some body has moved more
    than skin / 2.

    One compiled loop per integrator: a run compiles only its own, and a branch between the
    two inside one loop made the 1988 step 12 % slower on the thesis scene (measured).
    """
    return LOOPS[prm.integrator](st, prm, ws, info, t_end, max_events)


@kernel
def prime(st, prm, ws):
    """Prepare a fresh state: build the Verlet list, and for Verlet the forces at t = 0.

    Returns a status code (list overflow is the only failure).
    """
    if prm.verlet_list and rebuild_list(st, prm, ws) < 0:
        return FAIL_LIST_OVERFLOW
    if prm.integrator == INT_VERLET:
        start_of_step_forces(st, prm, ws, 0.0, 0.0)
        st.counters[0].overlaps = ws.ev[0].overlaps
    return OK
