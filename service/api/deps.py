"""Dependencies of the routes: settings, registry, authorisation, run lookup.

They are coroutines on purpose: FastAPI would run plain functions in its thread pool, one
hop per dependency per request, which dominates a status request's latency under load.
"""

from __future__ import annotations

import secrets
from functools import lru_cache
from pathlib import Path as PathLib
from typing import Annotated

from fastapi import Depends, Header, HTTPException, Path, status

from ..registry import Registry
from ..settings import Settings, get_settings


async def current_settings() -> Settings:
    """The app's settings (create_app(settings) overrides this dependency)."""
    return get_settings()


SettingsDep = Annotated[Settings, Depends(current_settings)]

RUN_ID = r"^[0-9a-f]{32}$"
RunId = Annotated[str, Path(pattern=RUN_ID, description="opaque run id (32 hex digits)")]
SweepId = Annotated[str, Path(pattern=RUN_ID, description="opaque sweep id (32 hex digits)")]


@lru_cache(maxsize=8)
def _registry_for(data_dir: str) -> Registry:
    return Registry(PathLib(data_dir))


async def get_registry(settings: SettingsDep) -> Registry:
    """The registry under the settings' data directory."""
    return _registry_for(str(settings.data_dir))


RegistryDep = Annotated[Registry, Depends(get_registry)]


async def require_token(
    settings: SettingsDep, authorization: Annotated[str | None, Header()] = None
) -> None:
    """With SNOFLO_TOKEN set, mutating endpoints need `Authorization: Bearer <token>`
    (the scheme name in any case, RFC 9110 section 11.1)."""
    if settings.token is None:
        return
    scheme, _, given = (authorization or "").strip().partition(" ")
    if scheme.lower() != "bearer" or not secrets.compare_digest(
        given.strip().encode("utf-8", "surrogateescape"), settings.token.encode()
    ):
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            "missing or wrong bearer token",
            headers={"WWW-Authenticate": "Bearer"},
        )


Mutating = [Depends(require_token)]
