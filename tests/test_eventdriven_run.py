"""The event-driven method on the shear cell: no collision missed, energy and the block's
momentum accounted for, the same bits every time and after a resume, collapse detected,
and the method chosen and handed over as the config says."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from snoflo.solver import records
from snoflo.solver.config import RunConfig
from snoflo.solver.eventdriven.method import make_calendar
from snoflo.solver.failures import SolverFailure
from snoflo.solver.method_choice import AUTO_LOAD_NUMBER
from snoflo.solver.run import Simulation
from snoflo.solver.state import RunRecord, state_from_arrays
from snoflo.solver.summary import summarize, to_json
from snoflo.storage.checkpoint import load_latest
from snoflo.storage.runner import run_to_directory
from snoflo.storage.summary import load_summary


def ed_config(
    load: float = 2000.0,
    speed: float = 10_000.0,
    seed: int = 0,
    duration: float = 0.02,
    intervals: int = 2,
    method: str = "event_driven",
    particles: dict | None = None,
    numerics: dict | None = None,
    drive: dict | None = None,
) -> RunConfig:
    return RunConfig.model_validate(
        {
            "scene": {"jitter": 0.01},
            "particles": particles or {},
            "drive": {"overburden": load, "shear_speed_d_per_s": speed, **(drive or {})},
            "numerics": {"method": method, **(numerics or {})},
            "run": {"duration": duration, "interval": duration / intervals, "seed": seed},
        }
    )


def smallest_gap(sim: Simulation) -> float:
    """The smallest gap between any two bodies over their nearest images, in NumPy [d]."""
    st, prm = sim.state, sim.params
    d, period, w = prm.d, prm.period, prm.n_wall
    top = st.top[0]
    walls_x = (np.arange(w) + 0.5) * d
    floor = np.column_stack([walls_x, np.zeros(w)])
    block = np.column_stack([np.mod(walls_x + top["x"], period), np.full(w, top["y"])])
    free = st.pos
    partners = np.vstack([free, floor, block])
    dx = partners[None, :, 0] - free[:, None, 0]
    dx -= period * np.round(dx / period)
    dy = partners[None, :, 1] - free[:, None, 1]
    dist = np.hypot(dx, dy)
    n = len(free)
    dist[np.arange(n), np.arange(n)] = np.inf
    return float(dist.min() / d - 1.0)


@pytest.mark.parametrize(
    "load, speed, seed",
    [(2000.0, 10_000.0, 0), (2000.0, 5000.0, 1), (4905.0, 10_000.0, 2), (2000.0, 2000.0, 3)],
)
def test_no_pair_ever_overlaps(load, speed, seed):
    """Looked at every 50 us (a quarter of the time a disk takes to cross another at the
    shear speed), no two bodies of a run ever overlap: a missed collision would let two
    disks pass through each other."""
    assert_never_overlaps(ed_config(load, speed, seed, duration=0.02))


def assert_never_overlaps(config: RunConfig) -> None:
    """Looked at every 50 us of its 0.02 s, no two bodies of a run overlap."""
    sim = Simulation(config)
    worst = math.inf
    for k in range(1, 401):
        sim.advance_to(0.02 * k / 400)
        worst = min(worst, smallest_gap(sim))
    assert sim.state.guard[0]["collisions"] > 1000
    assert worst > -1e-9


@pytest.mark.parametrize("gravity_on_disks", [False, True])
def test_elastic_run_conserves_energy(gravity_on_disks):
    """With e = 1 no collision dissipates, and the drive's and gravity's work, summed from
    the impulses, is the disks' gain of kinetic energy, read from their velocities (over
    a few ms: nothing dissipates the drive's work, and the flow heats up)."""
    assert_energy_conserved(
        ed_config(
            duration=0.004,
            particles={"restitution": 1.0},
            drive={"gravity_on_disks": gravity_on_disks},
        )
    )


def assert_energy_conserved(config: RunConfig) -> None:
    """An elastic run: no dissipation, and the work done is the kinetic energy gained."""
    rows = [iv["measurements"] for iv in Simulation(config).run().intervals]
    for row in rows:
        assert row["energy_dissipated"] == 0.0
        assert row["energy_input"] != 0.0
        assert row["kinetic_energy_change"] == pytest.approx(row["energy_input"], rel=1e-9)


