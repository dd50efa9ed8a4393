"""Disks renumbered in space (solver.ordering): the same disks, contacts and histories under
their permanent ids, a run that follows the unrenumbered one up to rounding, a resume equal to
the uninterrupted run, and ids in what leaves a run."""

import h5py
import numpy as np
import pytest

from snoflo.solver import RunConfig, Simulation, SolverFailure
from snoflo.solver.ordering import renumber
from snoflo.solver.params import make_params
from snoflo.solver.state import initial_lattice
from snoflo.storage.runner import run_to_directory

#: a dense sheared cell of 2000 disks, 10 rows, in two parts (the scenes that renumber)
ROWS, COLS = 10, 200


def cell(**sections) -> RunConfig:
    data: dict = {
        "scene": {"width": COLS, "rows": ROWS, "cols": COLS, "jitter": 0.02},
        "drive": {"overburden": 15000},
        "numerics": {"partitions": 2},
        "run": {"duration": 1e-3, "interval": 1e-3},
    }
    for section, fields in sections.items():
        data[section] = {**data.get(section, {}), **fields}
    return RunConfig.model_validate(data)


ROUGH = {"particles": {"friction": 0.5}}
#: sizes need room: this cell is looser, with a few dozen contacts at 0.2 ms
SIZED = {"particles": {"friction": 0.5}, "scene": {"polydispersity": 0.05, "width": COLS + 10}}


def by_pair(st) -> dict:
    """Each listed pair's history and stretch, keyed by its bodies' permanent ids."""
    live = st.n_pairs
    first = st.body_ids(st.pair_i[:live])
    second = st.body_ids(st.pair_j[:live])
    out = {}
    for p in range(live):
        key = (min(first[p], second[p]), max(first[p], second[p]))
        tan = st.pair_tan[p] if st.has("pair_tan") else 0.0
        out[key] = (st.pair_hist[p].tobytes(), tan)
    return out


def test_scenes_of_several_parts_renumber_and_others_do_not():
    assert cell().sorts_in_space and make_params(cell()).sort_every > 0
    whole = cell(numerics={"partitions": 1})
    assert not whole.sorts_in_space and make_params(whole).sort_every == 0
    hard = cell(numerics={"method": "event_driven"}, scene={"width": COLS + 10})
    assert not hard.sorts_in_space
    assert not Simulation(whole).state.has("ids")
    big = RunConfig.model_validate({"scene": {"width": 100, "rows": 100, "cols": 100}})
    assert big.partitions == 2 and big.sorts_in_space  # large scenes by default


@pytest.mark.parametrize("extra", [{}, ROUGH, SIZED], ids=["smooth", "rough", "rough-sized"])
def test_renumbering_keeps_every_disk_and_contact_under_its_id(extra):
    sim = Simulation(cell(**extra))
    sim.advance_to(2e-4)
    before = sim.state.copy()
    assert before.counters[0]["overlaps"] > 20  # contacts to carry
    renumber(sim.state, sim.params, sim.workspace)
    after = sim.state
    assert not np.array_equal(after.ids, before.ids)
    assert sorted(after.ids) == list(range(len(after.ids)))
    for name in ("pos", "vel", "acc", "ref_pos", "radius", "omega", "alpha"):
        if before.has(name) or name in ("pos", "vel", "acc", "ref_pos"):
            got, want = after.by_id(getattr(after, name)), before.by_id(getattr(before, name))
            np.testing.assert_array_equal(got, want, err_msg=name)
    assert after.n_pairs == before.n_pairs
    assert by_pair(after) == by_pair(before)
    live = after.n_pairs
    key = after.pair_i[:live].astype(np.int64) * 10**7 + after.pair_j[:live]
    assert np.all(np.diff(key) > 0)  # sorted by (first, partner), first the lower slot
    free = after.pair_j[:live] < len(after.pos)
    assert np.all(after.pair_i[:live][free] < after.pair_j[:live][free])


