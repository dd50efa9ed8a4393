"""Disks renumbered in space: the free disks of a scene of several parts (the large scenes,
solver.forces) are stored in the order of the cells they lie in, so that a disk's neighbours
lie near it in memory. Only the kernels of such scenes hold this code (`threads_only`): the
others compile none of it.

A flow can mix its disks: started in lattice order, a disk's partners may drift far apart
in the arrays, and once the state outgrows the caches every such pair costs a cache miss
(docs/notes/speed-experiments.md measures when it does). Every `prm.sort_every`-th list rebuild
(counted by the state's rebuild counter, so a resumed run sorts where the uninterrupted one
did) first moves every per-disk array into cell order, column by column of cells in a cell
wider than tall (row by row otherwise), keeping the order of the disks within a cell. The
pair list is renumbered with them and sorted again, each pair keeping its history, so the
rebuild that follows carries every contact over as it always does.

`st.ids` holds the permanent id of the disk in each slot (its index in the lattice it
started from): whatever leaves the run (snapshots, contact lists, failures) speaks of the
ids, never of the slots. The kernels sort only a state that carries ids.
"""

import numpy as np

from .grains import has
from .jit import inlined, internal, kernel, threads_only
from .neighbours import bin_disks, cell_grid


@inlined
def sort_if_due(st, prm, ws):
    """Renumber the disks in space if this rebuild is one of every prm.sort_every (and the
    state carries ids, and the last move left no disk out of the cell: its failure names
    the slot the move noted)."""
    if prm.sort_every <= 0 or not has(st.ids):
        return
    if st.counters[0].rebuilds % prm.sort_every != 0:
        return
    for c in range(prm.parts):
        if ws.part_sums[c].bad >= 0:
            return
    _sort_where_parts(ws.threads, st, prm, ws)


@kernel
def renumber(st, prm, ws):
    """Renumber the disks of `st` in space now, outside any rebuild (its ids, where it
    carries them, move with the disks): the pair list stays valid, renumbered with them."""
    _sort_in_space(st, prm, ws)


@internal
def _sort_in_space(st, prm, ws):
    """Move every per-disk array of `st` into cell order and renumber the pair list."""
    _cell_order(st.pos, st.top[0].y, prm, ws)
    perm, tmp = ws.cell_disks, ws.frc
    for a in (st.pos, st.vel, st.acc, st.ref_pos):
        _gather_pairs_of_columns(a, perm, tmp)
    for a in (st.radius, st.omega, st.alpha):
        if has(a):
            _gather_column(a, perm, tmp)
    # the ids pass through the float scratch: int32 values are exact in float64
    n = st.ids.shape[0]
    for k in range(n):
        tmp[k, 0] = st.ids[perm[k]]
    for k in range(n):
        st.ids[k] = np.int32(tmp[k, 0])
    _renumber_pairs(st, ws)


_sort_where_parts = threads_only(_sort_in_space)


@inlined
def _cell_order(pos, y_top, prm, ws):
    """The new order of the disks at `pos`: ws.cell_disks[k] = old slot of new slot k,
    ws.cell_of[i] = new slot of old slot i (a stable counting sort by cell)."""
    grid = cell_grid(y_top, prm, ws.cell_fill.shape[0])
    bin_disks(pos, grid, grid[0] >= grid[1], ws)
    for k in range(pos.shape[0]):
        ws.cell_of[ws.cell_disks[k]] = k


@inlined
def _gather_pairs_of_columns(a, perm, tmp):
    """a (N, 2) in the new order: a[k] = a_old[perm[k]] (through `tmp`)."""
    for k in range(a.shape[0]):
        tmp[k, 0] = a[perm[k], 0]
        tmp[k, 1] = a[perm[k], 1]
    for k in range(a.shape[0]):
        a[k, 0] = tmp[k, 0]
        a[k, 1] = tmp[k, 1]


@inlined
def _gather_column(a, perm, tmp):
    """a (N,) in the new order: a[k] = a_old[perm[k]] (through `tmp`)."""
    for k in range(a.shape[0]):
        tmp[k, 0] = a[perm[k]]
    for k in range(a.shape[0]):
        a[k] = tmp[k, 0]


@inlined
def _renumber_pairs(st, ws):
    """The live pair list in the new numbers (ws.cell_of), first disk the lower, sorted by
    (first, partner) again with each entry's history and tangential stretch.

    Swapping a pair's disks leaves its history as it is: the normal law is symmetric, and
    the stretch is along t = (-n_y, n_x), which turns with n, of the displacement of one
    contact point against the other, which turns too."""
    pair_i, pair_j = st.pair_i, st.pair_j
    n_free = st.pos.shape[0]
    n_pairs = st.counters[0].n_pairs
    new = ws.cell_of
    for p in range(n_pairs):
        a = new[pair_i[p]]
        b = pair_j[p]
        if b < n_free:
            b = new[b]
            if b < a:
                a, b = b, a
        pair_i[p] = a
        pair_j[p] = b
    # each entry's place once sorted by first disk (a counting sort: ws.cell_disks is free)
    fill, dest = ws.cell_disks, ws.list_src
    for k in range(n_free):
        fill[k] = 0
    for p in range(n_pairs):
        fill[pair_i[p]] += 1
    total = 0
    for k in range(n_free):
        count = fill[k]
        fill[k] = total
        total += count
    for p in range(n_pairs):
        dest[p] = fill[pair_i[p]]
        fill[pair_i[p]] += 1
    _permute_entries(st, ws, n_pairs)
    _sort_partners(st, ws, n_pairs)


@inlined
def _permute_entries(st, ws, n_pairs):
    """Move entry p of the list to ws.list_src[p], in place, cycle by cycle (ws.list_src is
    left -1)."""
    pair_i, pair_j, hist, tan, dest, held = (st.pair_i, st.pair_j, st.pair_hist, st.pair_tan,
                                             ws.list_src, ws.held)  # fmt: skip
    rough = has(tan)
    for s in range(n_pairs):
        if dest[s] < 0:
            continue
        ci, cj = pair_i[s], pair_j[s]
        held[0] = hist[s]
        ct = tan[s] if rough else 0.0
        src = s
        while True:
            t = dest[src]
            dest[src] = -1
            if t == s:
                break
            ni, nj = pair_i[t], pair_j[t]
            held[1] = hist[t]
            nt = tan[t] if rough else 0.0
            pair_i[t], pair_j[t] = ci, cj
            hist[t] = held[0]
            if rough:
                tan[t] = ct
            ci, cj, ct = ni, nj, nt
            held[0] = held[1]
            src = t
        pair_i[s], pair_j[s] = ci, cj
        hist[s] = held[0]
        if rough:
            tan[s] = ct


@inlined
def _sort_partners(st, ws, n_pairs):
    """Sort each disk's entries (contiguous) by partner, moving their histories along."""
    pair_i, pair_j, hist, tan, held = st.pair_i, st.pair_j, st.pair_hist, st.pair_tan, ws.held
    rough = has(tan)
    for a in range(1, n_pairs):
        ci, cj = pair_i[a], pair_j[a]
        if pair_i[a - 1] != ci or pair_j[a - 1] < cj:
            continue
        held[0] = hist[a]
        ct = tan[a] if rough else 0.0
        b = a - 1
        while b >= 0 and pair_i[b] == ci and pair_j[b] > cj:
            pair_j[b + 1] = pair_j[b]
            hist[b + 1] = hist[b]
            if rough:
                tan[b + 1] = tan[b]
            b -= 1
        pair_j[b + 1] = cj
        hist[b + 1] = held[0]
        if rough:
            tan[b + 1] = ct
