"""What size dispersity and friction add to a step, switched by what the scene carries.

A scene of equal smooth disks carries no radii, no spins and no tangential springs: those
fields of the state are arrays of length 0. Each helper here tests the length of the field
it is given and either returns what the thesis's disks need or does the extra work, with no
byte of state for what a scene does not use. Friction is a kind of its own: a frictionless
scene's Grains hold its friction fields sliced to a length the compiler knows (`grains_of`),
so its kernels compile none of it. Sizes are tested at run time, and the long loops run in a
copy of their own for disks of one size (`equal_sizes`).

Friction (Cundall & Strack, Geotechnique 29, 47 (1979)): a tangential spring k_t per contact
whose stretch xi is kept in the contact history (`pair_tan`), grown by the relative tangential
displacement of the contact points, capped at the Coulomb limit |k_t xi| <= mu_p F_n (the
slider), and reset when the pair separates. In 2-D the tangent is a direction, so xi is a
scalar along the current tangent t = (-n_y, n_x) and stays projected as the contact turns.
"""

import math
from typing import Any, NamedTuple

from .jit import inlined, switch, unit

#: the moment of inertia of a uniform disk, I = m r^2 / 2
INERTIA_FACTOR = 0.5


@inlined
def has(values):
    """Whether a scene carries this optional per-disk or per-pair field (length > 0)."""
    return values.shape[0] != 0


class Grains(NamedTuple):
    """What a force evaluation needs of sizes and friction; length-0 arrays where the scene
    has none."""

    radius: Any  #: (N,) radii of the free disks [m], or (0,) (all d / 2)
    tan: Any  #: (P,) tangential stretch of each listed pair [m], or (0,) (smooth)
    omega: Any  #: (N,) angular velocities [rad/s], or (0,)
    alpha: Any  #: (N,) angular accelerations at the last evaluation [rad/s^2], or (0,)
    trq: Any  #: (N,) torques of this evaluation [N m], or (0,)
    spill_trq: Any  #: (P,) torques spilled onto higher parts [N m], or (0,)
    vel: Any  #: (N, 2) velocities [m/s]
    acc: Any  #: (N, 2) accelerations at the last evaluation [m/s^2]
    h: float  #: the move since the last evaluation [s]
    half: float  #: from the velocities to the move's mean velocities [s]
    zeta: Any  #: the linear dashpot's damping ratio [-], None for the other laws


@inlined
def _rough_grains(mu_p, st, ws, h, half):
    """The Grains of a frictional scene (friction coefficient mu_p)."""
    return Grains(st.radius, st.pair_tan, st.omega, st.alpha, ws.trq, ws.spill_trq, st.vel,
                  st.acc, h, half, ws.zeta)  # fmt: skip


@inlined
def _smooth_grains(st, ws, h, half):
    """The Grains of a frictionless scene, its friction fields sliced to a length the
    compiler knows (0), so that no friction compiles into its kernels."""
    return Grains(st.radius, st.pair_tan[:0], st.omega[:0], st.alpha[:0], ws.trq[:0],
                  ws.spill_trq[:0], st.vel, st.acc, h, half, ws.zeta)  # fmt: skip


#: the Grains by the scene's friction (solver.params.Workspace.mu_p: None where smooth)
_grains_by_friction = switch(_rough_grains, _smooth_grains)


@inlined
def grains_of(st, ws, h, half):
    """The Grains of state `st` and workspace `ws` for an evaluation after a move of h."""
    return _grains_by_friction(ws.mu_p, st, ws, h, half)


@inlined
def equal_smooth(radius, omega):
    """Whether a scene's disks are all of diameter d and frictionless (no radii, no spins)."""
    return not (has(radius) or has(omega))


@inlined
def equal_sizes(grains):
    """Grains `grains` with the radii sliced to length 0: the same types, but a length the
    compiler knows. A loop called once with `equal_sizes(grains)` under a test that the
    scene has no radii and once with `grains` compiles twice, the first copy with none of
    the sizes' tests, which LLVM does not take out of a long loop by itself (see
    docs/development.md); friction is a kind of its own (`grains_of`)."""
    return Grains(grains.radius[:0], grains.tan, grains.omega, grains.alpha, grains.trq,
                  grains.spill_trq, grains.vel, grains.acc, grains.h, grains.half,
                  grains.zeta)  # fmt: skip


