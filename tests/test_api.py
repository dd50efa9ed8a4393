"""The HTTP API through TestClient, with the registry in a temporary directory."""

import math

import h5py
import pytest
from conftest import drain
from fastapi.testclient import TestClient

from snoflo.service.api.main import create_app
from snoflo.service.settings import Settings
from snoflo.solver import config as config_module

SHORT = {"run": {"duration": 0.01, "interval": 0.005}}


@pytest.fixture
def settings(tmp_path):
    return Settings(
        data_dir=tmp_path,
        max_disks=1000,
        max_queued=20,
        max_request_bytes=20_000,
        heartbeat_seconds=0.05,
    )


def test_submit_run_and_read_everything(client, settings):
    r = client.post("/runs", json=SHORT)
    assert r.status_code == 201
    body = r.json()
    assert body["status"] == "queued" and body["created"]
    assert body["estimate"]["steps"] == pytest.approx(1e5)
    assert body["estimate"]["dt_over_tc"] == pytest.approx(1e-7 / body["estimate"]["t_c"])
    again = client.post("/runs", json=SHORT)
    assert again.status_code == 200 and again.json()["id"] == body["id"]
    assert client.post("/runs?force=true", json=SHORT).json()["id"] != body["id"]
    drain(settings)
    run = client.get(f"/runs/{body['id']}").json()
    assert run["status"] == "completed" and run["progress"] == 1.0 and run["attempts"] == 1
    summary = client.get(f"/runs/{body['id']}/summary").json()
    assert len(summary["intervals"]) == 2
    assert summary["mean"]["stress_ratio"] == pytest.approx(
        sum(iv["stress_ratio"] for iv in summary["intervals"]) / 2
    )
    csv_text = client.get(f"/runs/{body['id']}/summary?format=csv").text
    assert csv_text.startswith("row,t_start,t_end,stress_ratio")
    result = client.get(f"/runs/{body['id']}/result")
    assert result.headers["content-type"] == "application/x-hdf5"
    path = settings.data_dir / "downloaded.h5"
    path.write_bytes(result.content)
    with h5py.File(path) as f:
        assert f.attrs["status"] == "completed"
    listed = client.get("/runs?status=completed").json()
    assert listed["count"] == 2 and {r["status"] for r in listed["data"]} == {"completed"}


def test_invalid_config_gives_field_level_422(client):
    r = client.post("/runs", json={"particles": {"mass": -1}, "scene": {"cols": 9}})
    assert r.status_code == 422
    locs = [tuple(e["loc"]) for e in r.json()["detail"]]
    assert ("body", "particles", "mass") in locs


def test_caps_give_clear_4xx(client, settings):
    big = client.post("/runs", json={"scene": {"width": 100, "rows": 20, "cols": 100}})
    assert big.status_code == 422 and "exceed this service's cap of 1000" in big.text
    huge = client.post(
        "/runs", content=b"{" + b" " * 30_000 + b"}", headers={"content-type": "application/json"}
    )
    assert huge.status_code == 413
    for k in range(20):
        client.post("/runs", json={**SHORT, "run": {**SHORT["run"], "seed": k}})
    full = client.post("/runs", json={**SHORT, "run": {**SHORT["run"], "seed": 99}})
    assert full.status_code == 429 and "queue full" in full.text


def test_ids_are_validated(client):
    assert client.get("/runs/..%2F..%2Fetc").status_code in (404, 422)
    assert client.get("/runs/not-an-id").status_code == 422
    assert client.get("/runs/" + "0" * 32).status_code == 404


def test_cancel_and_resume_longer(client, settings):
    rid = client.post("/runs", json=SHORT).json()["id"]
    assert client.post(f"/runs/{rid}/cancel").json()["status"] == "cancelled"
    assert client.post(f"/runs/{rid}/resume", json={"duration": 0.02}).json()["status"] == "queued"
    drain(settings)
    run = client.get(f"/runs/{rid}").json()
    assert run["status"] == "completed" and run["duration"] == 0.02
    assert len(client.get(f"/runs/{rid}/summary").json()["intervals"]) == 4
    short = client.post(f"/runs/{rid}/resume", json={"duration": 0.01})
    assert short.status_code == 422 and "shorter" in short.text
    running = client.post("/runs", json={**SHORT, "run": {**SHORT["run"], "seed": 5}}).json()["id"]
    assert client.post(f"/runs/{running}/resume").status_code == 409


def test_sweep_table_formats(client, settings):
    body = {
        "base": SHORT,
        "vary": {"drive.overburden": [2000, 40000], "drive.shear_speed_d_per_s": [5000]},
    }
    sweep = client.post("/sweeps", json=body)
    assert sweep.status_code == 201 and len(sweep.json()["runs"]) == 2
    sid = sweep.json()["id"]
    drain(settings)
    state = client.get(f"/sweeps/{sid}").json()
    assert state["counts"] == {"completed": 2} and state["progress"] == 1.0
    table = client.get(f"/sweeps/{sid}/table").json()
    rows = table["rows"]
    assert [r["drive.overburden"] for r in rows] == [2000, 40000]
    for r in rows:
        for q in (
            "stress_ratio",
            "multi_stress_ratio",
            "shear_fraction",
            "contact_time_fraction",
            "multi_contact_time_fraction",
            "flow_depth_d",
        ):
            vals = r[q]["intervals"]
            assert len(vals) == 2 and math.isclose(r[q]["mean"], sum(vals) / 2)
    md = client.get(f"/sweeps/{sid}/table?format=markdown").text
    assert md.splitlines()[0].startswith("| drive.overburden | drive.shear_speed_d_per_s | status")
    csv_lines = client.get(f"/sweeps/{sid}/table?format=csv").text.strip().splitlines()
    assert len(csv_lines) == 3 and "stress_ratio_mean" in csv_lines[0]


def test_bad_sweeps_are_422(client):
    assert client.post("/sweeps", json={"vary": {"drive.pressure": [1]}}).status_code == 422
    assert client.post("/sweeps", json={"vary": {"drive.overburden": [-5]}}).status_code == 422
    assert client.post("/sweeps", json={"vary": {}}).status_code == 422


def test_token_guards_mutating_endpoints(settings, tmp_path):
    app = create_app(settings.model_copy(update={"token": "s3cret"}))
    with TestClient(app, base_url="http://localhost") as c:
        assert c.post("/runs", json=SHORT).status_code == 401
        assert (
            c.post("/runs", json=SHORT, headers={"Authorization": "Bearer nope"}).status_code == 401
        )
        assert (
            c.post("/runs", json=SHORT, headers={"Authorization": "Bearer s3cret"}).status_code
            == 201
        )
        assert c.get("/runs").status_code == 200
        assert c.get("/health").json()["queue_depth"] == 1


def test_a_submission_with_an_automatic_step_simulates_nothing(client, monkeypatch):
    """Validating numerics.dt = "auto" estimates the step from solver.timestep's table: the
    collision is simulated by the worker that runs the config, never by the server."""

    def simulated(*args):
        raise AssertionError("the server simulated the isolated collision")

    monkeypatch.setattr(config_module, "auto_ratio", simulated)
    r = client.post("/runs", json={**SHORT, "numerics": {"dt": "auto"}})
    assert r.status_code == 201, r.text
