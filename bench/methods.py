"""Hard disks against soft ones over the thesis's tables 1 and 2: S/N, flow depth,
collision frequency and wall time of both methods, and where hard disks fail.

Table 1: 5000 d/s, overburden 2-40 kPa; table 2: 2 kPa, 500-10^4 d/s. Each scene runs
`--seeds` times with a jittered start (0.01 d, run.seed 0, 1, ...) for `--duration`
simulated seconds in four intervals, the first left out as warm-up. A measurement's mean
and its standard error pool the intervals of every seed (batch means); a run that fails
is reported with its cause and time and adds the intervals it completed. The soft method is
the modern one (Walton-Braun, velocity Verlet, dt = 1e-7 s); wall times are one core,
compile time excluded, best of the seeds' per-run times, the two methods alternating.

    python -m bench.methods [--duration 1.0] [--seeds 3] [--out bench/results]
    python -m bench.methods --chart-only   # the chart again from methods.json
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

from bench.output import machine
from snoflo.solver import RunConfig
from snoflo.solver.run import Simulation
from snoflo.solver.summary import mean_and_error

from .seeded import run_seed

TABLE_1 = [(p, 5000.0) for p in (2000.0, 4905.0, 9810.0, 15000.0, 17167.0, 40000.0)]
TABLE_2 = [(2000.0, v) for v in (500.0, 1000.0, 2000.0, 4000.0, 6000.0, 10000.0)]
METHODS = ("soft", "event_driven")
QUANTITIES = ("stress_ratio", "flow_depth_d", "collision_frequency", "elastic_collision_fraction")


def config(method: str, load: float, speed: float, seed: int, duration: float) -> RunConfig:
    return RunConfig.model_validate(
        {
            "scene": {"jitter": 0.01},
            "drive": {"overburden": load, "shear_speed_d_per_s": speed},
            "numerics": {"method": method},
            "run": {"duration": duration, "interval": duration / 4, "seed": seed},
        }
    )


def _one_run(method: str, load: float, speed: float, seed: int, duration: float) -> tuple:
    run = run_seed(config(method, load, speed, seed, duration))
    outcome = run.outcome(seed)
    outcome["wall_per_simulated_s"] = run.wall_per_simulated_s
    return outcome, run.measured


def run_scene(load: float, speed: float, seeds: int, duration: float) -> list[dict]:
    """Every seed of one scene with both methods, alternating (a slow spell of the machine
    hits both): pooled measurements, failures, wall time (best of the seeds)."""
    runs: dict = {m: [] for m in METHODS}
    rows: dict = {m: [] for m in METHODS}
    for method in METHODS:  # compile / load the cache
        Simulation(config(method, load, speed, 0, 0.004)).run()
    for seed in range(seeds):
        for method in METHODS:
            outcome, completed = _one_run(method, load, speed, seed, duration)
            runs[method].append(outcome)
            rows[method].extend(completed)
    found = []
    for method in METHODS:
        done = runs[method]
        out = {
            "method": method,
            "overburden_pa": load,
            "shear_speed_d_per_s": speed,
            "runs": done,
            "intervals": len(rows[method]),
            "load_number": config(method, load, speed, 0, 1.0).load_number,
            "failed": sum(r["status"] == "failed" for r in done),
            "wall_per_simulated_s": min(r["wall_per_simulated_s"] for r in done),
        }
        for name in QUANTITIES:
            mean, err = mean_and_error([row[name] for row in rows[method]])
            out[name], out[f"{name}_error"] = mean, err
        found.append(out)
    return found


def thesis_rows() -> dict:
    """The thesis's S/N and flow depth by (overburden, speed): the mean of its two halves."""
    folder = Path(__file__).resolve().parents[2] / "shared" / "reference"
    found: dict = {}
    for name, key in (("thesis-table1.csv", "overburden_pa"), ("thesis-table2.csv", "speed")):
        path = folder / name
        if not path.exists():
            continue
        lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
        for row in csv.DictReader(lines):
            if key == "overburden_pa":
                scene = (float(row["overburden_pa"]), 5000.0)
            else:
                scene = (2000.0, float(row["shear_speed_d_per_s"]))
            found[scene] = {
                q: 0.5 * (float(row[f"{q}_1"]) + float(row[f"{q}_2"]))
                for q in ("stress_ratio", "flow_depth_d")
                if f"{q}_1" in row
            }
    return found


