"""Scaling with the number of free disks, on one and two cores: steps/s, particle-steps/s,
memory per disk, beside LAMMPS on the same cells in the same benchmark run.

    python -m bench.scaling [--out bench/results] [--repeats 3] [--rounds 2] [--no-lammps]

Cells ~10 rows deep whose width and columns grow with N (jitter 0.02 d, so that columns are
not copies of each other), 5000 d/s, 15 kPa, default step and default partitions (1 below
solver.config.PARTITION_FROM free disks, else 2). Each thread count runs in its own process
(NUMBA_NUM_THREADS is read when Numba starts); each size is timed over `repeats` consecutive
stretches after the first WARM_STEPS steps, the very steps LAMMPS is timed over
(bench.lammps_peer), and the best is kept, since other tenants of the machine only ever slow
a run down.
With the bench extra, LAMMPS (bench.lammps_peer: pair gran/hooke, one core) runs every cell
too; SNOFLO on one core, on two and LAMMPS alternate `rounds` times, each keeping its best.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from bench.lammps_peer import WARM_STEPS, timed_steps
from bench.output import save_figure
from bench.rounds import keep_best

SIZES = [
    (3, 3, 4),
    (4, 10, 10),
    (10, 100, 100),
    (10, 1000, 1000),
    (10, 10000, 10000),
    (10, 100000, 100000),
]  # rows, cols, width
THREADS = (1, 2)
FIGURE = "particle_steps_per_s"


def cell(rows: int, cols: int, width: int, extra: dict | None = None):
    """The scaling cell's RunConfig (15 kPa, 5000 d/s); `extra` adds config sections'
    fields (friction, dispersity, partitions)."""
    from snoflo.solver import RunConfig

    data: dict = {
        "scene": {"width": width, "rows": rows, "cols": cols, "jitter": 0.02},
        "drive": {"overburden": 15000},
        "run": {"duration": 1.0, "interval": 1.0},
    }
    for section, fields in (extra or {}).items():
        data[section] = {**data.get(section, {}), **fields}
    return RunConfig.model_validate(data)


def measure(rows: int, cols: int, width: int, repeats: int, extra: dict | None = None,
            start_steps: int = WARM_STEPS) -> dict:  # fmt: skip
    """Best of `repeats` timed stretches of one cell (in this process's thread count), from
    step `start_steps` on; `extra` adds config sections' fields (friction, dispersity)."""
    import numba

    from snoflo.solver import Simulation

    config = cell(rows, cols, width, extra)
    sim = Simulation(config)
    n = config.n_free
    # the steps LAMMPS times (bench.lammps_peer): the same stretch of the same flow
    dt = config.step
    t = start_steps * dt
    sim.advance_to(t)
    span = timed_steps(n) * dt
    walls, steps = [], 0
    for _ in range(repeats):
        steps0 = int(sim.state.counters[0]["steps"])
        started = time.perf_counter()
        t += span
        sim.advance_to(t)
        walls.append(time.perf_counter() - started)
        steps = int(sim.state.counters[0]["steps"]) - steps0
    wall = min(walls)
    state_bytes = sum(a.nbytes for a in sim.state.arrays().values())
    work_bytes = sum(getattr(a, "nbytes", 0) for a in sim.workspace)  # None, floats: 0
    return {
        "disks": n,
        "rows": rows,
        "width": width,
        "threads": numba.get_num_threads(),
        "partitions": config.partitions,
        "steps": steps,
        "wall_s": wall,
        "wall_s_all": walls,
        "steps_per_s": steps / wall,
        "particle_steps_per_s": steps * n / wall,
        "ns_per_particle_step": wall / max(steps * n, 1) * 1e9,
        "pairs_per_disk": sim.state.n_pairs / n,
        "overlaps_per_disk": int(sim.state.counters[0]["overlaps"]) / n,
        "start_steps": start_steps,
        "bytes_per_disk": (state_bytes + work_bytes) / n,
    }


def in_fresh_process(code: str, threads: int, *args: str):
    """The JSON that `code` prints last, run in a new Python with `threads` Numba threads
    (NUMBA_NUM_THREADS is read when Numba starts); `args` are its sys.argv[1:]."""
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, "-c", code, *args], env=env, check=True, capture_output=True, text=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_on_threads(threads: int, repeats: int) -> list[dict]:
    """Every size measured in a fresh process with `threads` Numba threads."""
    code = (
        "import json, sys\nfrom bench.scaling import SIZES, measure\n"
        "print(json.dumps([measure(*s, int(sys.argv[1])) for s in SIZES]))"
    )
    return in_fresh_process(code, threads, str(repeats))


