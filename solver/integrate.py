"""One time step of the shear cell, for both integrators, and the free-flight jump.

`verlet`: x += v h + a h^2/2; forces at the new x; v += (a + a_new) h / 2.
`snoflo1988` (the thesis): forces at the current x; x += v h + a h^2/2; v += a h.
The top block moves at the imposed speed u in x and by the same scheme in y under its
contact force and gravity.
"""
from .forces import E_FX, E_FY, evaluate_forces
from .geometry import wrap
from .jit import inlined, kernel
from .layout import (P_G, P_G_DISKS, P_L, P_MASS, P_MTOP, P_U, T_AY, T_DRIFT, T_FX, T_FY,
                     T_VY, T_X, T_Y)


@inlined
def _move(pos, vel, acc, top, params, h):
    """Advance positions by v h + a h^2 / 2.

    Returns the top block's displacement (dx, dy) [m] and the work of gravity on the disks [J].
    """
    period = params[P_L]
    hh = 0.5 * h * h
    g_work = 0.0
    for i in range(pos.shape[0]):
        dy = vel[i, 1] * h + acc[i, 1] * hh
        pos[i, 0] = wrap(pos[i, 0] + vel[i, 0] * h + acc[i, 0] * hh, period)
        pos[i, 1] += dy
        g_work += dy
    dx_top = params[P_U] * h
    dy_top = top[T_VY] * h + top[T_AY] * hh
    top[T_X] = wrap(top[T_X] + dx_top, period)
    top[T_Y] += dy_top
    top[T_DRIFT] += dx_top
    return dx_top, dy_top, -params[P_MASS] * params[P_G_DISKS] * g_work


@inlined
def _top_acceleration(fy, params):
    return fy / params[P_MTOP] - params[P_G]


@inlined
def verlet_step(pos, vel, acc, top, pair_i, pair_j, n_pairs, hist, params, frc, touch, ev, h):
    """One velocity-Verlet step of length h [s]; fills `ev`; returns work on the free disks [J]."""
    fx_old = top[T_FX]
    fy_old = top[T_FY]
    dx_top, dy_top, g_work = _move(pos, vel, acc, top, params, h)
    evaluate_forces(pos, top, pair_i, pair_j, n_pairs, hist, params, frc, touch, ev)
    inv_m = 1.0 / params[P_MASS]
    g_d = params[P_G_DISKS]
    for i in range(pos.shape[0]):
        ax = frc[i, 0] * inv_m
        ay = frc[i, 1] * inv_m - g_d
        vel[i, 0] += 0.5 * (acc[i, 0] + ax) * h
        vel[i, 1] += 0.5 * (acc[i, 1] + ay) * h
        acc[i, 0] = ax
        acc[i, 1] = ay
    ay_top = _top_acceleration(ev[E_FY], params)
    top[T_VY] += 0.5 * (top[T_AY] + ay_top) * h
    top[T_AY] = ay_top
    top[T_FX] = ev[E_FX]
    top[T_FY] = ev[E_FY]
    return -0.5 * ((fx_old + ev[E_FX]) * dx_top + (fy_old + ev[E_FY]) * dy_top) + g_work


@inlined
def snoflo1988_forces(pos, acc, top, pair_i, pair_j, n_pairs, hist, params, frc, touch, ev):
    """Forces and accelerations at the current positions (start of a 1988 step)."""
    evaluate_forces(pos, top, pair_i, pair_j, n_pairs, hist, params, frc, touch, ev)
    inv_m = 1.0 / params[P_MASS]
    g_d = params[P_G_DISKS]
    for i in range(pos.shape[0]):
        acc[i, 0] = frc[i, 0] * inv_m
        acc[i, 1] = frc[i, 1] * inv_m - g_d
    top[T_AY] = _top_acceleration(ev[E_FY], params)
    top[T_FX] = ev[E_FX]
    top[T_FY] = ev[E_FY]


@inlined
def snoflo1988_move(pos, vel, acc, top, params, h):
    """The 1988 update with the start-of-step accelerations; returns work on the disks [J]."""
    dx_top, dy_top, g_work = _move(pos, vel, acc, top, params, h)
    for i in range(pos.shape[0]):
        vel[i, 0] += acc[i, 0] * h
        vel[i, 1] += acc[i, 1] * h
    top[T_VY] += top[T_AY] * h
    return -(top[T_FX] * dx_top + top[T_FY] * dy_top) + g_work


@kernel
def jump(pos, vel, acc, top, params, t_jump):
    """Move every body exactly along its free-flight parabola for t_jump [s].

    Returns the integral of y_top over the jump [m s] and the work of gravity on the disks [J].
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
    _, _, g_work = _move(pos, vel, acc, top, params, t_jump)
    for i in range(pos.shape[0]):
        vel[i, 1] -= g_d * t_jump
    top[T_VY] = vy0 - g * t_jump
    return y_integral, g_work
