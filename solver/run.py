"""Driving the compiled loop from boundary to boundary: the Python side of a run.

`Simulation` owns the config, the parameter record, the state record and the record of the
run so far (completed intervals, the open interval's start); it calls the kernel between
the boundaries of `solver.schedule`, turns the kernel's sums into measurements and raises
`SolverFailure` on an invalid run. State record and run record together are a checkpoint.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from . import kinds, records
from .codes import COLLAPSE, DISK_FAILURES, FAIL_FLEW_OFF, FAIL_LIST_OVERFLOW, OK
from .config import RunConfig
from .eventdriven.method import EventDriven
from .failures import SolverFailure, describe, energy_failure
from .kernel import advance, prime
from .measure import elastic_energy, interval_measurements, interval_profiles, kinetic_energy
from .params import Params, make_params, make_workspace
from .rheology import Layer, central_layer
from .schedule import Boundary, schedule
from .state import RunRecord, SolverState, initial_state, soft_state

#: most steps and jumps per kernel call of the soft method
EVENTS_PER_CALL = 500_000
#: wall time a soft kernel call is sized to [s]: progress is reported, and a cancel or stop
#: honoured, between calls; the soft kernels give the same bits for any call size
CALL_SECONDS = 0.25
#: events of the first soft call, from which the next call's size is measured
FIRST_CALL_EVENTS = 64
#: the event-driven method's collisions per call are at least this many per free disk: a
#: call in cells starts by predicting every disk's next event, which a call should outlast
COLLISIONS_PER_DISK_PER_CALL = 10
#: pair-list entries an empty list grows by (hard disks in cells handing over to soft ones)
MIN_LIST_GROWTH = 1024

ProgressFn = Callable[[float, int, int], None]


def _grown(state: SolverState) -> SolverState:
    """The same state with twice the pair-list capacity (an empty list: MIN_LIST_GROWTH)."""
    extra = max(len(state.pair_i), MIN_LIST_GROWTH)

    def pad(a: np.ndarray) -> np.ndarray:
        return np.concatenate([a, np.zeros((extra,) + a.shape[1:], dtype=a.dtype)])

    grown = state._replace(
        pair_i=pad(state.pair_i), pair_j=pad(state.pair_j), pair_hist=pad(state.pair_hist)
    )
    if state.has("pair_tan"):
        grown = grown._replace(pair_tan=pad(state.pair_tan))
    return grown


BoundaryFn = Callable[["Simulation", Boundary], None]


class Simulation:
    """One run of a RunConfig, resumable from any state and record it produced."""

    def __init__(
        self,
        config: RunConfig,
        state: SolverState | None = None,
        record: RunRecord | None = None,
        params: Params | None = None,
    ):
        """Start at t = 0, or continue from `state` and `record` (a checkpoint of this run).

        `params` overrides the parameter record derived from the config (tests use it to
        move the floor row); a fresh start is primed (list built, Verlet forces at t = 0).
        """
        self.config = config
        self.params = make_params(config) if params is None else params
        self.schedule = schedule(config)
        fresh = state is None
        self.state: SolverState = initial_state(config) if state is None else state
        self.workspace = make_workspace(config.n_free, self.params, len(self.state.pair_i),
                                        self.state.has("rheo"))  # fmt: skip
        self.events: EventDriven | None = None
        if self.state.event_driven:
            self.events = EventDriven(config, self.state, self.params)
        else:
            self._number_disks()
            if fresh:
                self.prime()
        self.record = record if record is not None else RunRecord(start_energy=self.energies())
        #: events of the next soft kernel call (solver.run.CALL_SECONDS)
        self.call_events = min(FIRST_CALL_EVENTS, EVENTS_PER_CALL)

    def _grow_list(self) -> None:
        self.state = _grown(self.state)
        # a Verlet step that overflowed after its move is pending, and the checks that finish
        # it read what its move noted per part (and the loop's flags)
        old = self.workspace
        self.workspace = make_workspace(self.config.n_free, self.params, len(self.state.pair_i),
                                        self.state.has("rheo"))  # fmt: skip
        for name in ("loop", "pending", "part_sums"):
            getattr(self.workspace, name)[:] = getattr(old, name)

    def _number_disks(self) -> None:
        """Give the disks permanent ids before the soft method may renumber them (a fresh
        run's, or one resumed from a version that did not renumber: the slots it left)."""
        if self.params.sort_every > 0:
            self.state = self.state.numbered()

    def _failure(self, code: int, info: np.ndarray, hard_disks: bool = False) -> SolverFailure:
        """The failure of kernel status `code`, naming disks by their permanent ids."""
        if code in DISK_FAILURES and int(info[0]["index"]) >= 0:
            info[0]["index"] = self.state.body_ids(np.array([info[0]["index"]]))[0]
        return describe(code, info[0], self.config, hard_disks)

    def prime(self) -> None:
        """Build the pair list and the forces of a state the soft method starts from (at
        t = 0, or at a hand-over)."""
        while True:
            code = prime(self.state, self.params, self.workspace)
            if code != FAIL_LIST_OVERFLOW:
                return
            self._grow_list()

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.state.time

    @property
    def done(self) -> bool:
        """True once the last boundary is reached."""
        return not self.schedule or self.time >= self.schedule[-1].time

    def energies(self) -> tuple[float, float]:
        """(kinetic, elastic) energy of the free disks now [J]."""
        return kinetic_energy(self.state, self.params), elastic_energy(self.state, self.params)

    def advance_to(self, t_end: float, progress: ProgressFn | None = None) -> None:
        """Run the compiled loop until the clock reads t_end [s]; raise on failure."""
        info = records.record(records.INFO)
        auto = self.config.numerics.method == "auto"
        collisions = max(EVENTS_PER_CALL, COLLISIONS_PER_DISK_PER_CALL * self.config.n_free)
        while self.time < t_end and self.events is not None:
            # a thrown block cannot go on from above the ceiling: auto goes back to here
            start = self.state.copy() if auto else None
            code = self.events.advance(self.state, self.params, self.workspace, info, t_end,
                                       collisions)  # fmt: skip
            kinds.mark_compiled(kinds.kinds_of(self.config)[0])
            if auto and code in COLLAPSE:
                self._hand_over(self._failure(code, info, hard_disks=True))
            elif auto and code == FAIL_FLEW_OFF and start is not None:
                thrown = self._failure(code, info, hard_disks=True)
                self.state = start
                self._hand_over(thrown)
            elif code != OK:
                raise self._failure(code, info, hard_disks=True)
            elif progress is not None and self.state.event_driven:
                progress(self.time, int(self.state.guard[0]["collisions"]), 0)
        while self.time < t_end:
            counters = self.state.counters[0]
            before = int(counters["steps"]) + int(counters["jumps"])
            started = time.perf_counter()
            code = advance(self.state, self.params, self.workspace, info, t_end,
                           self.call_events)  # fmt: skip
            self._size_calls(int(counters["steps"]) + int(counters["jumps"]) - before,
                             time.perf_counter() - started)  # fmt: skip
            kinds.mark_compiled(kinds.soft_kind(self.config))
            if code == FAIL_LIST_OVERFLOW:
                # a Verlet step that overflowed after its move is pending: the next call
                # finishes it, with the grown list
                self._grow_list()
                continue
            if code != OK:
                raise self._failure(code, info)
            if progress is not None:
                counters = self.state.counters[0]
                progress(self.time, int(counters["steps"]), int(counters["jumps"]))

    def _size_calls(self, events: int, seconds: float) -> None:
        """The next soft call's events: CALL_SECONDS at the rate of the call just made
        (at most eight times as many as it had, at most EVENTS_PER_CALL)."""
        if events <= 0 or seconds <= 0.0:
            return
        target = int(CALL_SECONDS * events / seconds)
        self.call_events = max(
            FIRST_CALL_EVENTS, min(target, 8 * self.call_events, EVENTS_PER_CALL)
        )

    def _hand_over(self, failure: SolverFailure) -> None:
        """Continue with the soft method from the current state: where the event-driven one
        stopped, or, for a block it threw off, the start of the kernel call that did."""
        reason = str(failure)
        if failure.time > self.time:
            reason += f"; went on with soft disks from t = {self.time:.6g} s, before the throw"
        self.record.handover = {"time": self.time, "cause": failure.cause, "reason": reason}
        self.state = soft_state(self.state)
        self.events = None
        self._number_disks()
        self.prime()

    def close_interval(self) -> dict:
        """Turn the open interval's sums into its results and open the next interval."""
        ke, el = self.energies()
        s = self.state
        rec = self.record
        row = {"t_start": rec.interval_start, "t_end": self.time}
        row.update(
            interval_measurements(
                s.sums,
                self.params,
                self.config.n_free,
                ke - rec.start_energy[0],
                el - rec.start_energy[1],
            )
        )
        profiles = interval_profiles(s.profile, self.params, float(s.sums[0]["profile_t"]))
        self._add_rheology(row, profiles)
        if -row["energy_residual"] > self.config.numerics.max_energy_created:
            raise energy_failure(row, self.config)
        out = {"measurements": row, "profiles": profiles}
        rec.intervals.append(out)
        s.sums.fill(0)
        s.profile.fill(0)
        s.rheo.fill(0)
        rec.interval_start = self.time
        rec.start_energy = (ke, el)
        return out

    def _add_rheology(self, row: dict, profiles: dict) -> None:
        """The central layer's rheology of the open interval into its row and profiles."""
        s, prm = self.state, self.params
        if not s.has("rheo"):
            return
        mean_d = 2.0 * float(np.mean(s.radius)) if s.has("radius") else prm.d
        layer = Layer(float(s.sums[0]["profile_t"]), row["flow_depth_d"] * prm.d,
                      self.config.run.wall_exclusion_d * prm.d, mean_d)  # fmt: skip
        scalars, extra = central_layer(s.rheo, s.profile["area"], prm, layer)
        row.update(scalars)
        profiles.update(extra)

    def run(
        self, progress: ProgressFn | None = None, on_boundary: BoundaryFn | None = None
    ) -> RunRecord:
        """Run to the end of the schedule; `on_boundary(sim, boundary)` after each boundary."""
        for boundary in self.schedule:
            if boundary.time <= self.time:
                continue
            self.advance_to(boundary.time, progress)
            if boundary.interval_end:
                self.close_interval()
            if on_boundary is not None:
                on_boundary(self, boundary)
        return self.record


def run_config(config: RunConfig, progress: ProgressFn | None = None) -> list[dict]:
    """Run a whole config in memory; returns one {'measurements', 'profiles'} per interval."""
    return Simulation(config).run(progress).intervals
