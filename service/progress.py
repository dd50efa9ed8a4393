"""A one-line progress bar for long runs: simulated time, steps per second, ETA."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """Redraws at most every `every` seconds on a terminal stream (stderr by default)."""

    def __init__(self, total_time: float, stream=None, every: float = 0.5):
        self.total = total_time
        self.stream = stream or sys.stderr
        self.every = every
        self.started = time.perf_counter()
        self.last_draw = 0.0
        self.first_steps: int | None = None  # steps already taken when the bar started

    def __call__(self, sim_time: float, steps: int, jumps: int) -> None:
        now = time.perf_counter()
        if self.first_steps is None:
            self.first_steps = steps
        if now - self.last_draw < self.every and sim_time < self.total:
            return
        self.last_draw = now
        elapsed = now - self.started
        frac = min(sim_time / self.total, 1.0) if self.total > 0 else 1.0
        rate = (steps - self.first_steps) / elapsed if elapsed > 0 else 0.0
        eta = elapsed * (1 - frac) / frac if frac > 0 else float("inf")
        bar = "#" * int(30 * frac)
        self.stream.write(
            f"\r[{bar:<30}] t = {sim_time:.4g}/{self.total:g} s  "
            f"{rate:,.0f} steps/s  {jumps:,} jumps  ETA {eta:5.1f} s "
        )
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()
