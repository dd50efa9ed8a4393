"""Cold compile time of every kind of run: one subprocess per kind with an empty Numba cache.

    python -m bench.compile [--out bench/results] [--rounds 1] [--parallel 1]

Each kind (solver.kinds) is first run in a fresh process with an empty NUMBA_CACHE_DIR of its
own, so the wall time is the compile of its kernels plus a run of a few steps; friction,
sizes and the rheology are no kinds of their own (they ride on the same kernels), and their
first runs are timed too, to show it. A second process then runs the same run warm (kernels
from the cache). Writes compile.json: per kind, the cold and warm wall times (best of the
rounds) and the compiled entries left in its cache (one data file per compiled signature).
`--parallel 2` runs two kinds at once, as `snoflo warmup` does; the default runs them one at
a time so that each has a core to itself.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from snoflo.solver import kinds

#: first runs of what rides on the kernels of a kind (config data beside solver.kinds.KINDS)
EXTRAS = {
    "friction": {"particles": {"friction": 0.4}},
    "polydisperse": {"scene": {"polydispersity": 0.2}},
    "rheology": {"particles": {"friction": 0.4}, "scene": {"polydispersity": 0.2},
                 "run": {"rheology": True}},
}  # fmt: skip

_CHILD = """
import json, sys, time
t = time.perf_counter()
from snoflo.solver import kinds
from snoflo.solver.config import RunConfig
from snoflo.solver.run import run_config
kind, extra = sys.argv[1], json.loads(sys.argv[2])
if extra is None:
    kinds.compile_kind(kind)
else:
    run_config(RunConfig.model_validate(kinds._merged(kinds.WARMUP_BASE, extra)))
print(json.dumps({"wall_s": time.perf_counter() - t}))
"""


def entries(cache: Path) -> int:
    """Compiled entries in a Numba cache folder: one data file (.nbc) per signature."""
    return sum(1 for _ in cache.rglob("*.nbc"))


def _run(kind: str, extra: dict | None, cache: Path) -> float:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", _CHILD, kind, json.dumps(extra)], env=env,
                         capture_output=True, text=True, check=True)  # fmt: skip
    return json.loads(out.stdout.splitlines()[-1])["wall_s"]


def measure(name: str, kind: str, extra: dict | None, rounds: int) -> dict:
    """Cold and warm wall time of one kind (or extra) [s], best of `rounds`."""
    cold, warm, count = [], [], 0
    for _ in range(rounds):
        with tempfile.TemporaryDirectory(prefix="snoflo-compile-") as tmp:
            cache = Path(tmp)
            cold.append(_run(kind, extra, cache))
            warm.append(_run(kind, extra, cache))
            count = entries(cache)
    print(f"{name:22s} cold {min(cold):6.1f} s  warm {min(warm):5.2f} s  {count} entries",
          file=sys.stderr)  # fmt: skip
    return {"kind": kind, "cold_s": min(cold), "warm_s": min(warm), "cold_rounds": cold,
            "entries": count}  # fmt: skip


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--parallel", type=int, default=1)
    args = parser.parse_args(argv)
    jobs = [(k, k, None) for k in (*kinds.KINDS, kinds.COLLISION)]
    jobs += [(name, "verlet", extra) for name, extra in EXTRAS.items()]
    started = time.perf_counter()
    with ThreadPoolExecutor(max_workers=args.parallel) as pool:
        results = list(pool.map(lambda job: measure(*job, args.rounds), jobs))
    doc = {
        "parallel": args.parallel,
        "rounds": args.rounds,
        "wall_s": time.perf_counter() - started,
        "kinds": {name: r for (name, _, _), r in zip(jobs, results, strict=True)},
        "estimates_s": kinds.COMPILE_S,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "compile.json").write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
