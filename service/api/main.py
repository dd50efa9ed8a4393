"""The FastAPI application: runs, sweeps, health; OpenAPI at /docs."""
from __future__ import annotations

import gc
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.responses import JSONResponse

from storage.rundir import package_version
from ..settings import Settings, get_settings
from .deps import current_settings
from .routes import health, runs, sweeps


class BodyLimit:
    """ASGI middleware: 413 for request bodies above the settings' max_request_bytes."""

    def __init__(self, app, settings: Settings | None):
        self.app = app
        self.settings = settings

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        limit = (self.settings or get_settings()).max_request_bytes
        headers = dict(scope.get("headers") or [])
        declared = headers.get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > limit:
            return await _too_large(limit)(scope, receive, send)
        seen = 0

        async def counted():
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > limit:
                    raise _BodyTooLarge
            return message

        try:
            return await self.app(scope, counted, send)
        except _BodyTooLarge:
            return await _too_large(limit)(scope, receive, send)


class _BodyTooLarge(Exception):
    pass


def _too_large(limit: int) -> JSONResponse:
    return JSONResponse({"detail": f"request body exceeds {limit} bytes"}, status_code=413)


@asynccontextmanager
async def _lifespan(app: FastAPI):
    # everything imported so far (numpy, h5py, pydantic models) lives as long as the server:
    # moving it out of the collector's reach removes the long full collections that
    # otherwise make the slowest 1 % of status requests several times slower
    gc.collect()
    gc.freeze()
    yield
    gc.unfreeze()


def create_app(settings: Settings | None = None) -> FastAPI:
    """The app; with `settings`, these instead of the environment's (tests, embedding)."""
    app = FastAPI(lifespan=_lifespan, title="SNOFLO", version=package_version(),
                  description="Submit 2-D granular shear-flow runs and sweeps, follow them, "
                              "resume them, fetch S/N and M/S tables.")
    app.include_router(runs.router)
    app.include_router(sweeps.router)
    app.include_router(health.router)
    app.add_middleware(BodyLimit, settings=settings)
    if settings is not None:
        app.dependency_overrides[current_settings] = lambda: settings
    return app


app = create_app()
