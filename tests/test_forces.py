"""Contact forces against the naive O(N^2) reference, and Newton's third law."""
import numpy as np
import pytest

from solver import RunConfig
from solver.forces import E_FX, E_FY, N_EVAL, evaluate_forces
from solver.layout import P_X_FLOOR, T_X, T_Y
from solver.neighbours import all_pairs, empty_history
from solver.state import make_params
from naive import naive_forces


def random_packing(rng, n, width, height, d):
    """Disk centres on a jittered lattice, so that many pairs overlap a little."""
    cols = width
    rows = int(np.ceil(n / cols))
    grid = np.array([(c + 0.5, r + 1.0) for r in range(rows) for c in range(cols)][:n]) * d * 0.97
    return grid + rng.uniform(-0.03 * d, 0.03 * d, size=grid.shape)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_forces_match_naive_reference(seed):
    rng = np.random.default_rng(seed)
    config = RunConfig.model_validate({"scene": {"width": 8, "rows": 4, "cols": 8}})
    params = make_params(config)
    d = config.particles.diameter
    pos = random_packing(rng, 32, 8, 4, d)
    pos[:, 0] = np.mod(pos[:, 0], 8 * d)
    y_top = pos[:, 1].max() + 0.9 * d
    top = np.zeros(8)
    top[T_X] = rng.uniform(0, 8 * d)
    top[T_Y] = y_top
    params[P_X_FLOOR] = rng.uniform(0, 8 * d)
    pos[:, 1] = np.maximum(pos[:, 1], 0.97 * d)  # touch the floor row
    pi, pj = all_pairs(32, 8)
    hist = empty_history(len(pi))
    frc = np.zeros((32, 2))
    ev = np.zeros(N_EVAL)
    evaluate_forces(pos, top, pi, pj, len(pi), hist, params, frc, np.zeros((2, 48), dtype=np.int64), ev)
    ref, ref_top = naive_forces(pos, y_top, top[T_X], params[P_X_FLOOR], d, config.particles.k_load, 8)
    assert np.count_nonzero(np.abs(ref).sum(axis=1)) > 20
    np.testing.assert_allclose(frc, ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose([ev[E_FX], ev[E_FY]], ref_top, rtol=1e-10, atol=1e-12)
    assert ev[E_FY] > 0


def test_newton_third_law_closes_with_the_walls():
    rng = np.random.default_rng(5)
    config = RunConfig.model_validate({"scene": {"width": 6, "rows": 3, "cols": 6}})
    d = config.particles.diameter
    pos = random_packing(rng, 18, 6, 3, d)
    y_top = pos[:, 1].max() + 0.98 * d
    ref, ref_top = naive_forces(pos, y_top, 0.0, 0.0, d, config.particles.k_load, 6)
    # the floor pushes up: free-disk forces + top reaction + floor reaction sum to zero
    floor, _ = naive_forces(pos, 1e9, 0.0, 0.0, d, config.particles.k_load, 6)
    no_floor, _ = naive_forces(pos + [0, 1e3], 1e9, 0.0, 0.0, d, config.particles.k_load, 6)
    floor_reaction = -(floor - no_floor).sum(axis=0)
    np.testing.assert_allclose(ref.sum(axis=0) + ref_top + floor_reaction, 0.0, atol=1e-9)