def test_block_momentum_balance():
    """The impulses the disks give the block minus its weight change its momentum: the
    load residual of an interval is the block's change of vertical speed over g T."""
    assert_block_momentum_balance(ed_config(duration=0.02, intervals=4))


def assert_block_momentum_balance(config: RunConfig) -> None:
    """Each interval's load residual is the block's change of vertical speed over g T."""
    sim = Simulation(config)
    for boundary in sim.schedule:
        vy_start = float(sim.state.top[0]["vy"])
        t_start = sim.time
        sim.advance_to(boundary.time)
        row = sim.close_interval()["measurements"]
        dv = float(sim.state.top[0]["vy"]) - vy_start
        g, span = config.drive.gravity, sim.time - t_start
        assert row["load_residual"] == pytest.approx(dv / (g * span), rel=1e-8, abs=1e-12)


def _stopped_after(config: RunConfig, boundaries: int) -> Simulation:
    """A simulation of config advanced through its first boundaries, as a worker leaves
    one that stops there."""
    sim = Simulation(config)
    for boundary in sim.schedule[:boundaries]:
        sim.advance_to(boundary.time)
        if boundary.interval_end:
            sim.close_interval()
    return sim


def _resumed(config: RunConfig, part: Simulation) -> Simulation:
    """A new simulation from a copy of part's state and record, as a checkpoint restores."""
    record = RunRecord(
        intervals=list(part.record.intervals),
        interval_start=part.record.interval_start,
        start_energy=part.record.start_energy,
        handover=part.record.handover,
    )
    return Simulation(config, part.state.copy(), record)


def test_same_config_same_bits_and_resume():
    """Two runs of a config agree bit for bit, and so does one resumed from the state and
    record it had at an inner boundary (the calendar is rebuilt from the state there)."""
    assert_same_bits_and_resume(ed_config(duration=0.02, intervals=4))


def assert_same_bits_and_resume(config: RunConfig) -> None:
    """Two runs and one resumed at its second boundary end bit for bit alike."""
    whole = Simulation(config)
    whole.run()
    again = Simulation(config)
    again.run()
    resumed = _resumed(config, _stopped_after(config, 2))
    resumed.run()
    for other in (again, resumed):
        for name, a in whole.state.arrays().items():
            assert a.tobytes() == other.state.arrays()[name].tobytes(), name
        rows = [iv["measurements"] for iv in other.record.intervals]
        # as JSON text: NaN (an undefined measurement) equals itself there
        assert json.dumps(rows) == json.dumps([iv["measurements"] for iv in whole.record.intervals])


def test_collapse_in_a_dense_heavy_scene_stops_the_run():
    """Under 40 kPa sheared at 500 d/s the disks are pressed for longer than a contact
    lasts: the guard's share of forced-elastic collisions (or their rate) stops the run
    with the cause and the number."""
    config = ed_config(load=40_000.0, speed=500.0, duration=0.05, intervals=1)
    with pytest.raises(SolverFailure) as failed:
        Simulation(config).run()
    assert failed.value.cause in ("forced_elastic", "collision_rate")
    assert failed.value.time < 0.05
    assert "inelastic collapse" in str(failed.value)


def test_auto_hands_over_to_soft_and_says_so():
    """With auto, a scene whose collisions the guard finds enduring goes on with soft
    disks from the same state: the run ends, its record names the hand-over, and the rows
    say which method computed how much of each interval."""
    config = ed_config(
        duration=0.1, intervals=4, method="auto", numerics={"max_elastic_fraction": 0.01}
    )
    assert config.starts_event_driven
    sim = Simulation(config)
    record = sim.run()
    assert record.handover is not None
    assert record.handover["cause"] == "forced_elastic"
    assert not sim.state.event_driven
    shares = [iv["measurements"]["event_driven_fraction"] for iv in record.intervals]
    assert shares[-1] == 0.0 and 0.0 < max(shares)
    t_h = record.handover["time"]
    for iv in record.intervals:
        row = iv["measurements"]
        if row["t_start"] >= t_h:
            assert row["steps"] > 0 and math.isfinite(row["contact_time_fraction"])
    summary = summarize(
        config.model_dump(mode="json"), [iv["measurements"] for iv in record.intervals]
    )
    assert summary["method"] == "event_driven, then soft"


