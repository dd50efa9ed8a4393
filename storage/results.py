"""The results file of a run (HDF5, readable with plain h5py; layout in docs/storage.md).

/ attrs: config (JSON), config_hash, version, time_step (JSON: dt [s], dt_over_tc, auto,
         and with auto the tolerance and the restitution error at that step), handover
         (JSON, where numerics.method = 'auto' handed over: time [s], cause, reason), status,
         wall_time [s], error, intervals_capacity, committed_intervals
/intervals/<measurement>  (capacity,) one value per interval, plus t_start and t_end
/profiles/y_d             (bins,) bin centres [d]
/profiles/<profile>       (capacity, bins) one profile per interval

Rows 0 .. committed_intervals - 1 are the completed intervals; the rest of a running run's
file is NaN (-1 in the integer columns). A finished (completed or failed) file holds exactly
its committed rows.

Appending is O(1) per interval and crash-safe without rewriting the file: every dataset is
allocated whole (contiguous, early) when the file is created, so an append writes only raw
rows in place and then, after an fsync, the committed-row counter (a fixed-size attribute
written in place), and fsyncs again. No HDF5 structure changes after creation; a process
killed (or a machine stopped) at any moment leaves a file that opens with every committed
row, and no counted row that was not written. Creating the file, and ending a
sitting (status, error, trimmed to its rows), replace it atomically.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from snoflo.solver.config import RunConfig
from snoflo.solver.outputs import (
    MEASUREMENTS,
    UNRECORDED_KERNEL_VERSION,
    measurement_names,
    profile_names,
)

from .atomic import atomic_path, fsync_path

RESULTS_NAME = "results.h5"
INTERVAL_COLUMNS = ("t_start", "t_end", *MEASUREMENTS)
INTEGER_COLUMNS = ("steps", "jumps", "kernel_version")
LAYOUT = "preallocated-1"


def _early(shape: tuple, dtype, fill) -> dict:
    """create_dataset arguments for a contiguous dataset allocated (and filled) at once."""
    dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
    return {"shape": shape, "dtype": dtype, "fillvalue": fill, "dcpl": dcpl}


def _set_meta(f: h5py.File, meta: dict) -> None:
    for key, value in meta.items():
        f.attrs[key] = value if not isinstance(value, (dict, list)) else json.dumps(value)


def _columns(meta: dict) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(interval columns, profiles) of the run whose meta this is."""
    config = meta["config"]
    parse = RunConfig.model_validate if isinstance(config, dict) else RunConfig.model_validate_json
    rheology = parse(config).rheology
    return ("t_start", "t_end", *measurement_names(rheology)), profile_names(rheology)


def _write_rows(f: h5py.File, start: int, rows: list[dict], profiles: list[dict]) -> None:
    stop = start + len(rows)
    if not rows:
        return
    # each dataset looked up once: an h5py lookup costs about as much as the write
    for col, dataset in f["intervals"].items():
        integer = col in INTEGER_COLUMNS
        # rows of an older version lack the measurements added since: undefined there
        missing = -1 if integer else np.nan
        values = [row.get(col, missing) for row in rows]
        dataset[start:stop] = np.array(values, dtype=np.int64 if integer else np.float64)
    for name, dataset in f["profiles"].items():
        if name != "y_d":
            dataset[start:stop] = np.array([pr[name] for pr in profiles])


def _create(
    path: Path, meta: dict, capacity: int, y_d: np.ndarray, rows: list[dict], profiles: list[dict]
) -> None:
    """A results file of `meta`'s run holding `rows`."""
    columns, profile_list = _columns(meta)
    with h5py.File(path, "w") as f:
        _set_meta(f, meta)
        f.attrs["layout"] = LAYOUT
        f.attrs["intervals_capacity"] = np.int64(capacity)
        f.attrs["committed_intervals"] = np.int64(0)
        g = f.create_group("intervals")
        for col in columns:
            if col in INTEGER_COLUMNS:
                g.create_dataset(col, **_early((capacity,), np.int64, -1))
            else:
                g.create_dataset(col, **_early((capacity,), np.float64, np.nan))
        p = f.create_group("profiles")
        p.create_dataset("y_d", data=np.asarray(y_d, dtype=np.float64))
        for name in profile_list:
            p.create_dataset(name, **_early((capacity, len(y_d)), np.float64, np.nan))
        _write_rows(f, 0, rows, profiles)
        f.attrs.modify("committed_intervals", np.int64(len(rows)))


