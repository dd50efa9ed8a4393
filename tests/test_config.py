"""Config validation: defaults are the thesis, bad input names its field and bound."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from pydantic import ValidationError

from snoflo.solver import RunConfig, load_config
from snoflo.solver.config import canonical_json


def test_defaults_are_the_thesis_scene():
    c = RunConfig()
    assert (c.scene.width, c.scene.rows, c.scene.cols) == (4, 3, 3)
    assert c.shear_speed == 5.0 and c.particles.k2 == pytest.approx(91836.73, rel=1e-6)
    assert c.top_mass == pytest.approx(8.1549e-4, rel=1e-4)  # P W d^2 / g
    assert c.expected_steps == pytest.approx(1e7)
    assert c.n_intervals == 2


def test_alternative_spellings_give_the_same_run():
    a = RunConfig.model_validate({"drive": {"shear_speed_d_per_s": 5000}})
    b = RunConfig.model_validate({"particles": {"k_unload": 45000 / 0.49}})
    assert a.shear_speed == 5.0
    assert b.particles.k2 == RunConfig().particles.k2


@pytest.mark.parametrize(
    "data, field, bound",
    [
        (
            {"particles": {"diameter": -1}},
            "particles.diameter",
            "greater than or equal to 0.000000001",
        ),
        (
            {"particles": {"restitution": 5e-324}},
            "particles.restitution",
            "greater than or equal to 0.01",
        ),
        ({"scene": {"cols": 5}}, "scene.cols = 5 is wider than the cell", "scene.width = 4"),
        ({"scene": {"width": 2}}, "scene.width", "greater than or equal to 3"),
        ({"run": {"duration": 1.0, "interval": 0.3}}, "run.duration", "whole number"),
        ({"particles": {"k_unload": 1000}}, "particles.k_unload", "must be >= particles.k_load"),
        ({"particles": {"restitution": 0.5, "k_unload": 2e5}}, "particles.restitution", "not both"),
        (
            {"numerics": {"contact_law": "linear_dashpot"}, "particles": {"k_unload": 2e5}},
            "particles.k_unload",
            "no unloading stiffness",
        ),
        (
            {"numerics": {"contact_law": "linear_dashpot", "dt": 4.5e-6}},
            "numerics.dt",
            "damping ratio 0.113",
        ),
        ({"scene": {"rows": 10000, "cols": 1000, "width": 1000}}, "free disks", "exceeds"),
        (
            {"numerics": {"dt": 1e-3}, "run": {"duration": 1e4, "interval": 1e4}},
            "numerics.dt",
            "stability limit",
        ),
        (
            {"numerics": {"dt": 1e-12}, "run": {"duration": 100, "interval": 100}},
            "steps",
            "exceeds",
        ),
        ({"drive": {"pressure": 3}}, "drive.pressure", "Extra inputs are not permitted"),
        ({"run": {"interval": 5e-324}}, "run.interval", "more than 1000000 intervals"),
        (
            {"run": {"checkpoint_every": 1e-9}},
            "run.checkpoint_every",
            "more than 1000000 boundaries",
        ),
    ],
)
def test_invalid_input_names_field_and_bound(data, field, bound):
    with pytest.raises(ValidationError) as err:
        RunConfig.model_validate(data)
    text = str(err.value)
    assert field.split(".")[-1] in text and bound in text


def test_toml_and_json_load_alike(tmp_path):
    (tmp_path / "a.toml").write_text("[drive]\noverburden = 15000\n[run]\nseed = 3\n")
    (tmp_path / "a.json").write_text(
        json.dumps({"drive": {"overburden": 15000}, "run": {"seed": 3}})
    )
    a, b = load_config(tmp_path / "a.toml"), load_config(tmp_path / "a.json")
    assert a == b and a.content_hash() == b.content_hash()
    assert a.content_hash() != RunConfig().content_hash()
    with pytest.raises(ValueError, match="end in .toml or .json"):
        load_config(tmp_path / "a.yaml")


def test_hashes_of_configs_stored_before_partitions_are_kept():
    # the hashes this config had before numerics.partitions existed (version 0.1.0): run
    # directories and registry rows written then must still match
    config = RunConfig.model_validate({"drive": {"overburden": 15000}})
    assert (
        config.content_hash() == "aadc9bd58a416eb58bf71bf8b7d899ee55be13e97ce4f53376d87646f57b3580"
    )
    assert (
        config.trajectory_hash()
        == "17aa38bc2e496b0a8c59d4942fa8f91aeccf5c0d02a665cc73800d8f8fd7a3a9"
    )
    two = RunConfig.model_validate({"drive": {"overburden": 15000}, "numerics": {"partitions": 2}})
    assert two.content_hash() != config.content_hash()
    assert two.trajectory_hash() != config.trajectory_hash()
    assert RunConfig.model_validate_json(canonical_json(two)) == two


def test_derived_values_are_exposed():
    d = RunConfig().derived()
    assert d["contact_time"] == pytest.approx(6.2941e-6, rel=1e-4)
    assert d["contact_time_wall"] == pytest.approx(8.9012e-6, rel=1e-4)
    assert d["dt_over_tc"] == pytest.approx(0.015888, rel=1e-4)
    assert d["stability_limit"] == pytest.approx(0.5243, rel=1e-3)


def _spectral_radius(omega_dt: float, zeta: float) -> float:
    """Growth per step of the damped spring x'' = -x - 2 zeta x' (omega = 1) under velocity
    Verlet with the damping on the move's mean velocity v + a dt / 2, as the kernels step it."""
    h = omega_dt
    columns = []
    for x, v, a in np.eye(3):
        x1 = x + h * v + 0.5 * h * h * a
        a1 = -x1 - 2.0 * zeta * (v + 0.5 * h * a)
        columns.append((x1, v + 0.5 * h * (a + a1), a1))
    return float(max(abs(np.linalg.eigvals(np.array(columns).T))))


