"""The web page at / and its static files at /static (no CDN: everything is in the package),
and the config's JSON Schema the page builds its form from."""

from __future__ import annotations

from importlib import resources

from fastapi import APIRouter, FastAPI
from fastapi.responses import HTMLResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

from snoflo.solver.config import RunConfig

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


def install(app: FastAPI) -> None:
    """The page's routes and its static files on `app`."""
    app.include_router(router)
    app.mount("/static", _StaticFiles(packages=[("snoflo.service.web", "static")]), name="static")
