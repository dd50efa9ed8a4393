"""The confidence interval on S/N a user reaches per core-second, in both modes.

    python -m bench.confidence [--out bench/results] [--seeds 8] [--duration 4]

The thesis scene at 5000 d/s and 15 kPa (with a 0.05 d jitter, so that seeds differ), run
with `--seeds` seeds for `--duration` s each, in half-second intervals: the faithful mode,
the modern mode at the thesis's step, and the modern mode with `numerics.dt = "auto"` at the
tolerance 1e-2 (the coarse step whose S/N stays unbiased, docs/validation.md section 1).
Two ways of spending core-seconds, each point's interval the Student-t 95 % half-width:

- replicas: R runs of T seconds (the first T of each), the interval over the R run means,
  the way a sweep with `"replicas": R` reports it (its expected width, from the spread of
  all the seeds' T-second means);
- one run: the first k intervals of one run, the interval over its interval means (batch
  means), the way a single run's summary reports it; the seeds' runs give the spread.

A point's cost is its simulated seconds times the mode's measured core-seconds per simulated
second (kernels compiled, one run at a time on one core).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from snoflo.service.demo import MODES
from snoflo.solver import RunConfig, run_config
from snoflo.solver.summary import mean_error_ci95, t95

from .output import machine, save_figure

INTERVAL = 0.5
VARIANTS = {
    "faithful": {k: dict(v) for k, v in MODES["faithful"].items()},
    "modern": {k: dict(v) for k, v in MODES["modern"].items()},
    "modern, dt auto 1e-2": {
        "numerics": {**MODES["modern"]["numerics"], "dt": "auto", "tolerance": 1e-2},
        "particles": dict(MODES["modern"]["particles"]),
    },
}


def config(variant: str, seed: int, duration: float) -> RunConfig:
    body = {k: dict(v) for k, v in VARIANTS[variant].items()}
    body["drive"] = {"overburden": 15000, "shear_speed_d_per_s": 5000}
    body["scene"] = {"jitter": 0.05}
    body["run"] = {"duration": duration, "interval": INTERVAL, "seed": seed}
    if variant == "faithful":  # as bench.campaign: the 1988 scheme may create some energy
        body["numerics"]["max_energy_created"] = 10.0
    return RunConfig.model_validate(body)


def one_run(job: tuple[str, int, float]) -> dict:
    variant, seed, duration = job
    run_config(config(variant, seed, INTERVAL))  # compiled (or loaded) before the clock
    started = time.perf_counter()
    rows = run_config(config(variant, seed, duration))
    wall = time.perf_counter() - started
    return {
        "variant": variant,
        "seed": seed,
        "wall_s": wall,
        "stress_ratio": [r["measurements"]["stress_ratio"] for r in rows],
    }


def ci95(values: list[float]) -> float:
    """Student-t 95 % half-width of the mean of `values` (NaN for fewer than two)."""
    return mean_error_ci95(values)[2]


def points(runs: list[dict], rate: float) -> dict:
    """Both ways' (core-seconds, 95 % half-width) points of one variant's runs.

    Replicas: the half-width R runs of T seconds give on average, t95(R - 1) s_T / sqrt(R),
    with s_T the spread of all the seeds' T-second means (a two-run interval measured itself
    would be as noisy as its t of 12.7). One run: each seed's own interval over its first k
    intervals, the median and range over the seeds.
    """
    n_int = min(len(r["stress_ratio"]) for r in runs)
    replicas = []
    for k in (1, 2, 4, 8, 16):
        if k > n_int:
            continue
        means = [float(np.mean(r["stress_ratio"][:k])) for r in runs]
        spread = float(np.std(means, ddof=1))
        for r_count in (2, 4, 8, 16, 32):
            replicas.append({"replicas": r_count, "seconds": k * INTERVAL,
                             "core_s": r_count * k * INTERVAL * rate,
                             "ci95": t95(r_count - 1) * spread / math.sqrt(r_count)})  # fmt: skip
    single = []
    for k in range(2, n_int + 1):
        widths = [ci95(r["stress_ratio"][:k]) for r in runs]
        single.append({"seconds": k * INTERVAL, "core_s": k * INTERVAL * rate,
                       "ci95_median": float(np.median(widths)),
                       "ci95_min": float(np.min(widths)),
                       "ci95_max": float(np.max(widths))})  # fmt: skip
    return {"replicas": replicas, "one_run": single}


def measure(seeds: int, duration: float) -> dict:
    jobs = [(v, s, duration) for v in VARIANTS for s in range(seeds)]
    with ProcessPoolExecutor(2) as pool:
        runs = list(pool.map(one_run, jobs))
    out = {}
    for variant in VARIANTS:
        mine = [r for r in runs if r["variant"] == variant]
        rate = sum(r["wall_s"] for r in mine) / (len(mine) * duration)
        all_means = [float(np.mean(r["stress_ratio"])) for r in mine]
        out[variant] = {
            "core_s_per_simulated_s": rate,
            "stress_ratio": float(np.mean(all_means)),
            "stress_ratio_ci95": ci95(all_means),
            **points(mine, rate),
            "runs": mine,
        }
        print(f"{variant:22s} {rate:.3f} core-s per simulated s, S/N "
              f"{out[variant]['stress_ratio']:.4f} ± {out[variant]['stress_ratio_ci95']:.4f}",
              flush=True)  # fmt: skip
    return {
        "benchmark": "confidence",
        "scene": "thesis, 5000 d/s, 15 kPa, jitter 0.05 d, half-second intervals",
        "seeds": seeds,
        "duration_s": duration,
        **machine(),
        "variants": out,
    }


def chart(doc: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    colours = dict(zip(VARIANTS, ("tab:red", "tab:blue", "tab:green"), strict=True))
    for variant, v in doc["variants"].items():
        c = colours[variant]
        one = v["one_run"]
        ax.plot([p["core_s"] for p in one], [p["ci95_median"] for p in one], "--", color=c,
                label=f"{variant}: one run (median of {doc['seeds']})")  # fmt: skip
        ax.fill_between([p["core_s"] for p in one], [p["ci95_min"] for p in one],
                        [p["ci95_max"] for p in one], color=c, alpha=0.12)  # fmt: skip
        seconds = sorted({p["seconds"] for p in v["replicas"]})
        for t in (seconds[0], seconds[-1]):
            pts = [p for p in v["replicas"] if p["seconds"] == t]
            ax.plot([p["core_s"] for p in pts], [p["ci95"] for p in pts],
                    "o-" if t == seconds[-1] else "s:", color=c, ms=4,
                    label=f"{variant}: replicas of {t:g} s (2 to 32)")  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("core-seconds spent (kernels compiled, one core)")
    ax.set_ylabel("95 % half-width on S/N")
    ax.set_title("Confidence on S/N per core-second: thesis scene, 5000 d/s, 15 kPa")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    save_figure(fig, out / "confidence.png")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("bench/results"))
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--duration", type=float, default=4.0)
    args = ap.parse_args(argv)
    doc = measure(args.seeds, args.duration)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "confidence.json").write_text(json.dumps(doc, indent=1))
    chart(doc, args.out)


if __name__ == "__main__":
    main()
