"""The job registry: idempotent submit, leases, reaping, cancel and resume, as transactions.

`RegistryContract` is what the API, the supervisor and the workers rely on; any registry
implementation must pass it. A subclass provides `open_registry(data_dir)`: two handles on
one data directory are two processes sharing one registry.
"""

import threading

import pytest

from snoflo.service.jobs import JobStatus
from snoflo.service.registry import QueueFull, Registry, Report, Submission


def submit(reg, text="{}", digest="h1", force=False, now=0.0, max_queued=None):
    return reg.submit(
        Submission(text, digest, 1.0), max_attempts=2, force=force, now=now, max_queued=max_queued
    )


class RegistryContract:
    """Behaviour every registry implementation must show."""

    def open_registry(self, data_dir):
        raise NotImplementedError

    @pytest.fixture
    def reg(self, tmp_path):
        return self.open_registry(tmp_path)

    def test_same_config_is_one_run_unless_forced(self, reg):
        a, created_a = submit(reg)
        b, created_b = submit(reg)
        c, created_c = submit(reg, force=True)
        assert created_a and not created_b and created_c
        assert a["id"] == b["id"] != c["id"]

    def test_claim_is_oldest_first_and_exclusive(self, reg):
        first, _ = submit(reg, digest="a", now=1.0)
        second, _ = submit(reg, digest="b", now=2.0)
        got = reg.claim("w1", lease_s=5, now=10.0)
        assert got["id"] == first["id"] and got["status"] == "running" and got["attempts"] == 1
        assert got["lease_owner"] == "w1" and got["lease_expires_at"] == 15.0
        assert reg.claim("w2", lease_s=5, now=10.0)["id"] == second["id"]
        assert reg.claim("w3", lease_s=5, now=10.0) is None
        assert len(reg.list()) == 2  # nothing deleted on claim

    def test_concurrent_claims_from_two_handles_lease_each_run_once(self, tmp_path):
        handles = [self.open_registry(tmp_path) for _ in range(2)]
        for k in range(40):
            submit(handles[0], digest=f"d{k}", now=float(k))
        got = {0: [], 1: []}

        def worker(n):
            while (row := handles[n].claim(f"w{n}", 60, now=100.0)) is not None:
                got[n].append(row["id"])

        threads = [threading.Thread(target=worker, args=(n,)) for n in (0, 1)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        claimed = got[0] + got[1]
        assert len(claimed) == len(set(claimed)) == 40

    def test_heartbeat_extends_only_the_owners_lease(self, reg):
        row, _ = submit(reg)
        reg.claim("w1", 5, now=0.0)
        assert reg.heartbeat(
            row["id"], "w1", 5, Report(sim_time=0.3, steps_per_s=1e6, eta_s=2.0), now=4.0
        ) == (True, False)
        assert reg.heartbeat(row["id"], "intruder", 5, Report(0.3), now=4.0) == (False, False)
        got = reg.get(row["id"])
        assert got["lease_expires_at"] == 9.0 and got["sim_time"] == 0.3
        assert reg.reap(now=8.0) == []

    def test_expired_lease_is_requeued_then_failed_after_max_attempts(self, reg):
        row, _ = submit(reg)
        reg.claim("w1", 5, now=0.0)
        assert reg.reap(now=6.0) == [row["id"]]
        assert reg.get(row["id"])["status"] == "queued"
        assert not reg.finish(row["id"], "w1", JobStatus.completed)  # w1 lost its lease
        reg.claim("w2", 5, now=7.0)
        assert reg.reap(now=13.0) == [row["id"]]
        got = reg.get(row["id"])
        assert got["status"] == "failed"
        assert "abandoned: its worker was lost 2 times (last w2)" in got["error"]

    def test_a_dead_workers_leases_end_at_once(self, reg):
        row, _ = submit(reg)
        reg.claim("w1", 3600, now=0.0)
        reg.worker_seen("w1", 1234, row["id"], now=0.0)
        assert [w["owner"] for w in reg.workers_alive(10, now=5.0)] == ["w1"]
        reg.expire_leases_of("w1")
        assert reg.reap(now=1.0) == [row["id"]]
        reg.worker_gone("w1")
        assert reg.workers() == []

    def test_cancel_queued_now_running_on_request_and_resume(self, reg):
        a, _ = submit(reg, digest="a")
        b, _ = submit(reg, digest="b")
        assert reg.cancel(a["id"])["status"] == "cancelled"
        reg.claim("w", 5, now=0.0)
        assert reg.cancel(b["id"])["status"] == "running"
        assert reg.heartbeat(b["id"], "w", 5, Report(0.1), now=1.0) == (True, True)
        assert reg.finish(b["id"], "w", JobStatus.cancelled)
        again = reg.resume(b["id"], duration=2.0)
        assert again["status"] == "queued" and again["duration"] == 2.0 and again["attempts"] == 0
        assert not again["cancel_requested"]

    def test_release_gives_the_job_back_without_an_attempt(self, reg):
        row, _ = submit(reg)
        reg.claim("w", 5, now=0.0)
        assert reg.release(row["id"], "w")
        got = reg.get(row["id"])
        assert got["status"] == "queued" and got["attempts"] == 0 and got["lease_owner"] is None

    def test_a_full_queue_refuses_only_new_runs(self, reg):
        submit(reg, digest="a")
        submit(reg, digest="b")
        with pytest.raises(QueueFull):
            submit(reg, digest="c", max_queued=2)
        assert submit(reg, digest="a", max_queued=2)[1] is False  # known: no room needed
        assert reg.count("queued") == 2

    def test_submit_many_is_all_or_nothing(self, reg):
        submit(reg, digest="a")
        items = [("{}", "a", 1.0), ("{}", "b", 1.0), ("{}", "c", 1.0)]
        with pytest.raises(QueueFull):
            reg.submit_many(items, max_attempts=2, max_queued=2)
        assert reg.count("queued") == 1
        out = reg.submit_many(items, max_attempts=2, max_queued=3)
        assert [created for _, created in out] == [False, True, True]

    def test_a_resume_with_a_new_config_still_finds_the_old_one(self, reg):
        row, _ = submit(reg, digest="short")
        reg.claim("w", 5, now=0.0)
        reg.finish(row["id"], "w", JobStatus.completed)
        reg.resume(row["id"], "{}", "long", duration=2.0)
        assert submit(reg, digest="short")[0]["id"] == row["id"]
        assert submit(reg, digest="long")[0]["id"] == row["id"]

    def test_a_sweep_lists_its_runs_in_order(self, reg):
        a, _ = submit(reg, digest="a")
        b, _ = submit(reg, digest="b")
        sweep_id = reg.create_sweep({"vary": "p"}, [(b["id"], {"p": 2}), (a["id"], {"p": 1})])
        spec, members = reg.sweep(sweep_id)
        assert spec == {"vary": "p"}
        assert [(s, r["id"]) for s, r in members] == [({"p": 2}, b["id"]), ({"p": 1}, a["id"])]
        assert reg.sweep("no-such-sweep") is None


class TestSQLiteRegistry(RegistryContract):
    def open_registry(self, data_dir):
        return Registry(data_dir)
