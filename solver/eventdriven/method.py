"""The event-driven method from Python: its parameters, its calendar, one call of its loop.

The calendar's arrays are scratch, like the soft method's workspace: the loop rebuilds
them from the state at the start of every call (solver.eventdriven.loop).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..config import RunConfig
from ..method_choice import EVENT_WINDOW, TC_FRACTION, uses_cells
from ..params import Params, Workspace
from ..state import SolverState
from .cell_loop import advance_cell_events
from .loop import advance_events

#: most pairs whose calendar is scanned rather than kept in a heap
SCAN_MAX_PAIRS = 256


class EventParams(NamedTuple):
    """The event-driven method's scalars, SI units."""

    e: float  #: restitution along the normal [-]
    t_c: float  #: the soft model's binary contact time [s]
    t_repeat: float  #: the TC model's time: a repeat within it is elastic [s]
    v_elastic: float  #: normal speed below which a collision is elastic [m/s]
    max_elastic: float  #: largest forced-elastic share of a window [-]
    max_rate: float  #: largest collisions per free disk per t_c in a window [-]
    window: int  #: collisions per window [-]


class Calendar(NamedTuple):
    """Predicted contact time of every listed pair, in a heap (solver.eventdriven.calendar),
    and the pairs of each body. Shapes: P listed pairs, N free disks, K the most pairs of
    one body."""

    time: np.ndarray  #: (P,) predicted contact time [s] (inf: none within the horizon)
    heap: np.ndarray  #: (P,) int64 pair at each heap slot
    slot: np.ndarray  #: (P,) int64 heap slot of each pair
    body_pairs: np.ndarray  #: (N, N - 1) int64 pairs of disk b with the other free disks
    body_count: np.ndarray  #: (N,) int64 pairs of each row
    wall_pairs: np.ndarray  #: (N,) int64 pair of disk i and floor disk 0; its W - 1 other
    #: floor pairs follow, then its W pairs with the block's row
    scan: bool  #: find the first event by a scan of `time` (no heap kept)


class CellGrid(NamedTuple):
    """The cells of a large scene (solver.eventdriven.cells): `ncx` x `ncy` cells of
    `cw` x `ch` [m], each a linked list of its disks. Shapes: N free disks, C cells."""

    head: np.ndarray  #: (C,) int64 first disk of each cell, -1 if none
    after: np.ndarray  #: (N,) int64 next disk of the same cell, -1 at the end
    before: np.ndarray  #: (N,) int64 previous disk of the same cell, -1 at the head
    cell_x: np.ndarray  #: (N,) int64 column of each disk's cell
    cell_y: np.ndarray  #: (N,) int64 row of each disk's cell
    ncx: int  #: columns [-]
    ncy: int  #: rows [-]
    cw: float  #: column width [m], at least d
    ch: float  #: row height [m], at least d


class DiskCalendar(NamedTuple):
    """One next event per free disk, in a heap (solver.eventdriven.cell_loop), and the
    disks' own clocks. Shape: N free disks."""

    time: np.ndarray  #: (N,) time of each disk's next event [s] (inf: none in the call)
    heap: np.ndarray  #: (N,) int64 disk at each heap slot
    slot: np.ndarray  #: (N,) int64 heap slot of each disk
    kind: np.ndarray  #: (N,) int64 kind of the event (cell_loop.CROSSING, WITH_DISK, ...)
    partner: np.ndarray  #: (N,) int64 partner disk, wall disk or crossing direction
    stamp: np.ndarray  #: (N,) int64 the partner's collisions when it was predicted
    hits: np.ndarray  #: (N,) int64 collisions of each disk in this call
    t_disk: np.ndarray  #: (N,) time at which the state holds each disk [s]
    block_t: np.ndarray  #: (1,) time at which the state holds the block [s]
    block_hits: np.ndarray  #: (1,) int64 collisions of the block in this call


def cell_grid(config: RunConfig, params: Params) -> CellGrid:
    """The cells of `config`'s scene: the narrowest at least a diameter on each side, over
    the period in x and from the floor row's centres to the ceiling in y."""
    n = config.n_free
    ncx = int(params.period / params.d)
    ncy = max(int(params.y_ceiling / params.d), 1)
    return CellGrid(
        head=np.full(ncx * ncy, -1, dtype=np.int64),
        after=np.full(n, -1, dtype=np.int64),
        before=np.full(n, -1, dtype=np.int64),
        cell_x=np.zeros(n, dtype=np.int64),
        cell_y=np.zeros(n, dtype=np.int64),
        ncx=ncx,
        ncy=ncy,
        cw=params.period / ncx,
        ch=params.y_ceiling / ncy,
    )


