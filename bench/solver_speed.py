"""Wall seconds per simulated second of the thesis scene (5000 d/s; 2, 15, 40 kPa).

Modes: modern (walton_braun + verlet, e = 0.7), faithful (snoflo1988 law + integrator,
K1/K2 = 0.45), and modern with numerics.dt = "auto" at the default tolerance 1e-4 and at
1e-2. One core (the kernels are serial), compile time excluded. The
peers run in the same benchmark run, after SNOFLO: the 1988 program built with gfortran -O2
(bench.fortran_peer, the same simulated time at each overburden) and, with the bench extra,
LAMMPS's gran/hooke on the same nine disks (bench.lammps_peer, 2 x 10^5 steps timed and
scaled to the 10^7 steps of a simulated second: it has no free-flight jumps).

    python -m bench.solver_speed [--duration 1.0] [--out bench/results] [--rounds 3] [--no-lammps]

SNOFLO, the 1988 program and LAMMPS alternate `rounds` times; each figure is its best round
(other tenants of the machine only ever slow a run down), and every round is kept.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import tempfile
import time
from pathlib import Path

from bench.output import machine
from bench.rounds import keep_best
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
    # modern with numerics.dt = "auto" (solver.timestep) at its default and a loose tolerance
    "auto": {"numerics": {"dt": "auto"}, "particles": {"restitution": 0.7}},
    "auto_1e-2": {"numerics": {"dt": "auto", "tolerance": 1e-2}, "particles": {"restitution": 0.7}},
}
MARKERS = {"modern": "o", "faithful": "s", "auto": "^", "auto_1e-2": "v"}
OVERBURDENS = (2000, 15000, 40000)
FIGURE = "wall_per_simulated_s"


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
        "dt": config.step,
        "dt_over_tc": config.dt_over_tc,
        "stress_ratio": sum(r["stress_ratio"] for r in rows) / len(rows),
        "contact_time_fraction": sum(r["contact_time_fraction"] for r in rows) / len(rows),
    }


def fortran(exe: Path, duration: float) -> list[dict]:
    """The 1988 program at each overburden (5000 d/s)."""
    from bench.fortran_peer import run

    return [run(exe, 5000, p, duration) for p in OVERBURDENS]


def lammps() -> list[dict]:
    """LAMMPS on the nine-disk scene at each overburden, per simulated second."""
    from bench.lammps_peer import measure

    out = []
    for p in OVERBURDENS:
        r = measure(3, 3, 4, 0.0, span_steps=200_000, overburden=p, jitter=0.0)
        per_step = r["wall_s"] / r["steps"]
        dt = config_for("modern", p, 1.0).step
        out.append({**r, "overburden_pa": p, "wall_per_simulated_s": per_step / dt})
    return out


def chart(results: list[dict], peers: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for mode, marker in MARKERS.items():
        rows = [r for r in results if r["mode"] == mode]
        ax.plot(
            [r["overburden_pa"] / 1000 for r in rows],
            [r["wall_per_simulated_s"] for r in rows],
            marker=marker,
            label=f"SNOFLO {mode}",
        )
    for name, style in (("fortran", "k--"), ("lammps", "k:")):
        if peers.get(name):
            ax.plot([r["overburden_pa"] / 1000 for r in peers[name]],
                    [r["wall_per_simulated_s"] for r in peers[name]], style, marker=".",
                    label={"fortran": "1988 program (gfortran -O2)",
                           "lammps": "LAMMPS gran/hooke"}[name])  # fmt: skip
    ax.axhline(0.5, color="green", ls="-.", label="goal at 40 kPa")
    ax.set_yscale("log")
    ax.set_xlabel("overburden [kPa]")
    ax.set_ylabel("wall s per simulated s (one core)")
    ax.set_title("Thesis scene, 5000 d/s, dt = 1e-7 s unless auto")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="simulated seconds per run")
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--rounds", type=int, default=3, help="alternations of the codes")
    parser.add_argument("--no-lammps", action="store_true", help="skip the LAMMPS peer")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with_lammps = not args.no_lammps and importlib.util.find_spec("lammps") is not None
    results: list[dict] = []
    peers: dict = {"fortran": [], "lammps": []}
    with tempfile.TemporaryDirectory(prefix="snoflo1988_build_") as folder:
        from bench.fortran_peer import build

        exe = build(Path(folder))
        for _ in range(args.rounds):  # the codes alternate, so a slow spell hits all of them
            ours = [measure(m, p, args.duration) for m in MODES for p in OVERBURDENS]
            results = keep_best(results, ours, FIGURE, lower=True)
            peers["fortran"] = keep_best(peers["fortran"], fortran(exe, args.duration), FIGURE,
                                         lower=True)  # fmt: skip
            if with_lammps:
                peers["lammps"] = keep_best(peers["lammps"], lammps(), FIGURE, lower=True)
    by_load = {r["overburden_pa"]: r for r in peers["fortran"]}
    for r in results:
        peer = by_load[r["overburden_pa"]]
        r["fortran_wall_per_simulated_s"] = peer["wall_per_simulated_s"]
        r["speedup_over_fortran"] = peer["wall_per_simulated_s"] / r["wall_per_simulated_s"]
        print(
            f"{r['mode']:9s} {r['overburden_pa']:6.0f} Pa  dt/t_c {r['dt_over_tc']:.3g}  "
            f"{r['wall_per_simulated_s']:6.3f} s/s  "
            f"{r['ns_per_step']:5.0f} ns/step  S/N {r['stress_ratio']:.3f}  1988 program "
            f"{peer['wall_per_simulated_s']:.2f} s/s: {r['speedup_over_fortran']:.1f}x"
        )
    for r in peers["lammps"]:
        print(f"LAMMPS    {r['overburden_pa']:6.0f} Pa  {r['wall_per_simulated_s']:6.3f} s/s")
    doc = {
        "benchmark": "solver_speed",
        **machine(),
        "rounds": args.rounds,
        "results": results,
        "peers": peers,
    }
    (out / "solver_speed.json").write_text(json.dumps(doc, indent=2))
    chart(results, peers, out / "solver_speed.png")


if __name__ == "__main__":
    main()
