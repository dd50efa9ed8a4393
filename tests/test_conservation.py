"""No loss, no drive: with restitution 1, a still top block and no jumps, the velocity-Verlet
solver conserves the mechanical energy, and the free disks' momentum between wall contacts."""

import numpy as np
from conftest import thesis

from snoflo.solver import Simulation


def agitated(restitution=1.0):
    """A sheared thesis scene after 5 ms, then with the block's horizontal speed set to zero
    and jumps off: nothing drives it and (with restitution 1) nothing dissipates."""
    config = thesis(
        particles={"restitution": restitution},
        drive={"overburden": 2000},
        run={"duration": 0.1, "interval": 0.1},
    )
    sheared = Simulation(config)
    sheared.advance_to(5e-3)
    still = sheared.params._replace(u=0.0, free_flight=False)
    return Simulation(config, state=sheared.state.copy(), record=sheared.record, params=still)


def mechanical_energy(sim):
    """Kinetic energy of the disks and the block, the contacts' elastic energy, the block's
    potential energy above the floor [J]."""
    s, prm = sim.state, sim.params
    top = s.top[0]
    kinetic, elastic = sim.energies()
    return kinetic + elastic + 0.5 * prm.m_top * top["vy"] ** 2 + prm.m_top * prm.g * top["y"]


def test_energy_is_conserved_without_loss_or_drive():
    sim = agitated()
    t_c = sim.config.contact_time
    e0, t0 = mechanical_energy(sim), sim.time
    moving = 0.5 * sim.params.mass * np.sum(sim.state.vel**2)
    assert moving > 1e-4 * e0  # the disks are agitated, not at rest
    for k in range(1, 11):
        sim.advance_to(t0 + k * 1e-3)
        contacts = (sim.time - t0) / t_c
        drift = abs(mechanical_energy(sim) - e0) / e0
        assert drift <= 1e-6 * contacts, (sim.time, drift, contacts)
    assert sim.state.counters[0]["steps"] > 9e4


def test_energy_is_lost_with_restitution_below_one():
    """The check above can fail: at e = 0.7 the same scene loses energy."""
    sim = agitated(0.7)
    e0, t0 = mechanical_energy(sim), sim.time
    sim.advance_to(t0 + 1e-2)
    assert (e0 - mechanical_energy(sim)) / e0 > 1e-3


def test_momentum_of_the_free_disks_is_conserved_between_wall_contacts():
    sim = agitated()
    n_free = sim.config.n_free
    dt = sim.config.numerics.dt
    steps_checked = 0

    def state_now():
        s = sim.state
        listed = slice(0, s.n_pairs)
        walls = s.pair_j[listed] >= n_free
        touching_walls = bool(np.any(s.pair_hist["f"][listed][walls] > 0.0))
        return s.vel.sum(axis=0) * sim.params.mass, touching_walls

    p_old, wall_old = state_now()
    scale = sim.params.mass * np.abs(sim.state.vel).max()
    for _ in range(3000):
        sim.advance_to(sim.time + dt)
        p_new, wall_new = state_now()
        if not (wall_old or wall_new):
            np.testing.assert_allclose(p_new, p_old, rtol=0, atol=1e-12 * scale)
            steps_checked += 1
        p_old, wall_old = p_new, wall_new
    assert steps_checked > 300
