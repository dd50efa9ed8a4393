"""An O(N^2) NumPy reference for the contact forces of a fresh configuration.

Fresh means no history: every overlapping pair is loading for the first time, so both laws
give F = K1 delta. Wall rows are explicit disk positions; the minimum image is np.round.
"""

import numpy as np


def naive_forces(pos, y_top, top_shift, floor_shift, d, k1, width):
    """Forces on the free disks (N, 2) and the total force on the top row (2,) [N]."""
    period = width * d
    wall_x = (np.arange(width) + 0.5) * d
    bodies = np.vstack(
        [
            pos,
            np.column_stack([np.mod(wall_x + floor_shift, period), np.zeros(width)]),
            np.column_stack([np.mod(wall_x + top_shift, period), np.full(width, y_top)]),
        ]
    )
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
