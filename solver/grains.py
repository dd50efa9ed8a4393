"""What size dispersity and friction add to a step, chosen when a kernel is compiled.

A scene of equal smooth disks carries no radii, no spins and no tangential springs: those
fields of the state are None. Each helper here has two implementations, picked by Numba from
the type of the field it is given (`numba.extending.overload`): for None it returns what the
thesis's disks need and compiles to nothing more; for an array it does the extra work. So a
frictionless, monodisperse run compiles to the same loop as before, with no branch and no
byte of state for what it does not use. (The overloads are left to LLVM to inline: inlined
at Numba's IR level, `overload(..., inline="always")`, an overload's writes into an array it
was given were lost.)

Friction (Cundall & Strack, Geotechnique 29, 47 (1979)): a tangential spring k_t per contact
whose stretch xi is kept in the contact history (`pair_tan`), grown by the relative tangential
displacement of the contact points, capped at the Coulomb limit |k_t xi| <= mu_p F_n (the
slider), and reset when the pair separates. In 2-D the tangent is a direction, so xi is a
scalar along the current tangent t = (-n_y, n_x) and stays projected as the contact turns.
"""

import math
from typing import Any, NamedTuple

from numba.core import types
from numba.extending import overload

from .jit import inlined

#: the moment of inertia of a uniform disk, I = m r^2 / 2
INERTIA_FACTOR = 0.5


def _none(value) -> bool:
    return isinstance(value, types.NoneType)


class Grains(NamedTuple):
    """What a force evaluation needs of sizes and friction; None where the scene has none."""

    radius: Any  #: (N,) radii of the free disks [m], or None (all d / 2)
    tan: Any  #: (P,) tangential stretch of each listed pair [m], or None (smooth)
    omega: Any  #: (N,) angular velocities [rad/s], or None
    alpha: Any  #: (N,) angular accelerations at the last evaluation [rad/s^2], or None
    trq: Any  #: (N,) torques of this evaluation [N m], or None
    spill_trq: Any  #: (P,) torques spilled onto higher parts [N m], or None
    vel: Any  #: (N, 2) velocities [m/s]
    acc: Any  #: (N, 2) accelerations at the last evaluation [m/s^2]
    h: float  #: the move since the last evaluation [s]
    half: float  #: from the velocities to the move's mean velocities [s]


@inlined
def grains_of(st, ws, h, half):
    """The Grains of state `st` and workspace `ws` for an evaluation after a move of h."""
    return Grains(st.radius, st.pair_tan, st.omega, st.alpha, ws.trq, ws.spill_trq, st.vel,
                  st.acc, h, half)  # fmt: skip


def mass_weighted(radius, i, d, value):
    """value (m_i / m): as it is for equal disks, times (2 r_i / d)^2 with sizes."""
    raise NotImplementedError("compiled only")


@overload(mass_weighted)
def _mass_weighted(radius, i, d, value):
    if _none(radius):
        return lambda radius, i, d, value: value

    def sized(radius, i, d, value):
        a = 2.0 * radius[i] / d
        return value * (a * a)

    return sized


# --- sizes ----------------------------------------------------------------------------------
def pair_law(radius, i, j, n_free, d, k1, k2, kt):
    """(contact distance [m], K1, K2, k_t [N/m]) of pair (i, j): r_i + r_j, and the
    stiffnesses scaled by the pair's reduced radius against that of two disks of diameter d."""
    raise NotImplementedError("compiled only")


@overload(pair_law)
def _pair_law(radius, i, j, n_free, d, k1, k2, kt):
    if _none(radius):
        return lambda radius, i, j, n_free, d, k1, k2, kt: (d, k1, k2, kt)

    def sized(radius, i, j, n_free, d, k1, k2, kt):
        ri = radius[i]
        rj = radius[j] if j < n_free else 0.5 * d
        scale = 4.0 * ri * rj / ((ri + rj) * d)
        return ri + rj, k1 * scale, k2 * scale, kt * scale

    return sized


def contact_distance(radius, i, j, n_free, d):
    """Centre distance at first touch of disks i and j (free or wall) [m]."""
    raise NotImplementedError("compiled only")


@overload(contact_distance)
def _contact_distance(radius, i, j, n_free, d):
    if _none(radius):
        return lambda radius, i, j, n_free, d: d

    def sized(radius, i, j, n_free, d):
        rj = radius[j] if j < n_free else 0.5 * d
        return radius[i] + rj

    return sized


