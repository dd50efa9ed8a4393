"""Pair lists: every pair (the static list), or a Verlet list of the pairs within reach.

Both are sorted by (i, partner) with i a free disk and partner > i (free) or a wall disk, and
carry the per-pair contact history row by row. A Verlet list holds every pair within the
largest diameter + skin when it is built and stays valid while no disk (nor the top row) has
moved more than skin / 2. Scenes of up to PAIR_SEARCH_MAX_DISKS free disks find its pairs by
checking every pair, larger ones through a grid of cells: both searches apply the same test
to the same differences, so they build the same list and the runs are the same bit for bit.
"""

import math
from typing import Any, NamedTuple

from .contact import reset_history
from .geometry import min_image, partner_position, wall_position
from .grains import carry_tangential
from .jit import inlined, internal, kernel, unit

#: free disks up to which a Verlet list is searched pair by pair: on the nine-disk thesis
#: scene that takes two thirds of the cell search's time, the two are even at about 16
#: disks, and at 40 the cells take half the time (measured rebuilds)
PAIR_SEARCH_MAX_DISKS = 12


@inlined
def top_far(top, prm):
    """True when the top row (the records.TOP `top`) moved more than skin / 2 since the list
    was built (or never was)."""
    ex = top.drift
    ey = top.y - top.y_ref
    return not ex * ex + ey * ey <= (0.5 * prm.skin) ** 2  # also for a NaN reference


@inlined
def moved_far(x, y, ref_pos, i, period, limit2):
    """True when disk i, now at (x, y) [m], is more than sqrt(limit2) [m] from where it was
    when the list was built (`ref_pos`)."""
    dx = min_image(x - ref_pos[i, 0], period)
    dy = y - ref_pos[i, 1]
    return dx * dx + dy * dy > limit2


@inlined
def disks_far(lo, hi, pos, ref_pos, prm):
    """True when one of disks lo..hi-1 moved more than skin / 2 since the list was built."""
    limit2 = (0.5 * prm.skin) ** 2
    for i in range(lo, hi):
        if moved_far(pos[i, 0], pos[i, 1], ref_pos, i, prm.period, limit2):
            return True
    return False


@inlined
def list_is_stale(st, prm):
    """True when some disk or the top row moved more than skin / 2 since the list was built."""
    return top_far(st.top[0], prm) or disks_far(0, st.pos.shape[0], st.pos, st.ref_pos, prm)


@inlined
def _take_within(buf, n, j, dx, dy, reach2):
    """Add partner j to the n in `buf` if its difference (dx, dy) [m] is within reach
    (dx^2 + dy^2 < reach2): the one test both searches apply. Returns the new count, -1 if
    `buf` is full."""
    if dx * dx + dy * dy < reach2:
        if n >= buf.shape[0]:
            return -1
        buf[n] = j
        n += 1
    return n


@internal
def _insertion_sort(buf, n):
    for a in range(1, n):
        v = buf[a]
        b = a - 1
        while b >= 0 and buf[b] > v:
            buf[b + 1] = buf[b]
            b -= 1
        buf[b + 1] = v


@inlined
def _wall_candidates(xi, yi, reach, pos, top, prm, buf, n):
    """Add the wall disks within `reach` [m] of a disk at (xi, yi) to the n partners in
    `buf`; returns the new count, -1 if `buf` is full."""
    n_free = pos.shape[0]
    n_wall = prm.n_wall
    d = prm.d
    period = prm.period
    reach2 = reach * reach
    for row in range(2):
        y_row = 0.0 if row == 0 else top.y
        if abs(y_row - yi) >= reach:
            continue
        shift = prm.x_floor if row == 0 else top.x
        w0 = int(math.floor((xi - shift) / d - 0.5))
        for k in range(-1, 3):
            w = (w0 + k) % n_wall
            j = n_free + row * n_wall + w
            xj, yj = partner_position(j, pos, n_free, n_wall, d, period, prm.x_floor, top.x, top.y)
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
    return n


