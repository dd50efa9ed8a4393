"""Particle snapshots in the H5MD layout (de Buyl, Colberg & Hoefling 2014, H5MD 1.1).

trajectory.h5
  h5md/                    attrs version = [1, 1]; author/ (name), creator/ (name, version);
                           modules/units/ (version = [1, 0], system = "SI")
  particles/disks/         the free disks
    box/                   attrs dimension = 3, boundary = [periodic, none, none]
      edges/               step (n,), time (n,) [s], value (n, 3) [nm]: L, y_top, d
    position/              step, time, value (n, N, 3) [nm], z = 0
    velocity/              step, time, value (n, N, 3) [nm ns-1 = m s-1], z = 0
    species                (N,) 0
    diameter               (N,) [nm], only when the disks differ in size (scene.polydispersity)
  particles/walls/         the floor row (species 1) and the top block's row (species 2)
    box/edges              a link to particles/disks/box/edges
    position/              step, time, value (n, 2W, 3) [nm]
    velocity/              step, time, value (n, 2W, 3) [nm ns-1]: 0, or (u, vy_top)
    species                (2W,) 1 (floor), 2 (top block)
  observables/top_y/       step, time, value (n,) [nm]  height of the top row
  observables/top_x/       step, time, value (n,) [nm]  shift of the top row, in [0, L)
  snoflo/committed_frames  (1,) frames whose every dataset is complete
  snoflo/contacts/         the pairs in contact at each frame, frame k in [offset[k], offset[k+1]):
    offset (n + 1,), i, j (int32: a free disk i; j < N a free disk, else wall j - N),
    force [N] (the normal force at the last evaluation); attrs from_frame (earlier: unknown)

Every time-dependent value and time carries its `unit` (H5MD's units module). Lengths are in
nm, not m: MDAnalysis, the common reader, converts nm but not m; nm ns-1 is m s-1. Positions
are 3-D with z = 0 (readers reject 2-D boxes). The file is written in SWMR mode, so a crash
leaves it readable (by SWMR readers) up to the last flush; only committed frames count, and
a resume rewrites the file with exactly the frames its checkpoint had.

Files of 0.1.x (layout 1) hold the free disks only, in m, without units; a resume converts
their frames (the walls of those frames: the floor exactly, the top row's x unknown, NaN).
"""

from __future__ import annotations

import getpass
from pathlib import Path
from typing import NamedTuple

import h5py
import numpy as np

from .atomic import atomic_path

TRAJECTORY_NAME = "trajectory.h5"
LAYOUT = 2
#: lengths are stored in nm (MDAnalysis converts nm, not m) [nm per m]
NM_PER_M = 1e9
LENGTH_UNIT, VELOCITY_UNIT, TIME_UNIT = "nm", "nm ns-1", "s"
SPECIES_DISK, SPECIES_FLOOR, SPECIES_TOP = 0, 1, 2
#: every time-dependent element: (path, unit of its value, whether the value is a length)
ELEMENTS = (
    ("particles/disks/box/edges", LENGTH_UNIT),
    ("particles/disks/position", LENGTH_UNIT),
    ("particles/disks/velocity", VELOCITY_UNIT),
    ("particles/walls/position", LENGTH_UNIT),
    ("particles/walls/velocity", VELOCITY_UNIT),
    ("observables/top_y", LENGTH_UNIT),
    ("observables/top_x", LENGTH_UNIT),
)


class Layout(NamedTuple):
    """What a trajectory file is laid out for: free disks N, wall disks per row W, the
    writing package's version, and the free disks' diameters [m] when they differ."""

    n_free: int
    n_wall: int
    version: str
    diameters: np.ndarray | None = None


class Snapshot(NamedTuple):
    """One frame, in SI units: step, time [s], free disks' positions and velocities (N, 2)
    [m, m/s], wall rows' (2W, 2), cell period, top height, top row's shift, diameter [m],
    and the pairs in contact (i, j, normal force [N])."""

    step: int
    time: float
    pos: np.ndarray
    vel: np.ndarray
    walls: np.ndarray
    wall_vel: np.ndarray
    period: float
    y_top: float
    top_x: float
    d: float
    contacts: tuple


