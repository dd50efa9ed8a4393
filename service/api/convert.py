"""From registry rows and configs to API bodies, and the admission checks of a config."""

from __future__ import annotations

import math
import re

import numpy as np
from fastapi import HTTPException, status

from snoflo.solver.config import RunConfig
from snoflo.solver.outputs import RHEOLOGY_MEASUREMENTS, profile_names
from snoflo.solver.state import started_from
from snoflo.storage.checkpoint import load_at
from snoflo.storage.results import INTERVAL_COLUMNS
from snoflo.storage.trajectory import chunk_frames

from ..jobs import config_from_row
from ..registry import QueueFull, Registry
from ..settings import Settings
from .deps import RUN_ID
from .errors import unprocessable
from .schemas import Estimate, RunPublic

#: measured cost of one step on one core (bench/results/solver_speed.json, scaling.json):
#: a fixed part, plus a part per free disk that grows as the state leaves the caches —
#: (free disks, ns per particle-step), interpolated in log(disks), flat beyond the ends
STEP_FIXED_S = 55e-9
PARTICLE_STEP_NS = ((1e3, 16.4), (1e4, 20.7), (1e5, 33.0))
#: output sizes (docs/storage.md): one snapshot frame per disk (position and velocity, 3-D
#: float64), per checkpointed disk (bench/results/checkpoints.json), one HDF5 file's fixed
#: overhead [bytes]; a results row is 8 bytes a column and a profile 8 bytes a bin
SNAPSHOT_BYTES_PER_DISK = 48
#: a snapshot's contacts, per free disk: pairs in contact (at most about two per disk in a
#: dense 2-D packing), 16 bytes each
CONTACT_BYTES_PER_DISK = 2 * 16
#: a snapshot's wall rows (position and velocity of 2 W disks) per wall disk per row, and
#: its fixed part: the box, the block's height and shift, the step and time of 7 elements
SNAPSHOT_BYTES_PER_WALL = 96
SNAPSHOT_FIXED_BYTES = 24 + 16 + 7 * 16
CHECKPOINT_BYTES_PER_DISK = 260
FILE_OVERHEAD_BYTES = 64 * 1024
#: sums per profile bin of the open interval, in a checkpoint's state
PROFILE_SUMS_PER_BIN = 5
CHECKPOINTS_KEPT = 2


def run_public(row: dict) -> RunPublic:
    duration = row["duration"]
    progress = 1.0 if row["status"] == "completed" else min(row["sim_time"] / duration, 1.0)
    return RunPublic(
        id=row["id"],
        status=row["status"],
        progress=progress,
        sim_time=row["sim_time"],
        duration=duration,
        steps_per_s=row["steps_per_s"],
        eta_s=row["eta_s"],
        attempts=row["attempts"],
        max_attempts=row["max_attempts"],
        error=row["error"],
        config_hash=row["config_hash"],
        created_at=row["created_at"],
        started_at=row["started_at"],
        finished_at=row["finished_at"],
    )


def seconds_per_step(n_free: int) -> float:
    """Expected wall time of one step of n_free disks on one core [s]."""
    disks, ns = zip(*PARTICLE_STEP_NS, strict=True)
    per_disk = np.interp(math.log10(max(n_free, 1)), np.log10(disks), ns)  # flat beyond the ends
    return STEP_FIXED_S + float(per_disk) * 1e-9 * n_free


