"""Contact forces against the naive O(N^2) reference, and Newton's third law."""
import numpy as np
import pytest

from solver import RunConfig
from solver.forces import (E_ACTIVE, E_FX, E_FY, E_MULTI, E_MULTI_OVERLAP, E_OVERLAPS,
                           evaluate_forces)
from solver.jit import kernel
from solver.layout import P_PARTS, P_X_FLOOR, T_X, T_Y
from solver.neighbours import all_pairs, empty_history
from solver.state import make_params
from solver.workspace import make_workspace
from naive import naive_forces


def random_packing(rng, n, width, height, d):
    """Disk centres on a jittered lattice, so that many pairs overlap a little."""
    cols = width
    rows = int(np.ceil(n / cols))
    grid = np.array([(c + 0.5, r + 1.0) for r in range(rows) for c in range(cols)][:n]) * d * 0.97
    return grid + rng.uniform(-0.03 * d, 0.03 * d, size=grid.shape)


@kernel
def _evaluate_once(pos, top, pi, pj, n_pairs, hist, params, ws):
    evaluate_forces(pos, top, pi, pj, n_pairs, hist, params, ws.frc, ws.ev, ws)


def evaluate(pos, top, pi, pj, hist, params):
    """Forces (N, 2) [N] and the evaluation report of one evaluation, as the loop calls it."""
    ws = make_workspace(len(pos), params, len(pi))
    _evaluate_once(pos, top, pi, pj, len(pi), hist, params, ws)
    return ws.frc, ws.ev


@pytest.mark.parametrize("parts", [1, 2, 5])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_forces_match_naive_reference(seed, parts):
    rng = np.random.default_rng(seed)
    config = RunConfig.model_validate({"scene": {"width": 8, "rows": 4, "cols": 8}})
    params = make_params(config)
    params[P_PARTS] = parts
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
    frc, ev = evaluate(pos, top, pi, pj, hist, params)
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


@pytest.mark.parametrize("seed", [3, 4])
def test_parts_count_contacts_as_one_part_does(seed):
    rng = np.random.default_rng(seed)
    config = RunConfig.model_validate({"scene": {"width": 8, "rows": 4, "cols": 8}})
    d = config.particles.diameter
    pos = random_packing(rng, 32, 8, 4, d)
    pos[:, 0] = np.mod(pos[:, 0], 8 * d)
    top = np.zeros(8)
    top[T_Y] = pos[:, 1].max() + 0.9 * d
    pi, pj = all_pairs(32, 8)
    reports = []
    for parts in (1, 2, 3, 32):
        params = make_params(config)
        params[P_PARTS] = parts
        frc, ev = evaluate(pos, top, pi, pj, empty_history(len(pi)), params)
        reports.append((frc.copy(), ev.copy()))
    frc1, ev1 = reports[0]
    assert ev1[E_ACTIVE] > 10
    for frc, ev in reports[1:]:
        np.testing.assert_allclose(frc, frc1, rtol=1e-12, atol=1e-9 * np.abs(frc1).max())
        for slot in (E_ACTIVE, E_OVERLAPS, E_MULTI, E_MULTI_OVERLAP):
            assert ev[slot] == ev1[slot]


@pytest.mark.parametrize("chain, multi", [(3, 1.0), (2, 0.0)])
def test_a_multi_contact_across_parts_is_found(chain, multi):
    # disks 0-1-2 in a row, each pair overlapping; with one part per disk, disk 1's two
    # contacts are counted by two different parts
    config = RunConfig.model_validate({"scene": {"width": 8, "rows": 1, "cols": 3}})
    d = config.particles.diameter
    pos = np.array([[2.0, 3.0], [2.98, 3.0], [3.96 if chain == 3 else 5.5, 3.0]]) * d
    top = np.zeros(8)
    top[T_Y] = 10 * d
    pi, pj = all_pairs(3, 8)
    params = make_params(config)
    params[P_PARTS] = 3
    frc, ev = evaluate(pos, top, pi, pj, empty_history(len(pi)), params)
    assert ev[E_ACTIVE] == chain - 1
    assert ev[E_MULTI] == multi and ev[E_MULTI_OVERLAP] == multi
    np.testing.assert_allclose(frc.sum(axis=0), 0.0, atol=1e-12 * np.abs(frc).max())