def test_auto_chooses_by_the_load_number():
    """auto starts event-driven where the load number is small (fast shear, light load)
    and soft where it is not; the derived values say which."""
    light = ed_config(method="auto")
    heavy = ed_config(load=40_000.0, speed=5000.0, method="auto")
    assert light.load_number < AUTO_LOAD_NUMBER < heavy.load_number
    assert light.derived()["method"] == "event_driven"
    assert heavy.derived()["method"] == "soft"
    assert Simulation(heavy).events is None


def test_contact_fractions_are_null_not_zero():
    """Instantaneous collisions have no contact time: those fractions are null in the
    summary JSON, the collision counts are there, and the method is named."""
    config = ed_config()
    rows = [iv["measurements"] for iv in Simulation(config).run().intervals]
    doc = json.loads(to_json(summarize(config.model_dump(mode="json"), rows)))
    assert doc["method"] == "event_driven"
    for row in doc["intervals"]:
        for name in ("contact_time_fraction", "multi_contact_time_fraction",
                     "multi_stress_ratio", "shear_fraction"):  # fmt: skip
            assert row[name] is None
        assert row["collision_frequency"] > 0.0
        assert 0.0 <= row["elastic_collision_fraction"] < 0.35
        assert row["event_driven_fraction"] == 1.0
        assert row["steps"] == 0


def test_both_methods_count_collisions_alike():
    """At 2 kPa and 10^4 d/s collisions are brief and binary: the soft method's contact
    onsets and the event-driven collisions per disk and second agree within a factor 1.5."""
    ed = Simulation(ed_config(duration=0.05, intervals=1)).run().intervals[0]["measurements"]
    soft = Simulation(ed_config(duration=0.05, intervals=1, method="soft")).run()
    soft_row = soft.intervals[0]["measurements"]
    assert soft_row["elastic_collision_fraction"] != soft_row["elastic_collision_fraction"]
    ratio = ed["collision_frequency"] / soft_row["collision_frequency"]
    assert 1 / 1.5 < ratio < 1.5


@pytest.mark.parametrize(
    "extra, needle",
    [
        ({"particles": {"friction": 0.5}}, "particles.friction"),
        ({"scene": {"polydispersity": 0.1}}, "scene.polydispersity"),
        ({"run": {"rheology": True}}, "run.rheology"),
        ({"numerics": {"neighbour_search": "cell_list"}}, "cell_list"),
        ({"numerics": {"partitions": 2}}, "partitions"),
        ({"scene": {"rows": 350, "cols": 3, "width": 4}}, "at most 1000 free disks"),
    ],
)
def test_event_driven_refuses_what_it_does_not_model(extra, needle):
    data = {"numerics": {"method": "event_driven"}}
    for section, values in extra.items():
        data.setdefault(section, {}).update(values)
    with pytest.raises(ValueError, match=needle):
        RunConfig.model_validate(data)


def test_guard_limits_need_a_hard_disk_method():
    with pytest.raises(ValueError, match="max_elastic_fraction"):
        RunConfig.model_validate({"numerics": {"max_elastic_fraction": 0.5}})


def test_older_interval_sums_are_upgraded():
    """A checkpoint written before the collision sums were added reads back with them
    zero and every older field kept."""
    state = Simulation(ed_config(method="soft")).state
    arrays = state.arrays()
    names = [n for n in records.SUMS.names if n not in ("collisions", "forced_elastic",
                                                         "event_time")]  # fmt: skip
    old = np.zeros(1, dtype=[(n, "f8") for n in names])
    for n in names:
        old[n] = np.arange(len(names))[names.index(n)] + 0.5
    arrays["sums"] = old
    back = state_from_arrays(arrays)
    assert back.sums.dtype == records.SUMS
    for n in names:
        assert back.sums[0][n] == old[0][n]
    assert back.sums[0]["collisions"] == 0.0


