"""The y-profiles: each disk's area shared among the bins it spans (the solid fraction is a
true area fraction), against quadrature and against the disks' total area."""

import math

import numpy as np
import pytest

from snoflo.solver import RunConfig, run_config
from snoflo.solver import records as rec
from snoflo.solver.events import sample_profile
from snoflo.solver.params import make_params


def _chord_area(y0: float, y1: float, yc: float, r: float, n: int = 400_000) -> float:
    """Area of the disk of radius r centred at height yc between heights y0 and y1, by the
    midpoint rule over its chords (independent of the closed form the kernel uses)."""
    lo, hi = max(y0, yc - r), min(y1, yc + r)
    if hi <= lo:
        return 0.0
    y = lo + (np.arange(n) + 0.5) * (hi - lo) / n
    return float(np.sum(2.0 * np.sqrt(np.maximum(r * r - (y - yc) ** 2, 0.0))) * (hi - lo) / n)


@pytest.mark.parametrize("yc", [1.1, 1.0, 0.3, 9.9])
def test_a_disks_area_is_shared_among_the_bins_it_spans(yc):
    """A disk of diameter 1 in bins of 0.25, weighted by 2 s: each bin gets the area of the
    disk between its edges (a disk reaching below the first bin's floor or past the last
    bin keeps only what lies inside); its moments go to the bin of its centre."""
    d, h, bins, weight = 1.0, 0.25, 40, 2.0
    profile = np.zeros(bins, dtype=rec.PROFILE)
    pos = np.array([[0.5, yc]])
    vel = np.array([[3.0, -1.0]])
    sample_profile(pos, vel, np.zeros(0), profile, weight, h, 0.0, 0.0, d)
    for b in range(bins):
        expected = _chord_area(b * h, (b + 1) * h, yc, 0.5 * d) * weight
        assert profile["area"][b] == pytest.approx(expected, rel=1e-6, abs=1e-12), b
    whole = 0.5 * d <= yc <= bins * h - 0.5 * d
    inside = math.pi * d * d / 4.0 if whole else _chord_area(0.0, bins * h, yc, 0.5 * d)
    assert profile["area"].sum() == pytest.approx(inside * weight, rel=1e-12 if whole else 1e-6)
    centre = int(yc / h)
    assert profile["count"][centre] == weight and profile["vx"][centre] == 3.0 * weight


def test_the_solid_fraction_is_an_area_fraction_and_holds_every_disks_area():
    """The dense thesis scene in 0.25 d bins (the centre count reached 1.75 there): every bin
    at most 1 (the densest packing of disks, 0.907, to the fluctuation of a bin a quarter of a
    diameter high), and the profile's integral over the gap is the free disks' area."""
    config = RunConfig.model_validate(
        {"drive": {"overburden": 40000}, "run": {"duration": 0.02, "interval": 0.01}}
    )
    prm = make_params(config)
    disks_area = config.n_free * math.pi * prm.d**2 / 4.0
    for interval in run_config(config):
        solid = interval["profiles"]["solid_fraction"]
        assert np.nanmax(solid) <= 1.0
        held = np.nansum(solid) * prm.bin_h * prm.period
        assert held == pytest.approx(disks_area, rel=1e-9)
