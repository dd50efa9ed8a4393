"""Running a config into a run directory, resumable at every checkpoint.

At each boundary of the schedule: a snapshot if due, then, at an interval end, its row in
the results file, then the checkpoint (state and the record's head, which counts the rows).
The writes run in this order on a background thread from copies of the state, while the
next stretch is computed. A crash between two writes leaves a results file with rows the
newest checkpoint does not count; a resume uncounts them and computes them again, bit for
bit.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from snoflo.solver.config import RunConfig
from snoflo.solver.failures import SolverFailure
from snoflo.solver.measure import profile_centres
from snoflo.solver.run import ProgressFn, Simulation
from snoflo.solver.schedule import Boundary
from snoflo.solver.state import started_from

from .background import OrderedWriter
from .checkpoint import CheckpointWriter, checkpoint_paths, load_at, load_latest, record_head
from .results import ResultsFile
from .rundir import CONFIG_NAME, package_version, read_config, write_config
from .trajectory import Layout, Snapshot, TrajectoryWriter, wall_positions


class RunDirectoryError(ValueError):
    """The directory cannot take this run (another config's checkpoints, nothing to resume)."""


class OriginError(RunDirectoryError):
    """The run a config starts from (run.start_from) is not there, holds no checkpoint at
    that time, or is of another scene; the message names no directory."""


def origin_directory(config: RunConfig, run_dir: Path) -> Path:
    """The directory of the run `config` starts from (run.start_from.run): a run of that id
    beside `run_dir`, as the service keeps its runs, or else that directory itself."""
    spec = config.run.start_from
    if spec is None:
        raise ValueError("the config starts from the lattice")
    for candidate in (Path(run_dir).parent / spec.run, Path(spec.run)):
        if (candidate / CONFIG_NAME).is_file() and candidate.resolve() != Path(run_dir).resolve():
            return candidate
    raise OriginError(f"run.start_from: no run {spec.run!r} to start from")


def started_simulation(config: RunConfig, run_dir: Path) -> tuple[Simulation, dict]:
    """The Simulation of `config` started from the checkpoint its run.start_from names, and
    what the run records of its origin (its id or directory as given, the directory, its
    config hash, the checkpoint's time and file)."""
    spec = config.run.start_from
    assert spec is not None
    origin = origin_directory(config, run_dir)
    origin_config = read_config(origin)
    try:
        ckpt = load_at(origin, spec.time)
    except ValueError as err:
        raise OriginError(f"run.start_from: run {spec.run!r} has {err}") from None
    try:
        state = started_from(config, origin_config, ckpt.state)
    except ValueError as err:
        raise OriginError(str(err)) from None
    record = {
        "run": spec.run,
        "directory": str(origin.resolve()),
        "config_hash": origin_config.content_hash(),
        "time": float(ckpt.meta["time"]),
        "checkpoint": ckpt.path.name,
    }
    return Simulation(config, state), record


class _DirectoryRun:
    """One sitting of a run in its directory: from a start or a checkpoint to the end."""

    def __init__(self, config: RunConfig, run_dir: Path, resume: bool):
        self.config = config
        self.config_json = config.model_dump(mode="json")  # written with every meta
        self.dir = run_dir
        ckpt = load_latest(run_dir) if resume else None
        if ckpt is not None and ckpt.meta["trajectory_hash"] != config.trajectory_hash():
            raise RunDirectoryError(f"{run_dir} holds checkpoints of another config")
        self.origin: dict | None = None
        if ckpt is not None:
            self.sim = Simulation(config, ckpt.state, ckpt.record)
            self.origin = ckpt.meta.get("origin")
        elif config.run.start_from is not None:
            self.sim, self.origin = started_simulation(config, run_dir)
        else:
            self.sim = Simulation(config)
        self.wall_before = ckpt.meta["wall_time"] if ckpt else 0.0
        self.started = time.perf_counter()
        self.checkpoints = CheckpointWriter(run_dir)
        self.writer = OrderedWriter()
        self.trajectory = None
        self.results: ResultsFile | None = None  # opened on the writer thread
        self.frames = ckpt.meta["snapshot_frames"] if ckpt else 0  # frames handed to the writer
        if config.snapshots:
            state = self.sim.state
            sizes = 2.0 * state.by_id(state.radius) if state.has("radius") else None
            layout = Layout(config.n_free, config.scene.width, package_version(), sizes)
            self.trajectory = TrajectoryWriter(run_dir, layout, self.frames)
            if ckpt is None:
                self._snapshot()

    def wall_time(self) -> float:
        return self.wall_before + time.perf_counter() - self.started

    def meta(self, status: str, error: str = "") -> dict:
        handover = self.sim.record.handover
        return {
            **({"handover": handover} if handover else {}),
            **({"origin": self.origin} if self.origin else {}),
            "config": self.config_json,
            "config_hash": self.config.content_hash(),
            "version": package_version(),
            "time_step": self.config.step_record(),
            "status": status,
            "error": error,
            "wall_time": self.wall_time(),
        }

    def open_results(self) -> None:
        """Queue the results file as the checkpoint's record stands (start of a sitting)."""
        rows = [iv["measurements"] for iv in self.sim.record.intervals]
        profiles = [iv["profiles"] for iv in self.sim.record.intervals]
        y_d = profile_centres(self.sim.state.profile.shape[0], self.sim.params)
        self.writer.submit(self._open_results, self.meta("running"), rows, profiles, y_d)

    def _open_results(self, meta, rows, profiles, y_d) -> None:
        self.results = ResultsFile(self.dir, meta, self.config.n_intervals, y_d, rows, profiles)

    def append_results(self) -> None:
        """Queue the interval just closed."""
        last = self.sim.record.intervals[-1]
        self.writer.submit(
            lambda row, prof, wall: self._results().append(row, prof, wall),
            last["measurements"],
            last["profiles"],
            self.wall_time(),
        )

    def finish_results(self, status: str, error: str = "") -> None:
        self.writer.submit(
            lambda wall, handover: self._results().finish(status, error, wall, handover),
            self.wall_time(),
            self.sim.record.handover,
        )

    def _results(self) -> ResultsFile:
        """The results file, which the writer thread opened before anything it appends."""
        if self.results is None:
            raise RuntimeError("results file used before it was opened")
        return self.results

    def _snapshot(self) -> None:
        if self.trajectory is None:
            raise RuntimeError("a snapshot of a run that takes none")
        s, prm = self.sim.state, self.sim.params
        top = s.top[0]
        walls = wall_positions(prm.n_wall, prm.d, prm.period, prm.x_floor, (top["x"], top["y"]))
        wall_vel = np.zeros_like(walls)
        wall_vel[prm.n_wall :] = (prm.u, top["vy"])
        listed = slice(0, s.n_pairs)
        force = s.pair_hist["f"][listed]
        touching = force != 0.0  # the linear dashpot's pulling contacts bear force too
        contacts = (s.body_ids(s.pair_i[listed][touching]), s.body_ids(s.pair_j[listed][touching]),
                    force[touching].copy())  # fmt: skip
        self.frames += 1
        snap = Snapshot(int(s.counters[0]["steps"]), self.sim.time, s.by_id(s.pos), s.by_id(s.vel),
                        walls, wall_vel, prm.period, float(top["y"]), float(top["x"]), prm.d,
                        contacts)  # fmt: skip
        self.writer.submit(self.trajectory.append, snap)

    def on_boundary(self, sim: Simulation, boundary: Boundary) -> None:
        if boundary.snapshot and self.trajectory is not None:
            self._snapshot()
        if boundary.interval_end:
            self.append_results()
        if boundary.checkpoint:
            self.writer.submit(
                self.checkpoints.write,
                sim.state.copy(),
                record_head(sim.record),
                {
                    "config_hash": self.config.content_hash(),
                    "trajectory_hash": self.config.trajectory_hash(),
                    "version": package_version(),
                    "wall_time": self.wall_time(),
                    "snapshot_frames": self.frames,
                    **({"origin": self.origin} if self.origin else {}),
                },
            )

    def run(self, progress: ProgressFn | None) -> dict:
        try:
            self.open_results()
            self.sim.run(progress, self.on_boundary)
            self.finish_results("completed")
        except SolverFailure as failure:
            self.finish_results("failed", str(failure))
            raise
        finally:
            try:
                self.writer.close()
            finally:
                if self.trajectory is not None:
                    self.trajectory.close()
        return self.meta("completed")


def run_to_directory(
    config: RunConfig, run_dir: Path, progress: ProgressFn | None = None, resume: bool = False
) -> dict:
    """Run `config` into `run_dir` (resuming from its newest checkpoint if `resume`).

    Returns the results' metadata. A failed run keeps its completed intervals and its last
    good checkpoint, marks the results 'failed' with the error and re-raises SolverFailure.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    if not resume and checkpoint_paths(run_dir):
        raise RunDirectoryError(
            f"{run_dir} already holds a run: resume it, or choose another directory"
        )
    job = _DirectoryRun(config, run_dir, resume)
    write_config(run_dir, config)
    return job.run(progress)


def resume_directory(
    run_dir: Path,
    duration: float | None = None,
    progress: ProgressFn | None = None,
    config: RunConfig | None = None,
) -> dict:
    """Continue the run in `run_dir` from its newest checkpoint, optionally to a new duration.

    `config` is the directory's config.json if the caller has read it already.
    """
    run_dir = Path(run_dir)
    config = read_config(run_dir) if config is None else config
    if duration is not None:
        if duration < config.run.duration:
            raise RunDirectoryError(
                f"--duration {duration:g} s is shorter than the run's {config.run.duration:g} s"
            )
        config = config.with_duration(duration)
        write_config(run_dir, config)
    if not checkpoint_paths(run_dir):
        raise RunDirectoryError(f"{run_dir} has no checkpoint to resume from")
    return _DirectoryRun(config, run_dir, resume=True).run(progress)
