"""/runs/{id}/frames and /runs/{id}/film.gif: pictures of a run's snapshots, rendered on
demand and cached in the run directory's pictures/ folder."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Literal

from fastapi import APIRouter, HTTPException, Query, status
from fastapi import Path as PathParam
from fastapi.responses import FileResponse

from snoflo.storage.atomic import atomic_path
from snoflo.storage.trajectory import TRAJECTORY_NAME

from ..deps import RegistryDep, RunId
from ..schemas import FramePublic, FramesPublic

router = APIRouter(prefix="/runs", tags=["pictures"])

PICTURES = "pictures"
#: the most frames one film may hold (a GIF of more is too large to serve)
MAX_FILM_FRAMES = 500
MEDIA = {"png": "image/png", "svg": "image/svg+xml", "gif": "image/gif"}
Colour = Literal["speed", "height", "none"]
_RENDERING = threading.Lock()  # one render at a time: each takes a core for up to seconds


def _snapshots(registry, run_id: str) -> Path:
    row = registry.get(run_id)
    if row is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no run {run_id}")
    run_dir = registry.run_dir(run_id)
    if not (run_dir / TRAJECTORY_NAME).exists():
        raise HTTPException(
            status.HTTP_404_NOT_FOUND,
            f"run {run_id} has no snapshots: submit it with run.snapshot_every set",
        )
    return run_dir


def _cached(path: Path, make) -> Path:
    """`path`, rendered by make(tmp_path) first if it is not there yet."""
    if not path.exists():
        with _RENDERING:
            if not path.exists():
                path.parent.mkdir(exist_ok=True)
                with atomic_path(path) as tmp:
                    make(tmp)
    return path


@router.get("/{run_id}/frames", response_model=FramesPublic)
def list_frames(run_id: RunId, registry: RegistryDep) -> FramesPublic:
    """The run's snapshots (index, time); while it runs the list grows."""
    from ...render import frame_times

    times = frame_times(_snapshots(registry, run_id))
    frames = [FramePublic(index=k, time=t) for k, t in enumerate(times)]
    return FramesPublic(count=len(times), frames=frames)


@router.get(
    "/{run_id}/frames/{name}",
    response_class=FileResponse,
    responses={200: {"content": {"image/png": {}, "image/svg+xml": {}}}},
)
def get_frame(
    run_id: RunId,
    registry: RegistryDep,
    name: str = PathParam(
        pattern=r"^(\d{1,9}|latest)\.(png|svg)$",
        description="K.png, K.svg, latest.png or latest.svg",
    ),  # fmt: skip
    color: Colour = "speed",
    forces: bool = Query(False, description="draw the force chains"),
    x0: float | None = Query(None, ge=-1e6, le=1e6, description="crop: left edge [d] (with x1)"),
    x1: float | None = Query(None, ge=-1e6, le=1e6, description="crop: right edge [d]"),
) -> FileResponse:
    """Snapshot K (or the newest) as a picture of the field, optionally cropped in x."""
    from ...render import draw, frame_count, read_frame

    if (x0 is None) != (x1 is None) or (x0 is not None and x1 is not None and not x0 < x1):
        raise HTTPException(422, [{"loc": ["query", "x0"], "type": "value_error",
                                   "msg": "a crop needs both x0 < x1 [d]"}])  # fmt: skip
    window = (x0, x1) if x0 is not None and x1 is not None else None
    run_dir = _snapshots(registry, run_id)
    stem, fmt = name.split(".")
    count = frame_count(run_dir)
    k = count - 1 if stem == "latest" else int(stem)
    if not 0 <= k < count:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"run {run_id} has {count} snapshots")
    crop = f"-x{x0:g}-{x1:g}" if window else ""
    path = run_dir / PICTURES / f"frame-{k:05d}-{color}{'-forces' if forces else ''}{crop}.{fmt}"

    def make(tmp: Path) -> None:  # only on a cache miss: the snapshot is read here
        frame = read_frame(run_dir, k)
        if forces and frame.contacts is None:
            raise HTTPException(status.HTTP_409_CONFLICT,
                                f"snapshot {k} was written without contact forces")  # fmt: skip
        draw(frame, color, window, forces=forces)[0].savefig(tmp, format=fmt, dpi=110)

    _cached(path, make)
    return FileResponse(path, media_type=MEDIA[fmt])


@router.get("/{run_id}/film.gif", response_class=FileResponse,
            responses={200: {"content": {"image/gif": {}}}})  # fmt: skip
def get_film(
    run_id: RunId,
    registry: RegistryDep,
    color: Colour = "speed",
    every: int = Query(1, ge=1, le=10**6, description="every K-th snapshot"),
    fps: int = Query(10, ge=1, le=50, description="frames per second"),
) -> FileResponse:
    """A GIF of the snapshots taken so far."""
    from ...render import film, frame_count

    run_dir = _snapshots(registry, run_id)
    count = frame_count(run_dir)
    frames = -(-count // every)
    if frames > MAX_FILM_FRAMES:
        raise HTTPException(
            422,
            [{"loc": ["query", "every"], "type": "value_error",
              "msg": f"{count} snapshots give {frames} frames, more than {MAX_FILM_FRAMES}: "
                     f"ask for every >= {-(-count // MAX_FILM_FRAMES)}"}],
        )  # fmt: skip
    path = run_dir / PICTURES / f"film-{count}-{color}-{every}-{fps}.gif"

    def make(tmp: Path) -> None:
        film(run_dir, tmp.with_suffix(".gif"), fps, every, color)  # written with Pillow
        tmp.with_suffix(".gif").replace(tmp)

    _cached(path, make)
    return FileResponse(path, media_type=MEDIA["gif"], filename=f"{run_id}.gif")
