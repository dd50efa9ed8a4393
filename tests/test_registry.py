"""The job registry: idempotent submit, leases, reaping, cancel and resume, as transactions."""
import pytest

from service.jobs import JobStatus
from service.registry import Registry


@pytest.fixture
def reg(tmp_path):
    return Registry(tmp_path)


def submit(reg, text="{}", digest="h1", force=False, now=0.0):
    return reg.submit(text, digest, 1.0, max_attempts=2, force=force, now=now)


def test_same_config_is_one_run_unless_forced(reg):
    a, created_a = submit(reg)
    b, created_b = submit(reg)
    c, created_c = submit(reg, force=True)
    assert created_a and not created_b and created_c
    assert a["id"] == b["id"] != c["id"]


def test_claim_is_oldest_first_and_exclusive(reg):
    first, _ = submit(reg, digest="a", now=1.0)
    second, _ = submit(reg, digest="b", now=2.0)
    got = reg.claim("w1", lease_s=5, now=10.0)
    assert got["id"] == first["id"] and got["status"] == "running" and got["attempts"] == 1
    assert got["lease_owner"] == "w1" and got["lease_expires_at"] == 15.0
    assert reg.claim("w2", lease_s=5, now=10.0)["id"] == second["id"]
    assert reg.claim("w3", lease_s=5, now=10.0) is None
    assert len(reg.list()) == 2  # nothing deleted on claim


def test_heartbeat_extends_only_the_owners_lease(reg):
    row, _ = submit(reg)
    reg.claim("w1", 5, now=0.0)
    assert reg.heartbeat(row["id"], "w1", 5, sim_time=0.3, steps_per_s=1e6, eta_s=2.0, now=4.0) == (True, False)
    assert reg.heartbeat(row["id"], "intruder", 5, 0.3, None, None, now=4.0) == (False, False)
    got = reg.get(row["id"])
    assert got["lease_expires_at"] == 9.0 and got["sim_time"] == 0.3
    assert reg.reap(now=8.0) == []


def test_expired_lease_is_requeued_then_failed_after_max_attempts(reg):
    row, _ = submit(reg)
    reg.claim("w1", 5, now=0.0)
    assert reg.reap(now=6.0) == [row["id"]]
    assert reg.get(row["id"])["status"] == "queued"
    assert not reg.finish(row["id"], "w1", JobStatus.completed)  # w1 lost its lease
    reg.claim("w2", 5, now=7.0)
    assert reg.reap(now=13.0) == [row["id"]]
    got = reg.get(row["id"])
    assert got["status"] == "failed" and "abandoned: its worker was lost 2 times (last w2)" in got["error"]


def test_cancel_queued_now_running_on_request_and_resume(reg):
    a, _ = submit(reg, digest="a")
    b, _ = submit(reg, digest="b")
    assert reg.cancel(a["id"])["status"] == "cancelled"
    reg.claim("w", 5, now=0.0)
    assert reg.cancel(b["id"])["status"] == "running"
    assert reg.heartbeat(b["id"], "w", 5, 0.1, None, None, now=1.0) == (True, True)
    assert reg.finish(b["id"], "w", JobStatus.cancelled)
    again = reg.resume(b["id"], duration=2.0)
    assert again["status"] == "queued" and again["duration"] == 2.0 and again["attempts"] == 0
    assert not again["cancel_requested"]


def test_release_gives_the_job_back_without_an_attempt(reg):
    row, _ = submit(reg)
    reg.claim("w", 5, now=0.0)
    assert reg.release(row["id"], "w")
    got = reg.get(row["id"])
    assert got["status"] == "queued" and got["attempts"] == 0 and got["lease_owner"] is None
