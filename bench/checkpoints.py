"""Checkpoint cost: overhead on the thesis scene, and size / write time at 10^5 disks.

    python -m bench.checkpoints [--out bench/results]

Overhead: the thesis scene (5000 d/s, 15 kPa, 1 s, run.checkpoint_every = 0.05 s) run into
a directory (checkpoints, results file, fsyncs) against the same run in memory, which takes
the very same steps. Large scene: a 10^5-disk state
(1000 x 100 lattice, W = 1000) written and read back five times.
"""

from __future__ import annotations

import argparse
import json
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


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0)
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    doc = {
        "benchmark": "checkpoints",
        "thesis_scene": overhead(args.duration),
        "large_scene": large_state(),
    }
    print(json.dumps(doc, indent=2))
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "checkpoints.json").write_text(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