def mass_of(radius, i, mass, d):
    """Mass of free disk i [kg]: m, or m (2 r_i / d)^2 (the same material)."""
    raise NotImplementedError("compiled only")


@overload(mass_of)
def _mass_of(radius, i, mass, d):
    if _none(radius):
        return lambda radius, i, mass, d: mass

    def sized(radius, i, mass, d):
        a = 2.0 * radius[i] / d
        return mass * a * a

    return sized


def radius_of(radius, i, d):
    """Radius of free disk i [m]."""
    raise NotImplementedError("compiled only")


@overload(radius_of)
def _radius_of(radius, i, d):
    if _none(radius):
        return lambda radius, i, d: 0.5 * d
    return lambda radius, i, d: radius[i]


# --- friction -------------------------------------------------------------------------------
def tangential_force(tan, omega, alpha, radius, p, i, j, n_free, vel, acc, prm, top, kt,
                     nx, ny, fxn, fyn, fn, h, half):  # fmt: skip
    """The contact force of listed pair p on disk j (minus it on i): the normal part (fxn,
    fyn) [N] of magnitude fn plus, with friction, F_t along t = (-n_y, n_x). A pair that has
    just separated (fn = 0) has a limit of zero: its spring is emptied through the slider.

    Returns (fx, fy [N], F_t [N], energy lost in the slider [J]) and advances the spring's
    stretch by the relative tangential displacement of the contact points over the move of
    h [s] since the last evaluation, from the mean velocities over it: v + a `half`, with
    half = h / 2 when the velocities are those before the move (Verlet), -h / 2 when they
    were already kicked by a h (the 1988 scheme).
    """
    raise NotImplementedError("compiled only")


@overload(tangential_force)
def _tangential_force(tan, omega, alpha, radius, p, i, j, n_free, vel, acc, prm, top, kt,
                      nx, ny, fxn, fyn, fn, h, half):  # fmt: skip
    if _none(tan):
        return lambda tan, omega, alpha, radius, p, i, j, n_free, vel, acc, prm, top, kt, nx, \
            ny, fxn, fyn, fn, h, half: (fxn, fyn, 0.0, 0.0)  # fmt: skip

    def rough(tan, omega, alpha, radius, p, i, j, n_free, vel, acc, prm, top, kt,
              nx, ny, fxn, fyn, fn, h, half):  # fmt: skip
        ri = radius_of(radius, i, prm.d)
        vxi = vel[i, 0] + acc[i, 0] * half
        vyi = vel[i, 1] + acc[i, 1] * half
        wi = omega[i] + alpha[i] * half
        if j < n_free:
            rj = radius_of(radius, j, prm.d)
            vxj = vel[j, 0] + acc[j, 0] * half
            vyj = vel[j, 1] + acc[j, 1] * half
            wj = omega[j] + alpha[j] * half
        else:
            rj = 0.5 * prm.d
            wj = 0.0
            if j < n_free + prm.n_wall:
                vxj = 0.0
                vyj = 0.0
            else:
                vxj = prm.u
                vyj = top.vy + top.ay * half
        # the contact point of i moves with v_i + w_i r_i t, that of j with v_j - w_j r_j t
        v_t = (vyj - vyi) * nx - (vxj - vxi) * ny - (wi * ri + wj * rj)
        before = tan[p]
        stretch = before + v_t * h
        ft = -kt * stretch
        limit = prm.mu_p * fn
        lost = 0.0
        if abs(ft) > limit:  # the slider: the spring held at the Coulomb limit
            ft = math.copysign(limit, ft)
            capped = -ft / kt
            # the move's work on the contact (trapezoidal in the forces applied, as the
            # integrators apply them) less what the spring now holds more than before
            lost = 0.5 * kt * (before + capped) * (stretch - capped)
            stretch = capped
        tan[p] = stretch
        return fxn - ft * ny, fyn + ft * nx, ft, lost

    return rough


def add_torque(trq, k, value):
    """trq[k] += value [N m] (free disks only)."""
    raise NotImplementedError("compiled only")


@overload(add_torque)
def _add_torque(trq, k, value):
    if _none(trq):
        return lambda trq, k, value: None

    def rough(trq, k, value):
        trq[k] += value

    return rough


def clear_torques(trq, lo, hi):
    """Zero the torques of disks lo..hi-1."""
    raise NotImplementedError("compiled only")


