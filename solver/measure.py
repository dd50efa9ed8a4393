"""Per-interval measurements (docs/model.md, "Measurements") from the kernel's sums and the
state."""

from __future__ import annotations

import math

import numpy as np

from .forces import stored_elastic_energy
from .grains import INERTIA_FACTOR
from .outputs import KERNEL_VERSION
from .params import Params


def kinetic_energy(state, prm: Params) -> float:
    """Kinetic energy of the free disks, with their rotation where they spin [J]."""
    vel = state.vel
    if not state.has("radius"):
        translation = 0.5 * prm.mass * float(np.sum(vel * vel))
        mass = np.full(len(vel), prm.mass)
        radius = np.full(len(vel), 0.5 * prm.d)
    else:
        radius = state.radius
        mass = prm.mass * (2.0 * radius / prm.d) ** 2
        translation = 0.5 * float(np.sum(mass * np.sum(vel * vel, axis=1)))
    if not state.has("omega"):
        return translation
    inertia = INERTIA_FACTOR * mass * radius * radius
    return translation + 0.5 * float(np.sum(inertia * state.omega * state.omega))


def elastic_energy(state, prm: Params) -> float:
    """Energy stored in the contacts, normal and tangential springs [J]."""
    return float(stored_elastic_energy(state, prm))


def _ratio(num: float, den: float) -> float:
    return num / den if den != 0.0 else math.nan


def interval_measurements(
    sums: np.ndarray, prm: Params, n_free: int, d_kinetic: float, d_elastic: float
) -> dict:
    """The named measurements of one interval from its (1,) records.SUMS and energy changes
    [SI].

    Where the event-driven method covered any of the interval, the measurements of
    enduring contacts (contact-time fractions, the multi-contact stress ratio) are not
    defined: NaN, never zero. The forced-elastic share is the event-driven method's alone,
    given for the intervals it computed whole.
    """
    s = sums[0]
    t = float(s["time"])
    hard = float(s["event_time"]) > 0.0
    undefined = math.nan if hard else 1.0
    stress = _ratio(-s["fx"], s["fy"])
    multi = _ratio(-s["fx_multi"], s["fy_multi"]) * undefined
    collisions = float(s["collisions"])
    work = float(s["work_in"])
    lost = float(s["dissipated"])
    scale = max(abs(work), abs(lost))
    imbalance = work - lost - d_kinetic - d_elastic
    return {
        "stress_ratio": stress,
        "multi_stress_ratio": multi,
        "shear_fraction": _ratio(multi, stress) if math.isfinite(multi) else math.nan,
        "contact_time_fraction": float(s["contact"]) / t * undefined,
        "multi_contact_time_fraction": float(s["multi"]) / t * undefined,
        # the counting that reproduces the thesis's MULFRAC: overlaps count, force or not
        "multi_overlap_time_fraction": float(s["multi_overlap"]) / t * undefined,
        "flow_depth_d": float(s["y_top"]) / t / prm.d,
        "collision_frequency": collisions / (n_free * t),
        # the guard's share, of an interval the event-driven method computed whole
        "elastic_collision_fraction": (
            _ratio(float(s["forced_elastic"]), collisions) if s["event_time"] >= t else math.nan
        ),
        # the block's mean weight borne by the disks against its weight: zero but for the
        # change of its momentum over the interval
        "load_residual": float(s["fy"]) / t / (prm.m_top * prm.g) - 1.0,
        "event_driven_fraction": float(s["event_time"]) / t,
        "energy_input": work,
        "energy_dissipated": lost,
        "kinetic_energy_change": d_kinetic,
        "elastic_energy_change": d_elastic,
        "energy_residual": imbalance / scale if scale > 0.0 else 0.0,
        "max_overlap_d": float(s["max_overlap"]) / prm.d,
        "steps": int(s["steps"]),
        "jumps": int(s["jumps"]),
        "kernel_version": KERNEL_VERSION,
    }


def profile_centres(n_bins: int, prm: Params) -> np.ndarray:
    """Heights of the y-profile bin centres above the floor row [d]."""
    return (np.arange(n_bins) + 0.5) * prm.bin_h / prm.d


def interval_profiles(profile: np.ndarray, prm: Params, sample_time: float) -> dict:
    """y-profiles: bin centre [d], solid fraction (the area of the disks within each bin over
    the bin's, each disk cut by the bins' edges), mean vx [m/s] and granular temperature
    T = (<vx^2> - <vx>^2 + <vy^2> - <vy>^2) / 2 [m^2/s^2] of the disks centred in the bin;
    NaN where no disk was seen."""
    bin_h = prm.bin_h
    n_bins = profile.shape[0]
    count = profile["count"]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_vx = profile["vx"] / count
        mean_vy = profile["vy"] / count
        temp = 0.5 * (profile["vx2"] / count - mean_vx**2 + profile["vy2"] / count - mean_vy**2)
    solid = (
        profile["area"] / (sample_time * bin_h * prm.period)
        if sample_time > 0
        else count * math.nan
    )
    empty = count == 0
    mean_vx[empty] = np.nan
    temp[empty] = np.nan
    return {
        "y_d": profile_centres(n_bins, prm),
        "solid_fraction": solid,
        "mean_vx": mean_vx,
        "granular_temperature": np.maximum(temp, 0.0, where=~empty, out=temp),
    }