def disk_calendar(n: int) -> DiskCalendar:
    """An empty calendar for n free disks (filled at the start of every call)."""
    return DiskCalendar(
        time=np.full(n, np.inf),
        heap=np.arange(n, dtype=np.int64),
        slot=np.arange(n, dtype=np.int64),
        kind=np.full(n, -1, dtype=np.int64),
        partner=np.zeros(n, dtype=np.int64),
        stamp=np.zeros(n, dtype=np.int64),
        hits=np.zeros(n, dtype=np.int64),
        t_disk=np.zeros(n),
        block_t=np.zeros(1),
        block_hits=np.zeros(1, dtype=np.int64),
    )


def event_params(config: RunConfig) -> EventParams:
    """The parameters of `config`'s event-driven method.

    The TC model's time is TC_FRACTION of the soft model's contact time t_c. The elastic
    cut-off is the speed the block gains falling for one contact time, g t_c: a collision
    slower than that is a resting contact, which hard disks cannot hold.
    """
    elastic, rate = config.collapse_limits
    t_c = config.contact_time
    return EventParams(
        e=config.restitution,
        t_c=t_c,
        t_repeat=TC_FRACTION * t_c,
        v_elastic=config.drive.gravity * t_c,
        max_elastic=elastic,
        max_rate=rate,
        window=EVENT_WINDOW,
    )


def make_calendar(state: SolverState, n_wall: int, scan: bool | None = None) -> Calendar:
    """The calendar of a state's listed pairs (an all-pairs list): scanned up to
    SCAN_MAX_PAIRS pairs, a heap beyond, unless `scan` says which."""
    n = len(state.pos)
    n_pairs = state.n_pairs
    pi = state.pair_i[:n_pairs]
    pj = state.pair_j[:n_pairs]
    rows = [np.flatnonzero(((pi == b) & (pj < n)) | (pj == b)) for b in range(n)]
    body_pairs = np.full((n, max(n - 1, 1)), -1, dtype=np.int64)
    for b, r in enumerate(rows):
        body_pairs[b, : len(r)] = r
    wall_pairs = np.array([np.flatnonzero((pi == i) & (pj == n))[0] for i in range(n)])
    expected = wall_pairs[:, None] + np.arange(2 * n_wall)
    if not np.array_equal(pj[expected], np.broadcast_to(n + np.arange(2 * n_wall), expected.shape)):
        raise ValueError("the event-driven method needs the all-pairs list of solver.state")
    return Calendar(
        time=np.full(n_pairs, np.inf),
        heap=np.arange(n_pairs, dtype=np.int64),
        slot=np.arange(n_pairs, dtype=np.int64),
        body_pairs=body_pairs,
        body_count=np.array([len(r) for r in rows], dtype=np.int64),
        wall_pairs=wall_pairs.astype(np.int64),
        scan=n_pairs <= SCAN_MAX_PAIRS if scan is None else scan,
    )


class EventDriven:
    """The event-driven method of one run: over the all-pairs list, or in cells for large
    scenes (solver.method_choice.uses_cells)."""

    def __init__(self, config: RunConfig, state: SolverState, params: Params):
        self.params = event_params(config)
        self.calendar: Calendar | None = None
        self.grid: CellGrid | None = None
        self.disks: DiskCalendar | None = None
        if uses_cells(config):
            self.grid = cell_grid(config, params)
            self.disks = disk_calendar(config.n_free)
        else:
            self.calendar = make_calendar(state, params.n_wall)

    def advance(
        self,
        state: SolverState,
        params: Params,
        workspace: Workspace,
        info: np.ndarray,
        t_end: float,
        max_events: int,
    ) -> int:
        """Events of `state` up to t_end [s] or max_events collisions; a status code.

        The all-pairs loop (at most MAX_EVENT_DRIVEN_DISKS disks) moves the bodies in one
        part, whatever the config's partitions, so that it is one compiled kind (the same
        bits: parts change no result)."""
        if self.calendar is None:
            return advance_cell_events(state, params, self.params, self.disks, self.grid, info,
                                       t_end, max_events)  # fmt: skip
        return advance_events(state, params._replace(parts=1), self.params, self.calendar,
                              workspace._replace(threads=None), info, t_end,
                              max_events)  # fmt: skip
