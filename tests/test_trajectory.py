"""H5MD snapshots that other tools open with their defaults: units, the walls, two readers."""

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import thesis

from snoflo.solver.geometry import wall_position
from snoflo.storage.checkpoint import load_latest
from snoflo.storage.runner import resume_directory, run_to_directory
from snoflo.storage.trajectory import NM_PER_M, wall_positions

FIXTURES = Path(__file__).parent / "data"
RUN = {"duration": 0.2, "interval": 0.1, "checkpoint_every": 0.05, "snapshot_every": 0.05}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("snapshots")
    run_to_directory(thesis(drive={"overburden": 15000}, run=RUN), out)
    return out


def test_mdanalysis_defaults_convert_every_unit(run_dir):
    """MDAnalysis with its defaults (units converted): Å, Å/ps and ps."""
    import MDAnalysis as mda

    u = mda.Universe.empty(9, trajectory=False)
    u.load_new(str(run_dir / "trajectory.h5"), format="H5MD")
    with h5py.File(run_dir / "trajectory.h5") as f:
        pos_nm = f["particles/disks/position/value"][()]
        vel = f["particles/disks/velocity/value"][()]
        time = f["particles/disks/position/time"][()]
        edges_nm = f["particles/disks/box/edges/value"][()]
    assert len(u.trajectory) == 5 and np.allclose(time, [0, 0.05, 0.1, 0.15, 0.2])
    for k, ts in enumerate(u.trajectory):
        np.testing.assert_allclose(ts.positions, pos_nm[k] * 10, rtol=1e-6)  # nm -> Å
        np.testing.assert_allclose(ts.velocities, vel[k] * 0.01, rtol=1e-6)  # m/s -> Å/ps
        np.testing.assert_allclose(ts.dimensions[:3], edges_nm[k] * 10, rtol=1e-6)
        assert ts.time == pytest.approx(time[k] * 1e12)  # s -> ps
    final = load_latest(run_dir).state
    np.testing.assert_allclose(u.trajectory[-1].positions[:, :2], final.pos * 1e10, rtol=1e-6)
    assert u.trajectory[-1].dimensions[0] == pytest.approx(0.004 * 1e10)


def test_a_second_reader_finds_what_was_written(run_dir):
    """pyh5md, an H5MD library of its own, reads positions, velocities, box, time, species."""
    import pyh5md

    final = load_latest(run_dir).state
    with pyh5md.File(str(run_dir / "trajectory.h5"), "r") as f:
        disks = f.particles_group("disks")
        position = pyh5md.element(disks, "position")
        velocity = pyh5md.element(disks, "velocity")
        edges = pyh5md.element(disks["box"], "edges")
        assert position.value.attrs["unit"] == "nm" and position.time.attrs["unit"] == "s"
        assert velocity.value.attrs["unit"] == "nm ns-1"
        np.testing.assert_allclose(position.value[-1][:, :2] / NM_PER_M, final.pos, rtol=1e-15)
        np.testing.assert_array_equal(velocity.value[-1][:, :2], final.vel)
        np.testing.assert_allclose(edges.value[-1] / NM_PER_M, [0.004, final.top[0]["y"], 1e-3])
        assert position.time[-1] == pytest.approx(0.2) and list(position.step) == sorted(
            position.step
        )
        walls = f.particles_group("walls")
        assert list(pyh5md.element(walls, "species")[()]) == [1] * 4 + [2] * 4
        assert list(pyh5md.element(disks, "species")[()]) == [0] * 9


def test_the_walls_are_where_the_solver_puts_them(run_dir):
    final = load_latest(run_dir).state
    top = final.top[0]
    with h5py.File(run_dir / "trajectory.h5") as f:
        walls = f["particles/walls/position/value"][-1] / NM_PER_M
        top_x = f["observables/top_x/value"][-1] / NM_PER_M
        top_y = f["observables/top_y/value"][-1] / NM_PER_M
        wall_vel = f["particles/walls/velocity/value"][-1]
        assert f["particles/walls/box/edges"] == f["particles/disks/box/edges"]
    assert top_x == pytest.approx(top["x"], rel=1e-15) and top_y == pytest.approx(top["y"])
    d, period = 1e-3, 4e-3
    for w in range(8):  # the kernels' own wall geometry, compiled
        x, y = wall_position(w, 4, d, period, 0.0, top["x"], top["y"])
        np.testing.assert_allclose(walls[w, :2], (x, y), rtol=1e-12, atol=1e-18)
    assert np.all(walls[:4, 1] == 0) and np.all(walls[4:, 1] == pytest.approx(top["y"]))
    np.testing.assert_allclose(wall_vel[4:, :2], np.tile([5.0, top["vy"]], (4, 1)))
    assert np.all(wall_vel[:4] == 0)
    np.testing.assert_allclose(wall_positions(4, d, period, 0.0, (0.0, 0.0))[:4, 0],
                               [0.5e-3, 1.5e-3, 2.5e-3, 3.5e-3])  # fmt: skip


