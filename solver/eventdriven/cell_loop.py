"""The event loop of large scenes: cells, a calendar of one event per disk, lazy flights.

Each free disk has one entry in the calendar: the first of its next collision (with a disk
of the 3 x 3 cells around it, the floor row or the block's row), its next cell crossing and,
near the block, a renewal once the block has moved a diameter past it (so that only the
block's disks within reach are tried). An entry names its partner and the partner's count
of collisions when it was predicted; a partner that has collided since makes the entry
stale, and a stale entry is predicted again when it comes up (Rapaport, "The Art of
Molecular Dynamics Simulation", ch. 14). A collision re-predicts its two participants
only, and flies only them (solver.eventdriven.cells): the cost of an event does not grow
with the number of disks.

The block is the exception that needs no care: a collision pushes it up, so every disk's
first touch of its new path comes no earlier than that of its old one, and the stale
entries of its other partners come up late, never early.

Like the all-pairs loop (solver.eventdriven.loop), every call starts from the state alone:
the grid and the calendar are rebuilt from it, predictions reach no further than the call's
end, and at the end every body is flown to the common time the state records. A run
resumed from a checkpoint therefore makes the same calls and predicts exactly what the
uninterrupted run did.
"""

import math

from ..codes import FAIL_LEFT_CELL, OK
from ..events import bad_disk_failure, block_failure, fail
from ..geometry import min_image, wrap
from ..integrate import first_bad_disk, outside_cell
from ..jit import inlined, kernel, unit
from .calendar import build_calendar, next_event, reschedule
from .cells import cross, crossing, disk_at, fill_grid, fly_disk, sample_lazy
from .collide import BLOCK, FLOOR, FREE, Partner, collide_bodies, guard_event
from .predict import contact_time

#: kinds of a disk's next event
NO_EVENT = -1
CROSSING = 0
WITH_DISK = 1
WITH_FLOOR = 2
WITH_BLOCK = 3
RENEWAL = 4


@inlined
def _block_at(top, t_block, t, prm):
    """The block at time t [s]: (x shift, height [m], vertical speed [m/s])."""
    tau = t - t_block
    x = (top.x + prm.u * tau) % prm.period  # the block may have gone many periods since
    return x, top.y + (top.vy - 0.5 * prm.g * tau) * tau, top.vy - prm.g * tau


@inlined
def _fly_block(st, cc, t, prm):
    """Fly the block to t [s]; adds its height's integral to the sums."""
    top = st.top[0]
    tau = t - cc.block_t[0]
    if tau == 0.0:
        return
    y0 = top.y
    vy0 = top.vy
    st.sums[0].y_top += (y0 + (0.5 * vy0 - prm.g * tau / 6.0) * tau) * tau
    dx = prm.u * tau
    top.x = (top.x + dx) % prm.period
    top.drift += dx
    top.y = y0 + (vy0 - 0.5 * prm.g * tau) * tau
    top.vy = vy0 - prm.g * tau
    cc.block_t[0] = t


@inlined
def _fly(st, cc, i, t, prm):
    """Fly disk i to t [s], adding gravity's work on it to the sums."""
    dy = fly_disk(st.pos, st.vel, cc.t_disk, i, t, prm.g_disks, prm.period)
    st.sums[0].work_in += -prm.mass * prm.g_disks * dy


@inlined
def _check_disk(st, cc, i, t, prm, info):
    """Disk i (flown to t) finite and between the floor row and the block."""
    _, y_top, _ = _block_at(st.top[0], cc.block_t[0], t, prm)
    bad = i if outside_cell(st.pos[i, 0], st.pos[i, 1], y_top) else -1
    return bad_disk_failure(st, info, bad, t)


@inlined
def _check_block(st, cc, t, prm, info):
    """The block at t [s] finite and below the ceiling."""
    _, y, vy = _block_at(st.top[0], cc.block_t[0], t, prm)
    return block_failure(y, vy, prm, info, t)


