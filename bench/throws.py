"""How often hard disks throw the block off its pile, by load number: the measurement behind
numerics.method = "auto"'s threshold (solver.method_choice.AUTO_LOAD_NUMBER).

The event-driven method alone on the thesis scene at 2 kPa (jitter 0.01 d), `--seeds` seeds a
shear speed, 4 s a run at 6000-8000 d/s and 10 s at 9000-12 000 d/s, in four intervals. A
throw comes at random in a run, so the figure is throws per simulated second; a run that
collapses instead (the guard stops it) is counted apart.

    python -m bench.throws [--seeds 8] [--out bench/results]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from bench.output import machine
from snoflo.solver import RunConfig
from snoflo.solver.method_choice import AUTO_LOAD_NUMBER
from snoflo.solver.run import Simulation

from .seeded import run_seed

LOAD = 2000.0
#: (shear speed [d/s], simulated seconds a run)
SCENES = ((6000.0, 4.0), (7000.0, 4.0), (8000.0, 4.0), (9000.0, 10.0), (10000.0, 10.0),
          (12000.0, 10.0))  # fmt: skip


def config(speed: float, seed: int, duration: float) -> RunConfig:
    return RunConfig.model_validate(
        {
            "scene": {"jitter": 0.01},
            "drive": {"overburden": LOAD, "shear_speed_d_per_s": speed},
            "numerics": {"method": "event_driven"},
            "run": {"duration": duration, "interval": duration / 4, "seed": seed},
        }
    )


def run_speed(speed: float, duration: float, seeds: int) -> dict:
    runs = []
    started = time.perf_counter()
    for seed in range(seeds):
        run = run_seed(config(speed, seed, duration))
        outcome = run.outcome(seed, with_error=False)
        outcome["simulated_s"] = run.simulated_s
        runs.append(outcome)
    simulated = sum(r["simulated_s"] for r in runs)
    thrown = sum(r.get("cause") == "flew_off" for r in runs)
    return {
        "shear_speed_d_per_s": speed,
        "load_number": config(speed, 0, duration).load_number,
        "duration": duration,
        "runs": runs,
        "thrown": thrown,
        "collapsed": sum(r.get("cause") in ("forced_elastic", "collision_rate") for r in runs),
        "simulated_s": simulated,
        "throws_per_simulated_s": thrown / simulated,
        "wall_s": time.perf_counter() - started,
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    Simulation(config(10000.0, 0, 0.04)).run()  # compile / load the cache
    results = []
    for speed, duration in SCENES:
        r = run_speed(speed, duration, args.seeds)
        results.append(r)
        print(
            f"{speed:6.0f} d/s  load number {r['load_number']:.4f}  thrown {r['thrown']}/"
            f"{args.seeds}  collapsed {r['collapsed']}  simulated {r['simulated_s']:.1f} s  "
            f"{r['throws_per_simulated_s']:.3f} throws/s",
            flush=True,
        )
    doc = {
        "benchmark": "throws",
        **machine(),
        "load_pa": LOAD,
        "seeds": args.seeds,
        "auto_load_number": AUTO_LOAD_NUMBER,
        "results": results,
    }
    (out / "throws.json").write_text(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
