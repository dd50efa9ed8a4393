"""Progress on stderr: a live bar on a terminal, whole lines now and then on a file or a pipe,
and a word about compiling the kernels when Numba's cache does not hold them."""

import io
import os
import subprocess
import sys

import pytest

from snoflo.service import progress
from snoflo.service.progress import RunProgress, SweepProgress


class Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def cached(monkeypatch):
    monkeypatch.setattr("snoflo.solver.warmup.kernels_cached", lambda integrator=None: True)


def report(bar, n=2000, total=1.0):
    for k in range(n + 1):
        bar(total * k / n, 1000 * k, k // 10)
    bar.close()


def test_a_file_gets_whole_lines_not_redraws(cached):
    out = io.StringIO()
    report(RunProgress(1.0, stream=out))
    text = out.getvalue()
    assert "\r" not in text and text.endswith("\n")
    lines = text.splitlines()
    # 2000 reports within far less than LINE_EVERY_S: the first and the last line only
    assert len(lines) == 2, lines
    assert lines[0].startswith("t = 0/1 s") and lines[-1].startswith("t = 1/1 s 100.0%")
    assert "steps/s" in lines[-1] and "200 jumps" in lines[-1]


def test_lines_come_every_so_often(cached, monkeypatch):
    monkeypatch.setattr(progress, "LINE_EVERY_S", 0.0)
    out = io.StringIO()
    report(RunProgress(1.0, stream=out), n=50)
    lines = out.getvalue().splitlines()
    assert len(lines) == 51 and all(line.startswith("t = ") for line in lines)


def test_a_terminal_gets_a_bar_redrawn_in_place(cached):
    out = Terminal()
    report(RunProgress(2.0, stream=out), n=5, total=2.0)
    text = out.getvalue()
    assert "\r" in text and text.count("\n") == 1  # one line, redrawn, ended at close
    assert "t = 2/2 s 100.0%" in text


def test_a_sweep_reports_its_counts(cached):
    out = io.StringIO()
    bar = SweepProgress(stream=out)
    bar(0.5, {"running": 2, "completed": 1})
    bar(1.0, {"completed": 3})
    bar.close()
    assert out.getvalue().splitlines()[-1].startswith("100.0%")
    assert "completed 3" in out.getvalue()


def test_the_first_run_says_it_compiles_and_how_long_it_took(monkeypatch):
    monkeypatch.setattr("snoflo.solver.warmup.kernels_cached", lambda integrator=None: False)
    out = io.StringIO()
    report(RunProgress(1.0, stream=out), n=3)
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("compiling the solver's kernels")
    assert f"about {progress.COLD_COMPILE_S} s" in lines[0]
    assert lines[1].startswith("kernels compiled in ") and lines[2].startswith("t = ")


def test_kernels_cached_tells_a_cold_cache_from_a_warm_one(tmp_path):
    from snoflo.solver.config import RunConfig
    from snoflo.solver.run import run_config
    from snoflo.solver.warmup import kernels_cached

    run_config(RunConfig.model_validate({"run": {"duration": 1e-4, "interval": 1e-4}}))
    # this run's loop (the default integrator's) is in the cache now
    assert kernels_cached("verlet") and kernels_cached()
    check = (
        "from snoflo.solver.warmup import kernels_cached; "
        "print(kernels_cached(), kernels_cached('verlet'), kernels_cached('snoflo1988'))"
    )
    cold = subprocess.run(
        [sys.executable, "-c", check],
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)},
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert cold.stdout.split() == ["False", "False", "False"], cold.stderr