@inlined
def _row_touch(rx0, ry, wx, wy, a, t_max, prm, best, best_w):
    """First touch within t_max [s] of a disk with a row of wall disks one diameter apart,
    whose disk 0 lies at rx0 [m] in x (minimum image) and ry above, relative velocity
    (wx, wy) and vertical acceleration a: only the disks the relative motion brings within
    reach are tried. Returns the earlier of (best, best_w) and that (time [s], wall disk)."""
    d = prm.d
    reach = d + abs(wx) * t_max
    k_lo = int(math.floor((-reach - rx0) / d))
    k_hi = int(math.ceil((reach - rx0) / d))
    for k in range(k_lo, k_hi + 1):
        rx = rx0 + k * d
        if abs(rx) > reach:
            continue
        tc = contact_time(rx, ry, wx, wy, a, d, t_max)
        if tc < best:
            best = tc
            best_w = k % prm.n_wall
    return best, best_w


@inlined
def _disk_touch(st, prm, cc, grid, i, t, best):
    """First touch before `best` [s] of disk i (flown to t [s]) with a free disk of the 3 x 3
    cells around it: (time [s], partner, partner's collisions), partner -1 if none. r_x is
    taken near the cells' own offset, so that the wrapped positions of disks on the period's
    seam cannot pick the wrong image."""
    pos, vel, t_disk = st.pos, st.vel, cc.t_disk
    g = prm.g_disks
    d = prm.d
    x, y, vx, vy = pos[i, 0], pos[i, 1], vel[i, 0], vel[i, 1]
    cx = grid.cell_x[i]
    cy = grid.cell_y[i]
    partner = -1
    stamp = 0
    for oy in range(-1, 2):
        ry_cell = cy + oy
        if ry_cell < 0 or ry_cell >= grid.ncy:
            continue
        for ox in range(-1, 2):
            col = cx + ox
            if col < 0:
                col += grid.ncx
            elif col >= grid.ncx:
                col -= grid.ncx
            j = grid.head[ry_cell * grid.ncx + col]
            while j >= 0:
                if j != i:
                    xj, yj, vyj = disk_at(pos, vel, t_disk, j, t, g)
                    ry = yj - y
                    wy = vyj - vy
                    if abs(ry) - d <= abs(wy) * best:
                        offset = ox * grid.cw
                        rx = offset + min_image(xj - x - offset, prm.period)
                        tc = contact_time(rx, ry, vel[j, 0] - vx, wy, 0.0, d, best)
                        if tc < best:
                            best = tc
                            partner = j
                            stamp = cc.hits[j]
                j = grid.after[j]
    return best, partner, stamp


@inlined
def _block_touch(st, prm, cc, i, t, best):
    """Disk i's (flown to t [s]) next event with the block's row before `best` [s]: (time
    [s], kind, block disk). The row is passed over when out of reach (kind NO_EVENT), else
    tried until it has moved a diameter past the disk (kind RENEWAL if nothing comes
    before), so that a few of its disks suffice."""
    d = prm.d
    g = prm.g_disks
    y, vx, vy = st.pos[i, 1], st.vel[i, 0], st.vel[i, 1]
    x_top, y_top, vy_top = _block_at(st.top[0], cc.block_t[0], t, prm)
    ry = y_top - y
    wy = vy_top - vy
    a = g - prm.g
    if abs(ry) - d > (abs(wy) + 0.5 * abs(a) * best) * best:
        return best, NO_EVENT, -1
    wx = prm.u - vx
    t_block = best if wx == 0.0 else min(best, d / abs(wx))
    rx0 = min_image(x_top + 0.5 * d - st.pos[i, 0], prm.period)
    b_top, w = _row_touch(rx0, ry, wx, wy, a, t_block, prm, math.inf, -1)
    if w >= 0 and b_top <= t_block:
        return b_top, WITH_BLOCK, w
    if t_block < best:
        return t_block, RENEWAL, -1
    return best, NO_EVENT, -1


