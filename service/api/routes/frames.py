"""/runs/{id}/frames and /runs/{id}/film.gif: pictures of a run's snapshots, rendered on
demand in the render processes (service.render_pool) and kept in service.picture_cache.

What a picture will cost is known before it is drawn: its pixels (a film's: frames x
pixels) are checked against the settings' budgets, and a request beyond them is refused
with the figure named. These handlers are coroutines: a request waiting for a render holds
no thread, so /health and the JSON routes never wait behind pictures.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, HTTPException, Query, Request, status
from fastapi import Path as PathParam
from fastapi.responses import FileResponse
from starlette.concurrency import run_in_threadpool

from snoflo.storage.trajectory import TRAJECTORY_NAME

from ...picture_cache import PictureCache
from ...render import (
    FILM_DPI,
    PICTURE_DPI,
    Look,
    Snapshots,
    SnapshotsBusy,
    figure_inches,
    figure_pixels,
    frame_times,
    snapshots,
)
from ...render_pool import Busy, RenderFailed, RenderPool
from ..deps import RegistryDep, RunId, SettingsDep
from ..errors import unprocessable
from ..schemas import FilmQuery, FramePublic, FramesPublic, PictureQuery

router = APIRouter(prefix="/runs", tags=["pictures"])

#: the most frames one film may hold (a GIF of more is too large to serve)
MAX_FILM_FRAMES = 500
MEDIA = {"png": "image/png", "svg": "image/svg+xml", "gif": "image/gif"}


def _run_dir(registry, run_id: str) -> Path:
    if registry.get(run_id) is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no run {run_id}")
    run_dir = registry.run_dir(run_id)
    if not (run_dir / TRAJECTORY_NAME).exists():
        raise HTTPException(
            status.HTTP_404_NOT_FOUND,
            f"run {run_id} has no snapshots: submit it with run.snapshot_every set",
        )
    return run_dir


def _busy(err: Exception, retry_after: int = 1) -> HTTPException:
    return HTTPException(status.HTTP_503_SERVICE_UNAVAILABLE, str(err),
                         headers={"Retry-After": str(retry_after)})  # fmt: skip


async def _inspect(registry, run_id: str, index: int = 0) -> tuple[Path, Snapshots]:
    """The run's directory and what its snapshot file holds (off the event loop)."""

    def look() -> tuple[Path, Snapshots]:
        run_dir = _run_dir(registry, run_id)
        return run_dir, snapshots(run_dir, index)

    try:
        return await run_in_threadpool(look)
    except SnapshotsBusy as err:
        raise _busy(err) from None


def _state(request: Request) -> tuple[RenderPool, PictureCache]:
    return request.app.state.renders, request.app.state.pictures


async def _cached(request: Request, path: Path, task: str, replaces: str | None = None,
                  **kwargs) -> None:  # fmt: skip
    """Make sure `path` is in the cache: drawn by render `task` if it is not."""
    renders, cache = _state(request)
    if cache.hit(path):
        return
    try:
        await renders.render(path, task, **kwargs)
    except Busy as err:
        raise _busy(err, err.retry_after) from None
    except RenderFailed as err:
        raise HTTPException(status.HTTP_503_SERVICE_UNAVAILABLE, str(err)) from None
    cache.added(path, replaces)


def _over_budget(what: str, pixels: tuple[int, int] | None, count: int, limit: float) -> str | None:
    """The reason a render of `count` pictures of `pixels` exceeds `limit` pixels, or None."""
    if pixels is None:
        return f"{what} would have no finite size: widen the crop"
    total = count * pixels[0] * pixels[1]
    if total <= limit:
        return None
    size = f"{pixels[0]} x {pixels[1]} px" + (f" x {count} frames" if count > 1 else "")
    return f"{what} of {size} = {total:.3g} px exceeds the limit of {limit:.3g} px"