@overload(clear_torques)
def _clear_torques(trq, lo, hi):
    if _none(trq):
        return lambda trq, lo, hi: None

    def rough(trq, lo, hi):
        for k in range(lo, hi):
            trq[k] = 0.0

    return rough


def spin_kick(omega, alpha, trq, radius, lo, hi, prm, h, verlet):
    """Angular velocities and accelerations of disks lo..hi-1 from the torques `trq` [N m]:
    Verlet's half-kick (w += (alpha + alpha_new) h / 2), or with verlet False only the new
    alpha (the 1988 scheme kicks in its move)."""
    raise NotImplementedError("compiled only")


@overload(spin_kick)
def _spin_kick(omega, alpha, trq, radius, lo, hi, prm, h, verlet):
    if _none(omega):
        return lambda omega, alpha, trq, radius, lo, hi, prm, h, verlet: None

    def rough(omega, alpha, trq, radius, lo, hi, prm, h, verlet):
        for k in range(lo, hi):
            r = radius_of(radius, k, prm.d)
            a_new = trq[k] / (INERTIA_FACTOR * mass_of(radius, k, prm.mass, prm.d) * r * r)
            if verlet:
                omega[k] += 0.5 * (alpha[k] + a_new) * h
            alpha[k] = a_new

    return rough


def spin_drift(omega, alpha, lo, hi, h):
    """The 1988 update of the spins: w += alpha h (the angle itself is not needed)."""
    raise NotImplementedError("compiled only")


@overload(spin_drift)
def _spin_drift(omega, alpha, lo, hi, h):
    if _none(omega):
        return lambda omega, alpha, lo, hi, h: None

    def rough(omega, alpha, lo, hi, h):
        for k in range(lo, hi):
            omega[k] += alpha[k] * h

    return rough


def spin_free(alpha, lo, hi):
    """In free flight no torque acts: alpha = 0 and the spins stay as they are."""
    raise NotImplementedError("compiled only")


@overload(spin_free)
def _spin_free(alpha, lo, hi):
    if _none(alpha):
        return lambda alpha, lo, hi: None

    def rough(alpha, lo, hi):
        for k in range(lo, hi):
            alpha[k] = 0.0

    return rough


def carry_tangential(new_tan, m, old_tan, old):
    """A rebuilt list's entry m takes the stretch of the old list's entry `old` (0 when
    old < 0: a new pair); in place when new_tan is old_tan."""
    raise NotImplementedError("compiled only")


@overload(carry_tangential)
def _carry_tangential(new_tan, m, old_tan, old):
    if _none(new_tan):
        return lambda new_tan, m, old_tan, old: None

    def rough(new_tan, m, old_tan, old):
        new_tan[m] = old_tan[old] if old >= 0 else 0.0

    return rough


def tangential_energy(tan, pair_i, pair_j, radius, n_free, n_pairs, prm):
    """Energy stored in the tangential springs, sum of k_t xi^2 / 2 [J]."""
    raise NotImplementedError("compiled only")


@overload(tangential_energy)
def _tangential_energy(tan, pair_i, pair_j, radius, n_free, n_pairs, prm):
    if _none(tan):
        return lambda tan, pair_i, pair_j, radius, n_free, n_pairs, prm: 0.0

    def rough(tan, pair_i, pair_j, radius, n_free, n_pairs, prm):
        total = 0.0
        for p in range(n_pairs):
            _, _, _, kt = pair_law(radius, pair_i[p], pair_j[p], n_free, prm.d, prm.k1, prm.k2,
                                   prm.k_t)  # fmt: skip
            total += 0.5 * kt * tan[p] * tan[p]
        return total

    return rough


def spill_torque(spill_trq, e, value):
    """Note the torque [N m] an entry spills onto a disk of a higher part."""
    raise NotImplementedError("compiled only")


@overload(spill_torque)
def _spill_torque(spill_trq, e, value):
    if _none(spill_trq):
        return lambda spill_trq, e, value: None

    def rough(spill_trq, e, value):
        spill_trq[e] = value

    return rough


def gather_torque(trq, k, spill_trq, e):
    """Add a lower part's spilled torque e to disk k."""
    raise NotImplementedError("compiled only")


@overload(gather_torque)
def _gather_torque(trq, k, spill_trq, e):
    if _none(trq):
        return lambda trq, k, spill_trq, e: None

    def rough(trq, k, spill_trq, e):
        trq[k] += spill_trq[e]

    return rough
