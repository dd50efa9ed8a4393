"""Running the queue on a dask.distributed cluster (optional extra `snoflo[dask]`).

The dispatcher, inside `snoflo serve --executor dask`, claims queued runs from the registry
and submits each as a Dask task; the task runs the same job code as a local worker
(`executor.run_leased`: heartbeats, chunks between checkpoints, outcome) against the data
directory that the service and every Dask worker share. When a Dask worker dies (or its
Slurm job reaches its wall-time) the scheduler runs the task again on another worker, which
resumes the run from its newest checkpoint under the same lease; if the scheduler gives up
(KilledWorker) the run fails with that reason, and a run whose lease expires meanwhile goes
back to the queue as with local workers.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import uuid
from pathlib import Path

from .executor import run_leased
from .jobs import JobStatus
from .registry import Registry, Report
from .settings import Settings

log = logging.getLogger("snoflo.dask")


def dask_task(run_id: str, data_dir: str, owner: str, settings_json: str) -> str:
    """One run on a Dask worker; returns its final status (or why it stopped)."""
    settings = Settings.model_validate_json(settings_json)
    registry = Registry(Path(data_dir))
    row = registry.get(run_id)
    if row is None:
        return "run gone"
    ours, _ = registry.heartbeat(run_id, owner, settings.lease_seconds, Report(row["sim_time"]))
    if not ours:  # reclaimed meanwhile: another task owns the run now
        return "lease lost"
    return run_leased(registry, settings, owner, row, threading.Event())


class DaskDispatcher:
    """Feeds queued runs to a Dask cluster, as many at a time as it has worker threads."""

    def __init__(self, data_dir: Path, scheduler: str, settings: Settings):
        from distributed import Client

        self.data_dir = Path(data_dir)
        self.settings = settings.model_copy(update={"data_dir": self.data_dir})
        self.client = Client(scheduler, set_as_default=False, timeout=30)
        self.registry = Registry(self.data_dir)
        self.prefix = f"dask:{socket.gethostname()}:{os.getpid()}"
        self.inflight: dict[str, tuple] = {}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        self._thread = threading.Thread(target=self._loop, name="snoflo-dask", daemon=True)
        self._thread.start()

    def _capacity(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def _announce_workers(self) -> None:
        for address, info in self.client.scheduler_info().get("workers", {}).items():
            self.registry.worker_seen(f"dask-worker:{address}", info.get("pid"), None)

    def _collect(self) -> None:
        for run_id, (future, owner) in list(self.inflight.items()):
            if not future.done():
                continue
            del self.inflight[run_id]
            if future.status == "error":
                err = future.exception()
                log.error("run %s: dask task failed: %r", run_id, err)
                self.registry.finish(
                    run_id,
                    owner,
                    JobStatus.failed,
                    f"internal error: the Dask task failed ({type(err).__name__}); "
                    "details in the server log",
                )

    def _submit_queued(self) -> None:
        while len(self.inflight) < self._capacity():
            owner = f"{self.prefix}:{uuid.uuid4().hex[:8]}"
            row = self.registry.claim(owner, self.settings.lease_seconds)
            if row is None:
                return
            future = self.client.submit(
                dask_task,
                row["id"],
                str(self.data_dir),
                owner,
                self.settings.model_dump_json(),
                key=f"snoflo-{row['id']}-{uuid.uuid4().hex[:6]}",
                pure=False,
            )
            self.inflight[row["id"]] = (future, owner)

    def _loop(self) -> None:
        # a short round: a finished task's worker should not wait long for the next run
        while not self._stop.wait(min(self.settings.poll_seconds, 0.05)):
            try:
                self.registry.reap()
                self._announce_workers()
                self._collect()
                self._submit_queued()
            except Exception:  # the cluster may be restarting: try again next round
                log.exception("dispatch round failed")

    def stop(self) -> None:
        """Give running jobs back to the queue (their tasks stop at the next heartbeat)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        for run_id, (_, owner) in self.inflight.items():
            self.registry.release(run_id, owner)
        self.client.close()
