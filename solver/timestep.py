"""The automatic time step (`numerics.dt = "auto"`): the largest step at which the isolated
head-on collision (solver.collision) keeps its restitution within `numerics.tolerance`.

The error |e - sqrt(K1/K2)| of the simulated collision depends on dt/t_c, on K1/K2, on the
law and the integrator, and on where in a step the first touch falls (its phase): the speed
and the mass scale out. It is not monotonic in dt (the touch, the turn at the deepest overlap
and the release each fall somewhere within a step), so no bisection finds it. Instead the
error is taken as the worst over PHASES touch phases, on a grid of GRID_PER_DECADE steps a
decade, climbing from a step small enough to pass: the step chosen is the last grid step
before the first that fails, so every grid step below it passes too. In dimensionless form
a contact with a longer contact time (a disk on a wall disk, a heavier pair) runs at a
smaller dt/t_c, inside the range that passed; the step is set on the scene's shortest one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

#: touch phases at which each step is tried: the first touch k/PHASES of a step in
PHASES = 8
#: grid density of the scan [steps per decade of dt/t_c]
GRID_PER_DECADE = 40
#: where the climb starts, and the smallest dt/t_c it goes down to when that fails [-]
START_RATIO, SMALLEST_RATIO = 1e-3, 1e-5
#: of the stability limit, the largest dt/t_c tried [-]
STABILITY_MARGIN = 0.9


@dataclass(frozen=True)
class AutoStep:
    """The step `numerics.dt = "auto"` chose, in units of the scene's shortest contact time."""

    ratio: float  #: dt / t_c of the shortest contact [-]
    error: float  #: worst restitution error over the touch phases at that step [-]
    tolerance: float  #: the bound it was chosen for [-]
    limit_reached: bool  #: True when the scan stopped at the stability margin, not the error


def phase_errors(k1, k2, ratio, integrator, law="walton_braun") -> list[float]:
    """|e - sqrt(K1/K2)| of the head-on collision of two free disks at each of the PHASES
    touch phases k / PHASES, at dt = ratio t_c (inf where the collision never ends) [-]."""
    from .collision import collide

    mass, d = 1e-6, 1e-3
    t_c = 0.5 * math.pi * (math.sqrt(0.5 * mass / k1) + math.sqrt(0.5 * mass / k2))
    out = []
    for k in range(PHASES):
        r = collide(k1, k2, mass, ratio * t_c, 1.0, integrator, law, diameter=d, phase=k / PHASES)
        e = r["restitution"]
        out.append(abs(e - r["analytic_restitution"]) if math.isfinite(e) else math.inf)
    return out


def _grid(k: int) -> float:
    return SMALLEST_RATIO * 10.0 ** (k / GRID_PER_DECADE)


@lru_cache(maxsize=256)
def auto_ratio(k1: float, k2: float, integrator: str, law: str, tolerance: float,
               top: float) -> AutoStep:  # fmt: skip
    """The largest grid dt/t_c up to `top` below which every grid step keeps the collision's
    restitution error within `tolerance`; ValueError if even the smallest step does not."""

    def error(k: int) -> float:
        return max(phase_errors(k1, k2, _grid(k), integrator, law))

    k_start = round(math.log10(START_RATIO / SMALLEST_RATIO) * GRID_PER_DECADE)
    k_top = math.floor(math.log10(top / SMALLEST_RATIO) * GRID_PER_DECADE)
    k = min(k_start, k_top)
    err = error(k)
    while err > tolerance:
        if k == 0:
            raise ValueError(
                f"numerics.dt = 'auto': the {integrator} integrator keeps the restitution error "
                f"within numerics.tolerance = {tolerance:g} at no step down to dt/t_c = "
                f"{SMALLEST_RATIO:g} ({err:.3g} there): raise the tolerance or give dt"
            )
        k = max(k - GRID_PER_DECADE, 0)
        err = error(k)
    while k < k_top:
        nxt = error(k + 1)
        if nxt > tolerance:
            return AutoStep(_grid(k), err, tolerance, False)
        k, err = k + 1, nxt
    return AutoStep(_grid(k), err, tolerance, True)
