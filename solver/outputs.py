"""What a run reports, each quantity once: its name, label, unit and meaning, and from them
the names in output order (plain Python: readers import it without the kernels)."""

from __future__ import annotations

from typing import NamedTuple


class Quantity(NamedTuple):
    """One thing a run reports: its name in rows and files, the label and unit a plot or a
    table shows, whether it is an interval's scalar or a y-profile, and what it is."""

    name: str
    label: str
    unit: str  #: "" for a pure number
    kind: str  #: "interval" (one value per interval) or "profile" (one per bin)
    group: str  #: "table", "run", "energy", "count", "rheology"
    description: str

    @property
    def axis_label(self) -> str:
        """The label with its unit, as an axis shows it."""
        return f"{self.label} [{self.unit}]" if self.unit else self.label


def _q(name, label, unit, kind, group, description):
    return Quantity(name, label, unit, kind, group, description)


#: every quantity a run reports, in output order within each kind and group (docs/model.md)
QUANTITIES = (
    # the thesis's quantities, in table order, and the overlap counting of multi-contacts
    _q("stress_ratio", "S/N", "", "interval", "table", "shear over normal force on the top block"),
    _q("multi_stress_ratio", "M/N", "", "interval", "table",
       "S/N over the steps with a multi-particle contact"),
    _q("shear_fraction", "M/S", "", "interval", "table", "(M/N) / (S/N)"),
    _q("contact_time_fraction", "contact time fraction", "", "interval", "table",
       "time with at least one active contact, over the interval"),
    _q("multi_contact_time_fraction", "multi-contact time fraction", "", "interval", "table",
       "time with a multi-particle contact, over the interval"),
    _q("multi_overlap_time_fraction", "multi-contact fraction, overlaps counted", "",
       "interval", "table", "time with a disk overlapping two others, force or not"),
    _q("flow_depth_d", "flow depth", "d", "interval", "table", "time average of y_top / d"),
    # the collisions, the load's self-check, the share of the event-driven method
    _q("collision_frequency", "collision frequency", "1/s", "interval", "run",
       "contacts begun (soft) or collisions (event-driven) per free disk per second"),
    _q("elastic_collision_fraction", "elastic collision fraction", "", "interval", "run",
       "share of collisions the collapse guard made elastic (event-driven only)"),
    _q("load_residual", "load residual", "", "interval", "run",
       "the disks' mean load on the block over its weight, minus 1"),
    _q("event_driven_fraction", "event-driven fraction", "", "interval", "run",
       "share of the interval the event-driven method computed"),
    # the energy balance
    _q("energy_input", "energy input", "J", "interval", "energy",
       "work of the top row on the disks"),
    _q("energy_dissipated", "energy dissipated", "J", "interval", "energy",
       "the contact law's loss"),
    _q("kinetic_energy_change", "kinetic energy change", "J", "interval", "energy",
       "of the free disks"),
    _q("elastic_energy_change", "elastic energy change", "J", "interval", "energy",
       "energy stored in the contacts"),
    _q("energy_residual", "energy residual", "", "interval", "energy",
       "(input - dissipated - changes) / max(|input|, |dissipated|)"),
    # the counts and the version of the kernels that computed the interval (KERNEL_VERSION)
    _q("max_overlap_d", "largest overlap", "d", "interval", "count",
       "the largest overlap of the interval"),
    _q("steps", "steps", "", "interval", "count", "time steps taken"),
    _q("jumps", "free-flight jumps", "", "interval", "count",
       "exact jumps over contact-free stretches"),
    _q("kernel_version", "kernel version", "", "interval", "count",
       "the version of the kernels that computed the interval"),
    # with run.rheology, the central layer's scalars (solver.rheology)
    _q("inertial_number", "inertial number I", "", "interval", "rheology",
       "shear rate x mean diameter / sqrt(pressure / density), central layer"),
    _q("friction_coefficient", "μ = -σxy/σyy", "", "interval", "rheology",
       "shear over normal stress, central layer"),
    _q("solid_fraction", "solid fraction", "", "interval", "rheology",
       "area fraction of the central layer, the disks cut by its edges"),
    _q("coordination_number", "coordination number", "", "interval", "rheology",
       "force-bearing contacts per disk, rattlers (fewer than two) left out, central layer"),
    _q("rattler_fraction", "rattlers", "", "interval", "rheology",
       "share of disks with fewer than two force-bearing contacts, central layer"),
    _q("sliding_fraction", "sliding contacts", "", "interval", "rheology",
       "share of contacts at the Coulomb limit, central layer"),
    _q("shear_rate", "shear rate", "1/s", "interval", "rheology", "d(mean vx)/dy, central layer"),
    _q("pressure", "pressure σyy", "N/m", "interval", "rheology", "normal stress, central layer"),
    _q("granular_temperature", "granular temperature", "m²/s²", "interval", "rheology",
       "(var vx + var vy) / 2 about each bin's mean flow, mass-weighted, central layer"),
    # the y-profiles of one interval, each (bins,)
    _q("solid_fraction", "solid fraction", "", "profile", "run",
       "area fraction per bin, the disks cut by its edges"),
    _q("mean_vx", "mean vx", "m/s", "profile", "run", "mean x velocity per bin"),
    _q("granular_temperature", "granular temperature", "m²/s²", "profile", "run",
       "(var vx + var vy) / 2 per bin"),
    # with run.rheology, the profiles it adds
    _q("sigma_xx", "σxx", "N/m", "profile", "rheology", "stress per bin"),
    _q("sigma_yy", "σyy", "N/m", "profile", "rheology", "stress per bin"),
    _q("sigma_xy", "σxy", "N/m", "profile", "rheology", "stress per bin"),
    _q("shear_rate", "shear rate", "1/s", "profile", "rheology", "d(mean vx)/dy per bin"),
    _q("spin", "mean spin", "rad/s", "profile", "rheology", "mean angular velocity per bin"),
)  # fmt: skip


