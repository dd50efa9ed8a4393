"""Reliability against a real `snoflo serve` on 127.0.0.1: pictures that cannot exhaust the
server or hold up its other requests, a cancel honoured in time at 10^4 disks, a stop that
does not wait for a render, and Host names it does not answer to."""

import http.client
import json
import os
import signal
import threading
import time

import pytest
from test_service_e2e import Server

from bench.serving import PeakMemory, memory_mb
from snoflo.service.supervisor import pid_alive

#: servers, browsers or fuzzing in processes of their own: the full suite's (pyproject.toml)
pytestmark = pytest.mark.slow

#: 11 snapshots of the nine-disk thesis scene
PICTURED = {"run": {"duration": 0.01, "interval": 0.005, "snapshot_every": 0.001}}
#: 600 disks in a tall cell, 11 snapshots
TALL = {
    "scene": {"width": 20, "rows": 30, "cols": 20},
    "run": {"duration": 0.001, "interval": 0.001, "snapshot_every": 0.0001},
}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = Server(tmp_path_factory.mktemp("reliability") / "data", workers=1,
               env={"SNOFLO_RENDER_QUEUE": "4"})  # fmt: skip
    yield s
    s.stop()


def completed(server, body) -> str:
    rid = server.client.post("/runs", body)["id"]
    assert server.wait(rid, timeout=300)["status"] == "completed"
    return rid


def raw_get(server, path, host=None):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=120)
    try:
        conn.request("GET", path, headers={} if host is None else {"Host": host})
        r = conn.getresponse()
        return r.status, dict(r.getheaders()), r.read()
    finally:
        conn.close()


def test_a_crop_too_narrow_is_refused_before_it_is_drawn(server):
    """The probe's picture: 880 x 452 138 px, 16 s and 3 GB before; now a 422 naming it."""
    rid = completed(server, PICTURED)
    before = memory_mb(server.proc.pid)
    with PeakMemory(server.proc.pid) as mem:
        started = time.perf_counter()
        status, _, body = raw_get(server, f"/runs/{rid}/frames/5.png?x0=0&x1=0.01")
        took = time.perf_counter() - started
    assert status == 422, body
    msg = json.loads(body)["detail"][0]["msg"]
    assert "880 x 452" in msg and "exceeds the limit of 8e+06 px" in msg, msg
    assert took < 5 and mem.peak - before < 50, (took, mem.peak, before)
    for crop in ("x0=0&x1=1e-9", "x0=1e-320&x1=2e-320"):
        status, _, body = raw_get(server, f"/runs/{rid}/frames/5.png?{crop}")
        assert status == 422 and (b"widen the crop" in body or b"exceeds" in body), (crop, body)


def test_a_film_of_a_tall_run_is_drawn_in_bounded_memory(server):
    """The probe's film: 11 frames of 600 disks raised the server from 119 to 1 619 MB."""
    rid = completed(server, TALL)
    with PeakMemory(server.proc.pid) as mem:
        status, headers, body = raw_get(server, f"/runs/{rid}/film.gif")
    assert status == 200 and headers["content-type"] == "image/gif"
    import io

    from PIL import Image

    assert Image.open(io.BytesIO(body)).n_frames == 11
    # server, its worker and its render process together; the frames are not all held
    assert mem.peak < 900, mem.peak


