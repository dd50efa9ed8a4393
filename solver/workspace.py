"""Scratch arrays of the compiled loop, allocated once per run from Python.

The kernels are compiled without Numba's reference-counting runtime (see jit.py), so they
cannot allocate: every temporary lives here. Nothing here is state: a checkpoint skips it.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .forces import N_EVAL
from .layout import N_HIST, N_PART_SUMS, P_D, P_L, P_PARTS, P_SKIN, P_W, P_Y_CEILING
from .neighbours import PAIR_DTYPE

#: largest number of partners one disk can have within d + skin (2-D, skin <= 0.45 d)
MAX_CANDIDATES = 64


class Workspace(NamedTuple):
    """Temporaries; shapes: N free disks, W wall disks per row, P list capacity, C cells,
    R parts (params[P_PARTS])."""

    frc: np.ndarray         #: (N, 2) contact forces [N]
    touch: np.ndarray       #: (R, 2, N + 2W) int8 active contacts, overlapping pairs per body
    spill_j: np.ndarray     #: (P,) int32 disk of a higher part an entry adds to (R > 1)
    spill_f: np.ndarray     #: (P, 2) that entry's force on the disk [N]
    spill_flags: np.ndarray  #: (P,) int8 that entry: 1 active + 2 overlapping
    spill_span: np.ndarray  #: (R, 2) int64 first slot and count of each part's spills
    parts: np.ndarray       #: (R, N_EVAL) what each part's force evaluation reports
    part_sums: np.ndarray   #: (R, N_PART_SUMS) results of each part's disk loops
    ev: np.ndarray          #: (N_EVAL,) what a force evaluation reports
    list_i: np.ndarray      #: (P,) int32 new list under construction
    list_j: np.ndarray      #: (P,) int32
    list_hist: np.ndarray   #: (P, N_HIST)
    cell_start: np.ndarray  #: (C + 1,) int64 first slot of each cell
    cell_fill: np.ndarray   #: (C,) int64 fill pointer of each cell
    cell_of: np.ndarray     #: (N,) int64 cell of each disk
    cell_disks: np.ndarray  #: (N,) int64 disks sorted by cell
    candidates: np.ndarray  #: (MAX_CANDIDATES,) int64 partners of one disk


def max_cells(params: np.ndarray) -> int:
    """Cells of the largest grid a list build can need (the cell up to its ceiling)."""
    reach = params[P_D] + params[P_SKIN]
    nx = max(1, int(params[P_L] / reach))
    ny = int((params[P_Y_CEILING] + reach) / reach) + 2
    return nx * ny


def make_workspace(n_free: int, params: np.ndarray, capacity: int) -> Workspace:
    """Scratch arrays for a run of n_free disks and a pair list of `capacity`."""
    cells = max_cells(params)
    n_wall = int(params[P_W])
    n_parts = int(params[P_PARTS])
    spill = capacity if n_parts > 1 else 0
    return Workspace(
        frc=np.zeros((n_free, 2)),
        touch=np.zeros((n_parts, 2, n_free + 2 * n_wall), dtype=np.int8),
        spill_j=np.zeros(spill, dtype=PAIR_DTYPE), spill_f=np.zeros((spill, 2)),
        spill_flags=np.zeros(spill, dtype=np.int8),
        spill_span=np.zeros((n_parts, 2), dtype=np.int64), parts=np.zeros((n_parts, N_EVAL)),
        part_sums=np.zeros((n_parts, N_PART_SUMS)),
        ev=np.zeros(N_EVAL), list_i=np.zeros(capacity, dtype=PAIR_DTYPE),
        list_j=np.zeros(capacity, dtype=PAIR_DTYPE), list_hist=np.zeros((capacity, N_HIST)),
        cell_start=np.zeros(cells + 1, dtype=np.int64), cell_fill=np.zeros(cells, dtype=np.int64),
        cell_of=np.zeros(n_free, dtype=np.int64), cell_disks=np.zeros(n_free, dtype=np.int64),
        candidates=np.zeros(MAX_CANDIDATES, dtype=np.int64))
