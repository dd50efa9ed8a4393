"""What a job is: its status values and the record the registry keeps of it."""

from __future__ import annotations

import enum
import json

from snoflo.solver.config import RunConfig


class JobStatus(enum.StrEnum):
    """Life of a run in the registry."""

    queued = "queued"  #: waiting for a worker (also after its worker was lost)
    running = "running"  #: leased to a worker, which heartbeats it
    completed = "completed"  #: every interval done; results final
    failed = "failed"  #: the solver reported a failure, or attempts ran out
    cancelled = "cancelled"  #: stopped on request; resumable from its checkpoint


#: statuses from which POST /runs/{id}/resume may start a run again
RESUMABLE = {JobStatus.failed, JobStatus.cancelled, JobStatus.completed}
#: statuses from which POST /runs/{id}/cancel stops a run
CANCELLABLE = {JobStatus.queued, JobStatus.running}
#: statuses in which a run no longer changes by itself
FINAL = {JobStatus.completed, JobStatus.failed, JobStatus.cancelled}


def config_from_row(row: dict) -> RunConfig:
    """The RunConfig a registry row was submitted with (validated again: a row stored by an
    older version may break today's bounds, which raises ValueError)."""
    return RunConfig.model_validate(json.loads(row["config"]))
