"""Where methods fail: the largest stable dt/t_c per integrator and law, and the overburden
at which overlaps leave the soft-disk model's validity.

    python -m bench.stability [--out bench/results]

For each integrator x contact law and each corner of the thesis's range (500 and 10 000 d/s
x 2 and 40 kPa): bisection on log(dt/t_c) for the largest step at which a 0.05 s run stays
valid (numerics.check_stability = false), with what the solver reported just beyond it. Then,
at 5000 d/s and the default step, bisection on the overburden at which the largest overlap
passes numerics.overlap_limit (0.1 d).
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from itertools import product
from pathlib import Path

from snoflo.solver import RunConfig, SolverFailure, run_config

SPEEDS = (500, 10000)
OVERBURDENS = (2000, 40000)
MODES = [(i, law) for i in ("verlet", "snoflo1988") for law in ("walton_braun", "snoflo1988")]
DURATION = 0.05


def attempt(integrator, law, speed, overburden, ratio=None, dt=None):
    """(valid, message or None, max overlap [d]) of one short run."""
    t_c = RunConfig().contact_time
    config = RunConfig.model_validate(
        {
            "numerics": {
                "integrator": integrator,
                "contact_law": law,
                "check_stability": False,
                "dt": dt if dt is not None else ratio * t_c,
            },
            "drive": {"shear_speed_d_per_s": speed, "overburden": overburden},
            "run": {"duration": DURATION, "interval": DURATION},
        }
    )
    try:
        row = run_config(config)[0]["measurements"]
    except SolverFailure as failure:
        return False, f"{failure.cause}: {failure}", None
    if abs(row["energy_residual"]) > 0.5:
        return False, f"energy created: residual {row['energy_residual']:.3g}", row["max_overlap_d"]
    return True, None, row["max_overlap_d"]


def largest_stable_ratio(case) -> dict:
    integrator, law, speed, overburden = case
    lo, hi = 0.01, 4.0
    ok_lo, _, _ = attempt(integrator, law, speed, overburden, lo)
    if not ok_lo:
        return {
            "mode": [integrator, law],
            "speed_d_per_s": speed,
            "overburden_pa": overburden,
            "largest_stable_dt_over_tc": None,
            "beyond": "fails even at dt/t_c = 0.01",
        }
    beyond = None
    for _ in range(9):
        mid = math.sqrt(lo * hi)
        ok, msg, _ = attempt(integrator, law, speed, overburden, mid)
        if ok:
            lo = mid
        else:
            hi, beyond = mid, msg
    if beyond is None:
        _, beyond, _ = attempt(integrator, law, speed, overburden, hi)
    return {
        "mode": [integrator, law],
        "speed_d_per_s": speed,
        "overburden_pa": overburden,
        "largest_stable_dt_over_tc": lo,
        "first_failure_dt_over_tc": hi,
        "beyond": beyond,
    }


def overlap_limit() -> dict:
    lo, hi = 4e4, 1e10
    history = []
    for _ in range(12):
        mid = math.sqrt(lo * hi)
        ok, msg, overlap = attempt("verlet", "walton_braun", 5000, mid, dt=1e-7)
        history.append(
            {"overburden_pa": mid, "valid": ok, "max_overlap_d": overlap, "message": msg}
        )
        if ok:
            lo = mid
        else:
            hi = mid
    return {
        "largest_valid_overburden_pa": lo,
        "first_invalid_overburden_pa": hi,
        "overlap_limit_d": 0.1,
        "bisection": history,
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    cases = [(i, law, v, p) for (i, law), v, p in product(MODES, SPEEDS, OVERBURDENS)]
    with ProcessPoolExecutor(2) as pool:
        corners = list(pool.map(largest_stable_ratio, cases))
        overburden = pool.submit(overlap_limit).result()
    limit = RunConfig().stability_limit
    doc = {
        "benchmark": "stability",
        "run_duration_s": DURATION,
        "config_check_limit_dt_over_tc": limit,
        "corners": corners,
        "overburden_validity": overburden,
    }
    for c in corners:
        print(
            f"{c['mode'][0]:10s} {c['mode'][1]:12s} {c['speed_d_per_s']:6d} d/s "
            f"{c['overburden_pa']:6d} Pa"
            f"  stable to dt/t_c = {c['largest_stable_dt_over_tc']}  "
            f"beyond: {str(c['beyond'])[:90]}"
        )
    print(f"overburden leaving validity: {overburden['first_invalid_overburden_pa']:.3g} Pa")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "stability.json").write_text(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
