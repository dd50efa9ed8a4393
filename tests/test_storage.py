"""Checkpoints, crash safety and bit-exact resume of run directories."""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import thesis

from snoflo.solver import Simulation
from snoflo.solver.outputs import KERNEL_VERSION, UNRECORDED_KERNEL_VERSION
from snoflo.solver.state import SolverState
from snoflo.storage import atomic as atomic_module
from snoflo.storage import checkpoint as ckpt_module
from snoflo.storage.checkpoint import (
    CheckpointWarning,
    checkpoint_paths,
    load_latest,
    write_checkpoint,
)
from snoflo.storage.results import ResultsFile, read_results
from snoflo.storage.rundir import read_config
from snoflo.storage.runner import RunDirectoryError, resume_directory, run_to_directory

RUN = {"duration": 0.5, "interval": 0.1, "checkpoint_every": 0.01, "snapshot_every": 0.05}


def config(**run):
    return thesis(drive={"overburden": 15000}, run={**RUN, **run})


def final_state(run_dir):
    return load_latest(run_dir).state


#: measurements added after 0.1.x: the rows a 0.1 run computed do not have them
ADDED_SINCE_0_1 = (
    "collision_frequency",
    "elastic_collision_fraction",
    "load_residual",
    "event_driven_fraction",
)


def assert_same_run(a, b, added=(), computed_by=None):
    """Every measurement, profile, snapshot and final state array equal, bit for bit; of
    the measurements `added` since a's first rows were computed, the rows a lacks them in
    are passed over (the rows computed since must have them). `computed_by`: the kernel
    versions a's rows record, where older kernels of the same bits began it (b's rows are
    all of this version); the solid-fraction profile of rows before version 4 is the
    centres' count, which version 4 replaced by the disks' areas, and is passed over."""
    ra, rb = read_results(a), read_results(b)
    assert ra["meta"]["status"] == rb["meta"]["status"] == "completed"
    _same_rows(ra["intervals"], rb["intervals"], added, computed_by)
    versions = computed_by or [KERNEL_VERSION] * len(ra["intervals"])
    for name in ra["profiles"]:
        rows = [k for k, v in enumerate(versions) if name != "solid_fraction" or v >= 4]
        pa, pb = ra["profiles"][name], rb["profiles"][name]
        if name != "y_d":
            pa, pb = pa[rows], pb[rows]
        np.testing.assert_array_equal(pa, pb)
    _same_state(final_state(a), final_state(b))
    if (a / "trajectory.h5").exists():
        with h5py.File(a / "trajectory.h5") as fa, h5py.File(b / "trajectory.h5") as fb:
            pa = fa["particles/disks/position/value"][()]
            assert pa.shape[0] == fa["snoflo/committed_frames"][0] > 1
            np.testing.assert_array_equal(pa, fb["particles/disks/position/value"][()])


def _same_rows(rows_a, rows_b, added, computed_by):
    assert len(rows_a) == len(rows_b)
    if computed_by is not None:
        assert [row["kernel_version"] for row in rows_a] == computed_by
        assert {row["kernel_version"] for row in rows_b} == {KERNEL_VERSION}
    for x, y in zip(rows_a, rows_b, strict=True):
        assert x.keys() == y.keys()
        for key in x:  # bit for bit; an undefined value (NaN) in both counts as equal
            if (key in added and np.isnan(x[key])) or (key == "kernel_version" and computed_by):
                continue
            assert np.array_equal(x[key], y[key], equal_nan=True), key
    for key in added:  # the last interval was computed by this version
        assert np.array_equal(rows_a[-1][key], rows_b[-1][key], equal_nan=True)


def _same_state(sa, sb):
    live = int(sa.counters[0]["n_pairs"])  # a list's spare capacity is no part of the run
    for name, x in sa._asdict().items():
        y = getattr(sb, name)
        if name.startswith("pair_") and x is not None and y is not None:
            x, y = x[:live], y[:live]
        if x is not None and x.dtype.names:  # records: bit for bit, so NaN fields compare
            assert y is not None and x.dtype == y.dtype and x.tobytes() == y.tobytes(), name
        else:
            np.testing.assert_array_equal(x, y, err_msg=name)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    run_to_directory(config(), out)
    return out


