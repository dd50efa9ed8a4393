"""What a collision of the event-driven method costs as scenes grow: in cells (one event
per disk, lazy flights) from 160 to 1.6 x 10^5 free disks (1.6 x 10^6 with --largest), over
the all-pairs list beside it where that list is allowed (up to 10^3 disks).

    python -m bench.event_scaling [--out bench/results] [--repeats 3] [--largest 160000]

Cells 10 rows deep whose width grows with N (1.1 d a column, jitter 0.02 d), 2 kPa,
10^4 d/s, hard disks only, one core. The block's mass grows with the width, and under a heavy
block the collapse guard makes more collisions elastic (a fifth to a quarter at 16 000
disks): the guard's limits are raised here (`GUARD`), since the figure is the cost of a
collision, not a validation. Each scene first runs until its start lattice has
melted into a sheared flow (`WARM_UP_COLLISIONS` collisions per disk), then is timed over
`repeats` stretches of about 10 collisions per disk each, one kernel call's worth (a call
in cells starts by predicting every disk), and keeps the best (other tenants of the machine
only ever slow a run down). The all-pairs loop is timed on the same scenes by
raising solver.method_choice.MIN_CELL_COLUMNS for it.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from bench.output import machine
from snoflo.solver import RunConfig, method_choice
from snoflo.solver.run import Simulation

#: scenes' columns of free disks; the last (1.6 x 10^6 disks) only with --largest
COLUMNS = (16, 100, 160, 1600, 16_000, 160_000)
ROWS = 10
#: collisions a disk takes before the timing: the start lattice melts in about 20
WARM_UP_COLLISIONS = 30
#: collisions a disk takes in one timed stretch (solver.run.COLLISIONS_PER_DISK_PER_CALL)
TIMED_COLLISIONS = 10
#: collisions a disk has a second at 2 kPa and 10^4 d/s in the first ms (sizes stretches)
RATE_PER_DISK = 3000.0
#: the collapse guard's limits for this benchmark (numerics.max_elastic_fraction, ...)
GUARD = {"max_elastic_fraction": 0.9, "max_collision_rate": 1e3}


def config(cols: int) -> RunConfig:
    width = int(1.1 * cols) + 1
    return RunConfig.model_validate(
        {
            "scene": {"width": width, "rows": ROWS, "cols": cols, "jitter": 0.02},
            "drive": {"overburden": 2000.0, "shear_speed_d_per_s": 10_000.0},
            "numerics": {"method": "event_driven", **GUARD},
            "run": {"duration": 10.0, "interval": 10.0},
        }
    )


def _collisions(sim: Simulation) -> int:
    return int(sim.state.guard[0]["collisions"])


def measure(cols: int, repeats: int, cells: bool) -> dict:
    """Best wall time per collision of one scene, in cells or over all pairs."""
    saved = method_choice.MIN_CELL_COLUMNS
    if not cells:
        method_choice.MIN_CELL_COLUMNS = 10**9
    try:
        cfg = config(cols)
        sim = Simulation(cfg)
    finally:
        method_choice.MIN_CELL_COLUMNS = saved
    assert (sim.events.grid is not None) == cells
    n = cfg.n_free
    sim.advance_to(WARM_UP_COLLISIONS / RATE_PER_DISK)
    stretch = TIMED_COLLISIONS / RATE_PER_DISK
    per_collision = []
    for _ in range(repeats):
        c0 = _collisions(sim)
        started = time.perf_counter()
        sim.advance_to(sim.time + stretch)
        per_collision.append((time.perf_counter() - started) / (_collisions(sim) - c0))
    events = sim.events
    scratch = events.grid if cells else events.calendar
    scratch_bytes = sum(a.nbytes for a in scratch if hasattr(a, "nbytes"))
    if cells:
        scratch_bytes += sum(a.nbytes for a in events.disks)
    state_bytes = sum(a.nbytes for a in sim.state.arrays().values())
    return {
        "loop": "cells" if cells else "all_pairs",
        "disks": n,
        "width": cfg.scene.width,
        "us_per_collision": min(per_collision) * 1e6,
        "us_per_collision_all": [x * 1e6 for x in per_collision],
        "collisions_per_disk_per_s": _collisions(sim) / (sim.time * n),
        "forced_elastic_fraction": float(sim.state.guard[0]["forced_elastic"]) / _collisions(sim),
        "bytes_per_disk": (state_bytes + scratch_bytes) / n,
    }


def plot(doc: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for loop, marker in (("cells", "o"), ("all_pairs", "s")):
        rows = [r for r in doc["results"] if r["loop"] == loop]
        ax.plot([r["disks"] for r in rows], [r["us_per_collision"] for r in rows], marker=marker,
                label=loop.replace("_", " "))  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("free disks")
    ax.set_ylabel("wall time per collision [us]")
    ax.set_title("event-driven method, 2 kPa, 10^4 d/s, one core")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "event_scaling.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--largest", type=int, default=ROWS * COLUMNS[-2])
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for cols in COLUMNS:
        if ROWS * cols > args.largest:
            break
        loops = (True, False) if ROWS * cols <= method_choice.MAX_EVENT_DRIVEN_DISKS else (True,)
        for cells in loops:
            r = measure(cols, args.repeats, cells)
            results.append(r)
            print(
                f"{r['disks']:8d} disks  {r['loop']:9s}  "
                f"{r['us_per_collision']:7.2f} us/collision  "
                f"{r['collisions_per_disk_per_s']:6.0f} collisions/disk/s  "
                f"{r['forced_elastic_fraction']:.2f} elastic  "
                f"{r['bytes_per_disk']:6.0f} B/disk",
                flush=True,
            )
    doc = {"benchmark": "event_scaling", **machine(), "guard": GUARD, "results": results}
    (out / "event_scaling.json").write_text(json.dumps(doc, indent=2))
    plot(doc, out)


if __name__ == "__main__":
    main()