@router.get("/{run_id}/frames", response_model=FramesPublic)
def list_frames(run_id: RunId, registry: RegistryDep) -> FramesPublic:
    """The run's snapshots (index, time); while it runs the list grows."""
    try:
        times = frame_times(_run_dir(registry, run_id))
    except SnapshotsBusy as err:
        raise _busy(err) from None
    frames = [FramePublic(index=k, time=t) for k, t in enumerate(times)]
    return FramesPublic(count=len(times), frames=frames)


@router.get(
    "/{run_id}/frames/{name}",
    response_class=FileResponse,
    responses={200: {"content": {"image/png": {}, "image/svg+xml": {}}}},
)
async def get_frame(
    request: Request,
    run_id: RunId,
    registry: RegistryDep,
    settings: SettingsDep,
    query: Annotated[PictureQuery, Query()],
    name: str = PathParam(
        pattern=r"^(\d{1,9}|latest)\.(png|svg)$",
        description="K.png, K.svg, latest.png or latest.svg",
    ),  # fmt: skip
) -> FileResponse:
    """Snapshot K (or the newest) as a picture of the field, optionally cropped in x."""
    window, color, forces = query.window, query.color, query.forces
    stem, fmt = name.split(".")
    run_dir, shots = await _inspect(registry, run_id, -1 if stem == "latest" else int(stem))
    k = shots.count - 1 if stem == "latest" else int(stem)
    if not 0 <= k < shots.count:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"run {run_id} has {shots.count} snapshots")
    if forces and (shots.contacts_from is None or k < shots.contacts_from):
        raise HTTPException(status.HTTP_409_CONFLICT,
                            f"snapshot {k} was written without contact forces")  # fmt: skip
    inches = figure_inches(shots.period, shots.y_top, shots.d, window)
    refused = _over_budget("the picture", figure_pixels(inches, PICTURE_DPI), 1,
                           settings.max_picture_pixels)  # fmt: skip
    if refused:
        raise unprocessable(["query", "x1"] if window else ["path", "name"], refused)
    crop = f"-x{window[0]!r}-{window[1]!r}" if window else ""  # exact: crops never share a file
    picture = f"frame-{k:05d}-{color}{'-forces' if forces else ''}{crop}.{fmt}"
    path = PictureCache.path(run_dir, picture)
    await _cached(request, path, "frame", run_dir=str(run_dir), index=k,
                  look=Look(color, window, forces), fmt=fmt)  # fmt: skip
    return FileResponse(path, media_type=MEDIA[fmt])


@router.get("/{run_id}/film.gif", response_class=FileResponse,
            responses={200: {"content": {"image/gif": {}}}})  # fmt: skip
async def get_film(
    request: Request,
    run_id: RunId,
    registry: RegistryDep,
    settings: SettingsDep,
    query: Annotated[FilmQuery, Query()],
) -> FileResponse:
    """A GIF of the snapshots taken so far (of a running run: its newest film replaces the
    one before)."""
    color, every, fps = query.color, query.every, query.fps
    run_dir, shots = await _inspect(registry, run_id)
    if shots.count == 0:
        raise HTTPException(status.HTTP_409_CONFLICT,
                            f"run {run_id} has no committed snapshots yet")  # fmt: skip
    frames = -(-shots.count // every)
    if frames > MAX_FILM_FRAMES:
        fits = -(-shots.count // MAX_FILM_FRAMES)
        msg = f"{shots.count} snapshots give {frames} frames, more than {MAX_FILM_FRAMES}"
        raise unprocessable(["query", "every"], f"{msg}: ask for every >= {fits}")
    inches = figure_inches(shots.period, shots.y_top, shots.d)
    refused = _over_budget("the film", figure_pixels(inches, FILM_DPI), frames,
                           settings.max_film_pixels)  # fmt: skip
    if refused:
        raise unprocessable(["query", "every"], refused + ": ask for a larger every")
    key = f"{color}-{every}-{fps}"
    path = PictureCache.path(run_dir, f"film-{shots.count}-{key}.gif")
    await _cached(request, path, "film", replaces=f"film-*-{key}.gif", run_dir=run_dir,
                  fps=fps, every=every, look=Look(color))  # fmt: skip
    return FileResponse(path, media_type=MEDIA["gif"], filename=f"{run_id}.gif")