def _names(kind: str, *groups: str) -> tuple[str, ...]:
    return tuple(q.name for q in QUANTITIES if q.kind == kind and q.group in groups)


#: the thesis's quantities, in table order, and the overlap counting of multi-contacts
TABLE_COLUMNS = _names("interval", "table")
#: the scalar measurements of one interval, in output order
MEASUREMENTS = _names("interval", "table", "run", "energy", "count")
#: with run.rheology, the central layer's scalars (solver.rheology), after MEASUREMENTS
RHEOLOGY_MEASUREMENTS = _names("interval", "rheology")
#: the y-profiles of one interval, each (bins,)
PROFILES = _names("profile", "run")
#: with run.rheology, the profiles it adds, each (bins,)
RHEOLOGY_PROFILES = _names("profile", "rheology")
#: the kernels' version, recorded in every interval row: raised by every change that alters
#: the bits some config computes, so that a run resumed across such a change shows which
#: version computed each interval (rows that lack it were computed by version 1). Version 2:
#: the event-driven method's prediction horizon; 3: event-driven scenes from five diameters
#: wide predict in cells (solver.eventdriven.cell_loop); 4: the solid-fraction profile is
#: the disks' area within each bin (each disk cut by the bins' edges), not their centres'
#: count times a disk's area, and the central layer's solid fraction the same; its
#: coordination number leaves the rattlers out (counted apart); 5: scenes of the soft method
#: in several parts renumber their disks in space (solver.ordering), which changes the order
#: of their sums
KERNEL_VERSION = 5
#: the version of the rows computed before the version was recorded
UNRECORDED_KERNEL_VERSION = 1


def axis_label(name: str, kind: str = "interval") -> str:
    """The axis label of quantity `name` (of `kind`), the name itself if it is none."""
    for q in QUANTITIES:
        if q.name == name and q.kind == kind:
            return q.axis_label
    return name


def measurement_names(rheology: bool) -> tuple[str, ...]:
    """What an interval row of a run holds, in output order."""
    return MEASUREMENTS + RHEOLOGY_MEASUREMENTS if rheology else MEASUREMENTS


def profile_names(rheology: bool) -> tuple[str, ...]:
    """The profiles of a run's intervals, in output order."""
    return PROFILES + RHEOLOGY_PROFILES if rheology else PROFILES


def names_in(row: dict) -> tuple[str, ...]:
    """The measurements a row holds, in output order."""
    return measurement_names("inertial_number" in row)
