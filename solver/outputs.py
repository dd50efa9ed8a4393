"""The names of what a run reports, in output order (plain Python: readers import it
without the kernels)."""

#: the thesis's quantities, in table order, and the overlap counting of multi-contacts
TABLE_COLUMNS = (
    "stress_ratio",
    "multi_stress_ratio",
    "shear_fraction",
    "contact_time_fraction",
    "multi_contact_time_fraction",
    "multi_overlap_time_fraction",
    "flow_depth_d",
)
#: the scalar measurements of one interval: the table's, the collisions (per free disk per
#: second, and the collapse guard's share), the load's self-check, the share of the interval
#: the event-driven method computed, then the energy balance, the counts and the version of
#: the kernels that computed the interval (KERNEL_VERSION)
MEASUREMENTS = TABLE_COLUMNS + (
    "collision_frequency",
    "elastic_collision_fraction",
    "load_residual",
    "event_driven_fraction",
    "energy_input",
    "energy_dissipated",
    "kinetic_energy_change",
    "elastic_energy_change",
    "energy_residual",
    "max_overlap_d",
    "steps",
    "jumps",
    "kernel_version",
)
#: the kernels' version, recorded in every interval row: raised by every change that alters
#: the bits some config computes, so that a run resumed across such a change shows which
#: version computed each interval (rows that lack it were computed by version 1). Version 2:
#: the event-driven method's prediction horizon; 3: event-driven scenes from five diameters
#: wide predict in cells (solver.eventdriven.cell_loop)
KERNEL_VERSION = 3
#: the version of the rows computed before the version was recorded
UNRECORDED_KERNEL_VERSION = 1
#: the y-profiles of one interval, each (bins,)
PROFILES = ("solid_fraction", "mean_vx", "granular_temperature")
#: with run.rheology, the central layer's scalars (solver.rheology), after MEASUREMENTS
RHEOLOGY_MEASUREMENTS = (
    "inertial_number",
    "friction_coefficient",
    "solid_fraction",
    "coordination_number",
    "sliding_fraction",
    "shear_rate",
    "pressure",
)
#: with run.rheology, the profiles it adds, each (bins,)
RHEOLOGY_PROFILES = ("sigma_xx", "sigma_yy", "sigma_xy", "shear_rate", "spin")


def measurement_names(rheology: bool) -> tuple[str, ...]:
    """What an interval row of a run holds, in output order."""
    return MEASUREMENTS + RHEOLOGY_MEASUREMENTS if rheology else MEASUREMENTS


def profile_names(rheology: bool) -> tuple[str, ...]:
    """The profiles of a run's intervals, in output order."""
    return PROFILES + RHEOLOGY_PROFILES if rheology else PROFILES


def names_in(row: dict) -> tuple[str, ...]:
    """The measurements a row holds, in output order."""
    return measurement_names("inertial_number" in row)
