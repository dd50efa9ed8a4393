"""Executing one registry job: the solver in chunks, progress and cancellation through hooks.

The same function runs under the local worker processes and (later) on other executors: it
only needs the shared data directory.
"""
from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Callable

from solver.config import RunConfig
from storage.checkpoint import checkpoint_paths
from storage.rundir import read_config
from storage.runner import resume_directory, run_to_directory


class Interrupted(Exception):
    """The run was asked to stop (cancel, shutdown); its last checkpoint stands."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class Progress:
    """Latest progress of a running job, written by the solver thread, read by the heartbeat."""

    def __init__(self, start_time: float, duration: float):
        self.lock = threading.Lock()
        self.sim_time = start_time
        self.duration = duration
        self.started = time.perf_counter()
        self.first: tuple[float, int, float] | None = None  # (wall, steps, sim time) at start
        self.steps_per_s: float | None = None
        self.eta_s: float | None = None
        self.stop_reason: str | None = None

    def update(self, sim_time: float, steps: int, jumps: int) -> None:
        """The solver's progress callback; raises Interrupted once a stop is requested."""
        now = time.perf_counter()
        with self.lock:
            if self.first is None:
                self.first = (now, steps, sim_time)
            else:
                t0, s0, sim0 = self.first
                if now > t0:
                    self.steps_per_s = (steps - s0) / (now - t0)
                    rate = (sim_time - sim0) / (now - t0)
                    self.eta_s = (self.duration - sim_time) / rate if rate > 0 else None
            self.sim_time = sim_time
            reason = self.stop_reason
        if reason:
            raise Interrupted(reason)

    def request_stop(self, reason: str) -> None:
        with self.lock:
            self.stop_reason = reason

    def snapshot(self) -> tuple[float, float | None, float | None]:
        with self.lock:
            return self.sim_time, self.steps_per_s, self.eta_s


def execute(config: RunConfig, run_dir: Path, progress: Callable | None = None) -> None:
    """Run `config` in `run_dir`: fresh, or from the newest checkpoint, or extended.

    Raises SolverFailure for an invalid run and Interrupted when `progress` asks to stop.
    """
    run_dir = Path(run_dir)
    if checkpoint_paths(run_dir):
        stored = read_config(run_dir)
        longer = config.run.duration if config.run.duration > stored.run.duration else None
        resume_directory(run_dir, longer, progress)
    else:
        run_to_directory(config, run_dir, progress, resume=True)


def config_from_row(row: dict) -> RunConfig:
    """The RunConfig a registry row was submitted with."""
    return RunConfig.model_validate(json.loads(row["config"]))
