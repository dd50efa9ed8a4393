"""The motions of the bodies: drift, kick, accelerations and the free-flight parabola.

`verlet`: x += v h + a h^2/2; forces at the new x; v += (a + a_new) h / 2.
`snoflo1988` (the thesis): forces at the current x; x += v h + a h^2/2; v += a h.
The top block moves at the imposed speed u in x and by the same scheme in y under its
contact force and gravity. solver.kernel puts these together into one step per integrator.

With prm.parts > 1 the disk loops run part by part in threaded kernels (see forces); sums
over disks are summed per part and then over parts in order, so threads do not change them.
One part runs the same loops inline, which is what small scenes need.
"""

import math

from numba import prange

from .forces import part_bounds
from .geometry import wrap
from .grains import (
    equal_sizes,
    equal_smooth,
    grains_of,
    has,
    mass_of,
    mass_weighted,
    spin_free,
    spin_kick,
    spin_kick_1988,
)
from .jit import inlined, threaded_kernel, threads_only, unit
from .neighbours import moved_far, top_far


@inlined
def outside_cell(x, y, y_top):
    """True when a disk at (x, y) [m] is not finite or not between the wall rows (the top
    row at y_top [m])."""
    return not (math.isfinite(x) and y >= 0.0 and y <= y_top)


@inlined
def _move_disks(lo, hi, pos, vel, acc, ref_pos, prm, h, kick_1988, y_top, check_list, part, radius,
                omega, alpha, frc):  # fmt: skip
    """`_move_range`, in a copy of its own for equal smooth disks (as
    solver.grains.equal_sizes does for the evaluation)."""
    if equal_smooth(radius, omega):
        _move_range(lo, hi, pos, vel, acc, ref_pos, prm, h, kick_1988, y_top, check_list, part,
                    radius[:0], omega[:0], alpha[:0], frc)  # fmt: skip
    else:
        _move_range(lo, hi, pos, vel, acc, ref_pos, prm, h, kick_1988, y_top, check_list, part,
                    radius, omega, alpha, frc)  # fmt: skip


@inlined
def _move_range(lo, hi, pos, vel, acc, ref_pos, prm, h, kick_1988, y_top, check_list, part, radius,
                omega, alpha, frc):  # fmt: skip
    """Move disks lo..hi-1 by v h + a h^2 / 2 and, with `kick_1988`, their velocities (and spins)
    by a h (the 1988 update, whose accelerations `acc` [m/s^2] are first set here from the
    forces `frc` [N] and gravity; Verlet passes its a from the step before), checking each
    new position in the same pass: into the records.PART `part` go the sum of the y
    displacements weighted by mass / m [m], whether (with `check_list`) some disk moved more
    than skin / 2 since the list was built, and the first disk not finite or outside the wall
    rows (the top row at y_top [m]), -1 if none.

    One pass, so that a large scene streams its positions once a move, not three times.
    """
    period = prm.period
    hh = 0.5 * h * h
    limit2 = (0.5 * prm.skin) ** 2
    dy_sum = 0.0
    far = False
    bad = -1
    g_d = prm.g_disks
    for i in range(lo, hi):
        if kick_1988:  # the 1988 step: the accelerations of the forces just evaluated, here
            inv_m = 1.0 / mass_of(radius, i, prm.mass, prm.d)
            acc[i, 0] = frc[i, 0] * inv_m
            acc[i, 1] = frc[i, 1] * inv_m - g_d
        dy = vel[i, 1] * h + acc[i, 1] * hh
        x = wrap(pos[i, 0] + vel[i, 0] * h + acc[i, 0] * hh, period)
        y = pos[i, 1] + dy
        pos[i, 0] = x
        pos[i, 1] = y
        dy_sum += mass_weighted(radius, i, prm.d, dy)
        if kick_1988:
            vel[i, 0] += acc[i, 0] * h
            vel[i, 1] += acc[i, 1] * h
        if check_list:
            far |= moved_far(x, y, ref_pos, i, period, limit2)
        if bad < 0 and outside_cell(x, y, y_top):
            bad = i
    if kick_1988:
        spin_kick_1988(omega, alpha, lo, hi, h)
    part.dy = dy_sum
    part.stale = 1 if far else 0
    part.bad = bad


