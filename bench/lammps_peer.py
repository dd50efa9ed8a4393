"""LAMMPS, the speed peer for large scenes, on SNOFLO's own scene: the same disks at the same
starting positions and velocities (taken from a SNOFLO simulation of the config), the same
fixed floor row, a top row moved as one block at the imposed speed and loaded by its weight,
periodic in x, the same stiffness, step and Coulomb friction.

    python -m bench.lammps_peer --rows 10 --cols 1000 --width 1000 [--friction 0.4]

What differs, and why it is the peer's best case rather than a handicap:
- Normal force: LAMMPS has no hysteretic (Walton-Braun) spring; it runs its linear spring
  k_n = K1 with a viscous dashpot set for the same restitution e (gamma_n = 2 zeta
  sqrt(k_n / m_eff), ln e = -pi zeta / sqrt(1 - zeta^2), m_eff = m / 2) — a law of the same
  cost per contact.
- Tangential force: `gran/hooke/history` (a linear spring k_t = SNOFLO's k_tangential with
  a Coulomb cap mu_p F_n, history per contact: LAMMPS's optimised linear-history style) and
  `granular` (`hooke` normal, `linear_history` tangential: the general style); frictionless
  scenes run `gran/hooke` (no history). Rotation: `fix nve/sphere disc` (I = m r^2 / 2).
- The top block: `fix aveforce` gives its disks one common vertical force (the disks' forces
  plus the weight m_top g), `fix setforce` holds its x speed; `fix nve` moves it (no spin).
- Neighbour lists: bin, rebuilt when a disk moved half the skin; pairs within a wall row
  are excluded, as in SNOFLO. The skin is set per run (SNOFLO's own 0.3 d, and 0.1 d).

The figure is free-disk steps per second of wall time of one `run`, best of `repeats`, after
WARM_STEPS steps (past LAMMPS's first spatial sort of the atoms), in one MPI rank with one
OpenMP thread (pair styles without /omp).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np


def _lammps():
    """The `lammps` class. The wheel's MPI library sits in the environment's lib/, which
    the loader does not search, so it is loaded first by path."""
    import ctypes
    import sys

    for name in ("libmpi.so.12", "libmpi.so"):
        path = os.path.join(sys.prefix, "lib", name)
        if os.path.exists(path):
            ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
            break
    from lammps import lammps

    return lammps


def damping_rate(restitution: float, k_n: float, m_eff: float) -> float:
    """gamma_n [1/s] of a linear spring-dashpot with restitution e for reduced mass m_eff:
    the dashpot force is m_eff gamma_n v_n."""
    log_e = math.log(restitution)
    zeta = -log_e / math.sqrt(math.pi**2 + log_e**2)
    return 2 * zeta * math.sqrt(k_n / m_eff)


def scene_from_config(data: dict):
    """The config's starting disks as SNOFLO builds them, or as they are at the checkpoint its
    run.start_from names: (config, free positions [m], velocities [m/s], spins [rad/s],
    diameters [m], floor x, top x, top y)."""
    from pathlib import Path

    from snoflo.solver import RunConfig, Simulation
    from snoflo.storage.runner import started_simulation

    config = RunConfig.model_validate(data)
    if config.run.start_from is None:
        sim = Simulation(config)
    else:  # the origin is found by its directory (no run directory of this one exists)
        sim, _ = started_simulation(config, Path(config.run.start_from.run) / "unused")
    d = config.particles.diameter
    n = config.n_free
    diam = 2 * sim.state.radius if sim.state.has("radius") else np.full(n, d)
    spin = sim.state.omega.copy() if sim.state.has("omega") else np.zeros(n)
    row = (np.arange(config.scene.width) + 0.5) * d
    top = sim.state.top[0]
    length = config.scene.width * d
    return (
        config,
        sim.state.pos.copy(),
        sim.state.vel.copy(),
        spin,
        diam,
        row,
        (row + top["x"]) % length,
        top["y"],
    )


#: the pair style of SNOFLO's linear dashpot: pair granular's hooke spring with the damping of
#: one restitution e for every pair (`damping coeff_restitution`, eta_n = 2 zeta sqrt(m_eff
#: K1)), the linear-history tangent without damping, and the floor frozen (`fix freeze`: a pair
#: with the floor has the disk's mass as its reduced mass, as in SNOFLO)
RESTITUTION = "granular/restitution"


def commands(config, pair: str, skin_d: float, top_atoms: int | None = None) -> list[str]:
    """The LAMMPS input after the atoms exist (types: 1 free, 2 floor, 3 top; `top_atoms` of
    type 3, by default the top row's W)."""
    p = config.particles
    d, m = p.diameter, p.mass
    gamma_n = damping_rate(math.sqrt(p.k_load / p.k2), p.k_load, m / 2)
    mu = p.friction
    k_t = p.kt
    load_per_disk = -config.top_mass * config.drive.gravity / (top_atoms or config.scene.width)
    if mu == 0:
        pair_lines = [f"pair_style gran/hooke {p.k_load} 0 {gamma_n} 0 0 0", "pair_coeff * *"]
    elif pair == "gran/hooke/history":
        pair_lines = [f"pair_style gran/hooke/history {p.k_load} {k_t} {gamma_n} 0 {mu} 0",
                      "pair_coeff * *"]  # fmt: skip
    elif pair == "granular":  # the general style: hooke (k_n, eta_n), a linear-history tangent
        eta_n = gamma_n * m / 2
        pair_lines = ["pair_style granular",
                      f"pair_coeff * * hooke {p.k_load} {eta_n} tangential linear_history "
                      f"{k_t} 0 {mu} damping velocity"]  # fmt: skip
    if pair == RESTITUTION:  # solver.contact.linear_dashpot's law, friction or none
        tangent = f"linear_history {k_t} 0 {mu}" if mu > 0 else "linear_nohistory 0 0"
        pair_lines = ["pair_style granular",
                      f"pair_coeff * * hooke {p.k_load} {math.sqrt(p.k_load / p.k2)} "
                      f"tangential {tangent} damping coeff_restitution"]  # fmt: skip
    frozen = ["group floor type 2", "fix still floor freeze"] if pair == RESTITUTION else []
    return [
        *pair_lines,
        *frozen,
        "comm_modify vel yes",
        f"neighbor {skin_d * d} bin",
        "neigh_modify delay 0 every 1 check yes exclude type 2 2 exclude type 3 3 exclude type 2 3",
        "group free type 1",
        "group top type 3",
        "fix move_free free nve/sphere disc",
        f"fix load top aveforce NULL {load_per_disk} NULL",
        "fix hold top setforce 0.0 NULL 0.0",
        "fix move_top top nve",
        "fix plane all enforce2d",
        f"timestep {config.step}",
        "thermo 0",
    ]


def build(data: dict, pair: str, skin_d: float, glue_d: float = 0.0):
    """A LAMMPS instance holding the scene of `data`, ready to run; and its config. With
    `glue_d` > 0 the walls are rough walls of glued grains: the free disks whose centres are
    within glue_d [d] of the floor row's line join the floor (frozen), those within glue_d of
    the top row's join the block (moving with it, as heavy as its row's disks)."""
    lammps = _lammps()
    config, pos, vel, spin, diam, floor_x, top_x, top_y = scene_from_config(data)
    d, m = config.particles.diameter, config.particles.mass
    w = config.scene.width
    length = w * d
    glued_floor = pos[:, 1] < glue_d * d
    glued_top = pos[:, 1] > top_y - glue_d * d
    free = ~(glued_floor | glued_top)
    n = int(free.sum())
    nf, nt = int(glued_floor.sum()), int(glued_top.sum())
    lmp = lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    for line in ("units si", "dimension 2", "atom_style sphere", "boundary p m p",
                 "atom_modify map array",
                 f"region box block 0 {length} {-d} {top_y + 2 * d} {-d / 2} {d / 2}",
                 "create_box 3 box"):  # fmt: skip
        lmp.command(line)
    # free disks, then the floor (its row, its glued grains), then the block (row, grains)
    x = np.zeros((n + nf + nt + 2 * w, 3))
    x[:, :2] = np.concatenate([pos[free], np.column_stack([floor_x, np.zeros(w)]),
                               pos[glued_floor], np.column_stack([top_x, np.full(w, top_y)]),
                               pos[glued_top]])  # fmt: skip
    v = np.zeros_like(x)
    v[:n, :2] = vel[free]
    v[n + w + nf :, 0] = config.shear_speed
    floor_atoms, top_atoms = w + nf, w + nt
    types = [1] * n + [2] * floor_atoms + [3] * top_atoms
    ids = list(range(1, len(x) + 1))
    lmp.create_atoms(len(x), ids, types, x.ravel().tolist(), v.ravel().tolist())
    # masses in proportion to area (the free disks' m for diameter d), radii per disk
    diameters = np.concatenate([diam[free], np.full(w, d), diam[glued_floor], np.full(w, d),
                                diam[glued_top]])  # fmt: skip
    masses = m * (diameters / d) ** 2
    masses[n + floor_atoms :] = config.top_mass / top_atoms  # one acceleration for the block
    masses[n : n + floor_atoms] = m  # the floor does not move; its mass enters no force
    rad = lmp.numpy.extract_atom("radius")
    rmass = lmp.numpy.extract_atom("rmass")
    rad[:] = diameters / 2
    rmass[:] = masses
    lmp.numpy.extract_atom("omega")[:n, 2] = spin[free]
    for line in commands(config, pair, skin_d, top_atoms):
        lmp.command(line)
    return lmp, config


#: steps before timing: past LAMMPS's first spatial sort of the atoms (every 1000 steps by
#: default), which a large scene needs to run at its speed. bench.scaling times SNOFLO over
#: the same steps (`timed_steps`): the cell starts compressed under the block, nearly every
#: disk in contact, and the cost of a step falls by half as it dilates into shear flow, so
#: two codes, or two sizes, compare only at the same time after the start
WARM_STEPS = 1100


def timed_steps(n_free: int) -> int:
    """Steps of one timed stretch of a cell of n_free disks (each code takes the best of a
    few consecutive stretches after WARM_STEPS)."""
    return 200 if n_free > 10_000 else (1000 if n_free > 1000 else 10_000)


def measure(rows: int, cols: int, width: int, friction: float, dispersity: float = 0.0,
            pair: str = "gran/hooke/history", skin_d: float = 0.3, repeats: int = 3,
            span_steps: int | None = None, overburden: float = 15000.0,
            jitter: float = 0.02, start_steps: int = WARM_STEPS) -> dict:  # fmt: skip
    """Best of `repeats` timed runs of a cell (by default the scaling cell: 15 kPa,
    5000 d/s) in LAMMPS, from step `start_steps` on."""
    data = {"scene": {"width": width, "rows": rows, "cols": cols, "jitter": jitter,
                      "polydispersity": dispersity},
            "particles": {"friction": friction}, "drive": {"overburden": overburden},
            "run": {"duration": 1.0, "interval": 1.0}}  # fmt: skip
    lmp, config = build(data, pair, skin_d)
    n = config.n_free
    steps = span_steps or timed_steps(n)
    lmp.command(f"run {start_steps}")
    walls = []
    for _ in range(repeats):
        started = time.perf_counter()
        lmp.command(f"run {steps} pre no post no")
        walls.append(time.perf_counter() - started)
    lmp.close()
    wall = min(walls)
    return {"peer": "lammps", "pair": pair if friction else "gran/hooke", "skin_d": skin_d,
            "disks": n, "rows": rows, "width": width, "friction": friction,
            "polydispersity": dispersity, "start_steps": start_steps, "steps": steps,
            "wall_s": wall, "wall_s_all": walls,
            "particle_steps_per_s": steps * n / wall,
            "ns_per_particle_step": wall / (steps * n) * 1e9}  # fmt: skip


def main(argv=None) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=10)
    parser.add_argument("--cols", type=int, default=1000)
    parser.add_argument("--width", type=int, default=1000)
    parser.add_argument("--friction", type=float, default=0.4)
    parser.add_argument("--polydispersity", type=float, default=0.0)
    parser.add_argument("--pair", default="gran/hooke/history",
                        choices=("gran/hooke/history", "granular"))  # fmt: skip
    parser.add_argument("--skin", type=float, default=0.3, help="[d]")
    args = parser.parse_args(argv)
    print(json.dumps(measure(args.rows, args.cols, args.width, args.friction,
                             args.polydispersity, args.pair, args.skin)))  # fmt: skip


if __name__ == "__main__":
    main()
