"""The inertial-number rheology of the central layer (GDR MiDi, Eur. Phys. J. E 14, 341
(2004); da Cruz et al., Phys. Rev. E 72, 021309 (2005)).

At every profile sample a run with `run.rheology` adds, per y bin, the disks' mass moments
and spins (by centre) and every contact's force-branch products f ⊗ l (by contact
point), with whether it slides, into `state.rheo` (records.RHEO). At an interval's end the
bins of the central layer — the gap less `run.wall_exclusion_d` next to the floor and to the
interval's mean top height — give its stress, contact part plus kinetic part (the velocity
fluctuations about each bin's mean flow), in 2-D units: force per unit length [N/m]:

    sigma = (1 / A T) sum_samples dt [ sum_contacts f l + sum_disks m v' v' ]

with A = L H the layer's area and T the sampled time; f is the force on the contact's
second disk, l the branch from the first to it, so that a compressed layer has sigma_yy > 0.
From it: P = sigma_yy, mu = -sigma_xy / sigma_yy, the shear rate (the mass-weighted slope of
the mean vx across the layer), I = shear rate * mean diameter * sqrt(rho / P) with rho the
material's areal density m / (pi d^2 / 4), the solid fraction, the coordination number
(contacts per disk), the share of contacts at the Coulomb limit and the granular
temperature (the mass-weighted velocity fluctuations about each bin's mean flow).

A run without `run.rheology` has a `rheo` array of length 0 and samples nothing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .geometry import min_image, partner_position
from .grains import contact_distance, has, mass_of, pair_stiffnesses, radius_of
from .jit import inlined, internal
from .outputs import RHEOLOGY_MEASUREMENTS

#: a contact counts as sliding when |F_t| is this close to mu_p F_n
SLIDING_TOLERANCE = 1e-9


def areal_density(mass: float, d: float) -> float:
    """The material's density in 2-D [kg/m^2]: the mass of a disk of diameter d [m] over its
    area, the rho of I = shear rate d sqrt(rho / P)."""
    return mass / (math.pi * d * d / 4.0)


@inlined
def spin_of(omega, i):
    """Angular velocity of free disk i [rad/s] (0 for smooth disks)."""
    return omega[i] if has(omega) else 0.0


@inlined
def tangential_now(tan, omega, p, kt):
    """The tangential force of listed pair p at the last evaluation, -k_t xi [N] (0 for
    smooth disks)."""
    return -kt * tan[p] if has(omega) else 0.0


@inlined
def _bin(y, bin_h, n_bins):
    """The profile bin of height y [m], -1 outside the bins."""
    b = int(y / bin_h)
    return b if 0 <= b < n_bins else -1


@internal
def _sample_disks(rheo, st, prm, weight):
    """Each disk's mass moments and spin into the bin of its centre."""
    pos, vel = st.pos, st.vel
    for i in range(pos.shape[0]):
        b = _bin(pos[i, 1], prm.bin_h, rheo.shape[0])
        if b < 0:
            continue
        m = mass_of(st.radius, i, prm.mass, prm.d) * weight
        vx = vel[i, 0]
        vy = vel[i, 1]
        q = rheo[b]
        q.disks += weight
        q.mass += m
        q.mvx += m * vx
        q.mvy += m * vy
        q.mvxx += m * vx * vx
        q.mvyy += m * vy * vy
        q.mvxy += m * vx * vy
        q.spin += spin_of(st.omega, i) * weight


@internal
def _sample_contacts(rheo, st, prm, contacts, weight):
    """Each contact's f l (and whether it slides) into the bin of its contact point; each
    free disk's force-bearing contacts counted into `contacts` (N,), then into the bin of its
    centre: a rattler (fewer than two), or its contacts."""
    n_bins = rheo.shape[0]
    pos = st.pos
    n_free = pos.shape[0]
    top = st.top[0]
    for i in range(n_free):
        contacts[i] = 0
    for p in range(st.counters[0].n_pairs):
        fn = st.pair_hist[p].f
        if fn == 0.0:  # force-free (the dashpot's pulling contacts bear force too)
            continue
        i = st.pair_i[p]
        j = st.pair_j[p]
        xj, yj = partner_position(j, pos, n_free, prm.n_wall, prm.d, prm.period, prm.x_floor,
                                  top.x, top.y)  # fmt: skip
        dx = min_image(xj - pos[i, 0], prm.period)
        dy = yj - pos[i, 1]
        s = math.sqrt(dx * dx + dy * dy)
        reach = contact_distance(st.radius, i, j, n_free, prm.d)
        if s >= reach:
            continue
        nx = dx / s
        ny = dy / s
        _, _, kt = pair_stiffnesses(st.radius, i, j, n_free, prm.d, reach, prm.k1, prm.k2,
                                    prm.k_t)  # fmt: skip
        ft = tangential_now(st.pair_tan, st.omega, p, kt)
        fx = fn * nx - ft * ny  # on j
        fy = fn * ny + ft * nx
        b = _bin(pos[i, 1] + radius_of(st.radius, i, prm.d) * ny, prm.bin_h, n_bins)
        if b >= 0:
            q = rheo[b]
            q.cxx += fx * dx * weight
            q.cyy += fy * dy * weight
            q.cxy += fx * dy * weight
            q.cyx += fy * dx * weight
            q.contacts += weight
            if prm.mu_p > 0.0 and abs(ft) >= prm.mu_p * abs(fn) * (1.0 - SLIDING_TOLERANCE):
                q.sliding += weight
        contacts[i] += 1
        if j < n_free:
            contacts[j] += 1
    _add_contact_counts(rheo, pos, contacts, prm.bin_h, weight)


