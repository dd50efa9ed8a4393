"""The event-driven method in cells (scenes from MIN_CELL_COLUMNS diameters wide): cell
crossings on straight and parabolic flights, the same collisions as the all-pairs loop,
no collision missed across the period's seam, energy and the block's momentum accounted
for, the same bits every time and after a resume, collapse detected, large scenes run."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_eventdriven_run import (
    assert_block_momentum_balance,
    assert_energy_conserved,
    assert_never_overlaps,
    assert_same_bits_and_resume,
    smallest_gap,
)
from test_storage import assert_same_run

from snoflo.solver import method_choice
from snoflo.solver.config import RunConfig
from snoflo.solver.eventdriven.cells import DOWN, LEFT, RIGHT, UP, crossing
from snoflo.solver.failures import SolverFailure
from snoflo.solver.run import Simulation
from snoflo.storage import atomic as atomic_module
from snoflo.storage.runner import resume_directory, run_to_directory


def wide_config(
    width: int = 8,
    rows: int = 4,
    cols: int = 6,
    load: float = 2000.0,
    speed: float = 10_000.0,
    seed: int = 0,
    duration: float = 0.02,
    intervals: int = 2,
    particles: dict | None = None,
    drive: dict | None = None,
) -> RunConfig:
    return RunConfig.model_validate(
        {
            "scene": {"width": width, "rows": rows, "cols": cols, "jitter": 0.01},
            "particles": particles or {},
            "drive": {"overburden": load, "shear_speed_d_per_s": speed, **(drive or {})},
            "numerics": {"method": "event_driven"},
            "run": {"duration": duration, "interval": duration / intervals, "seed": seed},
        }
    )


class _Grid:
    def __init__(self, cw: float, ch: float):
        self.cw, self.ch = cw, ch


def test_crossing_times_are_where_the_flight_meets_the_cell_edge():
    """For generated straight and parabolic flights from inside a cell, the predicted
    crossing lies on the edge it names, and the flight stays inside the cell before it
    (checked at 200 earlier times)."""
    rng = np.random.default_rng(7)
    cw, ch, period = 1.3e-3, 1.1e-3, 13e-3
    grid = _Grid(cw, ch)
    checked = 0
    for _ in range(2000):
        cx, cy = int(rng.integers(0, 10)), int(rng.integers(1, 8))
        x = (cx + rng.uniform(0.01, 0.99)) * cw
        y = (cy + rng.uniform(0.01, 0.99)) * ch
        vx, vy = rng.normal(0.0, 5.0, 2)
        g = float(rng.choice([0.0, 9.81, 5e3]))
        t, direction = crossing.py_func(x, y, vx, vy, cx, cy, grid, g, period)
        assert math.isfinite(t) and t > 0.0
        xt, yt = x + vx * t, y + (vy - 0.5 * g * t) * t
        edge = {
            RIGHT: ((cx + 1) * cw, xt),
            LEFT: (cx * cw, xt),
            UP: ((cy + 1) * ch, yt),
            DOWN: (cy * ch, yt),
        }[direction]
        assert edge[1] == pytest.approx(edge[0], rel=1e-9, abs=1e-15)
        for s in np.linspace(0.0, t, 200, endpoint=False):
            xs, ys = x + vx * s, y + (vy - 0.5 * g * s) * s
            assert cx * cw - 1e-15 <= xs <= (cx + 1) * cw + 1e-15
            assert cy * ch - 1e-15 <= ys <= (cy + 1) * ch + 1e-15
        checked += 1
    assert checked == 2000


def test_wide_scenes_use_cells_and_the_thesis_scene_all_pairs():
    assert method_choice.uses_cells(wide_config(width=method_choice.MIN_CELL_COLUMNS, cols=4))
    assert not method_choice.uses_cells(wide_config(width=4, rows=3, cols=3))
    assert Simulation(wide_config()).events.grid is not None


def test_cells_make_the_collisions_of_the_all_pairs_loop(monkeypatch):
    """The same scene in cells and over all pairs: the same number of collisions and the
    same positions to round-off over the first tens of collisions (later the flow's chaos
    parts the rounding of the two orders of work)."""
    cells = Simulation(wide_config(duration=0.002, intervals=1))
    monkeypatch.setattr(method_choice, "MIN_CELL_COLUMNS", 10**9)
    pairs = Simulation(wide_config(duration=0.002, intervals=1))
    assert cells.events.grid is not None and pairs.events.grid is None
    cells.run()
    pairs.run()
    collisions = int(cells.state.guard[0]["collisions"])
    assert collisions == int(pairs.state.guard[0]["collisions"]) > 10
    d, period = cells.params.d, cells.params.period
    dx = cells.state.pos - pairs.state.pos
    dx[:, 0] -= period * np.round(dx[:, 0] / period)
    assert np.abs(dx).max() < 1e-9 * d
    assert np.abs(cells.state.vel - pairs.state.vel).max() < 1e-9 * cells.config.shear_speed
    assert abs(cells.state.top[0]["y"] - pairs.state.top[0]["y"]) < 1e-9 * d


@pytest.mark.parametrize(
    "width, rows, cols, load, speed, gravity_on_disks, seed",
    [
        (6, 4, 5, 2000.0, 10_000.0, False, 0),
        (6, 4, 5, 2000.0, 10_000.0, True, 1),
        (12, 6, 10, 4905.0, 10_000.0, False, 2),
        (8, 4, 6, 2000.0, 7000.0, True, 3),
    ],
)
def test_no_pair_ever_overlaps_in_cells(width, rows, cols, load, speed, gravity_on_disks, seed):
    """Looked at every 50 us, no two bodies of a run in cells ever overlap, across the
    period's seam, on straight and on parabolic flights."""
    config = wide_config(
        width, rows, cols, load, speed, seed, drive={"gravity_on_disks": gravity_on_disks}
    )
    assert_never_overlaps(config)


