"""Every validation and performance benchmark in one command, JSON and PNG into one folder.

    python -m bench [--out bench/results] [--figures docs/figures] [--only NAME ...]

Runs, in order: solver_speed, checkpoints, results_file, accuracy, confidence, timestep,
stability, scaling, memory_order, renumbered_statistics, force_loop, friction_speed,
late_window, rheology, lammps_rheology, rheology_walls, methods, stiffness, throws,
event_scaling, campaign, figures, render, service, reliability and executors
(bench.interleaved and bench.instructions, which compare two checkouts, and
bench.screenshots, which photographs the web page, run on their own).
Each writes <name>.json (and its charts) into --out, except figures, which reads
campaign.json from --out and writes the validation page's figures, tables and
counting_agreement.json into --figures. service, reliability and executors start `snoflo
serve`; service also needs wrk, executors the `dask` extra, friction_speed, late_window,
lammps_rheology, rheology_walls and the LAMMPS columns of solver_speed and scaling the
`bench` extra (LAMMPS).
"""

from __future__ import annotations

import argparse
import importlib
import time

ORDER = (
    "solver_speed",
    "checkpoints",
    "results_file",
    "accuracy",
    "confidence",
    "timestep",
    "stability",
    "scaling",
    "memory_order",
    "renumbered_statistics",
    "force_loop",
    "friction_speed",
    "late_window",
    "rheology",
    "lammps_rheology",
    "rheology_walls",
    "methods",
    "stiffness",
    "throws",
    "event_scaling",
    "campaign",
    "figures",
    "render",
    "service",
    "reliability",
    "executors",
)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--figures", default="docs/figures", help="where figures puts its PNGs")
    parser.add_argument("--only", nargs="+", choices=ORDER, help="run just these")
    args = parser.parse_args(argv)
    for name in args.only or ORDER:
        started = time.perf_counter()
        print(f"== bench.{name}", flush=True)
        module = importlib.import_module(f"bench.{name}")
        if name == "figures":
            module.main(["--results", args.out, "--out", args.figures])
        else:
            module.main(["--out", args.out])
        print(f"== bench.{name}: {time.perf_counter() - started:.0f} s", flush=True)


if __name__ == "__main__":
    main()
