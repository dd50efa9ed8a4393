"""An O(N^2) NumPy reference for the contact forces of a fresh configuration.

Fresh means no history: every overlapping pair is loading for the first time, so both laws
give F = K1 delta. Wall rows are explicit disk positions; the minimum image is np.round.
"""

import numpy as np


def bodies_of(pos, y_top, top_shift, floor_shift, d, width):
    """Centres (N + 2W, 2) [m] of the free disks, the floor row and the top row."""
    period = width * d
    wall_x = (np.arange(width) + 0.5) * d
    return np.vstack(
        [
            pos,
            np.column_stack([np.mod(wall_x + floor_shift, period), np.zeros(width)]),
            np.column_stack([np.mod(wall_x + top_shift, period), np.full(width, y_top)]),
        ]
    )


def overlaps(pos, y_top, top_shift, floor_shift, d, width):
    """Overlap d - s [m] of every two bodies (N + 2W, N + 2W), 0 where apart, for a body
    itself and between wall disks."""
    period = width * d
    bodies = bodies_of(pos, y_top, top_shift, floor_shift, d, width)
    r = bodies[None, :, :] - bodies[:, None, :]
    r[..., 0] -= period * np.round(r[..., 0] / period)
    delta = np.maximum(d - np.hypot(r[..., 0], r[..., 1]), 0.0)
    np.fill_diagonal(delta, 0.0)
    n = len(pos)
    delta[n:, n:] = 0.0
    return delta


def naive_forces(pos, y_top, top_shift, floor_shift, d, k1, width):
    """Forces on the free disks (N, 2) and the total force on the top row (2,) [N]."""
    period = width * d
    bodies = bodies_of(pos, y_top, top_shift, floor_shift, d, width)
    n = len(pos)
    frc = np.zeros((len(bodies), 2))
    for i in range(n):
        r = bodies - bodies[i]
        r[:, 0] -= period * np.round(r[:, 0] / period)
        s = np.hypot(r[:, 0], r[:, 1])
        partner = np.arange(len(bodies)) > i
        touching = partner & (s < d)
        f = (k1 * (d - s[touching]) / s[touching])[:, None] * r[touching]
        frc[touching] += f
        frc[i] -= f.sum(axis=0)
    return frc[:n], frc[n + width :].sum(axis=0)
