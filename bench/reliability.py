"""The service under the requests that used to exhaust it, against a real `snoflo serve`.

    python -m bench.reliability [--out bench/results]

- the worst picture: a crop of 0.01 d of a nine-disk run (880 x 452 138 px as asked), its
  answer, time and the memory peak of the server process, and of its process tree (API,
  worker, render process);
- the worst films: 11 frames of a tall 600-disk run, and 499 frames of the thesis scene;
- /health while a film renders and 50 uncached frames are asked for at once: 200 requests
  one after another, their median and 99th percentile against the goal of 100 ms;
- a cancel of a running 10^4-disk run: from the request to the status 'cancelled', three
  times, against the goal of 2 s.
"""

from __future__ import annotations

import argparse
import http.client
import json
import statistics
import threading
import time
from pathlib import Path

from .serving import PeakMemory, serving, wait_runs

NINE = {"run": {"duration": 0.01, "interval": 0.005, "snapshot_every": 0.001}}
TALL = {
    "scene": {"width": 20, "rows": 30, "cols": 20},
    "run": {"duration": 0.001, "interval": 0.001, "snapshot_every": 0.0001},
}
LONG_FILM = {"run": {"duration": 0.0499, "interval": 0.0499, "snapshot_every": 1e-4}}
LARGE = {"scene": {"width": 100, "rows": 100, "cols": 100}, "run": {"duration": 1.0}}


def _get(port: int, path: str) -> tuple[int, dict, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=600)
    try:
        conn.request("GET", path)
        r = conn.getresponse()
        return r.status, {k.lower(): v for k, v in r.getheaders()}, r.read()
    finally:
        conn.close()


def _request(client, port: int, path: str) -> dict:
    with PeakMemory(client.server_pid) as mem:
        before, own_before = mem.peak, mem.own_peak
        started = time.perf_counter()
        status, _, body = _get(port, path)
        took = time.perf_counter() - started
    shown = body.decode(errors="replace")[:300] if status != 200 else f"{len(body)} bytes"
    return {"path": path, "status": status, "seconds": took, "answer": shown,
            "server_memory_before_mb": own_before, "server_memory_peak_mb": mem.own_peak,
            "tree_memory_before_mb": before, "tree_memory_peak_mb": mem.peak}  # fmt: skip


def _completed(client, body: dict) -> str:
    rid = client.post("/runs", body)["id"]
    wait_runs(client, [rid])
    return rid


def pictures(client, port: int) -> dict:
    nine, tall, long_film = (_completed(client, b) for b in (NINE, TALL, LONG_FILM))
    return {
        "worst_picture": _request(client, port, f"/runs/{nine}/frames/5.png?x0=0&x1=0.01"),
        "tall_film_11_frames": _request(client, port, f"/runs/{tall}/film.gif"),
        "thesis_film_499_frames": _request(client, port, f"/runs/{long_film}/film.gif"),
    }


def health_under_renders(client, port: int) -> dict:
    rid = _completed(client, NINE)
    answers: list[int] = []
    paths = [f"/runs/{rid}/film.gif?fps=9"]
    paths += [f"/runs/{rid}/frames/{k % 11}.png?x0=0&x1={3 + k / 100}" for k in range(50)]
    threads = [threading.Thread(target=lambda p=p: answers.append(_get(port, p)[0]))
               for p in paths]  # fmt: skip
    for t in threads:
        t.start()
    latencies = []
    for _ in range(200):
        started = time.perf_counter()
        client.get("/health")
        latencies.append(1e3 * (time.perf_counter() - started))
    for t in threads:
        t.join()
    latencies.sort()
    return {
        "health_requests": len(latencies),
        "health_median_ms": statistics.median(latencies),
        "health_p99_ms": latencies[int(0.99 * len(latencies)) - 1],
        "health_max_ms": latencies[-1],
        "goal_p99_ms": 100,
        "picture_answers": {str(s): answers.count(s) for s in sorted(set(answers))},
    }


def cancels(client, repeats: int = 3) -> dict:
    took = []
    for seed in range(repeats):  # another seed each time: a known config is not run again
        rid = client.post("/runs", {**LARGE, "run": {**LARGE["run"], "seed": seed + 1}})["id"]
        while client.get(f"/runs/{rid}")["sim_time"] <= 0:
            time.sleep(0.05)
        time.sleep(1.0)  # well inside a kernel call
        started = time.perf_counter()
        client.post(f"/runs/{rid}/cancel")
        while client.get(f"/runs/{rid}")["status"] != "cancelled":
            time.sleep(0.02)
        took.append(time.perf_counter() - started)
    return {"disks": 10_000, "cancel_s": took, "goal_s": 2.0}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    with serving(workers=1) as client:
        port = int(client.base.rsplit(":", 1)[1])
        doc = {
            "benchmark": "reliability",
            "pictures": pictures(client, port),
            "health_under_renders": health_under_renders(client, port),
            "cancel": cancels(client),
        }
    print(json.dumps(doc, indent=2))
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "reliability.json").write_text(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
