"""Reading what SNOFLO 0.1.x wrote, so that its run directories resume and extend bit for
bit: checkpoint format 1 (records as plain vectors) and trajectory layout 1 (free disks
only, in m, without units). The formats themselves are in docs/storage.md."""

from __future__ import annotations

import numpy as np

from snoflo.solver import records as rec
from snoflo.solver.state import PAIR_DTYPE, SolverState, state_from_arrays, unkept

from .trajectory import NM_PER_M, wall_positions


def state_of_any_format(arrays: dict[str, np.ndarray]) -> SolverState:
    """The state from a checkpoint's arrays, of this format or of format 1 (0.1.x).

    Format 1 stored the records as plain vectors in the field order of solver.records and
    the list's live length as its own (1,) array `n_pairs`.
    """
    if arrays["top"].dtype.names is not None:
        return state_from_arrays(arrays)
    old = dict(arrays)
    counters = np.append(old.pop("counters"), old.pop("n_pairs"))
    old["counters"] = _from_columns(counters.reshape(1, -1), rec.COUNTERS)
    for name, dtype in (("top", rec.TOP), ("clock", rec.CLOCK), ("sums", rec.SUMS)):
        old[name] = _from_columns(old[name].reshape(1, -1), dtype)
    old["pair_hist"] = _from_columns(old["pair_hist"], rec.HIST)
    old["profile"] = _from_columns(old["profile"], rec.PROFILE)
    old["profile"]["area"] = unkept(old["sums"])
    # 0.1.0 stored the pair ids as int64: the same ids in the kernels' own type, so that
    # resuming compiles nothing new
    for name in ("pair_i", "pair_j"):
        old[name] = old[name].astype(PAIR_DTYPE, casting="same_kind")
    return SolverState(**old)


def _from_columns(columns: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """Records of `dtype` from a plain array whose last axis holds the fields in order (the
    fields added since it was written are zero)."""
    out = np.zeros(columns.shape[:-1], dtype=dtype)
    for k, name in enumerate((dtype.names or ())[: columns.shape[-1]]):
        out[name] = columns[..., k]
    return out


def walls_of_layout_1(n_wall: int, d: float, period: float, y_top: float) -> np.ndarray:
    """The wall rows (2W, 2) of a 0.1.x frame, which stored no block shift: the floor
    exact, the top row's x NaN (units of the arguments)."""
    walls = wall_positions(n_wall, d, period, 0.0, (0.0, y_top))
    walls[n_wall:, 0] = np.nan
    return walls


def frames_of_layout_1(src, frames: int, n_wall: int) -> dict[str, np.ndarray]:
    """The first `frames` frames of a 0.1.x file (m, free disks only) in this layout."""
    edges = src["particles/disks/box/edges/value"][:frames] * NM_PER_M
    period, y_top, d = edges[:, 0], edges[:, 1], edges[:, 2]
    walls = np.full((frames, 2 * n_wall, 3), np.nan)
    for k in range(frames):
        walls[k, :, :2] = walls_of_layout_1(n_wall, d[k], period[k], y_top[k])
    walls[:, :, 2] = 0.0
    wall_vel = np.full((frames, 2 * n_wall, 3), np.nan)
    wall_vel[:, :n_wall] = 0.0
    return {
        "particles/disks/box/edges": edges,
        "particles/disks/position": src["particles/disks/position/value"][:frames] * NM_PER_M,
        "particles/disks/velocity": src["particles/disks/velocity/value"][:frames],
        "particles/walls/position": walls,
        "particles/walls/velocity": wall_vel,
        "observables/top_y": src["observables/top_y/value"][:frames] * NM_PER_M,
        "observables/top_x": np.full(frames, np.nan),
    }