def run_lammps() -> list[dict]:
    """Every size in LAMMPS, in a fresh process on one core (OMP_NUM_THREADS = 1)."""
    code = (
        "import json\nfrom bench.scaling import SIZES\nfrom bench.lammps_peer import measure\n"
        "print(json.dumps([measure(*s, 0.0, overburden=15000.0, jitter=0.02) for s in SIZES]))"
    )
    return in_fresh_process(code, 1)


def chart(results: list[dict], lammps: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for threads in THREADS:
        rows = [r for r in results if r["threads"] == threads]
        ax.plot(
            [r["disks"] for r in rows],
            [r["particle_steps_per_s"] for r in rows],
            "o-",
            label=f"SNOFLO, {threads} core{'s' if threads > 1 else ''}",
        )
    if lammps:
        ax.plot([r["disks"] for r in lammps], [r[FIGURE] for r in lammps], "ks--",
                label="LAMMPS gran/hooke, 1 core")  # fmt: skip
    ax.axhline(5e7, color="k", ls=":", lw=1, label="goal at 10^5, 1 core")
    ax.set_xscale("log")
    ax.set_xlabel("free disks N")
    ax.set_ylabel("particle-steps per second")
    ax.set_ylim(0, None)
    ax.legend(fontsize=8)
    ax.set_title("Scaling: 10 rows, 5000 d/s, 15 kPa")
    save_figure(fig, path)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=2, help="alternations of the codes")
    parser.add_argument("--no-lammps", action="store_true", help="skip the LAMMPS peer")
    args = parser.parse_args(argv)
    with_lammps = not args.no_lammps and importlib.util.find_spec("lammps") is not None
    results: list[dict] = []
    lammps: list[dict] = []
    for _ in range(args.rounds):  # the codes alternate, so a slow spell hits all of them
        ours = [r for threads in THREADS for r in run_on_threads(threads, args.repeats)]
        results = keep_best(results, ours, FIGURE)
        if with_lammps:
            lammps = keep_best(lammps, run_lammps(), FIGURE)
    peer = {r["disks"]: r for r in lammps}
    for r in results:
        if r["disks"] in peer:
            r["lammps_particle_steps_per_s"] = peer[r["disks"]][FIGURE]
            r["over_lammps_per_core"] = r[FIGURE] / r["threads"] / peer[r["disks"]][FIGURE]
    by_size = {}
    for r in results:
        by_size.setdefault(r["disks"], {})[r["threads"]] = r
        print(
            f"{r['disks']:7d} disks  {r['threads']} thread(s), {r['partitions']} part(s)  "
            f"{r['steps_per_s']:10.0f} steps/s  {r['particle_steps_per_s']:.3g} particle-steps/s"
            f"  {r['bytes_per_disk']:.0f} B/disk"
            + (f"  {r['over_lammps_per_core']:.2f}x LAMMPS per core" if r["disks"] in peer else "")
        )
    speedup = {
        str(n): rows[2]["particle_steps_per_s"] / rows[1]["particle_steps_per_s"]
        for n, rows in by_size.items()
    }
    print("two cores / one core:", {n: round(s, 2) for n, s in speedup.items()})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "scaling.json").write_text(
        json.dumps(
            {
                "benchmark": "scaling",
                "threads": list(THREADS),
                "repeats": args.repeats,
                "speedup_two_cores": speedup,
                "rounds": args.rounds,
                "results": results,
                "lammps": lammps,
            },
            indent=2,
        )
    )
    chart(results, lammps, out / "scaling.png")


if __name__ == "__main__":
    main()
