"""The central layer's rheology: the formulas on known sums, the momentum balance (mu in the
bulk equals the wall's S/N), the load carried through the layer, and that measuring changes
nothing of the run."""

import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from snoflo.solver import RunConfig, run_config
from snoflo.solver import records as rec
from snoflo.solver.outputs import RHEOLOGY_MEASUREMENTS, RHEOLOGY_PROFILES
from snoflo.solver.params import make_params
from snoflo.solver.rheology import Layer, central_layer
from snoflo.solver.run import Simulation
from snoflo.solver.summary import to_csv
from snoflo.storage.results import read_results
from snoflo.storage.runner import run_to_directory
from snoflo.storage.summary import load_summary

DENSE = {
    "scene": {"polydispersity": 0.2, "width": 10, "rows": 20, "cols": 8},
    "particles": {"friction": 0.4},
    "drive": {"overburden": 15000},
    "run": {"duration": 0.2, "interval": 0.02, "wall_exclusion_d": 3, "warmup_intervals": 4},
}


def test_the_layer_formulas_on_known_sums():
    config = RunConfig.model_validate({"run": {"rheology": True}})
    prm = make_params(config)
    h, period, d = prm.bin_h, prm.period, prm.d
    bins = 40
    rheo = np.zeros(bins, dtype=rec.RHEO)
    y = (np.arange(bins) + 0.5) * h
    T, gamma, m = 2.0, 300.0, 1e-3  # sampled time [s], shear rate [1/s], mass per bin
    rheo["disks"] = 2.0 * T
    rheo["mass"] = m * T
    rheo["mvx"] = m * T * gamma * y  # mean vx = gamma y: no fluctuation
    rheo["mvxx"] = m * T * (gamma * y) ** 2
    rheo["cyy"] = 5.0 * period * h * T  # sigma_yy = 5 N/m in every bin
    rheo["cxy"] = -2.0 * period * h * T  # sigma_xy = -2 N/m
    rheo["contacts"] = 3.0 * T
    rheo["sliding"] = 1.0 * T
    rheo["rattlers"] = 0.5 * T  # a quarter of the disks
    rheo["held_bonds"] = 4.5 * T  # three contacts each for the others
    exclusion, y_top = 1.0 * d, 9.0 * d
    area = np.full(bins, 0.3 * period * h * T)  # the disks' area in each bin x dt
    got, profiles = central_layer(rheo, area, prm, Layer(T, y_top, exclusion, d))
    assert set(got) == set(RHEOLOGY_MEASUREMENTS)
    assert got["pressure"] == pytest.approx(5.0)
    assert got["friction_coefficient"] == pytest.approx(0.4)
    assert got["shear_rate"] == pytest.approx(gamma)
    rho = prm.mass / (math.pi * d * d / 4)
    assert got["inertial_number"] == pytest.approx(gamma * d * math.sqrt(rho / 5.0))
    assert got["solid_fraction"] == pytest.approx(0.3)
    assert got["coordination_number"] == pytest.approx(3.0)
    assert got["rattler_fraction"] == pytest.approx(0.25)
    assert got["sliding_fraction"] == pytest.approx(1 / 3)
    np.testing.assert_allclose(profiles["sigma_yy"], 5.0)
    np.testing.assert_allclose(profiles["shear_rate"], gamma)
    assert set(RHEOLOGY_PROFILES) <= set(profiles)
    # a layer thinner than the two excluded walls measures nothing
    none, _ = central_layer(rheo, area, prm, Layer(T, 1.5 * d, exclusion, d))
    assert all(math.isnan(v) for v in none.values())


def test_the_layer_temperature_is_the_velocity_variance_about_each_bins_mean_flow():
    """Two disks of equal mass per bin with vx = u_b +- a and vy = +-c: T = (a^2 + c^2) / 2,
    whatever each bin's mean flow u_b."""
    config = RunConfig.model_validate({"run": {"rheology": True}})
    prm = make_params(config)
    h, d = prm.bin_h, prm.d
    bins, T, m, a, c = 40, 2.0, 1e-3, 0.3, 0.1
    rheo = np.zeros(bins, dtype=rec.RHEO)
    u = 50.0 * (np.arange(bins) + 0.5) * h  # the bins' mean flow [m/s]
    rheo["disks"] = 2.0 * T
    rheo["mass"] = 2.0 * m * T
    rheo["mvx"] = m * T * ((u + a) + (u - a))
    rheo["mvxx"] = m * T * ((u + a) ** 2 + (u - a) ** 2)
    rheo["mvyy"] = 2.0 * m * T * c * c
    rheo["cyy"] = 5.0 * prm.period * h * T
    got, _ = central_layer(rheo, np.zeros(bins), prm, Layer(T, 9.0 * d, 1.0 * d, d))
    assert got["granular_temperature"] == pytest.approx(0.5 * (a * a + c * c))


