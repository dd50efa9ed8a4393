"""What every event of the time loop shares: the clock, the checks, the sums, the jumps.

An event is a fixed step of one integrator (solver.kernel) or a free-flight jump. Each ends
in `finish_event`, which lands the clock exactly on the boundary, samples the profiles when
due and checks the bodies; each failure fills the records.INFO record and returns its code.
"""

import math

from .codes import (
    FAIL_FLEW_OFF,
    FAIL_JUMP_OVERLAP,
    FAIL_LEFT_CELL,
    FAIL_LIST_OVERFLOW,
    FAIL_NONFINITE,
    FAIL_OVERLAP,
    OK,
)
from .freeflight import image_safe_limit, time_to_contact
from .grains import has, radius_of
from .integrate import fly
from .jit import inlined, internal, kernel, unit
from .neighbours import rebuild_list
from .ordering import sort_if_due
from .rheology import sample_rheology


@inlined
def fail(info, code, value, index, t):
    """Note where the run failed (value, disk or -1, time [s]); returns `code`."""
    info.value = value
    info.index = index
    info.time = t
    return code


@inlined
def _first_bad(prm, part_sums):
    """First disk outside the wall rows or not finite, -1 if none, as the last move noted it
    part by part in `part_sums`."""
    for c in range(prm.parts):
        if part_sums[c].bad >= 0:
            return part_sums[c].bad
    return -1


@inlined
def check_bodies(st, prm, ws, info, t):
    """Status after a move (solver.integrate.move_bodies, which notes the bad disks): every
    disk between the wall rows, the top block in range."""
    top = st.top[0]
    status = block_failure(top.y, top.vy, prm, info, t)
    if status != OK:
        return status
    return bad_disk_failure(st, info, _first_bad(prm, ws.part_sums), t)


@inlined
def block_failure(y, vy, prm, info, t):
    """The failure of a top block at height y [m] with speed vy [m/s] at t [s] (OK if none):
    not finite, or above the ceiling."""
    if not (math.isfinite(y) and math.isfinite(vy)):
        return fail(info, FAIL_NONFINITE, y, -1, t)
    if y > prm.y_ceiling:
        return fail(info, FAIL_FLEW_OFF, y, -1, t)
    return OK


@inlined
def bad_disk_failure(st, info, bad, t):
    """The failure of disk `bad` (-1: none, OK) found out of the cell at t [s]: not finite,
    or outside the wall rows."""
    if bad < 0:
        return OK
    x, y = st.pos[bad, 0], st.pos[bad, 1]
    if not (math.isfinite(x) and math.isfinite(y)):
        return fail(info, FAIL_NONFINITE, y, bad, t)
    return fail(info, FAIL_LEFT_CELL, y, bad, t)


@inlined
def add_moments(q, vx, vy, weight):
    """Add one disk's velocity moments, weighted by `weight` [s], to records.PROFILE bin q."""
    q.count += weight
    q.vx += vx * weight
    q.vy += vy * weight
    q.vx2 += vx * vx * weight
    q.vy2 += vy * vy * weight


@inlined
def _area_below(u, r):
    """Area of a disk of radius r [m] below the chord u r above its centre [m^2], u clipped
    to [-1, 1]."""
    if u <= -1.0:
        return 0.0
    if u >= 1.0:
        return math.pi * r * r
    return r * r * (u * math.sqrt(1.0 - u * u) + math.asin(u) + 0.5 * math.pi)


@inlined
def add_disk(profile, y, r, vx, vy, weight, bin_h):
    """Add a disk centred at height y [m], of radius r [m], weighted by `weight` [s], to the
    records.PROFILE bins: its velocity moments to the bin of its centre, its area cut by the
    bins' edges to every bin it spans (what lies outside the bins is left out)."""
    n_bins = profile.shape[0]
    b = int(y / bin_h)
    if 0 <= b < n_bins:
        add_moments(profile[b], vx, vy, weight)
    first = max(int(math.floor((y - r) / bin_h)), 0)
    last = min(int(math.floor((y + r) / bin_h)), n_bins - 1)
    below = _area_below((first * bin_h - y) / r, r)
    for k in range(first, last + 1):
        up_to = _area_below(((k + 1) * bin_h - y) / r, r)
        profile[k].area += (up_to - below) * weight
        below = up_to


@kernel
def sample_profile(pos, vel, radius, profile, weight, bin_h, h, g_d, d):
    """Add every disk (radii `radius`, or all d / 2 [m]) to the y bins, weighted by `weight`
    [s], where it is after a flight of h [s] under gravity g_d [m/s^2] (h = 0: where it is)."""
    for i in range(pos.shape[0]):
        vy = vel[i, 1] - g_d * h
        y = pos[i, 1] + (vel[i, 1] - 0.5 * g_d * h) * h
        add_disk(profile, y, radius_of(radius, i, d), vel[i, 0], vy, weight, bin_h)


