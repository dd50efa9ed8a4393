"""Checkpoints: the complete solver state and run record, written atomically, kept in pairs.

ckpt-<seq>.h5  attrs: meta (JSON: format, seq, time [s], record, config_hash, trajectory_hash,
               version, wall_time [s], snapshot_frames), checksum (SHA-256 over every array
               and the meta text)
  state/<field>             every array of solver.state.SolverState (records as compound types)
  profiles/<name>           (intervals, bins) profiles of the completed intervals

Format 1 (SNOFLO 0.1.x) stored the records as plain vectors; it is read and converted
(solver.state.state_from_arrays), so its runs resume bit for bit.

A checkpoint is written to a temporary file in the run directory, fsynced, renamed onto its
final name and the directory fsynced; the newest two are kept. Loading takes the newest one
whose checksum holds and warns about each newer one it had to pass over.
"""

from __future__ import annotations

import hashlib
import json
import re
import warnings
from pathlib import Path
from typing import NamedTuple

import h5py
import numpy as np

from snoflo.solver.outputs import UNRECORDED_KERNEL_VERSION
from snoflo.solver.run import RunRecord
from snoflo.solver.state import SolverState, state_from_arrays

from .atomic import atomic_path

FORMAT = "snoflo-checkpoint-2"
#: formats this version reads: its own and 0.1.x's
READABLE = (FORMAT, "snoflo-checkpoint-1")
KEEP = 2
_NAME = re.compile(r"^ckpt-(\d{8})\.h5$")


class CheckpointWarning(UserWarning):
    """A checkpoint was unreadable or corrupt and an older one is used instead."""


class Checkpoint(NamedTuple):
    """A loaded checkpoint."""

    path: Path
    seq: int
    state: SolverState
    record: RunRecord
    meta: dict  #: config_hash, version, wall_time [s], snapshot_frames, time [s]


def _record_json(record: RunRecord) -> str:
    rows = [iv["measurements"] for iv in record.intervals]
    return json.dumps(
        {
            "rows": rows,
            "interval_start": record.interval_start,
            "start_energy": list(record.start_energy),
            "handover": record.handover,
        },
        sort_keys=True,
    )


def _profile_arrays(record: RunRecord) -> dict[str, np.ndarray]:
    if not record.intervals:
        return {}
    out = {"y_d": np.asarray(record.intervals[0]["profiles"]["y_d"])}
    for name in record.intervals[0]["profiles"]:
        if name != "y_d":
            out[name] = np.array([iv["profiles"][name] for iv in record.intervals])
    return out


def _checksum(state_arrays: dict, profiles: dict, attrs: dict) -> str:
    h = hashlib.sha256()
    for group in (state_arrays, profiles):
        for name in sorted(group):
            a = np.ascontiguousarray(group[name])
            h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
            h.update(a.tobytes())
    h.update(json.dumps(attrs, sort_keys=True).encode())
    return h.hexdigest()


def checkpoint_paths(run_dir: Path) -> list[tuple[int, Path]]:
    """(seq, path) of the checkpoints in a run directory, newest first."""
    found: list[tuple[int, Path]] = []
    if not Path(run_dir).is_dir():
        return found
    for p in Path(run_dir).iterdir():
        m = _NAME.match(p.name)
        if m:
            found.append((int(m.group(1)), p))
    return sorted(found, reverse=True)


class CheckpointWriter:
    """Writes a run directory's checkpoints in sequence, keeping the newest KEEP."""

    def __init__(self, run_dir: Path):
        self.dir = Path(run_dir)
        self.kept = [p for _, p in sorted(checkpoint_paths(self.dir))]  # oldest first
        self.seq = checkpoint_paths(self.dir)[0][0] if self.kept else 0

    def write(self, state: SolverState, record: RunRecord, meta: dict) -> Path:
        """Write the next checkpoint atomically; returns its path."""
        self.seq += 1
        arrays = state.arrays()
        profiles = _profile_arrays(record)
        attrs = {
            "format": FORMAT,
            "seq": self.seq,
            "time": state.time,
            "record": _record_json(record),
            **meta,
        }
        final = self.dir / f"ckpt-{self.seq:08d}.h5"
        with atomic_path(final) as tmp, h5py.File(tmp, "w", libver="latest") as f:
            for group, data in (("state", arrays), ("profiles", profiles)):
                g = f.create_group(group)
                for name, a in data.items():
                    g.create_dataset(name, data=a)
            f.attrs["meta"] = json.dumps(attrs, sort_keys=True)
            f.attrs["checksum"] = _checksum(arrays, profiles, attrs)
        self.kept.append(final)
        while len(self.kept) > KEEP:
            self.kept.pop(0).unlink(missing_ok=True)
        return final


def write_checkpoint(run_dir: Path, state: SolverState, record: RunRecord, meta: dict) -> Path:
    """Write one checkpoint into `run_dir` (next in sequence) and keep the newest KEEP."""
    return CheckpointWriter(run_dir).write(state, record, meta)


def _read(path: Path) -> Checkpoint:
    with h5py.File(path, "r") as f:
        attrs = json.loads(f.attrs["meta"])
        stored = f.attrs["checksum"]
        arrays = {name: f[f"state/{name}"][()] for name in f["state"]}
        profiles = {name: f[f"profiles/{name}"][()] for name in f.get("profiles", {})}
    if attrs.get("format") not in READABLE:
        raise ValueError(f"not a checkpoint of the formats {', '.join(READABLE)}")
    if _checksum(arrays, profiles, attrs) != stored:
        raise ValueError("checksum mismatch")
    rec = json.loads(attrs.pop("record"))
    intervals = []
    for k, row in enumerate(rec["rows"]):
        row.setdefault("kernel_version", UNRECORDED_KERNEL_VERSION)
        prof = {"y_d": profiles["y_d"], **{n: profiles[n][k] for n in profiles if n != "y_d"}}
        intervals.append({"measurements": row, "profiles": prof})
    record = RunRecord(
        intervals=intervals,
        interval_start=rec["interval_start"],
        start_energy=tuple(rec["start_energy"]),
        handover=rec.get("handover"),
    )
    return Checkpoint(path, int(attrs["seq"]), state_from_arrays(arrays), record, attrs)


def load_latest(run_dir: Path) -> Checkpoint | None:
    """The newest valid checkpoint, or None if the directory has none."""
    failures = []
    for _, path in checkpoint_paths(run_dir):
        try:
            ckpt = _read(path)
        except Exception as err:  # a truncated file fails in h5py, a flipped byte in the checksum
            failures.append(f"{path.name} ({err})")
            continue
        for bad in failures:
            warnings.warn(
                f"checkpoint {bad} is unusable; resuming from {path.name} "
                f"(t = {ckpt.meta['time']:.6g} s)",
                CheckpointWarning,
                stacklevel=2,
            )
        return ckpt
    if failures:
        raise RuntimeError(f"no usable checkpoint in {run_dir}: " + "; ".join(failures))
    return None
