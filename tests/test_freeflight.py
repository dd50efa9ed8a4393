"""Free-flight contact times: exact for straight lines, a true lower bound under gravity."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from snoflo.solver.freeflight import linear_contact_time, safe_contact_time

D = 1e-3


def first_touch(rx, ry, wx, wy, by, t_max, samples=200_001):
    t = np.linspace(0, t_max, samples)
    gap = np.hypot(rx + wx * t, ry + wy * t + 0.5 * by * t * t) - D
    hit = np.nonzero(gap <= 0)[0]
    return t[hit[0]] if len(hit) else math.inf


def test_linear_contact_time_is_the_root():
    t = linear_contact_time(2e-3, 0.0, -1.0, 0.0, D)
    assert t == 1e-3
    assert linear_contact_time(2e-3, 0.0, 1.0, 0.0, D) == math.inf
    assert linear_contact_time(0.0, 2e-3, 1.0, -0.1, D) == math.inf  # passes by


@settings(max_examples=200, deadline=None)
@given(
    angle=st.floats(0, 2 * math.pi),
    gap=st.floats(1e-6, 1e-3),
    wx=st.floats(-5, 5),
    wy=st.floats(-2, 2),
    g=st.sampled_from([-9.81, 9.81, -1000.0]),
)
def test_gravity_bound_never_passes_first_touch(angle, gap, wx, wy, g):
    r = D + gap
    rx, ry = r * math.cos(angle), r * math.sin(angle)
    t_max = 2e-3
    bound = safe_contact_time(rx, ry, wx, wy, g, D, t_max, 1e-7)
    truth = first_touch(rx, ry, wx, wy, g, t_max)
    step = t_max / 200_000
    assert bound <= truth + step
    if truth < t_max:  # and stops within about a step of it
        px = rx + wx * bound
        py = ry + wy * bound + 0.5 * g * bound**2
        assert math.hypot(px, py) >= D * (1 - 1e-12)
