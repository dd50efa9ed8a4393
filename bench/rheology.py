"""The inertial-number rheology of the plane-shear cell: mu(I) and Phi(I) for frictional
(mu_p = 0.4) and frictionless disks of +-20 % sizes, with confidence intervals and linear fits,
beside the published 2-D plane-shear law of da Cruz et al. (2005).

    python -m bench.rheology [--out bench/results] [--strain 40] [--min-duration 1] [--workers 2]
        [--restitution 0.7] [--k-tangential K] [--k-load K1] [--contact-law walton_braun]
        [--frictions 0.4 0] [--speeds 300 500 ...] [--name rheology] [--prepared | --from-packing]

Each point is one run of a cell 16 d wide with 24 rows of disks under 2 kPa (P d = 2 N/m, so
K1 / (P d) = 22500: rigid grains), sheared at one speed, dt = 2.5e-7 s, for `strain` (u t / H,
H the gap) or `min_duration` seconds, whichever is longer, in twenty intervals of which the
first five are left out; the mean of the other fifteen is the point and their standard error
times Student's t (95 %) its interval. The fits are weighted least squares mu = mu_min + b I
and Phi = Phi_max - a I over I <= 0.2 (the range where da Cruz et al. find the linear laws),
with 95 % intervals of the parameters. The published coefficients are also given on their
own definition of I (gamma_dot sqrt(m / P), m the grain's mass: I_dC = sqrt(pi / 4) I here).
The thesis's own cell (nine smooth disks, W = 4, 5000 d/s, 2 kPa), measured with a 1 d
exclusion, is drawn beside the frictionless curve. Writes rheology.json and rheology.png.
With --from-packing every point starts instead from one prepared packing of its friction
(`prepare`: the cell sheared from the lattice, then each point with one interval of warm-up
and the same fifteen after it); --prepared runs each point both ways, side by side.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from bench.output import save_figure
from snoflo.solver.summary import mean_error_ci95, t95

SPEEDS_D_PER_S = (300, 500, 800, 1200, 1700, 2500, 3500, 5000, 7000, 10000)
FRICTIONS = (0.4, 0.0)
GAP_D = 22.0  # the gap a 24-row cell settles to under 2 kPa, for the strain only [d]
INTERVALS, WARMUP = 20, 5
I_FIT_MAX = 0.2
#: I on da Cruz et al.'s definition, gamma_dot sqrt(m / P), per unit of ours, gamma_dot d
#: sqrt(rho / P) with rho the areal density: m = rho pi d^2 / 4
I_DACRUZ_PER_I = math.sqrt(math.pi / 4)
#: da Cruz, Emam, Prochnow, Roux & Chevoir, Phys. Rev. E 72, 021309 (2005), arXiv
#: cond-mat/0503682, Eqs. (13)-(14), on their I: "mu*_min ~ 0.22 and b ~ 1.0" (any mu != 0),
#: "nu_max ~ 0.81 and a ~ 0.3 (for mu = 0.4)", frictionless "mu*_min ~ 0.11"; the linear
#: laws "tend to saturate for I >= 0.2"
PUBLISHED = {"0.4": {"mu_min": 0.22, "b": 1.0, "phi_max": 0.81, "a": 0.3},
             "0.0": {"mu_min": 0.11}}  # fmt: skip
#: what a result records of the published laws
PUBLISHED_RECORD = {"source": "da Cruz et al., Phys. Rev. E 72, 021309 (2005), Eqs. 13-14",
                    "i_definition": "gamma_dot sqrt(m / P)", "i_da_cruz_per_i": I_DACRUZ_PER_I,
                    "values": PUBLISHED}  # fmt: skip
QUANTITIES = ("inertial_number", "friction_coefficient", "solid_fraction",
              "coordination_number", "sliding_fraction")  # fmt: skip


def cell(friction: float, speed: float, strain: float, min_duration: float,
         particles: dict | None = None, contact_law: str = "walton_braun") -> dict:  # fmt: skip
    """A point's config: `particles` overrides the restitution 0.7 and k_t (and K1)."""
    particles = {"restitution": 0.7, "k_tangential": None, **(particles or {})}
    duration = max(strain * GAP_D / speed, min_duration)
    interval = round(duration / INTERVALS, 6)
    return {
        "scene": {"width": 16, "rows": 24, "cols": 13, "polydispersity": 0.2},
        "particles": {"friction": friction, **particles},
        "drive": {"shear_speed_d_per_s": speed, "overburden": 2000},
        "numerics": {"dt": 2.5e-7, "contact_law": contact_law},
        "run": {"duration": INTERVALS * interval, "interval": interval,
                "warmup_intervals": WARMUP, "rheology": True},
    }  # fmt: skip


