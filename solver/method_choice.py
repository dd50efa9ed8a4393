"""Which method a run uses, and what the event-driven one refuses (docs/model.md, "The
event-driven method"): the load number that numerics.method = 'auto' reads, the collapse
guard's limits and the scenes hard disks do not model."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .sections import DEFAULT_MAX_COLLISION_RATE, DEFAULT_MAX_ELASTIC_FRACTION

if TYPE_CHECKING:
    from .config import RunConfig

#: scene width [d] from which the event-driven method predicts in cells, one event per disk
#: (solver.eventdriven.cell_loop), rather than over the static all-pairs list: the cells
#: need five columns at least a diameter wide, so that a disk's reach across the period's
#: seam has one image only. Measured at 2 kPa, 10^4 d/s: 1.3 against 2.6 us a collision
#: with 24 disks, 1.1 against 7.5 with 96 (the all-pairs loop flies every disk at every
#: event). The thesis scene (W = 4) stays on the all-pairs loop.
MIN_CELL_COLUMNS = 5
#: free disks the event-driven method takes over its all-pairs list (narrow scenes)
MAX_EVENT_DRIVEN_DISKS = 1000
#: numerics.method = "auto" starts event-driven below this load number (see load_number).
#: On the thesis scene at 2 kPa hard disks threw the block off its pile in 5 of 8 runs of 4 s
#: at 6000 d/s (load number 0.017), 3 of 8 at 7000 (0.014) and 1 of 8 at 8000 (0.013), and in
#: none of 8 runs of 10 s at 9000, 10^4 and 1.2 x 10^4 d/s (0.011, 0.010, 0.008); from 5 kPa at
#: 5000 d/s, and below 5000 d/s at 2 kPa, they collapsed (bench.methods)
AUTO_LOAD_NUMBER = 0.012
#: collisions per window of the event-driven method's collapse guard
EVENT_WINDOW = 2000
#: the TC model's time as a fraction of the soft contact time t_c. Measured on the thesis
#: scene at 2 kPa: with t_c itself the guard made 15 % of the collisions elastic, which took
#: the dissipation out of the dense part of the flow until the block was thrown up (within
#: 1 s); with 0.3 t_c it acts on 6 % and the flow holds (0.1 t_c: 4 %)
TC_FRACTION = 0.3


def load_number(config: RunConfig) -> float:
    """m_top g t_c / (m u) [-]: the load's impulse over one soft contact time against a
    disk's momentum at the shear speed. Small, the block is held up by brief separate
    collisions; near one, a disk under it is pressed for a contact time and more."""
    u = abs(config.shear_speed)
    if u == 0.0:
        return math.inf
    return (
        config.top_mass * config.drive.gravity * config.contact_time / (config.particles.mass * u)
    )


def starts_event_driven(config: RunConfig) -> bool:
    """Whether the run starts with the event-driven method: numerics.method =
    'event_driven', or 'auto' below the load number AUTO_LOAD_NUMBER."""
    method = config.numerics.method
    return method == "event_driven" or (method == "auto" and load_number(config) < AUTO_LOAD_NUMBER)


def collapse_limits(config: RunConfig) -> tuple[float, float]:
    """(largest forced-elastic share, largest collisions per disk per t_c) of the
    event-driven method's collapse guard [-]."""
    nu = config.numerics
    elastic = nu.max_elastic_fraction
    rate = nu.max_collision_rate
    return (
        DEFAULT_MAX_ELASTIC_FRACTION if elastic is None else elastic,
        DEFAULT_MAX_COLLISION_RATE if rate is None else rate,
    )


def uses_cells(config: RunConfig) -> bool:
    """Whether the event-driven method predicts in cells: in scenes at least
    MIN_CELL_COLUMNS diameters wide."""
    return config.scene.width >= MIN_CELL_COLUMNS


def check_event_driven(config: RunConfig) -> None:
    """Refuse, with ValueError, what the event-driven method does not model: friction,
    disks of several sizes, contact stresses, and more than MAX_EVENT_DRIVEN_DISKS disks
    or another list than its static all-pairs one."""
    method = f"numerics.method = '{config.numerics.method}'"
    unmodelled = (
        ("particles.friction", config.particles.friction, 0.0),
        ("scene.polydispersity", config.scene.polydispersity, 0.0),
    )
    for name, value, only in unmodelled:
        if value != only:
            raise ValueError(
                f"{method} models frictionless disks of one size: {name} = {value:g} "
                f"needs numerics.method = 'soft'"
            )
    if config.run.rheology:
        raise ValueError(
            f"{method}: run.rheology needs contact stresses, which instantaneous "
            "collisions do not have; use numerics.method = 'soft'"
        )
    if config.numerics.neighbour_search == "cell_list" and not uses_cells(config):
        raise ValueError(
            f"{method} predicts collisions over the all-pairs list in scenes narrower than "
            f"{MIN_CELL_COLUMNS} d: numerics.neighbour_search = 'cell_list' is for the soft "
            "method there"
        )
    spacing = hard_spacing(config)
    if starts_event_driven(config) and config.scene.cols * spacing > config.scene.width:
        raise ValueError(
            f"{method} starts hard disks apart, spaced (1 + 2 jitter) d = {spacing:g} d: "
            f"scene.cols = {config.scene.cols} of them do not fit in scene.width = "
            f"{config.scene.width}"
        )
    if config.numerics.partitions not in (None, 1) and not uses_cells(config):
        raise ValueError(f"{method} runs on one part: numerics.partitions must be 1")
    if config.n_free > MAX_EVENT_DRIVEN_DISKS and not uses_cells(config):
        raise ValueError(
            f"{method} takes at most {MAX_EVENT_DRIVEN_DISKS} free disks in a scene narrower "
            f"than {MIN_CELL_COLUMNS} d (its collisions are predicted over all "
            f"{config.n_free * (config.n_free - 1) // 2} pairs there): widen scene.width or "
            "use numerics.method = 'soft'"
        )


def hard_spacing(config: RunConfig) -> float:
    """Lattice spacing of the event-driven method's start, (1 + 2 jitter) [d]: jittered
    hard disks must start apart."""
    return 1.0 + 2.0 * config.scene.jitter
