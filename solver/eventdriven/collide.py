"""Instantaneous collisions of hard frictionless disks: the impulse along the line of
centres that reverses e times the normal approach speed.

A free disk meets another free disk (equal masses m), a floor disk (fixed: infinite mass) or
a disk of the top block. The block moves at the imposed speed u in x, which the drive holds
whatever the impulse (infinite mass in x: the drive takes the x impulse and its work), and
freely in y with mass m_top. Along the unit normal n (from disk i to its partner) the
impulse J on the partner is

    J = -(1 + e) (v_partner - v_i).n / (1/m + k),
    k = 1/m (free disk), 0 (floor disk), n_y^2 / m_top (block),

with the disk receiving -J n / m, the block +J n_y / m_top in y; J > 0 pushes them apart.
Kinetic energy lost: (1 - e^2) / 2 (v.n)^2 / (1/m + k).

The collapse guard (Luding & McNamara, Granular Matter 1, 113 (1998), the "TC model"): a
collision within t_c of a participant's previous one is elastic, and so is one slower
than `v_elastic` along the normal. Both are counted: they are what keeps an inelastic
hard-disk flow from collapsing, and how often they act tells whether it is still one.
`guard_event` counts them in windows of `ep.window` collisions: a window whose collisions come
faster than `ep.max_rate` per free disk per contact time, or of which more than
`ep.max_elastic` were forced elastic, stops the run with its status code.

Both event loops (all pairs, cells) collide a disk with its partner through
`collide_bodies` and count the event through `guard_event`.
"""

import math
from typing import Any, NamedTuple

from ..codes import FAIL_COLLISION_RATE, FAIL_FORCED_ELASTIC, OK
from ..events import fail
from ..jit import inlined

#: partner kinds
FREE = 0
FLOOR = 1
BLOCK = 2


class Partner(NamedTuple):
    """The body a free disk i collides with, as the event loop found it."""

    j: Any  #: its id: free disk j, or the wall disk's
    kind: Any  #: FREE, FLOOR or BLOCK
    rx: float  #: separation x_j - x_i, minimum image [m]
    ry: float  #: y_j - y_i [m]
    vx: float  #: its velocity [m/s] (the block's x speed is the drive's)
    vy: float
    last: float  #: the time of its previous collision [s] (-inf for walls)


@inlined
def restitution(e, t, last_i, last_j, t_c, v_n, v_elastic):
    """Coefficient for a collision at time t [s] of bodies whose previous collisions were
    at last_i and last_j [s] with normal approach speed |v_n| [m/s]: e, or 1 within t_c of
    either's previous collision or below v_elastic. Returns (coefficient, forced elastic)."""
    if t - last_i < t_c or t - last_j < t_c or abs(v_n) < v_elastic:
        return 1.0, True
    return e, False


@inlined
def normal_impulse(v_n, e, m, kind, ny, m_top):
    """Impulse J [N s] on the partner along n for a normal relative speed v_n [m/s]
    (negative when approaching), coefficient e, disk mass m [kg] and partner kind (see the
    module docstring); returns (J, kinetic energy lost [J])."""
    if kind == FREE:
        k = 1.0 / m
    elif kind == FLOOR:
        k = 0.0
    else:
        k = ny * ny / m_top
    inv = 1.0 / m + k
    impulse = -(1.0 + e) * v_n / inv
    lost = 0.5 * (1.0 - e * e) * v_n * v_n / inv
    return impulse, lost


@inlined
def collide_pair(rx, ry, vxi, vyi, vxj, vyj, e, m, kind, m_top):
    """Velocities after the collision of disk i with partner j at separation r = x_j - x_i
    [m] (touching), velocities v_i, v_j [m/s] (the block's x speed is the drive's).

    Returns (new vx_i, vy_i, vx_j, vy_j [m/s], impulse J [N s], x impulse on the partner
    [N s] (the drive's share, for a block), energy lost [J]); a pair not approaching is
    left as it is (J = 0).
    """
    s = math.sqrt(rx * rx + ry * ry)
    nx = rx / s
    ny = ry / s
    v_n = (vxj - vxi) * nx + (vyj - vyi) * ny
    if v_n >= 0.0:
        return vxi, vyi, vxj, vyj, 0.0, 0.0, 0.0
    impulse, lost = normal_impulse(v_n, e, m, kind, ny, m_top)
    vxi -= impulse * nx / m
    vyi -= impulse * ny / m
    if kind == FREE:
        vxj += impulse * nx / m
        vyj += impulse * ny / m
    elif kind == BLOCK:
        vyj += impulse * ny / m_top
    return vxi, vyi, vxj, vyj, impulse, impulse * nx, lost


@inlined
def collide_bodies(st, prm, ep, i, partner, t):
    """Collide free disk i with its Partner at time t [s], if they approach; returns
    (collided, forced elastic). A block collision adds its impulse [N s] to the block's
    sums, and its work on the free disks: the drive's, -u J_x, less what the block's fall
    gave up."""
    j, kind, rx, ry = partner.j, partner.kind, partner.rx, partner.ry
    vxj, vyj, last_j = partner.vx, partner.vy, partner.last
    vel, last = st.vel, st.last_collision
    top = st.top[0]
    vxi, vyi = vel[i, 0], vel[i, 1]
    s = math.sqrt(rx * rx + ry * ry)
    v_n = ((vxj - vxi) * rx + (vyj - vyi) * ry) / s
    if v_n >= 0.0:
        return False, False
    e, forced = restitution(ep.e, t, last[i], last_j, ep.t_repeat, v_n, ep.v_elastic)
    vxi, vyi, vxj2, vyj2, impulse, impulse_x, lost = collide_pair(
        rx, ry, vxi, vyi, vxj, vyj, e, prm.mass, kind, prm.m_top
    )
    vel[i, 0] = vxi
    vel[i, 1] = vyi
    last[i] = t
    sums = st.sums[0]
    if kind == FREE:
        vel[j, 0] = vxj2
        vel[j, 1] = vyj2
        last[j] = t
    elif kind == BLOCK:
        sums.fx += impulse_x
        sums.fy += impulse * ry / s
        sums.work_in += -prm.u * impulse_x - 0.5 * prm.m_top * (vyj2 * vyj2 - vyj * vyj)
        top.vy = vyj2
    sums.dissipated += lost
    sums.collisions += 1.0
    if forced:
        sums.forced_elastic += 1.0
    return True, forced


@inlined
def guard_event(guard, ep, n_free, forced, t, info):
    """Count an event in the collapse guard's window; at the window's end, its status."""
    guard.window_n += 1
    if forced:
        guard.window_elastic += 1
    if guard.window_n < ep.window:
        return OK
    span = t - guard.window_t
    rate = guard.window_n * ep.t_c / (n_free * span) if span > 0.0 else math.inf
    share = guard.window_elastic / guard.window_n
    guard.window_t = t
    guard.window_n = 0
    guard.window_elastic = 0
    if rate > ep.max_rate:
        return fail(info, FAIL_COLLISION_RATE, rate, -1, t)
    if share > ep.max_elastic:
        return fail(info, FAIL_FORCED_ELASTIC, share, -1, t)
    return OK
