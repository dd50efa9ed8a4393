"""The isolated head-on collision: the contact law and integrator on one pair, and the
calibration of K2 for a wanted restitution (the thesis found K1/K2 = 0.45 by trial).

Two free disks approach along the line of centres at relative speed V (centre-of-mass
frame), or one disk hits a fixed floor disk at speed V; the run starts at first touch. The
pair sits in a shear cell of its own, with no drive and no gravity, and advances with the
very step functions of the time loop (solver.kernel).
"""

from __future__ import annotations

import math

import numpy as np

from . import kinds
from . import records as rec
from .codes import CONTACT_LAWS, INT_VERLET, INTEGRATORS, OK
from .contact import contact_margin
from .geometry import min_image
from .jit import kernel
from .kernel import snoflo1988_step, verlet_step
from .params import Params, make_workspace
from .sections import TANGENTIAL_RATIO
from .state import all_pairs, new_state

_MAX_STEPS = 10_000_000
#: wall disks per row of the cell the collision runs in (the walls stay out of reach)
_CELL_WIDTH = 4


def _pair_scene(k1, k2, mass, dt, law, integrator, wall, d, speed, mu_p=0.0, k_t=0.0, gap=0.0):
    """Parameters and state of two free disks touching head-on at (d, 3d) and (2d, 3d), each
    approaching at speed / 2, or of one disk falling at `speed` onto floor disk 0; with
    `gap` [m] they start that far apart instead (the first touch falls within a step)."""
    prm = Params(
        d=d,
        mass=mass,
        k1=k1,
        k2=k2,
        plastic=1.0 - k1 / k2,
        period=_CELL_WIDTH * d,
        n_wall=_CELL_WIDTH,
        u=0.0,
        m_top=1.0,
        g=0.0,
        g_disks=0.0,
        dt=dt,
        law=CONTACT_LAWS[law].code,
        integrator=INTEGRATORS[integrator].code,
        free_flight=False,
        overlap_max=math.inf,
        y_ceiling=20.0 * d,
        profile_dt=math.inf,
        bin_h=d,
        skin=0.3 * d,
        verlet_list=False,
        x_floor=0.0,
        parts=1,
        reach=d,
        mu_p=mu_p,
        k_t=k_t,
        sort_every=0,
    )
    if wall:
        pos = np.array([[0.5 * d, d + gap]])
        vel = np.array([[0.0, -speed]])
    else:
        pos = np.array([[d - 0.5 * gap, 3.0 * d], [2.0 * d + 0.5 * gap, 3.0 * d]])
        vel = np.array([[0.5 * speed, 0.0], [-0.5 * speed, 0.0]])
    pair_i, pair_j = all_pairs(len(pos), _CELL_WIDTH)
    top = rec.record(rec.TOP)
    top["y"] = 10.0 * d
    return prm, new_state(pos, vel, (pair_i, pair_j, len(pair_i)), top, 1)


@kernel
def _separation(pos, wall, period):
    """Centre distance of the colliding pair (list entry 0) [m]."""
    if wall:
        return pos[0, 1]
    return min_image(pos[1, 0] - pos[0, 0], period)


@kernel
def _collide(st, prm, ws, info, speed, wall):
    """Step until the contact of pair 0 ends; returns (restitution, contact time [s],
    max overlap [m], steps), NaNs if it never ends or a step fails."""
    h = st.pair_hist
    margin_prev = 0.0
    max_overlap = 0.0
    touched = False
    # forces are evaluated at the end of a Verlet step but at the start of a 1988 step
    verlet = prm.integrator == INT_VERLET
    dt_lag = 0.0 if verlet else prm.dt
    for step in range(_MAX_STEPS):
        if verlet:
            status = verlet_step(st, prm, ws, info[0], math.inf)
            s_eval = _separation(st.pos, wall, prm.period)
        else:
            s_eval = _separation(st.pos, wall, prm.period)  # before the move: forces first
            status = snoflo1988_step(st, prm, ws, info[0], math.inf)
        if status != OK:
            break
        t = st.clock[0].t
        margin = contact_margin(s_eval, h[0].f, h[0].d0, prm.law, prm.d, prm.k2)
        if prm.d - s_eval > max_overlap:
            max_overlap = prm.d - s_eval
        if margin > 0.0:
            touched = True
        elif touched:
            # the margin is linear in the overlap here: interpolate its zero crossing
            t_end = t - prm.dt + prm.dt * margin_prev / (margin_prev - margin) if (
                margin_prev > margin) else t  # fmt: skip
            rebound = st.vel[0, 1] if wall else st.vel[1, 0] - st.vel[0, 0]
            return rebound / speed, t_end - dt_lag, max_overlap, step + 1
        margin_prev = margin
    return math.nan, math.nan, max_overlap, _MAX_STEPS


