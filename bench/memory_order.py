"""How much of a long run's slowdown is the disks' memory order: the scaling cell (10 rows,
5000 d/s, 15 kPa, one partition, one core) timed early, late, and late again with its disks
renumbered in space.

    python -m bench.memory_order [--out bench/results] [--late-ms 20] [--cols 1000 10000]

A cell starts with its disks numbered row by row, which is also their order in space; as it
shears they mix, and a disk's neighbours drift away from it in memory. At `--late-ms` the
state is timed, then its disks are renumbered column by column (columns a diameter wide, by
height within each), the pair list carried over to the new numbers, and timed again from the
same state: the difference is what memory order costs, the rest of the late slowdown is the
contacts the compacted cell has. The renumbered run is another run (other bits); only its
speed is measured. Each figure is the best of three stretches of 1000 steps (ns per
particle-step).

Writes memory_order.json.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from snoflo.solver import Simulation
from snoflo.solver.state import SolverState

from .lammps_peer import WARM_STEPS
from .output import machine
from .scaling import cell

STRETCH_STEPS = 1000


def timed(sim: Simulation, repeats: int = 3) -> float:
    """Best of `repeats` stretches of STRETCH_STEPS steps [ns per particle-step]."""
    best = float("inf")
    n = sim.config.n_free
    for _ in range(repeats):
        steps0 = int(sim.state.counters[0]["steps"])
        started = time.perf_counter()
        sim.advance_to(sim.time + STRETCH_STEPS * sim.config.step)
        wall = time.perf_counter() - started
        steps = int(sim.state.counters[0]["steps"]) - steps0
        best = min(best, wall / (steps * n) * 1e9)
    return best


def renumbered(st: SolverState, d: float) -> SolverState:
    """`st` with its free disks numbered column by column (then by height), its pair list
    re-sorted on the new numbers with each pair's history, and marked for a rebuild."""
    n = len(st.pos)
    order = np.lexsort((st.pos[:, 1], np.floor(st.pos[:, 0] / d)))
    new_id = np.empty(n, dtype=np.int64)
    new_id[order] = np.arange(n)
    live = st.n_pairs
    pi = st.pair_i[:live].astype(np.int64)
    pj = st.pair_j[:live].astype(np.int64)
    ni = new_id[pi]
    nj = np.where(pj < n, new_id[np.minimum(pj, n - 1)], pj)
    swap = (pj < n) & (nj < ni)  # the pair's first disk is its lower id
    first, second = np.where(swap, nj, ni), np.where(swap, ni, nj)
    key = np.lexsort((second, first))
    pair_i, pair_j, hist = st.pair_i.copy(), st.pair_j.copy(), st.pair_hist.copy()
    pair_i[:live], pair_j[:live] = first[key], second[key]
    hist[:live] = st.pair_hist[:live][key]
    tan = st.pair_tan.copy()
    if len(tan):  # the stretch is along t = (-n_y, n_x) of n from the first disk to the second
        tan[:live] = st.pair_tan[:live][key] * np.where(swap[key], -1.0, 1.0)
    top = st.top.copy()
    top["y_ref"] = np.nan

    def per_disk(a: np.ndarray) -> np.ndarray:
        return a[order] if len(a) == n else a

    return st._replace(
        pos=per_disk(st.pos), vel=per_disk(st.vel), acc=per_disk(st.acc),
        ref_pos=per_disk(st.ref_pos), omega=per_disk(st.omega), alpha=per_disk(st.alpha),
        radius=per_disk(st.radius), pair_i=pair_i, pair_j=pair_j, pair_hist=hist, pair_tan=tan,
        top=top,
    )  # fmt: skip


def measure(cols: int, late_ms: float) -> dict:
    config = cell(10, cols, cols, {"numerics": {"partitions": 1}})
    n = config.n_free
    sim = Simulation(config)
    sim.advance_to(WARM_STEPS * config.step)
    early = timed(sim)
    early_overlaps = int(sim.state.counters[0]["overlaps"]) / n
    started = time.perf_counter()
    sim.advance_to(late_ms * 1e-3)
    to_late = time.perf_counter() - started
    late = timed(sim)
    late_overlaps = int(sim.state.counters[0]["overlaps"]) / n
    pairs = sim.state.n_pairs / n
    sim.state = renumbered(sim.state, config.particles.diameter)
    late_sorted = timed(sim)
    row = {
        "disks": n,
        "late_ms": late_ms,
        "ns_per_particle_step": {"early": early, "late": late, "late_renumbered": late_sorted},
        "overlaps_per_disk": {"early": early_overlaps, "late": late_overlaps},
        "listed_pairs_per_disk_late": pairs,
        "late_over_early": late / early,
        "renumbered_over_early": late_sorted / early,
        "seconds_to_late": to_late,
    }
    print(f"{n} disks: {early:.1f} ns early, {late:.1f} at {late_ms:g} ms, {late_sorted:.1f} "
          f"renumbered; overlaps per disk {early_overlaps:.2f} -> {late_overlaps:.2f}",
          flush=True)  # fmt: skip
    return row


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--late-ms", type=float, default=20.0)
    parser.add_argument("--cols", type=int, nargs="+", default=[1000, 10000])
    args = parser.parse_args(argv)
    rows = [measure(c, args.late_ms) for c in args.cols]
    doc = {"benchmark": "memory_order", "scene": "scaling cell, 10 rows, 5000 d/s, 15 kPa, "
           "one partition, one core", "stretch_steps": STRETCH_STEPS, **machine(),
           "results": rows}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "memory_order.json").write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
