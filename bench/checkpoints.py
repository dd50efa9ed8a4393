"""Checkpoint cost: overhead on the thesis scene, size / write time at 10^5 disks, and the
cost of a directory run per interval from 1 to 10^4 intervals.

    python -m bench.checkpoints [--out bench/results] [--base DIR]

Overhead: the thesis scene (5000 d/s, 15 kPa, 1 s, run.checkpoint_every = 0.05 s) run into
a directory (checkpoints, results file, fsyncs) against the same run in memory, which takes
the very same steps. Large scene: a 10^5-disk state
(1000 x 100 lattice, W = 1000) written and read back five times. Per interval: the thesis
scene run into a directory in 10^4 intervals of 10^-5 s (100 steps), a checkpoint and a
results row at every one, the wall time per interval around the 1st, 10th ... 10^4th (flat
when neither file's cost grows with the run); with --base, the same in the checkout DIR
(its package under DIR/pkg) for 10^3 intervals, in a process of its own.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from snoflo.solver import RunConfig, Simulation, run_config
from snoflo.storage.checkpoint import load_latest, write_checkpoint
from snoflo.storage.runner import run_to_directory


def overhead(duration: float, repeats: int = 5) -> dict:
    """Alternate in-memory and checkpointed runs; the machine's noise is large (+-30 %), so the
    figure is the ratio of the fastest of each."""
    data = {
        "drive": {"overburden": 15000},
        "run": {"duration": duration, "interval": duration / 2, "checkpoint_every": 0.05},
    }
    config = RunConfig.model_validate(data)
    run_config(RunConfig.model_validate({"run": {"duration": 1e-3, "interval": 1e-3}}))
    times = {"in_memory": [], "checkpointed": []}
    for _ in range(repeats):
        started = time.perf_counter()
        run_config(config)
        times["in_memory"].append(time.perf_counter() - started)
        with tempfile.TemporaryDirectory(dir=".") as d:
            started = time.perf_counter()
            run_to_directory(config, Path(d))
            times["checkpointed"].append(time.perf_counter() - started)
    best = {k: min(v) for k, v in times.items()}
    return {
        "duration_s": duration,
        "checkpoints": int(round(duration / 0.05)),
        "repeats": times,
        "in_memory_best_s": best["in_memory"],
        "checkpointed_best_s": best["checkpointed"],
        "overhead_fraction": best["checkpointed"] / best["in_memory"] - 1,
    }


def large_state(n_rows: int = 100, n_cols: int = 1000) -> dict:
    config = RunConfig.model_validate(
        {
            "scene": {"width": n_cols, "rows": n_rows, "cols": n_cols},
            "run": {"duration": 1e-5, "interval": 1e-5},
        }
    )
    sim = Simulation(config)
    sim.advance_to(2e-6)
    writes, reads = [], []
    with tempfile.TemporaryDirectory() as d:
        for _ in range(5):
            t = time.perf_counter()
            path = write_checkpoint(Path(d), sim.state, sim.record, {"wall_time": 0.0})
            writes.append(time.perf_counter() - t)
            t = time.perf_counter()
            load_latest(Path(d))
            reads.append(time.perf_counter() - t)
        size = path.stat().st_size
    return {
        "disks": config.n_free,
        "pairs_listed": sim.state.n_pairs,
        "size_bytes": size,
        "bytes_per_disk": size / config.n_free,
        "write_s_median": sorted(writes)[2],
        "read_s_median": sorted(reads)[2],
    }


INTERVAL_S = 1e-5
INTERVALS = 10_000
#: the intervals around which the cost is reported: [k, 2k), the last [0.9 n, n)
AROUND = (1, 10, 100, 1000, 10_000)


def per_interval(n: int = INTERVALS) -> list[dict]:
    """Wall time per interval [ms] of the thesis scene run into a directory in n intervals
    of INTERVAL_S, a checkpoint at each: the spacing of consecutive checkpoint writes (the
    writer thread's pace, which the run keeps once its queue is full), the median over
    the intervals around each of AROUND, and each file's own write time there."""
    from snoflo.storage import checkpoint, results

    run_config(RunConfig.model_validate({"run": {"duration": 1e-3, "interval": 1e-3}}))
    stamps: dict[str, list[tuple[float, float]]] = {"checkpoint": [], "results": []}

    def timed(cls, name, key):
        real = getattr(cls, name)

        def wrapper(*args, **kwargs):
            started = time.perf_counter()
            out = real(*args, **kwargs)
            stamps[key].append((started, time.perf_counter()))
            return out

        setattr(cls, name, wrapper)
        return real

    real_ckpt = timed(checkpoint.CheckpointWriter, "write", "checkpoint")
    real_rows = timed(results.ResultsFile, "append", "results")
    config = RunConfig.model_validate(
        {
            # 100 steps are too few for an interval's energy balance to mean anything
            "numerics": {"max_energy_created": 10.0},
            "run": {
                "duration": n * INTERVAL_S,
                "interval": INTERVAL_S,
                "checkpoint_every": INTERVAL_S,
            },
        }  # fmt: skip
    )
    try:
        with tempfile.TemporaryDirectory(dir=".") as d:
            run_to_directory(config, Path(d) / "run")
    finally:
        checkpoint.CheckpointWriter.write = real_ckpt
        results.ResultsFile.append = real_rows
    ends = [end for _, end in stamps["checkpoint"]]
    out = []
    for k in AROUND:
        if k > n:
            break
        lo, hi = (k, min(2 * k, n)) if k < n else (int(0.9 * n), n)
        window = range(max(lo, 1), min(hi, len(ends)))
        spacing = [ends[i] - ends[i - 1] for i in window] or [0.0]

        def own(key, window=window):
            return 1e3 * statistics.median(b - a for a, b in (stamps[key][i] for i in window))

        out.append({
            "intervals": k,
            "window": [lo, hi],
            "per_interval_ms": 1e3 * statistics.median(spacing),
            "checkpoint_write_ms": own("checkpoint"),
            "results_append_ms": own("results"),
        })  # fmt: skip
        print(f"around {k:>6}: {out[-1]['per_interval_ms']:.2f} ms per interval", file=sys.stderr)
    return out


def _in_base(base: Path, n: int) -> list[dict]:
    code = f"import json, bench.checkpoints as b; print(json.dumps(b.per_interval({n})))"
    env = {**os.environ, "PYTHONPATH": f"{base / 'pkg'}{os.pathsep}{Path.cwd()}"}
    done = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                          capture_output=True, text=True)  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def chart(rows: dict[str, list[dict]], path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for label, points in rows.items():
        ax.plot([p["intervals"] for p in points], [p["per_interval_ms"] for p in points], "o-",
                label=label)  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("intervals in the run (a checkpoint at each)")
    ax.set_ylabel("wall time per interval [ms]")
    ax.set_title("thesis scene, 100 steps per interval")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0)
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--base", default=None, help="a checkout to compare per interval")
    parser.add_argument("--base-label", default="base", help="its name in the JSON and chart")
    args = parser.parse_args(argv)
    intervals = {"this checkout": per_interval()}
    if args.base:
        intervals[args.base_label] = _in_base(Path(args.base), 1000)
    costs = [p["per_interval_ms"] for p in intervals["this checkout"]]
    doc = {
        "benchmark": "checkpoints",
        "thesis_scene": overhead(args.duration),
        "large_scene": large_state(),
        "per_interval": intervals,
        "per_interval_spread": max(costs) / min(costs),
        "per_interval_goal": "flat within 1.5x from 1 to 10^4 intervals",
    }
    print(json.dumps(doc, indent=2))
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "checkpoints.json").write_text(json.dumps(doc, indent=2))
    chart(intervals, Path(args.out) / "checkpoints_per_interval.png")


if __name__ == "__main__":
    main()
