"""Compile (or load from Numba's cache) the kernels of every kind of run (solver.kinds), each
kind in a process of its own, as many at once as the machine has cores."""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed

from . import kinds

#: the isolated collision's arguments: k_load, k_unload [N/m], mass [kg], dt [s], speed [m/s]
COLLISION_ARGS = (45000.0, 45000.0 / 0.49, 5e-7, 1e-7, 1.0)


def _merged(base: dict, extra: dict) -> dict:
    out = {k: dict(v) for k, v in base.items()}
    for section, values in extra.items():
        out.setdefault(section, {}).update(values)
    return out


def compile_kind(kind: str) -> float:
    """Run the smallest run of `kind` (compiling its kernels where they are not cached);
    returns the wall time [s]."""
    from .collision import collide
    from .config import RunConfig
    from .run import run_config

    started = time.perf_counter()
    if kind == kinds.COLLISION:
        collide(*COLLISION_ARGS)
    else:
        run_config(RunConfig.model_validate(_merged(kinds.WARMUP_BASE, kinds.KINDS[kind])))
    return time.perf_counter() - started


ALL_KINDS = (*kinds.KINDS, kinds.COLLISION)
#: the order they are compiled in: one soft loop beside the event-driven one first, so that the
#: other soft kinds and the collision load its cached units (a force evaluation, a list build,
#: the steps) instead of compiling them again, two processes at the same time
ORDER = ("verlet", "event-driven", "snoflo1988", "event-driven-cells", "verlet-threaded",
         "snoflo1988-threaded", kinds.COLLISION)  # fmt: skip


def warm_up(
    workers: int | None = None, report: Callable[[str, float], None] | None = None
) -> float:
    """Compile every kind, `workers` processes at once (default: one per core), in ORDER;
    `report(kind, seconds)` as each is done. Returns the wall time [s]."""
    started = time.perf_counter()
    assert sorted(ORDER) == sorted(ALL_KINDS)
    order = ORDER
    workers = workers or os.cpu_count() or 1
    context = multiprocessing.get_context("spawn")  # no Numba state inherited from a fork
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(compile_kind, kind): kind for kind in order}
        for future in as_completed(futures):
            seconds = future.result()
            if report is not None:
                report(futures[future], seconds)
    return time.perf_counter() - started
