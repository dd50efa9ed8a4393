"""Speed against accuracy: integrators, free-flight jumps and the time step.

    python -m bench.accuracy [--sn-duration 10] [--out bench/results]

For verlet and snoflo1988 (Walton-Braun law, e = 0.7), with and without free-flight jumps,
and dt from t_c/200 to t_c/5 (log-spaced, plus the default 1e-7 s): wall seconds per
simulated second of the thesis scene (5000 d/s, 15 kPa, one core) against
  * the restitution error of the isolated collision,
  * the energy-balance residual of the sheared run,
  * the bias of S/N against a dt -> 0 reference (verlet at t_c/400), from runs of
    `--sn-duration` s in half-second intervals, with 95 % confidence intervals.
Writes accuracy.json and one chart per accuracy measure (Pareto front drawn).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from snoflo.solver import RunConfig, SolverFailure, run_config
from snoflo.solver.collision import collide
from snoflo.solver.summary import mean_and_error

INTEGRATORS = ("verlet", "snoflo1988")
RATIOS = tuple(float(x) for x in np.geomspace(1 / 200, 1 / 5, 6))
DEFAULT_DT = 1e-7
REFERENCE_RATIO = 1 / 400


def config(integrator: str, dt: float, free_flight: bool, duration: float) -> RunConfig:
    return RunConfig.model_validate(
        {
            "drive": {"overburden": 15000, "shear_speed_d_per_s": 5000},
            "numerics": {"integrator": integrator, "dt": dt, "free_flight": free_flight},
            "run": {"duration": duration, "interval": min(0.5, duration)},
        }
    )


def t_c() -> float:
    return RunConfig().contact_time


def settings() -> list[dict]:
    dts = sorted({r * t_c() for r in RATIOS} | {DEFAULT_DT})
    return [
        {"integrator": i, "dt": dt, "free_flight": ff}
        for i in INTEGRATORS
        for dt in dts
        for ff in (True, False)
    ]


def speed_and_energy(s: dict, duration: float = 0.2) -> dict:
    """Wall time and energy residual of a short sheared run; the failure, if it fails."""
    run_config(config(s["integrator"], s["dt"], s["free_flight"], 1e-3))
    started = time.perf_counter()
    try:
        rows = [
            r["measurements"]
            for r in run_config(config(s["integrator"], s["dt"], s["free_flight"], duration))
        ]
    except SolverFailure as failure:
        return {"wall_per_simulated_s": None, "energy_residual": None, "failure": str(failure)}
    wall = time.perf_counter() - started
    return {
        "wall_per_simulated_s": wall / duration,
        "failure": None,
        "energy_residual": float(np.mean([abs(r["energy_residual"]) for r in rows])),
    }


def stress_ratio(job: tuple[str, float, float]) -> tuple[float, float, int]:
    integrator, dt, duration = job
    try:
        rows = [r["measurements"] for r in run_config(config(integrator, dt, True, duration))]
    except SolverFailure:
        return math.nan, math.nan, 0
    mean, err = mean_and_error([r["stress_ratio"] for r in rows])
    return mean, err, len(rows)


def measure(sn_duration: float) -> dict:
    out = []
    for s in settings():
        c = config(s["integrator"], s["dt"], s["free_flight"], 1.0)
        col = collide(
            c.particles.k_load, c.particles.k2, c.particles.mass, s["dt"], 1.0, s["integrator"]
        )
        row = {
            **s,
            "dt_over_tc": s["dt"] / t_c(),
            **speed_and_energy(s),
            "restitution": col["restitution"],
            "restitution_error": abs(col["restitution"] - col["analytic_restitution"]),
        }
        out.append(row)
        print(
            f"{s['integrator']:10s} dt/t_c {row['dt_over_tc']:.4f} ff {s['free_flight']!s:5s} "
            f"{row['wall_per_simulated_s']} s/s  e err {row['restitution_error']:.2e}  "
            f"residual {row['energy_residual']}  {row['failure'] or ''}",
            flush=True,
        )
    jobs = [("verlet", REFERENCE_RATIO * t_c(), sn_duration)]
    jobs += [(s["integrator"], s["dt"], sn_duration) for s in settings() if s["free_flight"]]
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(stress_ratio, jobs))
    (ref_mean, ref_err, n_ref) = results[0]
    by_key = {(i, dt): r for (i, dt, _), r in zip(jobs[1:], results[1:], strict=True)}
    for row in out:
        mean, err, n = by_key[(row["integrator"], row["dt"])]
        row.update(
            stress_ratio=mean,
            stress_ratio_se=err,
            stress_ratio_bias=mean - ref_mean,
            stress_ratio_bias_ci95=1.96 * math.hypot(err, ref_err),
        )
    return {
        "benchmark": "accuracy",
        "scene": "thesis, 5000 d/s, 15 kPa, walton_braun, e = 0.7",
        "sn_duration_s": sn_duration,
        "reference": {
            "integrator": "verlet",
            "dt_over_tc": REFERENCE_RATIO,
            "stress_ratio": ref_mean,
            "stress_ratio_se": ref_err,
            "intervals": n_ref,
        },
        "results": out,
    }


def pareto(points: list[tuple[float, float]]) -> list[int]:
    """Indices of points no other point beats in both cost and error, by cost."""
    order = sorted(range(len(points)), key=lambda k: points[k])
    front, best = [], math.inf
    for k in order:
        if points[k][1] < best:
            front.append(k)
            best = points[k][1]
    return front


def charts(doc: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in doc["results"] if r["failure"] is None and math.isfinite(r["stress_ratio"])]
    measures = [
        ("restitution_error", "restitution error |e - sqrt(K1/K2)|", None),
        ("energy_residual", "energy-balance residual |r|", None),
        ("stress_ratio_bias", "|S/N bias| vs dt -> 0", "stress_ratio_bias_ci95"),
    ]
    for key, label, ci in measures:
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        points = []
        for integ, color in (("verlet", "C0"), ("snoflo1988", "C3")):
            for ff, marker in ((True, "o"), (False, "s")):
                sel = [r for r in rows if r["integrator"] == integ and r["free_flight"] == ff]
                x = [r["wall_per_simulated_s"] for r in sel]
                y = [abs(r[key]) for r in sel]
                yerr = [r[ci] for r in sel] if ci else None
                ax.errorbar(
                    x,
                    y,
                    yerr=yerr,
                    fmt=marker,
                    color=color,
                    mfc="none" if not ff else color,
                    capsize=2,
                    label=f"{integ}, jumps {'on' if ff else 'off'}",
                )
                for r, xi, yi in zip(sel, x, y, strict=True):
                    if ff:
                        ax.annotate(
                            f"{r['dt_over_tc']:.3g}",
                            (xi, yi),
                            fontsize=6,
                            xytext=(3, 3),
                            textcoords="offset points",
                        )
        points = [(r["wall_per_simulated_s"], max(abs(r[key]), 1e-12)) for r in rows]
        front = pareto(points)
        ax.plot(
            [points[k][0] for k in front],
            [points[k][1] for k in front],
            "k--",
            lw=0.8,
            label="Pareto front",
        )
        default = [
            r
            for r in rows
            if r["integrator"] == "verlet" and r["free_flight"] and r["dt"] == DEFAULT_DT
        ][0]
        ax.plot(
            default["wall_per_simulated_s"],
            abs(default[key]),
            "*",
            ms=16,
            color="gold",
            mec="k",
            label="default (verlet, jumps, dt = 1e-7 s)",
        )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall s per simulated s (one core)")
        ax.set_ylabel(label)
        ax.set_title("labels: dt / t_c")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / f"accuracy_{key}.png", dpi=120)
        plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sn-duration", type=float, default=10.0)
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = measure(args.sn_duration)
    (out / "accuracy.json").write_text(json.dumps(doc, indent=2))
    charts(doc, out)


if __name__ == "__main__":
    main()
