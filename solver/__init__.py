"""SNOFLO solver: 2-D soft-disk shear flow between a bumpy floor and a weighted top block."""
from .config import RunConfig, load_config
from .failures import SolverFailure
from .run import Simulation, run_config

__all__ = ["RunConfig", "load_config", "Simulation", "SolverFailure", "run_config"]