def test_a_0_1_trajectory_opens_as_before_and_resumes_converted(tmp_path):
    """Layout 1 (0.1.x: metres, no units, free disks only) opens in MDAnalysis without unit
    conversion; extending its run converts the old frames (top-row x unknown: NaN)."""
    import MDAnalysis as mda

    old = tmp_path / "old"
    shutil.copytree(FIXTURES / "v0.1-snapshots", old)
    with h5py.File(old / "trajectory.h5") as f:
        assert "unit" not in f["particles/disks/position/value"].attrs
        before = f["particles/disks/position/value"][()]
    u = mda.Universe.empty(9, trajectory=False)
    u.load_new(str(old / "trajectory.h5"), format="H5MD", convert_units=False)
    np.testing.assert_allclose(u.trajectory[-1].positions, before[-1], rtol=1e-6)
    u.trajectory.close()
    resume_directory(old, duration=0.3)
    ref = tmp_path / "ref"
    run_to_directory(thesis(drive={"overburden": 15000}, run={**RUN, "duration": 0.3}), ref)
    with h5py.File(old / "trajectory.h5") as fo, h5py.File(ref / "trajectory.h5") as fr:
        assert fo["snoflo"].attrs["layout"] == 2
        pos, ref_pos = (
            fo["particles/disks/position/value"][()],
            fr["particles/disks/position/value"][()],
        )
        assert len(pos) == len(ref_pos) == 7
        np.testing.assert_allclose(pos[:5], before * NM_PER_M, rtol=1e-15)
        np.testing.assert_array_equal(pos[5:], ref_pos[5:])  # written by this version
        np.testing.assert_allclose(pos[:5], ref_pos[:5], rtol=1e-15)
        walls = fo["particles/walls/position/value"][()]
        assert np.isnan(walls[:5, 4:, 0]).all() and not np.isnan(walls[5:]).any()
        floor = fr["particles/walls/position/value"][:5, :4]
        np.testing.assert_allclose(walls[:5, :4], floor, rtol=1e-15, atol=1e-9)
    converted = mda.Universe.empty(9, trajectory=False)
    converted.load_new(str(old / "trajectory.h5"), format="H5MD")  # units now: converted
    np.testing.assert_allclose(converted.trajectory[0].positions, before[0] * 1e10, rtol=1e-6)


POLY = {"scene": {"polydispersity": 0.2, "width": 8, "rows": 4, "cols": 6},
        "drive": {"overburden": 15000}}  # fmt: skip


@pytest.mark.slow
def test_a_polydisperse_runs_snapshots_carry_the_diameters(run_dir, tmp_path):
    """The diameters, fixed in time, beside the species; read by h5py, pyh5md and the
    renderer; kept through a resume; absent when the disks are all of one size."""
    import MDAnalysis as mda
    import pyh5md

    from snoflo.service.render import draw, read_frame
    from snoflo.solver.state import initial_radii

    config = thesis(**POLY, run=RUN)
    out = tmp_path / "poly"
    run_to_directory(config.with_duration(0.1), out)
    resume_directory(out, duration=0.2)  # the file is rebuilt from its checkpoint's frames
    want = 2.0 * initial_radii(config)
    assert want.std() > 0.05 * config.particles.diameter
    with h5py.File(out / "trajectory.h5") as f:
        stored = f["particles/disks/diameter"]
        assert stored.attrs["unit"] == "nm" and stored.shape == (config.n_free,)
        np.testing.assert_allclose(stored[()] / NM_PER_M, want, rtol=1e-15)
        assert f["particles/disks/position/value"].shape[0] == 5
    with pyh5md.File(str(out / "trajectory.h5"), "r") as f:
        fixed = pyh5md.element(f.particles_group("disks"), "diameter")
        np.testing.assert_allclose(fixed[()] / NM_PER_M, want, rtol=1e-15)
    u = mda.Universe.empty(config.n_free, trajectory=False)
    u.load_new(str(out / "trajectory.h5"), format="H5MD")  # still opens with the defaults
    assert len(u.trajectory) == 5
    u.trajectory.close()
    frame = read_frame(out, -1)
    np.testing.assert_allclose(frame.diameters, want, rtol=1e-15)
    fig, _ = draw(frame, "none", None)
    drawn = next(c for c in fig.axes[0].collections if c.get_gid() == "free-disks")
    np.testing.assert_allclose(drawn.get_widths()[: config.n_free], want, rtol=1e-12)
    with h5py.File(run_dir / "trajectory.h5") as f:
        assert "particles/disks/diameter" not in f
