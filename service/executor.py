"""Executing one registry job: the solver in chunks, progress and cancellation through hooks.

`run_leased` is the whole life of a claimed job — heartbeats, the run, the outcome — and the
same function runs in the local worker processes and in Dask tasks: it needs only the
registry and the run directories under the shared data directory.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable
from pathlib import Path

from snoflo.solver.config import RunConfig
from snoflo.solver.failures import SolverFailure
from snoflo.storage.checkpoint import checkpoint_paths
from snoflo.storage.rundir import read_config
from snoflo.storage.runner import OriginError, resume_directory, run_to_directory

from .jobs import JobStatus, config_from_row
from .registry import Report

log = logging.getLogger("snoflo.executor")


class Interrupted(Exception):
    """The run was asked to stop (cancel, shutdown); its last checkpoint stands."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


class Progress:
    """Latest progress of a running job, written by the solver thread, read by the heartbeat."""

    def __init__(self, start_time: float, duration: float, stopping: threading.Event | None = None):
        self.lock = threading.Lock()
        self.stopping = stopping  #: the worker's own stop (SIGTERM), seen at every report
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
        if reason is None and self.stopping is not None and self.stopping.is_set():
            reason = "shutdown"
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
        resume_directory(run_dir, longer, progress, stored)
    else:
        run_to_directory(config, run_dir, progress, resume=True)


def internal_error(err: BaseException) -> str:
    """The one line a client sees for a run that crashed: its kind, never paths or code."""
    return (
        f"internal error: {type(err).__name__} in the worker; the run keeps its last "
        "checkpoint and can be resumed (details in the server log)"
    )


def _heartbeat(registry, settings, owner: str, run_id: str, progress: Progress,
               done: threading.Event) -> None:  # fmt: skip
    """Until `done`: extend the lease, report progress, pass on a cancel or a lost lease
    (the worker's own stop the solver sees in Progress.update)."""
    while not done.wait(settings.heartbeat_seconds):
        report = Report(*progress.snapshot())
        ours, cancel = registry.heartbeat(run_id, owner, settings.lease_seconds, report)
        registry.worker_seen(owner, os.getpid(), run_id)
        if not ours:
            progress.request_stop("lease lost")
        elif cancel:
            progress.request_stop("cancel")


def run_leased(registry, settings, owner: str, row: dict, stopping: threading.Event) -> str:
    """Run a job leased to `owner` to its end and record the outcome; returns the status.

    A heartbeat thread extends the lease and reports progress; a cancel request, a lost
    lease or `stopping` stop the run at its next progress report (its checkpoint stands).
    A graceful stop gives the job back to the queue without using an attempt.
    """
    run_id = row["id"]
    try:
        config = config_from_row(row)
    except ValueError as err:  # stored by an older version whose checks were looser
        reason = " ".join(str(err).split())[:500]
        registry.finish(run_id, owner, JobStatus.failed, f"invalid config: {reason}")
        return JobStatus.failed.value
    progress = Progress(row["sim_time"], config.run.duration, stopping)
    done = threading.Event()
    beat = threading.Thread(
        target=_heartbeat, daemon=True, args=(registry, settings, owner, run_id, progress, done)
    )
    beat.start()
    outcome: JobStatus | None = JobStatus.completed
    error: str | None = None
    try:
        execute(config, registry.run_dir(run_id), progress.update)
    except (SolverFailure, OriginError) as failure:
        outcome, error = JobStatus.failed, str(failure)
    except Interrupted as stop:
        if stop.reason == "cancel":
            outcome, error = JobStatus.cancelled, "cancelled on request"
        else:
            outcome, error = None, stop.reason
    except Exception as err:  # a bug or an I/O error: recorded, never silent
        # the traceback (with the server's paths) goes to the log, the client gets one line
        log.exception("run %s crashed", run_id)
        outcome, error = JobStatus.failed, internal_error(err)
    finally:
        done.set()
        beat.join()
    if outcome is None:
        if error == "shutdown":
            registry.release(run_id, owner)
        return str(error)
    registry.finish(run_id, owner, outcome, error, progress.snapshot()[0])
    return outcome.value
