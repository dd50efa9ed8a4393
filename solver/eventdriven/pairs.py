"""Contact prediction on the scene: a listed pair's geometry and flights, fed to predict.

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
from ..jit import inlined
from .predict import contact_time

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
