"""The web page at / and its static files at /static (no CDN: everything is in the package),
and what the page builds itself from: the config's JSON Schema, the quantities a run
reports (labels, units) and the statuses of a run."""

from __future__ import annotations

from importlib import resources

from fastapi import APIRouter, FastAPI
from fastapi.responses import HTMLResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

from snoflo.solver.config import RunConfig
from snoflo.solver.outputs import QUANTITIES

from ...jobs import CANCELLABLE, RESUMABLE, JobStatus
from ..schemas import QuantitiesPublic, QuantityPublic, StatusesPublic

router = APIRouter()

#: the page loads nothing from elsewhere and runs no inline script
CSP = (
    "default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'; "
    "object-src 'none'; base-uri 'none'; frame-ancestors 'none'; form-action 'self'"
)


#: sent with the page and with every static file
HEADERS = {"content-security-policy": CSP, "x-content-type-options": "nosniff",
           "cache-control": "no-cache"}  # fmt: skip


class _StaticFiles(StaticFiles):
    """The package's static files, with the page's headers."""

    async def get_response(self, path: str, scope) -> Response:
        response = await super().get_response(path, scope)
        response.headers.update(HEADERS)
        return response


def _static():
    return resources.files("snoflo.service.web").joinpath("static")


@router.get("/", response_class=HTMLResponse, include_in_schema=False)
def index() -> HTMLResponse:
    """The page: runs, sweeps and a submit form, all from the JSON API."""
    html = _static().joinpath("index.html").read_text(encoding="utf-8")
    return HTMLResponse(html, headers=HEADERS)


@router.get("/config/schema", tags=["runs"])
def config_schema() -> JSONResponse:
    """The JSON Schema of a run config: sections, fields, bounds, defaults, units in the
    descriptions (the page's submit form is generated from it)."""
    return JSONResponse(RunConfig.model_json_schema())


@router.get("/quantities", response_model=QuantitiesPublic, tags=["runs"])
def quantities() -> QuantitiesPublic:
    """Every quantity a run reports (interval rows, profiles, summaries): name, label, unit,
    kind and meaning, in output order."""
    return QuantitiesPublic(
        quantities=[QuantityPublic(**q._asdict(), axis_label=q.axis_label) for q in QUANTITIES]
    )


@router.get("/statuses", response_model=StatusesPublic, tags=["runs"])
def statuses() -> StatusesPublic:
    """A run's statuses, and those from which it can be resumed or cancelled."""
    ordered = [s.value for s in JobStatus]
    return StatusesPublic(
        statuses=ordered,
        resumable=[s for s in ordered if s in RESUMABLE],
        cancellable=[s for s in ordered if s in CANCELLABLE],
    )


def install(app: FastAPI) -> None:
    """The page's routes and its static files on `app`."""
    app.include_router(router)
    app.mount("/static", _StaticFiles(packages=[("snoflo.service.web", "static")]), name="static")