def test_dashpot_contact_time_and_stability_limit():
    config = RunConfig.model_validate({"numerics": {"contact_law": "linear_dashpot"}})
    d = config.derived()
    assert "k_unload" not in d and d["damping_ratio"] == pytest.approx(0.1128085, rel=1e-6)
    omega = math.sqrt(45000.0 / 2.5e-7)  # two free disks, mu = m / 2
    assert d["contact_time"] == pytest.approx(math.pi / omega / math.sqrt(1 - 0.1128085**2))
    # the limit is where the step's amplification first exceeds one
    limit = d["stability_limit"] * d["contact_time"] * omega
    assert _spectral_radius(0.999 * limit, d["damping_ratio"]) <= 1.0 + 1e-12
    assert _spectral_radius(1.001 * limit, d["damping_ratio"]) > 1.0 + 1e-6


@pytest.mark.slow
def test_validating_a_config_and_serving_the_api_load_no_kernel():
    code = (
        "import sys\n"
        "from snoflo.solver.config import RunConfig\n"
        "RunConfig.model_validate({'drive': {'overburden': 15000}}).content_hash()\n"
        "import snoflo.service.api.main\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'llvmlite')))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_hashes_are_computed_once_and_copies_are_validated():
    config = RunConfig.model_validate({"drive": {"overburden": 15000}})
    assert config.content_hash() is config.content_hash()
    longer = config.model_copy(update={"run": {**config.run.model_dump(), "duration": 2.0}})
    assert longer.run.duration == 2.0 and longer.content_hash() != config.content_hash()
    assert longer.trajectory_hash() == config.trajectory_hash()
    with pytest.raises(ValidationError):
        config.model_copy(update={"run": {**config.run.model_dump(), "interval": 3.0}})


def test_settings_travel_to_a_worker_through_its_environment(monkeypatch, tmp_path):
    """What `snoflo serve` was given reaches the worker processes: the environment built
    from the settings reads back as the same settings."""
    from snoflo.service.settings import Settings, settings_env

    given = Settings(data_dir=tmp_path, workers=3, token="s3cret", allowed_hosts=["a.org"],
                     api_docs=True, max_film_pixels=2.5e8)  # fmt: skip
    env = settings_env(given)
    assert "SNOFLO_SCHEDULER" not in env  # None is left to the default
    for key in [k for k in os.environ if k.startswith("SNOFLO_")]:
        monkeypatch.delenv(key)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    assert Settings() == given