@inlined
def _add_contact_counts(rheo, pos, contacts, bin_h, weight):
    """Each free disk into the bin of its centre: a rattler (fewer than two force-bearing
    contacts), or its contacts."""
    for i in range(pos.shape[0]):
        b = _bin(pos[i, 1], bin_h, rheo.shape[0])
        if b < 0:
            continue
        if contacts[i] < 2:
            rheo[b].rattlers += weight
        else:
            rheo[b].held_bonds += contacts[i] * weight


@internal
def sample_rheology(rheo, st, prm, contacts, weight):
    """Add the state's disks and contacts, weighted by `weight` [s], to the bins of `rheo`,
    counting each disk's contacts in the scratch `contacts` (a real call: it runs once a
    profile sample, not once a step)."""
    _sample_disks(rheo, st, prm, weight)
    _sample_contacts(rheo, st, prm, contacts, weight)


def _ratio(num: float, den: float) -> float:
    return num / den if den != 0.0 and math.isfinite(den) else math.nan


class Layer(NamedTuple):
    """Where an interval's central layer is, and what it is made of."""

    sample_time: float  #: time sampled [s]
    y_top: float  #: the mean height of the top row [m]
    exclusion: float  #: left out next to each wall [m]
    mean_diameter: float  #: of the free disks [m]


def _weighted_slope(weight: np.ndarray, y: np.ndarray, u: np.ndarray) -> float:
    """The weighted least-squares slope du/dy [1/s], NaN if the heights do not spread."""
    y_mean = np.sum(weight * y) / weight.sum()
    spread = np.sum(weight * (y - y_mean) ** 2)
    if spread <= 0:
        return math.nan
    return float(np.sum(weight * (y - y_mean) * (u - np.sum(weight * u) / weight.sum())) / spread)


def central_layer(rheo: np.ndarray, area: np.ndarray, prm, layer: Layer) -> tuple[dict, dict]:
    """(measurements, profiles) of one interval from its (B,) records.RHEO sums and the
    disks' areas within each bin x dt [m^2 s] (records.PROFILE's `area`) [SI]."""
    sample_time, y_top = layer.sample_time, layer.y_top
    exclusion, mean_diameter = layer.exclusion, layer.mean_diameter
    n_bins = len(rheo)
    h = prm.bin_h
    period = prm.period
    lo = np.arange(n_bins) * h
    central = (lo >= exclusion) & (lo + h <= y_top - exclusion)
    y = lo + 0.5 * h
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_vx = rheo["mvx"] / rheo["mass"]
        mean_vy = rheo["mvy"] / rheo["mass"]
        kxx = rheo["mvxx"] - rheo["mvx"] * mean_vx
        kyy = rheo["mvyy"] - rheo["mvy"] * mean_vy
        kxy = rheo["mvxy"] - rheo["mvx"] * mean_vy
        per_bin = 1.0 / (period * h * sample_time) if sample_time > 0 else math.nan
        profiles = {
            "sigma_xx": (rheo["cxx"] + np.nan_to_num(kxx)) * per_bin,
            "sigma_yy": (rheo["cyy"] + np.nan_to_num(kyy)) * per_bin,
            "sigma_xy": (rheo["cxy"] + np.nan_to_num(kxy)) * per_bin,
            "shear_rate": np.gradient(mean_vx, h) if n_bins > 1 else np.full(n_bins, np.nan),
            "spin": rheo["spin"] / rheo["disks"],
        }
    nan = dict.fromkeys(RHEOLOGY_MEASUREMENTS, math.nan)
    held = central & (rheo["mass"] > 0)
    if not held.any() or sample_time <= 0:
        return nan, profiles
    area_time = period * h * central.sum() * sample_time
    c = rheo[central]
    sigma_yy = (c["cyy"].sum() + np.nan_to_num(kyy[central]).sum()) / area_time
    sigma_xy = (c["cxy"].sum() + np.nan_to_num(kxy[central]).sum()) / area_time
    shear_rate = _weighted_slope(rheo["mass"][held], y[held], mean_vx[held])
    rho = areal_density(prm.mass, prm.d)
    pressure = float(sigma_yy)
    inertial = (
        abs(shear_rate) * mean_diameter * math.sqrt(rho / pressure)
        if pressure > 0 and math.isfinite(shear_rate)
        else math.nan
    )
    return {
        "inertial_number": inertial,
        "friction_coefficient": _ratio(-float(sigma_xy), pressure),
        "solid_fraction": float(area[central].sum() / area_time),
        "coordination_number": _ratio(
            float(c["held_bonds"].sum()), float(c["disks"].sum() - c["rattlers"].sum())
        ),
        "rattler_fraction": _ratio(float(c["rattlers"].sum()), float(c["disks"].sum())),
        "sliding_fraction": _ratio(float(c["sliding"].sum()), float(c["contacts"].sum())),
        "shear_rate": shear_rate,
        "pressure": pressure,
        "granular_temperature": float(
            (np.nan_to_num(kxx[central]).sum() + np.nan_to_num(kyy[central]).sum())
            / (2.0 * c["mass"].sum())
        ),
    }, profiles
