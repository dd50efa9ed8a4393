"""The results file of a run (HDF5, readable with plain h5py; layout in docs/storage.md).

/ attrs: config (JSON), config_hash, version, status, wall_time [s], error
/intervals/<measurement>  (n,) one value per completed interval, plus t_start and t_end
/profiles/y_d             (bins,) bin centres [d]
/profiles/<profile>       (n, bins) one profile per completed interval

The file is rewritten whole and replaced atomically after every interval, so a reader
never sees a half-written file and a crash leaves the last complete version.
"""
from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from solver.measure import MEASUREMENTS, PROFILES
from .atomic import atomic_path

RESULTS_NAME = "results.h5"
INTERVAL_COLUMNS = ("t_start", "t_end", *MEASUREMENTS)


def write_results(run_dir: Path, meta: dict, intervals: list[dict], profiles: list[dict]) -> Path:
    """Write results.h5 atomically: temporary file, fsync, rename, fsync of the directory."""
    final = Path(run_dir) / RESULTS_NAME
    with atomic_path(final) as tmp:
        with h5py.File(tmp, "w") as f:
            for key, value in meta.items():
                f.attrs[key] = value if not isinstance(value, (dict, list)) else json.dumps(value)
            g = f.create_group("intervals")
            for col in INTERVAL_COLUMNS:
                dtype = np.int64 if col in ("steps", "jumps") else np.float64
                g.create_dataset(col, data=np.array([row[col] for row in intervals], dtype=dtype))
            p = f.create_group("profiles")
            if profiles:
                p.create_dataset("y_d", data=profiles[0]["y_d"])
                for name in PROFILES:
                    p.create_dataset(name, data=np.array([pr[name] for pr in profiles]))
    return final


def read_results(run_dir: Path) -> dict:
    """{'meta': {...}, 'intervals': [row, ...], 'profiles': {name: array}} of a run directory."""
    path = Path(run_dir) / RESULTS_NAME
    if not path.exists():
        raise FileNotFoundError(f"{run_dir}: no {RESULTS_NAME} (has the run started?)")
    with h5py.File(path, "r") as f:
        meta = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        if "config" in meta:
            meta["config"] = json.loads(meta["config"])
        cols = {c: f["intervals"][c][()] for c in INTERVAL_COLUMNS}
        n = len(cols["t_start"])
        intervals = [{c: (int(cols[c][k]) if c in ("steps", "jumps") else float(cols[c][k]))
                      for c in INTERVAL_COLUMNS} for k in range(n)]
        profiles = {name: f["profiles"][name][()] for name in f["profiles"]}
    return {"meta": meta, "intervals": intervals, "profiles": profiles}
