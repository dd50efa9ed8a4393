"""Starting and watching worker processes: a dead worker is replaced, its job reclaimed.

Each worker is its own process (`python -m snoflo.service.worker DATA`), never the API's: CPU-bound
work stays off the server's event loop and thread pool. Numba threads x workers <= cores.
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from .registry import Registry
from .settings import Settings, settings_env
from .worker import PARENT_ENV

log = logging.getLogger("snoflo.supervisor")


def worker_env(n_workers: int, settings: Settings | None = None) -> dict:
    """Environment of a worker: the service's settings, Numba threads so that workers x
    threads <= cores, and the supervisor's pid, which the worker must not outlive."""
    env = dict(os.environ)
    if settings is not None:
        env.update(settings_env(settings))
    env["NUMBA_NUM_THREADS"] = str(max(1, (os.cpu_count() or 1) // max(1, n_workers)))
    env[PARENT_ENV] = str(os.getpid())
    return env


def local_pid(owner: str) -> int | None:
    """The pid in a worker's owner name (hostname:pid:random) if it runs on this host."""
    parts = owner.rsplit(":", 2)
    if len(parts) != 3 or parts[0] != socket.gethostname() or not parts[1].isdigit():
        return None
    return int(parts[1])


def pid_alive(pid: int) -> bool:
    """Whether a process runs under this pid (a zombie, dead but not yet reaped, does not)."""
    if os.path.isdir("/proc/self"):  # Linux: the process state tells zombies apart
        try:
            with open(f"/proc/{pid}/stat") as f:
                return f.read().rpartition(")")[2].split()[0] not in ("Z", "X")
        except FileNotFoundError:
            return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def forget_dead_local_workers(registry: Registry) -> int:
    """Drop the registry's rows of this host's workers that no longer exist (killed with an
    earlier supervisor) and expire their leases at once, so their runs are taken up again
    now rather than a lease later. Returns how many were found."""
    dead = [
        w["owner"]
        for w in registry.workers()
        if (pid := local_pid(w["owner"])) is not None and not pid_alive(pid)
    ]
    for owner in dead:
        registry.expire_leases_of(owner)
        registry.worker_gone(owner)
    if dead:
        registry.reap()
    return len(dead)


class WorkerPool:
    """N worker processes on one data directory, restarted when they die."""

    def __init__(
        self, settings: Settings, n_workers: int | None = None, check_seconds: float = 0.5
    ):
        self.settings = settings
        self.data_dir = Path(settings.data_dir)
        self.n = n_workers or settings.workers
        self.check_seconds = check_seconds
        self.procs: list[subprocess.Popen] = []
        self.restarts = 0
        self._stop = threading.Event()
        self._watch: threading.Thread | None = None

    def _spawn(self) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "snoflo.service.worker", str(self.data_dir)],
            env=worker_env(self.n, self.settings),
        )

    def start(self) -> None:
        forget_dead_local_workers(Registry(self.data_dir))
        self.procs = [self._spawn() for _ in range(self.n)]
        self._watch = threading.Thread(
            target=self._watch_loop, name="snoflo-supervisor", daemon=True
        )
        self._watch.start()

    def _watch_loop(self) -> None:
        registry = Registry(self.data_dir)
        while not self._stop.wait(self.check_seconds):
            for k, proc in enumerate(self.procs):
                # a worker that exits with 0 was told to stop (SIGTERM, as to the server's
                # whole process group when the service is being stopped): only one that
                # died is replaced
                if proc.poll() not in (None, 0) and not self._stop.is_set():
                    log.warning(
                        "worker pid %d exited with %s; starting another", proc.pid, proc.returncode
                    )
                    self.procs[k] = self._spawn()
                    self.restarts += 1
            registry.reap()

    def pids(self) -> list[int]:
        return [p.pid for p in self.procs]

    def stop(self, timeout: float = 30.0) -> None:
        """SIGTERM every worker (running jobs go back to the queue), SIGKILL stragglers.

        The workers are signalled before the watch thread ends: a worker it started dies
        with that thread (parent-death signal), which would skip the graceful stop."""
        self._stop.set()
        self._terminate(timeout)
        if self._watch is not None:
            self._watch.join()
        self._terminate(timeout)  # any the watch thread started while stopping

    def _terminate(self, timeout: float) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        deadline = time.time() + timeout
        for proc in self.procs:
            try:
                proc.wait(max(0.0, deadline - time.time()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
