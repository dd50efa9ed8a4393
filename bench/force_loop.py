"""The force evaluation on its own, early and late in a run, and what its machine code is.

    python -m bench.force_loop [--out bench/results] [--cols 1000] [--late-ms 20]

The scaling cell (10 rows, 5000 d/s, 15 kPa) of `--cols` columns in one part (the loop
inline, as scenes under 10⁴ disks run it) is run to step 1100 and on to `--late-ms`. At
each, seven rounds in turn of: 500 steps (ns per particle-step), then 200 evaluations of
the state reached, the pair histories put back before each, then the put-back alone, which
is taken off; the best round of each counts. The evaluation is given in ns per disk, per
listed pair and per touching pair. Last, the census of the evaluation's machine code as
compiled for this processor: scalar and packed square roots, divisions and
multiplications, gathers, and instructions on 128-, 256- and 512-bit registers, which says
whether the compiler vectorised the loop (the whole evaluation is counted: the zeroing of
the forces and counts before the loop is contiguous, and is vectorised).

Writes force_loop.json.
"""

from __future__ import annotations

import json
import re
import time

from .lammps_peer import WARM_STEPS
from .late_window import window_parser
from .output import machine
from .scaling import cell

ROWS = 10
REPEATS = 7
STEPS = 500
EVALUATIONS = 200
#: what the census counts: mnemonic or register patterns in the assembly
CENSUS = {
    "sqrt, scalar": r"\bvsqrtsd\b",
    "sqrt, packed": r"\bvsqrtpd\b",
    "div, scalar": r"\bvdivsd\b",
    "div, packed": r"\bvdivpd\b",
    "mul, scalar": r"\bvmulsd\b",
    "mul, packed": r"\bvmulpd\b",
    "gathers": r"\bvgather\w+",
    "on xmm (128 bit)": r"%xmm\d",
    "on ymm (256 bit)": r"%ymm\d",
    "on zmm (512 bit)": r"%zmm\d",
}


def _kernels():
    """An uncached evaluation loop (its assembly can be read back) and the put-back alone."""
    from numba import njit

    from snoflo.solver.forces import evaluate_forces
    from snoflo.solver.jit import JIT_OPTIONS

    options = {**JIT_OPTIONS, "cache": False}

    @njit(**options)
    def put_back(hist, saved):
        for k in range(saved.shape[0]):
            hist[k] = saved[k]

    @njit(**options)
    def evaluations(st, prm, ws, saved, reps):
        for _ in range(reps):
            put_back(st.pair_hist, saved)
            evaluate_forces(st, prm, ws, 0.0, 0.0)

    @njit(**options)
    def once(st, prm, ws):
        evaluate_forces(st, prm, ws, 0.0, 0.0)

    return put_back, evaluations, once


def window(sim, kernels) -> dict:
    """The step and the evaluation alone at the run's current state, each the best of
    REPEATS stretches taken in turn (this machine's speed drifts within seconds)."""
    put_back, evaluations, _ = kernels
    prm = sim.params
    n = sim.config.n_free
    start_ms = sim.time * 1e3
    step = evaluation = alone = float("inf")
    for _ in range(REPEATS):
        started = time.perf_counter()
        sim.advance_to(sim.time + STEPS * sim.config.step)
        step = min(step, time.perf_counter() - started)
        st, ws = sim.state, sim.workspace
        saved = st.pair_hist.copy()
        evaluations(st, prm, ws, saved, 1)
        started = time.perf_counter()
        evaluations(st, prm, ws, saved, EVALUATIONS)
        evaluation = min(evaluation, time.perf_counter() - started)
        started = time.perf_counter()
        for _ in range(EVALUATIONS):
            put_back(st.pair_hist, saved)
        alone = min(alone, time.perf_counter() - started)
        # the run goes on from its own histories (the forces are those of its state)
        put_back(st.pair_hist, saved)
    touching = int(ws.ev[0]["overlaps"])
    listed = int(st.counters[0]["n_pairs"])
    step_ns = step / (STEPS * n) * 1e9
    per_eval = max(evaluation - alone, 0.0) / EVALUATIONS * 1e9
    return {
        "from_ms": start_ms,
        "to_ms": sim.time * 1e3,
        "step_ns_per_particle_step": step_ns,
        "evaluation_ns_per_disk": per_eval / n,
        "evaluation_ns_per_listed_pair": per_eval / listed,
        "evaluation_ns_per_touching_pair": per_eval / max(touching, 1),
        "evaluation_share_of_step": per_eval / n / step_ns,
        "listed_pairs_per_disk": listed / n,
        "touching_pairs_per_disk": touching / n,
    }


def census(sim, kernels) -> dict:
    """Instruction counts of the compiled evaluation (CENSUS)."""
    once = kernels[2]
    once(sim.state, sim.params, sim.workspace)
    asm = once.inspect_asm(once.signatures[0])
    return {name: len(re.findall(pattern, asm)) for name, pattern in CENSUS.items()}


def main(argv=None) -> None:
    import numba

    from snoflo.solver import Simulation

    args = window_parser(__doc__.splitlines()[0]).parse_args(argv)
    numba.set_num_threads(1)
    config = cell(ROWS, args.cols, args.cols, {"numerics": {"partitions": 1}})
    sim = Simulation(config)
    kernels = _kernels()
    rows = {}
    for name, t in (("early", WARM_STEPS * config.step), ("late", args.late_ms * 1e-3)):
        sim.advance_to(t)
        rows[name] = window(sim, kernels)
        r = rows[name]
        print(f"{name:5s} {r['from_ms']:6.2f} ms: step {r['step_ns_per_particle_step']:.1f} ns, "
              f"evaluation {r['evaluation_ns_per_disk']:.1f} ns a disk "
              f"({100 * r['evaluation_share_of_step']:.0f} %), "
              f"{r['evaluation_ns_per_listed_pair']:.2f} ns a listed pair, "
              f"{r['evaluation_ns_per_touching_pair']:.1f} a touching one "
              f"({r['touching_pairs_per_disk']:.2f} a disk)", flush=True)  # fmt: skip
    counts = census(sim, kernels)
    print("census:", ", ".join(f"{k} {v}" for k, v in counts.items()))
    doc = {"benchmark": "force_loop", "cell": f"{ROWS} rows x {args.cols}, 5000 d/s, 15 kPa",
           "n_free": config.n_free, **machine(), "cpu_name": numba.config.CPU_NAME
           or _host_cpu(), "windows": rows, "census": counts}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "force_loop.json").write_text(json.dumps(doc, indent=1))


def _host_cpu() -> str:
    import llvmlite.binding as llvm

    return llvm.get_host_cpu_name()


if __name__ == "__main__":
    main()
