"""Hostile input through the API: every request gets a 4xx that names its cause, never a 500."""

import json
import logging
import threading

import pytest
from conftest import drain
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given
from hypothesis import settings as hyp_settings
from hypothesis import strategies as st

from snoflo.service.api.main import create_app
from snoflo.service.registry import QueueFull, Registry, Submission
from snoflo.service.settings import Settings
from snoflo.service.worker import Worker
from snoflo.solver.config import RunConfig
from snoflo.solver.failures import SolverFailure
from snoflo.solver.run import Simulation

SHORT = {"run": {"duration": 0.01, "interval": 0.005}}
#: literal JSON number tokens Python's parser turns into NaN or infinities
NON_FINITE = ("NaN", "Infinity", "-Infinity", "1e309", "-1e309")


def strict_json(text: str):
    """Parse as standard JSON: NaN and Infinity literals are errors."""

    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def numeric_fields() -> list[tuple[str, str]]:
    """(section, field) of every int or float field of a RunConfig."""
    out = []
    for section, info in RunConfig.model_fields.items():
        for name, field in info.annotation.model_fields.items():
            if any(t in str(field.annotation) for t in ("float", "int")):
                out.append((section, name))
    return out


@pytest.fixture
def settings(tmp_path):
    return Settings(
        data_dir=tmp_path, max_queued=5, max_request_bytes=20_000, heartbeat_seconds=0.05
    )


def post_raw(client, path: str, text: str):
    return client.post(
        path,
        content=text.encode("utf-8", "surrogatepass"),
        headers={"content-type": "application/json"},
    )


def test_every_numeric_field_is_counted():
    assert len(numeric_fields()) == 34


@pytest.mark.parametrize("token", NON_FINITE)
def test_non_finite_numbers_give_422_naming_the_field(client, token):
    rid = client.post("/runs", json=SHORT).json()["id"]
    client.post(f"/runs/{rid}/cancel")
    for section, name in numeric_fields():
        bodies = {
            "/runs": f'{{"{section}": {{"{name}": {token}}}}}',
            "/sweeps": f'{{"base": {{"{section}": {{"{name}": {token}}}}}, '
            f'"vary": {{"drive.overburden": [2000]}}}}',
        }
        for path, text in bodies.items():
            r = post_raw(client, path, text)
            assert r.status_code == 422, (path, section, name, token, r.text)
            errors = strict_json(r.text)["detail"]
            hit = [e for e in errors if e["loc"][-2:] == [section, name]]
            assert hit, (path, section, name, errors)
            # an integer field is refused for its type first, a float field for its value
            integer = "float" not in str(
                RunConfig.model_fields[section].annotation.model_fields[name].annotation
            )
            expected = "a valid integer" if integer else "a finite number"
            assert hit[0]["msg"] == f"Input should be {expected}"
            assert hit[0]["input"] in ("NaN", "Infinity", "-Infinity")
        r = post_raw(client, "/sweeps", f'{{"vary": {{"{section}.{name}": [{token}]}}}}')
        assert r.status_code == 422 and strict_json(r.text)["detail"][0]["loc"][:3] == [
            "body",
            "vary",
            f"{section}.{name}",
        ]
    r = post_raw(client, f"/runs/{rid}/resume", f'{{"duration": {token}}}')
    assert r.status_code == 422 and strict_json(r.text)["detail"][0]["loc"] == ["body", "duration"]


def test_a_lone_surrogate_is_shown_escaped(client):
    r = post_raw(client, "/runs", '{"numerics": {"integrator": "\\ud800"}}')
    assert r.status_code == 422
    err = strict_json(r.content.decode("utf-8"))["detail"][0]
    assert err["loc"] == ["body", "numerics", "integrator"] and err["input"] == "\\ud800"
    r = post_raw(client, "/sweeps", '{"vary": {"\\ud800": [1]}}')
    assert r.status_code == 422 and "\\ud800" in strict_json(r.content.decode())["detail"][0]["msg"]
    # the connection stays usable: the next request on it is answered normally
    assert client.get("/health").status_code == 200


