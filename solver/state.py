"""The solver's state record and the scalar parameters its kernels read.

`SolverState` holds every array the time loop changes; it is exactly what a checkpoint
stores, and a run continued from it equals the uninterrupted run bit for bit.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .config import RunConfig
from .layout import (C_PROFILE_T, C_T, INT_SNOFLO1988, INT_VERLET, LAW_SNOFLO1988,
                     LAW_WALTON_BRAUN, N_CLOCK, N_COUNTERS, N_PARAMS, N_PROFILE, N_SUMS,
                     N_TOP, P_BIN_H, P_D, P_DT, P_FREE_FLIGHT, P_G, P_G_DISKS, P_INTEGRATOR,
                     P_K1, P_K2, P_L, P_LAW, P_MASS, P_MTOP, P_OVERLAP_MAX, P_PARTS, P_PROFILE_DT,
                     P_SKIN, P_U, P_VERLET_LIST, P_W, P_X_FLOOR, P_Y_CEILING, T_AY, T_Y,
                     T_Y_REF)
from .neighbours import PAIR_DTYPE, all_pairs, empty_history

#: pair-list capacity per free disk for a Verlet list, before it has to grow
LIST_SLOTS_PER_DISK = 6


class SolverState(NamedTuple):
    """Everything the time loop updates. Shapes: N free disks, P pair-list capacity, B bins."""

    pos: np.ndarray        #: (N, 2) centres [m], x in [0, L)
    vel: np.ndarray        #: (N, 2) velocities [m/s]
    acc: np.ndarray        #: (N, 2) accelerations at the last force evaluation [m/s^2]
    top: np.ndarray        #: (N_TOP,) top block, see layout.T_*
    clock: np.ndarray      #: (N_CLOCK,) simulated time and last profile sample [s]
    counters: np.ndarray   #: (N_COUNTERS,) int64 steps, jumps, overlaps, rebuilds
    pair_i: np.ndarray     #: (P,) int32 first disk of each listed pair
    pair_j: np.ndarray     #: (P,) int32 partner id (free disk > i, or wall disk)
    pair_hist: np.ndarray  #: (P, N_HIST) contact history, see layout.H_*
    n_pairs: np.ndarray    #: (1,) int64 live length of the pair list
    ref_pos: np.ndarray    #: (N, 2) centres when the Verlet list was built [m]
    sums: np.ndarray       #: (N_SUMS,) sums of the current averaging interval
    profile: np.ndarray    #: (B, N_PROFILE) y-profile sums of the current interval

    def copy(self) -> "SolverState":
        """A deep copy (the kernels change arrays in place)."""
        return SolverState(*(a.copy() for a in self))


def make_params(config: RunConfig) -> np.ndarray:
    """The kernels' parameter vector (layout.P_*), SI units."""
    p = config.particles
    d = p.diameter
    prm = np.zeros(N_PARAMS)
    prm[P_D] = d
    prm[P_MASS] = p.mass
    prm[P_K1] = p.k_load
    prm[P_K2] = p.k2
    prm[P_L] = config.scene.width * d
    prm[P_W] = config.scene.width
    prm[P_U] = config.shear_speed
    prm[P_MTOP] = config.top_mass
    prm[P_G] = config.drive.gravity
    prm[P_G_DISKS] = config.drive.gravity if config.drive.gravity_on_disks else 0.0
    prm[P_DT] = config.numerics.dt
    prm[P_LAW] = LAW_WALTON_BRAUN if config.numerics.contact_law == "walton_braun" else LAW_SNOFLO1988
    prm[P_INTEGRATOR] = INT_VERLET if config.numerics.integrator == "verlet" else INT_SNOFLO1988
    prm[P_FREE_FLIGHT] = 1.0 if config.numerics.free_flight else 0.0
    prm[P_OVERLAP_MAX] = config.numerics.overlap_limit * d
    prm[P_Y_CEILING] = config.ceiling_d * d
    prm[P_PROFILE_DT] = config.run.profile_every
    prm[P_BIN_H] = config.run.profile_bin * d
    prm[P_SKIN] = config.numerics.skin * d
    prm[P_VERLET_LIST] = 1.0 if config.search == "cell_list" else 0.0
    prm[P_X_FLOOR] = 0.0
    prm[P_PARTS] = config.partitions
    return prm


def initial_lattice(config: RunConfig) -> tuple[np.ndarray, np.ndarray]:
    """The thesis's start: centres (j d, i d), vx = u i / (rows + 1), vy = (-1)^n 0.001 vx.

    With scene.jitter > 0 every centre moves by a uniform random amount in +-jitter d,
    drawn from numpy's PCG64 seeded with run.seed.
    """
    sc = config.scene
    d = config.particles.diameter
    u = config.shear_speed
    rows, cols = np.meshgrid(np.arange(1, sc.rows + 1), np.arange(1, sc.cols + 1), indexing="ij")
    n = np.arange(1, config.n_free + 1)
    pos = np.column_stack([cols.ravel() * d, rows.ravel() * d]).astype(float)
    vx = u * rows.ravel() / (sc.rows + 1)
    vel = np.column_stack([vx, np.where(n % 2 == 0, 1.0, -1.0) * 0.001 * vx])
    if sc.jitter > 0.0:
        rng = np.random.Generator(np.random.PCG64(config.run.seed))
        pos += rng.uniform(-sc.jitter * d, sc.jitter * d, size=pos.shape)
    pos[:, 0] = np.mod(pos[:, 0], sc.width * d)
    return pos, vel


def initial_state(config: RunConfig) -> SolverState:
    """State at t = 0, before any force evaluation."""
    pos, vel = initial_lattice(config)
    n = config.n_free
    w = config.scene.width
    if config.search == "all_pairs":
        pair_i, pair_j = all_pairs(n, w)
        n_pairs = len(pair_i)
    else:
        capacity = LIST_SLOTS_PER_DISK * n + 4 * w + 64
        pair_i = np.zeros(capacity, dtype=PAIR_DTYPE)
        pair_j = np.zeros(capacity, dtype=PAIR_DTYPE)
        n_pairs = 0
    top = np.zeros(N_TOP)
    top[T_Y] = (config.scene.rows + 1 - 0.05) * config.particles.diameter
    top[T_Y_REF] = np.nan  # forces a list build at the first step
    top[T_AY] = -config.drive.gravity
    clock = np.zeros(N_CLOCK)
    clock[C_T] = 0.0
    clock[C_PROFILE_T] = 0.0
    return SolverState(
        pos=pos, vel=vel, acc=np.zeros((n, 2)), top=top, clock=clock,
        counters=np.zeros(N_COUNTERS, dtype=np.int64), pair_i=pair_i, pair_j=pair_j,
        pair_hist=empty_history(len(pair_i)), n_pairs=np.array([n_pairs], dtype=np.int64),
        ref_pos=pos.copy(), sums=np.zeros(N_SUMS),
        profile=np.zeros((config.profile_bins, N_PROFILE)))
