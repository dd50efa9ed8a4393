"""What the web page reads, through TestClient: the page and its files, the config's schema,
a run's config, runs newest first, the sweep list, the thesis's values beside a sweep that
reproduces one of its tables, and the SVG plots (their points checked against the data)."""

import csv
import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from conftest import drain

from snoflo.service.settings import Settings
from snoflo.service.thesis import matching_table
from snoflo.solver.config import RunConfig
from snoflo.solver.outputs import MEASUREMENTS, PROFILES, TABLE_COLUMNS

SHORT = {"run": {"duration": 0.02, "interval": 0.005}}
FAITHFUL = {
    "numerics": {"integrator": "snoflo1988", "contact_law": "snoflo1988"},
    "particles": {"k_unload": 100000.0},
    "drive": {"shear_speed_d_per_s": 5000},
    "run": {"duration": 0.01, "interval": 0.005},
}
THESIS_CSV = Path(__file__).parents[1] / "solver" / "data"
SVG_NS = {"svg": "http://www.w3.org/2000/svg"}


@pytest.fixture
def settings(tmp_path):
    return Settings(data_dir=tmp_path, max_disks=1000, heartbeat_seconds=0.05)


def test_the_page_and_its_files_are_served_from_the_package(client):
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    csp = page.headers["content-security-policy"]
    assert "default-src 'self'" in csp and "script-src 'self'" in csp
    # everything the page loads is its own: no scheme, no other host
    for ref in re.findall(r'(?:src|href)="([^"]+)"', page.text):
        assert ref.startswith(("/", "#")), ref
    for name, kind in (("app.js", "javascript"), ("app.css", "text/css")):
        r = client.get(f"/static/{name}")
        assert r.status_code == 200 and kind in r.headers["content-type"]
        assert "http://" not in r.text and "https://" not in r.text
    assert client.get("/static/nothing.js").status_code == 404
    assert "/" not in client.get("/openapi.json").json()["paths"]


def test_the_schema_is_the_configs_and_every_field_has_a_default(client):
    schema = client.get("/config/schema").json()
    assert schema == json.loads(json.dumps(RunConfig.model_json_schema()))
    for section in schema["properties"].values():
        sub = schema["$defs"][section["$ref"].split("/")[-1]]
        for name, field in sub["properties"].items():
            assert "default" in field and field.get("description"), name


def test_a_runs_config_is_the_one_submitted_with_every_field_filled(client):
    run_id = client.post("/runs", json={"drive": {"overburden": 7000}, **SHORT}).json()["id"]
    config = client.get(f"/runs/{run_id}/config").json()
    expected = RunConfig.model_validate({"drive": {"overburden": 7000}, **SHORT})
    assert RunConfig.model_validate(config).content_hash() == expected.content_hash()
    assert config["drive"]["overburden"] == 7000 and config["scene"]["width"] == 4
    assert client.get(f"/runs/{'0' * 32}/config").status_code == 404


def test_runs_newest_first_and_by_status(client, settings):
    ids = [
        client.post("/runs", json={"run": {"duration": 0.01 * (k + 1), "interval": 0.005}}).json()[
            "id"
        ]
        for k in range(3)
    ]
    newest = [r["id"] for r in client.get("/runs?order=desc").json()["data"]]
    oldest = [r["id"] for r in client.get("/runs").json()["data"]]
    assert newest == ids[::-1] and oldest == ids
    client.post(f"/runs/{ids[0]}/cancel")
    assert [r["id"] for r in client.get("/runs?status=cancelled&order=desc").json()["data"]] == [
        ids[0]
    ]
    assert client.get("/runs?order=sideways").status_code == 422


def test_sweeps_are_listed_newest_first_with_their_counts(client, settings):
    first = client.post(
        "/sweeps", json={"base": SHORT, "vary": {"drive.overburden": [2000, 40000]}}
    ).json()
    second = client.post("/sweeps", json={"base": SHORT, "vary": {"run.seed": [1, 2, 3]}}).json()
    listed = client.get("/sweeps").json()
    assert [s["id"] for s in listed["data"]] == [second["id"], first["id"]]
    assert listed["data"][1]["vary"] == {"drive.overburden": [2000, 40000]}
    assert listed["data"][0]["runs"] == 3 and listed["data"][0]["counts"] == {"queued": 3}
    assert listed["data"][0]["progress"] == 0
    drain(settings)
    done = client.get("/sweeps").json()["data"]
    assert done[0]["counts"] == {"completed": 3} and done[0]["progress"] == 1.0
    assert client.get("/sweeps?limit=1").json()["count"] == 1


