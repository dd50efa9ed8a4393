"""Collision prediction of the event-driven method: analytic contact times, and no contact
missed or invented over thousands of generated pairs, against fine stepping of the motion
itself (not of the polynomial)."""

import math

import numpy as np
import pytest

from snoflo.solver.eventdriven.predict import contact_time

D = 1e-3  # contact distance [m]


def test_head_on_pair_meets_when_the_gap_closes():
    # centres 3 d apart closing at 1 m/s: the 2 d gap closes in 2 ms
    assert contact_time(3 * D, 0.0, -1.0, 0.0, 0.0, D, 1.0) == pytest.approx(2e-3, rel=1e-15)


def test_block_falling_from_rest_onto_a_disk():
    # a top-row disk 2 d above a resting disk, the block falling at 10 m/s^2:
    # d = a t^2 / 2 closes the gap
    t = contact_time(0.0, 2 * D, 0.0, 0.0, -10.0, D, 1.0)
    assert t == pytest.approx(math.sqrt(2 * D / 10.0), rel=1e-14)


def test_disk_thrown_up_falls_back_onto_the_floor_disk():
    # partner (floor disk) 2 d below, the disk rising at 1 m/s under g = 9.81 m/s^2:
    # the partner's relative y is -2d - t + g t^2 / 2, touching again at -d
    g = 9.81
    t = contact_time(0.0, -2 * D, 0.0, -1.0, g, D, 1.0)
    assert t == pytest.approx((1.0 + math.sqrt(1.0 + 2.0 * g * D)) / g, rel=1e-14)


def test_horizon_and_parting_pairs():
    assert contact_time(3 * D, 0.0, -1.0, 0.0, 0.0, D, 1e-3) == math.inf  # beyond t_max
    assert contact_time(3 * D, 0.0, 1.0, 0.0, 0.0, D, 1.0) == math.inf  # moving apart
    assert contact_time(0.0, 3 * D, 1.0, 0.0, 0.0, D, 1.0) == math.inf  # passing by
    # just collided (overlapping by round-off) and parting: not found again at once
    assert contact_time(D * (1 - 1e-12), 0.0, 1.0, 0.0, 0.0, D, 1.0) == math.inf
    # parting from an overlap under a pull that brings it back: the later touch, not now
    t = contact_time(0.0, -D * (1 - 1e-12), 0.0, -1.0, 9.81, D, 1.0)
    assert t == pytest.approx(2.0 / 9.81, rel=1e-6)
    # touching and approaching: now; resting and pressed by the block's fall: now
    assert contact_time(D, 0.0, -1.0, 0.0, 0.0, D, 1.0) == 0.0
    assert contact_time(0.0, D, 0.0, 0.0, -10.0, D, 1.0) == 0.0


def _gap_squared(rx, ry, wx, wy, a, t):
    """|r(t)|^2 from the motion itself, t of any shape broadcast against the pair arrays."""
    px = rx + wx * t
    py = ry + wy * t + 0.5 * a * t * t
    return px * px + py * py


@pytest.mark.parametrize("accelerated", [False, True])
def test_no_contact_missed_or_invented_against_fine_stepping(accelerated):
    rng = np.random.default_rng(11 + accelerated)
    n, t_max, samples = 4000, 2e-3, 40001
    dist = D * rng.uniform(1.0001, 3.0, n)
    angle = rng.uniform(0, 2 * np.pi, n)
    rx, ry = dist * np.cos(angle), dist * np.sin(angle)
    speed = 10.0 ** rng.uniform(-2, 1, n)
    heading = angle + np.pi + rng.uniform(-1.2, 1.2, n)  # mostly closing, some grazing
    wx, wy = speed * np.cos(heading), speed * np.sin(heading)
    a = (rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-1, 4, n)) if accelerated else 0 * rx
    times = np.linspace(0.0, t_max, samples)
    step = times[1]
    found = 0
    for k in range(n):
        t = contact_time(rx[k], ry[k], wx[k], wy[k], a[k], D, t_max)
        f = _gap_squared(rx[k], ry[k], wx[k], wy[k], a[k], times) - D * D
        inside = np.flatnonzero(f <= 0.0)
        if len(inside):  # fine stepping sees an overlap: the prediction is its first touch
            first = inside[0]
            assert times[first - 1] < t <= times[first] + 1e-12 * t_max, k
            found += 1
        elif t < math.inf:  # a graze between two samples: touching there, apart before
            assert abs(math.sqrt(_gap_squared(rx[k], ry[k], wx[k], wy[k], a[k], t)) - D) < 1e-9 * D
            assert np.all(f[times < t] > 0.0)
            window = (times > t - step) & (times < t + step)
            assert np.all(f[window] < 1e-3 * D * D)  # a near-tangent pass, not a deep one
    assert found > n // 4  # the generated pairs meet often enough to test something