def wall_positions(n_wall: int, d: float, period: float, x_floor: float,
                   top: tuple[float, float]) -> np.ndarray:  # fmt: skip
    """Centres (2W, 2) [m] of the floor row (ids 0..W-1, shifted by x_floor) and the top row
    (W..2W-1) at `top` = (shift, height)."""
    top_x, y_top = top
    x = (np.arange(n_wall) + 0.5) * d
    floor = np.column_stack([np.mod(x + x_floor, period), np.zeros(n_wall)])
    row = np.column_stack([np.mod(x + top_x, period), np.full(n_wall, y_top)])
    return np.vstack([floor, row])


def chunk_frames(shape: tuple) -> int:
    """Frames per chunk of an element whose value per frame has `shape` (float64): at most
    256, at most 1 MiB a chunk. Chunks are allocated whole."""
    return max(1, min(256, 2**20 // max(1, int(np.prod(shape)) * 8)))


def _element(f, path, shape, unit):
    g = f.create_group(path)
    g.create_dataset("step", shape=(0,), maxshape=(None,), dtype=np.int64, chunks=(256,))
    time = g.create_dataset("time", shape=(0,), maxshape=(None,), dtype=np.float64, chunks=(256,))
    time.attrs["unit"] = TIME_UNIT
    rows = chunk_frames(shape)
    value = g.create_dataset("value", shape=(0, *shape), maxshape=(None, *shape),
                             dtype=np.float64, chunks=(rows, *shape))  # fmt: skip
    value.attrs["unit"] = unit


def _create(path: Path, layout: Layout) -> None:
    n_free, n_wall, version, diameters = layout
    with h5py.File(path, "w", libver="latest") as f:
        h5md = f.create_group("h5md")
        h5md.attrs["version"] = np.array([1, 1])
        h5md.create_group("author").attrs["name"] = getpass.getuser()
        creator = h5md.create_group("creator")
        creator.attrs["name"] = "snoflo"
        creator.attrs["version"] = version
        units = h5md.create_group("modules/units")
        units.attrs["version"] = np.array([1, 0])
        units.attrs["system"] = "SI"
        box = f.create_group("particles/disks/box")
        box.attrs["dimension"] = 3
        box.attrs["boundary"] = np.array([b"periodic", b"none", b"none"])
        shapes = {"particles/disks/box/edges": (3,), "particles/disks/position": (n_free, 3),
                  "particles/disks/velocity": (n_free, 3), "particles/walls/position":
                  (2 * n_wall, 3), "particles/walls/velocity": (2 * n_wall, 3),
                  "observables/top_y": (), "observables/top_x": ()}  # fmt: skip
        for path_, unit in ELEMENTS:
            _element(f, path_, shapes[path_], unit)
        walls = f["particles/walls"].create_group("box")
        for name, value in box.attrs.items():
            walls.attrs[name] = value
        walls["edges"] = f["particles/disks/box/edges"]  # a hard link: one box for both
        f["particles/disks/species"] = np.full(n_free, SPECIES_DISK, dtype=np.int32)
        if diameters is not None:  # fixed in time: a plain dataset, as H5MD has them
            f["particles/disks/diameter"] = np.asarray(diameters, dtype=np.float64) * NM_PER_M
            f["particles/disks/diameter"].attrs["unit"] = LENGTH_UNIT
        f["particles/walls/species"] = np.repeat(
            np.array([SPECIES_FLOOR, SPECIES_TOP], dtype=np.int32), n_wall
        )
        f.create_dataset("snoflo/committed_frames", data=np.zeros(1, dtype=np.int64))
        f["snoflo"].attrs["layout"] = LAYOUT
        contacts = f.create_group("snoflo/contacts")
        contacts.attrs["from_frame"] = 0
        contacts.create_dataset("offset", data=np.zeros(1, dtype=np.int64), maxshape=(None,),
                                chunks=(256,))  # fmt: skip
        for name, dtype in (("i", np.int32), ("j", np.int32), ("force", np.float64)):
            contacts.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype,
                                    chunks=(4096,))  # fmt: skip
        contacts["force"].attrs["unit"] = "N"


def _copy_contacts(src, dst, frames: int) -> None:
    """The contacts of the first `frames` frames; a file without them (0.1.x) gives frames
    with no known contacts, and from_frame says where they start."""
    out = dst["snoflo/contacts"]
    if "snoflo/contacts" not in src:
        out["offset"].resize(frames + 1, axis=0)
        out["offset"][:] = 0
        out.attrs["from_frame"] = frames
        return
    offset = src["snoflo/contacts/offset"][: frames + 1]
    out["offset"].resize(frames + 1, axis=0)
    out["offset"][:] = offset
    out.attrs["from_frame"] = src["snoflo/contacts"].attrs["from_frame"]
    for name in ("i", "j", "force"):
        out[name].resize(int(offset[-1]), axis=0)
        out[name][:] = src[f"snoflo/contacts/{name}"][: int(offset[-1])]


def _rebuild(path: Path, layout: Layout, frames: int) -> None:
    """Replace the file by a clean copy of its first `frames` frames (in this layout).

    A writer killed in SWMR mode leaves the file flagged as open; SWMR readers still read it,
    so the committed frames are copied into a fresh file that replaces it atomically.
    """
    from . import migrate  # which reads layout 1 with this module's helpers

    with atomic_path(path) as tmp:
        _create(tmp, layout)
        n_wall = layout.n_wall
        with h5py.File(path, "r", libver="latest", swmr=True) as src, h5py.File(tmp, "a") as dst:
            available = int(src["snoflo/committed_frames"][0])
            if available < frames:
                raise RuntimeError(
                    f"{path} has {available} committed frames, the checkpoint expects {frames}"
                )
            old = src["snoflo"].attrs.get("layout", 1) == 1
            values = migrate.frames_of_layout_1(src, frames, n_wall) if old else {}
            clock = src["particles/disks/position"]
            for group, _ in ELEMENTS:
                for name in ("step", "time", "value"):
                    if name == "value":
                        data = values[group] if old else src[f"{group}/value"][:frames]
                    else:
                        data = (clock if old else src[group])[name][:frames]
                    ds = dst[f"{group}/{name}"]
                    ds.resize(frames, axis=0)
                    ds[:] = data
            _copy_contacts(src, dst, frames)
            dst["snoflo/committed_frames"][0] = frames


class TrajectoryWriter:
    """Appends snapshots; open for the length of a run, closed (and resumable) after it."""

    def __init__(self, run_dir: Path, layout: Layout, committed: int = 0):
        """Open (or create) the file holding exactly `committed` frames (the checkpoint's)."""
        path = Path(run_dir) / TRAJECTORY_NAME
        if path.exists():
            _rebuild(path, layout, committed)
        else:
            if committed:
                raise RuntimeError(f"{path} is missing {committed} committed frames")
            _create(path, layout)
        self.file = h5py.File(path, "a", libver="latest")
        self.frames = committed
        self.file.swmr_mode = True

    def append(self, snap: Snapshot) -> None:
        """Write one frame and flush it; the frame counts once the counter is bumped."""
        n = self.frames
        self._append_contacts(*snap.contacts)
        step, time, period, y_top, d = snap.step, snap.time, snap.period, snap.y_top, snap.d

        def flat3(xy: np.ndarray, scale: float) -> np.ndarray:
            return np.column_stack([xy * scale, np.zeros(len(xy))])

        values = {
            "particles/disks/box/edges": np.array([period, y_top, d]) * NM_PER_M,
            "particles/disks/position": flat3(snap.pos, NM_PER_M),
            "particles/disks/velocity": flat3(snap.vel, 1.0),
            "particles/walls/position": flat3(snap.walls, NM_PER_M),
            "particles/walls/velocity": flat3(snap.wall_vel, 1.0),
            "observables/top_y": y_top * NM_PER_M,
            "observables/top_x": snap.top_x * NM_PER_M,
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

    def _append_contacts(self, i: np.ndarray, j: np.ndarray, force: np.ndarray) -> None:
        group = self.file["snoflo/contacts"]
        start = int(group["offset"][self.frames])
        end = start + len(i)
        for name, data in (("i", i), ("j", j), ("force", force)):
            group[name].resize(end, axis=0)
            group[name][start:end] = data
        group["offset"].resize(self.frames + 2, axis=0)
        group["offset"][self.frames + 1] = end

    def close(self) -> None:
        self.file.close()
