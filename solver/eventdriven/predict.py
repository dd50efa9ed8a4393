"""When two bodies in free flight first touch: the earliest root of a polynomial of degree
four at most.

Between collisions every body flies on a known curve: a free disk on a parabola under
`g_disks`, a floor disk stands still, the top block's disks move at the drive speed u in x
and fall freely in y. For a pair at separation r, relative velocity w and relative
acceleration (0, a) (a = a_j - a_i, vertical), the squared gap
    f(t) = |r + w t + (0, a) t^2 / 2|^2 - s^2          (s: the contact distance)
is a polynomial c4 t^4 + c3 t^3 + c2 t^2 + c1 t + c0 with
    c4 = a^2 / 4,  c3 = a w_y,  c2 = |w|^2 + a r_y,  c1 = 2 r.w,  c0 = |r|^2 - s^2,
and the first contact is the first t in [0, t_max] at which f falls from above zero to
zero. Equal accelerations (a = 0: two free disks, or a disk and the floor without gravity)
leave a quadratic, solved in closed form.

The general case never misses a root: the roots of f' split [0, t_max] into pieces on
which f is monotone, so that each piece holds at most one root and a sign change at its
ends finds it; f' is split the same way at the roots of f'', a quadratic. Each root's
bracket is then shrunk (false position, then bisection) down to adjacent floats, and the
time returned is the end of the last bracket at which f <= 0: at or just after the touch,
never before it. The quadratic's closed form is within round-off of the touch.

On the scene (`pair_contact_time`), a listed pair's geometry and flights are fed to it.

A free disk flies under `g_disks`, a floor disk stands still, a top-row disk moves with the
block (the drive's speed u in x, free fall under g in y). In x the pair meets as the
minimum image r_x or as an image k periods off. r_x lies within half a period and the
contact distance is less than that, so the images at r_x + k L (k >= 1) are met only with
w_x < 0, those at r_x - k L only with w_x > 0, and only while |r_x +- k L| - s <= |w_x| t_max:
those are tried, nearest first.
"""

import math

from ..freeflight import body_motion
from ..geometry import min_image, partner_position
from ..grains import contact_distance
from ..jit import inlined, kernel

#: steps of a bracket: the Illinois rule reaches adjacent floats in about ten; bisection,
#: which takes over after FALSE_POSITION_STEPS, in about 60 from any bracket of normal floats
MAX_STEPS = 200
FALSE_POSITION_STEPS = 40


@inlined
def _poly(c4, c3, c2, c1, c0, t):
    return (((c4 * t + c3) * t + c2) * t + c1) * t + c0


@inlined
def _slope(c4, c3, c2, c1, t):
    """f'(t) of the quartic."""
    return ((4.0 * c4 * t + 3.0 * c3) * t + 2.0 * c2) * t + c1


@inlined
def _value(c4, c3, c2, c1, c0, t, slope):
    return _slope(c4, c3, c2, c1, t) if slope else _poly(c4, c3, c2, c1, c0, t)


@inlined
def _bracket_root(c4, c3, c2, c1, c0, lo, hi, slope):
    """Point of [lo, hi] where the quartic (slope=False) or its derivative (slope=True)
    changes sign, the ends having opposite signs: the upper end of the last bracket, where
    the function has the sign it has at hi.

    The bracket shrinks by false position with the Illinois rule (the end that stays twice
    running has its value halved, so that both ends move: superlinear), then by bisection,
    until it holds no float between its ends.
    """
    f_lo = _value(c4, c3, c2, c1, c0, lo, slope)
    f_hi = _value(c4, c3, c2, c1, c0, hi, slope)
    above = f_lo > 0.0
    kept = 0  # +1: lo stayed last step, -1: hi stayed
    for step in range(MAX_STEPS):
        x = 0.5 * (lo + hi)
        if step < FALSE_POSITION_STEPS and f_hi != f_lo:
            secant = lo - f_lo * (hi - lo) / (f_hi - f_lo)
            if lo < secant < hi:
                x = secant
        if x <= lo or x >= hi:
            x = 0.5 * (lo + hi)
            if x <= lo or x >= hi:
                break
        f_x = _value(c4, c3, c2, c1, c0, x, slope)
        if (f_x > 0.0) == above:
            lo, f_lo = x, f_x
            if kept == -1:
                f_hi *= 0.5
            kept = -1
        else:
            hi, f_hi = x, f_x
            if kept == 1:
                f_lo *= 0.5
            kept = 1
    return hi


