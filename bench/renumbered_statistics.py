"""Kernel version 5 against version 4 in statistics: a scene renumbered in space
(solver.ordering) run as version 5 runs it and with the renumbering off, which computes
version 4's bits (the renumbering is all that version 5 changed). A run of either differs
from the other only in rounding at first, and a dense flow grows that into another
trajectory of the same flow: their means must agree within their confidence intervals.

    python -m bench.renumbered_statistics [--out bench/results] [--seeds 4] [--duration 0.05]

A cell of 20 rows by 100 columns (2000 disks, 5000 d/s, 15 kPa) in two parts (the scenes
that renumber) with the rheology of its central layer, run from `--seeds` jittered lattices
(run.seed 0, 1, ...) by each version, in ten intervals of which the first two are left out.
A quantity's mean per run is over its intervals; its mean and 95 % interval per version are
over the seeds (the intervals of one run are correlated, the seeds are not); `agree` is
whether the difference of the two means lies within the two half-widths combined in
quadrature.

Writes renumbered_statistics.json.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from snoflo.solver import Simulation
from snoflo.solver.outputs import RHEOLOGY_MEASUREMENTS, TABLE_COLUMNS
from snoflo.solver.params import make_params
from snoflo.solver.summary import mean_error_ci95

from .output import machine
from .scaling import cell

INTERVALS = 10
WARMUP = 2
#: what is compared: the thesis's table, the collision rate and the central layer's rheology
QUANTITIES = (*TABLE_COLUMNS, "collision_frequency", *RHEOLOGY_MEASUREMENTS)


def run(config, renumber: bool) -> tuple[dict, float]:
    """Each quantity's mean over one run's intervals after the warm-up, and its wall time [s]."""
    params = make_params(config)
    sim = Simulation(config, params=params if renumber else params._replace(sort_every=0))
    started = time.perf_counter()
    sim.run()
    rows = [iv["measurements"] for iv in sim.record.intervals][WARMUP:]
    means = {name: mean_error_ci95([r[name] for r in rows])[0] for name in QUANTITIES}
    return means, time.perf_counter() - started


def compare(runs: dict[str, list[dict]]) -> dict:
    """Each quantity's mean and half-width over the seeds per version, and whether the two
    agree."""
    out = {}
    for name in QUANTITIES:
        stats = {}
        for which, means in runs.items():
            mean, _, half = mean_error_ci95([m[name] for m in means])
            stats[which] = {"mean": mean, "ci95": half, "runs": [m[name] for m in means]}
        a, b = stats["version 5"], stats["version 4"]
        if not all(math.isfinite(v) for v in (a["mean"], b["mean"], a["ci95"], b["ci95"])):
            continue  # undefined in this scene (no event-driven share, a constant)
        joint = math.hypot(a["ci95"], b["ci95"])
        out[name] = {**stats, "difference": a["mean"] - b["mean"], "joint_ci95": joint,
                     "agree": bool(abs(a["mean"] - b["mean"]) <= joint)}  # fmt: skip
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--duration", type=float, default=0.05)
    args = parser.parse_args(argv)
    runs: dict[str, list[dict]] = {"version 5": [], "version 4": []}
    wall: dict[str, float] = dict.fromkeys(runs, 0.0)
    for seed in range(args.seeds):
        config = cell(20, 100, 100, {
            "numerics": {"partitions": 2},
            "run": {"duration": args.duration, "interval": args.duration / INTERVALS,
                    "rheology": True, "wall_exclusion_d": 3.0, "seed": seed}})  # fmt: skip
        assert config.sorts_in_space, "the scene must be one that is renumbered"
        for which in runs:
            means, seconds = run(config, which == "version 5")
            runs[which].append(means)
            wall[which] += seconds
        print(f"seed {seed} done", flush=True)
    compared = compare(runs)
    for name, c in compared.items():
        a, b = c["version 5"], c["version 4"]
        print(f"{name:32s} {a['mean']:.5g} ± {a['ci95']:.2g}   {b['mean']:.5g} ± {b['ci95']:.2g}"
              f"   {'agree' if c['agree'] else 'DIFFER'}")  # fmt: skip
    doc = {"benchmark": "renumbered_statistics", "disks": config.n_free,
           "scene": "20 rows x 100 columns, 5000 d/s, 15 kPa, two parts, rheology (3 d from each "
           "wall)",
           "duration_s": args.duration, "intervals": INTERVALS, "warmup_intervals": WARMUP,
           "seeds": args.seeds, **machine(), "wall_s": wall, "quantities": compared,
           "all_agree": all(c["agree"] for c in compared.values())}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "renumbered_statistics.json").write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
