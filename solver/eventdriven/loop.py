"""The event loop: every body flies exactly to the next event, which is a collision, the
prediction horizon or the boundary; the profiles are sampled on the way.

Each listed pair has one entry in the calendar, its predicted contact time (absolute [s]):
a heap (O(log P) a change) or, for a few pairs, a plain array scanned for its earliest
entry, which orders events the same way. A collision changes the velocities of its
participants only, so only their pairs are predicted again: a disk's own pairs, and for the
block every pair of a top-row disk. Predictions look as far ahead as the horizon, where
every pair is predicted anew: a short horizon passes more pairs over at once, a long one
needs fewer fresh predictions. The calendar is rebuilt from the state at the start of every
call, so that a run resumed from a checkpoint predicts exactly what the uninterrupted run
did.
"""

import math

from ..codes import OK
from ..events import check_bodies, sample_profile
from ..freeflight import fastest_x_speed
from ..geometry import min_image, partner_position
from ..integrate import fly
from ..jit import inlined, kernel, unit
from .calendar import build_calendar, earliest, next_event, reschedule
from .collide import BLOCK, FLOOR, FREE, Partner, collide_bodies, guard_event
from .predict import pair_contact_time

#: the prediction horizon: the time in which the fastest relative motion in x crosses this
#: many periods (a pair tries the images within its own reach, so this sets only how far
#: ahead predictions look: longer, fewer re-predictions of every pair; shorter, fewer images
#: tried and more pairs passed over at once). Measured on the thesis scene at 2 kPa and
#: 6000-10^4 d/s: 1.5 took 9-12 % less time per collision than 3 (kernel version 1), and
#: 0.75, 1, 2 and 6 were no faster than 1.5 (docs/validation.md section 7)
HORIZON_PERIODS = 1.5


@inlined
def _horizon(vmax, prm):
    """Prediction horizon [s] for bodies no faster than vmax [m/s] in x."""
    if vmax == 0.0:
        return math.inf
    return HORIZON_PERIODS * prm.period / (2.0 * vmax)


@unit
def _predict_all(st, prm, cal, t, horizon):
    """Predict every listed pair from time t [s] up to `horizon` [s]; order the calendar."""
    for p in range(st.counters[0].n_pairs):
        cal.time[p] = t + pair_contact_time(st, prm, p, horizon - t)
    if not cal.scan:
        build_calendar(cal.time, cal.heap, cal.slot)


@inlined
def _schedule(cal, p, t):
    """Pair p's next contact is at t [s]."""
    if cal.scan:
        cal.time[p] = t
    else:
        reschedule(cal.time, cal.heap, cal.slot, p, t)


@inlined
def _next(cal):
    """(pair, time [s]) of the calendar's first event."""
    if cal.scan:
        return earliest(cal.time)
    return next_event(cal.time, cal.heap)


@unit
def _predict_pair(st, prm, cal, p, t, horizon):
    _schedule(cal, p, t + pair_contact_time(st, prm, p, horizon - t))


@unit
def _predict_row(st, prm, cal, i, row, t, horizon):
    """Predict again the pairs of disk i with the floor row (row 0) or the block's (1).

    A row whose height the disk cannot reach within the horizon has all its pairs passed
    over at once: the test of pair_contact_time, for the row (disks of one size)."""
    top = st.top[0]
    t_max = horizon - t
    if row == 0:
        ry, wy, a = -st.pos[i, 1], -st.vel[i, 1], prm.g_disks
    else:
        ry, wy, a = top.y - st.pos[i, 1], top.vy - st.vel[i, 1], prm.g_disks - prm.g
    first = cal.wall_pairs[i] + row * prm.n_wall
    if abs(ry) - prm.d > (abs(wy) + 0.5 * abs(a) * t_max) * t_max:
        for p in range(first, first + prm.n_wall):
            _schedule(cal, p, math.inf)
        return
    for p in range(first, first + prm.n_wall):
        _predict_pair(st, prm, cal, p, t, horizon)


@unit
def _predict_disk(st, prm, cal, i, t, horizon):
    """Predict again every pair of free disk i."""
    for k in range(cal.body_count[i]):
        _predict_pair(st, prm, cal, cal.body_pairs[i, k], t, horizon)
    _predict_row(st, prm, cal, i, 0, t, horizon)
    _predict_row(st, prm, cal, i, 1, t, horizon)