@kernel
def _candidates(i, pos, top, prm, cell_of, cell_start, cell_disks, nx, ny, buf):
    """Partners of disk i within d + skin, ascending, into `buf`; returns their count.

    `top` is the (1,) records.TOP array.
    """
    period = prm.period
    reach = prm.reach + prm.skin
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
                n = _take_within(buf, n, j, min_image(pos[j, 0] - xi, period), pos[j, 1] - yi,
                                 reach2)  # fmt: skip
                if n < 0:
                    return -1
    n = _wall_candidates(xi, yi, reach, pos, top[0], prm, buf, n)
    if n < 0:
        return -1
    _insertion_sort(buf, n)
    return n


@inlined  # a real call per disk cost 14 % of a thesis-scene rebuild (measured)
def _candidates_all(i, pos, top, prm, buf):
    """Partners of disk i within d + skin, ascending, into `buf`, by checking every free
    disk above i and every wall disk of a row within reach; returns their count, -1 if `buf`
    is full.

    `top` is the (1,) records.TOP array.
    """
    n_free = pos.shape[0]
    period = prm.period
    reach = prm.reach + prm.skin
    reach2 = reach * reach
    xi = pos[i, 0]
    yi = pos[i, 1]
    n = 0
    for j in range(i + 1, n_free):
        n = _take_within(buf, n, j, min_image(pos[j, 0] - xi, period), pos[j, 1] - yi, reach2)
        if n < 0:
            return -1
    for row in range(2):
        y_row = 0.0 if row == 0 else top[0].y
        if abs(y_row - yi) >= reach:  # then dy^2 >= reach^2 too: the cells' test skips it alike
            continue
        for w in range(row * prm.n_wall, (row + 1) * prm.n_wall):
            xj, yj = wall_position(w, prm.n_wall, prm.d, period, prm.x_floor, top[0].x, top[0].y)
            n = _take_within(buf, n, n_free + w, min_image(xj - xi, period), yj - yi, reach2)
            if n < 0:
                return -1
    return n


