"""One seeded run of a benchmark scene: how it ended, its wall time and its measurements.

A run that fails (solver.failures.SolverFailure) is kept with its cause and the simulated
time it stopped at; the intervals it completed count as measurements all the same.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from snoflo.solver import RunConfig
from snoflo.solver.failures import SolverFailure
from snoflo.solver.run import Simulation


@dataclass(frozen=True)
class SeedRun:
    """The end of one run."""

    failure: SolverFailure | None  #: why it stopped early, if it did
    simulated_s: float  #: simulated time it reached [s]
    wall_per_simulated_s: float  #: wall time of the run itself (set-up excluded) [s/s]
    measured: list[dict]  #: measurements of each completed interval after the first

    def outcome(self, seed: int, with_error: bool = True) -> dict:
        """{seed, status} and, for a failed run, its cause, time [s] and (with_error) message."""
        out: dict = {"seed": seed, "status": "completed"}
        if self.failure is not None:
            out.update(status="failed", cause=self.failure.cause, time=self.failure.time)
            if with_error:
                out["error"] = str(self.failure)
        return out


def run_seed(config: RunConfig) -> SeedRun:
    """Run `config` to its end or its failure; the first interval is left out as warm-up."""
    sim = Simulation(config)
    started = time.perf_counter()
    failure = None
    try:
        sim.run()
    except SolverFailure as caught:
        failure = caught
    wall = time.perf_counter() - started
    return SeedRun(
        failure=failure,
        simulated_s=sim.time,
        wall_per_simulated_s=wall / max(sim.time, 1e-12),
        measured=[iv["measurements"] for iv in sim.record.intervals[1:]],
    )
