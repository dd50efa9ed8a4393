"""The run configuration: RunConfig, its sections (solver.sections) checked together, the
values derived from it, and its canonical form and hashes (docs/model.md).

Invalid input is rejected with the field and the bound it broke.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import Any

from pydantic import BaseModel, model_validator

from . import limits, method_choice
from .closed_forms import Hysteretic, spring_stable_step
from .codes import CONTACT_LAWS
from .sections import (
    DEFAULT_TOLERANCE,
    PARTITION_FROM,
    DriveConfig,
    NumericsConfig,
    ParticlesConfig,
    RunOptions,
    SceneConfig,
    Section,
)
from .timestep import STABILITY_MARGIN, AutoStep, auto_ratio, estimated_ratio


class RunConfig(Section):
    """A complete, validated SNOFLO run."""

    scene: SceneConfig = SceneConfig()
    particles: ParticlesConfig = ParticlesConfig()
    drive: DriveConfig = DriveConfig()
    numerics: NumericsConfig = NumericsConfig()
    run: RunOptions = RunOptions()

    @model_validator(mode="after")
    def _consistent(self) -> RunConfig:
        sc = self.scene
        if sc.cols > sc.width:
            raise ValueError(
                f"scene.cols = {sc.cols} is wider than the cell: at most scene.width = {sc.width}"
            )
        if self.polydisperse and sc.cols * self.spacing_d > sc.width:
            raise ValueError(
                f"scene.cols = {sc.cols} disks at the lattice spacing (1 + w) d = "
                f"{self.spacing_d:g} d do not fit in scene.width = {sc.width}: at most "
                f"{math.floor(sc.width / self.spacing_d)} columns"
            )
        if self.n_free > limits.MAX_FREE_DISKS:
            raise ValueError(
                f"scene.rows x scene.cols = {self.n_free} free disks exceeds "
                f"{limits.MAX_FREE_DISKS}"
            )
        if self.numerics.partitions is not None and self.numerics.partitions > self.n_free:
            raise ValueError(
                f"numerics.partitions = {self.numerics.partitions} exceeds the "
                f"{self.n_free} free disks"
            )
        if self.run.rheology is False and self.polydisperse:
            raise ValueError(
                "run.rheology = false needs disks of one size: the solid fraction of a "
                "polydisperse run is measured with the rheology's area sums"
            )
        limits.check_contact_law(self)
        limits.check_schedule(self)
        if self.numerics.method != "soft":
            method_choice.check_event_driven(self)
        if not self.contact_time > 0.0:
            raise ValueError(
                f"particles.mass = {self.particles.mass:g} kg with these stiffnesses "
                "gives no resolvable contact time"
            )
        limits.check_representable(self)
        if self.expected_steps > limits.MAX_STEPS:
            raise ValueError(
                f"run.duration / numerics.dt = {self.expected_steps:.3g} steps exceeds "
                f"{limits.MAX_STEPS:.0e}"
            )
        limit = self.stability_limit
        if self.numerics.dt != "auto" and self.numerics.check_stability and self.dt_over_tc > limit:
            raise ValueError(
                f"numerics.dt = {self.numerics.dt:g} s is dt/t_c = {self.dt_over_tc:.3g}, "
                "above the "
                f"{self.numerics.integrator} stability limit {limit:.3g} ({self._stiffest_spring} "
                f"{self._lightest_contact}): use dt <= "
                f"{limit * self.contact_time:.3g} s, or numerics.check_stability = false"
            )
        return self

    # --- derived values ---------------------------------------------------------------------
    @property
    def n_free(self) -> int:
        """Free disks [-]."""
        return self.scene.rows * self.scene.cols

    @property
    def frictional(self) -> bool:
        """Whether the disks carry tangential forces and spin (particles.friction > 0)."""
        return self.particles.friction > 0.0

    @property
    def polydisperse(self) -> bool:
        """Whether the disks' sizes are drawn (scene.polydispersity > 0)."""
        return self.scene.polydispersity > 0.0

    @property
    def n_intervals(self) -> int:
        """Averaging intervals in the run [-]."""
        return int(round(self.run.duration / self.run.interval))

    @property
    def shear_speed(self) -> float:
        """Top-block speed u [m/s]."""
        dr = self.drive
        if dr.shear_speed_d_per_s is not None:
            return dr.shear_speed_d_per_s * self.particles.diameter
        return 5.0 if dr.shear_speed is None else dr.shear_speed

    @property
    def top_mass(self) -> float:
        """m_top = P W d^2 / g [kg]."""
        d = self.particles.diameter
        return self.drive.overburden * self.scene.width * d * d / self.drive.gravity

    @property
    def law(self) -> Hysteretic:
        """The closed forms of the contact law (solver.closed_forms)."""
        return CONTACT_LAWS[self.numerics.contact_law].forms

    @property
    def damping_ratio(self) -> float:
        """Normal damping ratio zeta of the contact law (0 but for the dashpot) [-]."""
        return self.law.damping(self.particles.k_load, self.particles.k2)

    def contact_time_for(self, reduced_mass: float) -> float:
        """Contact time of reduced mass mu [kg] on this config's contact law [s]."""
        return self.law.contact_time(reduced_mass, self.particles.k_load, self.particles.k2)

    @property
    def contact_time(self) -> float:
        """Binary contact time t_c of two free disks (mu = m/2) [s]."""
        return self.contact_time_for(0.5 * self.particles.mass)

    @property
    def shortest_contact_time(self) -> float:
        """Contact time of the scene's shortest contact: two of the smallest free disks, or a
        disk against a lighter top block [s]."""
        w = self.scene.polydispersity
        return min(
            self.contact_time * math.sqrt(1.0 - w), self.contact_time_for(self.block_reduced_mass)
        )

    def _auto_arguments(self) -> tuple:
        """(K1, K2, integrator, law, tolerance, largest dt/t_c of the shortest contact)."""
        nu = self.numerics
        top = STABILITY_MARGIN * self.stability_limit * self.contact_time
        tolerance = DEFAULT_TOLERANCE if nu.tolerance is None else nu.tolerance
        return (self.particles.k_load, self.particles.k2, nu.integrator, nu.contact_law,
                tolerance, top / self.shortest_contact_time)  # fmt: skip

    @cached_property
    def auto_step(self) -> AutoStep | None:
        """What `numerics.dt = "auto"` chose (solver.timestep), None for a given dt. It
        simulates the isolated collision with the compiled step: the worker that runs the
        config asks for it, validation does not (`estimated_step`)."""
        if self.numerics.dt != "auto":
            return None
        return auto_ratio(*self._auto_arguments())

    @property
    def step(self) -> float:
        """The fixed time step the run takes: numerics.dt, or the one "auto" chose [s]."""
        dt = self.numerics.dt
        if dt != "auto":
            return dt
        assert self.auto_step is not None
        return self.auto_step.ratio * self.shortest_contact_time

    @cached_property
    def estimated_step(self) -> float:
        """numerics.dt, or what "auto" would choose by solver.timestep's table [s]: for the
        cost and the limits of a run, found without compiled code."""
        dt = self.numerics.dt
        if dt != "auto":
            return dt
        return estimated_ratio(*self._auto_arguments()).ratio * self.shortest_contact_time

    def step_record(self) -> dict:
        """The step the run takes and how it was set, as results and summaries show it."""
        auto = self.auto_step
        record = {"dt": self.step, "dt_over_tc": self.dt_over_tc, "auto": auto is not None}
        if auto is not None:
            record["tolerance"] = auto.tolerance
            record["restitution_error"] = auto.error
            record["at_stability_margin"] = auto.limit_reached
        return record

    @property
    def dt_over_tc(self) -> float:
        """Steps per contact, inverted [-]."""
        return self.step / self.contact_time

    @property
    def block_reduced_mass(self) -> float:
        """Reduced mass of a free disk against the top block, m m_top / (m + m_top) [kg]."""
        m, m_top = self.particles.mass, self.top_mass
        return m * m_top / (m + m_top)

    @property
    def stability_limit(self) -> float:
        """Largest dt/t_c: Verlet's linear limit for the law's stiffest normal spring
        (solver.closed_forms) and the lightest contact's reduced mass, mu = m/2 between free
        disks unless the top block is lighter [-].

        With dispersity the lightest pair is two of the smallest disks, (1 - w) d across, whose
        stiffness scales with their reduced radius (so k/mu as for mu = (1 - w) m / 2); with
        friction the tangential spring with both disks' rotation may be stiffer still."""
        k1, k2, m = self.particles.k_load, self.particles.k2, self.particles.mass
        dt = self.law.stable_step(min(0.5 * m, self.block_reduced_mass), k1, k2)
        w = self.scene.polydispersity
        if self.polydisperse:
            dt = min(dt, self.law.stable_step(0.5 * m * (1 - w), k1, k2))
        if self.frictional:
            # 1/m_t = 1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j = 6/m for two equal uniform disks
            small = (1 - w) ** 2 * m
            omega_t = math.sqrt(self.particles.kt * (1 - w) * 6.0 / small)
            dt = min(dt, spring_stable_step(omega_t, 0.0))
        return dt / self.contact_time

    @property
    def _stiffest_spring(self) -> str:
        law, zeta = self.law, self.damping_ratio
        k = law.stiffness(self.particles.k_load, self.particles.k2)
        damped = f" and damping ratio {zeta:.3g}" if zeta > 0.0 else ""
        return (f"omega_max dt < {spring_stable_step(1.0, zeta):.3g} for {law.stiffest} = "
                f"{k:.4g} N/m{damped}")  # fmt: skip

    @property
    def _lightest_contact(self) -> str:
        if self.block_reduced_mass < 0.5 * self.particles.mass:
            return f"against the top block of {self.top_mass:.3g} kg"
        return "between two free disks"

    @property
    def rheology(self) -> bool:
        """Whether the run measures the central layer's rheology (solver.rheology)."""
        if self.run.rheology is not None:
            return self.run.rheology
        return self.frictional or self.polydisperse

    @property
    def seeded(self) -> bool:
        """Whether run.seed changes the run: it draws the lattice's jitter and the disks' sizes
        (solver.state), unless the run starts from another run's disks (run.start_from)."""
        if self.run.start_from is not None:
            return False
        return self.scene.jitter > 0.0 or self.polydisperse

    @property
    def spacing_d(self) -> float:
        """Spacing of the initial lattice: the largest diameter, (1 + w) d [d]."""
        return 1.0 + self.scene.polydispersity

    @property
    def ceiling_d(self) -> float:
        """Height of the top row above which the block has flown off [d]."""
        if self.numerics.max_flow_depth is not None:
            return self.numerics.max_flow_depth
        if self.polydisperse:
            return 4.0 * (self.scene.rows * self.spacing_d + 1)
        return 4.0 * (self.scene.rows + 1)

    @property
    def profile_bins(self) -> int:
        """Number of y-profile bins, covering the floor up to the ceiling [-]."""
        return int(math.ceil(self.ceiling_d / self.run.profile_bin))

    @property
    def memory_bytes(self) -> float:
        """Estimated memory of the run in a worker: state, list, run record [bytes]."""
        return limits.memory_bytes(self)

    @property
    def expected_steps(self) -> float:
        """Upper bound of fixed steps, duration / dt (jumps make it fewer; with dt = "auto",
        by the estimated step) [-]."""
        return self.run.duration / self.estimated_step

    @property
    def restitution(self) -> float:
        """Binary-collision restitution e = sqrt(K1/K2) [-]: the soft law's (the dashpot's
        K2 is K1 / e^2, carrying only e), which the event-driven method applies along the
        normal."""
        return math.sqrt(self.particles.k_load / self.particles.k2)

    @property
    def load_number(self) -> float:
        """m_top g t_c / (m u) [-] (solver.method_choice.load_number)."""
        return method_choice.load_number(self)

    @property
    def starts_event_driven(self) -> bool:
        """Whether the run starts event-driven (solver.method_choice)."""
        return method_choice.starts_event_driven(self)

    @property
    def collapse_limits(self) -> tuple[float, float]:
        """The collapse guard's limits (solver.method_choice.collapse_limits) [-]."""
        return method_choice.collapse_limits(self)

    @property
    def search(self) -> str:
        """The neighbour search this scene uses: 'all_pairs' or 'cell_list'."""
        if self.starts_event_driven and not method_choice.uses_cells(self):
            return "all_pairs"  # the event-driven method's list, kept after a hand-over
        if self.numerics.neighbour_search != "auto":
            return self.numerics.neighbour_search
        # measured: on the nine-disk thesis scene the list's ~25 pairs beat all 108 pairs 1.9x
        return "cell_list"

    @property
    def snapshots(self) -> bool:
        """Whether the run writes snapshots (run.snapshot_every or picture_every_interval)."""
        return self.run.snapshot_every is not None or bool(self.run.picture_every_interval)

    @property
    def snapshot_count(self) -> int:
        """At most how many snapshots the whole run writes, t = 0 included [-]."""
        if not self.snapshots:
            return 0
        count = 1 + (self.n_intervals if self.run.picture_every_interval else 0)
        if self.run.snapshot_every is not None:
            count += math.floor(self.run.duration / self.run.snapshot_every * (1 + 1e-12))
        return count

    @property
    def sorts_in_space(self) -> bool:
        """Whether the soft method renumbers this scene's disks in space (solver.ordering):
        a cell-built list in several parts (by default from PARTITION_FROM free disks)."""
        return (
            self.numerics.method != "event_driven"
            and self.search == "cell_list"
            and self.partitions > 1
        )

    @property
    def partitions(self) -> int:
        """Disk index ranges of the force evaluation (see solver.forces) [-]."""
        if self.numerics.partitions is not None:
            return self.numerics.partitions
        return 1 if self.n_free < PARTITION_FROM else 2

    def derived(self) -> dict:
        """Derived values a user checks a config with (SI units)."""
        return {
            "n_free": self.n_free,
            "shear_speed": self.shear_speed,
            "shear_speed_d_per_s": self.shear_speed / self.particles.diameter,
            **(
                {"k_unload": self.particles.k2}
                if self.law.unloading_spring
                else {"damping_ratio": self.damping_ratio}
            ),
            "top_mass": self.top_mass,
            "contact_time": self.contact_time,
            "contact_time_wall": self.contact_time_for(self.particles.mass),
            "dt": self.step,
            "dt_over_tc": self.dt_over_tc,
            "stability_limit": self.stability_limit,
            "expected_steps": self.expected_steps,
            "intervals": self.n_intervals,
            "search": self.search,
            "partitions": self.partitions,
            "sorts_in_space": self.sorts_in_space,
            "method": "event_driven" if self.starts_event_driven else "soft",
            "load_number": self.load_number,
        }

    # a config is frozen, so its canonical form and hashes are computed once
    @cached_property
    def canonical(self) -> str:
        """Sorted, explicit JSON of the config (defaults written out, see ADDED_OPTIONAL)."""
        return json.dumps(_hashed_form(self), sort_keys=True, separators=(",", ":"))

    @cached_property
    def _content_hash(self) -> str:
        return hashlib.sha256(self.canonical.encode()).hexdigest()

    @cached_property
    def _trajectory_hash(self) -> str:
        data = _hashed_form(self)
        del data["run"]["duration"]
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()

    def content_hash(self) -> str:
        """SHA-256 of the canonical JSON form: equal configs, equal hashes."""
        return self._content_hash

    def trajectory_hash(self) -> str:
        """Hash of everything but run.duration: configs that share it share their trajectory
        up to the shorter duration, which is what lets a finished run be extended."""
        return self._trajectory_hash

    def with_duration(self, duration: float) -> RunConfig:
        """The same run, longer or shorter (validated)."""
        data = self.model_dump(mode="json")
        data["run"]["duration"] = duration
        return RunConfig.model_validate(data)

    def model_copy(
        self, *, update: Mapping[str, Any] | None = None, deep: bool = False
    ) -> RunConfig:
        """A validated copy with top-level sections replaced (no stale cached hashes)."""
        data = self.model_dump(mode="json")
        data.update(
            {
                k: v.model_dump(mode="json") if isinstance(v, BaseModel) else v
                for k, v in (update or {}).items()
            }
        )
        return RunConfig.model_validate(data)


