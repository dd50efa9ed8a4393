"""/health: are workers alive, how deep is the queue."""

from __future__ import annotations

from fastapi import APIRouter

from ..deps import RegistryDep, SettingsDep
from ..schemas import Health, WorkerPublic

router = APIRouter(tags=["health"])


@router.get("/health", response_model=Health)
def health(registry: RegistryDep, settings: SettingsDep) -> Health:
    """Workers seen within three heartbeats, queued and running runs."""
    alive = registry.workers_alive(3 * settings.heartbeat_seconds + settings.poll_seconds)
    queued = registry.count("queued")
    running = registry.count("running")
    ok = "ok" if alive or not (queued or running) else "no workers"
    return Health(
        status=ok,
        workers_alive=len(alive),
        workers=[WorkerPublic(**w) for w in alive],
        queue_depth=queued,
        running=running,
    )
