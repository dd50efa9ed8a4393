"""Wall seconds per simulated second of the thesis scene (5000 d/s; 2, 15, 40 kPa).

Both modes of the issue: modern (walton_braun + verlet, e = 0.7) and faithful (snoflo1988
law + integrator, K1/K2 = 0.45). One core (the kernels are serial), compile time excluded.
Peers measured on this machine: a gfortran -O2 build of the 1988 program takes ~17 s per
simulated second at 40 kPa; LAMMPS ~9 s on the same nine-disk scene.

    python -m bench.solver_speed [--duration 1.0] [--out bench/results]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from snoflo.solver import RunConfig, run_config

MODES = {
    "modern": {
        "numerics": {"integrator": "verlet", "contact_law": "walton_braun"},
        "particles": {"restitution": 0.7},
    },
    "faithful": {
        "numerics": {"integrator": "snoflo1988", "contact_law": "snoflo1988"},
        "particles": {"k_unload": 45000 / 0.45},
    },
}
OVERBURDENS = (2000, 15000, 40000)


def config_for(mode: str, overburden: float, duration: float) -> RunConfig:
    data = {k: dict(v) for k, v in MODES[mode].items()}
    data["drive"] = {"overburden": overburden, "shear_speed_d_per_s": 5000}
    data["run"] = {"duration": duration, "interval": duration / 2}
    return RunConfig.model_validate(data)


def measure(mode: str, overburden: float, duration: float) -> dict:
    run_config(config_for(mode, overburden, 1e-3))  # compile / load the cache
    config = config_for(mode, overburden, duration)
    started = time.perf_counter()
    rows = [r["measurements"] for r in run_config(config)]
    wall = time.perf_counter() - started
    steps = sum(r["steps"] for r in rows)
    return {
        "mode": mode,
        "overburden_pa": overburden,
        "simulated_s": duration,
        "wall_s": wall,
        "wall_per_simulated_s": wall / duration,
        "steps": steps,
        "jumps": sum(r["jumps"] for r in rows),
        "ns_per_step": wall / steps * 1e9,
        "stress_ratio": sum(r["stress_ratio"] for r in rows) / len(rows),
        "contact_time_fraction": sum(r["contact_time_fraction"] for r in rows) / len(rows),
    }


def chart(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for mode, marker in (("modern", "o"), ("faithful", "s")):
        rows = [r for r in results if r["mode"] == mode]
        ax.plot(
            [r["overburden_pa"] / 1000 for r in rows],
            [r["wall_per_simulated_s"] for r in rows],
            marker=marker,
            label=f"SNOFLO {mode}",
        )
    ax.axhline(17.0, color="grey", ls="--", label="Fortran 1988 rebuild (gfortran -O2)")
    ax.axhline(9.0, color="grey", ls=":", label="LAMMPS gran/hooke")
    ax.axhline(0.5, color="green", ls="-.", label="goal at 40 kPa")
    ax.set_yscale("log")
    ax.set_xlabel("overburden [kPa]")
    ax.set_ylabel("wall s per simulated s (one core)")
    ax.set_title("Thesis scene, 5000 d/s, dt = 1e-7 s")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="simulated seconds per run")
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = [measure(m, p, args.duration) for m in MODES for p in OVERBURDENS]
    for r in results:
        print(
            f"{r['mode']:9s} {r['overburden_pa']:6.0f} Pa  {r['wall_per_simulated_s']:6.3f} s/s  "
            f"{r['ns_per_step']:5.0f} ns/step  S/N {r['stress_ratio']:.3f}"
        )
    doc = {
        "benchmark": "solver_speed",
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "results": results,
    }
    (out / "solver_speed.json").write_text(json.dumps(doc, indent=2))
    chart(results, out / "solver_speed.png")


if __name__ == "__main__":
    main()
