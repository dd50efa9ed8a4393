"""Driving the compiled loop interval by interval: the Python side of a run.

`Simulation` owns the config, the parameter vector and the state record; it calls the kernel
between boundaries (interval ends, and checkpoint times when storage asks for them), turns
the kernel's sums into measurements and raises `SolverFailure` on an invalid run.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .config import RunConfig
from .failures import describe
from .kernel import advance, prime
from .layout import (C_T, FAIL_LIST_OVERFLOW, K_JUMPS, K_STEPS, N_INFO, OK,
                     S_PROFILE_T)
from .measure import elastic_energy, interval_measurements, interval_profiles, kinetic_energy
from .state import SolverState, initial_state, make_params
from .workspace import make_workspace

#: steps and jumps per kernel call: progress is reported between calls
EVENTS_PER_CALL = 500_000

ProgressFn = Callable[[float, int, int], None]


def _grown(state: SolverState) -> SolverState:
    """The same state with twice the pair-list capacity."""
    extra = len(state.pair_i)
    pad = lambda a: np.concatenate([a, np.zeros((extra,) + a.shape[1:], dtype=a.dtype)])
    return state._replace(pair_i=pad(state.pair_i), pair_j=pad(state.pair_j),
                          pair_hist=pad(state.pair_hist))


class Simulation:
    """One run of a RunConfig, resumable from any state record it produced."""

    def __init__(self, config: RunConfig, state: SolverState | None = None,
                 params: np.ndarray | None = None):
        """Start at t = 0, or continue from `state` (a record this run produced).

        `params` overrides the parameter vector derived from the config (tests use it to
        move the floor row); a fresh start is primed (list built, Verlet forces at t = 0).
        """
        self.config = config
        self.params = make_params(config) if params is None else params
        fresh = state is None
        self.state = initial_state(config) if fresh else state
        self.workspace = make_workspace(config.n_free, self.params, len(self.state.pair_i))
        if fresh:
            self.prime()

    def _grow_list(self) -> None:
        self.state = _grown(self.state)
        self.workspace = make_workspace(self.config.n_free, self.params, len(self.state.pair_i))

    def prime(self) -> None:
        """Build the pair list and the start-of-run forces of a state at t = 0."""
        while True:
            s = self.state
            code = prime(s.pos, s.vel, s.acc, s.top, s.counters, s.pair_i, s.pair_j,
                         s.pair_hist, s.n_pairs, s.ref_pos, self.params, self.workspace)
            if code != FAIL_LIST_OVERFLOW:
                return
            self._grow_list()

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.state.clock[C_T])

    def boundaries(self) -> np.ndarray:
        """Ends of the averaging intervals [s]."""
        n = self.config.n_intervals
        return np.arange(1, n + 1) * self.config.run.interval

    def interval_index(self) -> int:
        """Index of the interval the clock is in (n_intervals when the run is done)."""
        ends = self.boundaries()
        return int(np.searchsorted(ends, self.time, side="right"))

    def begin_interval(self) -> None:
        """Zero the interval sums; energies at the start are recomputed from the state."""
        self.state.sums[:] = 0.0
        self.state.profile[:] = 0.0

    def energies(self) -> tuple[float, float]:
        """(kinetic, elastic) energy of the free disks now [J]."""
        return kinetic_energy(self.state.vel, self.params), elastic_energy(self.state, self.params)

    def advance_to(self, t_end: float, progress: ProgressFn | None = None) -> None:
        """Run the compiled loop until the clock reads t_end [s]; raise on failure."""
        info = np.zeros(N_INFO)
        while self.time < t_end:
            s = self.state
            code = advance(s.pos, s.vel, s.acc, s.top, s.clock, s.counters, s.pair_i, s.pair_j,
                           s.pair_hist, s.n_pairs, s.ref_pos, self.params, t_end, s.sums,
                           s.profile, info, EVENTS_PER_CALL, self.workspace)
            if code == FAIL_LIST_OVERFLOW:
                self._grow_list()
                continue
            if code != OK:
                raise describe(code, info, self.config)
            if progress is not None:
                progress(self.time, int(s.counters[K_STEPS]), int(s.counters[K_JUMPS]))

    def run_interval(self, t_end: float, progress: ProgressFn | None = None) -> dict:
        """Run one averaging interval from the clock's time to t_end [s]; its results."""
        t_start = self.time
        self.begin_interval()
        start_energy = self.energies()
        self.advance_to(t_end, progress)
        return self.finish_interval(t_start, start_energy)

    def finish_interval(self, t_start: float, start_energy: tuple[float, float]) -> dict:
        """Measurements and profiles of the interval that just ended at the clock's time."""
        ke, el = self.energies()
        s = self.state
        row = {"t_start": t_start, "t_end": self.time}
        row.update(interval_measurements(s.sums, self.params, ke - start_energy[0],
                                         el - start_energy[1]))
        profiles = interval_profiles(s.profile, self.params, float(s.sums[S_PROFILE_T]))
        return {"measurements": row, "profiles": profiles}


def run_config(config: RunConfig, progress: ProgressFn | None = None) -> list[dict]:
    """Run a whole config in memory; returns one {'measurements', 'profiles'} per interval."""
    sim = Simulation(config)
    return [sim.run_interval(float(t_end), progress) for t_end in sim.boundaries()]