@pytest.fixture(scope="module")
def dense_rows():
    return [iv["measurements"] for iv in run_config(RunConfig.model_validate(DENSE))]


@pytest.mark.slow
def test_mu_in_the_bulk_is_the_walls_stress_ratio(dense_rows):
    """Momentum balance: with no bulk force the shear stress is the same across the gap, so
    -sigma_xy / sigma_yy of the central layer equals the top block's S/N wherever the layer is
    dense enough to carry the load through its contacts."""
    p_d = DENSE["drive"]["overburden"] * 1e-3
    dense = [r for r in dense_rows[4:] if r["pressure"] > 0.5 * p_d]
    assert len(dense) >= 3
    for r in dense:
        assert r["friction_coefficient"] == pytest.approx(r["stress_ratio"], rel=0.06), r


@pytest.mark.slow
def test_the_layer_carries_the_blocks_weight(dense_rows):
    """The mean sigma_yy over the run after warm-up is the overburden per unit length, P d
    (the block's weight over the cell's width), within the spread of its intervals."""
    p_d = DENSE["drive"]["overburden"] * 1e-3
    pressures = np.array([r["pressure"] for r in dense_rows[4:]])
    err = pressures.std(ddof=1) / math.sqrt(len(pressures))
    assert abs(pressures.mean() - p_d) < max(3 * err, 0.15 * p_d)
    for r in dense_rows[4:]:
        assert 0.6 < r["solid_fraction"] < 0.85 and 0 <= r["sliding_fraction"] <= 1


def test_the_layer_temperature_agrees_with_the_temperature_profiles_sums():
    """Two accumulations of one thing: for equal disks the central layer's temperature (mass
    moments, solver.rheology) is the one the profile's own sums (solver.events) give over
    the same bins, each bin's variance about its mean flow weighted by its disk count."""
    run = {"duration": 0.04, "interval": 0.02, "rheology": True, "wall_exclusion_d": 1}
    config = RunConfig.model_validate({"drive": {"overburden": 15000}, "run": run})
    sim = Simulation(config)
    prm, exclusion = sim.params, config.run.wall_exclusion_d * sim.params.d
    for k in (1, 2):
        sim.advance_to(k * config.run.interval)
        profile = sim.state.profile.copy()
        row = sim.close_interval()["measurements"]
        lo = np.arange(len(profile)) * prm.bin_h
        y_top = row["flow_depth_d"] * prm.d
        seen = (lo >= exclusion) & (lo + prm.bin_h <= y_top - exclusion) & (profile["count"] > 0)
        p = profile[seen]
        spread = p["vx2"] - p["vx"] ** 2 / p["count"] + p["vy2"] - p["vy"] ** 2 / p["count"]
        expected = 0.5 * spread.sum() / p["count"].sum()
        assert row["granular_temperature"] == pytest.approx(expected, rel=1e-9)


@pytest.mark.slow
def test_the_coordination_number_leaves_the_rattlers_out():
    """One sample at the interval's end (profile_every = interval): the central layer's
    coordination number and rattler share are those of the force-bearing contacts counted
    here from the state itself, disk by disk."""
    run = {"duration": 0.1, "interval": 0.05, "profile_every": 0.05, "wall_exclusion_d": 2}
    config = RunConfig.model_validate({**DENSE, "run": run})
    sim = Simulation(config)
    sim.advance_to(0.05)
    sim.close_interval()  # the lattice settling
    sim.advance_to(0.1)
    st, prm = sim.state.copy(), sim.params
    row = sim.close_interval()["measurements"]
    n = len(st.pos)
    z = np.zeros(n, dtype=int)
    for p in range(st.n_pairs):
        i, j = int(st.pair_i[p]), int(st.pair_j[p])
        if st.pair_hist["f"][p] <= 0.0:
            continue
        if j < n:
            dx, reach = st.pos[j] - st.pos[i], st.radius[i] + st.radius[j]
        else:
            k = j - n
            wall = (k % prm.n_wall + 0.5) * prm.d
            x = wall + (prm.x_floor if k < prm.n_wall else st.top[0]["x"])
            y = 0.0 if k < prm.n_wall else st.top[0]["y"]
            dx, reach = np.array([x, y]) - st.pos[i], st.radius[i] + 0.5 * prm.d
        dx[0] -= prm.period * round(dx[0] / prm.period)
        if np.hypot(*dx) < reach:
            z[i] += 1
            if j < n:
                z[j] += 1
    exclusion, y_top = 2 * prm.d, row["flow_depth_d"] * prm.d
    b = (st.pos[:, 1] / prm.bin_h).astype(int)
    lo = b * prm.bin_h
    inside = (lo >= exclusion) & (lo + prm.bin_h <= y_top - exclusion)
    held = inside & (z >= 2)
    assert inside.sum() > 20 and held.sum() > 0
    assert row["coordination_number"] == pytest.approx(z[held].sum() / held.sum(), rel=1e-12)
    assert row["rattler_fraction"] == pytest.approx((inside & (z < 2)).sum() / inside.sum())


