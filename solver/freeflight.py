"""Free-flight jumps: while no pair overlaps, every body moves on a known parabola.

Free disks move in straight lines (or fall, if gravity acts on them) and spin at a constant
rate (no torque acts in flight, and no tangential spring survives a separation), the top
block falls
under gravity, the floor is still. A pair whose relative motion is linear gets its exact
contact time (the smaller root of |r + w t| = d); a pair with a relative acceleration (the
falling top block against a free disk) gets a guaranteed lower bound by conservative
advancement: in a time tau the gap closes by at most |v| tau + |b| tau^2 / 2. The jump is the
smallest of these times, so it ends at first touch or before it, never inside an overlap.
"""

import math

from .geometry import min_image, partner_position
from .grains import contact_distance
from .jit import inlined, kernel, unit

_ADVANCE_ITERATIONS = 64


@inlined
def linear_contact_time(rx, ry, wx, wy, d):
    """Earliest t >= 0 with |r + w t| = d for a pair with |r| >= d [s]; inf if never."""
    b = rx * wx + ry * wy
    if b >= 0.0:
        return math.inf
    c = rx * rx + ry * ry - d * d
    if c <= 0.0:
        return 0.0
    a = wx * wx + wy * wy
    disc = b * b - a * c
    if disc < 0.0:
        return math.inf
    return c / (-b + math.sqrt(disc))


@kernel
def safe_contact_time(rx, ry, wx, wy, by, d, t_limit, dt):
    """Lower bound of the first t with |r + w t + (0, by) t^2 / 2| = d [s].

    Stops once an advance is shorter than a quarter step (the contact is then less than one
    ordinary step away, measured by the bound) or the bound passes `t_limit`.
    """
    t = 0.0
    ab = abs(by)
    for _ in range(_ADVANCE_ITERATIONS):
        px = rx + wx * t
        py = ry + (wy + 0.5 * by * t) * t
        gap = math.sqrt(px * px + py * py) - d
        if gap <= 0.0:
            return t
        vy = wy + by * t
        v = math.sqrt(wx * wx + vy * vy)
        tau = 2.0 * gap / (v + math.sqrt(v * v + 2.0 * ab * gap))
        t += tau
        if tau < 0.25 * dt or t >= t_limit:
            break
    return t


@inlined
def body_motion(j, vel, n_free, prm, top):
    """Velocity (vx, vy) [m/s] and vertical acceleration [m/s^2] of disk j in free flight."""
    if j < n_free:
        return vel[j, 0], vel[j, 1], -prm.g_disks
    if j < n_free + prm.n_wall:
        return 0.0, 0.0, 0.0
    return prm.u, top.vy, -prm.g


@unit
def time_to_contact(st, prm, t_limit, periodic_images):
    """Largest safe free-flight time <= t_limit [s] over the listed pairs of state `st`.

    `periodic_images` also tries the neighbouring periodic images (needed for a static
    all-pairs list in a narrow cell; a Verlet list bounds the jump by its skin instead).
    Also returns the largest relative speed seen, the scale of the overlap the first
    ordinary step after the jump may produce.
    """
    pos, vel, pair_i, pair_j = st.pos, st.vel, st.pair_i, st.pair_j
    top = st.top[0]
    n_free = pos.shape[0]
    d = prm.d
    period = prm.period
    best = t_limit
    v_rel_max = 0.0
    n_img = 1 if periodic_images else 0
    for p in range(st.counters[0].n_pairs):
        i = pair_i[p]
        j = pair_j[p]
        xj, yj = partner_position(j, pos, n_free, prm.n_wall, d, period, prm.x_floor, top.x, top.y)
        vxi, vyi, ayi = body_motion(i, vel, n_free, prm, top)
        vxj, vyj, ayj = body_motion(j, vel, n_free, prm, top)
        wx = vxj - vxi
        wy = vyj - vyi
        by = ayj - ayi
        v_rel = math.sqrt(wx * wx + wy * wy) + abs(by) * best
        if v_rel > v_rel_max:
            v_rel_max = v_rel
        reach = contact_distance(st.radius, i, j, n_free, d)
        rx0 = min_image(xj - pos[i, 0], period)
        ry = yj - pos[i, 1]
        for img in range(-n_img, n_img + 1):
            rx = rx0 + img * period
            if by == 0.0:
                t = linear_contact_time(rx, ry, wx, wy, reach)
            else:
                t = safe_contact_time(rx, ry, wx, wy, by, reach, best, prm.dt)
            if t < best:
                best = t
    return best, v_rel_max


@inlined
def fastest_x_speed(vel, prm):
    """Largest |vx| of a body [m/s]: the free disks' and the block's."""
    vmax = abs(prm.u)
    for i in range(vel.shape[0]):
        v = abs(vel[i, 0])
        if v > vmax:
            vmax = v
    return vmax


@inlined
def image_safe_time(vmax, prm):
    """Longest flight [s] in which no pair of bodies no faster than vmax [m/s] in x can
    reach a periodic image two periods away."""
    if vmax == 0.0:
        return math.inf
    return (1.5 * prm.period - prm.reach) / (2.0 * vmax)


@kernel
def image_safe_limit(vel, prm):
    """Longest jump [s] in which no pair can reach a periodic image two periods away."""
    return image_safe_time(fastest_x_speed(vel, prm), prm)
