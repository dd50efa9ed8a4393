"""The two searches of a Verlet list, pair by pair (small scenes) and through cells (large
ones), find the same partners, so that which one a scene uses cannot change its run."""

import numpy as np
import pytest
from conftest import thesis
from numba import njit

from snoflo.solver import Simulation
from snoflo.solver.neighbours import _candidates, _candidates_all, _sort_into_cells


@njit
def _partners_both_ways(st, prm, ws, i):
    nx, ny = _sort_into_cells(st.pos, st.top[0], prm, ws)
    n_cells = _candidates(i, st.pos, st.top, prm, ws.cell_of, ws.cell_start, ws.cell_disks, nx,
                          ny, ws.candidates)  # fmt: skip
    by_cells = ws.candidates[:n_cells].copy()
    n_all = _candidates_all(i, st.pos, st.top, prm, ws.candidates)
    return by_cells, ws.candidates[:n_all].copy()


@pytest.mark.slow
@pytest.mark.parametrize(
    "scene",
    [
        {},  # nine disks, four wall disks a row
        {"width": 3, "rows": 3, "cols": 3},  # fewer than three cell columns
        {"width": 14, "rows": 6, "cols": 10, "polydispersity": 0.4},
    ],
)
def test_cell_search_and_pair_search_find_the_same_partners(scene):
    config = thesis(scene=scene, numerics={"skin": 0.45}, run={"duration": 0.01, "interval": 0.01})
    sim = Simulation(config)
    st, prm, ws = sim.state, sim.params, sim.workspace
    rng = np.random.default_rng(7)
    reach = prm.reach + prm.skin
    found = 0
    for _ in range(40):
        top = st.top[0]
        top["y"] = rng.uniform(2.0, 1.2 * config.scene.rows + 1.0) * prm.d
        top["x"] = rng.uniform(0.0, prm.period)
        n = len(st.pos)
        # clumps straddling the periodic seam and the wall rows, where the searches differ
        st.pos[:, 0] = rng.choice([0.0, prm.period - 1e-9, rng.uniform(0, prm.period)], n)
        st.pos[:, 0] = (st.pos[:, 0] + rng.normal(0.0, 0.6 * prm.d, n)) % prm.period
        st.pos[:, 1] = rng.uniform(0.0, top["y"], n)
        bodies = _bodies(st.pos, top, prm)
        for i in range(n):
            by_cells, by_pairs = _partners_both_ways(st, prm, ws, i)
            assert list(by_cells) == list(by_pairs)
            # against NumPy: every body within reach, none beyond (round-off at the edge aside)
            r = bodies - bodies[i]
            r[:, 0] -= prm.period * np.round(r[:, 0] / prm.period)
            s = np.hypot(r[:, 0], r[:, 1])
            later = np.arange(len(bodies)) > i
            assert set(np.flatnonzero(later & (s < reach * (1 - 1e-12)))) <= set(by_pairs)
            assert set(by_pairs) <= set(np.flatnonzero(later & (s < reach * (1 + 1e-12))))
            found += len(by_pairs)
    assert found > 40 * len(st.pos)  # dense enough that both searches had work


def _bodies(pos, top, prm):
    """Free disks, then the floor row, then the top row: (N + 2W, 2) centres [m]."""
    wall_x = (np.arange(prm.n_wall) + 0.5) * prm.d
    floor = np.column_stack([np.mod(wall_x + prm.x_floor, prm.period), np.zeros(prm.n_wall)])
    roof = np.column_stack([np.mod(wall_x + top["x"], prm.period), np.full(prm.n_wall, top["y"])])
    return np.vstack([pos, floor, roof])
