"""Checkpoints: the complete solver state and the head of the run record, written
atomically, kept in pairs.

ckpt-<seq>.h5  attrs: meta (JSON: format, seq, time [s], record, config_hash, trajectory_hash,
               version, wall_time [s], snapshot_frames), checksum (SHA-256 over every array
               and the meta text)
  state/<field>             every array of solver.state.SolverState (records as compound types)

The record is its head only: how many intervals are complete, the open interval's start and
start energies, a hand-over. The completed intervals themselves are the results file's
committed rows, which the runner writes before the checkpoint that counts them, so a
checkpoint costs the same at the first interval and at the ten-thousandth. Formats 1 (SNOFLO
0.1.x, records as plain vectors) and 2 (every completed interval copied into each
checkpoint, with profiles/<name>) are read as well, so their runs resume bit for bit.

A checkpoint is written to a temporary file in the run directory, fsynced, renamed onto its
final name and the directory fsynced; the newest two are kept. Loading takes the newest one
that is whole and warns, naming each newer one it passed over and why; an error that is not
damage (a bug) is raised, never taken for a corrupt file.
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
from snoflo.solver.state import RunRecord, SolverState

from .atomic import atomic_path
from .migrate import state_of_any_format
from .results import RESULTS_NAME, read_results

FORMAT = "snoflo-checkpoint-3"
#: formats this version reads: its own, the full-record one before it and 0.1.x's
READABLE = (FORMAT, "snoflo-checkpoint-2", "snoflo-checkpoint-1")
KEEP = 2
_NAME = re.compile(r"^ckpt-(\d{8})\.h5$")


class CheckpointWarning(UserWarning):
    """A checkpoint was unreadable or corrupt and an older one is used instead."""


class CheckpointDamaged(ValueError):
    """A checkpoint that cannot be used: not whole, not ours, or counting results not there."""


#: what reading a damaged file raises: h5py cannot open it or lacks a dataset or attribute
#: (OSError, KeyError), its meta is not JSON, or CheckpointDamaged
DAMAGE = (OSError, KeyError, json.JSONDecodeError, CheckpointDamaged)


class Checkpoint(NamedTuple):
    """A loaded checkpoint."""

    path: Path
    seq: int
    state: SolverState
    record: RunRecord
    meta: dict  #: config_hash, version, wall_time [s], snapshot_frames, time [s]


def record_head(record: RunRecord) -> str:
    """The part of a run record a checkpoint holds (JSON): the completed intervals' count
    (their rows are the results file's), the open interval's start, start energies and a
    hand-over."""
    return json.dumps(
        {
            "intervals": len(record.intervals),
            "interval_start": record.interval_start,
            "start_energy": list(record.start_energy),
            "handover": record.handover,
        },
        sort_keys=True,
    )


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

    def write(self, state: SolverState, head: str, meta: dict) -> Path:
        """Write the next checkpoint of `state` and the record_head `head` atomically;
        returns its path. The results file must already hold the intervals `head` counts."""
        self.seq += 1
        arrays = state.arrays()
        attrs = {"format": FORMAT, "seq": self.seq, "time": state.time, "record": head, **meta}
        final = self.dir / f"ckpt-{self.seq:08d}.h5"
        with atomic_path(final) as tmp, h5py.File(tmp, "w", libver="latest") as f:
            g = f.create_group("state")
            for name, a in arrays.items():
                g.create_dataset(name, data=a)
            f.attrs["meta"] = json.dumps(attrs, sort_keys=True)
            f.attrs["checksum"] = _checksum(arrays, {}, attrs)
        self.kept.append(final)
        while len(self.kept) > KEEP:
            self.kept.pop(0).unlink(missing_ok=True)
        return final


def write_checkpoint(run_dir: Path, state: SolverState, record: RunRecord, meta: dict) -> Path:
    """Write one checkpoint into `run_dir` (next in sequence) and keep the newest KEEP."""
    return CheckpointWriter(run_dir).write(state, record_head(record), meta)


class _Results:
    """The results file's committed rows as a record's intervals, read once when needed."""

    def __init__(self, run_dir: Path):
        self.dir = Path(run_dir)
        self.read: dict | None = None

    def intervals(self, count: int) -> list[dict]:
        if count == 0:
            return []
        if self.read is None:
            try:
                self.read = read_results(self.dir)
            except FileNotFoundError:
                raise CheckpointDamaged(
                    f"it counts {count} intervals; there is no {RESULTS_NAME}"
                ) from None
        rows, profiles = self.read["intervals"], self.read["profiles"]
        if len(rows) < count:
            raise CheckpointDamaged(
                f"it counts {count} intervals; {RESULTS_NAME} holds {len(rows)}"
            )
        return [_interval(rows[k], profiles, k) for k in range(count)]


def _interval(row: dict, profiles: dict, k: int) -> dict:
    prof = {"y_d": profiles["y_d"], **{n: profiles[n][k] for n in profiles if n != "y_d"}}
    return {"measurements": row, "profiles": prof}


def _read(path: Path, results: _Results) -> Checkpoint:
    with h5py.File(path, "r") as f:
        attrs = json.loads(f.attrs["meta"])
        stored = f.attrs["checksum"]
        arrays = {name: f[f"state/{name}"][()] for name in f["state"]}
        profiles = {name: f[f"profiles/{name}"][()] for name in f.get("profiles", {})}
    if attrs.get("format") not in READABLE:
        raise CheckpointDamaged(f"not a checkpoint of the formats {', '.join(READABLE)}")
    if _checksum(arrays, profiles, attrs) != stored:
        raise CheckpointDamaged("checksum mismatch")
    rec = json.loads(attrs.pop("record"))
    if "rows" in rec:  # formats 1 and 2: the completed intervals are in the checkpoint
        intervals = []
        for k, row in enumerate(rec["rows"]):
            row.setdefault("kernel_version", UNRECORDED_KERNEL_VERSION)
            intervals.append(_interval(row, profiles, k))
    else:
        intervals = results.intervals(int(rec["intervals"]))
    record = RunRecord(
        intervals=intervals,
        interval_start=rec["interval_start"],
        start_energy=tuple(rec["start_energy"]),
        handover=rec.get("handover"),
    )
    return Checkpoint(path, int(attrs["seq"]), state_of_any_format(arrays), record, attrs)


def load_latest(run_dir: Path) -> Checkpoint | None:
    """The newest usable checkpoint, or None if the directory has none; RuntimeError when
    every one is damaged."""
    failures = []
    results = _Results(run_dir)
    for _, path in checkpoint_paths(run_dir):
        try:
            ckpt = _read(path, results)
        except DAMAGE as err:  # a truncated file fails in h5py, a flipped byte in the checksum
            failures.append(f"{path.name} ({type(err).__name__}: {err})")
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


def load_at(run_dir: Path, time: float) -> Checkpoint:
    """The checkpoint of `run_dir` at simulated time `time` [s] (to 1e-9 of a second: the
    times are a schedule's sums); ValueError naming the times it holds if none is there
    (the message names no directory: the service shows it to clients)."""
    held = []
    results = _Results(run_dir)
    for _, path in checkpoint_paths(run_dir):
        try:
            ckpt = _read(path, results)
        except DAMAGE as err:
            held.append(f"{path.name} unusable ({type(err).__name__})")
            continue
        t = float(ckpt.meta["time"])
        if abs(t - time) <= 1e-9 * max(1.0, abs(time)):
            return ckpt
        held.append(f"t = {t:.9g} s")
    listed = ", ".join(held) if held else "none"
    raise ValueError(f"no checkpoint at t = {time:g} s (it holds: {listed})")