class ResultsFile:
    """results.h5 of one sitting of a run: opened (or made) at its start, appended to at
    each interval end, finished at its end. Every method writes durably before returning."""

    def __init__(
        self,
        run_dir: Path,
        meta: dict,
        capacity: int,
        y_d: np.ndarray,
        rows: list[dict],
        profiles: list[dict],
    ):
        """Hold exactly `rows` (the checkpoint's completed intervals) with status `meta['status']`.

        The existing file is reused when it is a running, appendable file of this config and
        capacity: rows it lacks are written, rows beyond the checkpoint's are uncounted (the
        run computes them again, bit for bit). Otherwise it is made anew."""
        self.path = Path(run_dir) / RESULTS_NAME
        self.capacity = capacity
        self.committed = len(rows)
        datasets = _columns(meta)
        if not self._reusable(meta, datasets[0]):
            with atomic_path(self.path) as tmp:
                _create(tmp, meta, capacity, y_d, rows, profiles)
            return
        with h5py.File(self.path, "r+", locking=False) as f:
            held = int(f.attrs["committed_intervals"])
            if held < self.committed:
                _write_rows(f, held, rows[held:], profiles[held:])
                f.flush()
            f.attrs.modify("committed_intervals", np.int64(self.committed))
            f.attrs.modify("wall_time", float(meta["wall_time"]))
            f.flush()
        fsync_path(self.path)

    def _reusable(self, meta: dict, columns: tuple[str, ...]) -> bool:
        if not self.path.exists() or meta["status"] != "running":
            return False
        try:
            with h5py.File(self.path, "r", locking=False) as f:
                a = f.attrs
                return (
                    a.get("layout") == LAYOUT
                    and a.get("status") == "running"
                    and a.get("config_hash") == meta["config_hash"]
                    and int(a["intervals_capacity"]) == self.capacity
                    # a file of an older version lacks the columns added since
                    and set(f["intervals"]) == set(columns)
                )
        except (OSError, KeyError):  # damaged or foreign: made anew from the checkpoint
            return False

    def append(self, row: dict, profile: dict, wall_time: float) -> None:
        """Write one completed interval, then count it."""
        k = self.committed
        if k >= self.capacity:
            raise ValueError(f"{self.path}: all {self.capacity} interval rows are written")
        with h5py.File(self.path, "r+", locking=False) as f:
            _write_rows(f, k, [row], [profile])
            f.flush()
            fsync_path(self.path)  # the row on the disk before the counter that counts it
            f.attrs.modify("committed_intervals", np.int64(k + 1))
            f.attrs.modify("wall_time", float(wall_time))
            f.flush()
        fsync_path(self.path)
        self.committed = k + 1

    def finish(
        self, status: str, error: str, wall_time: float, handover: dict | None = None
    ) -> None:
        """Set the final status and error (and a hand-over of the method) and trim the
        datasets to the committed rows."""
        with atomic_path(self.path) as tmp:
            with h5py.File(self.path, "r", locking=False) as src, h5py.File(tmp, "w") as dst:
                for key, value in src.attrs.items():
                    dst.attrs[key] = value
                n = self.committed
                for group in ("intervals", "profiles"):
                    g = dst.create_group(group)
                    for name, ds in src[group].items():
                        g.create_dataset(name, data=ds[()] if name == "y_d" else ds[:n])
                if handover:
                    dst.attrs["handover"] = json.dumps(handover)
                dst.attrs["status"] = status
                dst.attrs["error"] = error
                dst.attrs["wall_time"] = float(wall_time)
                dst.attrs["intervals_capacity"] = np.int64(n)
                dst.attrs["committed_intervals"] = np.int64(n)


def read_results(run_dir: Path) -> dict:
    """{'meta': {...}, 'intervals': [row, ...], 'profiles': {name: array}} of a run directory
    (committed rows only; files written before the counter hold only committed rows)."""
    path = Path(run_dir) / RESULTS_NAME
    if not path.exists():
        raise FileNotFoundError(f"{run_dir}: no {RESULTS_NAME} (has the run started?)")
    with h5py.File(path, "r", locking=False) as f:
        meta = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        n = int(meta.get("committed_intervals", len(f["intervals"]["t_start"])))
        for key in ("config", "time_step", "handover", "origin"):
            if key in meta:
                meta[key] = json.loads(meta[key])
        held = set(f["intervals"])
        order = ("t_start", "t_end", *measurement_names("inertial_number" in held))
        cols = {}
        for c in order:
            if c in held:
                cols[c] = f["intervals"][c][:n]
            elif c == "kernel_version":  # a file of the kernels before the version was kept
                cols[c] = np.full(n, UNRECORDED_KERNEL_VERSION, dtype=np.int64)
        intervals = [
            {c: (int(v[k]) if c in INTEGER_COLUMNS else float(v[k])) for c, v in cols.items()}
            for k in range(n)
        ]
        profiles = {
            name: (f["profiles"][name][()] if name == "y_d" else f["profiles"][name][:n])
            for name in f["profiles"]
        }
    return {"meta": meta, "intervals": intervals, "profiles": profiles}
