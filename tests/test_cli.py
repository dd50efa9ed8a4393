"""The command line, run as a user runs it."""

import json
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

from snoflo.service.cli import main
from snoflo.solver.outputs import MEASUREMENTS

ROOT = Path(__file__).resolve().parents[1]


def snoflo(*args):
    """The installed command line, run from a folder outside the repository (so that the
    repository's own top-level folders cannot stand in for the installed package)."""
    return subprocess.run(
        [sys.executable, "-m", "snoflo.service.cli", *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=Path(sys.executable).parent,
    )


@pytest.fixture
def short_config(tmp_path):
    path = tmp_path / "short.toml"
    path.write_text("[drive]\noverburden = 15000\n[run]\nduration = 0.01\ninterval = 0.005\n")
    return path


def test_run_writes_results_and_summary_formats(short_config, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(short_config), "--out", str(out), "--quiet"]) == 0
    assert "stress_ratio" in capsys.readouterr().out
    with h5py.File(out / "results.h5") as f:
        assert f.attrs["status"] == "completed"
        assert len(f["intervals/stress_ratio"]) == 2
        assert f["profiles/solid_fraction"].shape[0] == 2
    assert main(["summary", str(out), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) >= {"config", "intervals", "mean", "uncertainty"}
    assert doc["config"]["drive"]["overburden"] == 15000
    assert set(doc["intervals"][0]) == {"t_start", "t_end", *MEASUREMENTS}
    assert doc["mean"]["stress_ratio"] == pytest.approx(
        sum(r["stress_ratio"] for r in doc["intervals"]) / 2
    )
    assert main(["summary", str(out), "--format", "csv"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("row,t_start,t_end,stress_ratio") and len(lines) == 5


def test_bad_config_exits_2_naming_the_field(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"particles": {"mass": -1}}')
    result = snoflo("run", str(bad), "--out", str(tmp_path / "x"))
    assert result.returncode == 2
    assert (
        "particles.mass: Input should be greater than or equal to 0.000000000000000001"
        in result.stderr
    )


@pytest.mark.slow
def test_failed_run_exits_3(tmp_path):
    cfg = tmp_path / "fly.toml"
    cfg.write_text("[drive]\noverburden = 0.01\n[run]\nduration = 0.05\ninterval = 0.05\n")
    result = snoflo("run", str(cfg), "--out", str(tmp_path / "r"), "--quiet")
    assert result.returncode == 3 and "top block flew off" in result.stderr
    assert "status: failed" in snoflo("summary", str(tmp_path / "r")).stdout


def test_collide_and_calibrate_json(capsys):
    assert main(["collide", "--restitution", "0.7", "--speed", "2", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert set(r) >= {
        "restitution",
        "contact_time",
        "max_overlap",
        "analytic_restitution",
        "analytic_contact_time",
    }
    assert abs(r["restitution"] - 0.7) < 1e-3
    assert main(["calibrate", "--restitution", "0.7", "--integrator", "snoflo1988", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["k_ratio"] == pytest.approx(0.45, abs=0.003)


def test_collide_with_the_dashpot_takes_a_restitution_only(capsys):
    dashpot = ["collide", "--contact-law", "linear_dashpot", "--json"]
    assert main([*dashpot, "--restitution", "0.7"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["contact_time"] == pytest.approx(r["analytic_contact_time"], rel=0.02)
    assert main([*dashpot, "--k-unload", "100000"]) == 2
    assert "no unloading stiffness" in capsys.readouterr().err


@pytest.mark.slow
def test_the_readme_main_job_runs_the_thesis_sweep(tmp_path):
    """`snoflo demo` as the README runs it (shortened runs): the table-1 sweep through the
    service, the comparison with the thesis, the table and the plots."""
    out = tmp_path / "demo-output"
    done = snoflo("demo", "--duration", "0.02", "--workers", "2", "--out", str(out))
    assert done.returncode == 0, done.stderr[-3000:]
    thesis_rows = [
        line
        for line in (ROOT / "solver/data/thesis-table1.csv").read_text().splitlines()
        if line[:1].isdigit()
    ]
    table = (out / "table1.md").read_text().splitlines()
    assert len([line for line in table if line.startswith("| ")]) == len(thesis_rows) + 1
    assert "S/N" in done.stdout.splitlines()[0]
    n = len(thesis_rows)
    assert f"{n} runs in" in done.stderr and f"{{'completed': {n}}}" in done.stderr
    assert "\r" not in done.stderr  # to a pipe, progress comes in whole lines
    assert sorted(p.name for p in out.glob("table1_*.png"))