def test_health_answers_at_once_while_pictures_are_drawn(server):
    """A film rendering and 50 uncached frames asked for at once: /health does not wait on
    them, renders beyond the queue get 503 with Retry-After, the rest are drawn whole."""
    rid = completed(server, PICTURED)
    answers = []

    def ask(path):
        answers.append(raw_get(server, path))

    film = threading.Thread(target=ask, args=(f"/runs/{rid}/film.gif?fps=7",))
    film.start()
    # in pairs: the second of a pair waits for the first's render
    paths = [f"/runs/{rid}/frames/{k // 2 % 11}.png?x0=0&x1={2 + k // 2 / 100}" for k in range(50)]
    frames = [threading.Thread(target=ask, args=(path,)) for path in paths]
    for t in frames:
        t.start()
    latencies = []
    for _ in range(100):
        started = time.perf_counter()
        assert server.client.get("/health")["status"] == "ok"
        latencies.append(time.perf_counter() - started)
    for t in [film, *frames]:
        t.join()
    statuses = sorted(a[0] for a in answers)
    assert set(statuses) <= {200, 503} and statuses.count(200) >= 5, statuses
    assert all("retry-after" in {k.lower() for k in h} for s, h, _ in answers if s == 503)
    assert all(body.startswith(b"\x89PNG") or body.startswith(b"GIF89a")
               for s, _, body in answers if s == 200)  # fmt: skip
    latencies.sort()
    assert latencies[98] < 1.0, latencies[-5:]  # the 100 ms figure is bench.pictures'


def test_host_names_other_than_loopback_are_refused(server):
    status, _, body = raw_get(server, "/health", host="rebound.example:8000")
    assert status == 400 and b"rebound.example" in body and b"allowed_hosts" in body
    for host in (f"localhost:{server.port}", f"127.0.0.1:{server.port}", "LOCALHOST"):
        assert raw_get(server, "/health", host=host)[0] == 200, host


def test_a_cancel_of_a_running_large_run_is_honoured_in_time(server):
    """10^4 disks: a kernel call is sized to a quarter second, so the cancel does not wait
    for a call of 500 000 steps (minutes at this size)."""
    body = {"scene": {"width": 100, "rows": 100, "cols": 100},
            "run": {"duration": 1.0, "interval": 0.5}}  # fmt: skip
    rid = server.client.post("/runs", body)["id"]
    deadline = time.time() + 300
    while server.client.get(f"/runs/{rid}")["sim_time"] <= 0:
        assert time.time() < deadline, "the run did not start"
        time.sleep(0.1)
    started = time.perf_counter()
    server.client.post(f"/runs/{rid}/cancel")
    run = server.wait(rid, until=("cancelled",), timeout=30)
    took = time.perf_counter() - started
    assert run["status"] == "cancelled" and took < 5, took  # the 2 s figure is bench.pictures'


def worker_children(pid: int) -> set[int]:
    """Pids of the worker processes among `pid`'s children."""
    found = set()
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            children = [int(c) for c in f.read().split()]
    except FileNotFoundError:
        return found
    for child in children:
        try:
            with open(f"/proc/{child}/cmdline", "rb") as f:
                if b"snoflo.service.worker" in f.read():
                    found.add(child)
        except FileNotFoundError:
            pass
    return found


def test_a_stop_does_not_wait_for_a_render_and_starts_no_workers(tmp_path):
    """SIGTERM to the server and its workers (as to their process group) while a 500-frame
    film is drawn: the server exits within seconds and starts no worker in their place."""
    s = Server(tmp_path / "data", workers=1)
    try:
        body = {"run": {"duration": 0.05, "interval": 0.05, "snapshot_every": 1e-4}}
        rid = completed(s, body)
        workers = worker_children(s.proc.pid)
        assert len(workers) == 1
        threading.Thread(target=raw_get, args=(s, f"/runs/{rid}/film.gif"), daemon=True).start()
        time.sleep(2.0)  # the film is being drawn
        started = time.perf_counter()
        for pid in (s.proc.pid, *workers):
            os.kill(pid, signal.SIGTERM)
        seen = set()
        while s.proc.poll() is None and time.perf_counter() - started < 30:
            seen |= worker_children(s.proc.pid)
            time.sleep(0.05)
        took = time.perf_counter() - started
    finally:
        s.stop()
    assert s.proc.returncode is not None and took < 10, took
    assert seen <= workers, f"workers started while stopping: {seen - workers}"
    assert not any(pid_alive(p) for p in workers)
