"""Every failure mode of docs/model.md ("Failures") that soft disks can hit is detected and
named."""

import h5py
import numpy as np
import pytest
from conftest import thesis

from snoflo.solver import Simulation, SolverFailure, run_config
from snoflo.storage.runner import run_to_directory

SHORT = {"duration": 0.05, "interval": 0.025}


def failure_of(config) -> SolverFailure:
    with pytest.raises(SolverFailure) as caught:
        run_config(config)
    return caught.value


def test_too_large_step_is_reported_with_its_ratio():
    config = thesis(numerics={"dt": 4e-6, "check_stability": False}, run=SHORT)
    failure = failure_of(config)
    assert failure.cause == "overlap"
    assert f"dt/t_c = {config.dt_over_tc:.3g} is too large" in str(failure)
    assert "exceeds the limit of 0.1 d" in str(failure)


def test_step_beyond_the_stability_limit_is_rejected_up_front():
    with pytest.raises(
        ValueError,
        match=r"numerics.dt = 5e-06 s is dt/t_c = 0.794, above the verlet stability limit 0.524",
    ):
        thesis(numerics={"dt": 5e-6})


def test_overburden_beyond_soft_disk_validity_blames_the_load():
    failure = failure_of(thesis(drive={"overburden": 2e8}, run=SHORT))
    assert failure.cause == "overlap"
    assert "load is too high for the stiffness (overburden 2e+08 Pa" in str(failure)


def test_weightless_top_block_flies_off():
    failure = failure_of(thesis(drive={"overburden": 0.01}, run=SHORT))
    assert failure.cause == "flew_off"
    assert "above the ceiling 16 d" in str(failure)


def test_disk_crossing_the_floor_is_caught():
    sim = Simulation(thesis(run=SHORT))
    sim.state.vel[0, 1] = -1e5  # a centimetre per step
    with pytest.raises(SolverFailure, match="disk 0 left the cell below the floor") as caught:
        sim.advance_to(1e-5)
    assert caught.value.cause == "left_cell"


@pytest.mark.parametrize("integrator", ["verlet", "snoflo1988"])
@pytest.mark.parametrize("parts", [1, 2, 3])
def test_the_lowest_disk_out_of_the_cell_is_named_in_any_partitions(parts, integrator):
    """The move notes, part by part, the first disk it put out of the cell: of disks 13, 27 and
    30 sent through the floor, the one in the lowest slot is named by its id (13 in one part;
    with several, the parts' disks are renumbered in space, solver.ordering)."""
    config = thesis(scene={"width": 8, "rows": 4, "cols": 8}, run=SHORT,
                    numerics={"partitions": parts, "integrator": integrator})  # fmt: skip
    sim = Simulation(config)
    sent = np.array([30, 27, 13])
    slots = sim.state.slots_of(sent)
    assert np.array_equal(sim.state.body_ids(slots), sent)
    sim.state.vel[slots, 1] = -1e5
    named = 13 if parts == 1 else int(sent[np.argmin(slots)])
    message = f"disk {named} left the cell below the floor"
    with pytest.raises(SolverFailure, match=message) as caught:
        sim.advance_to(1e-5)
    assert caught.value.cause == "left_cell"


@pytest.mark.parametrize("integrator", ["verlet", "snoflo1988"])
def test_coincident_disks_fail_as_a_named_overlap(integrator):
    """Two disks at one centre: the force's direction divides by a zero distance, which the
    kernels carry as inf / NaN to the overlap check (a Python ZeroDivisionError from inside
    the kernel is what the 1988 step raised before the numpy error model)."""
    sim = Simulation(thesis(run=SHORT, numerics={"integrator": integrator}))
    sim.state.pos[1] = sim.state.pos[0]
    with pytest.raises(SolverFailure, match="overlap 1 d exceeds the limit of 0.1 d") as caught:
        sim.advance_to(1e-5)
    assert caught.value.cause == "overlap"


def test_a_small_overlap_limit_is_named_to_its_digits():
    sim = Simulation(thesis(run=SHORT, drive={"overburden": 40000},
                            numerics={"overlap_limit": 1.5e-6}))  # fmt: skip
    with pytest.raises(SolverFailure, match=r"d exceeds the limit of 1\.5e-06 d at t = "):
        sim.advance_to(1e-3)


def test_non_finite_state_is_caught():
    sim = Simulation(thesis(run=SHORT))
    sim.state.vel[3, 0] = np.nan
    with pytest.raises(SolverFailure, match="non-finite position or speed of disk 3"):
        sim.advance_to(1e-5)


def test_failed_run_keeps_completed_intervals_marked_failed(tmp_path):
    config = thesis(drive={"overburden": 0.01}, run={"duration": 0.02, "interval": 0.005})
    with pytest.raises(SolverFailure):
        run_to_directory(config, tmp_path)
    with h5py.File(tmp_path / "results.h5") as f:
        assert f.attrs["status"] == "failed"
        assert "flew off" in f.attrs["error"]
        n = len(f["intervals/stress_ratio"])
        assert 0 < n < 4 and np.all(f["intervals/t_end"][()] <= 0.02)


def test_jumps_land_no_deeper_than_a_step():
    config = thesis(drive={"overburden": 2000}, run={"duration": 0.02, "interval": 0.02})
    row = run_config(config)[0]["measurements"]  # the kernel fails if a jump lands deep
    assert row["jumps"] > 100
    assert row["max_overlap_d"] < 0.05