@pytest.mark.parametrize(
    "extra",
    [{}, {"particles": {"friction": 0.4}, "scene": {"polydispersity": 0.2, "cols": 3, "width": 4}}],
    ids=["smooth", "rough-polydisperse"],
)
def test_every_state_array_round_trips(tmp_path, extra):
    sim = Simulation(thesis(**extra, run=RUN))
    sim.advance_to(0.012)
    sim.close_interval()
    sim.advance_to(0.015)
    config = sim.config
    meta = {"config": config.model_dump(mode="json"), "config_hash": config.content_hash(),
            "status": "running", "wall_time": 0.0}  # fmt: skip
    rows = [iv["measurements"] for iv in sim.record.intervals]
    profiles = [iv["profiles"] for iv in sim.record.intervals]
    # the checkpoint counts the interval; its row is the results file's
    ResultsFile(tmp_path, meta, 5, sim.record.intervals[0]["profiles"]["y_d"], rows, profiles)
    write_checkpoint(tmp_path, sim.state, sim.record, {"wall_time": 1.5, "tag": "x"})
    back = load_latest(tmp_path)
    assert back.state._fields == SolverState._fields
    for name, x in sim.state._asdict().items():
        y = getattr(back.state, name)
        assert x.dtype == y.dtype and x.shape == y.shape
        np.testing.assert_array_equal(x, y, err_msg=name)
    assert sim.state.has("omega") == bool(extra)
    assert back.record.interval_start == sim.record.interval_start
    assert back.record.start_energy == sim.record.start_energy
    got, want = back.record.intervals[0]["measurements"], sim.record.intervals[0]["measurements"]
    assert got.keys() == want.keys()
    assert all(np.array_equal(got[k], want[k], equal_nan=True) for k in want)
    assert back.meta["wall_time"] == 1.5 and back.meta["time"] == sim.time


@pytest.mark.slow
def test_only_two_checkpoints_are_kept(reference):
    assert len(checkpoint_paths(reference)) == 2


