"""`snoflo demo`: the thesis's table 1 through the service, beside the thesis's values.

Starts the service on the embedded default (SQLite registry, local worker processes, no
external server), submits the table-1 sweep over HTTP (5000 d/s, the twelve overburdens from
2 to 40 kPa, 1 s each in two half-second intervals, the thesis program's own law and
integrator with K1/K2 = 0.45), shows its progress, prints the table beside the thesis's and
writes PNG plots with error bars.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from snoflo.solver.config import RunConfig

from .client import Client
from .progress import SweepProgress, compile_notice, kernels_ready
from .thesis import QUANTITIES, thesis_table, thesis_value

MODES: dict[str, dict[str, dict[str, Any]]] = {
    "faithful": {
        "numerics": {"integrator": "snoflo1988", "contact_law": "snoflo1988"},
        "particles": {"k_unload": 45000 / 0.45},
    },
    "modern": {
        "numerics": {"integrator": "verlet", "contact_law": "walton_braun"},
        "particles": {"restitution": 0.7},
    },
}


def sweep_request(mode: str, duration: float, overburdens: list[float]) -> dict:
    base = {k: dict(v) for k, v in MODES[mode].items()}
    base["drive"] = {"shear_speed_d_per_s": 5000}
    base["run"] = {"duration": duration, "interval": duration / 2}
    return {"base": base, "vary": {"drive.overburden": overburdens}}


def follow(client: Client, sweep_id: str, compiling_since: float | None = None) -> dict:
    """Poll the sweep until every run has ended, its progress on stderr (and, if the workers
    were compiling kernels since `compiling_since`, when they are done)."""
    bar = SweepProgress()
    try:
        while True:
            sweep = client.get(f"/sweeps/{sweep_id}")
            counts = sweep["counts"]
            if compiling_since is not None and sweep["progress"] > 0:
                bar.bar.clear()
                kernels_ready(compiling_since)
                compiling_since = None
            bar(sweep["progress"], counts)
            if not counts.get("queued") and not counts.get("running"):
                return sweep
            time.sleep(0.5)
    finally:
        bar.close()


def comparison(rows: list[dict], thesis: list[dict]) -> str:
    """Our table beside the thesis's, one line per overburden."""
    by_p = {r["overburden_pa"]: r for r in thesis}
    head = f"{'P [kPa]':>8} " + " ".join(f"{label:>27}" for _, label in QUANTITIES)
    lines = [head, " " * 9 + " ".join(f"{'ours':>14} {'thesis':>12}" for _ in QUANTITIES)]
    for r in rows:
        p = r["drive.overburden"]
        cells = []
        for q, _ in QUANTITIES:
            m, e = r[q]["mean"], r[q]["uncertainty"]
            ours = f"{m:.3f}±{e:.3f}" if m is not None and e is not None else "-"
            tm, _ = thesis_value(by_p.get(p, {}), q)
            cells.append(f"{ours:>14} {tm:>12.3f}")
        lines.append(f"{p / 1000:>8.3g} " + " ".join(cells))
    return "\n".join(lines)


def plot(rows: list[dict], thesis: list[dict], out: Path, mode: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    p_ours = [r["drive.overburden"] / 1000 for r in rows]
    p_thesis = [t["overburden_pa"] / 1000 for t in thesis]
    for q, label in QUANTITIES:
        fig, ax = plt.subplots(figsize=(5.5, 4))
        mean = [r[q]["mean"] if r[q]["mean"] is not None else math.nan for r in rows]
        err = [r[q]["uncertainty"] if r[q]["uncertainty"] is not None else 0 for r in rows]
        ax.errorbar(p_ours, mean, yerr=err, fmt="o-", capsize=3, label=f"SNOFLO ({mode})")
        tv = [thesis_value(t, q) for t in thesis]
        ax.errorbar(
            p_thesis,
            [v[0] for v in tv],
            yerr=[v[1] for v in tv],
            fmt="s--",
            capsize=3,
            color="grey",
            label="thesis (1988)",
        )
        ax.set_xlabel("overburden [kPa]")
        ax.set_ylabel(label)
        ax.set_title(f"{label} at 5000 d/s")
        ax.legend()
        fig.tight_layout()
        path = out / f"table1_{q}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def run_demo(out: Path, data: Path | None, workers: int | None, duration: float, mode: str) -> int:
    from .server import Service, free_port
    from .settings import Settings

    out.mkdir(parents=True, exist_ok=True)
    data = data or Path(tempfile.mkdtemp(prefix="snoflo-demo-"))
    settings = Settings(data_dir=data)
    if workers:
        settings = settings.model_copy(update={"workers": workers})
    thesis = thesis_table("thesis-table1")
    service = Service(settings, port=free_port())
    print(f"service on {service.url}, data in {data}", file=sys.stderr)
    started = time.perf_counter()
    service.start()
    try:
        client = Client(service.url)
        request = sweep_request(mode, duration, [t["overburden_pa"] for t in thesis])
        sweep = client.post("/sweeps", request)
        print(f"table-1 sweep {sweep['id']}: {len(sweep['runs'])} runs", file=sys.stderr)
        base = RunConfig.model_validate(request["base"])
        final = follow(client, sweep["id"], compile_notice(base))
        table = client.get(f"/sweeps/{sweep['id']}/table")
        markdown = client.get(f"/sweeps/{sweep['id']}/table?format=markdown", raw=True)
    finally:
        service.stop()
    wall = time.perf_counter() - started
    rows = table["rows"]
    print(comparison(rows, thesis))
    (out / "table1.md").write_text(markdown)
    for path in plot(rows, thesis, out, mode):
        print(f"wrote {path}", file=sys.stderr)
    print(f"{len(rows)} runs in {wall:.1f} s wall ({final['counts']})", file=sys.stderr)
    return 0 if final["counts"].get("completed", 0) == len(rows) else 1
