"""Contact forces over a pair list, with what each evaluation tells the measurements.

The list is sorted by (i, partner) and forces are added in list order, so every disk receives
its contributions in ascending partner order whichever search built the list: an all-pairs
list and a cell-built list give bit-identical forces.
"""
import math

from .contact import pair_force
from .geometry import min_image, wall_position
from .jit import inlined, kernel
from .layout import (H_D0, H_DMAX, H_F, H_S1, H_S2, P_D, P_X_FLOOR, P_K1, P_K2, P_L, P_LAW, P_W, T_X, T_Y)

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
def evaluate_forces(pos, top, pair_i, pair_j, n_pairs, hist, params, frc, touch, out):
    """Fill `frc` (N, 2) [N] with the contact forces on the free disks and `out` (N_EVAL,).

    `touch` (2, N + 2W) int counts per disk (wall disks included) the active contacts (row 0)
    and the overlapping pairs, force or not (row 1). Pairs that are apart now and were apart
    at the last evaluation are skipped: their history cannot change.
    """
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
    for k in range(n_free):
        frc[k, 0] = 0.0
        frc[k, 1] = 0.0
    for k in range(touch.shape[1]):
        touch[0, k] = 0
        touch[1, k] = 0
    fx_top = 0.0
    fy_top = 0.0
    n_active = 0
    n_overlap = 0
    multi = 0
    multi_overlap = 0
    dissipated = 0.0
    max_overlap = 0.0
    max_pair = -1
    d2 = d * d
    for p in range(n_pairs):
        i = pair_i[p]
        j = pair_j[p]
        if j < n_free:
            xj = pos[j, 0]
            yj = pos[j, 1]
        else:
            xj, yj = wall_position(j - n_free, n_wall, d, period, floor_shift, top_shift, y_top)
        dy = yj - pos[i, 1]
        s1 = hist[p, H_S1]
        was_apart = s1 >= d
        if was_apart and (dy >= d or dy <= -d):
            continue
        dx = min_image(xj - pos[i, 0], period)
        r2 = dx * dx + dy * dy
        if was_apart and r2 >= d2:
            continue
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
        if s < d:
            n_overlap += 1
            touch[1, i] += 1
            touch[1, j] += 1
            if touch[1, i] >= 2 or touch[1, j] >= 2:
                multi_overlap = 1
            if d - s > max_overlap:
                max_overlap = d - s
                max_pair = p
        if force > 0.0:
            scale = force / s
            fx = scale * dx
            fy = scale * dy
            frc[i, 0] -= fx
            frc[i, 1] -= fy
            if j < n_free:
                frc[j, 0] += fx
                frc[j, 1] += fy
            elif j >= n_free + n_wall:
                fx_top += fx
                fy_top += fy
        if active:
            n_active += 1
            touch[0, i] += 1
            touch[0, j] += 1
            if touch[0, i] >= 2 or touch[0, j] >= 2:
                multi = 1
    out[E_FX] = fx_top
    out[E_FY] = fy_top
    out[E_ACTIVE] = n_active
    out[E_MULTI] = multi
    out[E_OVERLAPS] = n_overlap
    out[E_DISSIPATED] = dissipated
    out[E_MAX_OVERLAP] = max_overlap
    out[E_MAX_PAIR] = max_pair
    out[E_MULTI_OVERLAP] = multi_overlap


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