@unit
def _predict(st, prm, cc, grid, i, t, t_end):
    """Disk i's next event after t [s] (it is flown to t), into the calendar."""
    x, y, vx, vy = st.pos[i, 0], st.pos[i, 1], st.vel[i, 0], st.vel[i, 1]
    g = prm.g_disks
    cx = grid.cell_x[i]
    cy = grid.cell_y[i]
    t_cross, direction = crossing(x, y, vx, vy, cx, cy, grid, g, prm.period)
    best = min(t_cross, t_end - t)
    kind = CROSSING if t_cross <= t_end - t else NO_EVENT
    partner = direction
    stamp = 0
    best, j, j_stamp = _disk_touch(st, prm, cc, grid, i, t, best)
    if j >= 0:
        kind, partner, stamp = WITH_DISK, j, j_stamp
    if cy == 0:  # the floor row stands still
        rx0 = min_image(prm.x_floor + 0.5 * prm.d - x, prm.period)
        best, w = _row_touch(rx0, -y, -vx, -vy, g, best, prm, best, -1)
        if w >= 0:
            kind, partner = WITH_FLOOR, w
    best, block_kind, w = _block_touch(st, prm, cc, i, t, best)
    if block_kind == WITH_BLOCK:
        kind, partner, stamp = WITH_BLOCK, w, cc.block_hits[0]
    elif block_kind == RENEWAL:
        kind = RENEWAL
    cc.kind[i] = kind
    cc.partner[i] = partner
    cc.stamp[i] = stamp
    reschedule(cc.time, cc.heap, cc.slot, i, t + best if kind != NO_EVENT else math.inf)


@inlined
def _stale(cc, i):
    """Whether disk i's entry was predicted before its partner's last collision."""
    kind = cc.kind[i]
    if kind == WITH_DISK:
        return cc.hits[cc.partner[i]] != cc.stamp[i]
    if kind == WITH_BLOCK:
        return cc.block_hits[0] != cc.stamp[i]
    return False


@unit
def _collide(st, prm, ep, i, kind, w, t):
    """Collide disk i with its partner (free disk w, floor disk w or block disk w), all at
    t [s], if they approach; returns (collided, forced elastic)."""
    pos, vel = st.pos, st.vel
    top = st.top[0]
    last_j = -math.inf
    if kind == WITH_DISK:
        xj, yj = pos[w, 0], pos[w, 1]
        vxj, vyj = vel[w, 0], vel[w, 1]
        last_j = st.last_collision[w]
        partner = FREE
    elif kind == WITH_FLOOR:
        xj, yj = wrap((w + 0.5) * prm.d + prm.x_floor, prm.period), 0.0
        vxj, vyj = 0.0, 0.0
        partner = FLOOR
    else:
        xj, yj = wrap((w + 0.5) * prm.d + top.x, prm.period), top.y
        vxj, vyj = prm.u, top.vy
        partner = BLOCK
    rx = min_image(xj - pos[i, 0], prm.period)
    ry = yj - pos[i, 1]
    return collide_bodies(st, prm, ep, i, Partner(w, partner, rx, ry, vxj, vyj, last_j), t)


@unit
def _sample_until(st, prm, cc, t_next):
    """The profile samples due up to t_next [s], of the disks on their own clocks."""
    clock = st.clock[0]
    t_sample = clock.profile_t + prm.profile_dt
    while t_sample <= t_next:
        weight = t_sample - clock.profile_t
        sample_lazy(st.pos, st.vel, cc.t_disk, st.profile, weight, prm.bin_h, t_sample,
                    prm.g_disks, prm.d)  # fmt: skip
        st.sums[0].profile_t += weight
        clock.profile_t = t_sample
        t_sample = t_sample + prm.profile_dt


@unit
def _start(st, prm, cc, grid, t, t_end):
    """Every disk on the common clock t [s], in its cell, with its next event."""
    n = st.pos.shape[0]
    for i in range(n):
        cc.t_disk[i] = t
        cc.hits[i] = 0
        cc.time[i] = math.inf
    cc.block_t[0] = t
    cc.block_hits[0] = 0
    fill_grid(grid, st.pos)
    build_calendar(cc.time, cc.heap, cc.slot)
    for i in range(n):
        _predict(st, prm, cc, grid, i, t, t_end)


