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

The run's step is found so (`auto_ratio`), by the worker that runs it: it simulates the
collision with the compiled step. Validating a config needs only an estimate, for its cost
and its limits, and runs nothing compiled: `estimated_ratio` climbs the same grid over the
worst-phase errors of a table computed once (`write_table`, which writes
solver/data/auto_step_errors.npz) on a grid of restitutions, taking at each step the larger
error of the two tabulated restitutions about the config's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from .codes import CONTACT_LAWS

#: touch phases at which each step is tried: the first touch k/PHASES of a step in
PHASES = 8
#: grid density of the scan [steps per decade of dt/t_c]
GRID_PER_DECADE = 40
#: where the climb starts, and the smallest dt/t_c it goes down to when that fails [-]
START_RATIO, SMALLEST_RATIO = 1e-3, 1e-5
#: of the stability limit, the largest dt/t_c tried [-]
STABILITY_MARGIN = 0.9
#: the table: worst-phase errors on these grid steps, on these restitutions. Every step from
#: dt/t_c = 1e-3 (where the climb starts) to 1, and below it the decades the climb goes down
#: to, between which the error falls as a power of dt (its logarithm is interpolated)
TABLE = Path(__file__).resolve().parent / "data" / "auto_step_errors.npz"
TABLE_STEPS = np.array([0, GRID_PER_DECADE, *range(2 * GRID_PER_DECADE, 5 * GRID_PER_DECADE + 1)])
#: of a law whose force jumps at touch and release, every step from 1e-4 too: its error is
#: set by where in a step those fall, no power of dt between decades
DENSE_TABLE_STEPS = np.array([0, *range(GRID_PER_DECADE, 5 * GRID_PER_DECADE + 1)])

TABLE_RESTITUTIONS = np.round(np.arange(0.02, 1.0 + 1e-9, 0.01), 2)
#: the collision the table simulates: K1 [N/m] (the errors depend only on K1/K2)
TABLE_K1 = 45000.0


def table_steps(law: str) -> np.ndarray:
    """The grid steps tabulated for contact law `law`."""
    return DENSE_TABLE_STEPS if CONTACT_LAWS[law].forms.force_jumps else TABLE_STEPS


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
    t_c = CONTACT_LAWS[law].forms.contact_time(0.5 * mass, k1, k2)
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
    return _climb(lambda k: max(phase_errors(k1, k2, _grid(k), integrator, law)), integrator,
                  tolerance, top)  # fmt: skip


@lru_cache(maxsize=1)
def _table() -> dict[str, np.ndarray]:
    with np.load(TABLE) as data:
        return {name: data[name] for name in data.files}


def estimated_ratio(k1: float, k2: float, integrator: str, law: str, tolerance: float,
                    top: float) -> AutoStep:  # fmt: skip
    """What `auto_ratio` would choose, from the table (no compiled code): at each grid step
    the larger error of the tabulated restitutions next to sqrt(K1/K2)."""
    errors = _table()[f"{integrator}/{law}"]  # (restitutions, table_steps(law))
    steps = table_steps(law)
    e = math.sqrt(k1 / k2)
    hi = int(np.clip(np.searchsorted(TABLE_RESTITUTIONS, e), 0, len(TABLE_RESTITUTIONS) - 1))
    lo = max(hi - 1, 0) if TABLE_RESTITUTIONS[hi] != e else hi
    tabulated = np.maximum(errors[lo], errors[hi])
    logs = np.log10(np.maximum(tabulated, 1e-300))  # an exact collision errs by 0
    bound = 10.0 ** np.interp(np.arange(steps[-1] + 1), steps, logs)
    bound[steps] = tabulated  # exact where tabulated (inf stays inf)
    return _climb(lambda k: float(bound[k]), integrator, tolerance, min(top, 1.0))


def _climb(error: Callable[[int], float], integrator: str, tolerance: float,
           top: float) -> AutoStep:  # fmt: skip
    """The climb of `auto_ratio` over the grid errors `error(k)`."""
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


def table_errors(pair: str) -> np.ndarray:
    """The worst-phase errors of integrator/law `pair` at every tabulated restitution and
    grid step, (restitutions, steps), simulated (inf where the collision never ends)."""
    integrator, law = pair.split("/")
    return np.array([[max(phase_errors(TABLE_K1, TABLE_K1 / (e * e), _grid(k), integrator, law))
                      for k in table_steps(law)] for e in TABLE_RESTITUTIONS])  # fmt: skip


def write_table(path: Path = TABLE) -> None:
    """Simulate every integrator and law (one process per core) and store the table."""
    import os
    from concurrent.futures import ProcessPoolExecutor

    from .codes import INTEGRATORS

    pairs = [f"{i}/{law}" for i in INTEGRATORS for law in CONTACT_LAWS]
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        out = dict(zip(pairs, pool.map(table_errors, pairs), strict=True))
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **out)  # type: ignore[arg-type]
