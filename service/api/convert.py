"""From registry rows and configs to API bodies, and the admission checks of a config."""
from __future__ import annotations

from fastapi import HTTPException, status

from solver.config import RunConfig
from ..registry import Registry
from ..settings import Settings
from .schemas import Estimate, RunPublic

#: measured cost of one step: fixed part plus a part per free disk [s] (bench/solver_speed)
STEP_COST = (55e-9, 14e-9)


def run_public(row: dict) -> RunPublic:
    duration = row["duration"]
    progress = 1.0 if row["status"] == "completed" else min(row["sim_time"] / duration, 1.0)
    return RunPublic(id=row["id"], status=row["status"], progress=progress,
                     sim_time=row["sim_time"], duration=duration, steps_per_s=row["steps_per_s"],
                     eta_s=row["eta_s"], attempts=row["attempts"], max_attempts=row["max_attempts"],
                     error=row["error"], config_hash=row["config_hash"],
                     created_at=row["created_at"], started_at=row["started_at"],
                     finished_at=row["finished_at"])


def estimate(config: RunConfig) -> Estimate:
    per_step = STEP_COST[0] + STEP_COST[1] * config.n_free
    return Estimate(steps=config.expected_steps, t_c=config.contact_time,
                    dt_over_tc=config.dt_over_tc, wall_seconds=config.expected_steps * per_step)


def _reject(loc: list, msg: str) -> HTTPException:
    return HTTPException(422,
                         [{"loc": ["body", *loc], "msg": msg, "type": "value_error.limit"}])


def admit(config: RunConfig, settings: Settings, loc: list | None = None) -> None:
    """Refuse configs beyond the service's caps (422, naming the field and the cap)."""
    loc = loc or []
    if config.n_free > settings.max_disks:
        raise _reject([*loc, "scene"], f"{config.n_free} free disks exceed this service's cap "
                                       f"of {settings.max_disks}")
    if config.run.duration > settings.max_duration:
        raise _reject([*loc, "run", "duration"], f"run.duration = {config.run.duration:g} s "
                                                 f"exceeds the cap of {settings.max_duration:g} s")
    if config.expected_steps > settings.max_steps:
        raise _reject([*loc, "numerics", "dt"], f"{config.expected_steps:.3g} steps exceed the "
                                                f"cap of {settings.max_steps:.3g}")


def check_queue(registry: Registry, settings: Settings, adding: int) -> None:
    """429 when the queue would pass its cap."""
    queued = registry.count("queued")
    if queued + adding > settings.max_queued:
        raise HTTPException(status.HTTP_429_TOO_MANY_REQUESTS,
                            f"queue full: {queued} queued, cap {settings.max_queued}")