def _thesis_rows(name):
    lines = [ln for ln in (THESIS_CSV / f"{name}.csv").read_text().splitlines()]
    return list(csv.DictReader(ln for ln in lines if ln and not ln.startswith("#")))


def test_a_table_1_sweep_carries_the_thesiss_values_beside_each_row(client, settings):
    sweep = client.post(
        "/sweeps", json={"base": FAITHFUL, "vary": {"drive.overburden": [2000, 40000, 3000]}}
    ).json()
    drain(settings)
    table = client.get(f"/sweeps/{sweep['id']}/table").json()
    assert table["thesis_table"].startswith("thesis-table1")
    by_p = {float(r["overburden_pa"]): r for r in _thesis_rows("thesis-table1")}
    for row in table["rows"]:
        p = row["drive.overburden"]
        if p not in by_p:  # 3 kPa is not one of the thesis's overburdens
            assert row["thesis"] is None
            continue
        a, b = float(by_p[p]["stress_ratio_1"]), float(by_p[p]["stress_ratio_2"])
        assert row["thesis"]["stress_ratio"]["mean"] == pytest.approx((a + b) / 2)
        assert row["thesis"]["stress_ratio"]["uncertainty"] == pytest.approx(abs(a - b) / 2)
        assert "multi_stress_ratio" not in row["thesis"]  # table 1 does not report M/N


def test_which_sweeps_are_thesis_tables():
    table2 = {"base": {"drive": {"overburden": 2000}}, "vary": {"drive.shear_speed_d_per_s": [1]}}
    assert matching_table(table2).name == "thesis-table2"
    assert matching_table({"base": {}, "vary": {"drive.overburden": [1]}}).name == "thesis-table1"
    # another speed, another scene, two varied fields, another parameter: none of the tables
    slower = {"base": {"drive": {"shear_speed": 2.0}}, "vary": {"drive.overburden": [1]}}
    wider = {"base": {"scene": {"width": 8}}, "vary": {"drive.overburden": [1]}}
    two = {"base": {}, "vary": {"drive.overburden": [1], "run.seed": [1]}}
    seeds = {"base": {}, "vary": {"run.seed": [1]}}
    heavier = {"base": {"drive": {"overburden": 4000}}, "vary": {"drive.shear_speed_d_per_s": [1]}}
    for spec in (slower, wider, two, seeds, heavier):
        assert matching_table(spec) is None, spec


def _points(svg: bytes, gid: str) -> list[tuple[float, float]]:
    """Marker positions (x, y in SVG coordinates) of the artist drawn with this gid."""
    root = ET.fromstring(svg)
    group = root.find(f".//svg:g[@id='{gid}']", SVG_NS)
    assert group is not None, f"no {gid} in the plot"
    return [(float(u.get("x")), float(u.get("y"))) for u in group.iterfind(".//svg:use", SVG_NS)]


def _same_order(values, points):
    """Higher values sit higher on the plot (SVG y grows downwards), point by point."""
    ys = [y for _, y in points]
    for i in range(len(values)):
        for j in range(len(values)):
            if values[i] > values[j] + 1e-12 * abs(values[j]):
                assert ys[i] < ys[j], (values, ys)


@pytest.mark.slow
def test_run_plots_show_each_completed_interval(client, settings):
    run_id = client.post("/runs", json=SHORT).json()["id"]
    assert client.get(f"/runs/{run_id}/plots/stress_ratio.svg").status_code == 409
    drain(settings)
    summary = client.get(f"/runs/{run_id}/summary").json()
    for quantity in ("stress_ratio", "flow_depth_d", "energy_residual"):
        r = client.get(f"/runs/{run_id}/plots/{quantity}.svg")
        assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"
        assert r.headers["cache-control"] == "no-cache"
        values = [iv[quantity] for iv in summary["intervals"]]
        points = _points(r.content, "intervals")
        assert len(points) == len(values) == 4
        assert [x for x, _ in points] == sorted(x for x, _ in points)  # in time order
        _same_order(values, points)
    for name in PROFILES:
        r = client.get(f"/runs/{run_id}/plots/{name}.svg")
        assert r.status_code == 200 and ET.fromstring(r.content) is not None
    assert client.get(f"/runs/{run_id}/plots/nothing.svg").status_code == 422
    assert client.get(f"/runs/{'0' * 32}/plots/stress_ratio.svg").status_code == 404
    assert set(MEASUREMENTS) >= set(TABLE_COLUMNS)


