"""A real `snoflo serve` for the service benchmarks: start it, wait for runs, stop it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from contextlib import contextmanager

from snoflo.service.client import Client
from snoflo.service.server import free_port


@contextmanager
def serving(workers: int = 2, scheduler: str | None = None, env: dict | None = None):
    """Yields a Client of a `snoflo serve` (own data directory) once its workers are up."""
    port = free_port()
    extra = ["--executor", "dask", "--scheduler", scheduler] if scheduler else []
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "snoflo.service.cli",
            "serve",
            "--port",
            str(port),
            "--workers",
            str(workers),
            "--data",
            tempfile.mkdtemp(prefix="snoflo-bench-"),
            *extra,
        ],
        env={**os.environ, **(env or {})},
    )
    client = Client(f"http://127.0.0.1:{port}", timeout=120)
    client.server_pid = proc.pid  # type: ignore[attr-defined]
    try:
        while True:
            try:
                if client.get("/health")["workers_alive"] >= workers:
                    break
            except OSError:
                if proc.poll() is not None:
                    raise RuntimeError("snoflo serve exited") from None
                time.sleep(0.1)
        yield client
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(120)


def wait_runs(client: Client, ids: list[str], timeout: float = 1800) -> None:
    """Until every run in `ids` has ended."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        status = {r["id"]: r["status"] for r in client.get("/runs")["data"]}
        if all(status.get(i) in ("completed", "failed", "cancelled") for i in ids):
            return
        time.sleep(0.05)
    raise TimeoutError("runs did not finish")


def memory_mb(pid: int, tree: bool = True) -> float:
    """Resident memory of a process and (with `tree`) all its descendants [MB] (Linux)."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/status") as f:
                total += next(int(line.split()[1]) for line in f if line.startswith("VmRSS"))
            if tree:
                with open(f"/proc/{p}/task/{p}/children") as f:
                    todo += [int(c) for c in f.read().split()]
        except (FileNotFoundError, StopIteration, ProcessLookupError):
            pass
    return total / 1024


class PeakMemory:
    """The largest memory_mb of a process tree (`peak`) and of the process alone
    (`own_peak`), sampled every 20 ms while in the block."""

    def __init__(self, pid: int):
        self.pid, self.stop = pid, threading.Event()
        self.peak = self.own_peak = 0.0

    def __enter__(self) -> PeakMemory:
        def sample() -> None:
            while not self.stop.wait(0.02):
                self.peak = max(self.peak, memory_mb(self.pid))
                self.own_peak = max(self.own_peak, memory_mb(self.pid, tree=False))

        self.peak = memory_mb(self.pid)
        self.own_peak = memory_mb(self.pid, tree=False)
        self.thread = threading.Thread(target=sample, daemon=True)
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.thread.join()
