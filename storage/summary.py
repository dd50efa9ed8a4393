"""The summary document of a run directory (completed intervals only, with the status)."""

from __future__ import annotations

from pathlib import Path

from snoflo.solver.summary import summarize

from .results import read_results


def load_summary(run_dir: Path) -> dict:
    """{'config', 'status', 'intervals', 'mean', 'uncertainty', ...} of a run directory."""
    res = read_results(run_dir)
    meta = res["meta"]
    warmup = meta["config"]["run"].get("warmup_intervals", 0)
    warmup = min(warmup, max(len(res["intervals"]) - 1, 0))
    summary = summarize(meta["config"], res["intervals"], warmup, meta.get("status", "unknown"))
    summary["wall_time"] = meta.get("wall_time")
    # results files written before the step was recorded ran at numerics.dt
    summary["time_step"] = meta.get("time_step") or {"dt": meta["config"]["numerics"]["dt"]}
    if meta.get("handover"):
        summary["handover"] = meta["handover"]
    if meta.get("error"):
        summary["error"] = meta["error"]
    return summary
