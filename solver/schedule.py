"""The boundaries of a run: interval ends, checkpoint and snapshot times.

The loop lands exactly on every boundary (the last step before it is shortened, a jump is cut
there), so the boundaries shape the trajectory: they depend on the config alone, never on
when a run was started, stopped or resumed, and not on its duration either, so that a run
extended to a longer duration takes the very steps of one run that long from the start.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .config import RunConfig

#: boundaries closer than this fraction of the interval are one boundary
MERGE_TOLERANCE = 1e-9


class Boundary(NamedTuple):
    """A time [s] at which the loop stops, and what happens there."""

    time: float
    interval_end: bool
    checkpoint: bool
    snapshot: bool


def _grid(every: float | None, duration: float) -> np.ndarray:
    if every is None:
        return np.zeros(0)
    n = int(np.floor(duration / every * (1 + 1e-12)))
    return np.arange(1, n + 1) * every


def schedule(config: RunConfig) -> list[Boundary]:
    """All boundaries in (0, duration], ascending; every interval end is also a checkpoint."""
    rn = config.run
    ends = np.arange(1, config.n_intervals + 1) * rn.interval
    checkpoints = _grid(rn.checkpoint_every, rn.duration)
    snapshots = _grid(rn.snapshot_every, rn.duration)
    # interval ends first, so that a merged boundary keeps the interval end's exact time
    times = np.concatenate([ends, checkpoints, snapshots])
    kind = np.concatenate(
        [np.zeros(len(ends)), np.ones(len(checkpoints)), np.full(len(snapshots), 2)]
    )
    order = np.argsort(times, kind="stable")
    tol = MERGE_TOLERANCE * rn.interval
    out: list[list] = []
    for t, k in zip(times[order], kind[order], strict=True):
        if out and t - out[-1][0] <= tol:
            entry = out[-1]
            if k == 0:
                entry[0] = float(t)
        else:
            entry = [float(t), False, False, False]
            out.append(entry)
        entry[1] |= k == 0
        entry[2] |= k <= 1
        entry[3] |= k == 2
    pictures = bool(rn.picture_every_interval)  # a snapshot at every interval end too
    return [Boundary(t, bool(a), bool(b), bool(c) or (pictures and bool(a)))
            for t, a, b, c in out if t <= ends[-1] + tol]  # fmt: skip