def output_bytes(config: RunConfig) -> dict[str, float]:
    """Bytes the run leaves in its directory, by file."""
    n, bins, disks = config.n_intervals, config.profile_bins, config.n_free
    columns = len(INTERVAL_COLUMNS) + (len(RHEOLOGY_MEASUREMENTS) if config.rheology else 0)
    row = 8 * columns + 8 * bins * len(profile_names(config.rheology))
    results = FILE_OVERHEAD_BYTES + n * row
    # the completed intervals are the results file's rows: a checkpoint holds the state only
    checkpoint = (
        FILE_OVERHEAD_BYTES + CHECKPOINT_BYTES_PER_DISK * disks + 8 * PROFILE_SUMS_PER_BIN * bins
    )
    snapshots = 0.0
    if config.snapshots:
        rows = chunk_frames((disks, 3))
        stored = -(-config.snapshot_count // rows) * rows  # chunks are allocated whole
        frame = ((SNAPSHOT_BYTES_PER_DISK + CONTACT_BYTES_PER_DISK) * disks
                 + SNAPSHOT_BYTES_PER_WALL * config.scene.width + SNAPSHOT_FIXED_BYTES)  # fmt: skip
        snapshots = FILE_OVERHEAD_BYTES + stored * frame
    return {
        "results": float(results),
        "checkpoints": float(CHECKPOINTS_KEPT * checkpoint),
        "snapshots": float(snapshots),
    }


def estimate(config: RunConfig) -> Estimate:
    """What a run will cost: steps, wall time on one core, memory, output."""
    out = output_bytes(config)
    return Estimate(
        steps=config.expected_steps,
        t_c=config.contact_time,
        dt_over_tc=config.estimated_step / config.contact_time,
        wall_seconds=config.expected_steps * seconds_per_step(config.n_free),
        memory_bytes=config.memory_bytes,
        output_bytes=sum(out.values()),
        output_bytes_by_file=out,
    )


def total(estimates: list[Estimate]) -> Estimate:
    """The sum of several runs' estimates (a sweep); memory is the largest one's."""
    by_file: dict[str, float] = {}
    for e in estimates:
        for k, v in e.output_bytes_by_file.items():
            by_file[k] = by_file.get(k, 0.0) + v
    return Estimate(
        steps=sum(e.steps for e in estimates),
        t_c=min(e.t_c for e in estimates),
        dt_over_tc=max(e.dt_over_tc for e in estimates),
        wall_seconds=sum(e.wall_seconds for e in estimates),
        memory_bytes=max(e.memory_bytes for e in estimates),
        output_bytes=sum(e.output_bytes for e in estimates),
        output_bytes_by_file=by_file,
    )


def _reject(loc: list, msg: str, cost: Estimate | None = None) -> HTTPException:
    extra = {} if cost is None else {"estimate": cost.model_dump()}
    return unprocessable(["body", *loc], msg, "value_error.limit", **extra)


def admit(config: RunConfig, settings: Settings, loc: list | None = None) -> Estimate:
    """Refuse configs beyond the service's caps (422, naming the field, the cap and the
    estimate); returns the estimate of an admitted config."""
    loc = loc or []
    if config.n_free > settings.max_disks:
        raise _reject(
            [*loc, "scene"],
            f"{config.n_free} free disks exceed this service's cap of {settings.max_disks}",
        )
    if config.run.duration > settings.max_duration:
        raise _reject(
            [*loc, "run", "duration"],
            f"run.duration = {config.run.duration:g} s "
            f"exceeds the cap of {settings.max_duration:g} s",
        )
    if config.expected_steps > settings.max_steps:
        raise _reject(
            [*loc, "numerics", "dt"],
            f"{config.expected_steps:.3g} steps exceed the cap of {settings.max_steps:.3g}",
        )
    cost = estimate(config)
    admit_cost(cost, settings, loc)
    return cost


def admit_origin(
    config: RunConfig, registry: Registry, loc: list | None = None, loaded: dict | None = None
) -> None:
    """Refuse a run.start_from this service cannot start from (422): it takes a run of its
    own, by id, with a checkpoint at that time, of the same scene, particles and numerics.
    `loaded` keeps the origins read so far (a sweep's points share theirs)."""
    spec = config.run.start_from
    if spec is None:
        return
    where = ["body", *(loc or []), "run", "start_from"]
    loaded = {} if loaded is None else loaded
    if (spec.run, spec.time) not in loaded:
        row = registry.get(spec.run) if re.fullmatch(RUN_ID, spec.run) else None
        if row is None:
            raise unprocessable(
                [*where, "run"], f"no run {spec.run!r} on this service to start from"
            )
        try:
            origin = load_at(registry.run_dir(spec.run), spec.time)
        except ValueError as err:
            raise unprocessable([*where, "time"], f"run {spec.run} has {err}") from None
        loaded[spec.run, spec.time] = (config_from_row(row), origin.state)
    origin_config, origin_state = loaded[spec.run, spec.time]
    try:
        started_from(config, origin_config, origin_state)
    except ValueError as err:
        raise unprocessable(where, str(err).removeprefix("run.start_from: ")) from None


def admit_cost(cost: Estimate, settings: Settings, loc: list) -> None:
    """422 when the estimated wall time or output passes the service's caps."""
    if cost.wall_seconds > settings.max_wall_seconds:
        raise _reject(
            loc or ["run", "duration"],
            f"estimated wall time {cost.wall_seconds:.3g} s ({cost.steps:.3g} steps) "
            f"exceeds this service's cap of {settings.max_wall_seconds:.3g} s",
            cost,
        )
    if cost.output_bytes > settings.max_output_bytes:
        parts = ", ".join(f"{k} {v:.3g}" for k, v in cost.output_bytes_by_file.items() if v)
        raise _reject(
            loc or ["run"],
            f"estimated output {cost.output_bytes:.3g} bytes ({parts}) "
            f"exceeds this service's cap of {settings.max_output_bytes:.3g} bytes",
            cost,
        )


def queue_full(err: QueueFull) -> HTTPException:
    """The 429 of a submit or resume that would pass the queue's cap."""
    return HTTPException(status.HTTP_429_TOO_MANY_REQUESTS, str(err), headers={"Retry-After": "10"})
