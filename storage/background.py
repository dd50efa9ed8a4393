"""One background thread that writes a run's files in the order they were handed over.

The compiled loop releases the GIL, so checkpoint and results writes (h5py, fsync) overlap
with the next stretch of stepping instead of adding to it. Order is kept (a checkpoint
before the results that depend on it), at most `depth` writes wait, and the first error of
any write is raised in the run's thread at the next hand-over or at `drain()`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor


class OrderedWriter:
    """FIFO writes on one thread, with back-pressure."""

    def __init__(self, depth: int = 2):
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="snoflo-writer")
        self.pending: deque[Future] = deque()
        self.depth = depth
        self.failed = False

    def _run(self, fn: Callable, args: tuple) -> None:
        if self.failed:  # after a failed write nothing later may land: it would skip a step
            return
        try:
            fn(*args)
        except BaseException:
            self.failed = True
            raise

    def submit(self, fn: Callable, *args) -> None:
        """Queue fn(*args); wait first while `depth` writes are still pending."""
        while len(self.pending) >= self.depth:
            self.pending.popleft().result()
        self.pending.append(self.pool.submit(self._run, fn, args))

    def drain(self) -> None:
        """Wait for every queued write; raise the first failure."""
        while self.pending:
            self.pending.popleft().result()

    def close(self) -> None:
        try:
            self.drain()
        finally:
            self.pool.shutdown(wait=True)
