"""Sheared thesis-scene runs: energy balance, determinism, symmetry, search equivalence."""

import copy

import numpy as np
import pytest
from conftest import thesis

from snoflo.solver import Simulation, run_config
from snoflo.solver import run as run_module


def measurements(results):
    return [r["measurements"] for r in results]


def test_energy_balance_closes(short_thesis):
    for row in measurements(run_config(short_thesis)):
        assert row["energy_input"] > 0
        assert row["energy_dissipated"] > 0.9 * row["energy_input"]
        assert abs(row["energy_residual"]) <= 1e-3


def test_same_config_same_bits(short_thesis):
    a, b = Simulation(short_thesis), Simulation(short_thesis)
    for sim in (a, b):
        sim.advance_to(0.01)
    for x, y in zip(a.state, b.state, strict=True):
        assert np.array_equal(x, y)


@pytest.mark.parametrize(
    "extra",
    [{}, {"numerics": {"integrator": "snoflo1988", "contact_law": "snoflo1988"}},
     {"particles": {"friction": 0.4}, "scene": {"polydispersity": 0.2}}],
    ids=["thesis", "faithful", "rough-polydisperse"],
)  # fmt: skip
def test_kernel_call_size_does_not_change_the_run(extra, monkeypatch):
    """Calls are sized by wall time (solver.run.CALL_SECONDS), so their size must not
    matter: one size throughout, another, and the timed sizes give the same bits."""
    config = thesis(**extra, drive={"overburden": 40000}, run={"duration": 0.01, "interval": 0.01})
    states = []
    for fixed in (500_000, 997, None):
        if fixed is not None:
            monkeypatch.setattr(run_module, "EVENTS_PER_CALL", fixed)
            monkeypatch.setattr(run_module, "FIRST_CALL_EVENTS", fixed)
        else:
            monkeypatch.undo()
        sim = Simulation(config)
        sim.advance_to(0.005)
        states.append(sim.state)
    for chunked in states[1:]:
        for x, y in zip(states[0], chunked, strict=True):
            assert np.array_equal(x, y)


@pytest.mark.parametrize("scene", [{}, {"width": 10, "rows": 4, "cols": 10}])  # pairs, cells
def test_all_pairs_and_cell_list_give_the_same_trajectory(scene):
    runs = {}
    for search in ("all_pairs", "cell_list"):
        config = thesis(
            scene=scene,
            drive={"overburden": 15000},
            numerics={"neighbour_search": search},
            run={"duration": 0.01, "interval": 0.01},
        )
        sim = Simulation(config)
        runs[search] = (sim.run().intervals[0]["measurements"], sim.state)
    (m_a, s_a), (m_c, s_c) = runs["all_pairs"], runs["cell_list"]
    assert s_c.counters[0]["rebuilds"] > 10  # the list was rebuilt along the way
    assert np.array_equal(s_a.pos, s_c.pos) and np.array_equal(s_a.vel, s_c.vel)
    assert m_a == m_c


def test_shifting_every_x_leaves_measurements_unchanged():
    config = thesis(drive={"overburden": 40000}, run={"duration": 4e-3, "interval": 2e-3})
    warm = Simulation(config)
    warm.advance_to(2e-3)
    warm.close_interval()  # measure from 2 ms on
    shift = 0.37123 * config.particles.diameter
    period = config.scene.width * config.particles.diameter
    state = warm.state.copy()
    for xy in (state.pos, state.ref_pos):
        xy[:, 0] = np.mod(xy[:, 0] + shift, period)
    state.top["x"] = np.mod(state.top["x"] + shift, period)
    params = warm.params._replace(x_floor=shift)
    moved = Simulation(config, state=state, record=copy.deepcopy(warm.record), params=params)
    for sim in (moved, warm):
        sim.advance_to(2.2e-3)
    moved, base = moved.close_interval()["measurements"], warm.close_interval()["measurements"]
    assert base["steps"] > 1000 and base["contact_time_fraction"] > 0.5
    for name, value in base.items():
        assert moved[name] == pytest.approx(value, rel=1e-6, abs=1e-12, nan_ok=True), name


def test_overlap_counting_of_multi_contacts_includes_the_force_counting(short_thesis):
    for row in measurements(run_config(short_thesis)):
        # every active contact is an overlap, so a multi-contact is a multi-overlap too
        assert row["multi_overlap_time_fraction"] >= row["multi_contact_time_fraction"] > 0
        assert row["multi_overlap_time_fraction"] <= 1.0


@pytest.mark.slow
@pytest.mark.parametrize(
    "numerics",
    [
        # without jumps a Verlet list is only rebuilt after a move
        {"integrator": "verlet", "free_flight": False},
        {"integrator": "verlet", "free_flight": False, "partitions": 2},
        {"integrator": "verlet"},
        {"integrator": "snoflo1988", "max_energy_created": 10.0},
    ],
)
def test_a_pair_list_that_overflows_mid_run_grows_and_changes_nothing(numerics, monkeypatch):
    # the list is cut to what the first build needed, so that later rebuilds overflow; a
    # Verlet rebuild overflows after its move, and that step is finished once the list grew
    from snoflo.solver.params import make_workspace

    config = thesis(
        scene={"width": 40, "rows": 6, "cols": 40, "jitter": 0.02},
        numerics=numerics,
        run={"duration": 0.002, "interval": 0.001},
    )
    finished = []  # whether a Verlet step was pending when the list grew
    real = Simulation._grow_list

    def grow(sim):
        finished.append(bool(sim.workspace.pending[0]["pending"]))
        real(sim)

    monkeypatch.setattr(Simulation, "_grow_list", grow)
    roomy, tight = Simulation(config), Simulation(config)
    n = tight.state.n_pairs
    st = tight.state
    tight.state = st._replace(
        pair_i=st.pair_i[:n].copy(), pair_j=st.pair_j[:n].copy(), pair_hist=st.pair_hist[:n].copy()
    )
    tight.workspace = make_workspace(config.n_free, tight.params, n)
    a, b = roomy.run().intervals, tight.run().intervals
    assert len(tight.state.pair_i) > n  # it did overflow and grow
    if not numerics.get("free_flight", True):
        assert any(finished)
    if numerics["integrator"] == "snoflo1988":  # it rebuilds at the start of a step
        assert finished and not any(finished)
    assert [r["measurements"] for r in a] == [r["measurements"] for r in b]
    assert np.array_equal(roomy.state.pos, tight.state.pos)
    assert np.array_equal(roomy.state.vel, tight.state.vel)
