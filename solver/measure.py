"""Per-interval measurements (SPEC section 4) from the kernel's sums and the state."""
from __future__ import annotations

import math

import numpy as np

from .forces import stored_elastic_energy
from .layout import (P_BIN_H, P_D, P_L, P_MASS, Q_COUNT, Q_VX, Q_VX2, Q_VY, Q_VY2, S_CONTACT,
                     S_DISSIPATED, S_FX, S_FX_MULTI, S_FY, S_FY_MULTI, S_JUMPS, S_MAX_OVERLAP,
                     S_MULTI, S_MULTI_OVERLAP, S_STEPS, S_TIME, S_WORK_IN, S_YTOP)

#: the scalar measurements of one interval, in output order
MEASUREMENTS = (
    "stress_ratio", "multi_stress_ratio", "shear_fraction", "contact_time_fraction",
    "multi_contact_time_fraction", "multi_overlap_time_fraction", "flow_depth_d",
    "energy_input", "energy_dissipated",
    "kinetic_energy_change", "elastic_energy_change", "energy_residual", "max_overlap_d",
    "steps", "jumps",
)
#: the y-profiles of one interval, each (bins,)
PROFILES = ("solid_fraction", "mean_vx", "granular_temperature")


def kinetic_energy(vel: np.ndarray, params: np.ndarray) -> float:
    """Kinetic energy of the free disks [J]."""
    return 0.5 * params[P_MASS] * float(np.sum(vel * vel))


def elastic_energy(state, params: np.ndarray) -> float:
    """Energy stored in the contacts [J]."""
    return float(stored_elastic_energy(state.pair_hist, int(state.n_pairs[0]), params))


def _ratio(num: float, den: float) -> float:
    return num / den if den != 0.0 else math.nan


def interval_measurements(sums: np.ndarray, params: np.ndarray, d_kinetic: float,
                          d_elastic: float) -> dict:
    """The named measurements of one interval from its sums and energy changes [SI]."""
    t = sums[S_TIME]
    stress = _ratio(-sums[S_FX], sums[S_FY])
    multi = _ratio(-sums[S_FX_MULTI], sums[S_FY_MULTI])
    work = sums[S_WORK_IN]
    lost = sums[S_DISSIPATED]
    scale = max(abs(work), abs(lost))
    imbalance = work - lost - d_kinetic - d_elastic
    return {
        "stress_ratio": stress,
        "multi_stress_ratio": multi,
        "shear_fraction": _ratio(multi, stress) if math.isfinite(multi) else math.nan,
        "contact_time_fraction": sums[S_CONTACT] / t,
        "multi_contact_time_fraction": sums[S_MULTI] / t,
        # the counting that reproduces the thesis's MULFRAC: overlaps count, force or not
        "multi_overlap_time_fraction": sums[S_MULTI_OVERLAP] / t,
        "flow_depth_d": sums[S_YTOP] / t / params[P_D],
        "energy_input": work,
        "energy_dissipated": lost,
        "kinetic_energy_change": d_kinetic,
        "elastic_energy_change": d_elastic,
        "energy_residual": imbalance / scale if scale > 0.0 else 0.0,
        "max_overlap_d": sums[S_MAX_OVERLAP] / params[P_D],
        "steps": int(sums[S_STEPS]),
        "jumps": int(sums[S_JUMPS]),
    }


def profile_centres(n_bins: int, params: np.ndarray) -> np.ndarray:
    """Heights of the y-profile bin centres above the floor row [d]."""
    return (np.arange(n_bins) + 0.5) * params[P_BIN_H] / params[P_D]


def interval_profiles(profile: np.ndarray, params: np.ndarray, sample_time: float) -> dict:
    """y-profiles: bin centre [d], solid (area) fraction, mean vx [m/s], granular temperature
    T = (<vx^2> - <vx>^2 + <vy^2> - <vy>^2) / 2 [m^2/s^2]; NaN where no disk was seen."""
    d = params[P_D]
    bin_h = params[P_BIN_H]
    n_bins = profile.shape[0]
    count = profile[:, Q_COUNT]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_vx = profile[:, Q_VX] / count
        mean_vy = profile[:, Q_VY] / count
        temp = 0.5 * (profile[:, Q_VX2] / count - mean_vx**2 + profile[:, Q_VY2] / count - mean_vy**2)
    disk_area = math.pi * d * d / 4.0
    solid = count / sample_time * disk_area / (bin_h * params[P_L]) if sample_time > 0 else count * math.nan
    empty = count == 0
    mean_vx[empty] = np.nan
    temp[empty] = np.nan
    return {
        "y_d": profile_centres(n_bins, params),
        "solid_fraction": solid,
        "mean_vx": mean_vx,
        "granular_temperature": np.maximum(temp, 0.0, where=~empty, out=temp),
    }