def collide(
    k_load: float,
    k_unload: float,
    mass: float,
    dt: float,
    speed: float,
    integrator: str = "verlet",
    contact_law: str = "walton_braun",
    wall: bool = False,
    diameter: float = 0.001,
    phase: float = 0.0,
) -> dict:
    """Simulate one head-on collision; returns measured and analytic figures (SI units).

    The disks touch first `phase` (in [0, 1)) of a step after the start: 0 at the start.
    """
    if not (0 < k_load <= k_unload):
        raise ValueError(f"need 0 < k_load <= k_unload, got {k_load:g} and {k_unload:g} N/m")
    if min(mass, dt, speed, diameter) <= 0:
        raise ValueError("mass, dt, speed and diameter must be positive")
    if contact_law not in CONTACT_LAWS or integrator not in INTEGRATORS:
        raise ValueError(f"unknown contact law {contact_law!r} or integrator {integrator!r}")
    if not 0.0 <= phase < 1.0:
        raise ValueError(f"phase must be in [0, 1), got {phase}")
    prm, state = _pair_scene(k_load, k_unload, mass, dt, contact_law, integrator, wall, diameter,
                             speed, gap=phase * speed * dt)  # fmt: skip
    ws = make_workspace(len(state.pos), prm, len(state.pair_i))
    e, t_c, overlap, steps = _collide(state, prm, ws, rec.record(rec.INFO), speed, wall)
    kinds.mark_compiled(kinds.collision_kind(contact_law))
    mu = mass if wall else 0.5 * mass
    forms = CONTACT_LAWS[contact_law].forms
    return {
        "restitution": float(e),
        "contact_time": float(t_c - phase * dt),
        "max_overlap": float(overlap),
        "steps": int(steps),
        "analytic_restitution": math.sqrt(k_load / k_unload),
        "analytic_contact_time": forms.contact_time(mu, k_load, k_unload),
        "analytic_max_overlap": forms.max_overlap(speed, mu, k_load, k_unload),
    }


def calibrate(
    restitution: float,
    k_load: float,
    mass: float,
    dt: float,
    integrator: str = "verlet",
    contact_law: str = "walton_braun",
    wall: bool = False,
    speed: float = 1.0,
) -> dict:
    """The K2 for which the simulated collision has the wanted restitution (bisection on K1/K2);
    for the linear dashpot, the restitution to configure (`restitution_setting`, whose
    damping gives the wanted restitution with this integrator and step)."""
    if not 0 < restitution <= 1:
        raise ValueError(f"restitution must be in (0, 1], got {restitution}")

    def measured(ratio: float) -> float:
        return collide(k_load, k_load / ratio, mass, dt, speed, integrator, contact_law, wall)[
            "restitution"
        ]

    lo, hi = 1e-6, 1.0
    if measured(hi) < restitution:
        raise ValueError(
            f"restitution {restitution} is out of reach: K1/K2 = 1 gives "
            f"{measured(hi):.4f} with this integrator and step"
        )
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if measured(mid) < restitution:
            lo = mid
        else:
            hi = mid
    ratio = 0.5 * (lo + hi)
    if not CONTACT_LAWS[contact_law].forms.unloading_spring:
        return {"restitution_setting": math.sqrt(ratio), "restitution": measured(ratio)}
    return {
        "k_unload": k_load / ratio,
        "k_ratio": ratio,
        "restitution": measured(ratio),
        "analytic_k_ratio": restitution**2,
    }


@kernel
def _oblique(st, prm, ws, info):
    """Step until the disk's contact with floor disk 0 ends; returns the steps taken, -1 if
    it never ends or a step fails."""
    touched = False
    for step in range(_MAX_STEPS):
        if prm.integrator == INT_VERLET:
            status = verlet_step(st, prm, ws, info[0], math.inf)
        else:
            status = snoflo1988_step(st, prm, ws, info[0], math.inf)
        if status != OK:
            return -1
        if st.pair_hist[0].f > 0.0:
            touched = True
        elif touched and st.pos[0, 1] > prm.d:
            return step + 1
    return -1


def oblique_impact(
    speed: float,
    angle: float,
    friction: float,
    restitution: float = 0.7,
    k_load: float = 45000.0,
    mass: float = 5e-7,
    dt: float = 1e-7,
    diameter: float = 0.001,
    k_tangential: float | None = None,
    integrator: str = "verlet",
) -> dict:
    """A frictional disk, not spinning, striking a fixed floor disk at `angle` [rad] from the
    normal with `speed` [m/s]: its normal restitution e = -v_n'/v_n and its tangential
    restitution beta = -u'/u of the contact point's slip u = v_x + omega r."""
    if not 0.0 <= angle < 0.5 * math.pi or speed <= 0.0 or friction <= 0.0:
        raise ValueError("need 0 <= angle < pi/2, speed > 0 and friction > 0")
    k_unload = k_load / restitution**2
    k_t = k_load * TANGENTIAL_RATIO if k_tangential is None else k_tangential
    prm, state = _pair_scene(k_load, k_unload, mass, dt, "walton_braun", integrator, True,
                             diameter, speed, friction, k_t)  # fmt: skip
    v_n, v_t = speed * math.cos(angle), speed * math.sin(angle)
    state.vel[0] = (v_t, -v_n)
    n = len(state.pos)
    state = state._replace(
        omega=np.zeros(n), alpha=np.zeros(n), pair_tan=np.zeros(len(state.pair_i))
    )
    ws = make_workspace(n, prm, len(state.pair_i))
    steps = _oblique(state, prm, ws, rec.record(rec.INFO))
    r = 0.5 * diameter
    slip_after = state.vel[0, 0] + state.omega[0] * r
    return {
        "normal_restitution": float(state.vel[0, 1] / v_n),
        "tangential_restitution": float(-slip_after / v_t) if v_t > 0 else math.nan,
        "psi": v_t / v_n,
        "steps": int(steps),
        "spin": float(state.omega[0]),
    }
