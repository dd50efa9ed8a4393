"""Contact forces against the naive O(N^2) reference, and Newton's third law."""

import numpy as np
import pytest
from naive import naive_forces, overlaps

from snoflo.solver import RunConfig
from snoflo.solver import records as rec
from snoflo.solver.forces import evaluate_forces
from snoflo.solver.jit import kernel
from snoflo.solver.params import make_params, make_workspace
from snoflo.solver.state import all_pairs, empty_history, new_state


def random_packing(rng, n, width, height, d):
    """Disk centres on a jittered lattice, so that many pairs overlap a little."""
    cols = width
    rows = int(np.ceil(n / cols))
    grid = np.array([(c + 0.5, r + 1.0) for r in range(rows) for c in range(cols)][:n]) * d * 0.97
    return grid + rng.uniform(-0.03 * d, 0.03 * d, size=grid.shape)


@kernel
def _evaluate_once(st, prm, ws):
    evaluate_forces(st, prm, ws, 0.0, 0.0)


def top_record(y, x=0.0):
    top = rec.record(rec.TOP)
    top["x"], top["y"] = x, y
    return top


def evaluate(pos, top, pi, pj, hist, prm):
    """Forces (N, 2) [N] and the records.EVAL report of one evaluation, as the loop calls it."""
    st = new_state(pos, np.zeros_like(pos), (pi, pj, len(pi)), top, 1)._replace(pair_hist=hist)
    ws = make_workspace(len(pos), prm, len(pi))
    _evaluate_once(st, prm, ws)
    return ws.frc, ws.ev[0]


