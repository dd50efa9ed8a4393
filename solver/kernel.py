"""The compiled time loop: steps and free-flight jumps up to a boundary, with measurements.

Everything between two output/checkpoint boundaries runs here, with no Python per step. The
loop stops early, with a status code and `info`, when the run leaves the model's validity.
"""
import math

from .forces import (E_ACTIVE, E_DISSIPATED, E_FX, E_FY, E_MAX_OVERLAP, E_MAX_PAIR, E_MULTI,
                     E_MULTI_OVERLAP,
                     E_OVERLAPS)
from .freeflight import image_safe_limit, time_to_contact
from .integrate import jump, snoflo1988_forces, snoflo1988_move, verlet_step
from .jit import inlined, kernel
from .layout import (C_PROFILE_T, C_T, FAIL_FLEW_OFF, FAIL_JUMP_OVERLAP, FAIL_LEFT_CELL,
                     FAIL_LIST_OVERFLOW, FAIL_NONFINITE, FAIL_OVERLAP, I_INDEX, I_TIME,
                     I_VALUE, INT_VERLET, K_JUMPS, K_OVERLAPS, K_REBUILDS, K_STEPS, OK, P_BIN_H,
                     P_D, P_DT, P_FREE_FLIGHT, P_G, P_INTEGRATOR, P_OVERLAP_MAX, P_PROFILE_DT,
                     P_SKIN, P_U, P_VERLET_LIST, P_Y_CEILING, P_G_DISKS, Q_COUNT, Q_VX, Q_VX2, Q_VY, Q_VY2, S_CONTACT,
                     S_DISSIPATED, S_FX, S_FX_MULTI, S_FY, S_FY_MULTI, S_JUMPS, S_MAX_OVERLAP,
                     S_MULTI, S_MULTI_OVERLAP, S_PROFILE_T, S_STEPS, S_TIME, S_WORK_IN, S_YTOP,
                     T_VY, T_Y)
from .neighbours import list_is_stale, rebuild_list


@inlined
def _fail(info, code, value, index, t):
    info[I_VALUE] = value
    info[I_INDEX] = index
    info[I_TIME] = t
    return code


@inlined
def _check_bodies(pos, top, params, info, t):
    """Status after a move: every disk between the wall rows, the top block in range."""
    y_top = top[T_Y]
    if not (math.isfinite(y_top) and math.isfinite(top[T_VY])):
        return _fail(info, FAIL_NONFINITE, y_top, -1, t)
    if y_top > params[P_Y_CEILING]:
        return _fail(info, FAIL_FLEW_OFF, y_top, -1, t)
    for i in range(pos.shape[0]):
        x = pos[i, 0]
        y = pos[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            return _fail(info, FAIL_NONFINITE, y, i, t)
        if y < 0.0 or y > y_top:
            return _fail(info, FAIL_LEFT_CELL, y, i, t)
    return OK


@kernel
def _sample_profile(pos, vel, profile, weight, bin_h):
    n_bins = profile.shape[0]
    for i in range(pos.shape[0]):
        b = int(pos[i, 1] / bin_h)
        if b < 0 or b >= n_bins:
            continue
        vx = vel[i, 0]
        vy = vel[i, 1]
        profile[b, Q_COUNT] += weight
        profile[b, Q_VX] += vx * weight
        profile[b, Q_VY] += vy * weight
        profile[b, Q_VX2] += vx * vx * weight
        profile[b, Q_VY2] += vy * vy * weight


@inlined
def _accumulate_step(sums, ev, h, y_top, work):
    sums[S_TIME] += h
    sums[S_STEPS] += 1.0
    sums[S_FX] += ev[E_FX] * h
    sums[S_FY] += ev[E_FY] * h
    sums[S_YTOP] += y_top * h
    sums[S_WORK_IN] += work
    sums[S_DISSIPATED] += ev[E_DISSIPATED]
    if ev[E_ACTIVE] > 0:
        sums[S_CONTACT] += h
    if ev[E_MULTI] > 0:
        sums[S_MULTI] += h
        sums[S_FX_MULTI] += ev[E_FX] * h
        sums[S_FY_MULTI] += ev[E_FY] * h
    if ev[E_MULTI_OVERLAP] > 0:
        sums[S_MULTI_OVERLAP] += h
    if ev[E_MAX_OVERLAP] > sums[S_MAX_OVERLAP]:
        sums[S_MAX_OVERLAP] = ev[E_MAX_OVERLAP]


@inlined
def _jump_horizon(vel, top, params):
    """Longest jump [s] in which no body moves more than skin / 2 (gravity included).

    Both searches use it, so that they jump alike: within it a Verlet list just built holds
    every pair that can touch, and no pair can reach another periodic image.
    """
    vmax = math.sqrt(params[P_U] ** 2 + top[T_VY] ** 2)
    for i in range(vel.shape[0]):
        v = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2)
        if v > vmax:
            vmax = v
    budget = 0.5 * params[P_SKIN]
    g = max(params[P_G], params[P_G_DISKS])
    return 2.0 * budget / (vmax + math.sqrt(vmax * vmax + 2.0 * g * budget))