@unit
def _synchronise(st, prm, cc, t, t_start):
    """Every body flown to t [s], the clock and the call's time in the sums."""
    for i in range(st.pos.shape[0]):
        _fly(st, cc, i, t, prm)
    _fly_block(st, cc, t, prm)
    top = st.top[0]
    top.ay = -prm.g
    top.fx = 0.0
    top.fy = 0.0
    sums = st.sums[0]
    sums.time += t - t_start
    sums.event_time += t - t_start
    st.clock[0].t = t


@inlined
def _finish(st, prm, cc, info, t, t_start):
    """The call's end at t [s]: every body flown there, and checked."""
    _synchronise(st, prm, cc, t, t_start)
    status = _check_block(st, cc, t, prm, info)
    if status != OK:
        return status
    bad = first_bad_disk(0, st.pos.shape[0], st.pos, st.top[0].y)
    return bad_disk_failure(st, info, bad, t)


@unit
def _collision_event(st, prm, ep, cc, grid, info, i, kind, t, t_end):
    """Disk i's collision of `kind` at t [s] (i is flown there): the partner flown too, the
    impulse, the participants' counts and next events, the guard; returns a status code."""
    guard = st.guard[0]
    w = cc.partner[i]
    if kind == WITH_DISK:
        _fly(st, cc, w, t, prm)
    elif kind == WITH_BLOCK:
        _fly_block(st, cc, t, prm)
    hit, forced = _collide(st, prm, ep, i, kind, w, t)
    if hit:
        guard.collisions += 1
        if forced:
            guard.forced_elastic += 1
        cc.hits[i] += 1
        status = _check_disk(st, cc, i, t, prm, info)
        if status != OK:
            return status
        if kind == WITH_DISK:
            cc.hits[w] += 1
            _predict(st, prm, cc, grid, w, t, t_end)
        elif kind == WITH_BLOCK:
            cc.block_hits[0] += 1
    _predict(st, prm, cc, grid, i, t, t_end)
    # a resting contact counts as a forced-elastic event: a run stuck in one stops
    return guard_event(guard, ep, st.pos.shape[0], forced or not hit, t, info)


@kernel
def advance_cell_events(st, prm, ep, cc, grid, info, t_end, max_events):
    """Run state `st` from its clock to t_end [s], or for max_events collisions; returns a
    status code (codes.OK, or a failure noted in `info[0]`)."""
    record = info[0]
    n = st.pos.shape[0]
    t_start = st.clock[0].t
    t = t_start
    for i in range(n):
        st.acc[i, 0] = 0.0
        st.acc[i, 1] = -prm.g_disks
    _start(st, prm, cc, grid, t, t_end)
    events = 0
    while events < max_events:
        i, t_next = next_event(cc.time, cc.heap)
        if t_next > t_end:
            _sample_until(st, prm, cc, t_end)
            t = t_end
            break
        _sample_until(st, prm, cc, t_next)
        t = t_next
        status = _check_block(st, cc, t, prm, record)
        if status != OK:
            _synchronise(st, prm, cc, t, t_start)
            return status
        _fly(st, cc, i, t, prm)
        kind = cc.kind[i]
        if kind == CROSSING:
            if not cross(grid, i, cc.partner[i]):
                _synchronise(st, prm, cc, t, t_start)
                return fail(record, FAIL_LEFT_CELL, st.pos[i, 1], i, t)
            _predict(st, prm, cc, grid, i, t, t_end)
            continue
        if kind == RENEWAL or _stale(cc, i):
            _predict(st, prm, cc, grid, i, t, t_end)
            continue
        events += 1
        status = _collision_event(st, prm, ep, cc, grid, record, i, kind, t, t_end)
        if status != OK:
            _synchronise(st, prm, cc, t, t_start)
            return status
    return _finish(st, prm, cc, record, t, t_start)
