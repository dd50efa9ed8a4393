"""One time step of the shear cell, for both integrators, and the free-flight jump.

`verlet`: x += v h + a h^2/2; forces at the new x; v += (a + a_new) h / 2.
`snoflo1988` (the thesis): forces at the current x; x += v h + a h^2/2; v += a h.
The top block moves at the imposed speed u in x and by the same scheme in y under its
contact force and gravity.

With params[P_PARTS] > 1 the disk loops run part by part in threaded kernels (see forces);
sums over disks are summed per part and then over parts in order, so threads do not change
them. One part runs the same loops inline, which is what small scenes need.
"""
import math

from numba import prange

from .forces import E_FX, E_FY, evaluate_forces, part_bounds
from .geometry import wrap
from .jit import inlined, threaded_kernel
from .layout import (P_G, P_G_DISKS, P_L, P_MASS, P_MTOP, P_PARTS, P_U, R_BAD, R_DY, R_STALE,
                     T_AY, T_DRIFT, T_FX, T_FY, T_VY, T_X, T_Y)
from .neighbours import disks_far, list_is_stale, top_far


@inlined
def _move_disks(lo, hi, pos, vel, acc, params, h, drift):
    """Move disks lo..hi-1 by v h + a h^2 / 2 and, with `drift`, their velocities by a h
    (the 1988 update, in the same pass); returns the sum of their y displacements [m]."""
    period = params[P_L]
    hh = 0.5 * h * h
    dy_sum = 0.0
    for i in range(lo, hi):
        dy = vel[i, 1] * h + acc[i, 1] * hh
        pos[i, 0] = wrap(pos[i, 0] + vel[i, 0] * h + acc[i, 0] * hh, period)
        pos[i, 1] += dy
        dy_sum += dy
        if drift:
            vel[i, 0] += acc[i, 0] * h
            vel[i, 1] += acc[i, 1] * h
    return dy_sum


@inlined
def first_bad_disk(lo, hi, pos, y_top):
    """First of disks lo..hi-1 that is not finite or outside the wall rows, -1 if none."""
    for i in range(lo, hi):
        y = pos[i, 1]
        if not (math.isfinite(pos[i, 0]) and y >= 0.0 and y <= y_top):
            return i
    return -1


@threaded_kernel
def _move_parts(pos, vel, acc, ref_pos, params, h, drift, y_top, check_list, part_sums):
    """Move the disks part by part on threads; returns (sum of y displacements [m], stale).

    Each part also notes its first bad disk in part_sums[:, R_BAD].
    """
    n_parts = part_sums.shape[0]
    for c in prange(n_parts):
        lo, hi = part_bounds(pos.shape[0], n_parts, c)
        part_sums[c, R_DY] = _move_disks(lo, hi, pos, vel, acc, params, h, drift)
        part_sums[c, R_STALE] = 1.0 if check_list and disks_far(lo, hi, pos, ref_pos,
                                                                  params) else 0.0
        part_sums[c, R_BAD] = first_bad_disk(lo, hi, pos, y_top)
    dy_sum = part_sums[0, R_DY]
    stale = part_sums[0, R_STALE] > 0.0
    for c in range(1, n_parts):
        dy_sum += part_sums[c, R_DY]
        stale |= part_sums[c, R_STALE] > 0.0
    return dy_sum, stale


@inlined
def move_bodies(pos, vel, acc, top, params, h, drift, ref_pos, check_list, part_sums):
    """Advance every body by v h + a h^2 / 2 (and, with `drift`, the disks' velocities by a h).

    Returns the top block's displacement (dx, dy) [m], the work of gravity on the disks [J]
    and, if `check_list`, whether some body moved more than skin / 2 since the list was built.
    """
    period = params[P_L]
    dx_top = params[P_U] * h
    dy_top = top[T_VY] * h + top[T_AY] * (0.5 * h * h)
    top[T_X] = wrap(top[T_X] + dx_top, period)
    top[T_Y] += dy_top
    top[T_DRIFT] += dx_top
    n_free = pos.shape[0]
    if int(params[P_PARTS]) == 1:
        dy_sum = _move_disks(0, n_free, pos, vel, acc, params, h, drift)
        stale = check_list and list_is_stale(pos, ref_pos, top, params)
    else:
        dy_sum, stale = _move_parts(pos, vel, acc, ref_pos, params, h, drift, top[T_Y],
                                    check_list, part_sums)
        stale = check_list and (stale or top_far(top, params))
    return dx_top, dy_top, -params[P_MASS] * params[P_G_DISKS] * dy_sum, stale


@inlined
def _top_acceleration(fy, params):
    return fy / params[P_MTOP] - params[P_G]


