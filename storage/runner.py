"""Running a config into a run directory: interval by interval, results kept on disk."""
from __future__ import annotations

import time
from pathlib import Path

from solver.config import RunConfig
from solver.failures import SolverFailure
from solver.run import ProgressFn, Simulation
from .results import write_results
from .rundir import package_version, write_config


def run_to_directory(config: RunConfig, run_dir: Path, progress: ProgressFn | None = None) -> dict:
    """Run `config`, writing config.json and results.h5 into `run_dir` after every interval.

    Returns the results' metadata. A failed run keeps its completed intervals with status
    'failed' and the error, then re-raises the SolverFailure.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    write_config(run_dir, config)
    started = time.perf_counter()
    meta = {"config": config.model_dump(mode="json"), "config_hash": config.content_hash(),
            "version": package_version(), "status": "running", "error": "", "wall_time": 0.0}
    intervals, profiles = [], []
    sim = Simulation(config)
    try:
        for t_end in sim.boundaries():
            out = sim.run_interval(float(t_end), progress)
            intervals.append(out["measurements"])
            profiles.append(out["profiles"])
            meta["wall_time"] = time.perf_counter() - started
            write_results(run_dir, meta, intervals, profiles)
    except SolverFailure as failure:
        meta.update(status="failed", error=str(failure), wall_time=time.perf_counter() - started)
        write_results(run_dir, meta, intervals, profiles)
        raise
    meta.update(status="completed", wall_time=time.perf_counter() - started)
    write_results(run_dir, meta, intervals, profiles)
    return meta
