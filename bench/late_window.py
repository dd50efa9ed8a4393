"""SNOFLO beside LAMMPS early and late in a run, smooth and frictional, one core each.

    python -m bench.late_window [--out bench/results] [--cols 1000] [--late-ms 20]

The scaling cell (10 rows, 5000 d/s, 15 kPa) of `--cols` columns, smooth and with friction
(mu_p = 0.4), timed over the same steps in both codes: from step 1100 (the early window
bench.scaling and bench.friction_speed use) and from `--late-ms` on, when the cell has
compacted and its disks have mixed. LAMMPS (bench.lammps_peer) runs gran/hooke for smooth
disks and gran/hooke/history with friction, at skins of 0.3 d and 0.1 d (the faster is its
figure); LAMMPS sorts its atoms in space as it runs, SNOFLO keeps its disks' numbering. Each
code runs in a fresh process on one core, best of three stretches.

Writes late_window.json; needs the bench extra (LAMMPS).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .lammps_peer import WARM_STEPS
from .output import machine
from .scaling import cell, in_fresh_process

ROWS = 10
VARIANTS = {"smooth": 0.0, "friction": 0.4}
PAIRS = {"smooth": "gran/hooke", "friction": "gran/hooke/history"}
SKINS_D = (0.3, 0.1)


def ours(cols: int, friction: float, start_steps: int) -> dict:
    code = (
        "import json, sys\nfrom bench.scaling import measure\n"
        "extra = {'particles': {'friction': float(sys.argv[3])}}\n"
        f"print(json.dumps(measure({ROWS}, int(sys.argv[1]), int(sys.argv[1]), 3, extra, "
        "int(sys.argv[2]))))"
    )
    return in_fresh_process(code, 1, str(cols), str(start_steps), str(friction))


def peer(cols: int, friction: float, pair: str, skin: float, start_steps: int) -> dict:
    code = (
        "import json, sys\nfrom bench.lammps_peer import measure\n"
        "c = int(sys.argv[1])\n"
        f"print(json.dumps(measure({ROWS}, c, c, float(sys.argv[2]), 0.0, sys.argv[3], "
        "float(sys.argv[4]), 3, start_steps=int(sys.argv[5]))))"
    )
    return in_fresh_process(code, 1, str(cols), str(friction), pair, str(skin), str(start_steps))


def window_parser(description: str) -> argparse.ArgumentParser:
    """The options of a benchmark of the scaling cell early and late: --out, --cols and
    --late-ms."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--out", type=Path, default=Path("bench/results"))
    parser.add_argument("--cols", type=int, default=1000)
    parser.add_argument("--late-ms", type=float, default=20.0)
    return parser


def main(argv=None) -> None:
    args = window_parser(__doc__.splitlines()[0]).parse_args(argv)
    step = cell(ROWS, args.cols, args.cols).step
    windows = {"early": WARM_STEPS, "late": round(args.late_ms * 1e-3 / step)}
    rows = []
    for variant, friction in VARIANTS.items():
        for window, start in windows.items():
            mine = ours(args.cols, friction, start)
            peers = [peer(args.cols, friction, PAIRS[variant], s, start) for s in SKINS_D]
            best = max(peers, key=lambda r: r["particle_steps_per_s"])
            ratio = mine["particle_steps_per_s"] / best["particle_steps_per_s"]
            rows.append({"variant": variant, "window": window, "start_steps": start,
                         "snoflo": mine, "lammps": peers, "lammps_best_skin_d": best["skin_d"],
                         "ratio_to_lammps": ratio})  # fmt: skip
            print(f"{variant:8s} {window:5s} (step {start}): SNOFLO "
                  f"{mine['ns_per_particle_step']:.1f} ns, LAMMPS "
                  f"{best['ns_per_particle_step']:.1f} ns (skin {best['skin_d']} d): "
                  f"{ratio:.2f}x; overlaps per disk {mine['overlaps_per_disk']:.2f}",
                  flush=True)  # fmt: skip
    doc = {"benchmark": "late_window", "cell": f"{ROWS} rows x {args.cols}, 5000 d/s, 15 kPa",
           "late_ms": args.late_ms, **machine(), "results": rows}  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "late_window.json").write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
