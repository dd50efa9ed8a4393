"""The restitution error of the isolated collision against dt/t_c, touch phase by phase, and
the steps numerics.dt = "auto" chooses (solver.timestep), for both integrators.

    python -m bench.timestep [--out bench/results]

Writes timestep.json and timestep.png: the error at each of the eight touch phases, their
worst (what "auto" bounds) and phase 0 alone (the collision started at a step, as
bench.accuracy measures it), with the step chosen at tolerances 1e-5 ... 1e-1.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from snoflo.solver import RunConfig
from snoflo.solver.timestep import PHASES, phase_errors

K1, E = 45000.0, 0.7
K2, MASS = K1 / E**2, 5e-7
T_C = 0.5 * math.pi * (math.sqrt(0.5 * MASS / K1) + math.sqrt(0.5 * MASS / K2))
RANGES = {"verlet": (1e-3, 0.45), "snoflo1988": (1e-5, 0.05)}
TOLERANCES = (1e-5, 1e-4, 1e-3, 1e-2, 1e-1)


def chosen(integrator: str) -> list[dict]:
    out = []
    for tol in TOLERANCES:
        numerics = {"dt": "auto", "tolerance": tol, "integrator": integrator}
        try:
            c = RunConfig.model_validate({"numerics": numerics})
        except ValidationError as err:
            out.append({"tolerance": tol, "refused": err.errors()[0]["msg"]})
            continue
        out.append({"tolerance": tol, "dt": c.step, "dt_over_tc": c.dt_over_tc,
                    "error": c.auto_step.error, "speedup_over_1e-7": c.step / 1e-7})  # fmt: skip
    return out


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, (integrator, data) in zip(axes, doc["integrators"].items(), strict=True):
        x = np.array(data["dt_over_tc"])
        per_phase = np.array(data["errors"])
        ax.plot(x, per_phase, color="0.8", lw=0.6)
        ax.plot(x, per_phase.max(axis=1), "k-", lw=1.4, label="worst of 8 phases")
        ax.plot(x, per_phase[:, 0], "C0--", lw=1, label="phase 0 (touch at a step)")
        for c in data["chosen"]:
            if "dt_over_tc" in c:
                ax.plot(c["dt_over_tc"], c["tolerance"], "C3o")
                ax.annotate(f"{c['tolerance']:g}", (c["dt_over_tc"], c["tolerance"]),
                            textcoords="offset points", xytext=(4, -10), fontsize=7)  # fmt: skip
        ax.axvline(1e-7 / T_C, color="C2", ls=":", label="dt = 1e-7 s")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("dt / t_c")
        ax.set_ylabel("restitution error |e - sqrt(K1/K2)|")
        ax.set_title(f"{integrator}: the steps 'auto' chose (red) per tolerance")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc: dict = {"benchmark": "timestep", "restitution": E, "phases": PHASES, "integrators": {}}
    for integrator, (lo, hi) in RANGES.items():
        ratios = np.geomspace(lo, hi, 121)
        doc["integrators"][integrator] = {
            "dt_over_tc": ratios.tolist(),
            "errors": [phase_errors(K1, K2, float(r), integrator) for r in ratios],
            "chosen": chosen(integrator),
        }
        for c in doc["integrators"][integrator]["chosen"]:
            print(integrator, c)
    (out / "timestep.json").write_text(json.dumps(doc, indent=1))
    chart(doc, out / "timestep.png")


if __name__ == "__main__":
    main()
