"""The solver's state record: every array the time loop changes.

`SolverState` is exactly what a checkpoint stores, and a run continued from it equals the
uninterrupted run bit for bit; `RunRecord` is what the run has produced beside it (a
checkpoint stores its head). Scalars live in one-element records (solver.records), so the
kernels and storage name every field they use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import method_choice
from . import records as rec
from .config import RunConfig

#: integer type of the pair list's disk ids (half the bytes of int64 per entry streamed)
PAIR_DTYPE = np.int32
#: pair-list capacity per free disk for a Verlet list, before it has to grow
LIST_SLOTS_PER_DISK = 4
#: the fields only some scenes use: of length 0 where unused, so that every scene's state has
#: the same types and one compiled loop serves them all
OPTIONAL = ("radius", "omega", "alpha", "pair_tan", "rheo", "last_collision", "guard", "ids")
_NO_FLOATS = np.zeros(0)
_NO_RHEO = np.zeros(0, dtype=rec.RHEO)
_NO_GUARD = np.zeros(0, dtype=rec.GUARD)
_NO_IDS = np.zeros(0, dtype=PAIR_DTYPE)


class SolverState(NamedTuple):
    """Everything the time loop updates. Shapes: N free disks, P pair-list capacity, B bins."""

    pos: np.ndarray  #: (N, 2) centres [m], x in [0, L)
    vel: np.ndarray  #: (N, 2) velocities [m/s]
    acc: np.ndarray  #: (N, 2) accelerations at the last force evaluation [m/s^2]
    top: np.ndarray  #: (1,) records.TOP, the top block
    clock: np.ndarray  #: (1,) records.CLOCK
    counters: np.ndarray  #: (1,) records.COUNTERS, including the list's live length
    pair_i: np.ndarray  #: (P,) int32 first disk of each listed pair
    pair_j: np.ndarray  #: (P,) int32 partner id (free disk > i, or wall disk)
    pair_hist: np.ndarray  #: (P,) records.HIST, contact history of each listed pair
    ref_pos: np.ndarray  #: (N, 2) centres when the Verlet list was built [m]
    sums: np.ndarray  #: (1,) records.SUMS of the current averaging interval
    profile: np.ndarray  #: (B,) records.PROFILE, y-profile sums of the current interval
    # what only some scenes have (OPTIONAL: length 0 otherwise, see solver.grains)
    radius: np.ndarray = _NO_FLOATS  #: (N,) free-disk radii [m] (size dispersity)
    omega: np.ndarray = _NO_FLOATS  #: (N,) angular velocities [rad/s] (friction)
    alpha: np.ndarray = _NO_FLOATS  #: (N,) angular accelerations [rad/s^2] (friction)
    pair_tan: np.ndarray = _NO_FLOATS  #: (P,) tangential stretch of each listed pair [m]
    rheo: np.ndarray = _NO_RHEO  #: (B,) records.RHEO of the interval (run.rheology)
    # the event-driven method's own (solver.eventdriven)
    last_collision: np.ndarray = _NO_FLOATS  #: (N,) time of each disk's last collision [s]
    guard: np.ndarray = _NO_GUARD  #: (1,) records.GUARD, the collapse guard's window
    #: (N,) int32 permanent id of the disk in each slot, in a scene renumbered in space
    #: (solver.ordering); (0,) where slot and id are one
    ids: np.ndarray = _NO_IDS

    def copy(self) -> SolverState:
        """A deep copy (the kernels change arrays in place)."""
        return SolverState(*(a.copy() for a in self))

    def arrays(self) -> dict[str, np.ndarray]:
        """The state's arrays by name, without the optional fields this scene does not have."""
        return {name: a for name, a in self._asdict().items() if len(a) or name not in OPTIONAL}

    def has(self, name: str) -> bool:
        """Whether the scene carries the optional field `name` (OPTIONAL)."""
        return len(getattr(self, name)) > 0

    def by_id(self, values: np.ndarray) -> np.ndarray:
        """Per-disk `values` of this state's slots, (N, ...), in permanent-id order (a new
        array)."""
        if not self.has("ids"):
            return values.copy()
        ordered = np.empty_like(values)
        ordered[self.ids] = values
        return ordered

    def body_ids(self, bodies: np.ndarray) -> np.ndarray:
        """The permanent ids of `bodies`: free disks' slots (< N) become their ids, wall
        disks (>= N) keep their numbers."""
        if not self.has("ids"):
            return bodies
        n = len(self.pos)
        free = bodies < n
        return np.where(free, self.ids[np.where(free, bodies, 0)], bodies).astype(bodies.dtype)

    def slots_of(self, disks: np.ndarray | list[int]) -> np.ndarray:
        """The slots holding the free disks of permanent ids `disks`."""
        wanted = np.asarray(disks)
        if not self.has("ids"):
            return wanted
        return np.argsort(self.ids)[wanted]

    def numbered(self) -> SolverState:
        """The state with permanent ids, each disk's its slot where it has none yet."""
        if self.has("ids"):
            return self
        return self._replace(ids=np.arange(len(self.pos), dtype=PAIR_DTYPE))

    @property
    def event_driven(self) -> bool:
        """Whether the state is the event-driven method's (it has the collapse guard)."""
        return self.has("guard")

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.clock[0]["t"])

    @property
    def n_pairs(self) -> int:
        """Live length of the pair list [-]."""
        return int(self.counters[0]["n_pairs"])


