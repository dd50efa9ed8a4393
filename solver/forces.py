"""Contact forces over a pair list, with what each evaluation tells the measurements.

The list is sorted by (i, partner) and forces are added in list order, so every disk receives
its contributions in ascending partner order whichever search built the list: an all-pairs
list and a cell-built list give bit-identical forces.

Large scenes split the free disks into `partitions` index ranges (params[P_PARTS], fixed by the
config, never by the thread count). Each range evaluates the entries of its own disks, adding
into `frc` for disks of its range and into a list of spills for the disks above it; a disk's
force is then its range's sum plus the spills of the lower ranges, in range and list order.
The ranges can run on separate threads and the result is the same bit for bit on any number
of threads.
"""
import math

from numba import prange

from .contact import pair_force
from .geometry import min_image, wall_position
from .jit import inlined, kernel, threaded_kernel
from .layout import (H_D0, H_DMAX, H_F, H_S1, H_S2, P_D, P_K1, P_K2, P_L, P_LAW, P_PARTS, P_W,
                     P_X_FLOOR, T_X, T_Y)

# slots of the `out` vector filled by `evaluate_forces`
E_FX = 0          # x force of the free disks on the top block [N]
E_FY = 1          # y force on the top block [N]
E_ACTIVE = 2      # active contacts
E_MULTI = 3       # 1 if some disk has two or more active contacts
E_OVERLAPS = 4    # pairs in overlap (force or not)
E_DISSIPATED = 5  # energy dissipated in this evaluation [J]
E_MAX_OVERLAP = 6  # largest overlap [m]
E_MAX_PAIR = 7    # list index of the pair with the largest overlap
E_MULTI_OVERLAP = 8  # 1 if some disk overlaps two or more others (force or not)
N_EVAL = 9


@inlined
def part_bounds(n, n_parts, c):
    """Index range [lo, hi) of part c when n items are split into n_parts."""
    if n_parts == 1:  # no integer divisions on the path of small scenes
        return 0, n
    return (c * n) // n_parts, ((c + 1) * n) // n_parts


@inlined
def _first_entry(pair_i, n_pairs, disk):
    """First list index whose disk is >= `disk` (the list is sorted by disk)."""
    lo = 0
    hi = n_pairs
    while lo < hi:
        mid = (lo + hi) // 2
        if pair_i[mid] < disk:
            lo = mid + 1
        else:
            hi = mid
    return lo


