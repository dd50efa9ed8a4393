"""Runs started from another run's state (run.start_from): the disks, the block and the
contact history taken as they are, the clock and the sums anew; a pure function of the config
and its origin, resumable on its own, refused clearly where the origin does not fit."""

import math

import numpy as np
import pytest
from conftest import drain
from test_storage import assert_same_run

from snoflo.solver import RunConfig
from snoflo.solver.config import canonical_json
from snoflo.solver.run import Simulation
from snoflo.solver.state import started_from
from snoflo.storage.checkpoint import checkpoint_paths, load_at, load_latest
from snoflo.storage.results import read_results
from snoflo.storage.runner import (
    OriginError,
    resume_directory,
    run_to_directory,
    started_simulation,
)

#: the packing: 15 kPa, sheared 20 ms (checkpoints at every interval end, 10 ms)
PREPARE = {"drive": {"overburden": 15000}, "run": {"duration": 0.02, "interval": 0.01}}


def sheared(origin: str, speed: float, duration: float = 0.02, **run) -> RunConfig:
    """The packing's scene sheared at `speed` [d/s] from its checkpoint at 20 ms."""
    return RunConfig.model_validate(
        {
            "drive": {"overburden": 15000, "shear_speed_d_per_s": speed},
            "run": {
                "duration": duration,
                "interval": 0.01,
                **run,
                "start_from": {"run": origin, "time": 0.02},
            },
        }  # fmt: skip
    )


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    """A prepared run directory, beside which started runs are made."""
    root = tmp_path_factory.mktemp("runs")
    run_to_directory(RunConfig.model_validate(PREPARE), root / "packing")
    return root / "packing"


def test_a_started_run_takes_the_disks_block_and_contacts_and_starts_its_clock_anew(packing):
    origin = load_at(packing, 0.02).state
    config = sheared("packing", 8000)
    sim, record = started_simulation(config, packing.parent / "started")
    state = sim.state
    for name in ("pos", "vel", "acc", "pair_i", "pair_j", "pair_hist", "ref_pos"):
        np.testing.assert_array_equal(getattr(state, name), getattr(origin, name), err_msg=name)
    assert state.n_pairs == origin.n_pairs and state.time == 0.0
    assert state.counters[0]["steps"] == 0 and all(v == 0 for v in state.sums[0].tolist())
    assert np.all(state.profile["count"] == 0) and sim.record.intervals == []
    top, old = state.top[0], origin.top[0]
    assert (top["x"], top["y"], top["vy"], top["fy"]) == (old["x"], old["y"], old["vy"], old["fy"])
    # the block's acceleration under this run's load: the same force on the same mass here
    assert top["ay"] == pytest.approx(old["fy"] / config.top_mass - config.drive.gravity)
    assert record["time"] == 0.02 and record["run"] == "packing"
    assert record["config_hash"] == RunConfig.model_validate(PREPARE).content_hash()


def test_a_run_started_under_the_same_drive_continues_the_origins_trajectory(packing):
    """Under its origin's own drive a started run is its origin continued: after 10^-4 s
    (hundreds of steps, several contact times) the disks are where the origin's own
    continuation puts them, to the rounding of clocks that differ by 20 ms. Had the
    contacts' history, the forces or the block's motion not come along, the first steps'
    forces would differ by their own size."""
    ckpt = load_at(packing, 0.02)
    longer = RunConfig.model_validate({**PREPARE, "run": {"duration": 0.03, "interval": 0.01}})
    continued = Simulation(longer, ckpt.state.copy(), ckpt.record)
    continued.advance_to(0.02 + 1e-4)
    same = RunConfig.model_validate(
        {
            **PREPARE,
            "run": {
                "duration": 0.01,
                "interval": 0.01,
                "start_from": {"run": "packing", "time": 0.02},
            },
        }  # fmt: skip
    )
    started, _ = started_simulation(same, packing.parent / "same")
    started.advance_to(1e-4)
    d = same.particles.diameter
    steps = continued.state.counters[0]["steps"] - ckpt.state.counters[0]["steps"]
    assert started.state.counters[0]["steps"] == steps > 500
    np.testing.assert_allclose(started.state.pos, continued.state.pos, rtol=0, atol=1e-9 * d)
    assert started.state.top[0]["y"] == pytest.approx(continued.state.top[0]["y"], abs=1e-9 * d)


def test_a_started_run_records_its_origin(packing):
    out = packing.parent / "recorded"
    meta = run_to_directory(sheared("packing", 8000), out)
    results = read_results(out)
    assert meta["origin"]["time"] == 0.02 and len(results["intervals"]) == 2
    assert results["meta"]["origin"]["checkpoint"] == load_at(packing, 0.02).path.name
    for row in results["intervals"]:
        assert row["steps"] > 0 and math.isfinite(row["stress_ratio"])