def test_a_chunked_body_over_the_limit_gets_413(client):
    def chunks():
        yield b'{"run": {"seed": 1}, "pad": "'
        for _ in range(30):
            yield b"x" * 1000
        yield b'"}'

    r = client.post("/runs", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413 and "exceeds 20000 bytes" in r.json()["detail"]
    small = client.post(
        "/runs",
        content=iter([json.dumps(SHORT).encode()]),
        headers={"content-type": "application/json"},
    )
    assert small.status_code == 201


@pytest.mark.parametrize(
    "section, field, value, message",
    [
        ("run", "profile_bin", 1e-12, "1.6e+13 profile bins"),
        ("run", "profile_bin", 1e-7, "1.6e+08 profile bins"),
        ("run", "profile_bin", 5e-324, "inf profile bins"),
        ("drive", "overburden", 5e-324, "top-block mass m_top = P W d^2 / g = 0 kg"),
        ("drive", "gravity", 5e-324, "top-block mass"),
    ],
)
def test_configs_a_worker_cannot_build_are_refused(client, section, field, value, message):
    r = client.post("/runs", json={section: {field: value}})
    assert r.status_code == 422 and message in r.text, r.text


def test_memory_beyond_a_run_is_refused_with_the_figure():
    # 1000 rows: 16 016 profile bins up to the ceiling, kept for each of 10^4 intervals
    data = {
        "scene": {"width": 10, "rows": 1000, "cols": 10},
        "run": {"duration": 1.0, "interval": 1e-4},
    }
    expected = (16016 * (40 + 32 * 10_000) + 600 * 10_000 + 64 * 20 + 3000 * 10_000) / 2**30
    with pytest.raises(ValueError, match=f"needs about {expected:.3g} GiB of memory"):
        RunConfig.model_validate(data)


EXTREMES = {
    "scene.width": [3, 4, 50],
    "scene.rows": [1, 3, 10],
    "scene.cols": [1, 3],
    "scene.jitter": [0.0, 0.05],
    "particles.diameter": [1e-9, 0.001, 1.0],
    "particles.mass": [1e-18, 5e-7, 1e3],
    "particles.k_load": [1e-6, 45000.0, 1e12],
    "particles.restitution": [0.01, 0.7, 1.0],
    "drive.shear_speed": [0.0, 5.0, 1e4],
    "drive.overburden": [1e-300, 2000.0, 1e10],
    "drive.gravity": [1e-300, 9.81, 1e4],
    "drive.gravity_on_disks": [False, True],
    "numerics.dt": [1e-300, 1e-9, 1e-7, 1e-3],
    "numerics.integrator": ["verlet", "snoflo1988"],
    "numerics.contact_law": ["walton_braun", "snoflo1988"],
    "numerics.check_stability": [True, False],
    "numerics.neighbour_search": ["all_pairs", "cell_list"],
    "numerics.skin": [1e-9, 0.45],
    "numerics.overlap_limit": [1e-9, 0.5],
    "numerics.max_flow_depth": [1.0000001, 1e6],
    "run.profile_bin": [1e-300, 1e-6, 10.0],
    "run.profile_every": [1e-300, 1.0],
    "run.duration": [1e-300, 1e-6, 1e4],
    "run.interval": [1e-300, 1e-6],
}


@pytest.mark.slow
@hyp_settings(
    max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(st.fixed_dictionaries({}, optional={k: st.sampled_from(v) for k, v in EXTREMES.items()}))
def test_every_config_that_validates_can_be_built_and_stepped(choice):
    data: dict = {}
    for key, value in choice.items():
        section, name = key.split(".")
        data.setdefault(section, {})[name] = value
    try:
        config = RunConfig.model_validate(data)
    except ValueError:
        return  # refused with a message: fine
    sim = Simulation(config)  # arrays, lists, schedule
    try:
        sim.advance_to(min(config.run.duration, 20 * config.numerics.dt))
    except SolverFailure:
        pass  # the run left the model's validity and says so: fine


def test_a_crashed_run_reports_one_line_and_logs_the_traceback(
    client, settings, monkeypatch, caplog
):
    import snoflo.service.executor as executor

    def broken(config, run_dir, progress=None):
        raise OSError(f"[Errno 28] No space left on device: '{run_dir}/results.h5'")

    monkeypatch.setattr(executor, "execute", broken)
    rid = client.post("/runs", json=SHORT).json()["id"]
    with caplog.at_level(logging.ERROR, logger="snoflo.executor"):
        drain(settings)
    run = client.get(f"/runs/{rid}").json()
    assert run["status"] == "failed"
    assert run["error"].startswith("internal error: OSError") and "\n" not in run["error"]
    assert str(settings.data_dir) not in run["error"] and "Traceback" not in run["error"]
    assert "No space left on device" in caplog.text and "Traceback" in caplog.text


def test_a_solver_failure_reports_its_cause_and_figure_in_one_line(client, settings):
    rid = client.post(
        "/runs", json={"drive": {"overburden": 0.01}, "run": {"duration": 0.02, "interval": 0.005}}
    ).json()["id"]
    drain(settings)
    error = client.get(f"/runs/{rid}").json()["error"]
    assert error.startswith("top block flew off: y_top = ") and "\n" not in error


def test_total_cost_admission(tmp_path):
    settings = Settings(data_dir=tmp_path)
    with TestClient(create_app(settings), base_url="http://localhost") as c:
        ok = c.post("/runs", json=SHORT)
        est = ok.json()["estimate"]
        assert ok.status_code == 201 and 0 < est["wall_seconds"] < 1
        assert est["output_bytes"] == pytest.approx(sum(est["output_bytes_by_file"].values()))
        assert est["output_bytes_by_file"]["snapshots"] == 0
        scene = {"width": 316, "rows": 316, "cols": 316}  # 99 856 free disks
        long = c.post("/runs", json={"scene": scene, "run": {"duration": 1000, "interval": 0.5}})
        assert long.status_code == 422, long.text
        err = long.json()["detail"][0]
        assert err["msg"].startswith("estimated wall time ") and "1e+10 steps" in err["msg"]
        assert err["estimate"]["wall_seconds"] > 1e7
        frames = c.post(
            "/runs",
            json={
                "scene": scene,
                "run": {"duration": 1.0, "interval": 0.5, "snapshot_every": 1e-6},
            },
        )
        assert frames.status_code == 422, frames.text
        err = frames.json()["detail"][0]
        total = err["estimate"]["output_bytes"]
        assert err["msg"].startswith(f"estimated output {total:.3g} bytes") and total > 2e10
        # at least every frame's positions and velocities (3-D float64) of the 99 856 disks
        assert err["estimate"]["output_bytes_by_file"]["snapshots"] > (1e6 + 1) * 99856 * 48
        sweep = c.post("/sweeps", json={"base": SHORT, "vary": {"run.seed": [1, 2, 3]}})
        assert sweep.status_code == 201
        assert sweep.json()["estimate"]["wall_seconds"] == pytest.approx(3 * est["wall_seconds"])


def test_a_known_config_is_found_while_the_queue_is_full(client):
    first = client.post("/runs", json=SHORT).json()["id"]
    for seed in range(1, 5):
        assert (
            client.post("/runs", json={**SHORT, "run": {**SHORT["run"], "seed": seed}}).status_code
            == 201
        )
    new = client.post("/runs", json={**SHORT, "run": {**SHORT["run"], "seed": 9}})
    assert new.status_code == 429 and "queue full: 5 queued" in new.text
    again = client.post("/runs", json=SHORT)
    assert again.status_code == 200 and again.json()["id"] == first


def test_a_resumed_run_is_still_found_by_its_first_config(client, settings):
    rid = client.post("/runs", json=SHORT).json()["id"]
    drain(settings)
    assert client.post(f"/runs/{rid}/resume", json={"duration": 0.02}).status_code == 200
    again = client.post("/runs", json=SHORT)
    assert again.status_code == 200 and again.json()["id"] == rid
    longer = {"run": {"duration": 0.02, "interval": 0.005}}
    assert client.post("/runs", json=longer).json()["id"] == rid


def test_the_queue_cap_holds_under_concurrent_submits(tmp_path):
    registry = Registry(tmp_path)
    outcomes, lock = [], threading.Lock()

    def submit(k):
        reg = Registry(tmp_path)  # a connection of its own, as another API process would have
        try:
            reg.submit(Submission(f'{{"k": {k}}}', f"hash-{k}", 1.0), 3, max_queued=7)
            result = "created"
        except QueueFull:
            result = "full"
        with lock:
            outcomes.append(result)

    threads = [threading.Thread(target=submit, args=(k,)) for k in range(24)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert outcomes.count("created") == 7 and registry.count("queued") == 7


@pytest.mark.parametrize("scheme", ["Bearer", "bearer", "BEARER"])
def test_the_bearer_scheme_is_case_insensitive(settings, scheme):
    with TestClient(
        create_app(settings.model_copy(update={"token": "s3cret"})), base_url="http://localhost"
    ) as c:
        assert (
            c.post("/runs", json=SHORT, headers={"Authorization": f"{scheme} s3cret"}).status_code
            == 201
        )
        assert (
            c.post("/runs", json=SHORT, headers={"Authorization": f"{scheme} s3cre"}).status_code
            == 401
        )
        assert (
            c.post("/runs", json=SHORT, headers={"Authorization": "Basic s3cret"}).status_code
            == 401
        )


def test_a_stored_config_that_no_longer_validates_fails_its_run_not_the_worker(settings):
    registry = Registry(settings.data_dir)
    row, _ = registry.submit(Submission('{"drive": {"overburden": NaN}}', "old-hash", 1.0), 3)
    Worker(registry, settings).run(burst=True)
    done = registry.get(row["id"])
    assert done["status"] == "failed" and done["error"].startswith("invalid config: ")
    assert "drive.overburden" in done["error"] and "\n" not in done["error"]


@pytest.mark.parametrize("value", ["true", "false", '"1e-7"'])
def test_a_boolean_or_a_string_is_not_a_number(client, value):
    r = post_raw(client, "/runs", f'{{"numerics": {{"dt": {value}}}}}')
    assert r.status_code == 422, r.text
    assert all(e["loc"][:3] == ["body", "numerics", "dt"] for e in r.json()["detail"]), r.text
    for section, name in numeric_fields():  # and every other number of a config
        r = post_raw(client, "/runs", f'{{"{section}": {{"{name}": {value}}}}}')
        assert r.status_code == 422, (section, name, r.text)


def test_a_sweep_value_of_another_type_is_refused_and_a_coerced_one_stays_a_number(
    client, settings
):
    r = client.post("/sweeps", json={"base": SHORT, "vary": {"drive.overburden": ["1500"]}})
    assert r.status_code == 422
    msg = r.json()["detail"][0]["msg"]
    assert "drive.overburden: Input should be a valid number" in msg and "\n" not in msg, msg
    r = client.post("/sweeps", json={"base": SHORT, "vary": {"drive.overburden": [1500]}})
    assert r.status_code == 201, r.text
    drain(settings)
    rows = client.get(f"/sweeps/{r.json()['id']}/table").json()["rows"]
    assert rows[0]["drive.overburden"] == 1500.0 and isinstance(rows[0]["drive.overburden"], float)


def test_422_messages_are_one_line_without_links(client):
    rid = client.post("/runs", json=SHORT).json()["id"]
    client.post(f"/runs/{rid}/cancel")
    answers = [
        client.post(f"/runs/{rid}/resume", json={"duration": 0.0123}),
        client.post("/sweeps", json={"base": SHORT, "vary": {"run.interval": [0.003]}}),
        client.post("/sweeps", json={"base": SHORT, "vary": {"drive.overburden": [-1]}}),
    ]
    for r in answers:
        assert r.status_code == 422, r.text
        for err in r.json()["detail"]:
            assert "\n" not in err["msg"] and "pydantic.dev" not in err["msg"], err["msg"]


def test_static_files_carry_the_pages_headers_and_docs_are_off(client, settings):
    for path in ("/", "/static/index.html", "/static/app.js"):
        r = client.get(path)
        assert r.status_code == 200, path
        assert r.headers["content-security-policy"].startswith("default-src 'self'"), path
        assert r.headers["x-content-type-options"] == "nosniff", path
        assert r.headers["cache-control"] == "no-cache", path
    for path in ("/docs", "/redoc"):
        assert client.get(path).status_code == 404
    assert client.get("/openapi.json").json()["info"]["title"] == "SNOFLO"
    on = settings.model_copy(update={"api_docs": True})
    with TestClient(create_app(on), base_url="http://localhost") as docs:
        assert docs.get("/docs").status_code == 200


def test_a_host_not_allowed_is_400(settings):
    with TestClient(create_app(settings), base_url="http://rebound.example") as c:
        r = c.get("/health")
        assert r.status_code == 400 and "rebound.example" in r.json()["detail"]
    # as the environment gives them: comma-separated, or a JSON list
    assert Settings(allowed_hosts="a.org, b.org").allowed_hosts == ["a.org", "b.org"]
    assert Settings(allowed_hosts='["a.org"]').allowed_hosts == ["a.org"]
    named = settings.model_copy(update={"allowed_hosts": ["snoflo.example.org"]})
    with TestClient(create_app(named), base_url="http://snoflo.example.org:8000") as c:
        assert c.get("/health").status_code == 200
    with TestClient(create_app(named), base_url="http://localhost") as c:
        assert c.get("/health").status_code == 400


def test_a_sweep_beyond_the_cap_or_of_nothing_is_422_at_vary(settings):
    capped = settings.model_copy(update={"max_sweep_runs": 4})
    with TestClient(create_app(capped), base_url="http://localhost") as c:
        body = {"base": SHORT, "vary": {"drive.overburden": [1e3, 2e3, 3e3], "run.seed": [1, 2]}}
        r = c.post("/sweeps", json=body)
        assert r.status_code == 422
        err = r.json()["detail"][0]
        assert err["loc"] == ["body", "vary"] and err["type"] == "value_error.limit"
        assert err["msg"] == "6 combinations exceed the cap of 4"
        for vary in ({}, {"drive.overburden": []}):
            err = c.post("/sweeps", json={"base": SHORT, "vary": vary}).json()["detail"][0]
            assert err["loc"] == ["body", "vary"]
            assert err["msg"] == "vary needs at least one field with values"
        body["vary"] = {"drive.overburden": [1e3, 2e3]}
        assert c.post("/sweeps", json=body).status_code == 201