@inlined
def first_bad_disk(lo, hi, pos, y_top):
    """First of disks lo..hi-1 that is not finite or outside the wall rows, -1 if none."""
    for i in range(lo, hi):
        if outside_cell(pos[i, 0], pos[i, 1], y_top):
            return i
    return -1


@threaded_kernel
def _move_parts(
    pos,
    vel,
    acc,
    ref_pos,
    prm,
    h,
    kick_1988,
    y_top,
    check_list,
    part_sums,
    radius,
    omega,
    alpha,
    frc,
):
    """Move the disks part by part on threads; returns (sum of y displacements [m], stale).

    Each part also notes its first bad disk in part_sums[c].bad.
    """
    n_parts = prm.parts
    for c in prange(n_parts):
        lo, hi = part_bounds(pos.shape[0], n_parts, c)
        _move_disks(lo, hi, pos, vel, acc, ref_pos, prm, h, kick_1988, y_top, check_list,
                    part_sums[c], radius, omega, alpha, frc)  # fmt: skip
    dy_sum = part_sums[0].dy
    stale = part_sums[0].stale > 0
    for c in range(1, n_parts):
        dy_sum += part_sums[c].dy
        stale |= part_sums[c].stale > 0
    return dy_sum, stale


_move_on_threads = threads_only(_move_parts, (0.0, False))


@unit
def move_bodies(st, prm, h, kick_1988, part_sums, frc, threads):
    """Advance every body by v h + a h^2 / 2 (and, with `kick_1988`, the disks' velocities by a h,
    with a found from the forces `frc` [N] in the same pass).

    Returns the top block's displacement (dx, dy) [m], the work of gravity on the disks [J]
    and, with a Verlet list, whether some body moved more than skin / 2 since it was built;
    each part's first bad disk is noted in `part_sums` (see solver.events.check_bodies).
    `threads`: the workspace's marker of a scene of several parts.
    """
    top = st.top[0]
    dx_top = prm.u * h
    dy_top = top.vy * h + top.ay * (0.5 * h * h)
    top.x = wrap(top.x + dx_top, prm.period)
    top.y += dy_top
    top.drift += dx_top
    if prm.parts == 1:
        part = part_sums[0]
        _move_disks(0, st.pos.shape[0], st.pos, st.vel, st.acc, st.ref_pos, prm, h, kick_1988,
                    top.y, prm.verlet_list, part, st.radius, st.omega, st.alpha, frc)  # fmt: skip
        dy_sum = part.dy
        stale = part.stale > 0
    else:
        dy_sum, stale = _move_on_threads(threads, st.pos, st.vel, st.acc, st.ref_pos, prm, h,
                                         kick_1988, top.y, prm.verlet_list, part_sums, st.radius,
                                         st.omega, st.alpha, frc)  # fmt: skip
    stale = prm.verlet_list and (stale or top_far(top, prm))
    return dx_top, dy_top, -prm.mass * prm.g_disks * dy_sum, stale


@inlined
def top_acceleration(fy, prm):
    """Vertical acceleration of the top block under the disks' force fy [N] [m/s^2]."""
    return fy / prm.m_top - prm.g


@inlined
def _kick_disks(lo, hi, vel, acc, frc, prm, h, grains):
    """`_kick_range`, in a copy of its own for disks of one size (solver.grains.equal_sizes)."""
    if not has(grains.radius):
        _kick_range(lo, hi, vel, acc, frc, prm, h, equal_sizes(grains))
    else:
        _kick_range(lo, hi, vel, acc, frc, prm, h, grains)


@inlined
def _kick_range(lo, hi, vel, acc, frc, prm, h, grains):
    """Verlet's second half-kick of disks lo..hi-1 with the new forces `frc` [N] (and, with
    friction, of their spins with the torques `grains.trq`)."""
    g_d = prm.g_disks
    spin_kick(grains.omega, grains.alpha, grains.trq, grains.radius, lo, hi, prm, h, True)
    for i in range(lo, hi):
        inv_m = 1.0 / mass_of(grains.radius, i, prm.mass, prm.d)
        ax = frc[i, 0] * inv_m
        ay = frc[i, 1] * inv_m - g_d
        vel[i, 0] += 0.5 * (acc[i, 0] + ax) * h
        vel[i, 1] += 0.5 * (acc[i, 1] + ay) * h
        acc[i, 0] = ax
        acc[i, 1] = ay


