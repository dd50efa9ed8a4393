"""What the disks' memory order costs a long run, and what renumbering them in space
(solver.ordering) gives back: the scaling cell (10 rows, 5000 d/s, 15 kPa, in two parts,
the scenes that renumber, on one thread) run twice side by side, as it runs (renumbered
every few list rebuilds) and with the renumbering turned off, each timed early and at
`--late-ms`.

    python -m bench.memory_order [--out bench/results] [--late-ms 20] [--cols 1000 10000]
        [--shuffled-cols 1000 10000 100000]

A cell starts with its disks numbered row by row, which is also their order in space; as it
shears they mix, and without renumbering a disk's neighbours drift away from it in memory.
The two runs differ only in rounding (tests/test_ordering.py), so they reach the same state
of compaction at the same time. Then, for each of `--shuffled-cols`, the worst case a long
run could drift to: the early state timed as it is (lattice order), with its disks in a
random order (the pair list renumbered with them), and that random order renumbered in space
(solver.ordering.renumber). Each figure is the best of seven stretches of 1000 steps
(ns per particle-step), the two runs' stretches taken in turn. `seconds_to_late` is each
run's wall time from the early window to the late one, taken one run after the other.

Writes memory_order.json.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from snoflo.solver import Simulation
from snoflo.solver.ordering import renumber
from snoflo.solver.params import make_params
from snoflo.solver.state import SolverState

from .lammps_peer import WARM_STEPS
from .output import machine
from .scaling import cell

STRETCH_STEPS = 1000
#: stretches of each run per window: this machine's speed drifts within seconds
REPEATS = 7


def stretch(sim: Simulation) -> float:
    """One stretch of STRETCH_STEPS steps [ns per particle-step]."""
    steps0 = int(sim.state.counters[0]["steps"])
    started = time.perf_counter()
    sim.advance_to(sim.time + STRETCH_STEPS * sim.config.step)
    wall = time.perf_counter() - started
    steps = int(sim.state.counters[0]["steps"]) - steps0
    return wall / (steps * sim.config.n_free) * 1e9


def timed(runs: dict[str, Simulation], repeats: int = REPEATS) -> dict[str, float]:
    """Best of `repeats` stretches of each run, in turn, the first of each pair alternating
    [ns per particle-step]."""
    best = dict.fromkeys(runs, float("inf"))
    names = list(runs)
    for k in range(repeats):
        for name in names if k % 2 == 0 else names[::-1]:
            best[name] = min(best[name], stretch(runs[name]))
    return best


def measure(cols: int, late_ms: float) -> dict:
    import numba

    numba.set_num_threads(1)
    config = cell(10, cols, cols, {"numerics": {"partitions": 2}})
    n = config.n_free
    runs = {
        "renumbered": Simulation(config),
        "unrenumbered": Simulation(config, params=make_params(config)._replace(sort_every=0)),
    }
    for sim in runs.values():
        sim.advance_to(WARM_STEPS * config.step)
    early = timed(runs)
    seconds = {}
    for name, sim in runs.items():
        started = time.perf_counter()
        sim.advance_to(late_ms * 1e-3)
        seconds[name] = time.perf_counter() - started
    late = timed(runs)
    state = runs["renumbered"].state
    row = {
        "disks": n,
        "late_ms": late_ms,
        "ns_per_particle_step": {"early": early, "late": late},
        "overlaps_per_disk_late": int(state.counters[0]["overlaps"]) / n,
        "listed_pairs_per_disk_late": state.n_pairs / n,
        "rebuilds_to_late": int(state.counters[0]["rebuilds"]),
        "seconds_to_late": seconds,
        "late_unrenumbered_over_renumbered": late["unrenumbered"] / late["renumbered"],
        "early_unrenumbered_over_renumbered": early["unrenumbered"] / early["renumbered"],
    }
    print(f"{n} disks, ns per particle-step, renumbered / not: early {early['renumbered']:.1f} / "
          f"{early['unrenumbered']:.1f}, at {late_ms:g} ms {late['renumbered']:.1f} / "
          f"{late['unrenumbered']:.1f}", flush=True)  # fmt: skip
    return row


def shuffled(st: SolverState, seed: int = 1) -> SolverState:
    """`st` (smooth disks of one size, no ids) with its disks in a random order and its pair
    list renumbered with them and sorted again, each pair with its history."""
    n = len(st.pos)
    order = np.random.default_rng(seed).permutation(n)  # new slot k holds old disk order[k]
    new_slot = np.empty(n, dtype=np.int64)
    new_slot[order] = np.arange(n)
    live = st.n_pairs
    pi, pj = st.pair_i[:live].astype(np.int64), st.pair_j[:live].astype(np.int64)
    ni = new_slot[pi]
    nj = np.where(pj < n, new_slot[np.minimum(pj, n - 1)], pj)
    swap = (pj < n) & (nj < ni)
    first, second = np.where(swap, nj, ni), np.where(swap, ni, nj)
    key = np.lexsort((second, first))
    pair_i, pair_j, hist = st.pair_i.copy(), st.pair_j.copy(), st.pair_hist.copy()
    pair_i[:live], pair_j[:live], hist[:live] = first[key], second[key], st.pair_hist[:live][key]
    return st._replace(pos=st.pos[order], vel=st.vel[order], acc=st.acc[order],
                       ref_pos=st.ref_pos[order], pair_i=pair_i, pair_j=pair_j,
                       pair_hist=hist)  # fmt: skip


def measure_shuffled(cols: int) -> dict:
    """The early window in lattice order, shuffled, and shuffled then renumbered."""
    import numba

    numba.set_num_threads(1)
    config = cell(10, cols, cols, {"numerics": {"partitions": 2}})
    off = make_params(config)._replace(sort_every=0)
    lattice = Simulation(config, params=off)
    lattice.advance_to(WARM_STEPS * config.step)
    mixed = shuffled(lattice.state)
    runs = {"lattice order": lattice}
    runs["shuffled"] = Simulation(config, state=mixed.copy(), record=lattice.record, params=off)
    runs["renumbered"] = Simulation(config, state=mixed.copy(), record=lattice.record, params=off)
    renumber(runs["renumbered"].state, off, runs["renumbered"].workspace)
    best = timed(runs)
    print(f"{config.n_free} disks early, ns per particle-step: " + ", ".join(
        f"{name} {ns:.1f}" for name, ns in best.items()), flush=True)  # fmt: skip
    return {"disks": config.n_free, "ns_per_particle_step": best,
            "shuffled_over_lattice": best["shuffled"] / best["lattice order"],
            "renumbered_over_lattice": best["renumbered"] / best["lattice order"]}  # fmt: skip


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--late-ms", type=float, default=20.0)
    parser.add_argument("--cols", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--shuffled-cols", type=int, nargs="+", default=[1000, 10000, 100000])
    args = parser.parse_args(argv)
    rows = [measure(c, args.late_ms) for c in args.cols]
    worst = [measure_shuffled(c) for c in args.shuffled_cols]
    doc = {"benchmark": "memory_order", "scene": "scaling cell, 10 rows, 5000 d/s, 15 kPa, "
           "two partitions, one thread", "stretch_steps": STRETCH_STEPS, **machine(),
           "results": rows, "shuffled": worst}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "memory_order.json").write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
