"""Soft disks made stiffer against hard disks: the S/N gap of the two methods at high shear
speed and the soft contact's duration behind it.

Hard disks are the limit of soft ones as the contact time t_c goes to zero. In a contact
of the soft model two disks slide past each other by about u t_c while the normal between
them turns, so that the two models part as u t_c / d grows (0.063 d at 10^4 d/s with the
thesis's k_load = 45000 N/m). This runs the thesis scene at 2 kPa and 6000 and 10^4 d/s with
k_load scaled by 1, 4, 16 and 64 (t_c falls by 1, 2, 4 and 8), with restitution e = 0.7 kept,
both methods: the soft one at dt = "auto" (its step follows t_c), the event-driven one,
whose collapse guard scales with t_c. `--seeds` runs of `--duration` simulated seconds a
point in four intervals, the first left out as warm-up; batch means over the seeds'
intervals.

    python -m bench.stiffness [--duration 2.0] [--seeds 3] [--out bench/results]
    python -m bench.stiffness --chart-only
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from bench.output import machine
from snoflo.solver import RunConfig
from snoflo.solver.run import Simulation
from snoflo.solver.summary import mean_and_error

from .seeded import run_seed

K_THESIS = 45000.0  #: the thesis's k_load [N/m]
FACTORS = (1.0, 4.0, 16.0, 64.0)
SPEEDS = (6000.0, 10000.0)
LOAD = 2000.0
METHODS = ("soft", "event_driven")


def config(method: str, factor: float, speed: float, seed: int, duration: float) -> RunConfig:
    numerics: dict = {"method": method}
    if method == "soft":
        numerics["dt"] = "auto"
    return RunConfig.model_validate(
        {
            "scene": {"jitter": 0.01},
            "particles": {"k_load": K_THESIS * factor, "restitution": 0.7},
            "drive": {"overburden": LOAD, "shear_speed_d_per_s": speed},
            "numerics": numerics,
            "run": {"duration": duration, "interval": duration / 4, "seed": seed},
        }
    )


def run_point(method: str, factor: float, speed: float, seeds: int, duration: float) -> dict:
    """Every seed of one (method, stiffness, speed): pooled S/N, flow depth and collision
    frequency, failures, wall time per simulated second (best of the seeds)."""
    Simulation(config(method, factor, speed, 0, 0.004)).run()  # compile / load the cache
    rows: list = []
    walls, causes = [], []
    for seed in range(seeds):
        run = run_seed(config(method, factor, speed, seed, duration))
        if run.failure is not None:
            causes.append(run.failure.cause)
        walls.append(run.wall_per_simulated_s)
        rows.extend(run.measured)
    cfg = config(method, factor, speed, 0, duration)
    out = {
        "method": method,
        "k_load": cfg.particles.k_load,
        "k_factor": factor,
        "shear_speed_d_per_s": speed,
        "contact_time_s": cfg.contact_time,
        "slide_d": speed * cfg.contact_time,  # u t_c / d: the slide of one contact, in d
        "dt": cfg.step if method == "soft" else None,
        "intervals": len(rows),
        "failed": len(causes),
        "causes": causes,
        "wall_per_simulated_s": min(walls),
    }
    for name in ("stress_ratio", "flow_depth_d", "collision_frequency"):
        out[name], out[f"{name}_error"] = mean_and_error([row[name] for row in rows])
    return out


def chart(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, speed in zip(axes, SPEEDS, strict=True):
        for method, marker in zip(METHODS, "os", strict=True):
            mine = [r for r in results if r["method"] == method
                    and r["shear_speed_d_per_s"] == speed]  # fmt: skip
            rows = sorted(mine, key=lambda r: r["slide_d"])
            ax.errorbar([r["slide_d"] for r in rows], [r["stress_ratio"] for r in rows],
                        yerr=[r["stress_ratio_error"] for r in rows], marker=marker, capsize=3,
                        label=method)  # fmt: skip
        thesis = [r["slide_d"] for r in results if r["k_factor"] == 1.0
                  and r["shear_speed_d_per_s"] == speed]  # fmt: skip
        if thesis:
            ax.axvline(thesis[0], color="grey", ls=":", label="thesis k_load")
        ax.set_xscale("log")
        slides = sorted({r["slide_d"] for r in results if r["shear_speed_d_per_s"] == speed})
        ax.set_xticks(slides, [f"{x:.3f}" for x in slides])
        ax.minorticks_off()
        ax.set_xlabel("u t_c / d (slide during one soft contact)")
        ax.set_title(f"2 kPa, {speed:.0f} d/s")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("S/N")
    fig.suptitle("Stiffer soft disks approach hard disks (k_load x 1, 4, 16, 64)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds a run")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--chart-only", action="store_true", help="redraw from stiffness.json")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.chart_only:
        chart(json.loads((out / "stiffness.json").read_text())["results"], out / "stiffness.png")
        return
    results = []
    for speed in SPEEDS:
        for factor in FACTORS:
            for method in METHODS:
                r = run_point(method, factor, speed, args.seeds, args.duration)
                results.append(r)
                print(
                    f"{method:12s} k x {factor:4.0f} {speed:6.0f} d/s  u t_c/d {r['slide_d']:.4f}"
                    f"  S/N {r['stress_ratio']:.4f} +- {r['stress_ratio_error']:.4f}  depth "
                    f"{r['flow_depth_d']:.2f}  {r['wall_per_simulated_s']:.3f} s/s  failed "
                    f"{r['failed']}/{args.seeds}",
                    flush=True,
                )
    doc = {
        "benchmark": "stiffness",
        **machine(),
        "load_pa": LOAD,
        "duration": args.duration,
        "seeds": args.seeds,
        "results": results,
    }
    (out / "stiffness.json").write_text(json.dumps(doc, indent=2))
    chart(results, out / "stiffness.png")


if __name__ == "__main__":
    main()
