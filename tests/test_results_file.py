"""The appendable results file: rows in place, a committed counter, crash safety."""

import random
import signal
import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest

from snoflo.solver.outputs import PROFILES
from snoflo.storage.results import INTERVAL_COLUMNS, ResultsFile, read_results

BINS = 7
Y_D = (np.arange(BINS) + 0.5) * 0.25


def row(k: int) -> dict:
    """A recognisable interval row: every value a function of k."""
    out = {c: float(k) + j / 100 for j, c in enumerate(INTERVAL_COLUMNS)}
    out["steps"], out["jumps"], out["kernel_version"] = 1000 * k, k, 1 + k % 3  # the integers
    return out


def profile(k: int) -> dict:
    return {"y_d": Y_D, **{n: np.full(BINS, k + j / 10) for j, n in enumerate(PROFILES)}}


def meta(status="running", config_hash="h"):
    return {
        "config": {"run": {"warmup_intervals": 0}},
        "config_hash": config_hash,
        "version": "test",
        "status": status,
        "error": "",
        "wall_time": 0.0,
    }


def test_appends_count_rows_and_keep_the_file_layout(tmp_path):
    res = ResultsFile(tmp_path, meta(), 50, Y_D, [], [])
    size = (tmp_path / "results.h5").stat().st_size
    for k in range(20):
        res.append(row(k), profile(k), wall_time=k)
    # every byte was allocated at creation: appends change no HDF5 structure
    assert (tmp_path / "results.h5").stat().st_size == size
    got = read_results(tmp_path)
    assert [r["t_start"] for r in got["intervals"]] == [float(k) for k in range(20)]
    assert got["intervals"][7] == row(7)
    assert got["profiles"]["solid_fraction"].shape == (20, BINS)
    with h5py.File(tmp_path / "results.h5") as f:  # a plain reader sees the unwritten rows as NaN
        assert f.attrs["committed_intervals"] == 20 and np.isnan(f["intervals/stress_ratio"][20])
    res.finish("completed", "", 3.0)
    with h5py.File(tmp_path / "results.h5") as f:
        assert len(f["intervals/stress_ratio"]) == 20 and f.attrs["status"] == "completed"
        assert f["intervals/jumps"][19] == 19 and f.attrs["wall_time"] == 3.0


def test_reopening_trims_or_completes_rows_to_the_checkpoint(tmp_path):
    res = ResultsFile(tmp_path, meta(), 10, Y_D, [], [])
    for k in range(6):
        res.append(row(k), profile(k), wall_time=k)
    # a checkpoint older than the file's rows (newest one damaged): the extra rows are uncounted
    ResultsFile(
        tmp_path, meta(), 10, Y_D, [row(k) for k in range(4)], [profile(k) for k in range(4)]
    )
    assert len(read_results(tmp_path)["intervals"]) == 4
    # a checkpoint ahead of the file (killed between the two writes): the missing rows are added
    ResultsFile(
        tmp_path, meta(), 10, Y_D, [row(k) for k in range(8)], [profile(k) for k in range(8)]
    )
    got = read_results(tmp_path)
    assert [r["steps"] for r in got["intervals"]] == [1000 * k for k in range(8)]
    # another config or another capacity: made anew from the record
    ResultsFile(tmp_path, meta(config_hash="other"), 12, Y_D, [row(0)], [profile(0)])
    with h5py.File(tmp_path / "results.h5") as f:
        assert f.attrs["intervals_capacity"] == 12 and f.attrs["config_hash"] == "other"
        assert f.attrs["committed_intervals"] == 1


WRITER = textwrap.dedent("""
    import sys
    sys.path.insert(0, {tests!r})
    from test_results_file import ResultsFile, Y_D, meta, profile, row
    res = ResultsFile({dir!r}, meta(), 400, Y_D, [], [])
    for k in range(400):
        res.append(row(k), profile(k), wall_time=k)
        print(k + 1, flush=True)
""")


@pytest.mark.slow
def test_a_writer_killed_mid_append_leaves_every_committed_row(tmp_path):
    rng = random.Random(20261215)
    tests = str(__import__("pathlib").Path(__file__).parent)
    for trial in range(12):
        run_dir = tmp_path / f"t{trial}"
        run_dir.mkdir()
        proc = subprocess.Popen(
            [sys.executable, "-c", WRITER.format(tests=tests, dir=str(run_dir))],
            stdout=subprocess.PIPE,
            text=True,
        )
        wanted = rng.randint(1, 300)
        acknowledged = 0
        for line in proc.stdout:
            acknowledged = int(line)
            if acknowledged >= wanted:
                break
        # the kill lands somewhere inside the next appends
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        got = read_results(run_dir)  # opens with plain h5py, no repair
        n = len(got["intervals"])
        assert n >= acknowledged, (trial, n, acknowledged)
        assert got["intervals"] == [row(k) for k in range(n)]
        np.testing.assert_array_equal(
            got["profiles"]["mean_vx"], np.array([profile(k)["mean_vx"] for k in range(n)])
        )


@pytest.mark.parametrize("status", ["completed", "failed"])
def test_a_finished_file_is_made_anew_when_the_run_goes_on(tmp_path, status):
    res = ResultsFile(tmp_path, meta(), 4, Y_D, [], [])
    res.append(row(0), profile(0), wall_time=1.0)
    res.finish(status, "why" if status == "failed" else "", 1.0)
    again = ResultsFile(tmp_path, meta(), 4, Y_D, [row(0)], [profile(0)])
    again.append(row(1), profile(1), wall_time=2.0)
    got = read_results(tmp_path)
    assert got["meta"]["status"] == "running" and len(got["intervals"]) == 2
    assert not got["meta"]["error"]
