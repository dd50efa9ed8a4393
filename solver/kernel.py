"""The compiled time loop: steps and free-flight jumps up to a boundary, with measurements.

Everything between two output/checkpoint boundaries runs here, with no Python per step. The
loop stops early, with a status code and `info`, when the run leaves the model's validity.
"""
import math

from .forces import (E_ACTIVE, E_DISSIPATED, E_FX, E_FY, E_MAX_OVERLAP, E_MAX_PAIR, E_MULTI,
                     E_MULTI_OVERLAP, E_OVERLAPS, evaluate_forces)
from .freeflight import image_safe_limit, time_to_contact
from .integrate import (first_bad_disk, jump, move_bodies, snoflo1988_forces, snoflo1988_move,
                        verlet_kick)
from .jit import inlined, kernel
from .layout import (C_PROFILE_T, C_T, FAIL_FLEW_OFF, FAIL_JUMP_OVERLAP, FAIL_LEFT_CELL,
                     FAIL_LIST_OVERFLOW, FAIL_NONFINITE, FAIL_OVERLAP, I_INDEX, I_TIME,
                     I_VALUE, INT_VERLET, K_JUMPS, K_OVERLAPS, K_REBUILDS, K_STEPS, OK, P_BIN_H,
                     P_D, P_DT, P_FREE_FLIGHT, P_G, P_G_DISKS, P_INTEGRATOR, P_OVERLAP_MAX,
                     P_PARTS, P_PROFILE_DT, P_SKIN, P_U, P_VERLET_LIST, P_Y_CEILING, Q_COUNT,
                     Q_VX, Q_VX2, Q_VY, Q_VY2, R_BAD, S_CONTACT, S_DISSIPATED, S_FX, S_FX_MULTI,
                     S_FY, S_FY_MULTI, S_JUMPS, S_MAX_OVERLAP, S_MULTI, S_MULTI_OVERLAP,
                     S_PROFILE_T, S_STEPS, S_TIME, S_WORK_IN, S_YTOP, T_FX, T_FY, T_VY, T_Y)
from .neighbours import list_is_stale, rebuild_list


@inlined
def _fail(info, code, value, index, t):
    info[I_VALUE] = value
    info[I_INDEX] = index
    info[I_TIME] = t
    return code


@inlined
def _check_bodies(pos, top, params, info, t, part_sums):
    """Status after a move: every disk between the wall rows, the top block in range.

    A move in parts noted each part's first bad disk in `part_sums`.
    """
    y_top = top[T_Y]
    if not (math.isfinite(y_top) and math.isfinite(top[T_VY])):
        return _fail(info, FAIL_NONFINITE, y_top, -1, t)
    if y_top > params[P_Y_CEILING]:
        return _fail(info, FAIL_FLEW_OFF, y_top, -1, t)
    if int(params[P_PARTS]) == 1:
        bad = first_bad_disk(0, pos.shape[0], pos, y_top)
    else:
        bad = -1
        for c in range(part_sums.shape[0]):
            if part_sums[c, R_BAD] >= 0:
                bad = int(part_sums[c, R_BAD])
                break
    if bad >= 0:
        y = pos[bad, 1]
        if not (math.isfinite(pos[bad, 0]) and math.isfinite(y)):
            return _fail(info, FAIL_NONFINITE, y, bad, t)
        return _fail(info, FAIL_LEFT_CELL, y, bad, t)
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
def _try_jump(pos, vel, acc, top, pair_i, pair_j, n_pairs, ref_pos, params, remaining, sums,
              part_sums):
    """Jump if the next contact is at least a step away (or beyond the boundary).

    Returns (jump length [s], 0 if none; the largest relative speed at the jump [m/s];
    whether the list is stale after the jump).
    """
    limit = min(remaining, _jump_horizon(vel, top, params), image_safe_limit(vel, top, params))
    use_list = params[P_VERLET_LIST] > 0.0
    t_jump, v_rel = time_to_contact(pos, vel, top, pair_i, pair_j, n_pairs, params, limit,
                                    not use_list)
    if t_jump < params[P_DT] and t_jump < remaining:
        return 0.0, 0.0, False
    y_integral, g_work, stale = jump(pos, vel, acc, top, params, t_jump, ref_pos, use_list,
                                     part_sums)
    sums[S_TIME] += t_jump
    sums[S_YTOP] += y_integral
    sums[S_WORK_IN] += g_work
    sums[S_JUMPS] += 1.0
    return t_jump, v_rel, stale


