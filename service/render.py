"""Pictures of the particle field from a run's H5MD snapshots, and films of them.

What the 1988 program's GRAPH option drew: every disk within or touching the cell, the
images of disks crossing the periodic boundary at both sides, the floor row and the top
block's row apart from the free disks, the cell's width marked. The free disks are coloured
by their speed relative to the local mean flow (the mean vx of their height band), by height,
or not at all. Disks are drawn as one EllipseCollection per kind, so 10^5 disks take one
draw call, not one patch each. Figures are built without pyplot (matplotlib's Figure and its
Agg canvas): no global figure state, whichever process or thread draws.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, NamedTuple, get_args

import h5py
import numpy as np

from snoflo.storage.migrate import walls_of_layout_1
from snoflo.storage.trajectory import NM_PER_M, TRAJECTORY_NAME

#: what the free disks can be coloured by
Colour = Literal["speed", "height", "none"]
COLOURINGS: tuple[str, ...] = get_args(Colour)
FLOOR_COLOUR, BLOCK_COLOUR, DISK_COLOUR = "#555555", "#8b1a1a", "#c8a165"


@dataclass(frozen=True)
class Frame:
    """One snapshot in SI units: free disks (N, 2) [m], velocities (N, 2) [m/s], wall rows
    (2W, 2) [m] (floor first; NaN where unknown), cell period L, top height, diameter [m]."""

    index: int
    count: int
    time: float
    pos: np.ndarray
    vel: np.ndarray
    walls: np.ndarray
    period: float
    y_top: float
    d: float
    #: the pairs in contact (i, j, normal force [N]); j >= N is wall j - N; None: unknown
    contacts: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    #: (N,) diameters of the free disks [m] when they differ in size; None: all d
    diameters: np.ndarray | None = None


class SnapshotsBusy(OSError):
    """The snapshot file is being created or rebuilt by its run and cannot be read yet."""


@contextmanager
def _open(run_dir: Path) -> Iterator[h5py.File]:
    run_dir = Path(run_dir)
    path = run_dir / TRAJECTORY_NAME
    if not path.exists():
        raise FileNotFoundError(f"{run_dir} has no snapshots (a run writes them with "
                                "run.snapshot_every)")  # fmt: skip
    try:
        f = h5py.File(path, "r", libver="latest", swmr=True)
    except BlockingIOError as err:  # the writer holds the file before its SWMR mode is on
        raise SnapshotsBusy(f"{run_dir.name}: the snapshot file is being written") from err
    with f:
        if "snoflo/committed_frames" not in f:  # created, not yet laid out
            raise SnapshotsBusy(f"{run_dir.name}: the snapshot file is being created")
        yield f


def frame_count(run_dir: Path) -> int:
    """Committed snapshots of a run."""
    with _open(run_dir) as f:
        return int(f["snoflo/committed_frames"][0])


@dataclass(frozen=True)
class Snapshots:
    """What a picture request needs to know before anything is drawn: the committed frames,
    the first frame with contact forces (None: none has them), and one frame's geometry:
    cell period, top height, disk diameter [m]."""

    count: int
    contacts_from: int | None
    period: float
    y_top: float
    d: float


def snapshots(run_dir: Path, index: int = 0) -> Snapshots:
    """The count, contacts and geometry of frame `index` (negative: from the end; clamped
    into range) of a run."""
    with _open(run_dir) as f:
        n = int(f["snoflo/committed_frames"][0])
        group = f.get("snoflo/contacts")
        contacts_from = None if group is None else int(group.attrs["from_frame"])
        if n == 0:
            return Snapshots(0, contacts_from, 0.0, 0.0, 0.0)
        k = min(max(index + n if index < 0 else index, 0), n - 1)
        scale = 1.0 / NM_PER_M if "unit" in f["particles/disks/position/value"].attrs else 1.0
        period, y_top, d = f["particles/disks/box/edges/value"][k] * scale
    return Snapshots(n, contacts_from, float(period), float(y_top), float(d))


def view(
    period: float, y_top: float, d: float, window: tuple[float, float] | None = None
) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) [m] a picture shows: the cell and half a disk beyond its sides, or
    x cropped to `window` [d]; from below the floor row to above the top row."""
    x0, x1 = (-0.5 * d, period + 0.5 * d) if window is None else (window[0] * d, window[1] * d)
    return x0, x1, -0.6 * d, y_top + 0.6 * d