@inlined
def finish_event(st, prm, ws, info, t, h, t_end):
    """Advance the clock by h (landing exactly on t_end), sample profiles, check the bodies."""
    clock = st.clock[0]
    t_new = t + h
    if t_new >= t_end or h >= t_end - t:
        t_new = t_end
    clock.t = t_new
    if t_new - clock.profile_t >= prm.profile_dt:
        weight = t_new - clock.profile_t
        sample_profile(st.pos, st.vel, st.radius, st.profile, weight, prm.bin_h, 0.0, 0.0, prm.d)
        if has(st.rheo):
            sample_rheology(st.rheo, st, prm, ws.contacts, weight)
        st.sums[0].profile_t += weight
        clock.profile_t = t_new
    return check_bodies(st, prm, ws, info, t_new)


@unit
def rebuild_or_fail(st, prm, ws, info, t):
    """Rebuild the Verlet list (renumbering the disks first when due, solver.ordering); OK,
    or the overflow failure (the run then grows the list)."""
    sort_if_due(st, prm, ws)
    if rebuild_list(st, prm, ws) < 0:
        return fail(info, FAIL_LIST_OVERFLOW, st.pair_i.shape[0], -1, t)
    ws.loop[0].stale = False
    return OK


@inlined
def check_evaluation(st, ws, info, t):
    """After a force evaluation: note its overlaps; the first one after a jump may not
    overlap by more than one step's approach."""
    ev = ws.ev[0]
    loop = ws.loop[0]
    st.counters[0].overlaps = ev.overlaps
    if ev.max_overlap > loop.jump_limit:
        return fail(info, FAIL_JUMP_OVERLAP, ev.max_overlap, ev.max_pair, t)
    loop.jump_limit = math.inf
    return OK


@unit
def end_step(st, prm, ws, info, t, h, t_end, y_eval, work):
    """Count a fixed step of length h [s], add it to the interval's sums, check it."""
    ev = ws.ev[0]
    sums = st.sums[0]
    st.counters[0].steps += 1
    sums.time += h
    sums.steps += 1.0
    sums.fx += ev.fx * h
    sums.fy += ev.fy * h
    sums.y_top += y_eval * h
    sums.work_in += work
    sums.dissipated += ev.dissipated
    if ev.active > 0:
        sums.contact += h
    if ev.multi > 0:
        sums.multi += h
        sums.fx_multi += ev.fx * h
        sums.fy_multi += ev.fy * h
    if ev.multi_overlap > 0:
        sums.multi_overlap += h
    sums.collisions += ev.onsets
    if ev.max_overlap > sums.max_overlap:
        sums.max_overlap = ev.max_overlap
    if ev.max_overlap > prm.overlap_max:
        return fail(info, FAIL_OVERLAP, ev.max_overlap, ev.max_pair, t + h)
    return finish_event(st, prm, ws, info, t, h, t_end)


@inlined
def _jump_horizon(vel, top, prm):
    """Longest jump [s] in which no body moves more than skin / 2 (gravity included).

    Both searches use it, so that they jump alike: within it a Verlet list just built holds
    every pair that can touch, and no pair can reach another periodic image.
    """
    vmax = math.sqrt(prm.u**2 + top.vy**2)
    for i in range(vel.shape[0]):
        v = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2)
        if v > vmax:
            vmax = v
    budget = 0.5 * prm.skin
    g = max(prm.g, prm.g_disks)
    return 2.0 * budget / (vmax + math.sqrt(vmax * vmax + 2.0 * g * budget))


@internal
def _try_jump(st, prm, remaining, part_sums, loop, threads):
    """Jump if the next contact is at least a step away (or beyond the boundary).

    Returns (jump length [s], 0 if none; the largest relative speed at the jump [m/s]).
    """
    limit = min(remaining, _jump_horizon(st.vel, st.top[0], prm), image_safe_limit(st.vel, prm))
    t_jump, v_rel = time_to_contact(st, prm, limit, not prm.verlet_list)
    if t_jump < prm.dt and t_jump < remaining:
        return 0.0, 0.0
    y_integral, g_work, stale = fly(st, prm, t_jump, part_sums, threads)
    loop[0].stale = stale
    sums = st.sums[0]
    sums.time += t_jump
    sums.y_top += y_integral
    sums.work_in += g_work
    sums.jumps += 1.0
    return t_jump, v_rel


@unit
def jump_event(st, prm, ws, info, t, t_end):
    """A free-flight jump, when no pair overlaps and the next contact is a step away or more.

    Returns (jumped, status).
    """
    if not prm.free_flight or st.counters[0].overlaps != 0:
        return False, OK
    if prm.verlet_list:  # a jump may use the whole skin: start from a fresh list
        status = rebuild_or_fail(st, prm, ws, info, t)
        if status != OK:
            return True, status
    # a real call passes every array of its arguments: of the workspace, only what it uses
    t_jump, v_rel = _try_jump(st, prm, t_end - t, ws.part_sums, ws.loop, ws.threads)
    if t_jump == 0.0:
        return False, OK
    ws.loop[0].jump_limit = v_rel * prm.dt * 1.01 + 1e-12 * prm.d
    st.counters[0].jumps += 1
    return True, finish_event(st, prm, ws, info, t, t_jump, t_end)
