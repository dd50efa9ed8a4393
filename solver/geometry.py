"""Periodic geometry of the shear cell: wrapping, minimum image and wall-disk positions.

Free disks have ids 0..N-1; the W bottom wall disks ids N..N+W-1 (x = (w + 1/2) d, y = 0);
the W top wall disks ids N+W..N+2W-1 (x = (w + 1/2) d + top shift, y = y_top). The floor
row may carry an offset too (zero in the thesis scene; a shifted copy of a scene tests
translation invariance).
"""

from .jit import inlined


@inlined
def wrap(x, period):
    """x folded into [0, period) for |x| < 2 period [m]."""
    if x >= period:
        x -= period
        if x >= period:
            x -= period
    elif x < 0.0:
        x += period
        if x >= period:  # -tiny + period rounds to period
            x = 0.0
    return x


@inlined
def min_image(dx, period):
    """Shortest periodic x difference for |dx| < 1.5 period [m]."""
    half = 0.5 * period
    if dx > half:
        dx -= period
    elif dx < -half:
        dx += period
    return dx


@inlined
def wall_position(w, n_wall, d, period, floor_shift, top_shift, y_top):
    """Centre (x, y) [m] of wall disk w (0..W-1 bottom, W..2W-1 top), x in [0, period)."""
    if w < n_wall:
        return wrap((w + 0.5) * d + floor_shift, period), 0.0
    return wrap((w - n_wall + 0.5) * d + top_shift, period), y_top


@inlined
def partner_position(j, pos, n_free, n_wall, d, period, floor_shift, top_shift, y_top):
    """Centre (x, y) [m] of disk `j` (free or wall), x in [0, period)."""
    if j < n_free:
        return pos[j, 0], pos[j, 1]
    return wall_position(j - n_free, n_wall, d, period, floor_shift, top_shift, y_top)