@dataclass
class RunRecord:
    """What a run has produced so far, beside its state arrays."""

    intervals: list = field(default_factory=list)  #: completed {'measurements', 'profiles'}
    interval_start: float = 0.0  #: start of the open interval [s]
    start_energy: tuple = (0.0, 0.0)  #: (kinetic, elastic) at its start [J]
    #: with numerics.method = "auto": when and why the event-driven method handed over to
    #: the soft one ({'time' [s], 'cause', 'reason'}), None while it has not
    handover: dict | None = None


def empty_history(n_pairs: int) -> np.ndarray:
    """History records of pairs that have never touched."""
    hist = np.zeros(n_pairs, dtype=rec.HIST)
    hist["s1"] = np.inf
    hist["s2"] = np.inf
    return hist


def all_pairs(n_free: int, n_wall: int) -> tuple[np.ndarray, np.ndarray]:
    """Every free-free pair (i < j) and every free-wall pair, sorted: (pair_i, pair_j)."""
    ii, jj = [], []
    for i in range(n_free):
        partners = list(range(i + 1, n_free)) + list(range(n_free, n_free + 2 * n_wall))
        ii.extend([i] * len(partners))
        jj.extend(partners)
    return np.asarray(ii, dtype=PAIR_DTYPE), np.asarray(jj, dtype=PAIR_DTYPE)


def new_state(
    pos: np.ndarray,
    vel: np.ndarray,
    pairs: tuple[np.ndarray, np.ndarray, int],
    top: np.ndarray,
    n_bins: int,
) -> SolverState:
    """A state with these bodies and pair list `pairs` = (pair_i, pair_j, n_pairs): the
    capacity len(pair_i), n_pairs of it live; before any force evaluation: no contact
    history, zero counters and sums."""
    pair_i, pair_j, n_pairs = pairs
    counters = rec.record(rec.COUNTERS)
    counters["n_pairs"] = n_pairs
    return SolverState(
        pos=pos,
        vel=vel,
        acc=np.zeros_like(pos),
        top=top,
        clock=rec.record(rec.CLOCK),
        counters=counters,
        pair_i=pair_i,
        pair_j=pair_j,
        pair_hist=empty_history(len(pair_i)),
        ref_pos=pos.copy(),
        sums=rec.record(rec.SUMS),
        profile=np.zeros(n_bins, dtype=rec.PROFILE),
    )