def thesis_cell() -> dict:
    return {
        "drive": {"shear_speed_d_per_s": 5000, "overburden": 2000},
        "run": {"duration": 1.0, "interval": 0.1, "warmup_intervals": 2, "rheology": True,
                "wall_exclusion_d": 1.0},
    }  # fmt: skip


def point(data: dict, directory: str | None = None) -> dict:
    """The mean and 95 % interval of each quantity over the intervals after warm-up, and each
    interval's value (`series`). A point started from another run's checkpoint
    (run.start_from) runs into `directory`, as the service would run it."""
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    import time

    from snoflo.solver import RunConfig, run_config

    config = RunConfig.model_validate(data)
    started = time.perf_counter()
    if config.run.start_from is None:
        rows = [iv["measurements"] for iv in run_config(config)]
    else:
        from snoflo.storage.results import read_results
        from snoflo.storage.runner import run_to_directory

        assert directory is not None, "a started point runs into a directory"
        run_to_directory(config, Path(directory))
        rows = read_results(Path(directory))["intervals"]
    wall = time.perf_counter() - started
    kept = rows[config.run.warmup_intervals :]
    return {"config": data, "wall_s": wall, "intervals": len(kept),
            "series": {q: [r[q] for r in rows] for q in QUANTITIES},
            "batches": batch_checks(kept, QUANTITIES), **summary(kept, QUANTITIES)}  # fmt: skip


def summary(rows: list[dict], quantities) -> dict:
    """{quantity: {mean, ci95}} over the interval rows `rows`: the mean of the finite values
    and its 95 % interval (their standard error times Student's t)."""
    out = {}
    for q in quantities:
        mean, _, ci = mean_error_ci95([r[q] for r in rows])
        out[q] = {"mean": mean, "ci95": ci}
    return out


def batch_checks(rows: list[dict], quantities) -> dict:
    """{quantity: {lag1, halves}} over the interval rows `rows`: the correlation of each
    interval's value with the next one's (near 0: the intervals are independent batches, so
    their standard error is the mean's), and the means of the first and second half (equal
    within the interval: no drift left after warm-up)."""
    out = {}
    for q in quantities:
        v = [r[q] for r in rows if math.isfinite(r[q])]
        n = len(v)
        if n < 4:
            out[q] = {"lag1": math.nan, "halves": [math.nan, math.nan]}
            continue
        mean = sum(v) / n
        dev = [x - mean for x in v]
        var = sum(x * x for x in dev)
        lag1 = sum(a * b for a, b in zip(dev[:-1], dev[1:], strict=True)) / var if var else math.nan
        half = n // 2
        out[q] = {"lag1": lag1, "halves": [sum(v[:half]) / half, sum(v[half:]) / (n - half)]}
    return out


#: the prepared packing of `--prepared`: the cell sheared at PREPARE_SPEED [d/s] for
#: PREPARE_S [s] (a strain of about 25) from the lattice, checkpointed at its end; each point
#: then starts from it and leaves PREPARED_WARMUP interval(s) out instead of WARMUP
PREPARE_SPEED, PREPARE_S, PREPARED_WARMUP = 2500, 0.2, 1


def prepare(friction: float, contact_law: str, particles: dict, directory: str) -> dict:
    """Run the packing every prepared point of `friction` starts from into `directory`;
    its wall time [s] and where the points start (run.start_from)."""
    import time

    from snoflo.solver import RunConfig
    from snoflo.storage.runner import run_to_directory

    data = cell(friction, PREPARE_SPEED, 0.0, PREPARE_S, particles, contact_law)
    data["run"].update(duration=PREPARE_S, interval=PREPARE_S / 2, warmup_intervals=0)
    started = time.perf_counter()
    run_to_directory(RunConfig.model_validate(data), Path(directory))
    return {"config": data, "wall_s": time.perf_counter() - started,
            "start_from": {"run": directory, "time": PREPARE_S}}  # fmt: skip