@inlined
def _evaluate_part(c, n_parts, pos, top, pair_i, pair_j, n_pairs, hist, params, frc, touch,
                   spill_j, spill_f, spill_flags, spill_span, report):
    """Entries of the disks of part c: forces, contact counts, spills, and its `report`
    (N_EVAL,); with one part that is the whole evaluation, in list order."""
    n_free = pos.shape[0]
    n_wall = int(params[P_W])
    d = params[P_D]
    period = params[P_L]
    k1 = params[P_K1]
    k2 = params[P_K2]
    plastic = 1.0 - k1 / k2
    law = int(params[P_LAW])
    top_shift = top[T_X]
    floor_shift = params[P_X_FLOOR]
    y_top = top[T_Y]
    own_lo, own_hi = part_bounds(n_free, n_parts, c)
    for k in range(own_lo, own_hi):
        frc[k, 0] = 0.0
        frc[k, 1] = 0.0
        touch[c, 0, k] = 0
        touch[c, 1, k] = 0
    for k in range(n_free, touch.shape[2]):
        touch[c, 0, k] = 0
        touch[c, 1, k] = 0
    first = 0 if c == 0 else _first_entry(pair_i, n_pairs, own_lo)
    last = n_pairs if c == n_parts - 1 else _first_entry(pair_i, n_pairs, own_hi)
    fx_top = 0.0
    fy_top = 0.0
    n_active = 0
    n_overlap = 0
    n_spill = 0
    multi = 0
    multi_overlap = 0
    dissipated = 0.0
    max_overlap = 0.0
    max_pair = -1
    d2 = d * d
    for p in range(first, last):
        i = pair_i[p]
        j = pair_j[p]
        if j < n_free:
            xj = pos[j, 0]
            yj = pos[j, 1]
        else:
            xj, yj = wall_position(j - n_free, n_wall, d, period, floor_shift, top_shift, y_top)
        dy = yj - pos[i, 1]
        dx = min_image(xj - pos[i, 0], period)
        r2 = dx * dx + dy * dy
        s1 = hist[p, H_S1]
        if s1 >= d and r2 >= d2:
            continue  # apart now and at the last evaluation: the history cannot change
        s = math.sqrt(r2)
        force, active, lost, dmax, d0, s1, s2, f = pair_force(
            s, hist[p, H_DMAX], hist[p, H_D0], s1, hist[p, H_S2], hist[p, H_F], law, d, k1, k2,
            plastic)
        hist[p, H_DMAX] = dmax
        hist[p, H_D0] = d0
        hist[p, H_S1] = s1
        hist[p, H_S2] = s2
        hist[p, H_F] = f
        dissipated += lost
        if d - s > max_overlap:
            max_overlap = d - s
            max_pair = p
        # counts and force sums without data-dependent branches where possible: on large
        # scenes a mispredicted branch per entry costs more than the arithmetic
        overlapping = 1 if s < d else 0
        counted = 1 if active else 0
        n_overlap += overlapping
        n_active += counted
        scale = force / s  # zero force adds exact zeros
        fx = scale * dx
        fy = scale * dy
        frc[i, 0] -= fx
        frc[i, 1] -= fy
        touch[c, 0, i] += counted
        touch[c, 1, i] += overlapping
        if touch[c, 0, i] >= 2:
            multi = 1
        if touch[c, 1, i] >= 2:
            multi_overlap = 1
        if j < own_hi or j >= n_free:
            if j < n_free:
                frc[j, 0] += fx
                frc[j, 1] += fy
            elif j >= n_free + n_wall:
                fx_top += fx
                fy_top += fy
            touch[c, 0, j] += counted
            touch[c, 1, j] += overlapping
            if touch[c, 0, j] >= 2:
                multi = 1
            if touch[c, 1, j] >= 2:
                multi_overlap = 1
        else:  # a free disk of a higher part: its part adds this after its own sum
            e = first + n_spill
            spill_j[e] = j
            spill_f[e, 0] = fx
            spill_f[e, 1] = fy
            spill_flags[e] = counted + 2 * overlapping
            n_spill += 1
    spill_span[c, 0] = first
    spill_span[c, 1] = n_spill
    report[E_FX] = fx_top
    report[E_FY] = fy_top
    report[E_ACTIVE] = n_active
    report[E_MULTI] = multi
    report[E_OVERLAPS] = n_overlap
    report[E_DISSIPATED] = dissipated
    report[E_MAX_OVERLAP] = max_overlap
    report[E_MAX_PAIR] = max_pair
    report[E_MULTI_OVERLAP] = multi_overlap


@inlined
def _gather_part(c, n_parts, n_free, frc, touch, spill_j, spill_f, spill_flags, spill_span,
                 parts):
    """Add the lower parts' spills to the disks of part c, in part and list order."""
    lo, hi = part_bounds(n_free, n_parts, c)
    multi = 0
    multi_overlap = 0
    for q in range(c):
        first = spill_span[q, 0]
        for e in range(first, first + spill_span[q, 1]):
            k = spill_j[e]
            if k < lo or k >= hi:
                continue
            frc[k, 0] += spill_f[e, 0]
            frc[k, 1] += spill_f[e, 1]
            touch[c, 0, k] += spill_flags[e] & 1
            touch[c, 1, k] += spill_flags[e] >> 1
            multi |= touch[c, 0, k] >= 2
            multi_overlap |= touch[c, 1, k] >= 2
    if multi:
        parts[c, E_MULTI] = 1
    if multi_overlap:
        parts[c, E_MULTI_OVERLAP] = 1


