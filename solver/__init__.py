"""SNOFLO solver: 2-D soft-disk shear flow between a bumpy floor and a weighted top block.

The config names import without the compiled kernels; `Simulation`, `run_config` and
`SolverFailure` load them (and Numba) on first use.
"""

from importlib import import_module

from .config import RunConfig, load_config

__all__ = ["RunConfig", "load_config", "Simulation", "SolverFailure", "run_config"]

_LAZY = {"Simulation": "run", "run_config": "run", "SolverFailure": "failures"}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