@inlined
def mass_weighted(radius, i, d, value):
    """value (m_i / m): as it is for equal disks, times (2 r_i / d)^2 with sizes."""
    if not has(radius):
        return value
    a = 2.0 * radius[i] / d
    return value * (a * a)


# --- sizes ----------------------------------------------------------------------------------
@inlined
def pair_law(radius, i, j, n_free, d, k1, k2, kt):
    """(contact distance [m], K1, K2, k_t [N/m]) of pair (i, j): r_i + r_j, and the
    stiffnesses of `pair_stiffnesses`."""
    reach = contact_distance(radius, i, j, n_free, d)
    k1, k2, kt = pair_stiffnesses(radius, i, j, n_free, d, reach, k1, k2, kt)
    return reach, k1, k2, kt


@inlined
def pair_stiffnesses(radius, i, j, n_free, d, reach, k1, k2, kt):
    """(K1, K2, k_t) [N/m] of pair (i, j) at contact distance `reach` [m]: the stiffnesses
    scaled by the pair's reduced radius against that of two disks of diameter d (for sized
    disks a division, which a caller testing for touch first pays only where pairs touch)."""
    if not has(radius):
        return k1, k2, kt
    rj = radius[j] if j < n_free else 0.5 * d
    scale = 4.0 * radius[i] * rj / (reach * d)
    return k1 * scale, k2 * scale, kt * scale


@inlined
def contact_distance(radius, i, j, n_free, d):
    """Centre distance at first touch of disks i and j (free or wall) [m]."""
    if not has(radius):
        return d
    rj = radius[j] if j < n_free else 0.5 * d
    return radius[i] + rj


@inlined
def mass_of(radius, i, mass, d):
    """Mass of free disk i [kg]: m, or m (2 r_i / d)^2 (the same material)."""
    if not has(radius):
        return mass
    a = 2.0 * radius[i] / d
    return mass * a * a


@inlined
def radius_of(radius, i, d):
    """Radius of free disk i [m]."""
    if not has(radius):
        return 0.5 * d
    return radius[i]


@inlined
def reduced_mass(radius, i, j, n_free, prm):
    """Reduced mass of free disk i and body j [kg]: m_i m_j / (m_i + m_j) for a free disk,
    m_i against the fixed floor, m_i m_top / (m_i + m_top) against the top block."""
    mi = mass_of(radius, i, prm.mass, prm.d)
    if j < n_free:
        mj = mass_of(radius, j, prm.mass, prm.d)
        return mi * mj / (mi + mj)
    if j < n_free + prm.n_wall:
        return mi
    return mi * prm.m_top / (mi + prm.m_top)


# --- velocities -----------------------------------------------------------------------------
@inlined
def centre_velocity(grains, k, n_free, prm, top):
    """Mean velocity over the move of body k's centre [m/s]: a free disk's v + a half, a
    floor disk's 0, a top-block disk's (u, v_top + a_top half)."""
    if k < n_free:
        return (grains.vel[k, 0] + grains.acc[k, 0] * grains.half,
                grains.vel[k, 1] + grains.acc[k, 1] * grains.half)  # fmt: skip
    if k < n_free + prm.n_wall:
        return 0.0, 0.0
    return prm.u, top.vy + top.ay * grains.half


@inlined
def approach_speed(grains, i, j, n_free, prm, top, nx, ny):
    """Rate at which free disk i and body j close along the unit vector (nx, ny) from i to j,
    (v_i - v_j) . n, from the mean velocities over the move [m/s]."""
    vxi, vyi = centre_velocity(grains, i, n_free, prm, top)
    vxj, vyj = centre_velocity(grains, j, n_free, prm, top)
    return (vxi - vxj) * nx + (vyi - vyj) * ny


