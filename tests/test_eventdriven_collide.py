"""Collision rules of the event-driven method against analytic results and the
conservation laws: two free disks, a disk and a floor disk, a disk and the driven block."""

import numpy as np
import pytest
from numba import njit

from snoflo.solver.eventdriven.collide import BLOCK, FLOOR, FREE, collide_pair, restitution

M, M_TOP, D = 5e-7, 0.0163, 1e-3


@njit
def _collide(rx, ry, vxi, vyi, vxj, vyj, e, kind):
    return collide_pair(rx, ry, vxi, vyi, vxj, vyj, e, M, kind, M_TOP)


@pytest.mark.parametrize("e", [1.0, 0.7, 0.0])
def test_head_on_equal_disks(e):
    vxi, vyi, vxj, vyj, impulse, _, lost = _collide(D, 0.0, 1.0, 0.0, -1.0, 0.0, e, FREE)
    assert (vxi, vxj) == pytest.approx((-e, e), abs=1e-15)
    assert vyi == vyj == 0.0
    assert impulse == pytest.approx((1 + e) * M, rel=1e-15)
    assert lost == pytest.approx((1 - e * e) * M, rel=1e-15, abs=1e-30)


def _random_contacts(n, seed):
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, 2 * np.pi, n)
    v = rng.normal(0.0, 2.0, (n, 4))
    return D * np.cos(angle), D * np.sin(angle), v, rng.uniform(0.0, 1.0, n)


def _normal_tangential(rx, ry, wx, wy):
    s = np.hypot(rx, ry)
    return (wx * rx + wy * ry) / s, (-wx * ry + wy * rx) / s


def test_two_free_disks_conserve_momentum_and_lose_what_the_rule_says():
    rx, ry, v, e = _random_contacts(2000, 1)
    for k in range(len(rx)):
        vxi, vyi, vxj, vyj = v[k]
        a = _collide(rx[k], ry[k], vxi, vyi, vxj, vyj, e[k], FREE)
        n0, t0 = _normal_tangential(rx[k], ry[k], vxj - vxi, vyj - vyi)
        n1, t1 = _normal_tangential(rx[k], ry[k], a[2] - a[0], a[3] - a[1])
        assert a[0] + a[2] == pytest.approx(vxi + vxj, abs=1e-14)
        assert a[1] + a[3] == pytest.approx(vyi + vyj, abs=1e-14)
        ke0 = 0.5 * M * (vxi**2 + vyi**2 + vxj**2 + vyj**2)
        ke1 = 0.5 * M * (a[0] ** 2 + a[1] ** 2 + a[2] ** 2 + a[3] ** 2)
        if n0 >= 0.0:  # parting: untouched
            assert a[:4] == (vxi, vyi, vxj, vyj) and a[4] == 0.0
            continue
        assert n1 == pytest.approx(-e[k] * n0, abs=1e-13)
        assert t1 == pytest.approx(t0, abs=1e-13)
        assert ke0 - ke1 == pytest.approx(a[6], rel=1e-9, abs=1e-20)
        if e[k] == 1.0:
            assert ke1 == pytest.approx(ke0, rel=1e-14)


def test_disk_bounces_off_a_floor_disk():
    rx, ry, v, e = _random_contacts(500, 2)
    for k in range(len(rx)):
        vxi, vyi = v[k, :2]
        a = _collide(rx[k], ry[k], vxi, vyi, 0.0, 0.0, e[k], FLOOR)
        n0, t0 = _normal_tangential(rx[k], ry[k], -vxi, -vyi)
        n1, t1 = _normal_tangential(rx[k], ry[k], -a[0], -a[1])
        assert a[2:4] == (0.0, 0.0)  # the floor does not move
        if n0 < 0.0:
            assert n1 == pytest.approx(-e[k] * n0, abs=1e-13)
            assert t1 == pytest.approx(t0, abs=1e-13)
            assert 0.5 * M * (vxi**2 + vyi**2 - a[0] ** 2 - a[1] ** 2) == pytest.approx(
                a[6], rel=1e-9, abs=1e-20
            )


def test_disk_meets_the_driven_block():
    # the block keeps the drive's x speed u; y momentum of disk + block is conserved, and the
    # energy of both changes by the drive's work (-u times the x impulse) minus the loss
    rx, ry, v, e = _random_contacts(2000, 3)
    u = 5.0
    for k in range(len(rx)):
        vxi, vyi, _, vyj = v[k]
        a = _collide(rx[k], ry[k], vxi, vyi, u, vyj, e[k], BLOCK)
        assert a[2] == u
        n0, _ = _normal_tangential(rx[k], ry[k], u - vxi, vyj - vyi)
        if n0 >= 0.0:
            continue
        n1, _ = _normal_tangential(rx[k], ry[k], u - a[0], a[3] - a[1])
        assert n1 == pytest.approx(-e[k] * n0, abs=1e-12)
        assert M * a[1] + M_TOP * a[3] == pytest.approx(M * vyi + M_TOP * vyj, abs=1e-15)
        ke0 = 0.5 * M * (vxi**2 + vyi**2) + 0.5 * M_TOP * vyj**2
        ke1 = 0.5 * M * (a[0] ** 2 + a[1] ** 2) + 0.5 * M_TOP * a[3] ** 2
        drive_work = -u * a[5]
        assert ke1 - ke0 == pytest.approx(drive_work - a[6], rel=1e-9, abs=1e-18)


@njit
def _restitution(t, last_i, last_j, v_n):
    return restitution(0.7, t, last_i, last_j, 1e-6, v_n, 1e-4)


def test_collapse_guard_makes_quick_repeats_and_slow_touches_elastic():
    assert _restitution(1.0, 0.5, 0.5, -1.0) == (0.7, False)
    assert _restitution(1.0, 1.0 - 5e-7, 0.5, -1.0) == (1.0, True)  # i collided just before
    assert _restitution(1.0, 0.5, 1.0 - 5e-7, -1.0) == (1.0, True)  # so did j
    assert _restitution(1.0, 0.5, 0.5, -5e-5) == (1.0, True)  # slower than the cut-off