@threaded_kernel
def _kick_parts(vel, acc, frc, prm, h, grains):
    for c in prange(prm.parts):
        lo, hi = part_bounds(vel.shape[0], prm.parts, c)
        _kick_disks(lo, hi, vel, acc, frc, prm, h, grains)


_kick_on_threads = threads_only(_kick_parts)


@unit
def kick_disks(st, prm, ws, h):
    """Second half-kick of every free disk with the new forces `ws.frc` [N] (and torques)."""
    grains = grains_of(st, ws, h, 0.0)
    if prm.parts == 1:
        _kick_disks(0, st.pos.shape[0], st.vel, st.acc, ws.frc, prm, h, grains)
    else:
        _kick_on_threads(ws.threads, st.vel, st.acc, ws.frc, prm, h, grains)


@inlined
def _accelerate_disks(lo, hi, acc, frc, prm, grains):
    """`_accelerate_range`, in a copy of its own for disks of one size
    (solver.grains.equal_sizes)."""
    if not has(grains.radius):
        _accelerate_range(lo, hi, acc, frc, prm, equal_sizes(grains))
    else:
        _accelerate_range(lo, hi, acc, frc, prm, grains)


@inlined
def _accelerate_range(lo, hi, acc, frc, prm, grains):
    """Accelerations [m/s^2] of disks lo..hi-1 from the forces `frc` [N] and gravity (and
    their angular accelerations from the torques `grains.trq`)."""
    g_d = prm.g_disks
    spin_kick(grains.omega, grains.alpha, grains.trq, grains.radius, lo, hi, prm, 0.0, False)
    for i in range(lo, hi):
        inv_m = 1.0 / mass_of(grains.radius, i, prm.mass, prm.d)
        acc[i, 0] = frc[i, 0] * inv_m
        acc[i, 1] = frc[i, 1] * inv_m - g_d


@threaded_kernel
def _accelerate_parts(acc, frc, prm, grains):
    for c in prange(prm.parts):
        lo, hi = part_bounds(acc.shape[0], prm.parts, c)
        _accelerate_disks(lo, hi, acc, frc, prm, grains)


_accelerate_on_threads = threads_only(_accelerate_parts)


@unit
def accelerate_disks(st, prm, ws):
    """Accelerations of every free disk from the forces `ws.frc` [N] and gravity."""
    grains = grains_of(st, ws, 0.0, 0.0)
    if prm.parts == 1:
        _accelerate_disks(0, st.pos.shape[0], st.acc, ws.frc, prm, grains)
    else:
        _accelerate_on_threads(ws.threads, st.acc, ws.frc, prm, grains)


@inlined
def accelerate_spins(st, prm, ws):
    """Angular accelerations of every free disk from the torques `ws.trq` (nothing without
    friction); the 1988 step finds the disks' accelerations in its move."""
    grains = grains_of(st, ws, 0.0, 0.0)
    spin_kick(grains.omega, grains.alpha, grains.trq, grains.radius, 0, st.pos.shape[0], prm, 0.0,
              False)  # fmt: skip


@inlined
def fly(st, prm, t_jump, part_sums, threads):
    """Move every body exactly along its free-flight parabola for t_jump [s].

    Returns the integral of y_top over the jump [m s], the work of gravity on the disks [J]
    and whether the list is stale after it.
    """
    top = st.top[0]
    for i in range(st.pos.shape[0]):
        st.acc[i, 0] = 0.0
        st.acc[i, 1] = -prm.g_disks
    spin_free(st.alpha, 0, st.pos.shape[0])
    y0 = top.y
    vy0 = top.vy
    y_integral = (y0 + (0.5 * vy0 - prm.g * t_jump / 6.0) * t_jump) * t_jump
    top.ay = -prm.g
    top.fx = 0.0
    top.fy = 0.0
    _, _, g_work, stale = move_bodies(st, prm, t_jump, False, part_sums, st.acc, threads)
    for i in range(st.pos.shape[0]):
        st.vel[i, 1] -= prm.g_disks * t_jump
    top.vy = vy0 - prm.g * t_jump
    return y_integral, g_work, stale
