"""Pictures and films over HTTP: content types, caching, errors, pictures at interval ends."""

import io
from contextlib import contextmanager

import h5py
import numpy as np
import pytest
from conftest import drain
from fastapi.testclient import TestClient
from PIL import Image

from snoflo.service.api.main import create_app
from snoflo.service.settings import Settings
from snoflo.solver import RunConfig
from snoflo.solver.schedule import schedule
from snoflo.storage.trajectory import Layout, Snapshot, TrajectoryWriter, wall_positions

PICTURED = {
    "drive": {"overburden": 40000},
    "run": {"duration": 0.01, "interval": 0.0025, "picture_every_interval": True},
}


def run(client, settings, config):
    run_id = client.post("/runs", json=config).json()["id"]
    drain(settings)
    assert client.get(f"/runs/{run_id}").json()["status"] == "completed"
    return run_id


def test_pictures_at_every_interval_end_without_a_trajectory_asked_for(client, settings):
    config = RunConfig.model_validate(PICTURED)
    assert [b.time for b in schedule(config) if b.snapshot] == [b.time for b in schedule(config)
                                                                if b.interval_end]  # fmt: skip
    # the option is left out of the hashes when unset: older configs keep theirs
    assert "picture_every_interval" not in RunConfig().canonical
    run_id = run(client, settings, PICTURED)
    listing = client.get(f"/runs/{run_id}/frames").json()
    assert listing["count"] == 5  # t = 0 and the four interval ends
    times = [f["time"] for f in listing["frames"]]
    assert times == pytest.approx([0, 0.0025, 0.005, 0.0075, 0.01])
    with h5py.File(settings.data_dir / "runs" / run_id / "trajectory.h5") as f:
        assert f["particles/disks/position/value"].shape == (5, 9, 3)


@pytest.mark.slow
def test_frames_and_films_are_served_and_cached(client, settings):
    run_id = run(client, settings, PICTURED)
    png = client.get(f"/runs/{run_id}/frames/2.png?forces=true")
    assert png.status_code == 200 and png.headers["content-type"] == "image/png"
    assert Image.open(io.BytesIO(png.content)).size[0] > 400
    cache = settings.data_dir / "runs" / run_id / "pictures"
    assert [p.name for p in cache.iterdir()] == ["frame-00002-speed-forces.png"]
    assert client.get(f"/runs/{run_id}/frames/2.png?forces=true").content == png.content
    svg = client.get(f"/runs/{run_id}/frames/latest.svg?color=height")
    assert svg.headers["content-type"].startswith("image/svg+xml")
    assert b'<g id="free-disks">' in svg.content
    assert (cache / "frame-00004-height.svg").exists()  # latest = the fifth frame
    crop = client.get(f"/runs/{run_id}/frames/0.png?x0=0&x1=2")
    assert crop.status_code == 200 and (cache / "frame-00000-speed-x0.0-2.0.png").exists()
    gif = client.get(f"/runs/{run_id}/film.gif?every=2&fps=4")
    assert gif.status_code == 200 and gif.headers["content-type"] == "image/gif"
    assert Image.open(io.BytesIO(gif.content)).n_frames == 3


def test_clear_errors_for_what_a_run_cannot_show(client, settings):
    plain = run(client, settings, {"run": {"duration": 0.002, "interval": 0.001}})
    for path in ("frames", "frames/0.png", "film.gif"):
        r = client.get(f"/runs/{plain}/{path}")
        assert r.status_code == 404 and "no snapshots" in r.json()["detail"], path
    pictured = run(client, settings, PICTURED)
    r = client.get(f"/runs/{pictured}/frames/9.png")
    assert r.status_code == 404 and "has 5 snapshots" in r.json()["detail"]
    assert client.get(f"/runs/{pictured}/frames/0.gif").status_code == 422
    assert client.get(f"/runs/{pictured}/frames/0.png?color=pink").status_code == 422
    assert client.get(f"/runs/{pictured}/film.gif?fps=0").status_code == 422
    for crop in ("x0=1", "x0=2&x1=1", "x0=-inf&x1=2", "x0=nan&x1=2"):
        assert client.get(f"/runs/{pictured}/frames/0.png?{crop}").status_code == 422, crop
    assert client.get(f"/runs/{'0' * 32}/frames").status_code == 404


