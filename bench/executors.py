"""The Dask executor against the local one: a 40-run sweep, and recovery from a lost worker.

    python -m bench.executors [--out bench/results]

Both on this machine with two workers: `snoflo serve` with local worker processes, and
`snoflo serve --executor dask` on a distributed.LocalCluster (two single-thread worker
processes). The sweep: the thesis scene at 5000 d/s, 40 overburdens from 2 to 40 kPa, 0.25 s
each. Recovery: a 2 s run whose worker is SIGKILLed at t = 0.5 s; the time from the kill until
another worker reports progress on it, and until it completes.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import time
from pathlib import Path

import numpy as np

from snoflo.service.client import Client

from .serving import serving, wait_runs

ENV = {"SNOFLO_LEASE_SECONDS": "2", "SNOFLO_HEARTBEAT_SECONDS": "0.2"}


def sweep(client: Client) -> float:
    warm = client.post(
        "/sweeps",
        {
            "base": {"run": {"duration": 0.002, "interval": 0.001}},
            "vary": {"drive.overburden": [2000, 3000]},
        },
    )
    wait_runs(client, warm["runs"])
    body = {
        "base": {"run": {"duration": 0.25, "interval": 0.125}},
        "vary": {"drive.overburden": [float(p) for p in np.linspace(2000, 40000, 40)]},
    }
    started = time.perf_counter()
    ids = client.post("/sweeps", body)["runs"]
    wait_runs(client, ids)
    return time.perf_counter() - started


def recovery(client: Client) -> dict:
    rid = client.post(
        "/runs",
        {
            "drive": {"overburden": 15001},
            "run": {"duration": 2.0, "interval": 0.5, "checkpoint_every": 0.1},
        },
    )["id"]
    while True:
        run = client.get(f"/runs/{rid}")
        owners = [w for w in client.get("/health")["workers"] if w["run_id"] == rid]
        if run["sim_time"] >= 0.5 and owners:
            break
        time.sleep(0.02)
    victim = owners[0]["pid"]
    os.kill(victim, signal.SIGKILL)
    killed = time.perf_counter()
    resumed = None
    while True:
        run = client.get(f"/runs/{rid}")
        if resumed is None and any(
            w["run_id"] == rid and w["pid"] != victim and w["seen_at"] > time.time() - 0.5
            for w in client.get("/health")["workers"]
        ):
            resumed = time.perf_counter() - killed
        if run["status"] in ("completed", "failed"):
            return {
                "resumed_after_s": resumed,
                "completed_after_s": time.perf_counter() - killed,
                "status": run["status"],
                "attempts": run["attempts"],
            }
        time.sleep(0.02)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    import distributed

    doc = {"benchmark": "executors"}
    with serving(env=ENV) as client:
        doc["local"] = {"sweep_40_runs_s": sweep(client), "recovery": recovery(client)}
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        env={"NUMBA_NUM_THREADS": "1"},
    ) as cluster:
        with serving(scheduler=cluster.scheduler_address, env=ENV) as client:
            doc["dask"] = {"sweep_40_runs_s": sweep(client), "recovery": recovery(client)}
    doc["dask_over_local_throughput"] = (
        doc["local"]["sweep_40_runs_s"] / doc["dask"]["sweep_40_runs_s"]
    )
    print(json.dumps(doc, indent=2))
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "executors.json").write_text(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