def chart(results: list[dict], thesis: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for col, (scenes, x_of, label) in enumerate(
        (
            (TABLE_1, lambda r: r[0] / 1000, "overburden [kPa] (5000 d/s)"),
            (TABLE_2, lambda r: r[1], "shear speed [d/s] (2 kPa)"),
        )
    ):
        for method, marker in zip(METHODS, "os", strict=True):
            rows = [r for r in results if r["method"] == method
                    and (r["overburden_pa"], r["shear_speed_d_per_s"]) in scenes]  # fmt: skip
            xs = [x_of((r["overburden_pa"], r["shear_speed_d_per_s"])) for r in rows]
            axes[0, col].errorbar(xs, [r["stress_ratio"] for r in rows],
                                  yerr=[r["stress_ratio_error"] for r in rows], marker=marker,
                                  capsize=3, label=method)  # fmt: skip
            held = [(x, r["wall_per_simulated_s"]) for x, r in zip(xs, rows, strict=True)
                    if r["failed"] < len(r["runs"])]  # fmt: skip
            fell = [(x, r["wall_per_simulated_s"]) for x, r in zip(xs, rows, strict=True)
                    if r["failed"] == len(r["runs"])]  # fmt: skip
            if held:
                axes[1, col].plot(*zip(*held, strict=True), marker=marker, label=method)
            if fell:
                failed = f"{method}: every run failed (time until it stopped)"
                axes[1, col].plot(*zip(*fell, strict=True), "x", color="C1", ls="none",
                                  label=failed)  # fmt: skip
        ref = [(x_of(s), v["stress_ratio"]) for s, v in thesis.items() if s in scenes]
        if ref:
            axes[0, col].plot(*zip(*sorted(ref), strict=True), "k--", marker=".", label="thesis")
        axes[0, col].set_ylabel("S/N")
        axes[1, col].set_ylabel("wall s per simulated s")
        axes[1, col].set_yscale("log")
        for ax in axes[:, col]:
            ax.set_xlabel(label)
            ax.legend(fontsize=8)
    fig.suptitle("Soft disks against hard disks (event-driven) on the thesis scene")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="simulated seconds a run")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--chart-only", action="store_true", help="redraw from methods.json")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.chart_only:
        saved = json.loads((out / "methods.json").read_text())["results"]
        chart(saved, thesis_rows(), out / "methods.png")
        return
    results = []
    for load, speed in TABLE_1 + [s for s in TABLE_2 if s not in TABLE_1]:
        for r in run_scene(load, speed, args.seeds, args.duration):
            results.append(r)
            method = r["method"]
            causes = ",".join(sorted({x["cause"] for x in r["runs"] if "cause" in x})) or "-"
            print(
                f"{method:12s} {load:6.0f} Pa {speed:6.0f} d/s  S/N {r['stress_ratio']:.4f} "
                f"+- {r['stress_ratio_error']:.4f}  depth {r['flow_depth_d']:.2f}  "
                f"coll {r['collision_frequency']:.0f}/s  {r['wall_per_simulated_s']:.3f} s/s  "
                f"failed {r['failed']}/{args.seeds} ({causes})",
                flush=True,
            )
    thesis = thesis_rows()
    by_scene = {(r["overburden_pa"], r["shear_speed_d_per_s"], r["method"]): r for r in results}
    for (load, speed, method), r in by_scene.items():
        if method == "event_driven":
            soft = by_scene[(load, speed, "soft")]
            r["speedup_over_soft"] = soft["wall_per_simulated_s"] / r["wall_per_simulated_s"]
            both = math.hypot(r["stress_ratio_error"], soft["stress_ratio_error"])
            r["stress_ratio_gap"] = r["stress_ratio"] - soft["stress_ratio"]
            r["stress_ratio_gap_error"] = both
        r["thesis"] = thesis.get((load, speed))
    doc = {
        "benchmark": "methods",
        **machine(),
        "duration": args.duration,
        "seeds": args.seeds,
        "results": results,
    }
    (out / "methods.json").write_text(json.dumps(doc, indent=2))
    chart(results, thesis, out / "methods.png")


if __name__ == "__main__":
    main()
