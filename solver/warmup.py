"""Compile (or load from Numba's cache) every kernel a run can need, before the first run."""

from __future__ import annotations

import time

from .collision import collide
from .config import RunConfig
from .run import run_config


def kernels_cached(integrator: str | None = None) -> bool:
    """Whether Numba's cache holds the compiled time loop of `integrator` ("verlet",
    "snoflo1988"; None: of either) for this machine and source (a run then starts at once;
    otherwise its first call compiles for about a minute)."""
    from .codes import INTEGRATORS
    from .kernel import LOOPS

    try:
        # the index lists the overloads cached for the current source file's stamp
        return any(
            bool(LOOPS[code]._cache._cache_file._load_index())
            for name, code in INTEGRATORS.items()
            if integrator in (None, name)
        )
    except Exception:  # a Numba without this layout: say nothing rather than guess
        return True


#: neighbour searches and partitions, each a kernel of its own
SEARCHES = (("all_pairs", 1), ("cell_list", 1), ("cell_list", 2))
#: the extras' kernels (each a specialisation of its own), in the default integrator and law
EXTRAS = (
    {"particles": {"friction": 0.4}},
    {"scene": {"polydispersity": 0.2}},
    {"particles": {"friction": 0.4}, "scene": {"polydispersity": 0.2}},
)


def warm_up() -> float:
    """Run a few steps in every integrator x law x search, in one part and in two (the
    threaded kernels), of each extra (friction, dispersity, both: with the rheology they
    switch on) and of the event-driven method; returns the wall time [s]."""
    started = time.perf_counter()
    for extra in EXTRAS:
        for search, parts in SEARCHES:
            numerics = {"neighbour_search": search, "partitions": parts}
            run = {"duration": 2e-5, "interval": 1e-5}
            run_config(RunConfig.model_validate({**extra, "numerics": numerics, "run": run}))
    for integrator in ("verlet", "snoflo1988"):
        for law in ("walton_braun", "snoflo1988"):
            for search, parts in SEARCHES:
                run_config(
                    RunConfig.model_validate(
                        {
                            "numerics": {
                                "integrator": integrator,
                                "contact_law": law,
                                "neighbour_search": search,
                                "partitions": parts,
                            },
                            "run": {"duration": 2e-5, "interval": 1e-5},
                        }
                    )
                )
            collide(45000.0, 45000.0 / 0.49, 5e-7, 1e-7, 1.0, integrator, law)
    # the event-driven loops: over all pairs with a scanned calendar and with a heap (more
    # than 256 pairs), and in cells (five diameters wide and more)
    for scene in ({}, {"rows": 8, "cols": 3, "width": 4}, {"rows": 4, "cols": 8, "width": 8}):
        numerics = {"method": "event_driven"}
        run = {"duration": 2e-4, "interval": 1e-4}
        run_config(RunConfig.model_validate({"scene": scene, "numerics": numerics, "run": run}))
    return time.perf_counter() - started
