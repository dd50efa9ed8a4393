"""/runs: submit, list, inspect, summarise, resume, cancel, download."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter, HTTPException, Query, Response, status
from fastapi.responses import FileResponse, PlainTextResponse

from snoflo.solver.config import RunConfig, canonical_json
from snoflo.solver.sections import one_line
from snoflo.solver.summary import to_csv, to_json
from snoflo.storage.results import RESULTS_NAME
from snoflo.storage.summary import load_summary

from ...jobs import RESUMABLE, JobStatus, config_from_row
from ...registry import QueueFull, Submission
from ..bodies import RunConfigBody
from ..convert import admit, admit_origin, queue_full, run_public
from ..deps import Mutating, RegistryDep, RunId, SettingsDep
from ..errors import unprocessable
from ..schemas import ResumeRequest, RunCreated, RunPublic, RunsPublic

router = APIRouter(prefix="/runs", tags=["runs"])


def _row(registry, run_id: str) -> dict:
    row = registry.get(run_id)
    if row is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, f"no run {run_id}")
    return row


@router.post(
    "", status_code=status.HTTP_201_CREATED, response_model=RunCreated, dependencies=Mutating
)
def submit_run(
    config: RunConfigBody,
    registry: RegistryDep,
    settings: SettingsDep,
    response: Response,
    force: bool = False,
) -> RunCreated:
    """Queue a run; the same config returns the existing run (200) unless `force`.

    The response carries the run's estimate: wall time, memory and output; a config whose
    estimate passes the service's caps is refused (422) with it."""
    cost = admit(config, settings)
    admit_origin(config, registry)
    try:
        row, created = registry.submit(
            Submission(canonical_json(config), config.content_hash(), config.run.duration),
            settings.max_attempts,
            force,
            max_queued=settings.max_queued,
        )
    except QueueFull as err:
        raise queue_full(err) from None
    if not created:
        response.status_code = status.HTTP_200_OK
    return RunCreated(id=row["id"], status=row["status"], created=created, estimate=cost)


@router.get("", response_model=RunsPublic)
def list_runs(
    registry: RegistryDep,
    status_: JobStatus | None = Query(None, alias="status"),
    limit: int = Query(1000, ge=1, le=10000),
    offset: int = Query(0, ge=0, le=10**9),
    order: Literal["asc", "desc"] = Query("asc", description="desc: the newest first"),
) -> RunsPublic:
    """Runs in submission order (or the newest first), optionally of one status."""
    rows = registry.list(status_.value if status_ else None, limit, offset, order == "desc")
    return RunsPublic(data=[run_public(r) for r in rows], count=len(rows))


@router.get("/{run_id}", response_model=RunPublic)
async def get_run(run_id: RunId, registry: RegistryDep) -> RunPublic:
    """Status, progress, simulated time, steps/s, ETA, attempts and error of a run."""
    # an indexed SQLite read from the page cache (~50 us): cheaper on the loop than a thread hop
    return run_public(_row(registry, run_id))


@router.get("/{run_id}/config", response_model=RunConfig)
def get_config(run_id: RunId, registry: RegistryDep) -> Response:
    """The run's config, every field filled (as resumed, if a resume extended it)."""
    config = config_from_row(_row(registry, run_id))
    return Response(canonical_json(config), media_type="application/json")


@router.get("/{run_id}/summary", responses={200: {"content": {"text/csv": {}}}})
def get_summary(
    run_id: RunId, registry: RegistryDep, format: Literal["json", "csv"] = "json"
) -> Response:
    """Per-interval measurements, their mean and uncertainty (completed intervals so far)."""
    _row(registry, run_id)
    try:
        summary = load_summary(registry.run_dir(run_id))
    except FileNotFoundError:
        raise HTTPException(
            status.HTTP_409_CONFLICT, "the run has not written results yet"
        ) from None
    if format == "csv":
        return PlainTextResponse(to_csv(summary), media_type="text/csv")
    return Response(to_json(summary), media_type="application/json")


@router.get(
    "/{run_id}/result",
    response_class=FileResponse,
    responses={200: {"content": {"application/x-hdf5": {}}}},
)
def get_result(run_id: RunId, registry: RegistryDep) -> FileResponse:
    """The run's results.h5."""
    _row(registry, run_id)
    path = registry.run_dir(run_id) / RESULTS_NAME
    if not path.exists():
        raise HTTPException(status.HTTP_409_CONFLICT, "the run has not written results yet")
    return FileResponse(path, media_type="application/x-hdf5", filename=f"{run_id}.h5")


@router.post("/{run_id}/resume", response_model=RunPublic, dependencies=Mutating)
def resume_run(
    run_id: RunId, registry: RegistryDep, settings: SettingsDep, body: ResumeRequest | None = None
) -> RunPublic:
    """Continue a failed, cancelled or finished run from its checkpoint, optionally longer."""
    row = _row(registry, run_id)
    if JobStatus(row["status"]) not in RESUMABLE:
        raise HTTPException(
            status.HTTP_409_CONFLICT,
            f"run is {row['status']}; only failed, cancelled or completed runs resume",
        )
    config = config_from_row(row)
    if body is not None and body.duration is not None:
        if body.duration < config.run.duration:
            raise unprocessable(
                ["body", "duration"],
                f"duration {body.duration:g} s is shorter than the run's {config.run.duration:g} s",
            )
        try:
            config = config.with_duration(body.duration)
        except ValueError as err:
            raise unprocessable(["body", "duration"], one_line(err)) from None
        admit(config, settings)
    try:
        resumed = registry.resume(
            run_id,
            canonical_json(config),
            config.content_hash(),
            config.run.duration,
            max_queued=settings.max_queued,
        )
    except QueueFull as err:
        raise queue_full(err) from None
    if resumed is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, "no such run")
    return run_public(resumed)


@router.post("/{run_id}/cancel", response_model=RunPublic, dependencies=Mutating)
def cancel_run(run_id: RunId, registry: RegistryDep) -> RunPublic:
    """Cancel a queued run, or stop a running one at its next progress report."""
    _row(registry, run_id)
    row = registry.cancel(run_id)
    if row is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, "no such run")
    return run_public(row)