def prepared_cell(lattice: dict, start_from: dict) -> dict:
    """A point's config `lattice` started from the prepared packing instead: the same
    intervals after warm-up, PREPARED_WARMUP before them."""
    data = json.loads(json.dumps(lattice))
    run = data["run"]
    kept = INTERVALS - WARMUP
    run.update(duration=round((kept + PREPARED_WARMUP) * run["interval"], 9),
               warmup_intervals=PREPARED_WARMUP, start_from=start_from)  # fmt: skip
    return data


def _point_in(args: tuple[dict, str | None]) -> dict:
    return point(*args)


def prepared_comparison(jobs: list[dict], friction: float, contact_law: str, particles: dict,
                        workers: int, folder: Path) -> dict:  # fmt: skip
    """The points of `jobs` (one friction) from the lattice and from one prepared packing,
    side by side: their values and the wall time each took."""
    prep = prepare(friction, contact_law, particles, str(folder / "packing"))
    started = [prepared_cell(j, prep["start_from"]) for j in jobs]
    tasks = [(j, None) for j in jobs] + [(j, str(folder / f"point{k}")) for k, j in
                                         enumerate(started)]  # fmt: skip
    with ProcessPoolExecutor(workers) as pool:
        done = list(pool.map(_point_in, tasks))
    rows = []
    for lattice, ready in zip(done[: len(jobs)], done[len(jobs) :], strict=True):
        rows.append({
            "speed_d_per_s": lattice["config"]["drive"]["shear_speed_d_per_s"],
            "lattice": lattice, "prepared": ready,
            "prepared_wall_per_lattice": ready["wall_s"] / lattice["wall_s"],
        })  # fmt: skip
    return {"friction": friction, "packing": prep, "points": rows}


def linear_fit(x, y, err) -> dict:
    """Weighted least squares y = c0 + c1 x; parameters with 95 % intervals."""
    import numpy as np

    x, y, err = map(np.asarray, (x, y, err))
    w = 1.0 / np.maximum(err, 1e-12) ** 2
    a = np.vstack([np.ones_like(x), x]).T
    cov = np.linalg.inv(a.T @ (a * w[:, None]))
    c = cov @ (a.T @ (w * y))
    dof = max(len(x) - 2, 1)
    chi2 = float(np.sum(w * (y - a @ c) ** 2)) / dof
    scale = math.sqrt(max(chi2, 1.0))  # intervals widened by the scatter when it is larger
    se = np.sqrt(np.diag(cov)) * scale * t95(dof)
    return {"intercept": float(c[0]), "slope": float(c[1]), "intercept_ci95": float(se[0]),
            "slope_ci95": float(se[1]), "reduced_chi2": chi2}  # fmt: skip


def fits(points: list[dict]) -> dict:
    usable = [p for p in points if p["inertial_number"]["mean"] <= I_FIT_MAX]
    if len(usable) < 3:  # too few points in the range for a line and its scatter
        names = ("mu_min", "mu_min_ci95", "b", "b_ci95", "phi_max", "phi_max_ci95", "a", "a_ci95")
        return {**dict.fromkeys(names, math.nan), "points_fitted": len(usable)}
    x = [p["inertial_number"]["mean"] for p in usable]
    mu = linear_fit(x, [p["friction_coefficient"]["mean"] for p in usable],
                    [p["friction_coefficient"]["ci95"] / 2 for p in usable])  # fmt: skip
    phi = linear_fit(x, [p["solid_fraction"]["mean"] for p in usable],
                     [p["solid_fraction"]["ci95"] / 2 for p in usable])  # fmt: skip
    return {"mu_min": mu["intercept"], "mu_min_ci95": mu["intercept_ci95"], "b": mu["slope"],
            "b_ci95": mu["slope_ci95"], "phi_max": phi["intercept"],
            "phi_max_ci95": phi["intercept_ci95"], "a": -phi["slope"],
            "a_ci95": phi["slope_ci95"], "points_fitted": len(usable),
            "on_da_cruz_I": {"b": mu["slope"] / I_DACRUZ_PER_I,
                             "b_ci95": mu["slope_ci95"] / I_DACRUZ_PER_I,
                             "a": -phi["slope"] / I_DACRUZ_PER_I,
                             "a_ci95": phi["slope_ci95"] / I_DACRUZ_PER_I}}  # fmt: skip


