"""Plots of a run and of a sweep as SVG, drawn on the server (the web page has no plotting
library): a measurement against time, a profile across the gap, a quantity against the
varied parameter with error bars and the thesis's values beside."""

from __future__ import annotations

import io
import math
import re
import threading

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from snoflo.solver.outputs import axis_label

OURS, THESIS, SPREAD = "#1f5fa8", "#7a7a7a", "#c9d9ee"


def field_label(field: str) -> str:
    """A dotted config field with the unit its description ends with, e.g. 'drive.overburden
    [Pa]'."""
    from snoflo.solver.config import RunConfig

    section, _, name = field.partition(".")
    try:
        model = RunConfig.model_fields[section].annotation
        description = model.model_fields[name].description or ""  # type: ignore[union-attr]
    except (KeyError, AttributeError):
        return field
    unit = re.search(r"\[([^\]]+)\]\s*$", description)
    return f"{field} [{unit.group(1)}]" if unit and unit.group(1) != "-" else field


def _figure() -> tuple[Figure, Axes]:
    fig = Figure(figsize=(4.6, 3.2), layout="constrained")
    ax = fig.add_subplot()
    ax.grid(True, color="#e4e4e4", linewidth=0.6)
    return fig, ax


#: matplotlib does not promise thread safety, and the API's routes share a thread pool
DRAWING = threading.Lock()


def _svg(fig: Figure) -> bytes:
    buf = io.BytesIO()
    with DRAWING:
        fig.savefig(buf, format="svg", metadata={"Date": None})
    return buf.getvalue()


def _finite(values) -> list[float]:
    return [math.nan if v is None or not math.isfinite(v) else float(v) for v in values]


def _empty(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color=THESIS)


def interval_plot(summary: dict, quantity: str) -> bytes:
    """`quantity` of each completed interval against the interval's end time, the run's mean
    and its uncertainty as a band (warm-up intervals hollow, left out of the mean)."""
    fig, ax = _figure()
    intervals = summary["intervals"]
    ends = [iv["t_end"] for iv in intervals]
    values = _finite(iv[quantity] for iv in intervals)
    warm = summary.get("warmup_intervals", 0)
    if intervals:
        mean = summary["mean"].get(quantity)
        err = summary["uncertainty"].get(quantity)
        if mean is not None and math.isfinite(mean):
            ax.axhline(mean, color=OURS, linewidth=0.8, linestyle="--", label="mean")
            if err is not None and math.isfinite(err):
                ax.axhspan(mean - err, mean + err, color=SPREAD, alpha=0.6, linewidth=0)
        ax.plot(
            ends[warm:],
            values[warm:],
            "o-",
            color=OURS,
            markersize=4,
            label="interval",
            gid="intervals",
        )
        if warm:
            ax.plot(
                ends[:warm],
                values[:warm],
                "o",
                mfc="none",
                color=OURS,
                label="warm-up",
                gid="warmup",
            )
        ax.legend(fontsize=7, loc="best")
    else:
        _empty(ax, "no completed interval yet")
    ax.set_xlabel("end of interval [s]")
    ax.set_ylabel(axis_label(quantity))
    return _svg(fig)


def profile_plot(results: dict, name: str) -> bytes:
    """A y-profile across the gap: each interval's as a thin line, their mean thick."""
    fig, ax = _figure()
    y = results["profiles"].get("y_d")
    profiles = results["profiles"].get(name)
    if y is not None and profiles is not None and len(profiles):
        for k, row in enumerate(profiles):
            shade = 0.35 + 0.5 * (k + 1) / len(profiles)
            ax.plot(row, y, color=OURS, alpha=shade * 0.5, linewidth=0.7)
        ax.plot(profiles.mean(axis=0), y, color=OURS, linewidth=2, label="mean of intervals")
        # the bins run to the ceiling; show the gap up to the highest bin that holds a value
        held = np.flatnonzero(np.any(np.isfinite(profiles) & (profiles != 0), axis=0))
        if held.size:
            step = float(y[1] - y[0]) if len(y) > 1 else 0.5
            ax.set_ylim(0, float(y[held[-1]]) + step)
        ax.legend(fontsize=7, loc="best")
    else:
        _empty(ax, "no completed interval yet")
    ax.set_xlabel(axis_label(name, "profile"))
    ax.set_ylabel("height above the floor [d]")
    return _svg(fig)


def sweep_plot(
    rows: list[dict], varied: list[str], field: str, quantity: str, thesis: list | None
) -> bytes:
    """`quantity` (mean ± uncertainty per run) against the varied `field`, one series per
    combination of the other varied fields; `thesis`, if given, is one {quantity: {mean,
    uncertainty}} or None per row, drawn beside."""
    fig, ax = _figure()
    others = [v for v in varied if v != field]
    series: dict[tuple, list[dict]] = {}
    for r in rows:
        if isinstance(r[field], int | float) and not isinstance(r[field], bool):
            series.setdefault(tuple(r[o] for o in others), []).append(r)
    for k, (key, members) in enumerate(series.items()):
        members.sort(key=lambda r: r[field])
        ys = _finite(r[quantity]["mean"] for r in members)
        es = [
            0.0 if math.isnan(v) else v
            for v in _finite(r[quantity]["uncertainty"] for r in members)
        ]
        label = ", ".join(f"{o} = {v}" for o, v in zip(others, key, strict=True)) or "SNOFLO"
        gid = "ours" if len(series) == 1 else f"ours-{k}"
        bars = ax.errorbar([r[field] for r in members], ys, yerr=es, fmt="o-", capsize=3,
                           label=label)  # fmt: skip
        bars.lines[0].set_gid(gid)  # the data line: its markers are the points
    if not series:
        _empty(ax, f"{field} is not numeric")
    if thesis is not None:
        pairs = sorted(
            ((r[field], t) for r, t in zip(rows, thesis, strict=True) if t and quantity in t),
            key=lambda p: p[0],
        )
        if pairs:
            bars = ax.errorbar(
                [p[0] for p in pairs],
                [p[1][quantity]["mean"] for p in pairs],
                yerr=[p[1][quantity]["uncertainty"] for p in pairs],
                fmt="s--",
                capsize=3,
                color=THESIS,
                label="thesis (1988)",
            )
            bars.lines[0].set_gid("thesis")
    if series:
        ax.legend(fontsize=7, loc="best")
    ax.set_xlabel(field_label(field))
    ax.set_ylabel(axis_label(quantity))
    return _svg(fig)