#: optional fields added after run directories and registries held configs: written out and
#: hashed only when set, so that a config stored before them keeps its hashes (its checkpoints
#: still resume, a resubmission still finds its run)
ADDED_OPTIONAL = {
    ("numerics", "partitions"): None,
    ("run", "picture_every_interval"): None,
    ("scene", "polydispersity"): 0.0,
    ("particles", "friction"): 0.0,
    ("particles", "k_tangential"): None,
    ("run", "rheology"): None,
    ("run", "wall_exclusion_d"): 5.0,
    ("numerics", "tolerance"): None,
    ("numerics", "method"): "soft",
    ("numerics", "max_elastic_fraction"): None,
    ("numerics", "max_collision_rate"): None,
    ("run", "start_from"): None,
}


def _hashed_form(config: RunConfig) -> dict:
    data = config.model_dump(mode="json")
    for (section, name), default in ADDED_OPTIONAL.items():
        if data[section][name] == default:
            del data[section][name]
    return data


def canonical_json(config: RunConfig) -> str:
    """Sorted, explicit JSON of a config (defaults written out, see ADDED_OPTIONAL)."""
    return config.canonical


def load_config(path: str | Path) -> RunConfig:
    """Read a RunConfig from a .toml or .json file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".toml", ".json"):
        raise ValueError(f"{path}: config files end in .toml or .json")
    text = path.read_text()
    data = tomllib.loads(text) if suffix == ".toml" else json.loads(text)
    return RunConfig.model_validate(data)
