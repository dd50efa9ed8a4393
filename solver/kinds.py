"""The kinds of run, each compiled into kernels of its own, whether a kind is compiled, and
their compiling (`warm_up`: every kind, each in a process of its own, as many at once as the
machine has cores).

What a run's compiled code depends on is its kind: the method (soft disks, or hard ones over
all pairs or in cells), the soft method's integrator, whether its loops run part by part
on threads (large scenes), whether its disks have friction (`-friction`) and whether its
contact law has a dashpot (`-dashpot`): friction and the linear dashpot's force are compiled
only into kernels of their own, so the scenes without them pay nothing for them. Sizes, the
rheology and the hysteretic laws are switched inside the same kernels, so they are no kind
of their own.

After a kind's kernels have been compiled (or loaded from Numba's cache) for a run, a marker
is written beside Numba's cache, keyed by the package's version, Numba's version and a hash
of the solver's source, so that before a run starts the project knows whether it will
compile, and says so (service.progress.compile_notice). Plain Python: no Numba is loaded.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import lru_cache
from importlib import metadata
from pathlib import Path

from . import method_choice
from .codes import CONTACT_LAWS, INTEGRATORS
from .config import RunConfig

#: the law of the dashpot kinds' warm-up runs
DASHPOT_LAW = "linear_dashpot"
#: a run of each kind, as small as the kind allows (config data); `snoflo warmup` runs them
KINDS: dict[str, dict] = {
    "verlet": {},
    "snoflo1988": {"numerics": {"integrator": "snoflo1988", "contact_law": "snoflo1988"}},
    "verlet-threaded": {"numerics": {"partitions": 2}},
    "snoflo1988-threaded": {"numerics": {"integrator": "snoflo1988", "partitions": 2}},
    "event-driven": {"numerics": {"method": "event_driven"}},
    "event-driven-cells": {
        "scene": {"rows": 4, "cols": 8, "width": 8},
        "numerics": {"method": "event_driven"},
    },
    "verlet-dashpot": {"numerics": {"contact_law": DASHPOT_LAW}},
    "verlet-friction": {"particles": {"friction": 0.4}},
}
#: the scene and duration every warm-up run shares (hard disks need a fast light flow)
WARMUP_BASE = {
    "drive": {"overburden": 2000, "shear_speed_d_per_s": 10000},
    "run": {"duration": 2e-4, "interval": 1e-4},
}
#: the isolated collision of `snoflo collide` and `calibrate` (solver.collision), a kind too
COLLISION = "collision"
#: what a law with a dashpot adds to the name of each kind it runs (its kernels' own copy)
DASHPOT = "-dashpot"
#: what friction adds to the name of each kind it runs (its kernels' own copy)
FRICTION = "-friction"
#: cold compile of each kind, rounded up from the slower of bench.compile's runs here [s]
COMPILE_S = {
    "verlet": 25,
    "snoflo1988": 25,
    "verlet-threaded": 45,
    "snoflo1988-threaded": 45,
    "event-driven": 20,
    "event-driven-cells": 20,
    COLLISION: 25,
}


def compile_estimate(kind: str) -> int:
    """About how long a cold compile of `kind` takes [s]: a dashpot's or friction's copy as
    long as the kind it copies."""
    return COMPILE_S[kind.removesuffix(DASHPOT).removesuffix(FRICTION)]


def law_suffix(contact_law: str) -> str:
    """What `contact_law` adds to the names of its kinds: DASHPOT for a law with a dashpot."""
    return DASHPOT if CONTACT_LAWS[contact_law].forms.dashpot else ""


def collision_kind(contact_law: str) -> str:
    """The kind of the isolated collision under `contact_law`."""
    return COLLISION + law_suffix(contact_law)


def soft_kind(config: RunConfig) -> str:
    """The kind of `config`'s soft-disk loop."""
    name = config.numerics.integrator
    assert name in INTEGRATORS
    threaded = "-threaded" if config.partitions > 1 else ""
    rough = FRICTION if config.frictional else ""
    return name + threaded + rough + law_suffix(config.numerics.contact_law)


def kinds_of(config: RunConfig) -> list[str]:
    """The kinds a run of `config` may use: its event-driven loop where it starts with hard
    disks and, unless it is event-driven throughout, its soft loop (numerics.method = "auto"
    may hand over); and the isolated collision that finds a step of numerics.dt = "auto"."""
    found = [collision_kind(config.numerics.contact_law)] if config.numerics.dt == "auto" else []
    if not config.starts_event_driven:
        return [soft_kind(config), *found]
    hard = "event-driven-cells" if method_choice.uses_cells(config) else "event-driven"
    if config.numerics.method == "event_driven":
        return [hard, *found]
    return [hard, soft_kind(config), *found]


@lru_cache(maxsize=1)
def _key() -> str:
    """Package version, Numba's version and the solver's source, hashed [hex]."""
    digest = hashlib.sha256()
    try:
        digest.update(metadata.version("snoflo").encode())
        digest.update(metadata.version("numba").encode())
    except metadata.PackageNotFoundError:
        digest.update(b"not installed")
    root = Path(__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _marker_dir() -> Path:
    """Where the markers live: beside Numba's cache (NUMBA_CACHE_DIR, else the solver's
    __pycache__ where it is writable, else the user's cache)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / "snoflo-kinds"
    here = Path(__file__).resolve().parent / "__pycache__"
    if os.access(here if here.exists() else here.parent, os.W_OK):
        return here / "snoflo-kinds"
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "snoflo" / "kinds"


def _marker(kind: str) -> Path:
    return _marker_dir() / f"{kind}-{_key()}"


def is_compiled(kind: str) -> bool:
    """Whether this machine has compiled `kind`'s kernels for this source and these versions."""
    return _marker(kind).exists()


_marked: set[str] = set()


def mark_compiled(kind: str) -> None:
    """Note that `kind`'s kernels are compiled (after a run of it succeeded). Once a process."""
    if kind in _marked:
        return
    _marked.add(kind)
    path = _marker(kind)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, delete=False) as tmp:
            tmp.write(b"compiled\n")
        os.replace(tmp.name, path)
    except OSError:  # a read-only cache: the next run says it compiles, which it then may
        pass


def compile_seconds(kinds: list[str]) -> int:
    """About how long compiling those of `kinds` not yet compiled takes [s] (0: none)."""
    return sum(compile_estimate(k) for k in kinds if not is_compiled(k))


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
    from .run import run_config

    started = time.perf_counter()
    if kind.removesuffix(DASHPOT) == COLLISION:
        law = DASHPOT_LAW if kind.endswith(DASHPOT) else "walton_braun"
        collide(*COLLISION_ARGS, contact_law=law)
    else:
        run_config(RunConfig.model_validate(_merged(WARMUP_BASE, KINDS[kind])))
    return time.perf_counter() - started


#: the kinds `snoflo warmup` compiles: every kind of the thesis's laws, the dashpot's commonest
#: two and friction's commonest one (their other copies compile on their first run)
ALL_KINDS = (*KINDS, COLLISION, COLLISION + DASHPOT)
#: the order they are compiled in: one soft loop beside the event-driven one first, so that the
#: other soft kinds and the collision load its cached units (a force evaluation, a list build,
#: the steps) instead of compiling them again, two processes at the same time
ORDER = ("verlet", "event-driven", "snoflo1988", "event-driven-cells", "verlet-threaded",
         "snoflo1988-threaded", COLLISION, "verlet-dashpot", COLLISION + DASHPOT,
         "verlet-friction")  # fmt: skip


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
