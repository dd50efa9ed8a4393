"""What friction, rotation and size dispersity cost a step, on one core: particle-steps/s of
the scaling cells (10 rows, 5000 d/s, 15 kPa) at 10^3, 10^4 and 10^5 free disks, smooth
against frictional (mu_p = 0.4) against frictional and +-20 % polydisperse (which also
measures the central layer's rheology), interleaved in one process; then LAMMPS on the same
scenes in the same run (bench.lammps_peer: gran/hooke for smooth disks, gran/hooke/history
and granular's linear_history for friction, each at skins of 0.3 d and 0.1 d; the best is
the peer's figure), also on one core.

    python -m bench.friction_speed [--out bench/results] [--repeats 3] [--rounds 3] [--no-lammps]

The two codes alternate, each in a fresh process, `rounds` times; each entry keeps its best
round (other tenants of the machine only ever slow a run down) and lists all of them.

Writes friction_speed.json and friction_speed.png.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
from pathlib import Path

from bench.output import save_figure
from bench.rounds import keep_best

#: rows, cols, width; a polydisperse cell of the same width holds width / 1.2 columns
SIZES = [(10, 100, 100), (10, 1000, 1000), (10, 10000, 10000)]
VARIANTS = {
    "smooth": {},
    "friction": {"particles": {"friction": 0.4}},
    "friction + dispersity": {"particles": {"friction": 0.4}, "scene": {"polydispersity": 0.2}},
}
#: the LAMMPS pair styles run for each variant (bench.lammps_peer), and the skins [d]
PEER_PAIRS = {"smooth": ("gran/hooke",), "friction": ("gran/hooke/history", "granular"),
              "friction + dispersity": ("gran/hooke/history",)}  # fmt: skip
PEER_SKINS_D = (0.3, 0.1)
FIGURE = "particle_steps_per_s"


def _variant_fields(name: str) -> tuple[float, float]:
    extra = VARIANTS[name]
    return extra.get("particles", {}).get("friction", 0.0), extra.get("scene", {}).get(
        "polydispersity", 0.0
    )


def measure_all(repeats: int) -> list[dict]:
    """Every size and variant, in this process (its thread count)."""
    from bench.scaling import measure

    out = []
    for rows, cols, width in SIZES:
        for name, extra in VARIANTS.items():
            fitting = int(width / 1.2) if "scene" in extra else cols
            out.append({"variant": name, **measure(rows, fitting, width, repeats, extra)})
    return out


def peer_all(repeats: int) -> list[dict]:
    """LAMMPS on every size and variant, each pair style and skin, in this process."""
    from bench.lammps_peer import measure

    out = []
    for rows, cols, width in SIZES:
        for name in VARIANTS:
            friction, dispersity = _variant_fields(name)
            fitting = int(width / 1.2) if dispersity else cols
            for pair in PEER_PAIRS[name]:
                for skin in PEER_SKINS_D:
                    r = measure(rows, fitting, width, friction, dispersity, pair, skin, repeats)
                    out.append({"variant": name, **r})
    return out


def _one_core(function: str, repeats: int) -> list[dict]:
    from bench.scaling import in_fresh_process

    code = (
        f"import json, sys\nfrom bench.friction_speed import {function}\n"
        f"print(json.dumps({function}(int(sys.argv[1]))))"
    )
    return in_fresh_process(code, 1, str(repeats))


def best_peer(peer: list[dict], variant: str, disks: int) -> dict | None:
    rows = [r for r in peer if r["variant"] == variant and r["disks"] == disks]
    return max(rows, key=lambda r: r["particle_steps_per_s"]) if rows else None


def chart(results: list[dict], peer: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for k, name in enumerate(VARIANTS):
        rows = [r for r in results if r["variant"] == name]
        disks = [r["disks"] for r in rows]
        ax.plot(disks, [r["particle_steps_per_s"] for r in rows], "o-", color=f"C{k}",
                label=f"SNOFLO, {name}")  # fmt: skip
        best = [best_peer(peer, name, n) for n in disks]
        if all(best):
            ax.plot(disks, [b["particle_steps_per_s"] for b in best], "s--", color=f"C{k}",
                    label=f"LAMMPS, {name}")  # fmt: skip
    ax.set_xscale("log")
    ax.set_ylim(0, None)
    ax.set_xlabel("free disks N")
    ax.set_ylabel("particle-steps per second, 1 core")
    ax.set_title("The cost of friction and dispersity")
    ax.legend(fontsize=8)
    save_figure(fig, path)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=3, help="alternations of the two codes")
    parser.add_argument("--no-lammps", action="store_true", help="skip the LAMMPS peer")
    args = parser.parse_args(argv)
    if not args.no_lammps and importlib.util.find_spec("lammps") is None:
        parser.error("the LAMMPS peer needs the bench extra: pip install '.[bench]' "
                     "(or --no-lammps)")  # fmt: skip
    results: list[dict] = []
    peer: list[dict] = []
    for _ in range(args.rounds):  # the two codes alternate, so a slow spell hits both
        results = keep_best(results, _one_core("measure_all", args.repeats), FIGURE)
        if not args.no_lammps:
            peer = keep_best(peer, _one_core("peer_all", args.repeats), FIGURE)
    for r in results:
        line = (f"{r['disks']:7d} disks  {r['variant']:22s} {r['particle_steps_per_s']:.3g} "
                f"particle-steps/s  {r['bytes_per_disk']:.0f} B/disk")  # fmt: skip
        best = best_peer(peer, r["variant"], r["disks"])
        if best:
            r["lammps_best"] = {k: best[k] for k in ("pair", "skin_d", "particle_steps_per_s")}
            r["ratio_to_lammps"] = r["particle_steps_per_s"] / best["particle_steps_per_s"]
            line += (f"  LAMMPS {best['particle_steps_per_s']:.3g} ({best['pair']}, skin "
                     f"{best['skin_d']} d): {r['ratio_to_lammps']:.2f}x")  # fmt: skip
        print(line)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"benchmark": "friction_speed", "threads": 1, "repeats": args.repeats,
           "rounds": args.rounds,
           "results": results, "lammps": peer}  # fmt: skip
    (out / "friction_speed.json").write_text(json.dumps(doc, indent=2))
    chart(results, peer, out / "friction_speed.png")


if __name__ == "__main__":
    main()
