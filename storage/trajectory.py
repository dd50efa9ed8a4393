"""Particle snapshots in the H5MD layout (de Buyl, Colberg & Hoefling 2014, H5MD 1.1).

trajectory.h5
  h5md/                 attrs version = [1, 1]; author/ (name), creator/ (name, version)
  particles/disks/box   attrs dimension = 3, boundary = [periodic, none, none]
    edges/              step (n,), time (n,) [s], value (n, 3) [m]: L, y_top, d
  particles/disks/position/   step, time, value (n, N, 3) [m], z = 0
  particles/disks/velocity/   step, time, value (n, N, 3) [m/s]
  observables/top_y/          step, time, value (n,) [m]
  snoflo/committed_frames     (1,) frames whose every dataset is complete

Positions are written as 3-D with z = 0 (readers such as MDAnalysis reject 2-D boxes). The
file is written in SWMR mode, so a crash leaves it readable (by SWMR readers) up to the last
flush; only committed frames count, and a resume rewrites the file with exactly the frames
its checkpoint had.
"""

from __future__ import annotations

import getpass
from pathlib import Path

import h5py
import numpy as np

from .atomic import atomic_path

TRAJECTORY_NAME = "trajectory.h5"
_GROUPS = (
    "particles/disks/box/edges",
    "particles/disks/position",
    "particles/disks/velocity",
    "observables/top_y",
)


def _element(f, path, shape, dtype=np.float64):
    g = f.create_group(path)
    g.create_dataset("step", shape=(0,), maxshape=(None,), dtype=np.int64, chunks=(256,))
    g.create_dataset("time", shape=(0,), maxshape=(None,), dtype=np.float64, chunks=(256,))
    g.create_dataset(
        "value",
        shape=(0, *shape),
        maxshape=(None, *shape),
        dtype=dtype,
        chunks=(max(1, min(256, 2**20 // max(1, int(np.prod(shape)) * 8))), *shape),
    )


def _create(path: Path, n_free: int, version: str) -> None:
    with h5py.File(path, "w", libver="latest") as f:
        f.create_group("h5md").attrs["version"] = np.array([1, 1])
        f["h5md"].create_group("author").attrs["name"] = getpass.getuser()
        creator = f["h5md"].create_group("creator")
        creator.attrs["name"] = "snoflo"
        creator.attrs["version"] = version
        box = f.create_group("particles/disks/box")
        box.attrs["dimension"] = 3
        box.attrs["boundary"] = np.array([b"periodic", b"none", b"none"])
        _element(f, "particles/disks/box/edges", (3,))
        _element(f, "particles/disks/position", (n_free, 3))
        _element(f, "particles/disks/velocity", (n_free, 3))
        _element(f, "observables/top_y", ())
        f.create_dataset("snoflo/committed_frames", data=np.zeros(1, dtype=np.int64))


def _rebuild(path: Path, n_free: int, version: str, frames: int) -> None:
    """Replace the file by a clean copy of its first `frames` frames.

    A writer killed in SWMR mode leaves the file flagged as open; SWMR readers still read it,
    so the committed frames are copied into a fresh file that replaces it atomically.
    """
    with atomic_path(path) as tmp:
        _create(tmp, n_free, version)
        with h5py.File(path, "r", libver="latest", swmr=True) as src, h5py.File(tmp, "a") as dst:
            available = int(src["snoflo/committed_frames"][0])
            if available < frames:
                raise RuntimeError(
                    f"{path} has {available} committed frames, the checkpoint expects {frames}"
                )
            for group in _GROUPS:
                for name in ("step", "time", "value"):
                    data = src[f"{group}/{name}"][:frames]
                    ds = dst[f"{group}/{name}"]
                    ds.resize(frames, axis=0)
                    ds[:] = data
            dst["snoflo/committed_frames"][0] = frames


class TrajectoryWriter:
    """Appends snapshots; open for the length of a run, closed (and resumable) after it."""

    def __init__(self, run_dir: Path, n_free: int, version: str, committed: int = 0):
        """Open (or create) the file holding exactly `committed` frames (the checkpoint's)."""
        path = Path(run_dir) / TRAJECTORY_NAME
        if path.exists():
            _rebuild(path, n_free, version, committed)
        else:
            if committed:
                raise RuntimeError(f"{path} is missing {committed} committed frames")
            _create(path, n_free, version)
        self.file = h5py.File(path, "a", libver="latest")
        self.frames = committed
        self.file.swmr_mode = True

    def append(
        self,
        step: int,
        time: float,
        pos: np.ndarray,
        vel: np.ndarray,
        period: float,
        y_top: float,
        d: float,
    ) -> None:
        """Write one frame and flush it; the frame counts once the counter is bumped."""
        n = self.frames
        values = {
            "particles/disks/box/edges": np.array([period, y_top, d]),
            "particles/disks/position": np.column_stack([pos, np.zeros(len(pos))]),
            "particles/disks/velocity": np.column_stack([vel, np.zeros(len(vel))]),
            "observables/top_y": y_top,
        }
        for group, value in values.items():
            for name, data in (("step", step), ("time", time), ("value", value)):
                ds = self.file[f"{group}/{name}"]
                ds.resize(n + 1, axis=0)
                ds[n] = data
        self.file.flush()
        self.file["snoflo/committed_frames"][0] = n + 1
        self.file.flush()
        self.frames = n + 1

    def close(self) -> None:
        self.file.close()
