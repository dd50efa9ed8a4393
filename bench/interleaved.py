"""This checkout against another one, bench.solver_speed and bench.scaling interleaved.

    python -m bench.interleaved --base DIR [--rounds 5] [--out bench/results]
        [--duration 1.0] [--no-lammps]

DIR is a checkout of another revision (e.g. `git worktree add DIR REV`); each round runs the
base's benchmarks from DIR, then this checkout's, so that both see the same machine state.
Writes interleaved.json: per scene, the median over rounds of each side and how much slower
this checkout is (thesis scene: wall seconds per simulated second; scaling: particle-steps
per second). The base is imported from DIR as it is laid out there, so it may be a revision
whose packages were still top-level (`solver`, not `snoflo.solver`).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def _import_path(checkout: Path) -> str:
    """PYTHONPATH that imports `checkout`'s own packages: its folders under the snoflo.* names
    through a tree of links (the installed names would otherwise find this checkout), and the
    checkout itself (its bench/, and the top-level packages of revisions before snoflo.*)."""
    tree = Path(tempfile.mkdtemp(prefix="snoflo-base-")) / "snoflo"
    tree.mkdir()
    for folder in ("solver", "storage", "service"):
        (tree / folder).symlink_to(checkout / folder)
    return f"{tree.parent}{os.pathsep}{checkout}"


def _run(checkout: Path, name: str, out: Path, extra: list[str]) -> dict:
    env = dict(os.environ)
    if checkout != HERE:
        env["PYTHONPATH"] = _import_path(checkout)
    subprocess.run([sys.executable, "-m", f"bench.{name}", "--out", str(out), *extra],
                   cwd=checkout, env=env, check=True, capture_output=True)  # fmt: skip
    return json.loads((out / f"{name}.json").read_text())


def _speed(doc: dict) -> dict:
    return {
        f"{r['mode']} {r['overburden_pa']} Pa": r["wall_per_simulated_s"] for r in doc["results"]
    }


def _scaling(doc: dict) -> dict:
    return {f"{r['disks']} disks {r['threads']} thread(s)": r["particle_steps_per_s"]
            for r in doc["results"]}  # fmt: skip


def _compare(base: list[dict], ours: list[dict], lower_is_better: bool) -> dict:
    out = {}
    for key in base[0]:
        b = statistics.median(r[key] for r in base)
        o = statistics.median(r[key] for r in ours)
        slower = o / b if lower_is_better else b / o
        out[key] = {"base": b, "this": o, "this_slower_percent": 100 * (slower - 1)}
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", required=True, help="checkout of the revision to compare with")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--duration", type=float, default=1.0, help="bench.solver_speed's runs")
    parser.add_argument("--no-lammps", action="store_true", help="skip the LAMMPS peer in both")
    args = parser.parse_args(argv)
    peers = ["--no-lammps"] if args.no_lammps else []
    speed_args = ["--duration", str(args.duration), *peers]
    base = Path(args.base).resolve()
    runs: dict[str, dict[str, list]] = {"base": {"speed": [], "scaling": []},
                                       "this": {"speed": [], "scaling": []}}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for side, checkout in (("base", base), ("this", HERE)):
                out = Path(tmp) / f"{side}-{k}"
                runs[side]["speed"].append(_speed(_run(checkout, "solver_speed", out, speed_args)))
                runs[side]["scaling"].append(
                    _scaling(_run(checkout, "scaling", out, ["--repeats", "5", *peers]))
                )
                print(f"round {k + 1}: {side} done", flush=True)
    doc = {
        "benchmark": "interleaved",
        "base": str(base),
        "base_revision": subprocess.run(
            ["git", "-C", str(base), "rev-parse", "HEAD"], capture_output=True, text=True
        ).stdout.strip(),  # fmt: skip
        "rounds": args.rounds,
        "thesis_scene_wall_per_simulated_s": _compare(
            runs["base"]["speed"], runs["this"]["speed"], lower_is_better=True
        ),
        "scaling_particle_steps_per_s": _compare(
            runs["base"]["scaling"], runs["this"]["scaling"], lower_is_better=False
        ),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "interleaved.json").write_text(json.dumps(doc, indent=2))
    for section in ("thesis_scene_wall_per_simulated_s", "scaling_particle_steps_per_s"):
        print(section)
        for key, row in doc[section].items():
            print(f"  {key:28s} base {row['base']:.4g}  this {row['this']:.4g}  "
                  f"this slower by {row['this_slower_percent']:+.1f} %")  # fmt: skip


if __name__ == "__main__":
    main()