@inlined
def _finish_event(pos, vel, top, clock, params, sums, profile, info, t, h, t_end, part_sums):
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
    return _check_bodies(pos, top, params, info, t_new, part_sums)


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
    The Verlet list is checked after every move, before forces are evaluated at the new
    positions, and rebuilt when some body has moved more than skin / 2.
    """
    part_sums = ws.part_sums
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
    stale = use_list and list_is_stale(pos, ref_pos, top, params)
    while clock[C_T] < t_end and events < max_events:
        t = clock[C_T]
        remaining = t_end - t
        events += 1
        if not verlet:
            if stale:
                n_pairs = _rebuild(pos, ref_pos, top, params, pair_i, pair_j, hist,
                                   n_pairs_box, counters, ws)
                if n_pairs < 0:
                    return _fail(info, FAIL_LIST_OVERFLOW, pair_i.shape[0], -1, t)
                stale = False
            snoflo1988_forces(pos, acc, top, pair_i, pair_j, n_pairs, hist, params, ws)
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
                stale = False
            t_jump, v_rel, jumped_stale = _try_jump(pos, vel, acc, top, pair_i, pair_j, n_pairs,
                                                    ref_pos, params, remaining, sums, part_sums)
            if t_jump > 0.0:
                stale = jumped_stale
                jump_overlap_limit = v_rel * dt * 1.01 + 1e-12 * d
                counters[K_JUMPS] += 1
                status = _finish_event(pos, vel, top, clock, params, sums, profile, info, t,
                                       t_jump, t_end, part_sums)
                if status != OK:
                    return status
                continue
        h = dt if remaining > dt else remaining
        if verlet:
            fx_old = top[T_FX]
            fy_old = top[T_FY]
            dx_top, dy_top, g_work, stale = move_bodies(pos, vel, acc, top, params, h, False,
                                                        ref_pos, use_list, part_sums)
            if stale:
                n_pairs = _rebuild(pos, ref_pos, top, params, pair_i, pair_j, hist,
                                   n_pairs_box, counters, ws)
                if n_pairs < 0:
                    return _fail(info, FAIL_LIST_OVERFLOW, pair_i.shape[0], -1, t)
                stale = False
            evaluate_forces(pos, top, pair_i, pair_j, n_pairs, hist, params, ws.frc, ev, ws)
            work = verlet_kick(pos, vel, acc, top, params, ws.frc, ev, h, fx_old, fy_old,
                               dx_top, dy_top, g_work)
            y_eval = top[T_Y]
            counters[K_OVERLAPS] = int(ev[E_OVERLAPS])
            if ev[E_MAX_OVERLAP] > jump_overlap_limit:
                return _fail(info, FAIL_JUMP_OVERLAP, ev[E_MAX_OVERLAP], ev[E_MAX_PAIR], t)
            jump_overlap_limit = math.inf
        else:
            y_eval = top[T_Y]
            work, stale = snoflo1988_move(pos, vel, acc, top, params, h, ref_pos, use_list,
                                          part_sums)
        counters[K_STEPS] += 1
        _accumulate_step(sums, ev, h, y_eval, work)
        if ev[E_MAX_OVERLAP] > overlap_max:
            return _fail(info, FAIL_OVERLAP, ev[E_MAX_OVERLAP], ev[E_MAX_PAIR], t + h)
        status = _finish_event(pos, vel, top, clock, params, sums, profile, info, t, h,
                               t_end, part_sums)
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
        snoflo1988_forces(pos, acc, top, pair_i, pair_j, n_pairs, hist, params, ws)
        counters[K_OVERLAPS] = int(ws.ev[E_OVERLAPS])
    return OK
