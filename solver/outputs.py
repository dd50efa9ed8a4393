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
#: the scalar measurements of one interval: the table's, then the energy balance and counts
MEASUREMENTS = TABLE_COLUMNS + (
    "energy_input",
    "energy_dissipated",
    "kinetic_energy_change",
    "elastic_energy_change",
    "energy_residual",
    "max_overlap_d",
    "steps",
    "jumps",
)
#: the y-profiles of one interval, each (bins,)
PROFILES = ("solid_fraction", "mean_vx", "granular_temperature")
