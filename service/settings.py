"""Service settings, from SNOFLO_* environment variables (or a .env file) with defaults."""

from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict


class Settings(BaseSettings):
    """Everything the API and the workers share. Times in seconds."""

    model_config = SettingsConfigDict(env_prefix="SNOFLO_", env_file=".env", extra="ignore")

    data_dir: Path = Field(Path("snoflo-data"), description="registry and run directories")
    workers: int = Field(
        default_factory=lambda: os.cpu_count() or 1,
        ge=1,
        description="worker processes started by `snoflo serve`",
    )
    lease_seconds: float = Field(
        10.0,
        gt=0,
        description="a job's lease; a lost worker's job "
        "is reclaimed this long after its last heartbeat",
    )
    heartbeat_seconds: float = Field(1.0, gt=0, description="between progress reports")
    poll_seconds: float = Field(0.2, gt=0, description="idle worker's wait between claims")
    max_attempts: int = Field(3, ge=1, description="starts of one run before it is failed")
    worker_nice: int = Field(
        19,
        ge=0,
        le=19,
        description="niceness of worker processes: the API answers first when cores are busy",
    )
    max_disks: int = Field(100_000, ge=1, description="largest scene accepted")
    max_steps: float = Field(1e10, gt=0, description="largest duration / dt accepted")
    max_duration: float = Field(1000.0, gt=0, description="longest simulated time accepted [s]")
    max_wall_seconds: float = Field(
        7 * 86400.0,
        gt=0,
        description="largest estimated wall time "
        "of one submission (a run, or a sweep's runs together)",
    )
    max_output_bytes: float = Field(
        20e9,
        gt=0,
        description="largest estimated output of one "
        "submission: results, checkpoints, snapshots [bytes]",
    )
    max_queued: int = Field(
        10_000, ge=1, description="queued runs beyond which submits are refused"
    )
    max_sweep_runs: int = Field(1000, ge=1, description="largest sweep accepted")
    max_request_bytes: int = Field(1_000_000, ge=1024, description="largest request body")
    max_connections: int = Field(
        256, ge=1, description="open connections beyond which the server answers 503"
    )
    header_timeout_seconds: float = Field(
        10.0,
        gt=0,
        description="a request's headers must "
        "arrive within this time of its first byte (or of "
        "the connection), else the connection is closed",
    )
    body_timeout_seconds: float = Field(
        30.0, gt=0, description="a request body must arrive within this time, else 408"
    )
    keep_alive_seconds: float = Field(
        5.0, gt=0, description="idle keep-alive connections are closed after this time"
    )
    render_workers: int = Field(1, ge=1, le=16, description="processes drawing pictures")
    render_queue: int = Field(
        8, ge=0, description="pictures waiting for a render process beyond which 503 is answered"
    )
    render_timeout_seconds: float = Field(300.0, gt=0, description="longest one render may take")
    render_memory_bytes: int = Field(
        2 * 2**30, ge=256 * 2**20, description="address space of a render process [bytes]"
    )
    max_picture_pixels: int = Field(
        8_000_000, ge=10_000, description="largest picture drawn (width x height) [px]"
    )
    max_film_pixels: float = Field(
        4e8, ge=1e5, description="largest film drawn (frames x width x height) [px]"
    )
    picture_cache_bytes: int = Field(
        512 * 2**20, ge=2**20, description="rendered pictures kept, all runs together [bytes]"
    )
    token: str | None = Field(None, description="bearer token required on mutating endpoints")
    allowed_hosts: Annotated[list[str], NoDecode] = Field(
        ["localhost", "127.0.0.1", "::1"],
        description="names the Host header may give (without port); '*' allows any. In the "
        "environment comma-separated or a JSON list: SNOFLO_ALLOWED_HOSTS=snoflo.example.org",
    )
    api_docs: bool = Field(
        False, description="serve /docs and /redoc (their pages load scripts from a CDN)"
    )
    executor: Literal["local", "dask"] = Field(
        "local", description="local worker processes, or a dask.distributed cluster"
    )
    scheduler: str | None = Field(None, description="Dask scheduler address, tcp://HOST:PORT")

    @field_validator("allowed_hosts", mode="before")
    @classmethod
    def _host_list(cls, value: Any) -> Any:
        """A JSON list, or names separated by commas, as the environment gives them."""
        if isinstance(value, str):
            text = value.strip()
            if text.startswith("["):
                return json.loads(text)
            return [name.strip() for name in text.split(",") if name.strip()]
        return value


def settings_env(settings: Settings) -> dict[str, str]:
    """The SNOFLO_* environment that gives a process (a worker) these settings."""
    env = {}
    for name, value in settings.model_dump(mode="json").items():
        if value is None:
            continue
        text = json.dumps(value) if isinstance(value, (list, dict, bool)) else str(value)
        env[f"SNOFLO_{name.upper()}"] = text
    return env


@lru_cache
def get_settings() -> Settings:
    """The process's settings (tests override this dependency)."""
    return Settings()
