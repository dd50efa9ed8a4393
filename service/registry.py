"""The job registry and queue: one SQLite database (WAL) under the data directory.

A job is a row with a status, attempts, a lease (owner, expiry), timestamps, progress and
error. Claiming, heartbeating, finishing and reclaiming are each one transaction; nothing is
deleted when a job is claimed. Each thread keeps its own connection, so one Registry can be
shared by the API's threads; processes open their own.
"""

from __future__ import annotations

import builtins
import json
import sqlite3
import threading
import time
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import NamedTuple

from .jobs import RESUMABLE, JobStatus

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    id TEXT PRIMARY KEY,
    config TEXT NOT NULL,
    config_hash TEXT NOT NULL,
    status TEXT NOT NULL,
    attempts INTEGER NOT NULL DEFAULT 0,
    max_attempts INTEGER NOT NULL,
    lease_owner TEXT,
    lease_expires_at REAL,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    created_at REAL NOT NULL,
    updated_at REAL NOT NULL,
    started_at REAL,
    finished_at REAL,
    duration REAL NOT NULL,
    sim_time REAL NOT NULL DEFAULT 0,
    steps_per_s REAL,
    eta_s REAL,
    error TEXT
);
CREATE INDEX IF NOT EXISTS runs_queue ON runs (status, created_at);
CREATE INDEX IF NOT EXISTS runs_hash ON runs (config_hash);
CREATE TABLE IF NOT EXISTS sweeps (
    id TEXT PRIMARY KEY,
    spec TEXT NOT NULL,
    created_at REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS sweep_runs (
    sweep_id TEXT NOT NULL,
    position INTEGER NOT NULL,
    run_id TEXT NOT NULL,
    setting TEXT NOT NULL,
    PRIMARY KEY (sweep_id, position)
);
CREATE TABLE IF NOT EXISTS run_hashes (
    config_hash TEXT NOT NULL,
    run_id TEXT NOT NULL,
    PRIMARY KEY (config_hash, run_id)
);
CREATE TABLE IF NOT EXISTS workers (
    owner TEXT PRIMARY KEY,
    pid INTEGER,
    seen_at REAL NOT NULL,
    run_id TEXT
);
"""


#: the statuses as SQL literals, from JobStatus (the one list of them)
QUEUED, RUNNING, COMPLETED, FAILED, CANCELLED = (
    f"'{s.value}'"
    for s in (JobStatus.queued, JobStatus.running, JobStatus.completed, JobStatus.failed,
              JobStatus.cancelled)
)  # fmt: skip
RESUMABLE_SQL = "(" + ", ".join(f"'{s.value}'" for s in JobStatus if s in RESUMABLE) + ")"


class Submission(NamedTuple):
    """A run as the registry takes it: the canonical config JSON, its content hash and its
    duration [s]."""

    config_json: str
    config_hash: str
    duration: float


class Report(NamedTuple):
    """A worker's progress on its run: simulated time [s], steps per second, expected wall
    time to completion [s] (None while unknown)."""

    sim_time: float
    steps_per_s: float | None = None
    eta_s: float | None = None


class QueueFull(Exception):
    """Queueing would pass the cap; nothing was written."""

    def __init__(self, queued: int, adding: int, cap: int):
        super().__init__(f"queue full: {queued} queued, {adding} more asked, cap {cap}")
        self.queued, self.adding, self.cap = queued, adding, cap


def new_id() -> str:
    """An opaque id: 32 hex digits."""
    return uuid.uuid4().hex


class Registry:
    """Runs, sweeps and workers in `<data>/registry.sqlite`."""

    def __init__(self, data_dir: Path):
        self.data_dir = Path(data_dir)
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.data_dir / "registry.sqlite"
        self._local = threading.local()
        with self._db() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.executescript(SCHEMA)

    @contextmanager
    def _db(self):
        db = getattr(self._local, "db", None)
        if db is None:
            db = sqlite3.connect(
                self.path, timeout=30, isolation_level=None, check_same_thread=False
            )
            db.row_factory = sqlite3.Row
            db.execute("PRAGMA busy_timeout=30000")
            db.execute("PRAGMA synchronous=NORMAL")
            self._local.db = db
        yield db

    @contextmanager
    def _transaction(self):
        with self._db() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                yield db
            except BaseException:
                db.execute("ROLLBACK")
                raise
            db.execute("COMMIT")

    def run_dir(self, run_id: str) -> Path:
        """Where a run's files live."""
        return self.data_dir / "runs" / run_id

    # --- runs ------------------------------------------------------------------------------
    def submit(
        self,
        item: Submission,
        max_attempts: int,
        force: bool = False,
        now: float | None = None,
        max_queued: int | None = None,
    ) -> tuple[dict, bool]:
        """Queue a run; with the same config already known (and not `force`) return that one.

        Returns (row, created). Raises QueueFull when a new run would pass `max_queued`.
        """
        ((row, created),) = self.submit_many([item], max_attempts, force, now, max_queued)
        return row, created

    def submit_many(
        self,
        items: list[Submission],
        max_attempts: int,
        force: bool = False,
        now: float | None = None,
        max_queued: int | None = None,
    ) -> list[tuple[dict, bool]]:
        """Queue submissions in one transaction: the known
        configs are looked up first, and only the new runs count against `max_queued`."""
        now = time.time() if now is None else now
        with self._transaction() as db:
            found = [None if force else self._known(db, h) for _, h, _ in items]
            self._make_room(db, sum(1 for f in found if f is None), max_queued)
            out = []
            for (config_json, config_hash, duration), known in zip(items, found, strict=True):
                if known is not None:
                    out.append((known, False))
                    continue
                run_id = new_id()
                db.execute(
                    "INSERT INTO runs (id, config, config_hash, status, max_attempts, "
                    "created_at, updated_at, duration) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        run_id,
                        config_json,
                        config_hash,
                        JobStatus.queued.value,
                        max_attempts,
                        now,
                        now,
                        duration,
                    ),
                )
                out.append(
                    (
                        dict(db.execute("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()),
                        True,
                    )
                )
            return out

    @staticmethod
    def _make_room(db, adding: int, max_queued: int | None) -> None:
        """QueueFull if `adding` more queued runs would pass `max_queued` (inside a transaction)."""
        if max_queued is None or not adding:
            return
        queued = db.execute(f"SELECT COUNT(*) FROM runs WHERE status = {QUEUED}").fetchone()[0]
        if queued + adding > max_queued:
            raise QueueFull(queued, adding, max_queued)

    @staticmethod
    def _known(db, config_hash: str) -> dict | None:
        """The oldest run submitted with this config hash, now or before a resume changed it."""
        row = db.execute(
            "SELECT * FROM runs WHERE config_hash = ? OR id IN "
            "(SELECT run_id FROM run_hashes WHERE config_hash = ?) ORDER BY created_at, rowid "
            "LIMIT 1",
            (config_hash, config_hash),
        ).fetchone()
        return dict(row) if row is not None else None

    def get(self, run_id: str) -> dict | None:
        with self._db() as db:
            row = db.execute("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()
        return dict(row) if row else None

    def list(
        self,
        status: str | None = None,
        limit: int = 1000,
        offset: int = 0,
        newest_first: bool = False,
    ) -> list[dict]:
        """Runs in submission order (or the newest first), optionally of one status."""
        query, args = "SELECT * FROM runs", []
        if status:
            query += " WHERE status = ?"
            args.append(status)
        order = "DESC" if newest_first else "ASC"
        query += f" ORDER BY created_at {order}, rowid {order} LIMIT ? OFFSET ?"
        with self._db() as db:
            return [dict(r) for r in db.execute(query, (*args, limit, offset))]

    def count(self, status: str) -> int:
        with self._db() as db:
            return db.execute("SELECT COUNT(*) FROM runs WHERE status = ?", (status,)).fetchone()[0]

    def claim(self, owner: str, lease_s: float, now: float | None = None) -> dict | None:
        """Lease the oldest queued run to `owner` (one transaction); None if none is queued."""
        now = time.time() if now is None else now
        with self._transaction() as db:
            row = db.execute(
                f"UPDATE runs SET status = {RUNNING}, lease_owner = ?, lease_expires_at = ?, "
                "attempts = attempts + 1, started_at = COALESCE(started_at, ?), updated_at = ? "
                f"WHERE id = (SELECT id FROM runs WHERE status = {QUEUED} "
                "ORDER BY created_at, rowid LIMIT 1) RETURNING *",
                (owner, now + lease_s, now, now),
            ).fetchone()
        return dict(row) if row else None

    def heartbeat(
        self, run_id: str, owner: str, lease_s: float, report: Report, now: float | None = None
    ) -> tuple[bool, bool]:
        """Extend the lease and record progress. Returns (still ours, cancel requested)."""
        now = time.time() if now is None else now
        sim_time, steps_per_s, eta_s = report
        with self._transaction() as db:
            row = db.execute(
                "UPDATE runs SET lease_expires_at = ?, sim_time = ?, steps_per_s = ?, eta_s = ?, "
                f"updated_at = ? WHERE id = ? AND lease_owner = ? AND status = {RUNNING} "
                "RETURNING cancel_requested",
                (now + lease_s, sim_time, steps_per_s, eta_s, now, run_id, owner),
            ).fetchone()
        if row is None:
            return False, False
        return True, bool(row[0])

    def finish(
        self,
        run_id: str,
        owner: str,
        status: JobStatus,
        error: str | None = None,
        sim_time: float | None = None,
        now: float | None = None,
    ) -> bool:
        """Record the outcome and clear the lease together; False if the lease was lost."""
        now = time.time() if now is None else now
        with self._transaction() as db:
            cur = db.execute(
                "UPDATE runs SET status = ?, error = ?, lease_owner = NULL, "
                "lease_expires_at = NULL, "
                "finished_at = ?, updated_at = ?, sim_time = COALESCE(?, sim_time), eta_s = NULL "
                f"WHERE id = ? AND lease_owner = ? AND status = {RUNNING}",
                (status.value, error, now, now, sim_time, run_id, owner),
            )
        return cur.rowcount == 1

    def release(self, run_id: str, owner: str, now: float | None = None) -> bool:
        """Give a run back to the queue without counting the attempt (graceful shutdown)."""
        now = time.time() if now is None else now
        with self._transaction() as db:
            cur = db.execute(
                f"UPDATE runs SET status = {QUEUED}, lease_owner = NULL, lease_expires_at = NULL, "
                "attempts = MAX(attempts - 1, 0), updated_at = ? "
                f"WHERE id = ? AND lease_owner = ? AND status = {RUNNING}",
                (now, run_id, owner),
            )
        return cur.rowcount == 1

    def reap(self, now: float | None = None) -> builtins.list[str]:
        """Requeue runs whose lease expired, or fail them once their attempts are used up."""
        now = time.time() if now is None else now
        with self._transaction() as db:
            failed = db.execute(
                f"UPDATE runs SET status = {FAILED}, error = 'abandoned: its worker was lost ' || "
                "attempts || ' times (last ' || COALESCE(lease_owner, '?') || ')', "
                "lease_owner = NULL, lease_expires_at = NULL, finished_at = ?, updated_at = ? "
                f"WHERE status = {RUNNING} AND lease_expires_at < ? AND attempts >= max_attempts "
                "RETURNING id",
                (now, now, now),
            ).fetchall()
            requeued = db.execute(
                f"UPDATE runs SET status = {QUEUED}, lease_owner = NULL, lease_expires_at = NULL, "
                f"updated_at = ? WHERE status = {RUNNING} AND lease_expires_at < ? RETURNING id",
                (now, now),
            ).fetchall()
        return [r[0] for r in failed + requeued]

    def cancel(self, run_id: str, now: float | None = None) -> dict | None:
        """Cancel a queued run now, or ask the worker of a running one to stop."""
        now = time.time() if now is None else now
        with self._transaction() as db:
            db.execute(
                f"UPDATE runs SET status = {CANCELLED}, finished_at = ?, updated_at = ? "
                f"WHERE id = ? AND status = {QUEUED}",
                (now, now, run_id),
            )
            db.execute(
                "UPDATE runs SET cancel_requested = 1, updated_at = ? "
                f"WHERE id = ? AND status = {RUNNING}",
                (now, run_id),
            )
            row = db.execute("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()
        return dict(row) if row else None

    def resume(
        self,
        run_id: str,
        config_json: str | None = None,
        config_hash: str | None = None,
        duration: float | None = None,
        now: float | None = None,
        max_queued: int | None = None,
    ) -> dict | None:
        """Queue a failed, cancelled or completed run again (optionally with a new config).

        The hash it had stays known, so resubmitting the config it was first given finds it.
        Raises QueueFull when the queue is at `max_queued`.
        """
        now = time.time() if now is None else now
        with self._transaction() as db:
            self._make_room(db, 1, max_queued)
            if config_hash is not None:
                db.execute(
                    "INSERT OR IGNORE INTO run_hashes (config_hash, run_id) "
                    "SELECT config_hash, id FROM runs WHERE id = ? AND config_hash != ? "
                    f"AND status IN {RESUMABLE_SQL}",
                    (run_id, config_hash),
                )
            db.execute(
                f"UPDATE runs SET status = {QUEUED}, attempts = 0, error = NULL, "
                "cancel_requested = 0, "
                "finished_at = NULL, updated_at = ?, config = COALESCE(?, config), "
                "config_hash = COALESCE(?, config_hash), duration = COALESCE(?, duration) "
                f"WHERE id = ? AND status IN {RESUMABLE_SQL}",
                (now, config_json, config_hash, duration, run_id),
            )
            row = db.execute("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()
        return dict(row) if row else None

    # --- sweeps ----------------------------------------------------------------------------
    def create_sweep(
        self, spec: dict, runs: builtins.list[tuple[str, dict]], now: float | None = None
    ) -> str:
        """A sweep over already submitted runs: [(run_id, varied values), ...] in order."""
        now = time.time() if now is None else now
        sweep_id = new_id()
        with self._transaction() as db:
            db.execute(
                "INSERT INTO sweeps (id, spec, created_at) VALUES (?, ?, ?)",
                (sweep_id, json.dumps(spec), now),
            )
            db.executemany(
                "INSERT INTO sweep_runs (sweep_id, position, run_id, setting) VALUES (?, ?, ?, ?)",
                [
                    (sweep_id, k, run_id, json.dumps(setting))
                    for k, (run_id, setting) in enumerate(runs)
                ],
            )
        return sweep_id

    def sweep(self, sweep_id: str) -> tuple[dict, builtins.list[tuple[dict, dict]]] | None:
        """(spec, [(varied values, run row), ...]) of a sweep, or None."""
        with self._db() as db:
            row = db.execute("SELECT * FROM sweeps WHERE id = ?", (sweep_id,)).fetchone()
            if row is None:
                return None
            members = db.execute(
                "SELECT sweep_runs.setting, runs.* FROM sweep_runs JOIN runs ON runs.id = run_id "
                "WHERE sweep_id = ? ORDER BY position",
                (sweep_id,),
            ).fetchall()
        return json.loads(row["spec"]), [(json.loads(m["setting"]), dict(m)) for m in members]

    def sweeps(self, limit: int = 1000, offset: int = 0) -> builtins.list[dict]:
        """The newest sweeps first: {id, spec, created_at, counts by status, progress}."""
        with self._db() as db:
            rows = db.execute(
                "SELECT * FROM sweeps ORDER BY created_at DESC, rowid DESC LIMIT ? OFFSET ?",
                (limit, offset),
            ).fetchall()
            out = []
            for row in rows:
                members = db.execute(
                    "SELECT runs.status, runs.sim_time, runs.duration FROM sweep_runs "
                    "JOIN runs ON runs.id = run_id WHERE sweep_id = ?",
                    (row["id"],),
                ).fetchall()
                counts: dict[str, int] = {}
                done = 0.0
                for m in members:
                    counts[m["status"]] = counts.get(m["status"], 0) + 1
                    done += (
                        1.0
                        if m["status"] == JobStatus.completed.value
                        else min(m["sim_time"] / m["duration"], 1.0)
                    )
                out.append(
                    {
                        "id": row["id"],
                        "spec": json.loads(row["spec"]),
                        "created_at": row["created_at"],
                        "counts": counts,
                        "runs": len(members),
                        "progress": done / max(len(members), 1),
                    }
                )
        return out

    # --- workers ---------------------------------------------------------------------------
    def worker_seen(
        self, owner: str, pid: int, run_id: str | None, now: float | None = None
    ) -> None:
        now = time.time() if now is None else now
        with self._db() as db:
            db.execute(
                "INSERT INTO workers (owner, pid, seen_at, run_id) VALUES (?, ?, ?, ?) "
                "ON CONFLICT(owner) DO UPDATE SET seen_at = excluded.seen_at, "
                "run_id = excluded.run_id, pid = excluded.pid",
                (owner, pid, now, run_id),
            )

    def worker_gone(self, owner: str) -> None:
        with self._db() as db:
            db.execute("DELETE FROM workers WHERE owner = ?", (owner,))

    def workers(self) -> builtins.list[dict]:
        with self._db() as db:
            return [dict(r) for r in db.execute("SELECT * FROM workers")]

    def expire_leases_of(self, owner: str) -> None:
        """End the leases of a worker known to be dead (the reaper takes its runs next)."""
        with self._transaction() as db:
            db.execute(
                "UPDATE runs SET lease_expires_at = 0 "
                f"WHERE lease_owner = ? AND status = {RUNNING}",
                (owner,),
            )

    def workers_alive(self, within_s: float, now: float | None = None) -> builtins.list[dict]:
        now = time.time() if now is None else now
        with self._db() as db:
            return [
                dict(r)
                for r in db.execute("SELECT * FROM workers WHERE seen_at >= ?", (now - within_s,))
            ]
