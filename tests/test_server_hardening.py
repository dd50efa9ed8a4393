"""Hardening against a real `snoflo serve` on 127.0.0.1: lost supervisors, stalled clients,
chunked bodies, and every accepted run ending with a status and a cause."""

import http.client
import json
import signal
import socket
import time

import pytest
from test_service_e2e import Server, assert_same, config, undisturbed

from snoflo.service.supervisor import pid_alive

#: servers, browsers or fuzzing in processes of their own: the full suite's (pyproject.toml)
pytestmark = pytest.mark.slow


@pytest.fixture
def server(tmp_path):
    s = Server(
        tmp_path / "data",
        workers=1,
        env={"SNOFLO_HEADER_TIMEOUT_SECONDS": "1", "SNOFLO_MAX_REQUEST_BYTES": "20000"},
    )
    yield s
    s.stop()


def test_workers_die_with_a_killed_server_and_a_restart_runs_as_many_as_asked(tmp_path):
    data = tmp_path / "data"
    first = Server(data, workers=1)
    cfg = config(duration=2.0)
    rid = first.client.post("/runs", json.loads(cfg.model_dump_json()))["id"]
    deadline = time.time() + 60
    while not (first.client.get(f"/runs/{rid}")["sim_time"] > 0.1):
        assert time.time() < deadline
        time.sleep(0.05)
    pids = [w["pid"] for w in first.client.get("/health")["workers"]]
    assert len(pids) == 1
    first.proc.send_signal(signal.SIGKILL)
    first.proc.wait()
    deadline = time.time() + 5
    while any(pid_alive(p) for p in pids):
        assert time.time() < deadline, "a worker outlived its supervisor"
        time.sleep(0.05)
    second = Server(data, workers=1)
    try:
        for _ in range(15):  # never more workers than asked, including the dead one's row
            health = second.client.get("/health")
            assert health["workers_alive"] == 1, health
            assert all(w["pid"] not in pids for w in health["workers"])
            time.sleep(0.2)
        final = second.wait(rid, timeout=180)
    finally:
        second.stop()
    assert final["status"] == "completed", final
    assert_same(data / "runs" / rid, undisturbed(cfg, tmp_path, "ref"))


def test_stalled_headers_are_cut_off_and_do_not_block_others(server):
    stalled = []
    for _ in range(20):
        sock = socket.create_connection(("127.0.0.1", server.port))
        sock.sendall(b"GET /health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        stalled.append(sock)
    trickle = socket.create_connection(("127.0.0.1", server.port))
    assert server.client.get("/health")["workers_alive"] == 1  # others are still served
    started = time.time()
    closed_at = None
    for _ in range(20):  # a byte every 0.2 s does not extend the deadline
        try:
            trickle.sendall(b"G")
        except OSError:
            closed_at = time.time() - started
            break
        time.sleep(0.2)
        trickle.settimeout(0.01)
        try:
            if trickle.recv(1) == b"":
                closed_at = time.time() - started
                break
        except TimeoutError:
            pass
    assert closed_at is not None and closed_at < 2.5, closed_at
    for sock in stalled:
        sock.settimeout(5)
        assert sock.recv(1) == b""  # closed by the server
        sock.close()
    assert time.time() - started < 5
    assert server.client.get("/health")["status"] in ("ok", "no workers")


def test_chunked_oversize_is_413_and_bad_numbers_keep_the_connection(server):
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
    pad = (b"x" * 1000 for _ in range(30))
    conn.request(
        "POST",
        "/runs",
        body=iter([b'{"pad": "', *pad, b'"}']),
        encode_chunked=True,
        headers={"Content-Type": "application/json", "Transfer-Encoding": "chunked"},
    )
    r = conn.getresponse()
    assert r.status == 413 and b"exceeds 20000 bytes" in r.read()
    conn.close()
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
    for body in (
        b'{"drive": {"overburden": NaN}}',
        b'{"run": {"duration": 1e309}}',
        b'{"numerics": {"integrator": "\\ud800"}}',
    ):
        conn.request("POST", "/runs", body=body, headers={"Content-Type": "application/json"})
        r = conn.getresponse()
        assert r.status == 422, r.read()
        detail = json.loads(r.read())["detail"]
        assert detail[0]["loc"][0] == "body" and len(detail[0]["loc"]) == 3
        assert r.getheader("connection") != "close"
    conn.request("GET", "/health")  # the same connection, still open
    assert conn.getresponse().status == 200
    conn.close()


def test_every_accepted_run_ends_completed_or_with_its_cause(server):
    bodies = [
        {"run": {"duration": 0.01, "interval": 0.005, "profile_bin": 0.001}},
        {
            "drive": {"overburden": 1e-300},
            "numerics": {"check_stability": False},
            "run": {"duration": 0.01, "interval": 0.01},
        },
        {"drive": {"overburden": 1e10}, "run": {"duration": 0.001, "interval": 0.001}},
        {
            "numerics": {"dt": 1e-5, "check_stability": False},
            "run": {"duration": 0.01, "interval": 0.01},
        },
        {
            "particles": {"restitution": 1.0},
            "run": {"duration": 0.01, "interval": 0.01, "profile_every": 1e-300},
        },
        {"drive": {"shear_speed": 1e4}, "run": {"duration": 0.001, "interval": 0.001}},
    ]
    ids = []
    for body in bodies:
        ids.append(server.client.post("/runs", body)["id"])
    for rid, body in zip(ids, bodies, strict=True):
        run = server.wait(rid, timeout=120)
        assert run["status"] in ("completed", "failed"), (body, run)
        if run["status"] == "failed":
            assert (
                run["error"]
                and "\n" not in run["error"]
                and not run["error"].startswith("internal error")
            ), (body, run["error"])