def test_sweep_plots_show_each_run_and_the_thesis_beside(client, settings):
    sweep = client.post(
        "/sweeps", json={"base": FAITHFUL, "vary": {"drive.overburden": [40000, 2000]}}
    ).json()
    drain(settings)
    table = client.get(f"/sweeps/{sweep['id']}/table").json()
    r = client.get(f"/sweeps/{sweep['id']}/plots/stress_ratio.svg")
    assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"
    ours = _points(r.content, "ours")
    thesis = _points(r.content, "thesis")
    assert len(ours) == len(thesis) == 2
    rows = sorted(table["rows"], key=lambda row: row["drive.overburden"])  # drawn in x order
    _same_order([row["stress_ratio"]["mean"] for row in rows], ours)
    _same_order([row["thesis"]["stress_ratio"]["mean"] for row in rows], thesis)
    assert ours[0][0] < ours[1][0] and math.isclose(ours[0][0], thesis[0][0])
    bad = client.get(f"/sweeps/{sweep['id']}/plots/stress_ratio.svg?against=run.seed")
    assert bad.status_code == 422 and "drive.overburden" in bad.json()["detail"][0]["msg"]
    assert client.get(f"/sweeps/{sweep['id']}/plots/steps.svg").status_code == 422
    assert client.get(f"/sweeps/{'0' * 32}/plots/stress_ratio.svg").status_code == 404


@pytest.mark.slow
def test_a_rheology_runs_plots_and_the_names_it_shares(client, settings):
    rough = {
        "scene": {"width": 8, "rows": 12, "cols": 6},
        "particles": {"friction": 0.4},
        "run": {"duration": 0.01, "interval": 0.005, "wall_exclusion_d": 2},
    }
    rough_id = client.post("/runs", json=rough).json()["id"]
    smooth_id = client.post("/runs", json=SHORT).json()["id"]
    drain(settings)
    summary = client.get(f"/runs/{rough_id}/summary").json()
    for name in ("friction_coefficient.svg", "inertial_number.svg", "sigma_xy.svg", "spin.svg"):
        assert client.get(f"/runs/{rough_id}/plots/{name}").status_code == 200, name
    # solid_fraction is a profile and a central-layer value: kind= says which
    interval = client.get(f"/runs/{rough_id}/plots/solid_fraction.svg?kind=interval")
    profile = client.get(f"/runs/{rough_id}/plots/solid_fraction.svg")
    assert interval.status_code == profile.status_code == 200
    points = _points(interval.content, "intervals")
    assert len(points) == len(summary["intervals"]) == 2
    # a smooth run measures none of it: 422 naming it, never a 500
    bad = client.get(f"/runs/{smooth_id}/plots/friction_coefficient.svg")
    assert bad.status_code == 422 and "friction_coefficient" in bad.json()["detail"][0]["msg"]
    assert client.get(f"/runs/{smooth_id}/plots/sigma_xy.svg").status_code == 422


def test_the_statuses_the_page_is_given_are_what_the_routes_do(client, settings):
    said = client.get("/statuses").json()
    assert said["statuses"] == ["queued", "running", "completed", "failed", "cancelled"]
    run_id = client.post("/runs", json=SHORT).json()["id"]
    assert "queued" in said["cancellable"]
    assert client.post(f"/runs/{run_id}/cancel").json()["status"] == "cancelled"
    assert "cancelled" in said["resumable"] and "cancelled" not in said["cancellable"]
    # a cancel of a run that is not cancellable leaves it as it is
    assert client.post(f"/runs/{run_id}/cancel").json()["status"] == "cancelled"
    assert client.post(f"/runs/{run_id}/resume").json()["status"] == "queued"
    drain(settings)
    assert "completed" in said["resumable"] and "completed" not in said["cancellable"]
    assert client.post(f"/runs/{run_id}/cancel").json()["status"] == "completed"


def test_every_quantity_has_a_label_and_the_plots_use_it(client, settings):
    quantities = client.get("/quantities").json()["quantities"]
    names = [q["name"] for q in quantities if q["kind"] == "interval"]
    assert names[: len(MEASUREMENTS)] == list(MEASUREMENTS)
    assert [q["name"] for q in quantities if q["kind"] == "profile"][:3] == list(PROFILES)
    run_id = client.post("/runs", json=SHORT).json()["id"]
    drain(settings)
    depth = next(q for q in quantities if q["name"] == "flow_depth_d")
    assert depth["axis_label"] == "flow depth [d]"
    svg = client.get(f"/runs/{run_id}/plots/flow_depth_d.svg").text
    assert "flow depth [d]" in svg
