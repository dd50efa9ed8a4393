"""Scaling with the number of free disks: steps/s, particle-steps/s, memory per disk.

    python -m bench.scaling [--out bench/results]

Cells ~10 rows deep whose width and columns grow with N (jitter 0.02 d, so that columns are
not copies of each other), 5000 d/s, 15 kPa, default step; timed after a warm-up, one core
(the kernels are serial: see docs/validation.md, section 3).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from solver import RunConfig, Simulation

SIZES = [(3, 3, 4), (4, 10, 10), (10, 100, 100), (10, 1000, 1000), (10, 10000, 10000)]  # rows, cols, width


def measure(rows: int, cols: int, width: int) -> dict:
    config = RunConfig.model_validate({
        "scene": {"width": width, "rows": rows, "cols": cols, "jitter": 0.02},
        "drive": {"overburden": 15000}, "run": {"duration": 1.0, "interval": 1.0}})
    sim = Simulation(config)
    n = config.n_free
    warm = 2e-5 if n > 10_000 else 2e-4
    sim.advance_to(warm)
    steps0 = int(sim.state.counters[0])
    started = time.perf_counter()
    span = 2e-5 if n > 10_000 else (1e-4 if n > 1000 else 1e-3)
    sim.advance_to(warm + span)
    wall = time.perf_counter() - started
    steps = int(sim.state.counters[0]) - steps0
    state_bytes = sum(a.nbytes for a in sim.state)
    work_bytes = sum(a.nbytes for a in sim.workspace)
    return {"disks": n, "rows": rows, "width": width, "steps": steps, "wall_s": wall,
            "steps_per_s": steps / wall, "particle_steps_per_s": steps * n / wall,
            "ns_per_particle_step": wall / max(steps * n, 1) * 1e9,
            "pairs_per_disk": int(sim.state.n_pairs[0]) / n,
            "bytes_per_disk": (state_bytes + work_bytes) / n}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    results = [measure(*size) for size in SIZES]
    for r in results:
        print(f"{r['disks']:7d} disks  {r['steps_per_s']:10.0f} steps/s  "
              f"{r['particle_steps_per_s']:.3g} particle-steps/s  {r['bytes_per_disk']:.0f} B/disk")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "scaling.json").write_text(json.dumps(
        {"benchmark": "scaling", "threads": 1, "results": results}, indent=2))


if __name__ == "__main__":
    main()