def figure_inches(period: float, y_top: float, d: float,
                  window: tuple[float, float] | None = None,
                  width_in: float = 8.0) -> tuple[float, float]:  # fmt: skip
    """(width, height) [in] of the figure of a frame of this geometry, cropped in x to
    `window` [d]; the height is infinite for a window too narrow to divide by."""
    x0, x1, y0, y1 = view(period, y_top, d, window)
    span = x1 - x0
    try:
        height = width_in * (y1 - y0) / span + 0.8 if span > 0 else math.inf
    except OverflowError:
        height = math.inf
    return width_in, height


def figure_pixels(inches: tuple[float, float], dpi: float) -> tuple[int, int] | None:
    """Pixel size of a figure of `inches` at `dpi`; None when it is not finite."""
    w, h = inches[0] * dpi, inches[1] * dpi
    if not (math.isfinite(w) and math.isfinite(h)):
        return None
    return round(w), round(h)


def frame_times(run_dir: Path) -> list[float]:
    """Simulated time [s] of every committed snapshot of a run."""
    with _open(run_dir) as f:
        n = int(f["snoflo/committed_frames"][0])
        return [float(t) for t in f["particles/disks/position/time"][:n]]


def read_frame(run_dir: Path, index: int) -> Frame:
    """Snapshot `index` (negative: from the end) of a run's trajectory.h5."""
    with _open(run_dir) as f:
        n = int(f["snoflo/committed_frames"][0])
        k = index + n if index < 0 else index
        if not 0 <= k < n:
            raise IndexError(f"frame {index} of a trajectory with {n} committed frames")
        scale = 1.0 / NM_PER_M if "unit" in f["particles/disks/position/value"].attrs else 1.0
        pos = f["particles/disks/position/value"][k][:, :2] * scale
        vel = f["particles/disks/velocity/value"][k][:, :2]
        period, y_top, d = f["particles/disks/box/edges/value"][k] * scale
        if "particles/walls" in f:
            walls = f["particles/walls/position/value"][k][:, :2] * scale
        else:  # a 0.1.x file: the floor is known, the top row's shift is not
            walls = walls_of_layout_1(int(round(period / d)), d, period, y_top)
        time = float(f["particles/disks/position/time"][k])
        contacts = None
        group = f.get("snoflo/contacts")
        if group is not None and k >= group.attrs["from_frame"]:
            lo, hi = group["offset"][k : k + 2]
            contacts = tuple(group[name][lo:hi] for name in ("i", "j", "force"))
        sizes = f.get("particles/disks/diameter")
        diameters = None if sizes is None else sizes[()] / NM_PER_M
    return Frame(k, n, time, pos, vel, walls, float(period), float(y_top), float(d), contacts,
                 diameters)  # fmt: skip


