"""Every interval value of the thesis scene (both modes, 2/15/40 kPa, 1 s), of a 10^4-disk
partitioned run and of one scene of each extra (friction, sizes, both with the rheology, in
either integrator; the linear dashpot; the event-driven method over all pairs and in cells,
and a hand-over), as exact hex floats: two revisions that must agree bit for bit write equal
files.

    python -m bench.fingerprint --out FILE          # this checkout
    python -m bench.fingerprint --compare A B       # the scenes and fields that differ

Run it in another checkout the same way (with PYTHONPATH=DIR for a revision whose packages
were still top-level); the JSON holds measurements and profiles per interval.
"""

from __future__ import annotations

import argparse
import json
import sys

MODES = {
    "modern": {"numerics": {"integrator": "verlet", "contact_law": "walton_braun"},
               "particles": {"restitution": 0.7}},
    "faithful": {"numerics": {"integrator": "snoflo1988", "contact_law": "snoflo1988"},
                 "particles": {"k_unload": 45000 / 0.45}},
}  # fmt: skip
PARTITIONED = {
    "scene": {"width": 100, "rows": 100, "cols": 100, "jitter": 0.02},
    "numerics": {"partitions": 2},
    "run": {"duration": 1e-3, "interval": 2.5e-4},
}
#: the extras, each on a small cell: name -> config data
EXTRAS = {
    "friction": {"particles": {"friction": 0.4}, "drive": {"overburden": 15000},
                 "run": {"duration": 0.05, "interval": 0.025}},
    "polydisperse": {"scene": {"polydispersity": 0.2}, "drive": {"overburden": 15000},
                     "run": {"duration": 0.05, "interval": 0.025}},
    "friction-polydisperse-cell": {
        "scene": {"width": 16, "rows": 12, "cols": 13, "polydispersity": 0.2},
        "particles": {"friction": 0.4, "restitution": 0.7},
        "drive": {"overburden": 2000, "shear_speed_d_per_s": 2500},
        "numerics": {"dt": 2.5e-7}, "run": {"duration": 0.01, "interval": 0.005}},
    "friction-faithful": {"particles": {"friction": 0.4},
                          "numerics": {"integrator": "snoflo1988", "contact_law": "snoflo1988"},
                          "run": {"duration": 0.05, "interval": 0.025}},
    "partitioned-friction": {**PARTITIONED, "particles": {"friction": 0.4},
                             "scene": {**PARTITIONED["scene"], "cols": 90, "polydispersity": 0.1}},
    "event-driven": {"drive": {"overburden": 2000, "shear_speed_d_per_s": 10000},
                     "numerics": {"method": "event_driven"},
                     "run": {"duration": 0.05, "interval": 0.025}},
    "event-driven-cells": {"scene": {"width": 12, "rows": 8, "cols": 11, "jitter": 0.02},
                           "drive": {"overburden": 2000, "shear_speed_d_per_s": 10000},
                           "numerics": {"method": "event_driven"},
                           "run": {"duration": 0.02, "interval": 0.01}},
    "dashpot-friction-polydisperse-cell": {
        "scene": {"width": 16, "rows": 12, "cols": 13, "polydispersity": 0.2},
        "particles": {"friction": 0.4, "restitution": 0.7},
        "drive": {"overburden": 2000, "shear_speed_d_per_s": 2500},
        "numerics": {"contact_law": "linear_dashpot", "dt": 2.5e-7},
        "run": {"duration": 0.01, "interval": 0.005}},
    "auto": {"drive": {"overburden": 2000, "shear_speed_d_per_s": 8500},
                      "numerics": {"method": "auto"}, "run": {"duration": 0.05, "interval": 0.025}},
}  # fmt: skip


def scenes():
    """(name, config data) of every scene fingerprinted."""
    for mode, base in MODES.items():
        for pressure in (2000, 15000, 40000):
            data = {k: dict(v) for k, v in base.items()}
            data["drive"] = {"overburden": pressure, "shear_speed_d_per_s": 5000}
            data["run"] = {"duration": 1.0, "interval": 0.25}
            yield f"{mode}-{pressure}", data
    yield "partitioned-1e4", PARTITIONED
    yield from EXTRAS.items()


def _exact(value):
    if isinstance(value, float):
        return value.hex()
    if hasattr(value, "tolist"):
        return [float(x).hex() for x in value.tolist()]
    return value


def fingerprint() -> dict:
    try:
        from snoflo.solver import RunConfig, run_config
    except ImportError:  # a revision before the snoflo.* names
        from solver import RunConfig, run_config  # type: ignore[no-redef]
    out = {}
    for name, data in scenes():
        rows = run_config(RunConfig.model_validate(data))
        out[name] = [{**{k: _exact(float(v) if hasattr(v, "dtype") and v.ndim == 0 else v)
                         for k, v in r["measurements"].items()},
                      **{f"profile_{k}": _exact(v) for k, v in r["profiles"].items()}}
                     for r in rows]  # fmt: skip
        print(name, "done", file=sys.stderr)
    return out


def compare(a: dict, b: dict) -> list[str]:
    """Lines naming each scene, interval and field that differ."""
    diffs = []
    for name in sorted(set(a) | set(b)):
        rows_a, rows_b = a.get(name, []), b.get(name, [])
        if len(rows_a) != len(rows_b):
            diffs.append(f"{name}: {len(rows_a)} against {len(rows_b)} intervals")
        for k, (ra, rb) in enumerate(zip(rows_a, rows_b, strict=False)):
            diffs += [f"{name} interval {k}: {f}" for f in sorted(ra) if ra[f] != rb.get(f)]
    return diffs


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="write this checkout's fingerprint here")
    parser.add_argument("--compare", nargs=2, metavar=("A", "B"))
    args = parser.parse_args(argv)
    if args.compare:
        a, b = (json.load(open(p)) for p in args.compare)
        diffs = compare(a, b)
        print("\n".join(diffs) if diffs else f"bit-identical: {', '.join(sorted(a))}")
        sys.exit(1 if diffs else 0)
    doc = fingerprint()
    with open(args.out or "fingerprint.json", "w") as f:
        json.dump(doc, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