@pytest.mark.parametrize("parts", [1, 2, 5])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_forces_match_naive_reference(seed, parts):
    rng = np.random.default_rng(seed)
    config = RunConfig.model_validate({"scene": {"width": 8, "rows": 4, "cols": 8}})
    d = config.particles.diameter
    prm = make_params(config)._replace(parts=parts, x_floor=rng.uniform(0, 8 * d))
    pos = random_packing(rng, 32, 8, 4, d)
    pos[:, 0] = np.mod(pos[:, 0], 8 * d)
    y_top = pos[:, 1].max() + 0.9 * d
    top = top_record(y_top, rng.uniform(0, 8 * d))
    pos[:, 1] = np.maximum(pos[:, 1], 0.97 * d)  # touch the floor row
    pi, pj = all_pairs(32, 8)
    hist = empty_history(len(pi))
    frc, ev = evaluate(pos, top, pi, pj, hist, prm)
    ref, ref_top = naive_forces(pos, y_top, top[0]["x"], prm.x_floor, d, config.particles.k_load, 8)
    assert np.count_nonzero(np.abs(ref).sum(axis=1)) > 20
    np.testing.assert_allclose(frc, ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose([ev["fx"], ev["fy"]], ref_top, rtol=1e-10, atol=1e-12)
    assert ev["fy"] > 0


@pytest.mark.parametrize("parts", [1, 3])
def test_newton_third_law_closes_with_the_walls(parts):
    """The solver's own evaluation, on sub-lists of one packing: free-free entries sum to
    zero, the block's reaction is minus its entries' push on the disks, and the whole list
    is the sum of its parts."""
    rng = np.random.default_rng(5)
    config = RunConfig.model_validate({"scene": {"width": 6, "rows": 3, "cols": 6}})
    prm = make_params(config)._replace(parts=parts)
    d = config.particles.diameter
    pos = random_packing(rng, 18, 6, 3, d)
    pos[:, 1] = np.maximum(pos[:, 1], 0.97 * d)
    top = top_record(pos[:, 1].max() + 0.95 * d)
    pi, pj = all_pairs(18, 6)
    kinds = {"free": pj < 18, "floor": (pj >= 18) & (pj < 24), "top": pj >= 24}
    total = {}
    for kind, keep in kinds.items():
        frc, ev = evaluate(pos, top, pi[keep], pj[keep], empty_history(keep.sum()), prm)
        total[kind] = (frc.sum(axis=0), np.array([ev["fx"], ev["fy"]]), ev["active"])
        assert ev["active"] >= 3, kind
    scale = 1e-12 * config.particles.k_load * d
    np.testing.assert_allclose(total["free"][0], 0.0, atol=scale)
    np.testing.assert_array_equal(total["free"][1], 0.0)
    np.testing.assert_array_equal(total["floor"][1], 0.0)
    np.testing.assert_allclose(total["top"][0], -total["top"][1], atol=scale)
    assert total["floor"][0][1] > 0 and total["top"][0][1] < 0  # floor pushes up, block down
    frc, ev = evaluate(pos, top, pi, pj, empty_history(len(pi)), prm)
    np.testing.assert_allclose(
        frc.sum(axis=0) + [ev["fx"], ev["fy"]], total["floor"][0], atol=scale
    )
    assert ev["active"] == sum(t[2] for t in total.values())


def test_a_pair_pushes_both_disks_equally_and_oppositely():
    config = RunConfig.model_validate({"scene": {"width": 8, "rows": 1, "cols": 2}})
    d = config.particles.diameter
    pos = np.array([[2.0, 3.0], [2.9, 3.4]]) * d
    pi, pj = np.array([0], dtype=np.int32), np.array([1], dtype=np.int32)
    frc, ev = evaluate(pos, top_record(10 * d), pi, pj, empty_history(1), make_params(config))
    np.testing.assert_array_equal(frc[0], -frc[1])
    overlap = d - np.hypot(0.9 * d, 0.4 * d)
    assert np.hypot(*frc[1]) == pytest.approx(config.particles.k_load * overlap, rel=1e-12)
    assert ev["active"] == 1 and ev["overlaps"] == 1 and ev["max_overlap"] == pytest.approx(overlap)


@pytest.mark.parametrize("seed", [3, 4])
def test_parts_count_contacts_as_one_part_does(seed):
    rng = np.random.default_rng(seed)
    config = RunConfig.model_validate({"scene": {"width": 8, "rows": 4, "cols": 8}})
    d = config.particles.diameter
    pos = random_packing(rng, 32, 8, 4, d)
    pos[:, 0] = np.mod(pos[:, 0], 8 * d)
    top = top_record(pos[:, 1].max() + 0.9 * d)
    pi, pj = all_pairs(32, 8)
    reports = []
    for parts in (1, 2, 3, 32):
        prm = make_params(config)._replace(parts=parts)
        frc, ev = evaluate(pos, top, pi, pj, empty_history(len(pi)), prm)
        reports.append((frc.copy(), ev.copy()))
    frc1, ev1 = reports[0]
    assert ev1["active"] > 10
    for frc, ev in reports[1:]:
        np.testing.assert_allclose(frc, frc1, rtol=1e-12, atol=1e-9 * np.abs(frc1).max())
        for slot in ("active", "overlaps", "multi", "multi_overlap"):
            assert ev[slot] == ev1[slot]


@pytest.mark.parametrize("chain, multi", [(3, 1.0), (2, 0.0)])
def test_a_multi_contact_across_parts_is_found(chain, multi):
    # disks 0-1-2 in a row, each pair overlapping; with one part per disk, disk 1's two
    # contacts are counted by two different parts
    config = RunConfig.model_validate({"scene": {"width": 8, "rows": 1, "cols": 3}})
    d = config.particles.diameter
    pos = np.array([[2.0, 3.0], [2.98, 3.0], [3.96 if chain == 3 else 5.5, 3.0]]) * d
    pi, pj = all_pairs(3, 8)
    prm = make_params(config)._replace(parts=3)
    frc, ev = evaluate(pos, top_record(10 * d), pi, pj, empty_history(len(pi)), prm)
    assert ev["active"] == chain - 1
    assert ev["multi"] == multi and ev["multi_overlap"] == multi
    np.testing.assert_allclose(frc.sum(axis=0), 0.0, atol=1e-12 * np.abs(frc).max())


@pytest.mark.parametrize("parts", [1, 2, 3])
@pytest.mark.parametrize("spacing", [0.99, 1.0, 1.02, 1.05])
def test_multi_contact_flags_match_a_count_of_each_bodys_contacts(spacing, parts):
    """The two flags (some body with two or more active contacts; with two or more
    overlaps) against a count of every body's contacts, free and wall, from loose packings
    to dense ones, in one to three parts. The packing is first pressed 1 % lower, so that
    the Walton-Braun contacts then unload and those within their plastic offset overlap
    without force: active contacts and overlaps differ."""
    flags = []
    for seed in range(12):
        rng = np.random.default_rng(seed)
        config = RunConfig.model_validate({"scene": {"width": 8, "rows": 4, "cols": 8},
                                           "particles": {"k_unload": 1.0e6}})  # fmt: skip
        d = config.particles.diameter
        prm = make_params(config)._replace(parts=parts)
        pos = random_packing(rng, 32, 8, 4, d) * spacing / 0.97
        pos[:, 0] = np.mod(pos[:, 0], 8 * d)
        y_top = pos[:, 1].max() + rng.uniform(0.9, 1.1) * d
        top = top_record(y_top, rng.uniform(0, 8 * d))
        pressed = pos * [1.0, 0.99]
        pi, pj = all_pairs(32, 8)
        hist = empty_history(len(pi))
        evaluate(pressed, top_record(0.99 * y_top, top[0]["x"]), pi, pj, hist, prm)
        _, ev = evaluate(pos, top, pi, pj, hist, prm)
        # the contact law by hand: loaded to delta_max, a contact unloads along K2 and
        # pushes while delta > delta_0 = delta_max (1 - K1/K2)
        delta = overlaps(pos, y_top, top[0]["x"], 0.0, d, 8)
        delta_max = overlaps(pressed, 0.99 * y_top, top[0]["x"], 0.0, d, 8)
        active = (delta > 0) & ((delta >= delta_max) | (delta > delta_max * prm.plastic))
        overlapping = delta > 0
        assert ev["overlaps"] == overlapping.sum() // 2
        assert ev["active"] == active.sum() // 2
        assert ev["multi"] == int(active.sum(axis=1).max() >= 2)
        assert ev["multi_overlap"] == int(overlapping.sum(axis=1).max() >= 2)
        flags.append((int(ev["multi"]), int(ev["multi_overlap"])))
    if spacing <= 1.0:
        assert all(m == mo == 1 for m, mo in flags)
    if spacing >= 1.05:
        assert any(mo == 1 and m == 0 for m, mo in flags), flags