def periodic_images(xy: np.ndarray, period: float, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Centres to draw: every disk, plus its image one period over when it lies within
    `reach` of a side. Returns (centres (M, 2), index of the disk each centre shows)."""
    idx = np.arange(len(xy))
    left = xy[:, 0] < reach
    right = xy[:, 0] > period - reach
    centres = np.vstack([xy, xy[left] + [period, 0.0], xy[right] - [period, 0.0]])
    return centres, np.concatenate([idx, idx[left], idx[right]])


def disk_colours(frame: Frame, colour: str) -> np.ndarray | None:
    """The value each free disk is coloured by: its speed relative to the mean vx of its
    height band (one diameter) [m/s], its height [d], or None for one colour."""
    if colour == "none":
        return None
    if colour == "height":
        return frame.pos[:, 1] / frame.d
    band = np.floor(frame.pos[:, 1] / frame.d).astype(int)
    band -= band.min()
    counts = np.bincount(band)
    mean_vx = np.bincount(band, weights=frame.vel[:, 0]) / np.maximum(counts, 1)
    relative = frame.vel - np.column_stack([mean_vx[band], np.zeros(len(band))])
    return np.hypot(relative[:, 0], relative[:, 1])


def force_chains(frame: Frame, max_width: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """Segments (M, 2, 2) [m] between the centres of the pairs in contact, by the minimum
    image, with a copy shifted one period where a segment crosses a side; their line widths
    [pt], max_width for the largest force, proportional to the force."""
    if frame.contacts is None:
        raise ValueError(f"frame {frame.index} has no contact forces (its file predates them)")
    i, j, force = frame.contacts
    n_free = len(frame.pos)
    start = frame.pos[i]
    partner = np.where((j < n_free)[:, None], frame.pos[np.minimum(j, n_free - 1)],
                       frame.walls[np.maximum(j - n_free, 0)])  # fmt: skip
    dx = partner[:, 0] - start[:, 0]
    dx -= frame.period * np.round(dx / frame.period)
    end = np.column_stack([start[:, 0] + dx, partner[:, 1]])
    segments = np.stack([start, end], axis=1)
    widths = max_width * force / force.max() if len(force) else force
    outside = (end[:, 0] < 0.0) | (end[:, 0] >= frame.period)
    shift = np.where(end[outside, 0] < 0.0, frame.period, -frame.period)
    copies = segments[outside] + np.stack([shift, np.zeros_like(shift)], axis=1)[:, None, :]
    return np.concatenate([segments, copies]), np.concatenate([widths, widths[outside]])


def draw(frame: Frame, colour: str = "speed", window: tuple[float, float] | None = None,
         width_in: float = 8.0, forces: bool = False):  # fmt: skip
    """The figure of one frame (matplotlib, Agg). `window` crops x to (x0, x1) [d];
    `forces` draws the force chains over the disks."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import EllipseCollection
    from matplotlib.figure import Figure

    if colour not in COLOURINGS:
        raise ValueError(f"colour must be one of {', '.join(COLOURINGS)}, not {colour!r}")
    d, period = frame.d, frame.period
    x0, x1, y0, y1 = view(period, frame.y_top, d, window)
    fig = Figure(figsize=figure_inches(period, frame.y_top, d, window, width_in))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    sizes = np.full(len(frame.pos), d) if frame.diameters is None else frame.diameters
    reach = 0.5 * float(sizes.max(initial=d))
    values = disk_colours(frame, colour)
    centres, shown = periodic_images(frame.pos, period, reach)
    disks = EllipseCollection(sizes[shown], sizes[shown], 0.0,
                              units="xy", offsets=centres, offset_transform=ax.transData,
                              edgecolors="black", linewidths=0.3, gid="free-disks")  # fmt: skip
    if values is None:
        disks.set_facecolor(DISK_COLOUR)
    else:
        disks.set_array(values[shown])
        disks.set_cmap("viridis")
        label = "|v - <vx>(y)| [m/s]" if colour == "speed" else "height [d]"
        fig.colorbar(disks, ax=ax, shrink=0.8, label=label)
    ax.add_collection(disks)
    n_wall = len(frame.walls) // 2
    for rows, face, gid in ((frame.walls[:n_wall], FLOOR_COLOUR, "floor"),
                            (frame.walls[n_wall:], BLOCK_COLOUR, "top-block")):  # fmt: skip
        known = rows[np.isfinite(rows).all(axis=1)]
        at, _ = periodic_images(known, period, reach)
        rows_drawn = EllipseCollection(np.full(len(at), d), np.full(len(at), d), 0.0,
                                       units="xy", offsets=at, offset_transform=ax.transData,
                                       facecolors=face, edgecolors="black", linewidths=0.3,
                                       gid=gid)  # fmt: skip
        ax.add_collection(rows_drawn)
    if forces:
        from matplotlib.collections import LineCollection

        segments, widths = force_chains(frame)
        ax.add_collection(LineCollection(list(segments), linewidths=widths, colors="crimson",
                                         capstyle="round", gid="force-chains"))  # fmt: skip
    for x in (0.0, period):  # the cell's width
        ax.axvline(x, color="crimson", lw=0.8, ls="--")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"frame {frame.index + 1}/{frame.count}   t = {frame.time:.6g} s")
    fig.tight_layout()
    return fig, ax


#: resolution of a single picture and of a film's frames [dots per inch]
PICTURE_DPI, FILM_DPI = 110, 80


class Look(NamedTuple):
    """How the field is drawn: disks coloured by `colour` (COLOURINGS), x cropped to
    `window` (x0, x1) [d], force chains or not, at `dpi` (None: PICTURE_DPI for a
    picture, FILM_DPI for a film's frames)."""

    colour: str = "speed"
    window: tuple[float, float] | None = None
    forces: bool = False
    dpi: int | None = None


