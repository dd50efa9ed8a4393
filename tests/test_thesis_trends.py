"""The thesis's trends at 5000 d/s (docs/model.md, "The thesis's campaign"), beyond the
intervals' scatter."""

import math

import pytest
from conftest import thesis

from snoflo.solver import run_config
from snoflo.solver.summary import mean_and_error


def campaign(overburden):
    config = thesis(drive={"overburden": overburden}, run={"duration": 1.0, "interval": 0.25})
    rows = [r["measurements"] for r in run_config(config)]
    return {
        k: mean_and_error([r[k] for r in rows]) for k in rows[0] if k not in ("t_start", "t_end")
    }


def separated(low, high, name):
    """low < high by more than three combined standard errors."""
    (m1, e1), (m2, e2) = low[name], high[name]
    return m2 - m1 > 3 * math.hypot(e1, e2)


@pytest.mark.slow
def test_trends_from_2_to_40_kpa():
    light, heavy = campaign(2000), campaign(40000)
    assert separated(heavy, light, "stress_ratio")
    assert separated(heavy, light, "flow_depth_d")
    assert separated(light, heavy, "contact_time_fraction")
    assert separated(light, heavy, "multi_contact_time_fraction")
    assert 0.23 < light["stress_ratio"][0] < 0.29 and 0.17 < heavy["stress_ratio"][0] < 0.24