@kernel
def _try_jump(pos, vel, acc, top, pair_i, pair_j, n_pairs, params, remaining, sums):
    """Jump if the next contact is at least a step away (or beyond the boundary).

    Returns (jump length [s], 0 if none; the largest relative speed at the jump [m/s]).
    """
    limit = min(remaining, _jump_horizon(vel, top, params), image_safe_limit(vel, top, params))
    t_jump, v_rel = time_to_contact(pos, vel, top, pair_i, pair_j, n_pairs, params, limit,
                                    params[P_VERLET_LIST] == 0.0)
    if t_jump < params[P_DT] and t_jump < remaining:
        return 0.0, 0.0
    y_integral, g_work = jump(pos, vel, acc, top, params, t_jump)
    sums[S_TIME] += t_jump
    sums[S_YTOP] += y_integral
    sums[S_WORK_IN] += g_work
    sums[S_JUMPS] += 1.0
    return t_jump, v_rel


@inlined
def _finish_event(pos, vel, top, clock, params, sums, profile, info, t, h, t_end):
    """Advance the clock by h (landing exactly on t_end), sample profiles, check the bodies."""
    t_new = t + h
    if t_new >= t_end or h >= t_end - t:
        t_new = t_end
    clock[C_T] = t_new
    if t_new - clock[C_PROFILE_T] >= params[P_PROFILE_DT]:
        weight = t_new - clock[C_PROFILE_T]
        _sample_profile(pos, vel, profile, weight, params[P_BIN_H])
        sums[S_PROFILE_T] += weight
        clock[C_PROFILE_T] = t_new
    return _check_bodies(pos, top, params, info, t_new)


@inlined
def _rebuild(pos, ref_pos, top, params, pair_i, pair_j, hist, n_pairs_box, counters, ws):
    """Rebuild the Verlet list; returns the new pair count, -1 on overflow."""
    m = rebuild_list(pos, ref_pos, top, params, pair_i, pair_j, hist, n_pairs_box[0], ws)
    if m >= 0:
        n_pairs_box[0] = m
        counters[K_REBUILDS] += 1
    return m


