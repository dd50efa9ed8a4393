"""Pictures of the particle field: the drawn disks sit where the snapshot says."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import thesis
from PIL import Image

from snoflo.service.render import Frame, disk_colours, draw, film, periodic_images, read_frame
from snoflo.storage.runner import run_to_directory

D, L = 1e-3, 4e-3


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("pictures")
    run = {"duration": 0.01, "interval": 0.005, "snapshot_every": 0.001}
    run_to_directory(thesis(drive={"overburden": 40000}, run=run), out)
    return out


def drawn_circles(fig, ax, gid):
    """(centre x, centre y, diameter) [data units] of every circle of group `gid` in the
    figure's SVG, read back from the path coordinates."""
    import io

    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    svg = buf.getvalue()
    group = re.search(rf'<g id="{gid}">(.*?)</g>', svg, re.S).group(1)
    fig.set_dpi(72)  # SVG user units are points
    height = fig.get_figheight() * 72
    back = ax.transData.inverted()
    out = []
    for path in re.findall(r'<path d="([^"]+)"', group):
        xy = np.array(re.findall(r"(-?[\d.]+) (-?[\d.]+)", path), dtype=float)
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        centre = back.transform([[(lo[0] + hi[0]) / 2, height - (lo[1] + hi[1]) / 2]])[0]
        width = back.transform([[hi[0], 0]])[0][0] - back.transform([[lo[0], 0]])[0][0]
        out.append((*centre, width))
    return np.array(sorted(out))


def synthetic(pos):
    pos = np.asarray(pos, dtype=float)
    walls = np.vstack([[(w + 0.5) * D, 0.0] for w in range(4)]
                      + [[(w + 0.5) * D + 0.3 * D, 4.5 * D] for w in range(4)])  # fmt: skip
    return Frame(0, 1, 0.0, pos, np.zeros_like(pos), walls, L, 4.5 * D, D)


def test_drawn_disks_sit_where_the_snapshot_says(run_dir):
    frame = read_frame(run_dir, -1)
    fig, ax = draw(frame, "none")
    circles = drawn_circles(fig, ax, "free-disks")
    expected, _ = periodic_images(frame.pos, frame.period, 0.5 * frame.d)
    assert len(circles) == len(expected) >= 9
    want = np.array(sorted(map(tuple, expected)))
    np.testing.assert_allclose(circles[:, :2], want, atol=1e-3 * D)
    np.testing.assert_allclose(circles[:, 2], D, rtol=1e-3)  # true diameters


def test_disks_crossing_the_boundary_appear_at_both_sides():
    frame = synthetic([[0.2 * D, 2 * D], [L - 0.1 * D, 3 * D], [2 * D, 2 * D]])
    fig, ax = draw(frame, "none")
    xs = sorted(np.round(drawn_circles(fig, ax, "free-disks")[:, 0] / D, 3))
    assert xs == [-0.1, 0.2, 2.0, 3.9, 4.2]
    top = drawn_circles(fig, ax, "top-block")
    assert len(top) == 5 and np.allclose(top[:, 1], 4.5 * D, atol=1e-3 * D)  # + one image
    assert len(drawn_circles(fig, ax, "floor")) == 4


def test_colour_by_speed_is_relative_to_the_local_mean_flow():
    frame = synthetic([[1 * D, 2.2 * D], [3 * D, 2.4 * D], [2 * D, 3.5 * D]])
    frame = Frame(**{**frame.__dict__, "vel": np.array([[1.0, 0.0], [3.0, 0.0], [7.0, 2.0]])})
    np.testing.assert_allclose(disk_colours(frame, "speed"), [1.0, 1.0, 2.0])
    np.testing.assert_allclose(disk_colours(frame, "height"), [2.2, 2.4, 3.5])
    assert disk_colours(frame, "none") is None


def test_a_film_has_every_frame(run_dir, tmp_path):
    from matplotlib.animation import FFMpegWriter

    out = tmp_path / "run.gif"
    assert film(run_dir, out, fps=5, every=2) == ("pillow", out)
    with Image.open(out) as gif:
        assert gif.n_frames == 6  # snapshots at 0, 1, ..., 10 ms, every second one
    writer, path = film(run_dir, tmp_path / "run.mp4", every=5)
    if FFMpegWriter.isAvailable():
        assert (writer, path) == ("ffmpeg", tmp_path / "run.mp4")
    else:  # no ffmpeg: the film is a GIF beside the .mp4 asked for, and says so
        assert writer.startswith("pillow") and path == tmp_path / "run.gif" and path.exists()


@pytest.mark.slow
def test_render_cli_and_its_errors(run_dir, tmp_path):
    def snoflo(*args):
        return subprocess.run([sys.executable, "-m", "snoflo.service.cli", *args],
                              capture_output=True, text=True, cwd=tmp_path)  # fmt: skip

    done = snoflo("render", str(run_dir), "--every", "5", "--format", "svg", "--out",
                  str(tmp_path / "frames"))  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "frames").iterdir()) == [
        "frame-00000.svg",
        "frame-00005.svg",
        "frame-00010.svg",
    ]
    empty = tmp_path / "no-snapshots"
    run_to_directory(thesis(run={"duration": 0.002, "interval": 0.001}), empty)
    done = snoflo("render", str(empty))
    assert done.returncode == 2 and "has no snapshots" in done.stderr
    done = snoflo("film", str(run_dir), "-o", str(tmp_path / "run.avi"))  # neither .gif nor .mp4
    assert done.returncode == 2 and ".gif or .mp4" in done.stderr
    assert Path(tmp_path / "frames").is_dir()


def test_force_chain_widths_follow_the_forces():
    """Three contacts: free-free 1 N, free-free across the side 3 N (drawn at both sides),
    a disk on the floor 2 N; widths in the SVG are 4 pt x force / largest force."""
    import io

    frame = synthetic([[0.2 * D, 2 * D], [L - 0.7 * D, 2.1 * D], [1.1 * D, 2.0 * D],
                       [0.5 * D, 0.9 * D]])  # fmt: skip
    contacts = (np.array([0, 0, 3]), np.array([2, 1, 4]), np.array([1.0, 3.0, 2.0]))
    frame = Frame(**{**frame.__dict__, "contacts": contacts})
    fig, ax = draw(frame, "none", forces=True)
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    group = re.search(r'<g id="force-chains">(.*?)</g>', buf.getvalue(), re.S).group(1)
    widths = sorted(float(w) for w in re.findall(r"stroke-width: ([\d.]+)", group))
    assert widths == pytest.approx([4 / 3, 8 / 3, 4.0, 4.0])
    with pytest.raises(ValueError, match="no contact forces"):
        draw(synthetic([[D, D]]), forces=True)


def test_snapshots_store_the_contact_forces_of_the_state(run_dir):
    from snoflo.storage.checkpoint import load_latest

    state = load_latest(run_dir).state
    frame = read_frame(run_dir, -1)
    listed = slice(0, state.n_pairs)
    force = state.pair_hist["f"][listed]
    i, j, f = frame.contacts
    assert len(f) == np.count_nonzero(force > 0) > 5
    np.testing.assert_array_equal(f, force[force > 0])
    np.testing.assert_array_equal(j, state.pair_j[listed][force > 0])
