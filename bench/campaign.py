"""The thesis campaign through the service, both modes, with confidence intervals.

    python -m bench.campaign [--out bench/results]

1. Every setting of the thesis's four tables, 1 s each in two half-second intervals:
   5000 d/s at the twelve overburdens of table 1; 2 kPa at 500, 1000, 2000 ... 10 000 d/s;
   15 kPa at 500, 800, 1000, 1250 ... 3750, 4500 ... 9500 d/s; 32 kPa at 500, 1000, 2000 ...
   10 000 d/s: 54 runs, submitted as four sweeps to a `snoflo serve` with two workers, in
   the faithful mode (snoflo1988 law and integrator, K1/K2 = 0.45), then in the modern mode
   (walton_braun, verlet, e = 0.7). Wall time from the first submission to the last result.
2. Confidence: table 1 again with 8 s runs (sixteen half-second intervals), both modes.
3. Larger cells at 5000 d/s and 2, 15, 40 kPa: 40 disks (W = 10, 4 x 10) for 4 s and 400
   disks (W = 40, 10 x 40) for 0.5 s, modern mode, to see whether M/S ~ 1 holds beyond nine.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from snoflo.service.client import Client
from snoflo.service.demo import MODES
from snoflo.service.thesis import thesis_table

from .serving import serving

TABLE1_P = [2000, 4905, 7357, 9810, 12262, 15000, 17167, 19620, 25000, 30000, 35000, 40000]
SPEEDS = {
    2000: [500, 1000] + list(range(2000, 10001, 1000)),
    15000: [500, 800] + list(range(1000, 3751, 250)) + list(range(4500, 9501, 1000)),
    32000: [500, 1000] + list(range(2000, 10001, 1000)),
}


def base(mode: str, duration: float, scene: dict | None = None) -> dict:
    b = {k: dict(v) for k, v in MODES[mode].items()}
    if mode == "faithful":
        # the 1988 integrator gains energy in enduring contacts (slow shearing, heavy load);
        # the program had no such check, so the faithful mode lets the run go on and the
        # energy residual reports what was created
        b["numerics"]["max_energy_created"] = 10.0
    b["run"] = {"duration": duration, "interval": 0.5 if duration >= 1 else duration / 4}
    if scene:
        b["scene"] = scene
    return b


def sweeps(mode: str, duration: float = 1.0) -> list[tuple[str, dict]]:
    out = [
        (
            "table1",
            {
                "base": {**base(mode, duration), "drive": {"shear_speed_d_per_s": 5000}},
                "vary": {"drive.overburden": TABLE1_P},
            },
        )
    ]
    for p, speeds in SPEEDS.items():
        out.append(
            (
                f"speeds_{p // 1000}kPa",
                {
                    "base": {**base(mode, duration), "drive": {"overburden": p}},
                    "vary": {"drive.shear_speed_d_per_s": speeds},
                },
            )
        )
    return out


def run_sweeps(client: Client, named: list[tuple[str, dict]]) -> tuple[dict, float]:
    started = time.perf_counter()
    ids = {name: client.post("/sweeps", body)["id"] for name, body in named}
    while True:
        # one light request a poll (the list's counts), not one per sweep with every run in
        # it: the server shares the two cores with the workers
        listed = client.get(f"/sweeps?limit={len(ids)}")["data"]
        counts = {s["id"]: s["counts"] for s in listed}
        if all(
            sid in counts and not counts[sid].get("queued") and not counts[sid].get("running")
            for sid in ids.values()
        ):
            break
        time.sleep(0.2)
    wall = time.perf_counter() - started
    tables = {name: client.get(f"/sweeps/{sid}/table") for name, sid in ids.items()}
    return tables, wall


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    parser.add_argument(
        "--skip-long",
        action="store_true",
        help="only the 54-run campaigns (kept results of the longer ones stay)",
    )
    args = parser.parse_args(argv)
    path = Path(args.out) / "campaign.json"
    doc = json.loads(path.read_text()) if args.skip_long and path.exists() else {}
    doc["benchmark"] = "campaign"
    with serving() as client:
        for mode in MODES:
            run_sweeps(
                client,
                [
                    (
                        "warm",
                        {"base": base(mode, 0.004), "vary": {"drive.overburden": [2000, 40000]}},
                    )
                ],
            )
        for mode in ("faithful", "modern"):
            tables, wall = run_sweeps(client, sweeps(mode))
            n = sum(len(t["rows"]) for t in tables.values())
            doc[mode] = {"runs": n, "wall_s": wall, "tables": tables}
            print(f"{mode}: {n} runs in {wall:.1f} s", flush=True)
        if not args.skip_long:
            for mode in ("faithful", "modern"):
                tables, wall = run_sweeps(client, sweeps(mode, 8.0)[:1])
                doc[f"{mode}_long"] = {"duration_s": 8.0, "wall_s": wall, "tables": tables}
                print(f"{mode} table 1, 8 s runs: {wall:.1f} s", flush=True)
            cells = {}
            for label, scene, duration in (
                ("40_disks", {"width": 10, "rows": 4, "cols": 10}, 4.0),
                ("400_disks", {"width": 40, "rows": 10, "cols": 40}, 0.5),
            ):
                body = {
                    "base": {
                        **base("modern", duration, scene),
                        "drive": {"shear_speed_d_per_s": 5000},
                    },
                    "vary": {"drive.overburden": [2000, 15000, 40000]},
                }
                tables, wall = run_sweeps(client, [(label, body)])
                cells[label] = {"duration_s": duration, "wall_s": wall, **tables}
                print(f"{label}: {wall:.1f} s", flush=True)
            doc["larger_cells"] = cells
    doc["thesis_table1"] = thesis_table("thesis-table1")
    doc["thesis_table2"] = thesis_table("thesis-table2")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
