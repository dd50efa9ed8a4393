"""Sweeps: a base config and dotted fields to vary, expanded into one run per combination (and
per replica seed); and the thesis-style table of their results, averaged over replicas."""

from __future__ import annotations

import copy
import csv
import io
import itertools
import math

from snoflo.solver.config import RunConfig
from snoflo.solver.outputs import RHEOLOGY_MEASUREMENTS, TABLE_COLUMNS
from snoflo.solver.sections import one_line
from snoflo.solver.summary import mean_and_error, mean_error_ci95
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


SEED = "run.seed"


def replicate(
    combos: list[tuple[dict, RunConfig]], seeds: list[int]
) -> list[tuple[dict, RunConfig]]:
    """Each combination once per seed, its setting with the seed (SEED): combination-major.
    Refuses a combination whose runs would not differ by seed (RunConfig.seeded)."""
    out = []
    for setting, config in combos:
        if not config.seeded:
            raise ValueError(
                f"the combination {setting} does not depend on run.seed (scene.jitter and "
                "scene.polydispersity are 0, or it starts from another run's disks), so its "
                "replicas would all be one run: give scene.jitter > 0"
            )
        for seed in seeds:
            data = config.model_dump(mode="json")
            data["run"]["seed"] = seed
            out.append(({**setting, SEED: seed}, RunConfig.model_validate(data)))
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


def replica_rows(rows: list[dict], varied: list[str]) -> list[dict]:
    """The per-run `rows` of a sweep with replicas averaged per combination of `varied`: each
    quantity as the mean over the completed replicas of their means, its uncertainty (their
    standard error), ci95 (that times Student's t) and each replica's mean; `runs` the
    replicas (run id, seed, status), `status` their count by status."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(repr(r[v]) for v in varied), []).append(r)  # values may be lists
    out = []
    for members in groups.values():
        first = members[0]
        counts: dict[str, int] = {}
        for r in members:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        row = {v: first[v] for v in varied}
        row["status"] = ", ".join(f"{n} {s}" for s, n in counts.items())
        row["runs"] = [{"run_id": r["run_id"], "seed": r[SEED], "status": r["status"]}
                       for r in members]  # fmt: skip
        for q in (k for k, v in first.items() if isinstance(v, dict) and "intervals" in v):
            # one per replica, in the order of `runs`: NaN until the replica has completed
            means = [r[q]["mean"] if r["status"] == "completed" else math.nan for r in members]
            mean, err, ci = mean_error_ci95(means)
            row[q] = {"mean": mean, "uncertainty": err, "ci95": ci, "replicas": means}
        out.append(row)
    return out


def sweep_table(spec: dict, members: list[tuple[dict, dict, dict | None]]) -> list[dict]:
    """The table of a sweep: a row per run, or per combination averaged over its replicas
    (spec["replicas"])."""
    rows = table_rows(members)
    return replica_rows(rows, list(spec["vary"])) if spec.get("replicas") else rows


def _values(cell: dict) -> list:
    """A quantity's per-interval values, or its replicas' means."""
    return cell["replicas"] if "replicas" in cell else cell["intervals"]


def _num(x) -> str:
    return "" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.6g}"


def _quantities(rows: list[dict]) -> tuple[str, ...]:
    if rows and RHEOLOGY_MEASUREMENTS[0] in rows[0]:
        return TABLE_COLUMNS + RHEOLOGY_MEASUREMENTS
    return TABLE_COLUMNS


def to_csv(rows: list[dict], varied: list[str]) -> str:
    """One line per row: the varied values, the run (or the replicas' runs), and each
    quantity's mean, uncertainty (and 95 % interval over replicas) and values (per interval,
    or per replica: `_r1`, `_r2`, ...)."""
    columns = _quantities(rows)
    replicas = bool(rows) and "runs" in rows[0]
    n = max((len(_values(r[TABLE_COLUMNS[0]])) for r in rows), default=0)
    head = [*varied, "run_ids" if replicas else "run_id", "status"]
    for q in columns:
        spread = [f"{q}_ci95"] if replicas else []
        values = (f"{q}_{'r' if replicas else ''}{k + 1}" for k in range(n))
        head += [f"{q}_mean", f"{q}_uncertainty", *spread, *values]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(head)
    for r in rows:
        runs = " ".join(m["run_id"] for m in r["runs"]) if replicas else r["run_id"]
        line = [r[v] for v in varied] + [runs, r["status"]]
        for q in columns:
            vals = _values(r[q])
            vals = vals + [None] * (n - len(vals))
            spread = [_num(r[q]["ci95"])] if replicas else []
            line += [_num(r[q]["mean"]), _num(r[q]["uncertainty"]), *spread,
                     *(_num(x) for x in vals)]  # fmt: skip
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
            ci = r[q].get("ci95", math.nan)
            cells.append(
                ""
                if not math.isfinite(m)
                else f"{m:.4g}"
                if not math.isfinite(e)
                else f"{m:.4g} ± {e:.2g} (95 %: ± {ci:.2g})"
                if math.isfinite(ci)
                else f"{m:.4g} ± {e:.2g}"
            )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