@kernel
def advance(pos, vel, acc, top, clock, counters, pair_i, pair_j, hist, n_pairs_box, ref_pos,
            params, t_end, sums, profile, info, max_events, ws):
    """Run from clock[C_T] to t_end [s], or for max_events steps and jumps; returns a status.

    All arrays are the run's state and are updated in place; `n_pairs_box` (1,) holds the live
    length of the pair list. On a failure the loop stops where it failed, `info` says where.
    """
    frc = ws.frc
    touch = ws.touch
    ev = ws.ev
    dt = params[P_DT]
    use_list = params[P_VERLET_LIST] > 0.0
    verlet = int(params[P_INTEGRATOR]) == INT_VERLET
    free_flight = params[P_FREE_FLIGHT] > 0.0
    overlap_max = params[P_OVERLAP_MAX]
    d = params[P_D]
    # after a jump the first evaluation may not overlap by more than one step's approach
    jump_overlap_limit = math.inf
    events = 0
    n_pairs = n_pairs_box[0]
    while clock[C_T] < t_end and events < max_events:
        t = clock[C_T]
        remaining = t_end - t
        events += 1
        if use_list and list_is_stale(pos, ref_pos, top, params):
            n_pairs = _rebuild(pos, ref_pos, top, params, pair_i, pair_j, hist, n_pairs_box,
                               counters, ws)
            if n_pairs < 0:
                return _fail(info, FAIL_LIST_OVERFLOW, pair_i.shape[0], -1, t)
        if not verlet:
            snoflo1988_forces(pos, acc, top, pair_i, pair_j, n_pairs, hist, params, frc,
                              touch, ev)
            counters[K_OVERLAPS] = int(ev[E_OVERLAPS])
            if ev[E_MAX_OVERLAP] > jump_overlap_limit:
                return _fail(info, FAIL_JUMP_OVERLAP, ev[E_MAX_OVERLAP], ev[E_MAX_PAIR], t)
            jump_overlap_limit = math.inf
        if free_flight and counters[K_OVERLAPS] == 0:
            if use_list:  # a jump may use the whole skin: start from a fresh list
                n_pairs = _rebuild(pos, ref_pos, top, params, pair_i, pair_j, hist,
                                   n_pairs_box, counters, ws)
                if n_pairs < 0:
                    return _fail(info, FAIL_LIST_OVERFLOW, pair_i.shape[0], -1, t)
            t_jump, v_rel = _try_jump(pos, vel, acc, top, pair_i, pair_j, n_pairs, params,
                                      remaining, sums)
            if t_jump > 0.0:
                jump_overlap_limit = v_rel * dt * 1.01 + 1e-12 * d
                counters[K_JUMPS] += 1
                status = _finish_event(pos, vel, top, clock, params, sums, profile, info, t,
                                       t_jump, t_end)
                if status != OK:
                    return status
                continue
        h = dt if remaining > dt else remaining
        if verlet:
            work = verlet_step(pos, vel, acc, top, pair_i, pair_j, n_pairs, hist, params,
                               frc, touch, ev, h)
            y_eval = top[T_Y]
            counters[K_OVERLAPS] = int(ev[E_OVERLAPS])
            if ev[E_MAX_OVERLAP] > jump_overlap_limit:
                return _fail(info, FAIL_JUMP_OVERLAP, ev[E_MAX_OVERLAP], ev[E_MAX_PAIR], t)
            jump_overlap_limit = math.inf
        else:
            y_eval = top[T_Y]
            work = snoflo1988_move(pos, vel, acc, top, params, h)
        counters[K_STEPS] += 1
        _accumulate_step(sums, ev, h, y_eval, work)
        if ev[E_MAX_OVERLAP] > overlap_max:
            return _fail(info, FAIL_OVERLAP, ev[E_MAX_OVERLAP], ev[E_MAX_PAIR], t + h)
        status = _finish_event(pos, vel, top, clock, params, sums, profile, info, t, h,
                               t_end)
        if status != OK:
            return status
    return OK


@kernel
def prime(pos, vel, acc, top, counters, pair_i, pair_j, hist, n_pairs_box, ref_pos, params, ws):
    """Prepare a fresh state: build the Verlet list, and for Verlet the forces at t = 0.

    Returns a status code (list overflow is the only failure).
    """
    n_pairs = n_pairs_box[0]
    if params[P_VERLET_LIST] > 0.0:
        n_pairs = _rebuild(pos, ref_pos, top, params, pair_i, pair_j, hist, n_pairs_box,
                           counters, ws)
        if n_pairs < 0:
            return FAIL_LIST_OVERFLOW
    if int(params[P_INTEGRATOR]) == INT_VERLET:
        snoflo1988_forces(pos, acc, top, pair_i, pair_j, n_pairs, hist, params, ws.frc,
                          ws.touch, ws.ev)
        counters[K_OVERLAPS] = int(ws.ev[E_OVERLAPS])
    return OK
