"""Contact prediction on the thesis cell: over generated scenes (free disks, floor row, the
falling, driven block, the periodic seam), the first predicted touch is the first overlap
that fine stepping of every body's exact flight finds, and the same pair."""

import math

import numpy as np
import pytest
from conftest import thesis
from numba import njit

from snoflo.solver import Simulation
from snoflo.solver.eventdriven.predict import pair_contact_time
from snoflo.solver.freeflight import image_safe_limit


@njit
def _first_contact(st, prm, t_max):
    best, first = math.inf, -1
    for p in range(st.counters[0].n_pairs):
        t = pair_contact_time(st, prm, p, t_max)
        if t < best:
            best, first = t, p
    return best, first


def _place(rng, n, prm, y_top):
    """n disk centres apart from each other and from both wall rows (rejection)."""
    pos = np.zeros((n, 2))
    k = 0
    for _ in range(100_000):
        if k == n:
            return pos
        x, y = rng.uniform(0, prm.period), rng.uniform(1.05 * prm.d, y_top - 1.05 * prm.d)
        dx = (pos[:k, 0] - x + 0.5 * prm.period) % prm.period - 0.5 * prm.period
        if np.all(dx**2 + (pos[:k, 1] - y) ** 2 > (1.05 * prm.d) ** 2):
            pos[k] = x, y
            k += 1
    raise AssertionError("no room for the disks")


def _distances(st, prm, top0, times):
    """(samples, pairs) centre distances of the listed pairs at each time, from the flights
    [m]."""
    w, d, period = prm.n_wall, prm.d, prm.period
    t = times[:, None]
    x = (st.pos[:, 0] + st.vel[:, 0] * t) % period
    y = st.pos[:, 1] + st.vel[:, 1] * t - 0.5 * prm.g_disks * t * t
    wall_x = (np.arange(w) + 0.5) * d
    floor_x = np.broadcast_to((wall_x + prm.x_floor) % period, (len(times), w))
    top_x = (wall_x + top0["x"] + prm.u * t) % period
    top_y = top0["y"] + top0["vy"] * t - 0.5 * prm.g * t * t
    xs = np.hstack([x, floor_x, top_x])
    ys = np.hstack([y, np.zeros((len(times), w)), np.broadcast_to(top_y, (len(times), w))])
    i = st.pair_i[: st.counters[0]["n_pairs"]]
    j = st.pair_j[: st.counters[0]["n_pairs"]]
    dx = xs[:, j] - xs[:, i]
    dx -= period * np.round(dx / period)
    return np.hypot(dx, ys[:, j] - ys[:, i])


@pytest.mark.slow
@pytest.mark.parametrize("g_disks", [0.0, 9.81])
def test_first_predicted_touch_is_the_first_overlap_of_the_flights(g_disks):
    run = {"duration": 0.01, "interval": 0.01}
    config = thesis(numerics={"neighbour_search": "all_pairs"}, run=run)
    sim = Simulation(config)
    st, prm = sim.state, sim.params._replace(g_disks=g_disks)
    rng = np.random.default_rng(21 + int(g_disks))
    horizon, samples = 2e-4, 20001
    times = np.linspace(0.0, horizon, samples)
    met = 0
    for _ in range(150):
        top = st.top[0]
        top["y"] = rng.uniform(8.0, 10.0) * prm.d  # room for nine disks placed at random
        top["x"] = rng.uniform(0, prm.period)
        top["vy"] = rng.normal(0.0, 0.5)
        st.pos[:] = _place(rng, len(st.pos), prm, top["y"])
        st.vel[:] = rng.normal(0.0, 2.0, st.vel.shape)
        t_max = min(horizon, image_safe_limit(st.vel, prm))
        t, p = _first_contact(st, prm, t_max)
        hit = _distances(st, prm, top, times[times <= t_max]) < prm.d
        touched = np.flatnonzero(hit.any(axis=1))
        if len(touched) == 0:  # nothing overlaps at any sample: at most a graze between two
            if t < math.inf:
                assert _distances(st, prm, top, np.array([t]))[0, p] == pytest.approx(
                    prm.d, rel=1e-9
                )
            continue
        k = touched[0]
        assert times[k - 1] < t <= times[k] + 1e-9 * horizon
        assert hit[k, p]  # the predicted pair is one that overlaps first
        met += 1
    assert met > 50  # the generated scenes collide often enough to test something
