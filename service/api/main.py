"""The FastAPI application: runs, sweeps, pictures, health; the OpenAPI schema at
/openapi.json (and its pages at /docs with settings.api_docs)."""

from __future__ import annotations

import asyncio
import gc
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.responses import JSONResponse

from snoflo.storage.rundir import package_version

from ..picture_cache import PictureCache
from ..render_pool import RenderPool
from ..settings import Settings, get_settings
from . import errors
from .deps import current_settings
from .routes import frames, health, pages, plots, runs, sweeps


class BodyLimit:
    """ASGI middleware: the whole request body read before the app sees it.

    413 for a body above the settings' max_request_bytes, whether it declares its length or
    comes chunked; 408 for one that does not arrive within body_timeout_seconds. A body
    refused before it was read whole closes the connection, whose unread rest would
    otherwise be taken for the next request.
    """

    def __init__(self, app, settings: Settings | None):
        self.app = app
        self.settings = settings

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        settings = self.settings or get_settings()
        limit = settings.max_request_bytes
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > limit:
            return await _refuse(413, f"request body exceeds {limit} bytes")(scope, receive, send)
        try:
            body, disconnected = await asyncio.wait_for(
                _read_body(receive, limit), settings.body_timeout_seconds
            )
        except _BodyTooLarge as err:
            return await _refuse(413, f"request body exceeds {limit} bytes", close=not err.drained)(
                scope, receive, send
            )
        except TimeoutError:
            return await _refuse(
                408, f"request body not received within {settings.body_timeout_seconds:g} s"
            )(scope, receive, send)
        replayed = False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                if disconnected:
                    return {"type": "http.disconnect"}
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        return await self.app(scope, replay, send)


class _BodyTooLarge(Exception):
    def __init__(self, drained: bool):
        super().__init__()
        self.drained = drained


#: an oversize body is read on (and dropped) up to this many times the limit, so that the
#: client, still sending, gets to read the 413; beyond it the connection is closed
DRAIN_FACTOR = 16


async def _read_body(receive, limit: int) -> tuple[bytes, bool]:
    """(body, client disconnected) of a request; _BodyTooLarge past `limit` bytes."""
    parts: list[bytes] = []
    seen = 0
    while True:
        message = await receive()
        if message["type"] == "http.disconnect":
            if seen > limit:
                raise _BodyTooLarge(drained=False)
            return b"".join(parts), True
        chunk = message.get("body", b"")
        seen += len(chunk)
        more = message.get("more_body", False)
        if seen > limit:
            parts.clear()
            if not more:
                raise _BodyTooLarge(drained=True)
            if seen > DRAIN_FACTOR * limit:
                raise _BodyTooLarge(drained=False)
            continue
        parts.append(chunk)
        if not more:
            return b"".join(parts), False


class AllowedHosts:
    """ASGI middleware: 400 for a request whose Host header names a host not in the
    settings' allowed_hosts ("*" allows any), so that a page of another site cannot reach
    this server through a DNS name rebound onto its address."""

    def __init__(self, app, settings: Settings | None):
        self.app = app
        self.settings = settings

    async def __call__(self, scope, receive, send):
        if scope["type"] == "http":
            allowed = (self.settings or get_settings()).allowed_hosts
            host = host_name(dict(scope.get("headers") or []).get(b"host", b""))
            if "*" not in allowed and host not in allowed:
                shown = host.encode("ascii", "backslashreplace").decode()[:100]
                detail = (f"Host {shown!r} is not one this server answers to "
                          "(settings: allowed_hosts)")  # fmt: skip
                return await _refuse(400, detail)(scope, receive, send)
        return await self.app(scope, receive, send)


def host_name(header: bytes) -> str:
    """The host of a Host header, without its port, lower case ('[::1]:80' -> '::1')."""
    text = header.decode("latin-1").strip().lower()
    if text.startswith("["):
        return text[1 : text.find("]")] if "]" in text else text
    return text.rpartition(":")[0] if text.count(":") == 1 else text


def _refuse(code: int, detail: str, close: bool = True) -> JSONResponse:
    return JSONResponse(
        {"detail": detail}, status_code=code, headers={"connection": "close"} if close else None
    )


@asynccontextmanager
async def _lifespan(app: FastAPI):
    # everything imported so far (numpy, h5py, pydantic models) lives as long as the server:
    # moving it out of the collector's reach removes the long full collections that
    # otherwise make the slowest 1 % of status requests several times slower
    gc.collect()
    gc.freeze()
    app.state.renders.start()
    try:
        yield
    finally:
        gc.unfreeze()
        app.state.renders.close()


def create_app(settings: Settings | None = None) -> FastAPI:
    """The app; with `settings`, these instead of the environment's (tests, embedding)."""
    chosen = settings or get_settings()
    app = FastAPI(
        lifespan=_lifespan,
        # the documentation pages load their scripts from a CDN: off unless asked for
        docs_url="/docs" if chosen.api_docs else None,
        redoc_url="/redoc" if chosen.api_docs else None,
        title="SNOFLO",
        version=package_version(),
        description="Submit 2-D granular shear-flow runs and sweeps, follow them, "
        "resume them, fetch S/N and M/S tables.",
    )
    app.include_router(runs.router)
    app.include_router(frames.router)
    app.include_router(sweeps.router)
    app.include_router(plots.router)
    app.include_router(health.router)
    pages.install(app)
    app.state.renders = RenderPool(
        chosen.render_workers,
        chosen.render_queue,
        chosen.render_timeout_seconds,
        chosen.render_memory_bytes,
    )
    app.state.pictures = PictureCache(chosen.data_dir / "runs", chosen.picture_cache_bytes)
    app.add_middleware(BodyLimit, settings=settings)
    app.add_middleware(AllowedHosts, settings=settings)
    errors.install(app)
    if settings is not None:
        app.dependency_overrides[current_settings] = lambda: settings
    return app


app = create_app()