def test_a_started_run_is_a_pure_function_of_its_config_and_resumes_bit_for_bit(packing, tmp_path):
    runs = packing.parent
    whole, again, broken = runs / "whole", runs / "again", runs / "broken"
    run_to_directory(sheared("packing", 6000, duration=0.03), whole)
    run_to_directory(sheared("packing", 6000, duration=0.03), again)
    assert_same_run(whole, again)
    # stopped after its first interval (its own checkpoints), then resumed
    run_to_directory(sheared("packing", 6000, duration=0.01), broken)
    assert load_latest(broken).meta["origin"]["time"] == 0.02
    resume_directory(broken, 0.03)
    assert_same_run(whole, broken)


def test_the_hash_covers_the_origin():
    here = sheared("packing", 6000)
    assert here.content_hash() != sheared("other", 6000).content_hash()
    data = here.model_dump(mode="json")
    data["run"]["start_from"]["time"] = 0.01
    later = RunConfig.model_validate(data)
    assert later.content_hash() != here.content_hash()
    # a config without it hashes as before the field existed
    assert "start_from" not in canonical_json(RunConfig.model_validate(PREPARE))


def test_an_origin_that_does_not_fit_is_named(packing):
    runs = packing.parent
    with pytest.raises(OriginError, match="no run 'nowhere'"):
        started_simulation(sheared("nowhere", 6000), runs / "x")
    late = sheared("packing", 6000).model_dump(mode="json")
    late["run"]["start_from"]["time"] = 0.015
    with pytest.raises(OriginError, match=r"no checkpoint at t = 0.015 s \(it holds: t = 0.02 s"):
        started_simulation(RunConfig.model_validate(late), runs / "x")
    wider = sheared("packing", 6000).model_dump(mode="json")
    wider["scene"] = {"width": 6}
    with pytest.raises(OriginError, match=r"scene.width is 6 here and 4 in the run started"):
        started_simulation(RunConfig.model_validate(wider), runs / "x")
    origin = load_at(packing, 0.02)
    smooth = RunConfig.model_validate(PREPARE)
    rough = RunConfig.model_validate({**PREPARE, "particles": {"friction": 0.4}})
    with pytest.raises(ValueError, match="particles.friction is 0.4 here and 0.0"):
        started_from(rough, smooth, origin.state)
    assert checkpoint_paths(runs / "x") == []


def test_the_service_starts_runs_from_its_own_runs_only(client, settings):
    prep = client.post("/runs", json=PREPARE).json()["id"]
    drain(settings)
    body = sheared(prep, 8000).model_dump(mode="json")
    created = client.post("/runs", json=body)
    assert created.status_code == 201, created.text
    sweep = {"base": body, "vary": {"drive.shear_speed_d_per_s": [4000, 6000]}}
    assert client.post("/sweeps", json=sweep).status_code == 201
    drain(settings)
    run = client.get(f"/runs/{created.json()['id']}").json()
    assert run["status"] == "completed", run
    summary = client.get(f"/runs/{created.json()['id']}/summary").json()
    assert len(summary["intervals"]) == 2
    refusals = {"a path": "/etc", "an unknown id": "0" * 32}
    for what, origin in refusals.items():
        bad = sheared(origin, 8000).model_dump(mode="json")
        answer = client.post("/runs", json=bad)
        assert answer.status_code == 422, what
        assert answer.json()["detail"][0]["loc"] == ["body", "run", "start_from", "run"]
    late = sheared(prep, 8000).model_dump(mode="json")
    late["run"]["start_from"]["time"] = 0.005
    answer = client.post("/runs", json=late)
    assert answer.status_code == 422 and "no checkpoint at t = 0.005 s" in answer.text
    assert str(settings.data_dir) not in answer.text
    wider = sheared(prep, 8000).model_dump(mode="json")
    wider["scene"] = {"width": 6}
    answer = client.post("/sweeps", json={"base": wider, "vary": {"run.seed": [1]}})
    assert answer.status_code == 422 and "scene.width is 6 here" in answer.text


def test_hard_disks_start_from_a_hard_disk_run_with_no_collision_remembered(tmp_path):
    prepare = {
        "scene": {"jitter": 0.01},
        "drive": {"overburden": 2000, "shear_speed_d_per_s": 10_000},
        "numerics": {"method": "event_driven"},
        "run": {"duration": 0.02, "interval": 0.01},
    }
    run_to_directory(RunConfig.model_validate(prepare), tmp_path / "hard")
    origin = load_at(tmp_path / "hard", 0.02).state
    assert origin.event_driven and np.isfinite(origin.last_collision).any()
    faster = {**prepare, "drive": {"overburden": 2000, "shear_speed_d_per_s": 12_000},
              "run": {**prepare["run"], "start_from": {"run": "hard", "time": 0.02}}}  # fmt: skip
    config = RunConfig.model_validate(faster)
    sim, _ = started_simulation(config, tmp_path / "faster")
    assert sim.state.event_driven and np.all(sim.state.last_collision == -np.inf)
    assert sim.state.guard[0]["collisions"] == 0
    np.testing.assert_array_equal(sim.state.pos, origin.pos)
    run_to_directory(config, tmp_path / "faster")
    rows = read_results(tmp_path / "faster")["intervals"]
    assert len(rows) == 2 and all(r["event_driven_fraction"] == 1.0 for r in rows)