@inlined
def _kick_disks(lo, hi, vel, acc, frc, params, h):
    """Verlet's second half-kick of disks lo..hi-1 with the new forces `frc` [N]."""
    inv_m = 1.0 / params[P_MASS]
    g_d = params[P_G_DISKS]
    for i in range(lo, hi):
        ax = frc[i, 0] * inv_m
        ay = frc[i, 1] * inv_m - g_d
        vel[i, 0] += 0.5 * (acc[i, 0] + ax) * h
        vel[i, 1] += 0.5 * (acc[i, 1] + ay) * h
        acc[i, 0] = ax
        acc[i, 1] = ay


@threaded_kernel
def _kick_parts(vel, acc, frc, params, h, n_parts):
    for c in prange(n_parts):
        lo, hi = part_bounds(vel.shape[0], n_parts, c)
        _kick_disks(lo, hi, vel, acc, frc, params, h)


@inlined
def _accelerate_disks(lo, hi, acc, frc, params):
    """Accelerations [m/s^2] of disks lo..hi-1 from the forces `frc` [N] and gravity."""
    inv_m = 1.0 / params[P_MASS]
    g_d = params[P_G_DISKS]
    for i in range(lo, hi):
        acc[i, 0] = frc[i, 0] * inv_m
        acc[i, 1] = frc[i, 1] * inv_m - g_d


@threaded_kernel
def _accelerate_parts(acc, frc, params, n_parts):
    for c in prange(n_parts):
        lo, hi = part_bounds(acc.shape[0], n_parts, c)
        _accelerate_disks(lo, hi, acc, frc, params)


@inlined
def verlet_kick(pos, vel, acc, top, params, frc, ev, h, fx_old, fy_old, dx_top, dy_top,
                g_work):
    """Second half of a velocity-Verlet step, after the forces at the new positions.

    Returns the work done on the free disks in the step [J].
    """
    if int(params[P_PARTS]) == 1:
        _kick_disks(0, pos.shape[0], vel, acc, frc, params, h)
    else:
        _kick_parts(vel, acc, frc, params, h, int(params[P_PARTS]))
    ay_top = _top_acceleration(ev[E_FY], params)
    top[T_VY] += 0.5 * (top[T_AY] + ay_top) * h
    top[T_AY] = ay_top
    top[T_FX] = ev[E_FX]
    top[T_FY] = ev[E_FY]
    return -0.5 * ((fx_old + ev[E_FX]) * dx_top + (fy_old + ev[E_FY]) * dy_top) + g_work


@inlined
def snoflo1988_forces(pos, acc, top, pair_i, pair_j, n_pairs, hist, params, ws):
    """Forces and accelerations at the current positions (start of a 1988 step)."""
    frc = ws.frc
    ev = ws.ev
    evaluate_forces(pos, top, pair_i, pair_j, n_pairs, hist, params, frc, ev, ws)
    if int(params[P_PARTS]) == 1:
        _accelerate_disks(0, pos.shape[0], acc, frc, params)
    else:
        _accelerate_parts(acc, frc, params, int(params[P_PARTS]))
    top[T_AY] = _top_acceleration(ev[E_FY], params)
    top[T_FX] = ev[E_FX]
    top[T_FY] = ev[E_FY]


@inlined
def snoflo1988_move(pos, vel, acc, top, params, h, ref_pos, check_list, part_sums):
    """The 1988 update with the start-of-step accelerations.

    Returns (work on the disks [J], list stale).
    """
    dx_top, dy_top, g_work, stale = move_bodies(pos, vel, acc, top, params, h, True, ref_pos,
                                                check_list, part_sums)
    top[T_VY] += top[T_AY] * h
    return -(top[T_FX] * dx_top + top[T_FY] * dy_top) + g_work, stale


@inlined
def jump(pos, vel, acc, top, params, t_jump, ref_pos, check_list, part_sums):
    """Move every body exactly along its free-flight parabola for t_jump [s].

    Returns the integral of y_top over the jump [m s], the work of gravity on the disks [J]
    and whether the list is stale after it.
    """
    g = params[P_G]
    g_d = params[P_G_DISKS]
    for i in range(pos.shape[0]):
        acc[i, 0] = 0.0
        acc[i, 1] = -g_d
    y0 = top[T_Y]
    vy0 = top[T_VY]
    y_integral = (y0 + (0.5 * vy0 - g * t_jump / 6.0) * t_jump) * t_jump
    top[T_AY] = -g
    top[T_FX] = 0.0
    top[T_FY] = 0.0
    _, _, g_work, stale = move_bodies(pos, vel, acc, top, params, t_jump, False, ref_pos,
                                      check_list, part_sums)
    for i in range(pos.shape[0]):
        vel[i, 1] -= g_d * t_jump
    top[T_VY] = vy0 - g * t_jump
    return y_integral, g_work, stale
