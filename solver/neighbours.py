"""Pair lists: every pair for small scenes, a cell-built Verlet list for large ones.

Both are sorted by (i, partner) with i a free disk and partner > i (free) or a wall disk, and
carry the per-pair contact history row by row. A Verlet list holds every pair within d + skin
when it is built and stays valid while no disk (nor the top row) has moved more than skin / 2.
"""
import math

import numpy as np

from .contact import reset_history
from .geometry import min_image, partner_position
from .jit import inlined, kernel
from .layout import N_HIST, P_D, P_L, P_SKIN, P_W, P_X_FLOOR, T_DRIFT, T_X, T_Y, T_Y_REF


#: integer type of the pair list's disk ids (half the bytes of int64 per entry streamed)
PAIR_DTYPE = np.int32


def all_pairs(n_free, n_wall):
    """Every free-free pair (i < j) and every free-wall pair, sorted: (pair_i, pair_j)."""
    ii, jj = [], []
    for i in range(n_free):
        partners = list(range(i + 1, n_free)) + list(range(n_free, n_free + 2 * n_wall))
        ii.extend([i] * len(partners))
        jj.extend(partners)
    return np.asarray(ii, dtype=PAIR_DTYPE), np.asarray(jj, dtype=PAIR_DTYPE)


def empty_history(n_pairs):
    """History rows of pairs that have never touched."""
    hist = np.zeros((n_pairs, N_HIST))
    hist[:, 2:4] = np.inf
    return hist


@inlined
def top_far(top, params):
    """True when the top row moved more than skin / 2 since the list was built (or never was)."""
    ex = top[T_DRIFT]
    ey = top[T_Y] - top[T_Y_REF]
    return not ex * ex + ey * ey <= (0.5 * params[P_SKIN]) ** 2  # also for a NaN reference


@inlined
def disks_far(lo, hi, pos, ref_pos, params):
    """True when one of disks lo..hi-1 moved more than skin / 2 since the list was built."""
    period = params[P_L]
    limit2 = (0.5 * params[P_SKIN]) ** 2
    for i in range(lo, hi):
        dx = min_image(pos[i, 0] - ref_pos[i, 0], period)
        dy = pos[i, 1] - ref_pos[i, 1]
        if dx * dx + dy * dy > limit2:
            return True
    return False


@inlined
def list_is_stale(pos, ref_pos, top, params):
    """True when some disk or the top row moved more than skin / 2 since the list was built."""
    return top_far(top, params) or disks_far(0, pos.shape[0], pos, ref_pos, params)


@kernel
def _insertion_sort(buf, n):
    for a in range(1, n):
        v = buf[a]
        b = a - 1
        while b >= 0 and buf[b] > v:
            buf[b + 1] = buf[b]
            b -= 1
        buf[b + 1] = v


@kernel
def _candidates(i, pos, top, params, cell_of, cell_start, cell_disks, nx, ny, buf):
    """Partners of disk i within d + skin, ascending, into `buf`; returns their count."""
    n_free = pos.shape[0]
    n_wall = int(params[P_W])
    d = params[P_D]
    period = params[P_L]
    reach = d + params[P_SKIN]
    reach2 = reach * reach
    xi = pos[i, 0]
    yi = pos[i, 1]
    n = 0
    cx = cell_of[i] % nx
    cy = cell_of[i] // nx
    for oy in range(-1, 2):
        gy = cy + oy
        if gy < 0 or gy >= ny:
            continue
        for ox in range(-1, 2):
            if nx < 3 and ox != 0 and (nx == 1 or ox == 1):
                continue  # fewer than three columns: do not visit a column twice
            gx = (cx + ox) % nx
            c = gy * nx + gx
            for q in range(cell_start[c], cell_start[c + 1]):
                j = cell_disks[q]
                if j <= i:
                    continue
                dx = min_image(pos[j, 0] - xi, period)
                dy = pos[j, 1] - yi
                if dx * dx + dy * dy < reach2:
                    if n >= buf.shape[0]:
                        return -1
                    buf[n] = j
                    n += 1
    for row in range(2):
        y_row = 0.0 if row == 0 else top[T_Y]
        if abs(y_row - yi) >= reach:
            continue
        shift = params[P_X_FLOOR] if row == 0 else top[T_X]
        w0 = int(math.floor((xi - shift) / d - 0.5))
        for k in range(-1, 3):
            w = (w0 + k) % n_wall
            j = n_free + row * n_wall + w
            xj, yj = partner_position(j, pos, n_free, n_wall, d, period, params[P_X_FLOOR],
                                      top[T_X], top[T_Y])
            dx = min_image(xj - xi, period)
            dy = yj - yi
            if dx * dx + dy * dy < reach2:
                dup = False
                for a in range(n):
                    if buf[a] == j:
                        dup = True
                if not dup:
                    if n >= buf.shape[0]:
                        return -1
                    buf[n] = j
                    n += 1
    _insertion_sort(buf, n)
    return n


@kernel
def rebuild_list(pos, ref_pos, top, params, pair_i, pair_j, hist, n_pairs, ws):
    """Rebuild the Verlet list in place, carrying over the history of pairs still listed.

    `ws` is the run's Workspace. Returns the new pair count, or -1 if the list's capacity is
    too small (the state is then untouched).
    """
    n_free = pos.shape[0]
    reach = params[P_D] + params[P_SKIN]
    period = params[P_L]
    nx = max(1, int(period / reach))
    ny = min(max(1, int((max(top[T_Y], 0.0) + reach) / reach) + 1), ws.cell_fill.shape[0] // nx)
    n_cells = nx * ny
    cell_w = period / nx
    start = ws.cell_start
    for c in range(n_cells + 1):
        start[c] = 0
    for i in range(n_free):
        gx = min(int(pos[i, 0] / cell_w), nx - 1)
        gy = min(max(int(pos[i, 1] / reach), 0), ny - 1)
        ws.cell_of[i] = gy * nx + gx
        start[ws.cell_of[i] + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
        ws.cell_fill[c] = start[c]
    for i in range(n_free):
        c = ws.cell_of[i]
        ws.cell_disks[ws.cell_fill[c]] = i
        ws.cell_fill[c] += 1
    capacity = pair_i.shape[0]
    m = 0
    old = 0
    for i in range(n_free):
        n = _candidates(i, pos, top, params, ws.cell_of, start, ws.cell_disks, nx, ny,
                        ws.candidates)
        if n < 0 or m + n > capacity:
            return -1
        for a in range(n):
            j = ws.candidates[a]
            ws.list_i[m] = i
            ws.list_j[m] = j
            while old < n_pairs and (pair_i[old] < i or (pair_i[old] == i and pair_j[old] < j)):
                old += 1
            if old < n_pairs and pair_i[old] == i and pair_j[old] == j:
                for c in range(N_HIST):
                    ws.list_hist[m, c] = hist[old, c]
            else:
                reset_history(ws.list_hist, m)
            m += 1
    for p in range(m):
        pair_i[p] = ws.list_i[p]
        pair_j[p] = ws.list_j[p]
        for c in range(N_HIST):
            hist[p, c] = ws.list_hist[p, c]
    for i in range(n_free):
        ref_pos[i, 0] = pos[i, 0]
        ref_pos[i, 1] = pos[i, 1]
    top[T_DRIFT] = 0.0
    top[T_Y_REF] = top[T_Y]
    return m