@pytest.mark.parametrize("gravity_on_disks", [False, True])
def test_elastic_run_in_cells_conserves_energy(gravity_on_disks):
    """With e = 1 the drive's and gravity's work is the disks' gain of kinetic energy."""
    config = wide_config(
        duration=0.004, particles={"restitution": 1.0}, drive={"gravity_on_disks": gravity_on_disks}
    )
    assert_energy_conserved(config)


def test_block_momentum_balance_in_cells():
    """The load residual of an interval is the block's change of vertical speed over g T."""
    assert_block_momentum_balance(wide_config(duration=0.02, intervals=4))


def test_cells_same_config_same_bits_and_resume():
    """Two runs agree bit for bit, and so does one resumed at an inner boundary (grid and
    calendar are rebuilt from the state there)."""
    assert_same_bits_and_resume(wide_config(duration=0.02, intervals=4))


def test_collapse_in_cells_stops_the_run():
    """Under 40 kPa sheared at 500 d/s the guard stops a run in cells too."""
    config = wide_config(load=40_000.0, speed=500.0, duration=0.05, intervals=1)
    with pytest.raises(SolverFailure) as failed:
        Simulation(config).run()
    assert failed.value.cause in ("forced_elastic", "collision_rate")
    assert "inelastic collapse" in str(failed.value)


def test_a_scene_beyond_the_all_pairs_limit_runs_in_cells():
    """2000 free disks, twice what the all-pairs loop takes: the run holds (no overlap at
    its end, the load carried) and its collisions are many per disk."""
    config = wide_config(width=220, rows=10, cols=200, duration=0.004, intervals=1)
    assert config.n_free > method_choice.MAX_EVENT_DRIVEN_DISKS
    sim = Simulation(config)
    sim.run()
    assert sim.state.guard[0]["collisions"] > 10 * config.n_free
    assert smallest_gap(sim) > -1e-9


def test_hard_disks_in_cells_list_no_pairs_and_hand_over_to_soft_ones():
    """A scene in cells keeps no pair list; with auto, a run its guard stops goes on with
    soft disks, whose Verlet list grows from nothing, and says so."""
    data = wide_config(load=1000.0, duration=0.04, intervals=4).model_dump(mode="json")
    data["numerics"].update({"method": "auto", "max_elastic_fraction": 0.01})
    config = RunConfig.model_validate(data)
    assert config.starts_event_driven
    sim = Simulation(config)
    assert len(sim.state.pair_i) == 0
    record = sim.run()
    assert record.handover is not None and record.handover["cause"] == "forced_elastic"
    assert not sim.state.event_driven and sim.state.n_pairs > 0
    shares = [iv["measurements"]["event_driven_fraction"] for iv in record.intervals]
    assert shares[-1] == 0.0 and 0.0 < max(shares)
    for iv in record.intervals:
        row = iv["measurements"]
        if row["t_start"] >= record.handover["time"]:
            assert row["steps"] > 0 and math.isfinite(row["contact_time_fraction"])


def test_a_run_in_cells_killed_in_a_checkpoint_write_resumes_to_the_same_bits(
    tmp_path, monkeypatch
):
    """Through the run directory: killed while writing its third checkpoint, a run in cells
    resumes from the second (its empty pair list and all, read back from HDF5) and ends as
    the uninterrupted run does."""
    data = wide_config(duration=0.01, intervals=2).model_dump(mode="json")
    data["run"]["checkpoint_every"] = 0.002
    config = RunConfig.model_validate(data)
    calls = {"n": 0}
    real_replace = atomic_module.os.replace

    def dying_replace(src, dst):
        if "ckpt-" in str(dst):
            calls["n"] += 1
            if calls["n"] == 3:
                raise KeyboardInterrupt("killed between fsync and rename")
        return real_replace(src, dst)

    monkeypatch.setattr(atomic_module.os, "replace", dying_replace)
    with pytest.raises(KeyboardInterrupt):
        run_to_directory(config, tmp_path / "killed")
    monkeypatch.setattr(atomic_module.os, "replace", real_replace)
    resume_directory(tmp_path / "killed")
    run_to_directory(config, tmp_path / "whole")
    assert_same_run(tmp_path / "killed", tmp_path / "whole")
