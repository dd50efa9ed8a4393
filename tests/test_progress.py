"""Progress on stderr: a live bar on a terminal, whole lines now and then on a file or a pipe,
and a word about compiling the kernels when this machine has not compiled the run's kind."""

import io
import subprocess
import sys

import pytest

from snoflo.service import progress
from snoflo.service.progress import RunProgress, SweepProgress
from snoflo.solver import kinds
from snoflo.solver.config import RunConfig

CONFIG = RunConfig.model_validate({})


class Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def cached(monkeypatch):
    monkeypatch.setattr(kinds, "is_compiled", lambda kind: True)


def report(bar, n=2000, total=1.0):
    for k in range(n + 1):
        bar(total * k / n, 1000 * k, k // 10)
    bar.close()


def test_a_file_gets_whole_lines_not_redraws(cached):
    out = io.StringIO()
    report(RunProgress(CONFIG, 1.0, stream=out))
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
    report(RunProgress(CONFIG, 1.0, stream=out), n=50)
    lines = out.getvalue().splitlines()
    assert len(lines) == 51 and all(line.startswith("t = ") for line in lines)


def test_a_terminal_gets_a_bar_redrawn_in_place(cached):
    out = Terminal()
    report(RunProgress(CONFIG, 2.0, stream=out), n=5, total=2.0)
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
    monkeypatch.setattr(kinds, "is_compiled", lambda kind: False)
    out = io.StringIO()
    report(RunProgress(CONFIG, 1.0, stream=out), n=3)
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("compiling the solver's kernels for verlet runs")
    assert f"about {kinds.COMPILE_S['verlet']} s" in lines[0]
    assert lines[1].startswith("kernels compiled in ") and lines[2].startswith("t = ")


def test_an_auto_run_names_both_kinds_it_may_compile(monkeypatch):
    monkeypatch.setattr(kinds, "is_compiled", lambda kind: kind == "verlet")
    auto = RunConfig.model_validate(
        {"numerics": {"method": "auto"}, "drive": {"overburden": 2000, "shear_speed_d_per_s": 1e4}}
    )
    assert kinds.kinds_of(auto) == ["event-driven", "verlet"]
    stepped = RunConfig.model_validate({"numerics": {"dt": "auto"}})
    assert kinds.kinds_of(stepped) == ["verlet", "collision"]
    out = io.StringIO()
    progress.compile_notice(auto, out)
    assert "for event-driven runs" in out.getvalue()
    assert f"about {kinds.COMPILE_S['event-driven']} s" in out.getvalue()


def test_a_dashpot_run_is_a_kind_apart_with_its_own_collision():
    dashpot = {"numerics": {"contact_law": "linear_dashpot", "dt": "auto"}}
    config = RunConfig.model_validate(dashpot)
    assert kinds.kinds_of(config) == ["verlet-dashpot", "collision-dashpot"]
    threaded = RunConfig.model_validate({**dashpot, "numerics": {**dashpot["numerics"],
                                                                 "partitions": 2}})  # fmt: skip
    assert kinds.soft_kind(threaded) == "verlet-threaded-dashpot"
    # a copy is estimated as the kind it copies, and warm-up compiles the commonest two
    assert kinds.compile_estimate("verlet-threaded-dashpot") == kinds.COMPILE_S["verlet-threaded"]
    assert {"verlet-dashpot", "collision-dashpot"} <= set(kinds.ALL_KINDS)
    assert sorted(kinds.ORDER) == sorted(kinds.ALL_KINDS)


def test_a_frictional_run_is_a_kind_apart():
    rough = {"particles": {"friction": 0.4}, "numerics": {"contact_law": "linear_dashpot"}}
    config = RunConfig.model_validate(rough)
    assert kinds.kinds_of(config) == ["verlet-friction-dashpot"]
    threaded = RunConfig.model_validate({"particles": {"friction": 0.4},
                                         "numerics": {"partitions": 2}})  # fmt: skip
    assert kinds.soft_kind(threaded) == "verlet-threaded-friction"
    smooth = RunConfig.model_validate({"particles": {"friction": 0.0}})
    assert kinds.soft_kind(smooth) == "verlet"
    assert (
        kinds.compile_estimate("verlet-threaded-friction-dashpot")
        == kinds.COMPILE_S["verlet-threaded"]
    )
    assert "verlet-friction" in kinds.ALL_KINDS


def test_a_kind_is_marked_compiled_after_its_first_run_and_only_then(tmp_path, monkeypatch):
    from snoflo.solver.run import run_config

    monkeypatch.setattr(kinds, "_marker_dir", lambda: tmp_path)
    monkeypatch.setattr(kinds, "_marked", set())
    names = ("verlet", "snoflo1988", "event-driven", "collision")
    assert not any(kinds.is_compiled(k) for k in names)
    run_config(RunConfig.model_validate({"run": {"duration": 1e-4, "interval": 1e-4}}))
    assert [kinds.is_compiled(k) for k in names] == [True, False, False, False]
    # the markers are keyed by the package, Numba and the source: another key is not compiled
    (marker,) = tmp_path.iterdir()
    assert marker.name == f"verlet-{kinds._key()}"
    marker.rename(marker.with_name("verlet-0000000000000000"))
    assert not kinds.is_compiled("verlet")


def test_the_kinds_know_no_numba():
    check = "import sys; from snoflo.solver import kinds; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True,
                         timeout=60)  # fmt: skip
    assert out.stdout.split() == ["False"], out.stderr
