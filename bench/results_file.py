"""Results-file cost per interval: the appending writer against a whole-file rewrite.

    python -m bench.results_file [--out bench/results]

A run of n intervals on the thesis scene's profile grid (64 bins) writes its results file n
times. The appending writer (storage.results.ResultsFile: rows in place, committed counter,
fsync) is timed per append at n = 1 to 10^4; the whole-file rewrite it replaced (every row
again, fsync, rename: `rewrite_whole` below is that writer, verbatim) is timed alongside, as
the cost of its n-th write.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from bench.output import save_figure
from snoflo.solver.outputs import PROFILES
from snoflo.storage.atomic import atomic_path
from snoflo.storage.results import INTERVAL_COLUMNS, ResultsFile

BINS = 64
Y_D = (np.arange(BINS) + 0.5) * 0.25


def _row(k: int) -> dict:
    out = {c: float(k) for c in INTERVAL_COLUMNS}
    out["steps"], out["jumps"] = k, k
    return out


def _profile(k: int) -> dict:
    return {"y_d": Y_D, **{name: np.full(BINS, float(k)) for name in PROFILES}}


def _meta() -> dict:
    return {
        "config": {},
        "config_hash": "bench",
        "version": "bench",
        "status": "running",
        "error": "",
        "wall_time": 0.0,
    }


def appending(n: int) -> dict:
    """Per-append wall times of a run of n intervals [s]."""
    with tempfile.TemporaryDirectory(dir=".") as d:
        started = time.perf_counter()
        res = ResultsFile(Path(d), _meta(), n, Y_D, [], [])
        create = time.perf_counter() - started
        times = []
        for k in range(n):
            t = time.perf_counter()
            res.append(_row(k), _profile(k), float(k))
            times.append(time.perf_counter() - t)
        t = time.perf_counter()
        res.finish("completed", "", 1.0)
        finish = time.perf_counter() - t
        size = (Path(d) / "results.h5").stat().st_size
    return {
        "intervals": n,
        "create_s": create,
        "finish_s": finish,
        "bytes": size,
        "append_s_median": float(np.median(times)),
        "append_s_max": float(max(times)),
        "append_s_last_10pct_median": float(np.median(times[-max(1, n // 10) :])),
    }


def rewrite_whole(run_dir: Path, meta: dict, intervals: list[dict], profiles: list[dict]) -> None:
    """The results writer before appending: the whole file rebuilt and replaced each time."""
    with atomic_path(Path(run_dir) / "results.h5") as tmp:
        with h5py.File(tmp, "w") as f:
            for key, value in meta.items():
                f.attrs[key] = value if not isinstance(value, (dict, list)) else json.dumps(value)
            g = f.create_group("intervals")
            for col in INTERVAL_COLUMNS:
                dtype = np.int64 if col in ("steps", "jumps") else np.float64
                g.create_dataset(col, data=np.array([row[col] for row in intervals], dtype=dtype))
            p = f.create_group("profiles")
            if profiles:
                p.create_dataset("y_d", data=profiles[0]["y_d"])
                for name in PROFILES:
                    p.create_dataset(name, data=np.array([pr[name] for pr in profiles]))


def rewriting(n: int) -> dict:
    """Wall time of the n-th whole-file rewrite (the cost per interval at n intervals) [s]."""
    rows = [_row(k) for k in range(n)]
    profiles = [_profile(k) for k in range(n)]
    with tempfile.TemporaryDirectory(dir=".") as d:
        times = []
        for _ in range(3):
            t = time.perf_counter()
            rewrite_whole(Path(d), _meta(), rows, profiles)
            times.append(time.perf_counter() - t)
    return {"intervals": n, "rewrite_s_median": float(np.median(times))}


def totals(doc: dict) -> list[dict]:
    """Results-file time of whole runs: the sum of the per-interval costs [s]."""
    rewrite = {r["intervals"]: r["rewrite_s_median"] for r in doc["rewriting"]}
    out = []
    for a in doc["appending"]:
        n = a["intervals"]
        grid = sorted(rewrite)
        # the k-th rewrite costs about rewrite(k): integrate the measured curve over k = 1..n
        ks = np.arange(1, n + 1)
        per = np.interp(ks, grid, [rewrite[g] for g in grid])
        out.append(
            {
                "intervals": n,
                "appending_s": a["create_s"] + a["append_s_median"] * n + a["finish_s"],
                "rewriting_s": float(per.sum()),
            }
        )
    return out


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    a = doc["appending"]
    ax.loglog(
        [r["intervals"] for r in a],
        [r["append_s_median"] for r in a],
        "o-",
        label="append (median per interval)",
    )
    ax.loglog(
        [r["intervals"] for r in a],
        [r["append_s_last_10pct_median"] for r in a],
        "s--",
        label="append (last 10 % of the run)",
    )
    w = doc["rewriting"]
    ax.loglog(
        [r["intervals"] for r in w],
        [r["rewrite_s_median"] for r in w],
        "^-",
        label="whole-file rewrite (before)",
    )
    ax.set_xlabel("intervals in the run")
    ax.set_ylabel("results-file cost per interval [s]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    save_figure(fig, path)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    doc = {
        "benchmark": "results_file",
        "bins": BINS,
        "appending": [appending(n) for n in (1, 10, 100, 1000, 10_000)],
        "rewriting": [rewriting(n) for n in (1, 10, 100, 200, 400, 800, 1000, 10_000)],
    }
    doc["run_totals"] = totals(doc)
    print(json.dumps(doc, indent=2))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results_file.json").write_text(json.dumps(doc, indent=2))
    chart(doc, out / "results_file.png")


if __name__ == "__main__":
    main()
