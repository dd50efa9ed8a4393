"""What one run may ask for: the caps on its size and schedule, the model of its memory, and
the checks of a config against them (RunConfig's validation calls these)."""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .config import RunConfig

MAX_FREE_DISKS = 2_000_000
MAX_STEPS = 10**12
MAX_BOUNDARIES = 10**6
#: largest memory one run may need; a worker on a 24 GiB machine runs two at once [bytes]
MAX_RUN_BYTES = 4 * 2**30
#: memory per free disk: state, pair list, workspace (bench.scaling measures 506 at 10^5
#: and 10^6 disks, before the list has had to grow) [bytes]
BYTES_PER_DISK = 600
#: per wall disk (floor and block rows) [bytes]
BYTES_PER_WALL_DISK = 64
#: per completed interval in the run record, beside its profiles: the row as a dict [bytes]
BYTES_PER_INTERVAL = 3000
#: per profile bin: the open interval's sums, and 4 float64 profiles per interval in the run
#: record (checkpoints copy none of it) [bytes]
BYTES_PER_BIN, BYTES_PER_BIN_INTERVAL = 40, 32


def check_contact_law(config: RunConfig) -> None:
    """A law without an unloading spring (the dashpot) takes no `particles.k_unload`: its
    damping is set by the restitution."""
    if not config.law.unloading_spring and config.particles.k_unload is not None:
        raise ValueError(
            f"numerics.contact_law = {config.numerics.contact_law!r} has no unloading "
            "stiffness: give particles.restitution (its damping follows from it), not "
            "particles.k_unload"
        )


def check_schedule(config: RunConfig) -> None:
    """Refuse durations, intervals and output times that make no schedule."""
    rn = config.run
    if rn.interval > rn.duration:
        raise ValueError(
            f"run.interval = {rn.interval:g} s exceeds run.duration = {rn.duration:g} s"
        )
    n = rn.duration / rn.interval
    if not n <= MAX_BOUNDARIES:
        raise ValueError(
            f"run.interval = {rn.interval:g} s gives more than {MAX_BOUNDARIES} "
            f"intervals in run.duration = {rn.duration:g} s"
        )
    if abs(n - round(n)) > 1e-9 * n:
        raise ValueError(
            f"run.duration = {rn.duration:g} s is not a whole number of "
            f"run.interval = {rn.interval:g} s"
        )
    if rn.warmup_intervals >= config.n_intervals:
        raise ValueError(
            f"run.warmup_intervals = {rn.warmup_intervals} leaves none of the "
            f"{config.n_intervals} intervals"
        )
    for name in ("checkpoint_every", "snapshot_every"):
        every = getattr(rn, name)
        if every is not None and rn.duration / every > MAX_BOUNDARIES:
            raise ValueError(
                f"run.{name} = {every:g} s gives more than {MAX_BOUNDARIES} "
                f"boundaries in run.duration = {rn.duration:g} s"
            )


def check_representable(config: RunConfig) -> None:
    """Refuse configs whose derived quantities or arrays a worker cannot hold."""
    m_top = config.top_mass
    if not (math.isfinite(m_top) and m_top >= sys.float_info.min):
        raise ValueError(
            f"drive.overburden = {config.drive.overburden:g} Pa gives a top-block mass m_top = "
            f"P W d^2 / g = {m_top:g} kg, which is not a positive finite number"
        )
    for name, value in (
        ("contact time", config.contact_time),
        ("dt/t_c", config.estimated_step / config.contact_time),
        ("top-block contact time", config.contact_time_for(config.block_reduced_mass)),
    ):
        if not (math.isfinite(value) and value >= sys.float_info.min):
            raise ValueError(
                f"the {name} of this config is {value:g}: not a positive finite "
                "number (check particles.mass, k_load and numerics.dt)"
            )
    bins = config.ceiling_d / config.run.profile_bin
    if not bins <= MAX_RUN_BYTES / BYTES_PER_BIN:
        raise ValueError(
            f"run.profile_bin = {config.run.profile_bin:g} d gives {bins:.3g} profile "
            f"bins up to the ceiling at {config.ceiling_d:g} d, beyond what a run can hold"
        )
    need = config.memory_bytes
    if need > MAX_RUN_BYTES:
        raise ValueError(
            f"this run needs about {need / 2**30:.3g} GiB of memory ({config.n_free} free disks, "
            f"{config.profile_bins} profile bins x {config.n_intervals} intervals), more than the "
            f"{MAX_RUN_BYTES / 2**30:g} GiB a run may use: fewer disks or intervals, or a "
            "coarser run.profile_bin"
        )


def memory_bytes(config: RunConfig) -> float:
    """Estimated memory of the run in a worker: state, list, run record [bytes]."""
    bins, n = config.ceiling_d / config.run.profile_bin, config.n_intervals
    return (
        BYTES_PER_DISK * config.n_free
        + BYTES_PER_WALL_DISK * 2 * config.scene.width
        + bins * (BYTES_PER_BIN + BYTES_PER_BIN_INTERVAL * n)
        + BYTES_PER_INTERVAL * n
    )
