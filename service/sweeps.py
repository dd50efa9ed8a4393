"""Sweeps: a base config and dotted fields to vary, expanded into one run per combination;
and the thesis-style table of their results."""

from __future__ import annotations

import copy
import csv
import io
import itertools
import math

from snoflo.solver.config import RunConfig
from snoflo.solver.outputs import RHEOLOGY_MEASUREMENTS, TABLE_COLUMNS
from snoflo.solver.sections import one_line
from snoflo.solver.summary import mean_and_error
from snoflo.storage.summary import load_summary


def set_dotted(data: dict, path: str, value) -> None:
    """data['a']['b'] = value for path 'a.b'; the path must name a config field."""
    *parents, leaf = path.split(".")
    node = data
    for key in parents:
        if not isinstance(node.get(key), dict):
            raise ValueError(f"vary: {path!r} is not a config field (no section {key!r})")
        node = node[key]
    if leaf not in node:
        raise ValueError(f"vary: {path!r} is not a config field")
    node[leaf] = value


def expand(base: RunConfig, vary: dict[str, list]) -> list[tuple[dict, RunConfig]]:
    """One (setting, config) per combination of the varied values, in row-major order."""
    names = list(vary)
    base_data = base.model_dump(mode="json")
    out = []
    for values in itertools.product(*(vary[n] for n in names)):
        data = copy.deepcopy(base_data)
        setting = dict(zip(names, values, strict=True))
        for name, value in setting.items():
            set_dotted(data, name, value)
        if "drive.shear_speed_d_per_s" in setting:
            data["drive"]["shear_speed"] = None
        if "drive.shear_speed" in setting:
            data["drive"]["shear_speed_d_per_s"] = None
        if "particles.k_unload" in setting:
            data["particles"]["restitution"] = None
        if "particles.restitution" in setting:
            data["particles"]["k_unload"] = None
        try:
            config = RunConfig.model_validate(data)
        except ValueError as err:
            raise ValueError(
                f"vary: the combination {setting} is invalid: {one_line(err)}"
            ) from None
        # the setting as the config holds it: the values of the table and its plots
        held = config.model_dump(mode="json")
        out.append(({name: get_dotted(held, name) for name in setting}, config))
    return out


def get_dotted(data: dict, path: str):
    """data['a']['b'] for path 'a.b'."""
    for key in path.split("."):
        data = data[key]
    return data


def with_summaries(
    registry, members: list[tuple[dict, dict]]
) -> list[tuple[dict, dict, dict | None]]:
    """(setting, run row, summary or None until the run has written results) per member."""
    out = []
    for setting, run in members:
        try:
            summary = load_summary(registry.run_dir(run["id"]))
        except FileNotFoundError:
            summary = None
        out.append((setting, run, summary))
    return out


def table_columns(members: list[tuple[dict, dict, dict | None]]) -> tuple[str, ...]:
    """The thesis's quantities, and the rheology's where some run of the sweep measures it."""
    measured = any(s and s["intervals"] and "inertial_number" in s["intervals"][0]
                   for _, _, s in members)  # fmt: skip
    return TABLE_COLUMNS + RHEOLOGY_MEASUREMENTS if measured else TABLE_COLUMNS


def table_rows(members: list[tuple[dict, dict, dict | None]]) -> list[dict]:
    """Rows of (setting, run row, summary or None): each quantity as mean, uncertainty,
    intervals (the rheology's too where the sweep measures it: a mu(I) table)."""
    rows = []
    columns = table_columns(members)
    for setting, run, summary in members:
        row = {**setting, "run_id": run["id"], "status": run["status"]}
        for q in columns:
            used = summary["intervals"][summary["warmup_intervals"] :] if summary else []
            values = [iv[q] for iv in used if q in iv]
            mean, err = mean_and_error(values)
            row[q] = {"mean": mean, "uncertainty": err, "intervals": values}
        rows.append(row)
    return rows


def _num(x) -> str:
    return "" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.6g}"


def _quantities(rows: list[dict]) -> tuple[str, ...]:
    if rows and RHEOLOGY_MEASUREMENTS[0] in rows[0]:
        return TABLE_COLUMNS + RHEOLOGY_MEASUREMENTS
    return TABLE_COLUMNS


def to_csv(rows: list[dict], varied: list[str]) -> str:
    columns = _quantities(rows)
    n = max((len(r[TABLE_COLUMNS[0]]["intervals"]) for r in rows), default=0)
    head = [*varied, "run_id", "status"]
    for q in columns:
        head += [f"{q}_mean", f"{q}_uncertainty", *(f"{q}_{k + 1}" for k in range(n))]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(head)
    for r in rows:
        line = [r[v] for v in varied] + [r["run_id"], r["status"]]
        for q in columns:
            iv = r[q]["intervals"] + [None] * (n - len(r[q]["intervals"]))
            line += [_num(r[q]["mean"]), _num(r[q]["uncertainty"]), *(_num(x) for x in iv)]
        w.writerow(line)
    return buf.getvalue()


def to_markdown(rows: list[dict], varied: list[str]) -> str:
    columns = _quantities(rows)
    head = [*varied, "status", *columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [str(r[v]) for v in varied] + [r["status"]]
        for q in columns:
            m, e = r[q]["mean"], r[q]["uncertainty"]
            cells.append(
                ""
                if not math.isfinite(m)
                else f"{m:.4g} ± {e:.2g}"
                if math.isfinite(e)
                else f"{m:.4g}"
            )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