@inlined
def _flag_walls(n_free, touch, parts):
    """Wall disks counted twice or more over all parts set part 0's flags."""
    for k in range(n_free, touch.shape[2]):
        active = 0
        overlapping = 0
        for q in range(touch.shape[0]):
            active += touch[q, 0, k]
            overlapping += touch[q, 1, k]
        if active >= 2:
            parts[0, E_MULTI] = 1
        if overlapping >= 2:
            parts[0, E_MULTI_OVERLAP] = 1


@threaded_kernel
def _evaluate_parts(pos, top, pair_i, pair_j, n_pairs, hist, params, frc, out, touch, spill_j,
                    spill_f, spill_flags, spill_span, parts):
    """The evaluation part by part on threads, combined in part order into `out`."""
    n_parts = parts.shape[0]
    n_free = pos.shape[0]
    for c in prange(n_parts):
        _evaluate_part(c, n_parts, pos, top, pair_i, pair_j, n_pairs, hist, params, frc,
                       touch, spill_j, spill_f, spill_flags, spill_span, parts[c])
    # part 0 receives nothing from other parts: its own counts are complete
    for c in prange(1, n_parts):
        _gather_part(c, n_parts, n_free, frc, touch, spill_j, spill_f, spill_flags,
                     spill_span, parts)
    _flag_walls(n_free, touch, parts)
    fx_top = parts[0, E_FX]
    fy_top = parts[0, E_FY]
    dissipated = parts[0, E_DISSIPATED]
    max_overlap = parts[0, E_MAX_OVERLAP]
    max_pair = parts[0, E_MAX_PAIR]
    n_active = parts[0, E_ACTIVE]
    n_overlap = parts[0, E_OVERLAPS]
    multi = parts[0, E_MULTI]
    multi_overlap = parts[0, E_MULTI_OVERLAP]
    for c in range(1, n_parts):
        fx_top += parts[c, E_FX]
        fy_top += parts[c, E_FY]
        dissipated += parts[c, E_DISSIPATED]
        if parts[c, E_MAX_OVERLAP] > max_overlap:
            max_overlap = parts[c, E_MAX_OVERLAP]
            max_pair = parts[c, E_MAX_PAIR]
        n_active += parts[c, E_ACTIVE]
        n_overlap += parts[c, E_OVERLAPS]
        multi = max(multi, parts[c, E_MULTI])
        multi_overlap = max(multi_overlap, parts[c, E_MULTI_OVERLAP])
    out[E_FX] = fx_top
    out[E_FY] = fy_top
    out[E_ACTIVE] = n_active
    out[E_MULTI] = multi
    out[E_OVERLAPS] = n_overlap
    out[E_DISSIPATED] = dissipated
    out[E_MAX_OVERLAP] = max_overlap
    out[E_MAX_PAIR] = max_pair
    out[E_MULTI_OVERLAP] = multi_overlap


@inlined
def evaluate_forces(pos, top, pair_i, pair_j, n_pairs, hist, params, frc, out, ws):
    """Fill `frc` (N, 2) [N] with the contact forces on the free disks and `out` (N_EVAL,).

    `ws` is the run's Workspace: per part and body (wall disks included) it counts the
    active contacts and the overlapping pairs, force or not (`ws.touch`), and holds the
    parts' spills and reports.
    """
    if int(params[P_PARTS]) == 1:
        _evaluate_part(0, 1, pos, top, pair_i, pair_j, n_pairs, hist, params, frc, ws.touch,
                       ws.spill_j, ws.spill_f, ws.spill_flags, ws.spill_span, out)
    else:
        _evaluate_parts(pos, top, pair_i, pair_j, n_pairs, hist, params, frc, out, ws.touch,
                        ws.spill_j, ws.spill_f, ws.spill_flags, ws.spill_span, ws.parts)


@kernel
def stored_elastic_energy(hist, n_pairs, params):
    """Energy the contacts would return if unloaded now, sum of F^2 / (2 K2) [J]."""
    k2 = params[P_K2]
    total = 0.0
    for p in range(n_pairs):
        f = hist[p, 4]
        if f > 0.0:
            total += f * f / (2.0 * k2)
    return total