def beside_published(points: list[dict], friction: str) -> None:
    """Adds to each point in the linear range the published law's mu and Phi at its I
    (converted to their definition), where the law is given for this friction."""
    pub = PUBLISHED.get(friction, {})
    if "b" not in pub:
        return
    for p in points:
        i_dc = I_DACRUZ_PER_I * p["inertial_number"]["mean"]
        if i_dc <= I_FIT_MAX:
            p["published"] = {"mu": pub["mu_min"] + pub["b"] * i_dc,
                              "solid_fraction": pub["phi_max"] - pub["a"] * i_dc}  # fmt: skip


def published_lines(ax_mu, ax_phi, friction: str, grid) -> None:
    """da Cruz et al.'s laws for `friction` over our I values `grid`, where they give one
    (Phi's on `ax_phi` unless it is None)."""
    pub = PUBLISHED.get(friction)
    if pub is None:
        return
    i_dc = I_DACRUZ_PER_I * grid
    label = f"da Cruz et al. 2005, mu_p = {friction}"
    ax_mu.plot(grid, pub["mu_min"] + pub.get("b", 0.0) * i_dc, ":", lw=1.5, color="k",
               label=label + (" (mu_min only)" if "b" not in pub else ""))  # fmt: skip
    if "phi_max" in pub and ax_phi is not None:
        ax_phi.plot(grid, pub["phi_max"] - pub["a"] * i_dc, ":", lw=1.5, color="k", label=label)


def label_axes(ax_mu, ax_phi) -> None:
    """The axes of a mu(I) and Phi(I) chart: I on a log scale, names, legends."""
    for ax, label in ((ax_mu, "mu = -sigma_xy / sigma_yy"), (ax_phi, "solid fraction")):
        ax.set_xscale("log")
        ax.set_xlabel("I = shear rate d sqrt(rho / P)")
        ax.set_ylabel(label)
        ax.legend(fontsize=7)


