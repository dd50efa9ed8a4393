"""Beyond its stable step every integrator and law fails loudly, never with results."""

import pytest
from conftest import thesis

from snoflo.solver import SolverFailure, run_config

CAUSES = {"overlap", "left_cell", "nonfinite", "flew_off"}


@pytest.mark.parametrize("integrator", ["verlet", "snoflo1988"])
@pytest.mark.parametrize("law", ["walton_braun", "snoflo1988"])
@pytest.mark.parametrize("speed, overburden", [(10000, 40000), (500, 2000)])
def test_too_large_a_step_fails_with_its_cause(integrator, law, speed, overburden):
    config = thesis(
        numerics={
            "integrator": integrator,
            "contact_law": law,
            "dt": 6e-6,
            "check_stability": False,
        },
        drive={"shear_speed_d_per_s": speed, "overburden": overburden},
        run={"duration": 0.05, "interval": 0.05},
    )
    with pytest.raises(SolverFailure) as caught:
        run_config(config)
    failure = caught.value
    assert failure.cause in CAUSES
    assert "dt/t_c = 0.953" in str(failure) and failure.time <= 0.05


@pytest.mark.parametrize("integrator", ["verlet", "snoflo1988"])
def test_too_large_a_step_fails_with_its_cause_with_the_dashpot(integrator):
    config = thesis(
        numerics={
            "integrator": integrator,
            "contact_law": "linear_dashpot",
            "dt": 6e-6,
            "check_stability": False,
        },
        drive={"shear_speed_d_per_s": 10000, "overburden": 40000},
        run={"duration": 0.05, "interval": 0.05},
    )
    with pytest.raises(SolverFailure) as caught:
        run_config(config)
    assert caught.value.cause in CAUSES
    assert f"dt/t_c = {6e-6 / config.contact_time:.3g}" in str(caught.value)


def test_energy_creation_is_a_failure_not_a_result():
    # the 1988 integrator at dt/t_c = 0.096 survives its overlaps but creates energy
    config = thesis(
        numerics={"integrator": "snoflo1988", "dt": 0.0956 * 6.294084e-6},
        drive={"overburden": 15000},
        run={"duration": 0.2, "interval": 0.1},
    )
    with pytest.raises(
        SolverFailure, match=r"energy created: the interval 0-0.1 s gained"
    ) as caught:
        run_config(config)
    assert caught.value.cause == "energy_created" and caught.value.value > 0.5
    assert "too large for the snoflo1988 integrator, which gains energy" in str(caught.value)
