"""Partitioned force evaluation: the same bits on any thread count, a resume equal to the
uninterrupted run, and only rounding-level differences from one partition."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import thesis

from snoflo.solver import RunConfig, Simulation

ROOT = Path(__file__).resolve().parents[1]
#: 3 partitions over a 40-disk cell with a shear flow: spills cross both boundaries
SCENE = {"width": 10, "rows": 4, "cols": 10, "jitter": 0.02}


def partitioned(parts):
    return thesis(
        scene=SCENE,
        drive={"overburden": 15000},
        numerics={"partitions": parts},
        run={"duration": 0.004, "interval": 0.004, "checkpoint_every": 0.002},
    )


THREAD_RUN = """
import json, sys
import numba
from snoflo.solver import RunConfig, Simulation
config = RunConfig.model_validate_json(sys.argv[1])
sim = Simulation(config)
sim.run()
print(json.dumps({"threads": numba.get_num_threads(),
                  "state": [a.tobytes().hex() for a in sim.state.arrays().values()],
                  "measurements": sim.record.intervals[0]["measurements"]}))
"""


def run_on_threads(config, threads):
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    done = subprocess.run(
        [sys.executable, "-c", THREAD_RUN, config.model_dump_json()],
        env=env,
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout)


@pytest.mark.slow
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_one_and_two_threads_give_the_same_bits():
    config = partitioned(3)
    one, two = run_on_threads(config, 1), run_on_threads(config, 2)
    assert (one["threads"], two["threads"]) == (1, 2)
    assert one["measurements"]["contact_time_fraction"] > 0.5  # contacts were evaluated
    assert one["state"] == two["state"]
    assert one["measurements"] == two["measurements"]


def test_partitioned_resume_equals_the_uninterrupted_run():
    config = partitioned(3)
    whole = Simulation(config)
    whole.run()
    first = Simulation(config)
    first.advance_to(0.002)  # the checkpoint boundary
    resumed = Simulation(config, state=first.state.copy(), record=first.record)
    resumed.run()
    (got,), (want,) = resumed.record.intervals, whole.record.intervals
    assert got["measurements"] == want["measurements"]
    for name, profile in want["profiles"].items():
        assert np.array_equal(got["profiles"][name], profile, equal_nan=True), name
    for name, a, b in zip(whole.state._fields, whole.state, resumed.state, strict=True):
        assert np.array_equal(a, b), name


def test_partitions_change_only_the_rounding():
    one, three = Simulation(partitioned(1)), Simulation(partitioned(3))
    for sim in (one, three):
        sim.advance_to(2e-5)  # 200 steps: too short for rounding differences to grow
    assert one.state.counters[0]["steps"] == three.state.counters[0]["steps"] == 200
    d = one.config.particles.diameter
    # a scene of several parts renumbers its disks (solver.ordering): compare them by id
    pos, vel = three.state.by_id(three.state.pos), three.state.by_id(three.state.vel)
    np.testing.assert_allclose(pos, one.state.pos, rtol=0, atol=1e-12 * d)
    np.testing.assert_allclose(vel, one.state.vel, rtol=1e-9, atol=1e-12)


def test_default_partitions_follow_the_scene():
    small = RunConfig.model_validate({"scene": {"width": 100, "rows": 10, "cols": 100}})
    large = RunConfig.model_validate({"scene": {"width": 3000, "rows": 10, "cols": 3000}})
    assert (small.partitions, large.partitions) == (1, 2)
    with pytest.raises(ValueError, match="numerics.partitions = 10 exceeds the 9 free disks"):
        RunConfig.model_validate({"numerics": {"partitions": 10}})