@inlined
def cell_grid(y_top, prm, max_cells):
    """The grid of cells of side >= d + skin [m] up to the top row at y_top [m], in at most
    `max_cells` cells: (nx, ny, cell width [m], cell height [m])."""
    reach = prm.reach + prm.skin
    nx = max(1, int(prm.period / reach))
    ny = min(max(1, int((max(y_top, 0.0) + reach) / reach) + 1), max_cells // nx)
    return nx, ny, prm.period / nx, reach


@inlined
def cell_column_row(x, y, grid):
    """The column and row of the `cell_grid` `grid` holding a disk at (x, y) [m]."""
    nx, ny, cell_w, cell_h = grid
    return min(int(x / cell_w), nx - 1), min(max(int(y / cell_h), 0), ny - 1)


@inlined
def bin_disks(pos, grid, column_major, ws):
    """Bin the disks at `pos` into the cells of `cell_grid` `grid`, numbered row by row (or,
    with `column_major`, column by column): each disk's cell into ws.cell_of, the disks
    cell by cell, in their order within a cell, into ws.cell_disks, each cell's first slot
    there into ws.cell_start."""
    nx, ny = grid[0], grid[1]
    start = ws.cell_start
    for c in range(nx * ny + 1):
        start[c] = 0
    for i in range(pos.shape[0]):
        gx, gy = cell_column_row(pos[i, 0], pos[i, 1], grid)
        ws.cell_of[i] = gx * ny + gy if column_major else gy * nx + gx
        start[ws.cell_of[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
        ws.cell_fill[c] = start[c]
    for i in range(pos.shape[0]):
        c = ws.cell_of[i]
        ws.cell_disks[ws.cell_fill[c]] = i
        ws.cell_fill[c] += 1


@unit
def _sort_into_cells(pos, top, prm, ws):
    """Bin the disks into cells of side >= d + skin up to the top row; returns (nx, ny)."""
    grid = cell_grid(top.y, prm, ws.cell_fill.shape[0])
    bin_disks(pos, grid, False, ws)
    return grid[0], grid[1]


@unit
def _build_list(st, prm, ws, by_cells, nx, ny):
    """The new list into ws.list_i and ws.list_j, and into ws.list_src the old entry of each
    pair already listed (-1 for a new pair); returns its length, -1 if it does not fit.

    `by_cells`: search the (nx, ny) cells the disks were sorted into, else every pair."""
    pair_i, pair_j = st.pair_i, st.pair_j
    n_pairs = st.counters[0].n_pairs
    capacity = pair_i.shape[0]
    m = 0
    old = 0
    for i in range(st.pos.shape[0]):
        if by_cells:
            n = _candidates(i, st.pos, st.top, prm, ws.cell_of, ws.cell_start, ws.cell_disks, nx,
                            ny, ws.candidates)  # fmt: skip
        else:
            n = _candidates_all(i, st.pos, st.top, prm, ws.candidates)
        if n < 0 or m + n > capacity:
            return -1
        for a in range(n):
            j = ws.candidates[a]
            ws.list_i[m] = i
            ws.list_j[m] = j
            while old < n_pairs and (pair_i[old] < i or (pair_i[old] == i and pair_j[old] < j)):
                old += 1
            found = old < n_pairs and pair_i[old] == i and pair_j[old] == j
            ws.list_src[m] = old if found else -1
            m += 1
    return m


@inlined
def _carry_histories(st, ws, m):
    """The new list of m entries into the state: its pairs, and each kept pair's history moved
    in place from its old entry src[p] to its new entry p (new pairs, src[p] = -1, reset).

    Old and new lists are both sorted by (i, j), so src rises with p over the kept pairs: an
    entry moving down (src[p] > p, ascending) never reads a slot a lower one wrote, nor one
    moving up (src[p] < p, descending) a slot a higher one wrote; a new pair's slot is no
    longer the source of any entry not yet moved when the descending pass reaches it."""
    hist, tan, src = st.pair_hist, st.pair_tan, ws.list_src
    for p in range(m):
        st.pair_i[p] = ws.list_i[p]
        st.pair_j[p] = ws.list_j[p]
        if src[p] > p:
            hist[p] = hist[src[p]]
            carry_tangential(tan, p, tan, src[p])
    for p in range(m - 1, -1, -1):
        if src[p] < 0:
            reset_history(hist[p])
            carry_tangential(tan, p, tan, -1)
        elif src[p] < p:
            hist[p] = hist[src[p]]
            carry_tangential(tan, p, tan, src[p])


class ListState(NamedTuple):
    """What a list rebuild reads and writes of the state (the fields of SolverState)."""

    pos: Any
    top: Any
    ref_pos: Any
    pair_i: Any
    pair_j: Any
    pair_hist: Any
    pair_tan: Any
    counters: Any


class ListScratch(NamedTuple):
    """The workspace arrays of a list rebuild (the fields of Workspace)."""

    list_i: Any
    list_j: Any
    list_src: Any
    cell_start: Any
    cell_fill: Any
    cell_of: Any
    cell_disks: Any
    candidates: Any


@inlined
def rebuild_list(st, prm, ws):
    """Rebuild the Verlet list of state `st` (workspace `ws`) in place, carrying over the
    history of pairs still listed, and count the rebuild. Returns the new pair count, or -1
    if the list's capacity is too small (the state is then untouched).

    The compiled call passes only the arrays a rebuild uses: a real call copies every array
    of its arguments, and passing the whole state and workspace took longer than the
    rebuild of the thesis scene itself (1.0 against 0.5 us a rebuild, measured)."""
    return _rebuild(
        ListState(st.pos, st.top, st.ref_pos, st.pair_i, st.pair_j, st.pair_hist, st.pair_tan,
                  st.counters),
        prm,
        ListScratch(ws.list_i, ws.list_j, ws.list_src, ws.cell_start, ws.cell_fill, ws.cell_of,
                    ws.cell_disks, ws.candidates),
    )  # fmt: skip


@internal
def _rebuild(st, prm, ws):
    """`rebuild_list` on the ListState `st` and the ListScratch `ws`."""
    top = st.top[0]
    by_cells = st.pos.shape[0] > PAIR_SEARCH_MAX_DISKS
    nx = ny = 0
    if by_cells:
        nx, ny = _sort_into_cells(st.pos, top, prm, ws)
    m = _build_list(st, prm, ws, by_cells, nx, ny)
    if m < 0:
        return -1
    _carry_histories(st, ws, m)
    for i in range(st.pos.shape[0]):
        st.ref_pos[i, 0] = st.pos[i, 0]
        st.ref_pos[i, 1] = st.pos[i, 1]
    top.drift = 0.0
    top.y_ref = top.y
    counters = st.counters[0]
    counters.n_pairs = m
    counters.rebuilds += 1
    return m