# --- friction -------------------------------------------------------------------------------
@unit
def tangential_force(grains, p, i, j, n_free, prm, top, kt, nx, ny, fxn, fyn, fn):
    """The contact force of listed pair p on disk j (minus it on i): the normal part (fxn,
    fyn) [N] of magnitude fn along (nx, ny) plus, with friction (`grains`: the run's Grains;
    stiffness kt [N/m]), F_t along t = (-n_y, n_x). A pair that has just separated (fn = 0)
    has a limit of zero: its spring is emptied through the slider.

    Returns (fx, fy [N], F_t [N], energy lost in the slider [J]) and advances the spring's
    stretch by the relative tangential displacement of the contact points over the move of
    grains.h [s] since the last evaluation, from the mean velocities over it: v + a half
    (grains.half), with half = h / 2 when the velocities are those before the move (Verlet),
    -h / 2 when they were already kicked by a h (the 1988 scheme).
    """
    tan, omega, alpha, radius = grains.tan, grains.omega, grains.alpha, grains.radius
    half = grains.half
    if not has(omega):
        return fxn, fyn, 0.0, 0.0
    ri = radius_of(radius, i, prm.d)
    vxi, vyi = centre_velocity(grains, i, n_free, prm, top)
    wi = omega[i] + alpha[i] * half
    vxj, vyj = centre_velocity(grains, j, n_free, prm, top)
    if j < n_free:
        rj = radius_of(radius, j, prm.d)
        wj = omega[j] + alpha[j] * half
    else:
        rj = 0.5 * prm.d
        wj = 0.0
    # the contact point of i moves with v_i + w_i r_i t, that of j with v_j - w_j r_j t
    v_t = (vyj - vyi) * nx - (vxj - vxi) * ny - (wi * ri + wj * rj)
    before = tan[p]
    stretch = before + v_t * grains.h
    ft = -kt * stretch
    limit = prm.mu_p * abs(fn)  # the dashpot's pulling contacts too, as in LAMMPS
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


@inlined
def add_torque(trq, k, value):
    """trq[k] += value [N m] (free disks only; nothing for smooth disks)."""
    if has(trq):
        trq[k] += value


@inlined
def clear_torques(trq, lo, hi):
    """Zero the torques of disks lo..hi-1."""
    if has(trq):
        for k in range(lo, hi):
            trq[k] = 0.0


@inlined
def spin_kick(omega, alpha, trq, radius, lo, hi, prm, h, verlet):
    """Angular velocities and accelerations of disks lo..hi-1 from the torques `trq` [N m]:
    Verlet's half-kick (w += (alpha + alpha_new) h / 2), or with verlet False only the new
    alpha (the 1988 scheme kicks in its move)."""
    if not has(omega):
        return
    for k in range(lo, hi):
        r = radius_of(radius, k, prm.d)
        a_new = trq[k] / (INERTIA_FACTOR * mass_of(radius, k, prm.mass, prm.d) * r * r)
        if verlet:
            omega[k] += 0.5 * (alpha[k] + a_new) * h
        alpha[k] = a_new


@inlined
def spin_kick_1988(omega, alpha, lo, hi, h):
    """The 1988 update of the spins: w += alpha h (the angle itself is not needed)."""
    if has(omega):
        for k in range(lo, hi):
            omega[k] += alpha[k] * h


@inlined
def spin_free(alpha, lo, hi):
    """In free flight no torque acts: alpha = 0 and the spins stay as they are."""
    if has(alpha):
        for k in range(lo, hi):
            alpha[k] = 0.0


@inlined
def carry_tangential(new_tan, m, old_tan, old):
    """A rebuilt list's entry m takes the stretch of the old list's entry `old` (0 when
    old < 0: a new pair); in place when new_tan is old_tan (nothing for smooth disks)."""
    if has(new_tan):
        new_tan[m] = old_tan[old] if old >= 0 else 0.0


@inlined
def tangential_energy(tan, omega, pair_i, pair_j, radius, n_free, n_pairs, prm):
    """Energy stored in the tangential springs, sum of k_t xi^2 / 2 [J] (0 when smooth)."""
    total = 0.0
    if not has(omega):
        return total
    for p in range(n_pairs):
        _, _, _, kt = pair_law(radius, pair_i[p], pair_j[p], n_free, prm.d, prm.k1, prm.k2,
                               prm.k_t)  # fmt: skip
        total += 0.5 * kt * tan[p] * tan[p]
    return total


@inlined
def spill_torque(spill_trq, e, value):
    """Note the torque [N m] an entry spills onto a disk of a higher part."""
    if has(spill_trq):
        spill_trq[e] = value


@inlined
def gather_torque(trq, k, spill_trq, e):
    """Add a lower part's spilled torque e to disk k."""
    if has(trq):
        trq[k] += spill_trq[e]
