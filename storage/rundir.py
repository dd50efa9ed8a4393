"""Layout of a run directory: config.json, results.h5 (and checkpoints)."""

from __future__ import annotations

import functools
import json
from importlib import metadata
from pathlib import Path

from snoflo.solver.config import RunConfig

from .atomic import atomic_path

CONFIG_NAME = "config.json"


@functools.cache
def package_version() -> str:
    """Installed version of the snoflo distribution (read once a process: parsing the
    installed metadata takes about 2 ms, and a run records it seven times)."""
    try:
        return metadata.version("snoflo")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def write_json_atomic(path: Path, data: dict) -> None:
    """Write JSON via a temporary file, fsync and rename."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2, sort_keys=True))


def write_config(run_dir: Path, config: RunConfig) -> None:
    """Store the validated config with its content hash and the package version."""
    write_json_atomic(
        Path(run_dir) / CONFIG_NAME,
        {
            "config": config.model_dump(mode="json"),
            "config_hash": config.content_hash(),
            "version": package_version(),
            "derived": config.derived(),
        },
    )


def read_config(run_dir: Path) -> RunConfig:
    """The config a run directory was made for."""
    path = Path(run_dir) / CONFIG_NAME
    if not path.exists():
        raise FileNotFoundError(f"{run_dir} is not a run directory: no {CONFIG_NAME}")
    return RunConfig.model_validate(json.loads(path.read_text())["config"])