def test_a_hand_over_is_kept_in_checkpoints_results_and_resumes_bit_for_bit(tmp_path):
    """A run directory of auto that handed over: its summary names the method and the
    hand-over, its newest checkpoint holds it, and the run resumed from a state after it
    ends as the uninterrupted run does."""
    config = ed_config(
        duration=0.1, intervals=4, method="auto", numerics={"max_elastic_fraction": 0.01}
    )
    run_to_directory(config, tmp_path / "run")
    summary = load_summary(tmp_path / "run")
    assert summary["method"] == "event_driven, then soft"
    assert summary["handover"]["cause"] == "forced_elastic"
    assert load_latest(tmp_path / "run").record.handover == summary["handover"]
    whole = Simulation(config)
    whole.run()
    part = _stopped_after(config, 3)
    assert part.record.handover is not None and not part.state.event_driven
    resumed = _resumed(config, part)
    resumed.run()
    for name, a in whole.state.arrays().items():
        assert a.tobytes() == resumed.state.arrays()[name].tobytes(), name
    assert resumed.record.handover == whole.record.handover


def test_heap_and_scanned_calendars_run_the_same_events():
    """The calendar of a large scene is a heap, of a small one a scanned array: both order
    events by (time, pair), so a run is the same bit for bit with either."""
    config = ed_config(duration=0.01, intervals=1)
    runs = []
    for scan in (True, False):
        sim = Simulation(config)
        assert sim.events is not None
        sim.events.calendar = make_calendar(sim.state, sim.params.n_wall, scan=scan)
        sim.run()
        runs.append(sim)
    assert runs[0].state.guard[0]["collisions"] > 100
    for name, a in runs[0].state.arrays().items():
        assert a.tobytes() == runs[1].state.arrays()[name].tobytes(), name


def test_a_block_bounced_off_its_pile_fails_naming_the_hard_disks():
    """At 2 kPa and 4000 d/s (load number 0.025) a rigid pile throws the block up past
    the ceiling: the run fails as a soft one would, and the message says why hard disks do."""
    config = ed_config(speed=4000.0, seed=6, duration=0.25, intervals=1)
    with pytest.raises(SolverFailure) as failed:
        Simulation(config).run()
    assert failed.value.cause == "flew_off"
    assert "hard disks" in str(failed.value) and "load number 0.025" in str(failed.value)


def test_auto_goes_back_before_a_thrown_block_and_on_with_soft_disks(monkeypatch):
    """A block that hard disks throw past the ceiling cannot go on from there: auto goes
    back to the boundary before the throw and on with soft disks, which hold it. Up to that
    boundary the run is the event-driven one bit for bit; the record says when and why."""
    hard = ed_config(speed=4000.0, seed=20, duration=0.4, intervals=4)
    sim = Simulation(hard)
    with pytest.raises(SolverFailure) as thrown:
        sim.run()
    assert thrown.value.cause == "flew_off"
    back = max(b.time for b in sim.schedule if b.time < thrown.value.time)
    assert back > 0.0  # the throw is not in the first kernel call: there is a way back
    # the scene's load number (0.025) would start soft; start it hard to be thrown
    monkeypatch.setattr("snoflo.solver.method_choice.AUTO_LOAD_NUMBER", 0.03)
    auto = ed_config(speed=4000.0, seed=20, duration=0.4, intervals=4, method="auto")
    assert auto.starts_event_driven
    record = Simulation(auto).run()
    assert record.handover is not None
    assert record.handover["cause"] == "flew_off"
    assert record.handover["time"] == back
    assert "before the throw" in record.handover["reason"]
    assert "hard disks" in record.handover["reason"]
    before = [iv["measurements"] for iv in record.intervals if iv["measurements"]["t_end"] <= back]
    assert before and json.dumps(before) == json.dumps(
        [iv["measurements"] for iv in sim.record.intervals[: len(before)]]
    )
    after = [iv["measurements"] for iv in record.intervals if iv["measurements"]["t_start"] >= back]
    assert len(before) + len(after) == 4
    assert all(row["event_driven_fraction"] == 0.0 and row["steps"] > 0 for row in after)