@pytest.mark.slow
def test_a_running_runs_latest_frame_is_there_while_it_runs(client, settings):
    """Frames the worker has committed are served while the trajectory is still open for
    writing (SWMR), and `latest` follows them."""
    run_id = client.post("/runs", json=PICTURED).json()["id"]  # queued: no worker drains it
    run_dir = settings.data_dir / "runs" / run_id
    run_dir.mkdir(parents=True)
    writer = TrajectoryWriter(run_dir, Layout(9, 4, "test"))
    d = 1e-3
    pos = np.array([[(k % 3 + 1) * d, (k // 3 + 1) * d] for k in range(9)])
    try:
        for k in range(2):
            writer.append(_snapshot(k, pos))
            assert client.get(f"/runs/{run_id}/frames").json()["count"] == k + 1
            r = client.get(f"/runs/{run_id}/frames/latest.png")
            assert r.status_code == 200 and r.headers["content-type"] == "image/png"
            cached = sorted(p.name for p in (run_dir / "pictures").iterdir())
            assert cached[-1] == f"frame-{k:05d}-speed.png"
    finally:
        writer.close()


def _snapshot(k, pos, d=1e-3):
    """Frame k of nine disks at `pos` in a cell of four diameters, at rest, no contacts."""
    walls = wall_positions(4, d, 4 * d, 0.0, (0.0, 4 * d))
    none = (np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0))
    return Snapshot(k, k * 1e-3, pos, np.zeros_like(pos), walls, np.zeros_like(walls), 4 * d,
                    4 * d, 0.0, d, none)  # fmt: skip


@contextmanager
def _being_written(client, data_dir, frames):
    """A queued run (no worker takes it) whose trajectory of nine disks holds `frames`
    snapshots and is open for writing (SWMR) while in the block: (run id, its directory,
    the writer)."""
    run_id = client.post("/runs", json=PICTURED).json()["id"]
    run_dir = data_dir / "runs" / run_id
    run_dir.mkdir(parents=True, exist_ok=True)
    writer = TrajectoryWriter(run_dir, Layout(9, 4, "test"))
    d = 1e-3
    pos = np.array([[(k % 3 + 1) * d, (k // 3 + 1) * d] for k in range(9)])
    try:
        for k in range(frames):
            writer.append(_snapshot(k, pos))
        yield run_id, run_dir, writer
    finally:
        writer.close()


def test_pictures_of_a_file_being_created_are_503_with_retry_after(client, settings):
    run_id = client.post("/runs", json=PICTURED).json()["id"]
    run_dir = settings.data_dir / "runs" / run_id
    run_dir.mkdir(parents=True)
    with h5py.File(run_dir / "trajectory.h5", "w"):  # held as the writer holds it at creation
        for path in ("frames", "frames/latest.png", "film.gif"):
            r = client.get(f"/runs/{run_id}/{path}")
            assert r.status_code == 503 and r.headers["retry-after"] == "1", (path, r.text)
            assert "being" in r.json()["detail"]


def test_a_film_of_no_committed_frames_is_409(client, settings):
    with _being_written(client, settings.data_dir, 0) as (run_id, run_dir, writer):
        r = client.get(f"/runs/{run_id}/film.gif")
        assert r.status_code == 409 and "no committed snapshots" in r.json()["detail"]
        assert client.get(f"/runs/{run_id}/frames/latest.png").status_code == 404


def test_degenerate_crops_are_422_naming_the_size(client, settings):
    with _being_written(client, settings.data_dir, 1) as (run_id, run_dir, writer):
        for crop, words in (("x0=0&x1=1e-9", "exceeds the limit"),
                            ("x0=1e-320&x1=2e-320", "no finite size")):  # fmt: skip
            r = client.get(f"/runs/{run_id}/frames/0.png?{crop}")
            assert r.status_code == 422, (crop, r.text)
            detail = r.json()["detail"][0]
            assert detail["loc"] == ["query", "x1"] and words in detail["msg"], detail


@pytest.mark.slow
def test_crops_differing_in_the_seventh_digit_are_two_pictures(client, settings):
    with _being_written(client, settings.data_dir, 1) as (run_id, run_dir, writer):
        a = client.get(f"/runs/{run_id}/frames/0.png?x0=0&x1=2.0000001")
        b = client.get(f"/runs/{run_id}/frames/0.png?x0=0&x1=2.0000002")
        assert a.status_code == b.status_code == 200
        names = sorted(p.name for p in (run_dir / "pictures").iterdir())
        assert names == ["frame-00000-speed-x0.0-2.0000001.png",
                         "frame-00000-speed-x0.0-2.0000002.png"]  # fmt: skip


@pytest.mark.slow
def test_the_picture_cache_keeps_to_its_size_and_a_growing_films_newest(tmp_path):
    settings = Settings(data_dir=tmp_path, picture_cache_bytes=2**20)
    with TestClient(create_app(settings), base_url="http://localhost") as client:
        with _being_written(client, tmp_path, 3) as (run_id, run_dir, writer):
            pictures = run_dir / "pictures"
            first = client.get(f"/runs/{run_id}/film.gif")
            assert first.status_code == 200
            assert [p.name for p in pictures.glob("film-*")] == ["film-3-speed-1-10.gif"]
            d = 1e-3
            pos = np.array([[(k % 3 + 1) * d, (k // 3 + 1.5) * d] for k in range(9)])
            writer.append(_snapshot(3, pos))
            assert (
                Image.open(io.BytesIO(client.get(f"/runs/{run_id}/film.gif").content)).n_frames == 4
            )
            # the film of three frames is replaced by the film of four, not kept beside it
            assert [p.name for p in pictures.glob("film-*")] == ["film-4-speed-1-10.gif"]
            sizes = []
            for k in range(40):  # crops of their own, about 40 kB each
                r = client.get(f"/runs/{run_id}/frames/0.png?x0=0&x1={2 + k / 10}")
                assert r.status_code == 200
                sizes.append(len(r.content))
                total = sum(p.stat().st_size for p in pictures.iterdir())
                assert total <= 2**20, (k, total)
            assert sum(sizes) > 2**20  # more was drawn than is kept: the oldest went first
            kept = {p.name for p in pictures.iterdir()}
            assert "frame-00000-speed-x0.0-2.0.png" not in kept
            assert "frame-00000-speed-x0.0-5.9.png" in kept


@pytest.mark.slow
def test_a_render_process_that_died_idle_is_replaced(client, settings):
    import multiprocessing

    with _being_written(client, settings.data_dir, 2) as (run_id, run_dir, writer):
        assert client.get(f"/runs/{run_id}/frames/0.png").status_code == 200
        renderers = [p for p in multiprocessing.active_children() if p.name == "snoflo-render"]
        assert len(renderers) == 1
        renderers[0].kill()
        renderers[0].join()
        r = client.get(f"/runs/{run_id}/frames/1.png")
        assert r.status_code == 200 and r.content.startswith(b"\x89PNG")
