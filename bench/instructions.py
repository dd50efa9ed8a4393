"""Instructions per step of this checkout against another one, counted by valgrind.

    python -m bench.instructions --base DIR [--out bench/results]

Wall time on a shared machine drifts by tens of per cent between consecutive runs; the
number of instructions a step executes does not. Each scene runs its first WARM steps, then
`steps` more, once with `steps` and once with 2 `steps`, under `valgrind --tool=cachegrind`;
the difference of the two totals over `steps` is the count per step, free of start-up,
import and cache loading. Valgrind emulates a CPU of its own, so the kernels compile once
for it (a first, uncounted run). Instructions are a proxy: they leave out cache misses
and mispredicted branches, so they bound a change of speed rather than measure it.
Writes instructions.json.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from bench.interleaved import HERE, _import_path

WARM = 200
#: name: (scene section, steps counted); cells of bench.scaling at 15 kPa
SCENES = {
    "9 disks": ({"width": 4, "rows": 3, "cols": 3, "jitter": 0.02}, 2_000_000),
    "1000 disks": ({"width": 100, "rows": 10, "cols": 100, "jitter": 0.02}, 20_000),
}

CHILD = """
import json, sys
from snoflo.solver import RunConfig, Simulation
scene, steps = json.loads(sys.argv[1]), int(sys.argv[2])
config = RunConfig.model_validate({"scene": scene, "drive": {"overburden": 15000},
                                   "run": {"duration": 1.0, "interval": 1.0}})
sim = Simulation(config)
sim.advance_to({warm} * config.step)
sim.advance_to(({warm} + steps) * config.step)
assert int(sim.state.counters[0]["steps"]) + int(sim.state.counters[0]["jumps"]) > steps // 2
""".replace("{warm}", str(WARM))


def _count(env: dict, scene: dict, steps: int) -> int:
    """Instructions of one run of `steps` counted steps (valgrind's I refs)."""
    out = subprocess.run(
        ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null",
         sys.executable, "-c", CHILD, json.dumps(scene), str(steps)],
        env=env, capture_output=True, text=True, check=True, cwd="/tmp",
    )  # fmt: skip
    match = re.search(r"I\s+refs:\s+([\d,]+)", out.stderr)
    if match is None:
        raise RuntimeError(f"valgrind reported no count: {out.stderr[-500:]}")
    return int(match.group(1).replace(",", ""))


def per_step(checkout: Path) -> dict[str, float]:
    """Instructions per step of each scene for `checkout`."""
    env = {**os.environ, "PYTHONHASHSEED": "0", "NUMBA_NUM_THREADS": "1"}
    if checkout != HERE:
        env["PYTHONPATH"] = _import_path(checkout)
    out = {}
    for name, (scene, steps) in SCENES.items():
        _count(env, scene, 10)  # compiles for valgrind's CPU
        once, twice = _count(env, scene, steps), _count(env, scene, 2 * steps)
        out[name] = (twice - once) / steps
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", required=True, help="checkout of the revision to compare with")
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    if shutil.which("valgrind") is None:
        raise SystemExit("bench.instructions needs valgrind (apt install valgrind)")
    base = Path(args.base).resolve()
    counts = {"base": per_step(base), "this": per_step(HERE)}
    doc = {
        "benchmark": "instructions",
        "base": str(base),
        "instructions_per_step": {
            name: {
                "base": counts["base"][name],
                "this": counts["this"][name],
                "this_more_percent": 100 * (counts["this"][name] / counts["base"][name] - 1),
            }
            for name in SCENES
        },
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "instructions.json").write_text(json.dumps(doc, indent=2))
    for name, row in doc["instructions_per_step"].items():
        print(f"{name:12s} base {row['base']:.0f}  this {row['this']:.0f}  "
              f"({row['this_more_percent']:+.1f} %)")  # fmt: skip


if __name__ == "__main__":
    main()