def run_length_options(parser: argparse.ArgumentParser) -> None:
    """The options every rheology benchmark shares: where to write, and how long a point is."""
    parser.add_argument("--out", default="bench/results")
    parser.add_argument("--strain", type=float, default=40.0)
    parser.add_argument("--min-duration", type=float, default=1.0, help="[s] per point")


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (ax_mu, ax_phi) = plt.subplots(1, 2, figsize=(10, 4))
    for friction, series in doc["series"].items():
        pts = series["points"]
        x = [p["inertial_number"]["mean"] for p in pts]
        xe = [p["inertial_number"]["ci95"] for p in pts]
        for ax, q in ((ax_mu, "friction_coefficient"), (ax_phi, "solid_fraction")):
            ax.errorbar(x, [p[q]["mean"] for p in pts], xerr=xe,
                        yerr=[p[q]["ci95"] for p in pts], fmt="o", capsize=3,
                        label=f"mu_p = {friction}")  # fmt: skip
        f = series["fit"]
        grid = np.linspace(0, 0.2, 50)
        ax_mu.plot(grid, f["mu_min"] + f["b"] * grid, "--", lw=1, color="grey")
        ax_phi.plot(grid, f["phi_max"] - f["a"] * grid, "--", lw=1, color="grey")
        published_lines(ax_mu, ax_phi, friction, grid)
    th = doc["thesis_cell"]
    ax_mu.errorbar([th["inertial_number"]["mean"]], [th["friction_coefficient"]["mean"]],
                   xerr=[th["inertial_number"]["ci95"]], yerr=[th["friction_coefficient"]["ci95"]],
                   fmt="s", color="k", label="thesis cell (9 disks)")  # fmt: skip
    label_axes(ax_mu, ax_phi)
    start = "from a prepared packing" if doc.get("start") == "prepared packing" else "from lattice"
    fig.suptitle(f"Plane shear, +-20 % disks, 2 kPa, {doc.get('contact_law', 'walton_braun')}, "
                 f"central layer (5 d from each wall), {start}")  # fmt: skip
    save_figure(fig, path)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    run_length_options(parser)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--restitution", type=float, default=0.7)
    parser.add_argument("--k-tangential", type=float, default=None, help="[N/m], default 2/7 K1")
    parser.add_argument("--k-load", type=float, default=None, help="K1 [N/m], default 45000")
    parser.add_argument("--contact-law", default="walton_braun",
                        help="numerics.contact_law of every point")  # fmt: skip
    parser.add_argument("--frictions", type=float, nargs="+", default=FRICTIONS)
    parser.add_argument("--speeds", type=float, nargs="+", default=SPEEDS_D_PER_S, help="[d/s]")
    parser.add_argument("--name", default="rheology", help="stem of the JSON and PNG files")
    parser.add_argument("--prepared", action="store_true",
                        help="each point from the lattice and from one prepared packing, side "
                        "by side (writes NAME_prepared.json)")  # fmt: skip
    parser.add_argument("--from-packing", action="store_true",
                        help="every point started from one prepared packing of its friction "
                        "(as --prepared's), not from the lattice")  # fmt: skip
    args = parser.parse_args(argv)
    speeds = args.speeds
    particles = {"restitution": args.restitution, "k_tangential": args.k_tangential}
    if args.k_load is not None:
        particles["k_load"] = args.k_load
    jobs = [cell(f, s, args.strain, args.min_duration, particles, args.contact_law)
            for f in args.frictions for s in speeds]  # fmt: skip
    if args.prepared:
        _main_prepared(args, jobs, particles)
        return
    import tempfile

    packings: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="snoflo-rheology-") as folder:
        tasks: list[tuple[dict, str | None]] = [(j, None) for j in jobs]
        if args.from_packing:
            for f in args.frictions:
                packings[str(f)] = prepare(f, args.contact_law, particles, f"{folder}/packing-{f}")
            tasks = [(prepared_cell(j, packings[str(j["particles"]["friction"])]["start_from"]),
                      f"{folder}/point{k}") for k, j in enumerate(jobs)]  # fmt: skip
        with ProcessPoolExecutor(args.workers) as pool:
            done = list(pool.map(_point_in, [*tasks, (thesis_cell(), None)]))
    series = {}
    for k, friction in enumerate(args.frictions):
        pts = done[k * len(speeds) : (k + 1) * len(speeds)]
        beside_published(pts, str(friction))
        series[str(friction)] = {"points": pts, "fit": fits(pts)}
        for p in pts:
            mu, inertial = p["friction_coefficient"], p["inertial_number"]["mean"]
            print(f"mu_p {friction}  {p['config']['drive']['shear_speed_d_per_s']:6} d/s  "
                  f"I {inertial:.3g}  mu {mu['mean']:.3f} +- {mu['ci95']:.3f}  Phi "
                  f"{p['solid_fraction']['mean']:.3f}  ({p['wall_s']:.0f} s)")  # fmt: skip
        print("fit", json.dumps(series[str(friction)]["fit"]))
    doc = {"benchmark": "rheology", "strain": args.strain, "min_duration_s": args.min_duration,
           "restitution": args.restitution, "k_tangential": args.k_tangential,
           "k_load": args.k_load,
           "contact_law": args.contact_law,
           "start": "prepared packing" if args.from_packing else "lattice",
           "packings": packings, "series": series, "thesis_cell": done[-1],
           "published": PUBLISHED_RECORD}  # fmt: skip
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{args.name}.json").write_text(json.dumps(doc, indent=2))
    chart(doc, out / f"{args.name}.png")


def _main_prepared(args, jobs: list[dict], particles: dict) -> None:
    import tempfile

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    series = {}
    with tempfile.TemporaryDirectory(prefix="snoflo-prepared-") as folder:
        for k, friction in enumerate(args.frictions):
            part = jobs[k * len(args.speeds) : (k + 1) * len(args.speeds)]
            where = Path(folder) / str(k)
            where.mkdir()
            series[str(friction)] = prepared_comparison(part, friction, args.contact_law,
                                                        particles, args.workers, where)  # fmt: skip
            for row in series[str(friction)]["points"]:
                a, b = row["lattice"], row["prepared"]
                print(f"mu_p {friction}  {row['speed_d_per_s']:6} d/s  mu "
                      f"{a['friction_coefficient']['mean']:.3f} / "
                      f"{b['friction_coefficient']['mean']:.3f}  Phi "
                      f"{a['solid_fraction']['mean']:.3f} / {b['solid_fraction']['mean']:.3f}  "
                      f"wall {a['wall_s']:.0f} / {b['wall_s']:.0f} s")  # fmt: skip
    doc = {"benchmark": "rheology_prepared", "strain": args.strain,
           "min_duration_s": args.min_duration, "contact_law": args.contact_law,
           "prepare": {"speed_d_per_s": PREPARE_SPEED, "duration_s": PREPARE_S,
                       "prepared_warmup_intervals": PREPARED_WARMUP,
                       "lattice_warmup_intervals": WARMUP},
           "series": series}  # fmt: skip
    (out / f"{args.name}_prepared.json").write_text(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