def _snoflo(*args):
    return subprocess.Popen(
        [sys.executable, "-m", "snoflo.service.cli", *args, "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def _kill_after_first_checkpoint(proc, run_dir, rng):
    deadline = time.time() + 120
    while not checkpoint_paths(run_dir) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.005)
    time.sleep(rng.uniform(0.0, 0.2))
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait()


@pytest.mark.slow
def test_sigkill_and_resume_equals_uninterrupted(reference, tmp_path):
    cfg = tmp_path / "run.json"
    cfg.write_text(config().model_dump_json())
    run_dir = tmp_path / "killed"
    rng = random.Random(20261213)
    first = _snoflo("run", str(cfg), "--out", str(run_dir))
    _kill_after_first_checkpoint(first, run_dir, rng)
    assert first.returncode == -signal.SIGKILL
    assert read_results(run_dir)["meta"]["status"] == "running"
    kills = 1
    while kills < 4:
        proc = _snoflo("resume", str(run_dir))
        _kill_after_first_checkpoint(proc, run_dir, rng)
        if proc.returncode == 0:
            break
        kills += 1
    final = _snoflo("resume", str(run_dir))
    assert final.wait() == 0, final.stderr.read().decode()
    assert_same_run(run_dir, reference)


def test_crash_inside_a_checkpoint_write_keeps_the_previous_one(tmp_path, monkeypatch):
    run_dir = tmp_path / "crash"
    cfg = config(duration=0.1, checkpoint_every=0.02)
    calls = {"n": 0}
    real_replace = os.replace

    def dying_replace(src, dst):
        if "ckpt-" in str(dst):
            calls["n"] += 1
            if calls["n"] == 3:  # the third checkpoint dies between fsync and rename
                raise KeyboardInterrupt("killed between fsync and rename")
        return real_replace(src, dst)

    monkeypatch.setattr(atomic_module.os, "replace", dying_replace)
    with pytest.raises(KeyboardInterrupt):
        run_to_directory(cfg, run_dir)
    monkeypatch.setattr(atomic_module.os, "replace", real_replace)
    assert [p.name for _, p in checkpoint_paths(run_dir)] == [
        "ckpt-00000002.h5",
        "ckpt-00000001.h5",
    ]
    assert not list(run_dir.glob(".ckpt-*.partial"))  # the writer removed its temporary file
    resume_directory(run_dir)
    ref = tmp_path / "ref"
    run_to_directory(cfg, ref)
    assert_same_run(run_dir, ref)


@pytest.mark.parametrize("damage", ["truncate", "flip"])
def test_corrupt_newest_checkpoint_falls_back_and_ends_identical(reference, tmp_path, damage):
    run_dir = tmp_path / damage
    sim_config = config()
    stop_at = {"n": 0}

    class Stop(Exception):
        pass

    real_write = ckpt_module.CheckpointWriter.write

    def write_then_stop(self, *args, **kw):
        path = real_write(self, *args, **kw)
        stop_at["n"] += 1
        if stop_at["n"] == 24:
            raise Stop
        return path

    ckpt_module.CheckpointWriter.write = write_then_stop
    try:
        with pytest.raises(Stop):
            run_to_directory(sim_config, run_dir)
    finally:
        ckpt_module.CheckpointWriter.write = real_write
    newest = checkpoint_paths(run_dir)[0][1]
    data = bytearray(newest.read_bytes())
    if damage == "truncate":
        data = data[: len(data) // 2]
    else:  # flip bytes inside the velocities: the file still opens, the checksum does not hold
        with h5py.File(newest) as f:
            start = f["state/vel"].id.get_offset()
        for k in range(start + 3, start + 60, 7):
            data[k] ^= 0xFF
    newest.write_bytes(bytes(data))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        resume_directory(run_dir)
    assert any(
        issubclass(w.category, CheckpointWarning) and newest.name in str(w.message) for w in caught
    )
    assert_same_run(run_dir, reference)


@pytest.mark.slow
def test_extending_a_finished_run_equals_the_longer_run(tmp_path):
    short, long_ = tmp_path / "short", tmp_path / "long"
    run_to_directory(config(duration=0.2), short)
    resume_directory(short, duration=0.4)
    run_to_directory(config(duration=0.4), long_)
    assert_same_run(short, long_)
    assert read_results(short)["meta"]["config"]["run"]["duration"] == 0.4


#: run directories written by SNOFLO 0.1.x (checkpoint format 1, 0.2 s of a 0.1 s-interval run
#: with checkpoints every 0.05 s); v0.1.0-modern as 0.1.0 wrote it: no numerics.partitions
#: in config.json and int64 pair ids in the checkpoint
FIXTURES = Path(__file__).parent / "data"


@pytest.mark.parametrize("name", ["v0.1-modern", "v0.1-faithful", "v0.1.0-modern"])
def test_a_run_directory_of_0_1_extends_bit_for_bit(name, tmp_path):
    old, ref = tmp_path / "old", tmp_path / "ref"
    shutil.copytree(FIXTURES / name, old)
    with h5py.File(checkpoint_paths(old)[0][1]) as f:
        assert json.loads(f.attrs["meta"])["format"] == "snoflo-checkpoint-1"
    begun = len(read_results(old)["intervals"])
    resume_directory(old, duration=0.4)
    config = read_config(old)
    assert config.run.duration == 0.4
    run_to_directory(config, ref)
    # the soft kernels of 0.1 and of this version compute the same trajectory: the rows'
    # record of the version differs, and the solid-fraction profile's measure
    versions = [1] * begun + [KERNEL_VERSION] * (4 - begun)
    assert_same_run(old, ref, added=ADDED_SINCE_0_1, computed_by=versions)
    assert (
        json.loads(h5py.File(checkpoint_paths(old)[0][1]).attrs["meta"])["format"]
        == ckpt_module.FORMAT
    )


def test_a_checkpoint_is_as_large_at_the_fortieth_interval_as_at_the_first(tmp_path, monkeypatch):
    """The completed intervals are the results file's rows, not copied into every checkpoint
    (which made the run's total checkpoint cost quadratic in its intervals)."""
    sizes = []
    real = ckpt_module.CheckpointWriter.write

    def measured(self, *args, **kw):
        path = real(self, *args, **kw)
        sizes.append(path.stat().st_size)
        return path

    monkeypatch.setattr(ckpt_module.CheckpointWriter, "write", measured)
    run_to_directory(config(duration=0.04, interval=0.001, checkpoint_every=0.001,
                            snapshot_every=None), tmp_path / "run")  # fmt: skip
    assert len(sizes) == 40
    assert max(sizes) - min(sizes) < 100, sizes  # the meta's digits; a row is about 1 kB


def test_a_directory_of_checkpoint_format_2_extends_bit_for_bit(tmp_path):
    """Format 2 copied every completed interval into each checkpoint; its runs go on."""
    old, ref = tmp_path / "old", tmp_path / "ref"
    shutil.copytree(FIXTURES / "v0.4-checkpoint-2", old)
    with h5py.File(checkpoint_paths(old)[0][1]) as f:
        assert json.loads(f.attrs["meta"])["format"] == "snoflo-checkpoint-2"
    resume_directory(old, duration=0.4)
    run_to_directory(read_config(old), ref)
    assert_same_run(old, ref, computed_by=[3, 3, KERNEL_VERSION, KERNEL_VERSION])
    with h5py.File(checkpoint_paths(old)[0][1]) as f:
        assert json.loads(f.attrs["meta"])["format"] == ckpt_module.FORMAT
        assert "profiles" not in f  # the rows are the results file's now


@pytest.mark.slow
def test_a_checkpoint_counting_rows_the_results_file_lost_is_passed_over(tmp_path):
    """The newest checkpoint counts two intervals; a results file cut back to one row makes
    it unusable (named), and the run resumes from the older one and ends the same."""
    run_dir, ref = tmp_path / "run", tmp_path / "ref"
    cfg = config(duration=0.3, checkpoint_every=0.1)
    run_to_directory(cfg, ref)
    run_to_directory(cfg.with_duration(0.2), run_dir)
    with h5py.File(run_dir / "results.h5", "r+") as f:
        f.attrs["status"] = "running"
    paths = [p for _, p in checkpoint_paths(run_dir)]
    with h5py.File(paths[0]) as f:
        assert json.loads(json.loads(f.attrs["meta"])["record"])["intervals"] == 2
    with h5py.File(run_dir / "results.h5", "r+") as f:
        f.attrs.modify("committed_intervals", np.int64(1))
    with pytest.warns(CheckpointWarning, match=rf"{paths[0].name} \(CheckpointDamaged: it "
                      r"counts 2 intervals; results.h5 holds 1\)"):  # fmt: skip
        resume_directory(run_dir, duration=0.3)
    assert_same_run(run_dir, ref)


def test_a_bug_in_reading_a_checkpoint_is_raised_not_taken_for_damage(reference, monkeypatch):
    def broken(arrays):
        raise TypeError("a bug")

    monkeypatch.setattr(ckpt_module, "state_of_any_format", broken)
    with pytest.raises(TypeError, match="a bug"):
        load_latest(reference)


def test_a_results_file_without_a_column_of_this_version_is_made_anew(tmp_path):
    """A running results file of an older version lacks the columns added since (here the
    kernels' version): a resume writes the file anew from the checkpoint, with them."""
    run_dir = tmp_path / "run"
    run_to_directory(config(duration=0.2), run_dir)
    with h5py.File(run_dir / "results.h5", "r+") as f:
        del f["intervals/kernel_version"]
        f.attrs["status"] = "running"
    assert [row["kernel_version"] for row in read_results(run_dir)["intervals"]] == [1, 1]
    resume_directory(run_dir)  # the same config: only the file's columns keep it from reuse
    with h5py.File(run_dir / "results.h5") as f:
        # the rows are the file's: their version, which it did not record, stays unrecorded
        assert list(f["intervals/kernel_version"][()]) == [UNRECORDED_KERNEL_VERSION] * 2


def test_a_directory_refuses_a_second_run_and_another_config(reference, tmp_path):
    with pytest.raises(RunDirectoryError, match="already holds a run"):
        run_to_directory(config(), reference)
    with pytest.raises(RunDirectoryError, match="another config"):
        run_to_directory(thesis(run=RUN), reference, resume=True)


def test_partial_run_summary_shows_completed_intervals(tmp_path):
    from snoflo.service.cli import _render_summary

    run_dir = tmp_path / "partial"
    cfg = config()

    import snoflo.storage.results as results

    real = results.ResultsFile.append
    count = {"n": 0}

    def stop_after_two(self, *a, **k):
        real(self, *a, **k)
        count["n"] += 1
        if count["n"] == 2:  # two interval ends
            raise KeyboardInterrupt

    results.ResultsFile.append = stop_after_two
    try:
        with pytest.raises(KeyboardInterrupt):
            run_to_directory(cfg, run_dir)
    finally:
        results.ResultsFile.append = real
    text = _render_summary(run_dir, "table")
    assert "status: running" in text and "0.1-0.2 s" in text and "0.2-0.3 s" not in text


def test_h5md_snapshots_open_in_mdanalysis(reference):
    import MDAnalysis as mda

    u = mda.Universe.empty(9, trajectory=False)
    u.load_new(str(reference / "trajectory.h5"), format="H5MD", convert_units=False)
    assert len(u.trajectory) == 11  # t = 0 and every 0.05 s to 0.5 s
    with h5py.File(reference / "trajectory.h5") as f:
        pos = f["particles/disks/position/value"][()]
        edges = f["particles/disks/box/edges/value"][()]
    for k, ts in enumerate(u.trajectory):
        np.testing.assert_allclose(ts.positions, pos[k], rtol=1e-6)  # MDAnalysis keeps float32
        np.testing.assert_allclose(ts.dimensions[:3], edges[k], rtol=1e-6)
    assert np.all(pos[:, :, 2] == 0) and edges[0][0] == pytest.approx(4e6)  # 4 mm in nm
    np.testing.assert_allclose(pos[-1][:, :2], final_state(reference).pos * 1e9, rtol=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize("scene", [{}, {"width": 20, "rows": 10, "cols": 20}], ids=["9", "200"])
def test_the_output_estimate_is_near_the_files_a_run_writes(tmp_path, scene):
    """The admission check's bytes by file (service.api.convert) against a run's files: a
    hundred intervals and snapshots, the two checkpoints kept."""
    from snoflo.service.api.convert import CHECKPOINTS_KEPT, FILE_OVERHEAD_BYTES, output_bytes

    cfg = thesis(scene=scene, drive={"overburden": 15000},
                 run={**RUN, "duration": 0.01, "interval": 1e-4, "checkpoint_every": 1e-3,
                      "snapshot_every": 1e-4})  # fmt: skip
    run_to_directory(cfg, tmp_path / "run")
    written = {
        "results": (tmp_path / "run" / "results.h5").stat().st_size,
        "checkpoints": sum(p.stat().st_size for _, p in checkpoint_paths(tmp_path / "run")),
        "snapshots": (tmp_path / "run" / "trajectory.h5").stat().st_size,
    }
    files = {"results": 1, "checkpoints": CHECKPOINTS_KEPT, "snapshots": 1}
    for name, size in written.items():
        # an upper bound (it caps what a submission may write), off by at most half the
        # size and the fixed overhead it counts per HDF5 file
        est = output_bytes(cfg)[name]
        assert size <= est <= 1.5 * size + files[name] * FILE_OVERHEAD_BYTES, (name, est, size)
