"""numerics.dt = "auto": the largest step keeping the isolated collision's restitution within
numerics.tolerance, recorded in the results and the summary."""

import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import thesis
from pydantic import ValidationError

from snoflo.solver import RunConfig
from snoflo.solver.collision import collide
from snoflo.solver.run import run_config
from snoflo.solver.summary import to_json, to_table
from snoflo.solver.timestep import GRID_PER_DECADE, PHASES
from snoflo.storage.results import read_results
from snoflo.storage.runner import run_to_directory
from snoflo.storage.summary import load_summary

K1, K2, M = 45000.0, 45000.0 / 0.49, 5e-7
T_C = 0.5 * math.pi * (math.sqrt(0.5 * M / K1) + math.sqrt(0.5 * M / K2))
NEXT = 10.0 ** (1.0 / GRID_PER_DECADE)


def worst_error(ratio: float, integrator: str = "verlet", phases: int = PHASES) -> float:
    """Worst restitution error of the thesis disks' collision over `phases` touch phases."""
    return max(
        abs(collide(K1, K2, M, ratio * T_C, 1.0, integrator, phase=k / phases)["restitution"] - 0.7)
        for k in range(phases)
    )


def auto(tolerance=None, **sections) -> RunConfig:
    numerics = {"dt": "auto", **sections.pop("numerics", {})}
    if tolerance is not None:
        numerics["tolerance"] = tolerance
    return thesis(numerics=numerics, **sections)


@pytest.mark.parametrize("tolerance", [1e-4, 1e-3, 1e-2])
def test_the_chosen_step_keeps_the_error_and_the_next_one_does_not(tolerance):
    config = auto(tolerance)
    ratio = config.step / T_C
    assert config.dt_over_tc == pytest.approx(ratio)
    assert worst_error(ratio) <= tolerance < worst_error(ratio * NEXT)
    # every smaller step of the grid passes too: the error is not monotonic in dt
    for k in range(1, 8):
        assert worst_error(ratio / NEXT**k) <= tolerance


def test_a_looser_tolerance_never_gives_a_smaller_step():
    steps = [auto(t).step for t in (1e-5, 1e-4, 1e-3, 1e-2, 1e-1)]
    assert steps == sorted(steps) and steps[-1] > 10 * steps[0]


def test_the_1988_integrator_is_first_order():
    # its restitution error grows in proportion to dt: ten times the tolerance, ten times dt
    fine = auto(1e-4, numerics={"integrator": "snoflo1988"}).dt_over_tc
    coarse = auto(1e-3, numerics={"integrator": "snoflo1988"}).dt_over_tc
    assert coarse / fine == pytest.approx(10.0, rel=0.15)
    assert fine < 1e-3 < auto(1e-4).dt_over_tc


def test_the_step_is_set_on_the_shortest_contact():
    # two of the smallest disks, (1 - w) d across, touch sqrt(1 - w) as briefly
    mono, poly = auto(), auto(scene={"polydispersity": 0.2, "cols": 3, "width": 4})
    assert poly.step / mono.step == pytest.approx(math.sqrt(0.8), rel=1e-12)
    # a top block lighter than a disk makes the shortest contact
    light = auto(drive={"overburden": 1e-3})
    assert light.block_reduced_mass < 0.5 * M
    assert light.step == pytest.approx(mono.step * light.shortest_contact_time / mono.contact_time)


def test_a_run_with_auto_equals_the_run_at_the_step_it_chose():
    run = {"duration": 0.004, "interval": 0.002}
    chosen = auto(1e-3, drive={"overburden": 40000}, run=run)
    given = thesis(numerics={"dt": chosen.step}, drive={"overburden": 40000}, run=run)
    a, b = run_config(chosen), run_config(given)
    assert [r["measurements"] for r in a] == [r["measurements"] for r in b]
    for r, s in zip(a, b, strict=True):
        for x, y in zip(r["profiles"].values(), s["profiles"].values(), strict=True):
            assert np.array_equal(x, y, equal_nan=True)


def test_the_step_is_recorded_in_the_results_and_shown_in_the_summary(tmp_path):
    config = auto(1e-3, run={"duration": 0.002, "interval": 0.001})
    run_to_directory(config, tmp_path / "auto")
    step = read_results(tmp_path / "auto")["meta"]["time_step"]
    assert step["dt"] == config.step and step["auto"] and step["tolerance"] == 1e-3
    assert step["restitution_error"] <= 1e-3
    summary = load_summary(tmp_path / "auto")
    assert summary["time_step"] == step
    assert f"time step: {config.step:.4g} s" in to_table(summary)
    assert '"dt_over_tc"' in to_json(summary)

    run_to_directory(thesis(run={"duration": 0.002, "interval": 0.001}), tmp_path / "given")
    given = load_summary(tmp_path / "given")["time_step"]
    assert given == {"dt": 1e-7, "dt_over_tc": pytest.approx(1e-7 / T_C), "auto": False}


def test_a_given_step_keeps_its_config_and_its_hashes():
    assert thesis(numerics={"dt": 1e-7}).canonical == thesis().canonical
    assert "tolerance" not in thesis().canonical
    assert auto(1e-3).content_hash() != auto(1e-4).content_hash()


@pytest.mark.parametrize(
    "numerics, message",
    [
        ({"dt": 1e-7, "tolerance": 1e-4}, "numerics.tolerance needs numerics.dt = 'auto'"),
        ({"dt": "fast"}, "numerics.dt"),
        ({"dt": "auto", "tolerance": 0.0}, "tolerance"),
        ({"dt": "auto", "tolerance": 1e-8, "integrator": "snoflo1988"}, "at no step down to"),
    ],
)
def test_bad_step_settings_are_refused_with_the_reason(numerics, message):
    with pytest.raises(ValidationError, match=message):
        thesis(numerics=numerics)


@pytest.mark.slow
@pytest.mark.parametrize("tolerance", [1e-4, 1e-2])
@pytest.mark.parametrize("restitution", [0.45, 0.7, 0.835])
@pytest.mark.parametrize(
    "numerics",
    [
        {"integrator": "verlet", "contact_law": "walton_braun"},
        {"integrator": "snoflo1988", "contact_law": "snoflo1988"},
        {"integrator": "snoflo1988", "contact_law": "walton_braun"},
        {"integrator": "verlet", "contact_law": "linear_dashpot"},
    ],
)
def test_the_estimate_is_the_step_or_one_grid_step_finer(tolerance, restitution, numerics):
    """Validation's step (the table's worst errors of the two tabulated restitutions about
    the config's) against the step the run takes (the collision simulated)."""
    config = auto(tolerance, particles={"restitution": restitution}, numerics=numerics)
    estimated, exact = config.estimated_step, config.step
    # a force that jumps at touch and release errs by where in a step those fall, so the two
    # restitutions about the config's differ more: the worse of them may be a few steps finer
    finer = 4 if config.law.force_jumps else 1
    assert exact / NEXT**finer * (1 - 1e-9) <= estimated <= exact * (1 + 1e-9)


@pytest.mark.slow
def test_validating_a_config_runs_nothing_compiled():
    check = (
        "import sys\n"
        "import snoflo.service.api.main\n"
        "from snoflo.solver.config import RunConfig\n"
        "c = RunConfig.model_validate({'numerics': {'dt': 'auto', 'tolerance': 1e-3}})\n"
        "print(c.expected_steps > 0, c.estimated_step > 0, 'numba' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True,
                         timeout=120)  # fmt: skip
    assert out.stdout.split() == ["True", "True", "False"], out.stderr