@pytest.mark.parametrize("extra", [{}, ROUGH], ids=["smooth", "rough"])
def test_a_renumbered_run_follows_the_unrenumbered_one_up_to_rounding(extra):
    config = cell(**extra)
    often = make_params(config)._replace(sort_every=2)  # a renumbering every other rebuild
    sorted_run = Simulation(config, params=often)
    plain = Simulation(config, params=often._replace(sort_every=0))
    for sim in (sorted_run, plain):
        sim.advance_to(3e-4)
    a, b = sorted_run.state, plain.state
    assert int(a.counters[0]["rebuilds"]) >= 8 and a.counters[0]["overlaps"] > 100
    assert not np.all(np.diff(a.ids) > 0)  # renumbered
    d = config.particles.diameter
    # forces summed in another order differ in their last bits, which a dense flow grows
    # about 30-fold every 10 us: after 300 us the runs agree to 1e-7 d (4e-9 measured)
    assert np.abs(a.by_id(a.pos) - b.pos).max() < 1e-7 * d
    assert np.abs(a.by_id(a.vel) - b.vel).max() < 1e-7 * config.shear_speed
    assert a.top[0]["y"] == pytest.approx(b.top[0]["y"], abs=1e-9 * d)


def test_a_resume_across_renumberings_equals_the_uninterrupted_run():
    config = cell(particles={"friction": 0.5})
    often = make_params(config)._replace(sort_every=2)
    whole = Simulation(config, params=often)
    whole.advance_to(1.5e-4)  # the checkpoint's boundary
    whole.advance_to(3e-4)
    first = Simulation(config, params=often)
    first.advance_to(1.5e-4)
    resumed = Simulation(config, state=first.state.copy(), record=first.record, params=often)
    resumed.advance_to(3e-4)
    for name, x, y in zip(whole.state._fields, whole.state, resumed.state, strict=True):
        assert x.tobytes() == y.tobytes(), name


def test_a_state_of_a_version_without_ids_resumes_numbered_by_its_slots():
    config = cell()
    often = make_params(config)._replace(sort_every=2)
    first = Simulation(config, params=often._replace(sort_every=0))
    first.advance_to(1e-4)
    old = first.state._replace(ids=np.zeros(0, dtype=np.int32))  # as kernel version 4 left it
    resumed = Simulation(config, state=old.copy(), record=first.record, params=often)
    assert np.array_equal(resumed.state.ids, np.arange(config.n_free))
    first.advance_to(3e-4)
    resumed.advance_to(3e-4)
    assert not np.all(np.diff(resumed.state.ids) > 0)
    # each id still names the disk of that slot: the resumed run follows the one never sorted
    got = resumed.state.by_id(resumed.state.pos)
    assert np.abs(got - first.state.pos).max() < 1e-7 * config.particles.diameter


def test_snapshots_list_disks_and_contacts_by_id(tmp_path):
    config = cell(run={"duration": 2e-4, "interval": 1e-4, "snapshot_every": 1e-4})
    run_to_directory(config, tmp_path)
    lattice, _ = initial_lattice(config)
    with h5py.File(tmp_path / "trajectory.h5") as f:
        pos = f["particles/disks/position/value"][()][:, :, :2] * 1e-9
        offset = f["snoflo/contacts/offset"][()]
        first, second = f["snoflo/contacts/i"][()], f["snoflo/contacts/j"][()]
    n, d = config.n_free, config.particles.diameter
    period = config.scene.width * d
    assert len(pos) == 3
    # the first frame is the lattice in its own order, though the run renumbered at t = 0
    np.testing.assert_allclose(pos[0], lattice, rtol=0, atol=1e-12)
    for k in range(1, 3):
        # every listed contact of two free disks joins two disks that touch in that frame
        i, j = first[offset[k] : offset[k + 1]], second[offset[k] : offset[k + 1]]
        free = j < n
        assert free.sum() > 100
        gap = pos[k][j[free]] - pos[k][i[free]]
        gap[:, 0] -= period * np.round(gap[:, 0] / period)
        assert np.hypot(gap[:, 0], gap[:, 1]).max() < d


def test_a_failure_names_the_disk_by_its_id():
    config = cell()
    sim = Simulation(config)
    sim.advance_to(1e-5)
    slot = int(np.argmax(sim.state.ids != np.arange(config.n_free)))
    disk = int(sim.state.ids[slot])
    assert disk != slot
    sim.state.vel[slot, 1] = np.nan
    with pytest.raises(SolverFailure, match=rf"non-finite position or speed of disk {disk} "):
        sim.advance_to(2e-5)