@inlined
def _quadratic_roots(a, b, c):
    """Real roots of a t^2 + b t + c = 0, ascending (r1 <= r2), in the cancellation-free
    form; (nan, nan) when there are none, (r, nan) for a linear one."""
    if a == 0.0:
        if b == 0.0:
            return math.nan, math.nan
        return -c / b, math.nan
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return math.nan, math.nan
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    if q == 0.0:  # b = 0 and c = 0: a double root at zero
        return 0.0, 0.0
    r1 = q / a
    r2 = c / q
    return min(r1, r2), max(r1, r2)


@inlined
def _critical_points(c4, c3, c2, c1, t_max):
    """Up to three points of (0, t_max) at which f' changes sign, ascending (nan beyond
    the count); f' is monotone between consecutive roots of f'' = 12 c4 t^2 + 6 c3 t + 2 c2."""
    r1, r2 = _quadratic_roots(12.0 * c4, 6.0 * c3, 2.0 * c2)
    b1 = r1 if 0.0 < r1 < t_max else math.nan
    b2 = r2 if 0.0 < r2 < t_max and r2 != r1 else math.nan
    if math.isnan(b1):
        b1, b2 = b2, math.nan
    k1 = k2 = k3 = math.nan
    lo = 0.0
    s_lo = _slope(c4, c3, c2, c1, lo)
    for k in range(3):
        hi = t_max if k == 2 else (b1 if k == 0 else b2)
        if math.isnan(hi):
            continue
        s_hi = _slope(c4, c3, c2, c1, hi)
        if (s_lo > 0.0) != (s_hi > 0.0):
            root = _bracket_root(c4, c3, c2, c1, 0.0, lo, hi, True)
            if math.isnan(k1):
                k1 = root
            elif math.isnan(k2):
                k2 = root
            else:
                k3 = root
        lo = hi
        s_lo = s_hi
    return k1, k2, k3


@inlined
def _approaching(c4, c3, c2, c1):
    """Whether f decreases just after t = 0: its first non-zero derivative is negative."""
    for c in (c1, c2, c3, c4):
        if c != 0.0:
            return c < 0.0
    return False


@kernel
def first_touch(c4, c3, c2, c1, c0, t_max):
    """First t in [0, t_max] [s] at which the quartic f falls from above zero to zero or
    below; inf if none.

    A pair already touching (f(0) <= 0) collides at once only while approaching (f decreasing
    at 0: a resting contact pressed by the block's fall counts); one separating from a
    collision is not found again until it has come apart and met anew.
    """
    if c0 <= 0.0 and _approaching(c4, c3, c2, c1):
        return 0.0
    k1, k2, k3 = _critical_points(c4, c3, c2, c1, t_max)
    lo = 0.0
    f_lo = c0
    for k in range(4):
        hi = t_max if k == 3 else (k1 if k == 0 else (k2 if k == 1 else k3))
        if math.isnan(hi):
            continue
        f_hi = _poly(c4, c3, c2, c1, c0, hi)
        if f_lo > 0.0 and f_hi <= 0.0:
            return _bracket_root(c4, c3, c2, c1, c0, lo, hi, False)
        lo = hi
        f_lo = f_hi
    return math.inf


