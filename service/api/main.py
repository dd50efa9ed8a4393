"""The FastAPI application: runs, sweeps, health; OpenAPI at /docs."""
from __future__ import annotations

from fastapi import FastAPI
from fastapi.responses import JSONResponse

from storage.rundir import package_version
from ..settings import get_settings
from .routes import health, runs, sweeps


class BodyLimit:
    """ASGI middleware: 413 for request bodies above the settings' max_request_bytes."""

    def __init__(self, app, fastapi_app: FastAPI):
        self.app = app
        self.fastapi_app = fastapi_app

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        settings_fn = self.fastapi_app.dependency_overrides.get(get_settings, get_settings)
        limit = settings_fn().max_request_bytes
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


def create_app() -> FastAPI:
    app = FastAPI(title="SNOFLO", version=package_version(),
                  description="Submit 2-D granular shear-flow runs and sweeps, follow them, "
                              "resume them, fetch S/N and M/S tables.")
    app.include_router(runs.router)
    app.include_router(sweeps.router)
    app.include_router(health.router)
    app.add_middleware(BodyLimit, fastapi_app=app)
    return app


app = create_app()
