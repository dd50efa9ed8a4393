"""What the kernels are given besides the state: the run's parameters, one typed record
built once per run from its RunConfig, and the scratch arrays of the compiled loop,
allocated once per run from Python.

The kernels are compiled without Numba's reference-counting runtime (see jit.py), so they
cannot allocate: every temporary lives in the workspace. Nothing in it is state: a
checkpoint skips it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import records as rec
from .codes import CONTACT_LAWS, INTEGRATORS, law_of
from .config import RunConfig
from .state import PAIR_DTYPE


class Params(NamedTuple):
    """Scalar parameters of a run, SI units; the kernels read them by name."""

    d: float  #: disk diameter [m]
    mass: float  #: disk mass [kg]
    k1: float  #: loading stiffness K1 [N/m]
    k2: float  #: unloading stiffness K2 [N/m]; the linear dashpot's K1 / e^2 carries only e
    plastic: float  #: 1 - K1/K2 [-]
    period: float  #: cell period L = W d [m]
    n_wall: int  #: wall disks per row W [-]
    u: float  #: imposed horizontal speed of the top block [m/s]
    m_top: float  #: top block mass [kg]
    g: float  #: gravity on the top block [m/s^2]
    g_disks: float  #: gravity on the free disks [m/s^2] (0 in the thesis)
    dt: float  #: time step [s]
    law: int  #: contact law, codes.LAW_*
    integrator: int  #: integrator, codes.INT_*
    free_flight: bool  #: jump across contact-free stretches
    overlap_max: float  #: largest overlap treated as valid [m]
    y_ceiling: float  #: top-block height above which the block has flown off [m]
    profile_dt: float  #: simulated time between profile samples [s]
    bin_h: float  #: profile bin height [m]
    skin: float  #: neighbour-list skin [m]; also bounds free-flight jumps
    verlet_list: bool  #: a cell-built Verlet list (else the static all-pairs list)
    x_floor: float  #: x offset of the floor row [m] (0 in the thesis scene)
    parts: int  #: disk index ranges evaluated separately (see solver.forces)
    reach: float  #: largest contact distance, the largest diameter (1 + w) d [m]
    mu_p: float  #: particle friction coefficient [-] (0: smooth disks)
    k_t: float  #: tangential stiffness [N/m] (pairs of diameter-d disks)
    sort_every: int  #: list rebuilds between renumberings in space (solver.ordering); 0: never


#: list rebuilds between two renumberings in space of a scene that sorts (solver.ordering)
SORT_EVERY_REBUILDS = 16


def make_params(config: RunConfig) -> Params:
    """The parameter record of `config`."""
    p = config.particles
    d = p.diameter
    return Params(
        d=d,
        mass=p.mass,
        k1=p.k_load,
        k2=p.k2,
        plastic=1.0 - p.k_load / p.k2,
        period=config.scene.width * d,
        n_wall=config.scene.width,
        u=config.shear_speed,
        m_top=config.top_mass,
        g=config.drive.gravity,
        g_disks=config.drive.gravity if config.drive.gravity_on_disks else 0.0,
        dt=config.step,
        law=CONTACT_LAWS[config.numerics.contact_law].code,
        integrator=INTEGRATORS[config.numerics.integrator].code,
        free_flight=config.numerics.free_flight,
        overlap_max=config.numerics.overlap_limit * d,
        y_ceiling=config.ceiling_d * d,
        profile_dt=config.run.profile_every,
        bin_h=config.run.profile_bin * d,
        skin=config.numerics.skin * d,
        verlet_list=config.search == "cell_list",
        x_floor=0.0,
        parts=config.partitions,
        reach=config.spacing_d * d,
        mu_p=p.friction,
        k_t=p.kt,
        sort_every=SORT_EVERY_REBUILDS if config.sorts_in_space else 0,
    )


#: largest number of partners one disk can have within d + skin (2-D, skin <= 0.45 d)
MAX_CANDIDATES = 64


class Workspace(NamedTuple):
    """Temporaries; shapes: N free disks, W wall disks per row, P list capacity, C cells,
    R parts (prm.parts)."""

    frc: np.ndarray  #: (N, 2) contact forces [N]
    counts: np.ndarray  #: (R, N + 2W) records.COUNTS of each body, per part
    spills: np.ndarray  #: (P,) records.SPILL, entries adding to a higher part (R > 1)
    spans: np.ndarray  #: (R,) records.SPAN, each part's spills
    parts: np.ndarray  #: (R,) records.EVAL, each part's force evaluation
    part_sums: np.ndarray  #: (R,) records.PART, each part's disk loop of a move
    ev: np.ndarray  #: (1,) records.EVAL, the last force evaluation
    loop: np.ndarray  #: (1,) records.LOOP, the time loop's flags
    pending: np.ndarray  #: (1,) records.PENDING, a Verlet step stopped by a list overflow
    list_i: np.ndarray  #: (P,) int32 new list under construction
    list_j: np.ndarray  #: (P,) int32
    list_src: np.ndarray  #: (P,) int32 each new entry's old entry, -1 for a new pair
    cell_start: np.ndarray  #: (C + 1,) int64 first slot of each cell
    cell_fill: np.ndarray  #: (C,) int64 fill pointer of each cell
    cell_of: np.ndarray  #: (N,) int64 cell of each disk
    contacts: np.ndarray  #: (N,) int32 each disk's contacts at a rheology sample, or (0,)
    cell_disks: np.ndarray  #: (N,) int64 disks sorted by cell
    candidates: np.ndarray  #: (MAX_CANDIDATES,) int64 partners of one disk
    held: np.ndarray  #: (2,) records.HIST, histories in flight while the list is renumbered
    trq: np.ndarray  #: (N,) torques [N m] (friction only, else (0,))
    spill_trq: np.ndarray  #: (P,) torques spilled onto higher parts [N m] (friction, R > 1)
    #: None with one part; with several, a (0,) array, so that only such scenes compile the
    #: threaded kernels (solver.jit.threads_only)
    threads: np.ndarray | None
    #: the linear dashpot's damping ratio [-]; None for the laws without a dashpot, so that
    #: only the dashpot's scenes compile its force (solver.jit.switch)
    zeta: float | None
    #: the friction coefficient mu_p [-] of a frictional scene; None for smooth disks, so that
    #: only frictional scenes compile friction (solver.grains.grains_of)
    mu_p: float | None


def damping_of(prm: Params) -> float | None:
    """The damping ratio of `prm`'s contact law where it has a dashpot [-], else None."""
    forms = law_of(prm.law).forms
    return forms.damping(prm.k1, prm.k2) if forms.dashpot else None