def test_measuring_changes_nothing_of_the_run(tmp_path):
    base = {"drive": {"overburden": 15000}, "run": {"duration": 0.02, "interval": 0.01}}
    plain = run_config(RunConfig.model_validate(base))
    measured = run_config(
        RunConfig.model_validate({**base, "run": {**base["run"], "rheology": True}})
    )
    for a, b in zip(plain, measured, strict=True):
        assert {k: b["measurements"][k] for k in a["measurements"]} == a["measurements"]
        assert set(b["measurements"]) - set(a["measurements"]) == set(RHEOLOGY_MEASUREMENTS)
        for name, profile in a["profiles"].items():
            np.testing.assert_array_equal(b["profiles"][name], profile)


def test_the_results_summary_and_csv_hold_it_only_where_measured(tmp_path):
    run = {"duration": 0.02, "interval": 0.01}
    run_to_directory(RunConfig.model_validate({"run": run}), tmp_path / "plain")
    rough = {"particles": {"friction": 0.4}, "run": run}
    run_to_directory(RunConfig.model_validate(rough), tmp_path / "rough")
    plain, with_it = read_results(tmp_path / "plain"), read_results(tmp_path / "rough")
    assert "inertial_number" not in plain["intervals"][0]
    assert "sigma_xy" not in plain["profiles"]
    assert set(RHEOLOGY_MEASUREMENTS) <= set(with_it["intervals"][0])
    assert set(RHEOLOGY_PROFILES) <= set(with_it["profiles"])
    summary = load_summary(tmp_path / "rough")
    assert "friction_coefficient" in summary["mean"]
    assert "friction_coefficient" in to_csv(summary).splitlines()[0]


def test_a_sweep_through_the_service_gives_a_mu_of_i_table(tmp_path):
    """The example's cell, made small and short, swept over shear speeds through the API:
    the table holds I and mu per run (warm-up left out), in JSON, CSV and markdown."""
    from fastapi.testclient import TestClient

    from snoflo.service.api.main import create_app
    from snoflo.service.registry import Registry
    from snoflo.service.settings import Settings
    from snoflo.service.worker import Worker
    from snoflo.solver.config import load_config

    example = load_config(Path(__file__).parents[1] / "examples" / "rheology.toml")
    assert example.rheology and example.particles.friction == 0.4
    base = example.model_dump(mode="json")
    base["scene"].update(width=8, rows=12, cols=6)
    base["run"].update(duration=0.02, interval=0.005, warmup_intervals=1, wall_exclusion_d=2)
    settings = Settings(data_dir=tmp_path, max_disks=1000, heartbeat_seconds=0.05)
    with TestClient(create_app(settings), base_url="http://localhost") as client:
        body = {"base": base, "vary": {"drive.shear_speed_d_per_s": [1000, 5000]}}
        sweep = client.post("/sweeps", json=body).json()
        Worker(Registry(tmp_path), settings).run(burst=True)
        table = client.get(f"/sweeps/{sweep['id']}/table").json()
        assert [r["status"] for r in table["rows"]] == ["completed", "completed"]
        for row in table["rows"]:
            assert len(row["inertial_number"]["intervals"]) == 3  # four less the warm-up
            assert row["inertial_number"]["mean"] > 0
            assert 0 < row["friction_coefficient"]["mean"] < 1.5
        assert (
            "inertial_number_mean"
            in client.get(f"/sweeps/{sweep['id']}/table?format=csv").text.splitlines()[0]
        )
        assert (
            "friction_coefficient"
            in client.get(f"/sweeps/{sweep['id']}/table?format=markdown").text
        )
        plot = client.get(f"/sweeps/{sweep['id']}/plots/friction_coefficient.svg")
        assert plot.status_code == 200 and plot.headers["content-type"] == "image/svg+xml"
        # every quantity a rheology run's summary reports is described, with label and unit
        known = {(q["kind"], q["name"]): q for q in client.get("/quantities").json()["quantities"]}
        run_id = sweep["runs"][0]
        summary = client.get(f"/runs/{run_id}/summary").json()
        reported = {("interval", name) for name in summary["intervals"][0]} - {
            ("interval", "t_start"), ("interval", "t_end")}  # fmt: skip
        with h5py.File(tmp_path / "runs" / run_id / "results.h5") as f:
            reported |= {("profile", name) for name in f["profiles"] if name != "y_d"}
        assert len(reported) > 30 and reported <= set(known), reported - set(known)
        for key in reported:
            assert known[key]["label"] and "unit" in known[key] and known[key]["description"]
