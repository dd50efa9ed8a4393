"""`snoflo serve`: the API (uvicorn) and N worker processes on one data directory."""

from __future__ import annotations

import math
import signal
import socket
import threading
import time
from pathlib import Path

import uvicorn

from .settings import Settings
from .supervisor import WorkerPool

#: how long a stopping server waits for the requests in flight [s]
GRACEFUL_STOP_SECONDS = 3


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


class Service:
    """API server plus worker pool; `start()` in the background or `serve_forever()`."""

    def __init__(self, settings: Settings, host: str = "127.0.0.1", port: int = 8000):
        self.host, self.port = host, port
        if settings.executor == "dask":
            if not settings.scheduler:
                raise ValueError(
                    "--executor dask needs --scheduler tcp://HOST:PORT (or SNOFLO_SCHEDULER)"
                )
            from .dask_executor import DaskDispatcher

            self.pool: DaskDispatcher | WorkerPool = DaskDispatcher(
                Path(settings.data_dir), settings.scheduler, settings
            )
        else:
            self.pool = WorkerPool(settings)
        from .api.main import create_app
        from .connections import with_header_deadline

        self.server = uvicorn.Server(
            uvicorn.Config(
                create_app(settings),
                host=host,
                port=port,
                log_level="warning",
                http=with_header_deadline(settings.header_timeout_seconds),
                limit_concurrency=settings.max_connections,
                timeout_keep_alive=math.ceil(settings.keep_alive_seconds),
                h11_max_incomplete_event_size=64 * 1024,
                # a stop waits this long for requests in flight (a picture being drawn),
                # then ends them; the render processes are killed with the app
                timeout_graceful_shutdown=GRACEFUL_STOP_SECONDS,
            )
        )
        self.thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    def serve_forever(self) -> None:
        """Run until SIGINT/SIGTERM (uvicorn's handlers), then stop the workers."""
        # uvicorn re-raises the signal that stopped it once it has restored the previous
        # handlers; with the default ones the process would die before stopping its workers
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: None)
        self.pool.start()
        try:
            self.server.run()
        finally:
            self.pool.stop()

    def start(self, timeout: float = 30.0) -> None:
        """Start workers and the API in a background thread; wait until it accepts requests."""
        self.pool.start()
        self.thread = threading.Thread(target=self.server.run, name="snoflo-api", daemon=True)
        self.thread.start()
        deadline = time.time() + timeout
        while not self.server.started:
            if time.time() > deadline or not self.thread.is_alive():
                self.stop()
                raise RuntimeError(f"the API did not start on {self.url}")
            time.sleep(0.05)

    def stop(self) -> None:
        self.server.should_exit = True
        if self.thread is not None:
            self.thread.join(timeout=10)
        self.pool.stop()
