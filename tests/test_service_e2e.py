"""End to end: a real `snoflo serve` on 127.0.0.1 with real worker processes — local ones,
and again with the Dask executor on a real distributed.LocalCluster (two worker processes)."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from snoflo.service.client import ApiError, Client
from snoflo.service.server import free_port
from snoflo.solver import RunConfig
from snoflo.storage.checkpoint import load_latest
from snoflo.storage.results import read_results
from snoflo.storage.runner import run_to_directory

#: servers, browsers or fuzzing in processes of their own: the full suite's (pyproject.toml)
pytestmark = pytest.mark.slow


class Server:
    """`snoflo serve` in a subprocess, with short leases so that lost workers show quickly."""

    def __init__(self, data_dir, workers=2, scheduler=None, env=None):
        self.data_dir = data_dir
        self.port = free_port()
        env = {
            **os.environ,
            "SNOFLO_LEASE_SECONDS": "2",
            "SNOFLO_HEARTBEAT_SECONDS": "0.2",
            **(env or {}),
        }
        extra = ["--executor", "dask", "--scheduler", scheduler] if scheduler else []
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "snoflo.service.cli",
                "serve",
                "--port",
                str(self.port),
                "--workers",
                str(workers),
                "--data",
                str(data_dir),
                *extra,
            ],
            env=env,
        )
        self.client = Client(f"http://127.0.0.1:{self.port}")
        deadline = time.time() + 60
        while True:
            try:
                if self.client.get("/health")["workers_alive"] == workers:
                    return
            except OSError:
                pass
            if time.time() > deadline or self.proc.poll() is not None:
                self.stop()
                raise RuntimeError("snoflo serve did not come up")
            time.sleep(0.1)

    def wait(self, run_id, until=("completed", "failed", "cancelled"), timeout=120):
        deadline = time.time() + timeout
        while time.time() < deadline:
            run = self.client.get(f"/runs/{run_id}")
            if run["status"] in until:
                return run
            time.sleep(0.1)
        raise TimeoutError(f"run {run_id} stuck at {run}")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            self.proc.wait(timeout=60)


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        env={"NUMBA_NUM_THREADS": "1"},
    )
    yield cluster
    cluster.close()


@pytest.fixture(params=["local", "dask"])
def server(request, tmp_path):
    scheduler = None
    if request.param == "dask":
        scheduler = request.getfixturevalue("dask_cluster").scheduler_address
    s = Server(tmp_path / "data", scheduler=scheduler)
    s.executor = request.param
    yield s
    s.stop()


def config(overburden=15000, duration=1.0):
    return RunConfig.model_validate(
        {
            "drive": {"overburden": overburden},
            "run": {"duration": duration, "interval": duration / 4, "checkpoint_every": 0.05},
        }
    )


def undisturbed(cfg, tmp_path, name):
    out = tmp_path / name
    run_to_directory(cfg, out)
    return out


def defined(rows):
    """Rows with an undefined value (NaN in the results file, null over HTTP) as None, so
    that equal rows compare equal."""
    return [{k: None if v is None or v != v else v for k, v in row.items()} for row in rows]


def assert_same(run_dir, ref_dir):
    a, b = read_results(run_dir), read_results(ref_dir)
    assert a["meta"]["status"] == "completed"
    assert defined(a["intervals"]) == defined(b["intervals"])
    np.testing.assert_array_equal(load_latest(run_dir).state.pos, load_latest(ref_dir).state.pos)


def test_submit_completes_with_the_right_summary(server, tmp_path):
    cfg = config(duration=0.2)
    created = server.client.post("/runs", json.loads(cfg.model_dump_json()))
    run = server.wait(created["id"])
    assert run["status"] == "completed", run
    summary = server.client.get(f"/runs/{created['id']}/summary")
    ref = read_results(undisturbed(cfg, tmp_path, "ref"))
    assert defined(summary["intervals"]) == defined(ref["intervals"])
    with pytest.raises(ApiError) as err:
        server.client.post("/runs", {"numerics": {"dt": -1}})
    assert err.value.status == 422 and err.value.detail[0]["loc"] == ["body", "numerics", "dt"]


def test_sigkill_of_a_worker_mid_run_still_ends_bit_identical(server, tmp_path):
    cfg = config()
    rid = server.client.post("/runs", json.loads(cfg.model_dump_json()))["id"]
    deadline = time.time() + 60
    while True:
        run = server.client.get(f"/runs/{rid}")
        owners = [w for w in server.client.get("/health")["workers"] if w["run_id"] == rid]
        if run["status"] == "running" and run["sim_time"] > 0.1 and owners:
            break
        assert time.time() < deadline and run["status"] != "completed", run
        time.sleep(0.05)
    killed_at = time.time()
    os.kill(owners[0]["pid"], signal.SIGKILL)
    final = server.wait(rid)
    # locally the lease expires and the queue hands the run out again; on Dask the
    # scheduler reruns the task on another worker under the same lease
    assert final["status"] == "completed"
    assert final["attempts"] == (2 if server.executor == "local" else 1)
    print(
        f"{server.executor}: recovered and finished {time.time() - killed_at:.1f} s after the kill"
    )
    assert_same(server.data_dir / "runs" / rid, undisturbed(cfg, tmp_path, "ref"))


def test_restart_with_jobs_queued_and_running_loses_none(tmp_path):
    data = tmp_path / "data"
    first = Server(data)
    configs = [config(p) for p in (2000, 15000, 30000, 40000)]
    ids = [first.client.post("/runs", json.loads(c.model_dump_json()))["id"] for c in configs]
    deadline = time.time() + 60
    while first.client.get("/health")["running"] < 2:
        assert time.time() < deadline
        time.sleep(0.05)
    time.sleep(0.3)
    first.stop()
    second = Server(data)
    try:
        runs = [second.wait(rid) for rid in ids]
    finally:
        second.stop()
    assert [r["status"] for r in runs] == ["completed"] * 4
    for rid, cfg, k in zip(ids, configs, range(4), strict=True):
        if k in (0, 1):  # the two that were running when the server stopped
            assert_same(data / "runs" / rid, undisturbed(cfg, tmp_path, f"ref{k}"))


def test_cancel_then_resume_completes(server, tmp_path):
    cfg = config(duration=2.0)
    rid = server.client.post("/runs", json.loads(cfg.model_dump_json()))["id"]
    deadline = time.time() + 60
    while server.client.get(f"/runs/{rid}")["sim_time"] < 0.3:
        assert time.time() < deadline
        time.sleep(0.05)
    server.client.post(f"/runs/{rid}/cancel")
    cancelled = server.wait(rid)
    assert cancelled["status"] == "cancelled" and cancelled["sim_time"] < 2.0
    server.client.post(f"/runs/{rid}/resume")
    assert server.wait(rid)["status"] == "completed"
    assert_same(server.data_dir / "runs" / rid, undisturbed(cfg, tmp_path, "ref"))


def test_sweep_gives_its_table(server):
    body = {
        "base": {"run": {"duration": 0.02, "interval": 0.01}},
        "vary": {"drive.overburden": [2000, 15000, 40000]},
    }
    sweep = server.client.post("/sweeps", body)
    for rid in sweep["runs"]:
        server.wait(rid)
    table = server.client.get(f"/sweeps/{sweep['id']}/table")
    assert [r["drive.overburden"] for r in table["rows"]] == [2000, 15000, 40000]
    assert all(
        r["status"] == "completed" and len(r["stress_ratio"]["intervals"]) == 2
        for r in table["rows"]
    )
