"""The linear spring-dashpot in sheared scenes: the energy balance closes with its damping (smooth,
frictional and polydisperse), runs repeat and resume bit for bit, and its contacts pull near their
end, unclipped. The law itself is tested in test_contact_law.py, its
collision in test_collision.py."""

import numpy as np
import pytest
from test_storage import assert_same_run

from snoflo.solver import RunConfig
from snoflo.solver.run import Simulation
from snoflo.storage.runner import resume_directory, run_to_directory

DASHPOT = {"numerics": {"contact_law": "linear_dashpot"}}
ROUGH_SIZES = {
    "particles": {"friction": 0.4},
    "scene": {"polydispersity": 0.2, "width": 10, "rows": 6, "cols": 8},
}


def _config(extra=None, run=None):
    data = {**DASHPOT, **(extra or {}), "drive": {"overburden": 15000}}
    data["run"] = run or {"duration": 0.04, "interval": 0.01}
    return RunConfig.model_validate(data)


@pytest.mark.parametrize("extra", [{}, ROUGH_SIZES], ids=["smooth", "rough-polydisperse"])
def test_the_energy_balance_closes_with_the_dashpot(extra):
    sim = Simulation(_config(extra))
    rows = [iv["measurements"] for iv in sim.run().intervals]
    assert sum(r["energy_dissipated"] for r in rows) > 0.5 * sum(r["energy_input"] for r in rows)
    for r in rows:
        assert abs(r["energy_residual"]) < 1e-3, r


def test_a_dashpot_run_is_a_pure_function_of_its_config():
    a, b = Simulation(_config(ROUGH_SIZES)), Simulation(_config(ROUGH_SIZES))
    for sim in (a, b):
        sim.advance_to(0.005)
    for x, y in zip(a.state, b.state, strict=True):
        assert np.array_equal(x, y)
    hysteretic = Simulation(RunConfig.model_validate({**ROUGH_SIZES,
                                                      "drive": {"overburden": 15000}}))  # fmt: skip
    hysteretic.advance_to(0.005)
    assert not np.array_equal(a.state.pos, hysteretic.state.pos)  # the law is in use


def test_the_dashpot_pulls_near_the_end_of_some_contacts():
    """In a sheared scene some contacts end with the damper pulling (F < 0 while the disks
    overlap), as LAMMPS's gran/hooke does: nothing clips the force."""
    sim = Simulation(_config(ROUGH_SIZES))
    pulled = False
    for k in range(1, 41):
        sim.advance_to(k * 2.5e-4)
        s = sim.state
        pulled = pulled or bool(np.any(s.pair_hist["f"][: s.n_pairs] < 0.0))
    assert pulled


@pytest.mark.slow
def test_a_dashpot_run_resumes_bit_identically(tmp_path):
    config = _config(ROUGH_SIZES, {"duration": 0.02, "interval": 0.005,
                                   "checkpoint_every": 0.0025})  # fmt: skip
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    run_to_directory(config, whole)
    run_to_directory(config.with_duration(0.01), cut)
    resume_directory(cut, duration=0.02)
    assert_same_run(cut, whole)
