"""The isolated head-on collision: the contact law and integrator on one pair, and the
calibration of K2 for a wanted restitution (the thesis found K1/K2 = 0.45 by trial).

Two free disks approach along the line of centres at relative speed V (centre-of-mass
frame), or one disk hits a fixed wall disk at speed V; the run starts at first touch.
"""
from __future__ import annotations

import math

from .contact import pair_force
from .jit import kernel
from .layout import INT_VERLET, LAW_SNOFLO1988, LAW_WALTON_BRAUN

_MAX_STEPS = 10_000_000


@kernel
def _collide(law, integrator, k1, k2, mass, wall, d, dt, speed):
    """Returns (restitution, contact time [s], max overlap [m], steps) of one collision."""
    m1 = mass
    inv_m2 = 0.0 if wall else 1.0 / mass
    x1 = 0.0
    x2 = d
    v1 = speed if wall else 0.5 * speed
    v2 = 0.0 if wall else -0.5 * speed
    a1 = 0.0
    a2 = 0.0
    dmax, d0, s1, s2, f = 0.0, 0.0, math.inf, math.inf, 0.0
    plastic = 1.0 - k1 / k2
    t = 0.0
    f_prev = 0.0
    max_overlap = 0.0
    touched = False
    # forces are evaluated at the end of a Verlet step but at the start of a 1988 step
    dt_lag = 0.0 if integrator == INT_VERLET else dt
    s_eval = d
    for step in range(_MAX_STEPS):
        if integrator == INT_VERLET:
            x1 += v1 * dt + 0.5 * a1 * dt * dt
            x2 += v2 * dt + 0.5 * a2 * dt * dt
            s = x2 - x1
            s_eval = s
            force, _, _, dmax, d0, s1, s2, f = pair_force(s, dmax, d0, s1, s2, f, law, d, k1, k2, plastic)
            b1 = -force / m1
            b2 = force * inv_m2
            v1 += 0.5 * (a1 + b1) * dt
            v2 += 0.5 * (a2 + b2) * dt
            a1, a2 = b1, b2
        else:
            s = x2 - x1
            s_eval = s
            force, _, _, dmax, d0, s1, s2, f = pair_force(s, dmax, d0, s1, s2, f, law, d, k1, k2, plastic)
            a1 = -force / m1
            a2 = force * inv_m2
            x1 += v1 * dt + 0.5 * a1 * dt * dt
            x2 += v2 * dt + 0.5 * a2 * dt * dt
            v1 += a1 * dt
            v2 += a2 * dt
        t += dt
        if d - s > max_overlap:
            max_overlap = d - s
        if force > 0.0:
            touched = True
        elif touched:
            # the force is linear in the overlap here: interpolate its zero crossing
            raw = k2 * (d - s_eval - d0)
            t_end = t - dt + dt * f_prev / (f_prev - raw) if f_prev > raw else t
            return (v2 - v1) / speed, t_end - dt_lag, max_overlap, step + 1
        f_prev = force
    return math.nan, math.nan, max_overlap, _MAX_STEPS


def _law_code(law: str) -> int:
    return {"walton_braun": LAW_WALTON_BRAUN, "snoflo1988": LAW_SNOFLO1988}[law]


def _integrator_code(integrator: str) -> int:
    return {"verlet": INT_VERLET, "snoflo1988": 1}[integrator]


def collide(k_load: float, k_unload: float, mass: float, dt: float, speed: float,
            integrator: str = "verlet", contact_law: str = "walton_braun",
            wall: bool = False, diameter: float = 0.001) -> dict:
    """Simulate one head-on collision; returns measured and analytic figures (SI units)."""
    if not (0 < k_load <= k_unload):
        raise ValueError(f"need 0 < k_load <= k_unload, got {k_load:g} and {k_unload:g} N/m")
    if min(mass, dt, speed, diameter) <= 0:
        raise ValueError("mass, dt, speed and diameter must be positive")
    e, t_c, overlap, steps = _collide(_law_code(contact_law), _integrator_code(integrator),
                                      k_load, k_unload, mass, wall, diameter, dt, speed)
    mu = mass if wall else 0.5 * mass
    return {
        "restitution": float(e),
        "contact_time": float(t_c),
        "max_overlap": float(overlap),
        "steps": int(steps),
        "analytic_restitution": math.sqrt(k_load / k_unload),
        "analytic_contact_time": 0.5 * math.pi * (math.sqrt(mu / k_load) + math.sqrt(mu / k_unload)),
        "analytic_max_overlap": speed * math.sqrt(mu / k_load),
    }


def calibrate(restitution: float, k_load: float, mass: float, dt: float,
              integrator: str = "verlet", contact_law: str = "walton_braun",
              wall: bool = False, speed: float = 1.0) -> dict:
    """The K2 for which the simulated collision has the wanted restitution (bisection on K1/K2)."""
    if not 0 < restitution <= 1:
        raise ValueError(f"restitution must be in (0, 1], got {restitution}")

    def measured(ratio: float) -> float:
        return collide(k_load, k_load / ratio, mass, dt, speed, integrator, contact_law, wall)["restitution"]

    lo, hi = 1e-6, 1.0
    if measured(hi) < restitution:
        raise ValueError(f"restitution {restitution} is out of reach: K1/K2 = 1 gives "
                         f"{measured(hi):.4f} with this integrator and step")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if measured(mid) < restitution:
            lo = mid
        else:
            hi = mid
    ratio = 0.5 * (lo + hi)
    return {"k_unload": k_load / ratio, "k_ratio": ratio, "restitution": measured(ratio),
            "analytic_k_ratio": restitution**2}
