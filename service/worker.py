"""A worker process: claims jobs from the registry and runs them, heartbeating the lease.

The solver runs in this process (its kernels release the GIL) while a heartbeat thread
extends the lease and reports progress. If the process dies (SIGKILL, segfault, out of
memory) the heartbeats stop, the lease expires, and any worker's reaper puts the job back in
the queue, to be resumed from its newest checkpoint. SIGTERM stops the worker gracefully: the
running job goes back to the queue without using an attempt.

    python -m snoflo.service.worker DATA_DIR
"""

from __future__ import annotations

import ctypes
import logging
import os
import signal
import socket
import sys
import threading
import time
import uuid
from pathlib import Path

from .executor import run_leased
from .registry import Registry
from .settings import Settings, get_settings

log = logging.getLogger("snoflo.worker")

#: set by the supervisor: the pid a worker must not outlive
PARENT_ENV = "SNOFLO_SUPERVISOR_PID"
#: linux/prctl.h
PR_SET_PDEATHSIG = 1
#: exit status of a worker whose supervisor is gone
ORPHANED = 70


def owner_name() -> str:
    """hostname:pid:random — how the registry names this worker (see supervisor.local_pid)."""
    return f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:6]}"


def die_with_parent(parent: int, check_seconds: float = 0.5) -> None:
    """End this process as soon as `parent` is gone.

    The kernel sends SIGKILL when the parent exits (prctl PR_SET_PDEATHSIG, Linux); a thread
    also checks the parent pid, for systems without it. Dying like this is dying as from a
    SIGKILL: the run keeps its last checkpoint, its lease expires and it is run again.
    """
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the thread below still catches it
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(ORPHANED)

    def watch() -> None:
        while True:
            time.sleep(check_seconds)
            if os.getppid() != parent:
                log.warning("supervisor %d is gone; worker %d exits", parent, os.getpid())
                os._exit(ORPHANED)

    threading.Thread(target=watch, name="snoflo-parent-watch", daemon=True).start()


class Worker:
    """Claim, run, finish; `run_once` is one iteration, `run` repeats it."""

    def __init__(self, registry: Registry, settings: Settings, owner: str | None = None):
        self.registry = registry
        self.settings = settings
        self.owner = owner or owner_name()
        self.stopping = threading.Event()

    def run_once(self, now: float | None = None) -> bool:
        """Reap expired leases, claim one job and run it. False when the queue was empty."""
        self.registry.reap(now)
        self.registry.worker_seen(self.owner, os.getpid(), None, now)
        row = self.registry.claim(self.owner, self.settings.lease_seconds, now)
        if row is None:
            return False
        self._execute(row)
        return True

    def run(self, burst: bool = False) -> None:
        """Work until stopped (or, with `burst`, until the queue is empty)."""
        try:
            while not self.stopping.is_set():
                if not self.run_once() and (
                    burst or self.stopping.wait(self.settings.poll_seconds)
                ):
                    break
        finally:
            self.registry.worker_gone(self.owner)

    def _execute(self, row: dict) -> None:
        run_leased(self.registry, self.settings, self.owner, row, self.stopping)


def main(argv: list[str] | None = None) -> int:
    """Run one worker process on DATA_DIR until SIGTERM or SIGINT."""
    argv = sys.argv[1:] if argv is None else argv
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(name)s %(message)s")
    settings = (
        get_settings().model_copy(update={"data_dir": Path(argv[0])}) if argv else get_settings()
    )
    if os.environ.get(PARENT_ENV):
        die_with_parent(int(os.environ[PARENT_ENV]))
    os.nice(settings.worker_nice)
    worker = Worker(Registry(settings.data_dir), settings)
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: worker.stopping.set())
    log.info("worker %s on %s", worker.owner, settings.data_dir)
    worker.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
