"""A run's summary: per-interval rows, their mean after warm-up, and an honest uncertainty.

The uncertainty is the standard error of the interval means (batch means, one batch per
averaging interval): s / sqrt(n) with the sample standard deviation s; it needs two or more
intervals and is NaN otherwise. Intervals are long against the flow's correlation time
(thousands of collisions), which is what makes them independent batches.
"""

from __future__ import annotations

import csv
import io
import json
import math

from .outputs import MEASUREMENTS, names_in

#: Student's t for a two-sided 95 % interval, by degrees of freedom (standard tables)
T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
       9: 2.262, 10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131}  # fmt: skip


def t95(dof: int) -> float:
    """Student's t, 95 % two-sided; past the table the Cornish-Fisher series (< 2e-3)."""
    if dof in T95:
        return T95[dof]
    z = 1.959964
    return z + (z**3 + z) / (4 * dof) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * dof**2)


def mean_and_error(values: list[float]) -> tuple[float, float]:
    """Mean and standard error of the finite values (NaN where undefined)."""
    xs = [v for v in values if v is not None and math.isfinite(v)]
    if not xs:
        return math.nan, math.nan
    mean = sum(xs) / len(xs)
    if len(xs) < 2:
        return mean, math.nan
    var = sum((x - mean) ** 2 for x in xs) / (len(xs) - 1)
    return mean, math.sqrt(var / len(xs))


def mean_error_ci95(values: list[float]) -> tuple[float, float, float]:
    """Mean, standard error and its Student-t 95 % half-width of the finite values (NaN
    where undefined)."""
    mean, err = mean_and_error(values)
    n = sum(1 for v in values if v is not None and math.isfinite(v))
    return mean, err, t95(n - 1) * err if n > 1 else math.nan


def summarize(
    config: dict, intervals: list[dict], warmup: int = 0, status: str = "completed"
) -> dict:
    """The summary document: config, interval rows, mean and uncertainty per measurement."""
    used = intervals[warmup:]
    mean, err = {}, {}
    for name in names_in(intervals[0]) if intervals else MEASUREMENTS:
        # rows of older versions lack the measurements added since: undefined there
        mean[name], err[name] = mean_and_error([row.get(name, math.nan) for row in used])
    return {
        "config": config,
        "status": status,
        "method": method_used(intervals),
        "intervals": intervals,
        "warmup_intervals": warmup,
        "mean": mean,
        "uncertainty": err,
    }


def method_used(intervals: list[dict]) -> str:
    """The method that computed the rows: 'soft', 'event_driven', or 'event_driven, then
    soft' where numerics.method = 'auto' handed over (rows without the measurement are the
    soft method's)."""
    shares = [row.get("event_driven_fraction", 0.0) for row in intervals]
    if shares and all(share == 1.0 for share in shares):
        return "event_driven"
    if any(share > 0.0 for share in shares):
        return "event_driven, then soft"
    return "soft"


def _clean(x):
    """JSON has no NaN: undefined values become null."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_clean(v) for v in x]
    return x


def to_json(summary: dict) -> str:
    """Strict JSON (NaN written as null)."""
    return json.dumps(_clean(summary), indent=2)


def to_csv(summary: dict) -> str:
    """One row per interval, then the mean and the uncertainty rows."""
    buf = io.StringIO()
    names = list(summary["mean"])
    cols = ["row", "t_start", "t_end", *names]
    out = csv.writer(buf)
    out.writerow(cols)
    for k, row in enumerate(summary["intervals"]):
        out.writerow([k, row["t_start"], row["t_end"], *(row.get(c, "") for c in names)])
    for label in ("mean", "uncertainty"):
        out.writerow([label, "", "", *(summary[label][c] for c in names)])
    return buf.getvalue()


def _fmt(x) -> str:
    if isinstance(x, int):
        return str(x)
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:.4g}"


def to_table(summary: dict) -> str:
    """A plain-text table: measurements down, intervals and mean +- uncertainty across."""
    rows = summary["intervals"]
    head = ["measurement", *(f"{r['t_start']:g}-{r['t_end']:g} s" for r in rows), "mean", "+-"]
    body = [
        [
            name,
            *(_fmt(r.get(name)) for r in rows),
            _fmt(summary["mean"][name]),
            _fmt(summary["uncertainty"][name]),
        ]
        for name in summary["mean"]
    ]
    widths = [max(len(str(line[c])) for line in [head, *body]) for c in range(len(head))]
    lines = [
        "  ".join(
            str(v).rjust(w) if c else str(v).ljust(w)
            for c, (v, w) in enumerate(zip(line, widths, strict=True))
        )
        for line in [head, *body]
    ]
    lines.insert(1, "-" * len(lines[0]))
    method = f"method: {summary['method']}\n" if "method" in summary else ""
    return f"status: {summary['status']}\n{method}{_step_line(summary)}" + "\n".join(lines)


def _step_line(summary: dict) -> str:
    """'time step: ...' with how it was chosen, or nothing where the summary has no step."""
    step = summary.get("time_step")
    if not step:
        return ""
    line = f"time step: {step['dt']:.4g} s"
    if "dt_over_tc" in step:
        line += f" (dt/t_c = {step['dt_over_tc']:.4g})"
    if step.get("auto"):
        line += (
            f", chosen by dt = 'auto': restitution error {step['restitution_error']:.2g} "
            f"within the tolerance {step['tolerance']:.2g}"
        )
    return line + "\n"
