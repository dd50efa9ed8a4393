"""The event-driven method from Python: its parameters, its calendar, one call of its loop.

The calendar's arrays are scratch, like the soft method's workspace: the loop rebuilds
them from the state at the start of every call (solver.eventdriven.loop).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..config import RunConfig
from ..method_choice import EVENT_WINDOW, TC_FRACTION
from ..params import Params
from ..state import SolverState
from ..workspace import Workspace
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
    """The event-driven method of one run."""

    def __init__(self, config: RunConfig, state: SolverState, params: Params):
        self.params = event_params(config)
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
        """Events of `state` up to t_end [s] or max_events collisions; a status code."""
        return advance_events(state, params, self.params, self.calendar, workspace, info,
                              t_end, max_events)  # fmt: skip