def max_cells(prm: Params) -> int:
    """Cells of the largest grid a list build can need (the cell up to its ceiling)."""
    reach = prm.reach + prm.skin
    nx = max(1, int(prm.period / reach))
    ny = int((prm.y_ceiling + reach) / reach) + 2
    return nx * ny


def make_workspace(n_free: int, prm: Params, capacity: int, rheology: bool = False) -> Workspace:
    """Scratch arrays for a run of n_free disks and a pair list of `capacity` (and the
    `rheology`'s contact counts)."""
    cells = max_cells(prm)
    bodies = n_free + 2 * prm.n_wall
    spill = capacity if prm.parts > 1 else 0
    rough = prm.mu_p > 0.0
    loop = rec.record(rec.LOOP)
    loop["jump_limit"] = np.inf  # no jump yet
    part_sums = np.zeros(prm.parts, dtype=rec.PART)
    part_sums["bad"] = -1  # no move yet, so no bad disk noted
    return Workspace(
        frc=np.zeros((n_free, 2)),
        counts=np.zeros((prm.parts, bodies), dtype=rec.COUNTS),
        spills=np.zeros(spill, dtype=rec.SPILL),
        spans=np.zeros(prm.parts, dtype=rec.SPAN),
        parts=np.zeros(prm.parts, dtype=rec.EVAL),
        part_sums=part_sums,
        ev=rec.record(rec.EVAL),
        loop=loop,
        pending=rec.record(rec.PENDING),
        list_i=np.zeros(capacity, dtype=PAIR_DTYPE),
        list_j=np.zeros(capacity, dtype=PAIR_DTYPE),
        list_src=np.zeros(capacity, dtype=PAIR_DTYPE),
        cell_start=np.zeros(cells + 1, dtype=np.int64),
        cell_fill=np.zeros(cells, dtype=np.int64),
        cell_of=np.zeros(n_free, dtype=np.int64),
        contacts=np.zeros(n_free if rheology else 0, dtype=np.int32),
        cell_disks=np.zeros(n_free, dtype=np.int64),
        candidates=np.zeros(MAX_CANDIDATES, dtype=np.int64),
        held=np.zeros(2, dtype=rec.HIST),
        trq=np.zeros(n_free if rough else 0),
        spill_trq=np.zeros(spill if rough else 0),
        threads=np.zeros(0) if prm.parts > 1 else None,
        zeta=damping_of(prm),
        mu_p=prm.mu_p if rough else None,
    )
