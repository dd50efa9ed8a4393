"""The isolated head-on collision against the analytic law (docs/model.md, "Contact laws")."""

import math

import numpy as np
import pytest

from snoflo.solver.collision import calibrate, collide

K1, M, DT = 45000.0, 5e-7, 1e-7


@pytest.mark.parametrize("wall", [False, True])
def test_verlet_restitution_and_contact_time_are_analytic(wall):
    r = collide(K1, K1 / 0.49, M, DT, 1.0, "verlet", "walton_braun", wall)
    assert abs(r["restitution"] - 0.7) < 1e-3
    # (pi/2)(sqrt(mu/K1) + sqrt(mu/K2)) and V sqrt(mu/K1) with mu = m (wall) or m/2, by hand
    t_c, overlap = (8.9012e-6, 3.3333e-6) if wall else (6.2941e-6, 2.3570e-6)
    assert r["contact_time"] == pytest.approx(t_c, rel=0.01)
    assert r["analytic_contact_time"] == pytest.approx(t_c, rel=1e-4)
    assert r["max_overlap"] == pytest.approx(overlap, rel=0.01)
    assert r["analytic_max_overlap"] == pytest.approx(overlap, rel=1e-4)


def test_thesis_integrator_with_its_calibration_gives_its_restitution():
    r = collide(K1, K1 / 0.45, M, DT, 1.0, "snoflo1988", "snoflo1988")
    assert r["restitution"] == pytest.approx(0.699, abs=0.003)
    assert r["analytic_restitution"] == pytest.approx(0.670820, abs=1e-6)


@pytest.mark.parametrize("integrator", ["verlet", "snoflo1988"])
def test_restitution_does_not_depend_on_impact_speed(integrator):
    values = [
        collide(K1, K1 / 0.49, M, DT, v, integrator)["restitution"] for v in (0.01, 0.1, 1.0, 10.0)
    ]
    assert max(values) - min(values) < 1e-9


def test_1988_error_is_first_order_and_far_above_verlet():
    exact = math.sqrt(0.49)
    err = {
        integ: [
            abs(collide(K1, K1 / 0.49, M, dt, 1.0, integ)["restitution"] - exact)
            for dt in (4e-7, 2e-7, 1e-7)
        ]
        for integ in ("verlet", "snoflo1988")
    }
    ratios = np.array(err["snoflo1988"][:-1]) / np.array(err["snoflo1988"][1:])
    np.testing.assert_allclose(ratios, 2.0, rtol=0.15)
    assert max(err["verlet"]) < 0.1 * min(err["snoflo1988"])


def test_calibration_recovers_the_thesis_ratio():
    result = calibrate(0.7, K1, M, DT, "snoflo1988")
    assert result["k_ratio"] == pytest.approx(0.45, abs=0.003)
    assert result["restitution"] == pytest.approx(0.7, abs=1e-9)
    assert calibrate(0.7, K1, M, DT, "verlet")["k_ratio"] == pytest.approx(0.49, abs=0.001)


#: damping ratio of e = 0.7, -ln e / sqrt(pi^2 + ln^2 e), by hand
ZETA_07 = 0.1128085


@pytest.mark.parametrize("wall", [False, True])
def test_dashpot_collision_has_its_closed_forms(wall):
    """Restitution e and contact time pi / (omega sqrt(1 - zeta^2)) at every touch phase; the
    force jumps by the damper's eta v at touch and at release, so the error is at most one
    step of it, 2 zeta omega dt, and the contact time is off by less than a step."""
    mu = M if wall else 0.5 * M
    omega = math.sqrt(K1 / mu)
    t_c = math.pi / (omega * math.sqrt(1.0 - ZETA_07**2))
    for k in range(8):
        r = collide(K1, K1 / 0.49, M, DT, 1.0, "verlet", "linear_dashpot", wall, phase=k / 8)
        assert abs(r["restitution"] - 0.7) <= 2.0 * ZETA_07 * omega * DT, k
        assert abs(r["contact_time"] - t_c) <= DT, k
        assert r["max_overlap"] == pytest.approx(r["analytic_max_overlap"], rel=0.01)
    assert r["analytic_contact_time"] == pytest.approx(t_c, rel=1e-6)
    # the damped oscillation's first turn, by hand: exp(-zeta atan(sqrt(1 - z^2) / z) /
    # sqrt(1 - z^2)) = 0.84747 of the undamped V sqrt(mu / K1)
    assert r["analytic_max_overlap"] == pytest.approx(0.84747 / omega, rel=1e-4)


def test_dashpot_under_the_1988_scheme_is_first_order():
    def mean_error(dt):
        return np.mean([collide(K1, K1 / 0.49, M, dt, 1.0, "snoflo1988", "linear_dashpot",
                                phase=k / 8)["restitution"] - 0.7 for k in range(8)])  # fmt: skip

    errors = [mean_error(dt) for dt in (2e-7, 1e-7, 5e-8)]
    np.testing.assert_allclose(np.array(errors[:-1]) / errors[1:], 2.0, rtol=0.1)


def test_calibration_gives_the_dashpot_restitution_setting():
    result = calibrate(0.7, K1, M, DT, "snoflo1988", "linear_dashpot")
    assert result["restitution"] == pytest.approx(0.7, abs=1e-9)
    assert result["restitution_setting"] < 0.7  # the scheme's error adds restitution
    setting = calibrate(0.7, K1, M, DT, "verlet", "linear_dashpot")["restitution_setting"]
    assert setting == pytest.approx(0.7, abs=2.0 * ZETA_07 * math.sqrt(2 * K1 / M) * DT)