@inlined
def _out_of_reach(rx, ry, wx, wy, a, s, t_max):
    """Whether a pair cannot touch within t_max [s] by a bound that misses no contact: its
    path departs from the straight line r + w t by |a| t^2 / 2 at most, so a line that
    stays farther than s + |a| t_max^2 / 2 keeps the pair apart (most pairs, at a few ns
    against a few hundred for the quartic)."""
    ww = wx * wx + wy * wy
    t = 0.0
    if ww > 0.0:
        t = min(max(-(rx * wx + ry * wy) / ww, 0.0), t_max)
    px = rx + wx * t
    py = ry + wy * t
    reach = s + 0.5 * abs(a) * t_max * t_max
    return px * px + py * py > reach * reach


@inlined
def gap_polynomial(rx, ry, wx, wy, a, s):
    """Coefficients (c4, c3, c2, c1, c0) of f(t) = |r + w t + (0, a) t^2/2|^2 - s^2 for a
    pair at separation r [m], relative velocity w [m/s], relative vertical acceleration
    a [m/s^2] and contact distance s [m]."""
    return (0.25 * a * a, a * wy, wx * wx + wy * wy + a * ry, 2.0 * (rx * wx + ry * wy),
            rx * rx + ry * ry - s * s)  # fmt: skip


@kernel
def contact_time(rx, ry, wx, wy, a, s, t_max):
    """First time in [0, t_max] [s] at which a pair (see gap_polynomial) touches; inf if it
    does not. Equal accelerations (a = 0) take the closed form of the quadratic."""
    c4, c3, c2, c1, c0 = gap_polynomial(rx, ry, wx, wy, a, s)
    if a != 0.0:
        if c0 > 0.0 and _out_of_reach(rx, ry, wx, wy, a, s, t_max):
            return math.inf
        return first_touch(c4, c3, c2, c1, c0, t_max)
    if c0 <= 0.0:  # touching: now if approaching; a straight line parting never comes back
        return 0.0 if _approaching(0.0, 0.0, c2, c1) else math.inf
    if c1 >= 0.0:  # apart and not approaching
        return math.inf
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0.0:
        return math.inf
    t = 2.0 * c0 / (-c1 + math.sqrt(disc))
    return t if t <= t_max else math.inf


#: most periodic images tried ahead of the minimum image: a horizon t_max must keep
#: |w_x| t_max below MAX_IMAGES periods (solver.eventdriven.loop's does, by far)
MAX_IMAGES = 64


@inlined
def pair_contact_time(st, prm, p, t_max):
    """First time in [0, t_max] [s] at which listed pair p of state `st` touches, if every
    body flies freely until then; inf if it does not."""
    pos, vel = st.pos, st.vel
    top = st.top[0]
    n_free = pos.shape[0]
    i = st.pair_i[p]
    j = st.pair_j[p]
    xj, yj = partner_position(j, pos, n_free, prm.n_wall, prm.d, prm.period, prm.x_floor, top.x,
                              top.y)  # fmt: skip
    vxi, vyi, ayi = body_motion(i, vel, n_free, prm, top)
    vxj, vyj, ayj = body_motion(j, vel, n_free, prm, top)
    ry = yj - pos[i, 1]
    wy = vyj - vyi
    a = ayj - ayi
    s = contact_distance(st.radius, i, j, n_free, prm.d)
    # a contact needs |r_y| <= s: a pair whose heights cannot close to that in t_max is
    # passed over before any image (most pairs of different layers)
    if abs(ry) - s > (abs(wy) + 0.5 * abs(a) * t_max) * t_max:
        return math.inf
    rx = min_image(xj - pos[i, 0], prm.period)
    wx = vxj - vxi
    first = contact_time(rx, ry, wx, wy, a, s, t_max)
    # an image k periods ahead can only be met moving back towards it, and the other way
    # round: only the images the pair heads for are tried, as far as it reaches in x
    if wx == 0.0:
        return first
    ahead = -prm.period if wx > 0.0 else prm.period
    reach = abs(wx) * t_max + s
    x = rx + ahead
    for _ in range(MAX_IMAGES):
        if abs(x) >= reach:
            break
        first = min(first, contact_time(x, ry, wx, wy, a, s, t_max))
        x += ahead
    return first