@unit
def _predict_block(st, prm, cal, t, horizon):
    """Predict again every pair of the block's row."""
    for i in range(st.pos.shape[0]):
        _predict_row(st, prm, cal, i, 1, t, horizon)


@inlined
def _flight(st, prm, ws, h):
    """Every body along its flight for h [s], and the flight's share of the sums."""
    y_integral, g_work, _ = fly(st, prm, h, ws.part_sums, ws.threads)
    sums = st.sums[0]
    sums.time += h
    sums.event_time += h
    sums.y_top += y_integral
    sums.work_in += g_work


@unit
def _sample_until(st, prm, t, t_next):
    """The profile samples due from t to t_next [s], of the bodies in flight (the samples
    leave the state as it is, so that they cost no events)."""
    clock = st.clock[0]
    t_sample = clock.profile_t + prm.profile_dt
    while t_sample <= t_next:
        weight = t_sample - clock.profile_t
        sample_profile(st.pos, st.vel, st.radius, st.profile, weight, prm.bin_h, t_sample - t,
                       prm.g_disks, prm.d)  # fmt: skip
        st.sums[0].profile_t += weight
        clock.profile_t = t_sample
        t_sample = t_sample + prm.profile_dt


@unit
def _collide(st, prm, ep, p, t):
    """Collide listed pair p at time t [s] if it approaches; returns (kind of partner,
    collided, forced elastic)."""
    pos, vel, last = st.pos, st.vel, st.last_collision
    top = st.top[0]
    n = pos.shape[0]
    i = st.pair_i[p]
    j = st.pair_j[p]
    xj, yj = partner_position(j, pos, n, prm.n_wall, prm.d, prm.period, prm.x_floor, top.x, top.y)
    rx = min_image(xj - pos[i, 0], prm.period)
    ry = yj - pos[i, 1]
    last_j = -math.inf
    if j < n:
        kind = FREE
        vxj, vyj = vel[j, 0], vel[j, 1]
        last_j = last[j]
    elif j < n + prm.n_wall:
        kind = FLOOR
        vxj, vyj = 0.0, 0.0
    else:
        kind = BLOCK
        vxj, vyj = prm.u, top.vy
    hit, forced = collide_bodies(st, prm, ep, i, Partner(j, kind, rx, ry, vxj, vyj, last_j), t)
    return kind, hit, forced


@kernel
def advance_events(st, prm, ep, cal, ws, info, t_end, max_events):
    """Run state `st` from its clock to t_end [s], or for max_events collisions; returns a
    status code (codes.OK, or a failure noted in `info[0]`)."""
    clock = st.clock[0]
    guard = st.guard[0]
    record = info[0]
    n = st.pos.shape[0]
    t = clock.t
    vmax = fastest_x_speed(st.vel, prm)
    horizon = t + _horizon(vmax, prm)
    _predict_all(st, prm, cal, t, horizon)
    events = 0
    while t < t_end and events < max_events:
        p, t_pair = _next(cal)
        t_next = min(t_pair, horizon, t_end)
        _sample_until(st, prm, t, t_next)
        if t_next > t:
            _flight(st, prm, ws, t_next - t)
            t = t_next
            clock.t = t
            status = check_bodies(st, prm, ws, record, t)
            if status != OK:
                return status
        if t_pair <= t:
            events += 1
            kind, hit, forced = _collide(st, prm, ep, p, t)
            if hit:
                guard.collisions += 1
                if forced:
                    guard.forced_elastic += 1
                i = st.pair_i[p]
                j = st.pair_j[p]
                v = abs(st.vel[i, 0])
                if kind == FREE:
                    v = max(v, abs(st.vel[j, 0]))
                if v > vmax:  # a faster body reaches the images sooner
                    vmax = v
                    horizon = min(horizon, t + _horizon(vmax, prm))
                _predict_disk(st, prm, cal, i, t, horizon)
                if kind == FREE:
                    _predict_disk(st, prm, cal, j, t, horizon)
                elif kind == BLOCK:
                    _predict_block(st, prm, cal, t, horizon)
            else:  # touching without approaching: a resting contact, which hard disks lack
                _predict_pair(st, prm, cal, p, t, horizon)
            # a resting contact counts as a forced-elastic event: a run stuck in one stops
            status = guard_event(guard, ep, n, forced or not hit, t, record)
            if status != OK:
                return status
        elif t >= horizon:
            vmax = fastest_x_speed(st.vel, prm)
            horizon = t + _horizon(vmax, prm)
            _predict_all(st, prm, cal, t, horizon)
    return OK