#: the default: coloured by speed, the whole cell, no force chains
SPEED = Look()


def write_frame(run_dir: Path, index: int, out: Path, look: Look = SPEED,
                fmt: str = "png") -> Path:  # fmt: skip
    """Write snapshot `index` of a run as one picture (png or svg) to `out`."""
    if fmt not in ("png", "svg"):
        raise ValueError(f"format must be png or svg, not {fmt!r}")
    fig, _ = draw(read_frame(run_dir, index), look.colour, look.window, forces=look.forces)
    fig.savefig(out, format=fmt, dpi=look.dpi or PICTURE_DPI)
    return Path(out)


def render(run_dir: Path, out_dir: Path, every: int = 1, look: Look = SPEED,
           fmt: str = "png") -> list[Path]:  # fmt: skip
    """Write every `every`-th frame of a run as frame-NNNNN.png (or .svg); returns the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [write_frame(run_dir, k, out_dir / f"frame-{k:05d}.{fmt}", look, fmt)
            for k in range(0, frame_count(run_dir), max(1, every))]  # fmt: skip


def _film_figures(run_dir: Path, indices: list[int], look: Look):
    """The figures of a film's frames, one at a time, all of the first one's size."""
    size = None
    for k in indices:
        fig, _ = draw(read_frame(run_dir, k), look.colour, look.window,
                      8.0 if size is None else size[0], look.forces)  # fmt: skip
        if size is None:
            size = fig.get_size_inches()
        fig.set_size_inches(size)
        yield fig


def write_gif(figures, out: Path, fps: int, dpi: int) -> int:
    """Write figures as an endlessly looping GIF, frame by frame: each is drawn, reduced to
    its own 256-colour palette and appended to the file, so memory holds one frame at a
    time whatever the length. Returns the frames written."""
    from PIL import GifImagePlugin, Image

    duration = round(1000 / fps)
    count = 0
    with open(out, "wb") as fh:
        for fig in figures:
            fig.set_dpi(dpi)
            fig.canvas.draw()
            rgba = fig.canvas.buffer_rgba()
            image = Image.frombuffer("RGBA", (rgba.shape[1], rgba.shape[0]), rgba, "raw",
                                     "RGBA", 0, 1).convert("RGB")  # fmt: skip
            frame = image.quantize(256, method=Image.Quantize.FASTOCTREE)
            if count == 0:
                header, _ = GifImagePlugin.getheader(frame, info={"loop": 0, "duration": duration})
                fh.write(b"".join(header))
            fh.write(b"".join(GifImagePlugin.getdata(frame, duration=duration,
                                                     include_color_table=True)))  # fmt: skip
            count += 1
        fh.write(b";")  # the GIF trailer
    return count


def film(run_dir: Path, out: Path, fps: int = 10, every: int = 1,
         look: Look = SPEED) -> tuple[str, Path]:  # fmt: skip
    """Write a film of the run's frames: .gif (streamed, see write_gif), .mp4 with ffmpeg, or,
    without ffmpeg, a .gif beside the .mp4 asked for. Returns (writer used, path written)."""
    from matplotlib.animation import FFMpegWriter

    out = Path(out)
    if out.suffix not in (".gif", ".mp4"):
        raise ValueError(f"a film is written as .gif or .mp4, not {out.suffix or out.name!r}")
    indices = list(range(0, frame_count(run_dir), max(1, every)))
    if not indices:
        raise ValueError(f"{Path(run_dir).name} has no committed snapshots yet")
    figures = _film_figures(run_dir, indices, look)
    dpi = look.dpi or FILM_DPI
    if out.suffix == ".mp4" and FFMpegWriter.isAvailable():
        first = next(figures)
        writer = FFMpegWriter(fps=fps)
        with writer.saving(first, str(out), dpi):
            writer.grab_frame()
            for fig in figures:
                writer.fig = fig
                writer.grab_frame()
        return "ffmpeg", out
    name = "pillow" if out.suffix == ".gif" else "pillow (no ffmpeg for .mp4)"
    out = out.with_suffix(".gif")  # no ffmpeg here (apt-get install ffmpeg): a GIF instead
    write_gif(figures, out, fps, dpi)
    return name, out
