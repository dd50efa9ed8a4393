"""Turning a kernel status into a specific, loud error (docs/model.md, "Failures")."""

from __future__ import annotations

from . import codes
from .config import RunConfig
from .method_choice import EVENT_WINDOW, TC_FRACTION


class SolverFailure(RuntimeError):
    """A run left the model's validity; `cause` is a short key, `time` the simulated time [s]."""

    def __init__(self, cause: str, message: str, time: float, value: float):
        super().__init__(message)
        self.cause = cause
        self.time = time
        self.value = value


def _dt_hint(config: RunConfig) -> str:
    ratio = config.dt_over_tc
    if config.numerics.integrator == "snoflo1988" and ratio > 0.02:
        return (
            f"dt/t_c = {ratio:.3g} is too large for the snoflo1988 integrator, which gains "
            f"energy in every contact (first order in dt)"
        )
    if ratio > 0.1:
        return f"dt/t_c = {ratio:.3g} is too large ({1 / ratio:.2g} steps per contact)"
    return (
        f"dt/t_c = {ratio:.3g} resolves contacts, so the load is too high for the "
        f"stiffness (overburden {config.drive.overburden:g} Pa, "
        f"K1 = {config.particles.k_load:g} N/m)"
    )


def energy_failure(row: dict, config: RunConfig) -> SolverFailure:
    """The failure of an interval whose energy balance shows energy created."""
    created = -row["energy_residual"]
    msg = (
        f"energy created: the interval {row['t_start']:.6g}-{row['t_end']:.6g} s gained "
        f"{created:.3g} of its energy input beyond it (limit "
        f"{config.numerics.max_energy_created:g}): {_dt_hint(config)}"
    )
    return SolverFailure("energy_created", msg, row["t_end"], created)


def _collapse_message(code: int, value: float, at: str, config: RunConfig) -> str:
    """The event-driven collapse guard's message: what it counted, against which limit."""
    elastic, rate = config.collapse_limits
    if code == codes.FAIL_COLLISION_RATE:
        counted = (
            f"{value:.3g} collisions per free disk per contact time t_c = "
            f"{config.contact_time:.3g} s over the last {EVENT_WINDOW} collisions, above "
            f"numerics.max_collision_rate = {rate:g}"
        )
    else:
        counted = (
            f"the collapse guard made {value:.1%} of the last {EVENT_WINDOW} collisions "
            f"elastic (repeats within {TC_FRACTION:g} t_c = "
            f"{TC_FRACTION * config.contact_time:.3g} s, or slower than g t_c), above "
            f"numerics.max_elastic_fraction = {elastic:g}"
        )
    return (
        f"inelastic collapse: {counted}, {at}: contacts endure (load number "
        f"{config.load_number:.3g}), which hard disks do not model; use numerics.method = "
        "'soft' or 'auto'"
    )


def describe(code: int, info, config: RunConfig, hard_disks: bool = False) -> SolverFailure:
    """The failure for kernel status `code` with its records.INFO record `info`;
    `hard_disks` when the event-driven method ran the failing call."""
    d = config.particles.diameter
    value, index, t = float(info["value"]), int(info["index"]), float(info["time"])
    at = f"at t = {t:.6g} s"
    if code == codes.FAIL_OVERLAP:
        msg = (
            f"overlap {value / d:.4g} d exceeds the limit of "
            f"{config.numerics.overlap_limit:.4g} d {at}: {_dt_hint(config)}"
        )
    elif code == codes.FAIL_NONFINITE:
        who = "the top block" if index < 0 else f"disk {index}"
        msg = (
            f"non-finite position or speed of {who} {at} (dt/t_c = {config.dt_over_tc:.3g}): "
            f"the state fed to the solver was not finite, or it blew up"
        )
    elif code == codes.FAIL_LEFT_CELL:
        where = "below the floor" if value < 0 else "above the top row"
        msg = (
            f"disk {index} left the cell {where} (y = {value / d:.3g} d) {at}: disks passed "
            f"through each other, {_dt_hint(config)}"
        )
    elif code == codes.FAIL_FLEW_OFF:
        msg = (
            f"top block flew off: y_top = {value / d:.3g} d above the ceiling "
            f"{config.ceiling_d:g} d {at}; the "
            f"overburden {config.drive.overburden:g} Pa cannot hold the flow at "
            f"{config.shear_speed:g} m/s (raise numerics.max_flow_depth if this is intended)"
        )
        if hard_disks:
            msg += (
                f"; with hard disks a rigid pile bounces the block up where soft disks take "
                f"its landing over many contacts (load number {config.load_number:.3g}): "
                "numerics.method = 'soft' models this scene"
            )
    elif code == codes.FAIL_JUMP_OVERLAP:
        msg = (
            f"free-flight jump landed in overlap {value / d:.3g} d, deeper than one step's "
            f"approach, {at}"
        )
    elif code in codes.COLLAPSE:
        msg = _collapse_message(code, value, at, config)
    elif code == codes.FAIL_LIST_OVERFLOW:
        msg = f"neighbour list overflow: capacity {int(value)} pairs {at}"
    else:
        msg = f"solver status {code} {at}"
    return SolverFailure(codes.CAUSES.get(code, "unknown"), msg, t, value)