def initial_lattice(config: RunConfig) -> tuple[np.ndarray, np.ndarray]:
    """The thesis's start: centres (j d, i d), vx = u i / (rows + 1), vy = (-1)^n 0.001 vx.

    With scene.jitter > 0 every centre moves by a uniform random amount in +-jitter d,
    drawn from numpy's PCG64 seeded with run.seed. With dispersity the lattice spacing is
    the largest diameter, (1 + w) d, so that no two disks start in contact; for the
    event-driven method it is (1 + 2 jitter) d, so that no two hard disks start in overlap.
    """
    sc = config.scene
    d = config.particles.diameter
    u = config.shear_speed
    rows, cols = np.meshgrid(np.arange(1, sc.rows + 1), np.arange(1, sc.cols + 1), indexing="ij")
    n = np.arange(1, config.n_free + 1)
    spacing = config.spacing_d * d if config.polydisperse else d
    if config.starts_event_driven:  # hard disks may not start in overlap
        spacing = method_choice.hard_spacing(config) * d
    pos = np.column_stack([cols.ravel() * spacing, rows.ravel() * spacing]).astype(float)
    vx = u * rows.ravel() / (sc.rows + 1)
    vel = np.column_stack([vx, np.where(n % 2 == 0, 1.0, -1.0) * 0.001 * vx])
    if sc.jitter > 0.0:
        rng = np.random.Generator(np.random.PCG64(config.run.seed))
        pos += rng.uniform(-sc.jitter * d, sc.jitter * d, size=pos.shape)
    pos[:, 0] = np.mod(pos[:, 0], sc.width * d)
    return pos, vel


def initial_radii(config: RunConfig) -> np.ndarray:
    """Radii of the free disks [m]: diameters uniform in [(1 - w) d, (1 + w) d], drawn from
    a stream of run.seed of their own (the jitter's is left as it was)."""
    d = config.particles.diameter
    w = config.scene.polydispersity
    seq = np.random.SeedSequence(config.run.seed, spawn_key=(1,))
    rng = np.random.Generator(np.random.PCG64(seq))
    return 0.5 * d * rng.uniform(1.0 - w, 1.0 + w, size=config.n_free)


def initial_state(config: RunConfig) -> SolverState:
    """State at t = 0, before any force evaluation."""
    pos, vel = initial_lattice(config)
    n = config.n_free
    w = config.scene.width
    if config.search == "all_pairs":
        pair_i, pair_j = all_pairs(n, w)
        n_pairs = len(pair_i)
    else:
        # hard disks in cells list no pairs: a hand-over to soft ones grows the list
        cells = config.starts_event_driven and method_choice.uses_cells(config)
        capacity = 0 if cells else LIST_SLOTS_PER_DISK * n + 4 * w + 64
        pair_i = np.zeros(capacity, dtype=PAIR_DTYPE)
        pair_j = np.zeros(capacity, dtype=PAIR_DTYPE)
        n_pairs = 0
    top = rec.record(rec.TOP)
    d = config.particles.diameter
    if config.starts_event_driven:  # clear of the top row, which lies within jitter d
        top["y"] = (config.scene.rows + 1) * method_choice.hard_spacing(config) * d
    elif not config.polydisperse:
        top["y"] = (config.scene.rows + 1 - 0.05) * d
    else:  # the top row just touching the largest disk the last row could hold
        spacing = config.spacing_d * d
        top["y"] = config.scene.rows * spacing + 0.5 * (spacing + d) - 0.05 * d
    top["y_ref"] = np.nan  # forces a list build at the first step
    top["ay"] = -config.drive.gravity
    state = new_state(pos, vel, (pair_i, pair_j, n_pairs), top, config.profile_bins)
    if config.polydisperse:
        state = state._replace(radius=initial_radii(config))
    if config.rheology:
        state = state._replace(rheo=np.zeros(config.profile_bins, dtype=rec.RHEO))
    if config.frictional:
        state = state._replace(omega=np.zeros(n), alpha=np.zeros(n), pair_tan=np.zeros(len(pair_i)))
    if config.starts_event_driven:
        state = event_driven_state(state)
    return state


