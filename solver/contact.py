"""Normal contact laws of the soft disks (docs/model.md, "Contact laws").

A law is its code and description in solver.codes (CONTACT_LAWS, from which the config's
choices are derived) and three functions here, side by side: its force on a pair's history
(`pair_force`), the energy its contacts store (`stored_energy`) and its unloading line
(`unloading_force`, whose zero crossing ends a contact). Each dispatches on the law's code.

Walton, O. R. & Braun, R. L. (1986), "Viscosity, granular-temperature, and stress calculations
for shearing assemblies of inelastic, frictionless disks", J. Rheol. 30, 949: a hysteretic
spring, stiffness K1 while loading past the largest overlap of the contact and K2 on the
unloading/re-loading line through the plastic offset delta_0 = delta_max (1 - K1/K2).

`snoflo1988` is the rule the thesis's program ran: the plastic offset is dropped whenever the
pair approaches, and re-loading below the old maximum follows K2 * delta.

The laws are scalar functions of one pair's history (dmax, d0, s1, s2, f): they take it and
return its next value, so the per-pair loop passes no arrays (see jit.py).
"""

import math

from .codes import LAW_WALTON_BRAUN
from .jit import inlined


@inlined
def reset_history(h):
    """Mark the history record `h` apart: no overlap remembered, previous separations
    unknown (> d)."""
    h.dmax = 0.0
    h.d0 = 0.0
    h.s1 = math.inf
    h.s2 = math.inf
    h.f = 0.0


@inlined
def walton_braun(s, dmax, d0, d, k1, k2, plastic):
    """Walton-Braun force at separation s < d [m] with history (dmax, d0) [m].

    Returns (force [N], new dmax, new d0, energy dissipated [J]); the dissipation is the
    law's own: loading past dmax on K1 loses K1 (1 - K1/K2) (delta^2 - dmax^2) / 2.
    `plastic` is 1 - K1/K2.
    """
    delta = d - s
    if delta >= dmax:
        lost = 0.5 * k1 * plastic * (delta * delta - dmax * dmax)
        return k1 * delta, delta, delta * plastic, lost
    return k2 * (delta - d0), dmax, d0, 0.0


@inlined
def snoflo1988(s, dmax, d0, s1, s2, f_prev, d, k1, k2, plastic):
    """The thesis program's rule at separation s < d [m].

    Returns (raw force K (delta - d0) [N], may be negative; new dmax; new d0; energy
    dissipated [J]), the dissipation being the trapezoidal pair work minus the change of
    the stored energy F^2 / (2 K2).
    """
    delta = d - s
    if s1 >= d:  # apart at the previous evaluation: a new contact
        dmax = 0.0
        d0 = 0.0
    if s < s1:  # approaching: no plastic offset
        d0 = 0.0
        if delta > dmax:
            raw = k1 * delta
            dmax = delta
        else:
            raw = k2 * delta
    else:  # separating; the offset is set at the step after the closest approach
        if s1 < s2:
            d0 = plastic * (d - s1)
        raw = k2 * (delta - d0)
    force = raw if raw > 0.0 else 0.0
    delta_prev = d - s1 if s1 < d else 0.0
    work = 0.5 * (f_prev + force) * (delta - delta_prev)
    lost = work - (force * force - f_prev * f_prev) / (2.0 * k2)
    return raw, dmax, d0, lost


@inlined
def pair_force(s, dmax, d0, s1, s2, f_prev, law, d, k1, k2, plastic):
    """Force of a pair at centre distance s [m], given its history; advances the history.

    `plastic` = 1 - K1/K2. Returns (force [N] >= 0, counted as an active contact,
    dissipated [J], new dmax, new d0, new s1, new s2, new f). Called once per force evaluation
    for every pair within d or within d at the previous evaluation, and only then.
    """
    if s >= d:
        lost = 0.0
        if law != LAW_WALTON_BRAUN and f_prev > 0.0:
            # the 1988 bookkeeping closes the contact: work down to delta = 0
            lost = stored_energy(f_prev, law, k2) - 0.5 * f_prev * (d - s1)
        return 0.0, False, lost, 0.0, 0.0, s, s1, 0.0
    if law == LAW_WALTON_BRAUN:
        raw, dmax, d0, lost = walton_braun(s, dmax, d0, d, k1, k2, plastic)
        active = raw > 0.0
    else:
        raw, dmax, d0, lost = snoflo1988(s, dmax, d0, s1, s2, f_prev, d, k1, k2, plastic)
        active = raw >= 0.0
    force = raw if raw > 0.0 else 0.0
    return force, active, lost, dmax, d0, s, s1, force


@inlined
def stored_energy(f, law, k2):
    """Energy a contact of force f >= 0 [N] returns if unloaded now [J]: both laws unload on
    the K2 line, so F^2 / (2 K2)."""
    return f * f / (2.0 * k2)


@inlined
def unloading_force(s, d0, law, d, k2):
    """The force on the unloading line at separation s [m] with plastic offset d0 [m], negative
    once the disks have separated past it [N] (its zero crossing ends the contact)."""
    return k2 * (d - s - d0)