#: the sections a run started from another run's state shares with it
STARTED_SHARES = ("scene", "particles", "numerics")


def started_from(config: RunConfig, origin_config: RunConfig, origin: SolverState) -> SolverState:
    """The state a run of `config` starts from when it takes the state `origin` of a run of
    `origin_config` (run.start_from): the disks, the top block, the pair list and the
    contact history as they are; the clock, the counters, the sums and the profiles anew at
    t = 0; the top block's acceleration from its force under this drive's load; and, for
    hard disks, no collision remembered. ValueError if the two configs differ in a section
    of STARTED_SHARES (naming the first field)."""
    for section in STARTED_SHARES:
        mine = getattr(config, section).model_dump()
        theirs = getattr(origin_config, section).model_dump()
        for name, value in mine.items():
            if theirs[name] != value:
                raise ValueError(
                    f"run.start_from: {section}.{name} is {value!r} here and "
                    f"{theirs[name]!r} in the run started from; a run starts only from a run of "
                    f"the same {', '.join(STARTED_SHARES)}"
                )
    fresh = initial_state(config)
    top = origin.top.copy()
    top["ay"] = top["fy"] / config.top_mass - config.drive.gravity
    counters = fresh.counters.copy()
    counters["overlaps"] = origin.counters["overlaps"]
    counters["n_pairs"] = origin.counters["n_pairs"]
    state = origin._replace(
        top=top,
        clock=fresh.clock,
        counters=counters,
        sums=fresh.sums,
        profile=fresh.profile,
        rheo=fresh.rheo,
    )
    return event_driven_state(state) if origin.event_driven else state


def event_driven_state(state: SolverState) -> SolverState:
    """`state` with the event-driven method's records: no disk has collided yet."""
    return state._replace(
        last_collision=np.full(len(state.pos), -np.inf), guard=rec.record(rec.GUARD)
    )


def soft_state(state: SolverState) -> SolverState:
    """`state` without the event-driven method's records (a hand-over to the soft method)."""
    return state._replace(last_collision=_NO_FLOATS, guard=_NO_GUARD)


def unkept(sums: np.ndarray) -> float:
    """The value of a sum added to the profile or rheology bins in kernel version 4 (the
    disks' areas, the rattlers, their contacts), for an interval begun before it: 0 while
    the interval has no sample, NaN once it has (undefined, never wrong)."""
    return math.nan if float(sums[0]["profile_t"]) > 0.0 else 0.0


def _upgraded(old: np.ndarray, dtype: np.dtype, added: float = 0.0) -> np.ndarray:
    """Records of an older layout of `dtype` in the current one: the fields both have are
    kept, the ones added since are `added`, the ones dropped since are left out."""
    if old.dtype == dtype:
        return old
    new = np.full(old.shape, added, dtype=dtype) if added else np.zeros(old.shape, dtype=dtype)
    for name in old.dtype.names or ():
        if name in (dtype.names or ()):
            new[name] = old[name]
    return new


def state_from_arrays(arrays: dict[str, np.ndarray]) -> SolverState:
    """The state from a checkpoint's arrays of this format (storage.migrate converts those
    of 0.1.x). Records of an older version take the current layout: the interval sums gain
    the fields added since as zero; the profile and rheology bins gain the sums added in
    kernel version 4 as `unkept` gives them, and the rheology bins drop their areas and
    bonds by centre."""
    present = {name: arrays[name] for name in SolverState._fields if name in arrays}
    present["sums"] = _upgraded(present["sums"], rec.SUMS)
    present["profile"] = _upgraded(present["profile"], rec.PROFILE, unkept(present["sums"]))
    if "rheo" in present:
        present["rheo"] = _upgraded(present["rheo"], rec.RHEO, unkept(present["sums"]))
    return SolverState(**present)
