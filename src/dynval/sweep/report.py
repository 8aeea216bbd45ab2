"""A sweep's outputs: the tidy tables (Parquet and CSV) and the summary report (Markdown, HTML, figures).

Tables (written with pyarrow; CSV by this module, floats by ``repr`` so they read back exactly):

* ``metrics``: one row per metrics row of every case that ran, columns ``case_index``, ``case_key``,
  ``case_id``, ``case_<parameter>`` (:func:`dynval.sweep.case.param_columns`: every varied field its own
  typed column), then the metrics.json row fields (docs/report-schema.md; ``undefined_at`` as space-separated
  sample indices), then any extra row field. Sorted by case index, then the row key (quantity, source,
  variant, reference, sampling, coordinates).
* ``cases``: one row per case of the spec: index, key, id, parameters, ``status`` (``ok``, ``error``,
  ``missing``), ``error_type``, ``error_message``, ``error_internal``, ``rows``, ``notes``,
  ``warnings`` (JSON text), ``report`` (the case's report folder, relative, when written).
* ``runs.csv``: where and how long each case with a result ran (``worker``, ``seconds``, ``cpu_seconds``).

The summary answers "which parameter breaks which method". A *group* is a (method, variant, quantity,
sampling): the rows of a method's series of that quantity against every reference and coordinate set,
on one sampling (``paper-fd``: the formula alone; ``exact``: the formula and the differences it is fed).
In a case a group *fails* when any of its rows fails on the samples where it is defined
(``verdict_where_defined`` for an undefined row), is *undefined* when a row is defined nowhere and none
fails, and *passes* otherwise; its *error* is the largest ``max_rel_error`` (max |error| over the
scale of the quantity's family, dimensionless: docs/report-schema.md) of its rows. The summary gives, for each varied parameter, the pass/fail
counts of every group at each of its values; for each numeric varied parameter and method a figure of
the groups' errors against it, a panel per robot (figure slots go round the methods, so each method has
its first figure before any has a second; ``reports.max_figures`` in all), each figure's points also
written as CSV beside it; the ``worst`` cases of each source with the command that reruns each alone;
the failed, missing and not-applicable ones.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import os
import re
import shutil
from collections import defaultdict
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import jinja2
import numpy as np
from markupsafe import Markup

from ..io import write_atomically
from ..methods import METHODS
from ..report.figures import PALETTE, figure_style, log_helps, new_figure, save_png, set_log_y
from .case import Case, param_columns
from .folder import SweepOutcome, replace_figures, rerun_command

ROW_FIELDS = ("quantity", "unit", "source", "variant", "reference", "sampling", "coordinates", "max_abs_error",
              "k_at_max", "rms_error", "max_rel_error", "tolerance", "verdict", "samples_compared", "undefined_at",
              "verdict_where_defined", "note")
ROW_KEY = ("quantity", "source", "variant", "reference", "sampling", "coordinates")
CASE_FIELDS = ("status", "error_type", "error_message", "error_internal", "rows", "notes", "warnings", "report")
#: At most this many summary figures by default (the spec's ``reports.max_figures``).
MAX_FIGURES = 16
#: Where a zero error is drawn on a log axis.
LOG_FLOOR = 1e-17
#: A figure draws at most this many groups (the largest errors first); the others are in its CSV.
MAX_SERIES = 10
#: A parameter with more distinct values than this gets no pass/fail table (its figure remains).
MAX_LEVELS = 24


def is_method_row(row: Mapping[str, Any]) -> bool:
    """A method's row (its ``kind``; before rows had one, a source in the methods registry)."""
    kind = row.get("kind")
    return kind == "method" if kind is not None else row.get("source") in METHODS


# --- tables ---------------------------------------------------------------------------------------------

#: A table: its columns in order, name -> one value per row (None: empty).
Table = dict[str, list]

_NESTED = (list, tuple, dict)


def _cells(values: list) -> list:
    """The values with each list, tuple or mapping written as sorted JSON (a table cell holds a scalar)."""
    if not any(issubclass(kind, _NESTED) for kind in set(map(type, values))):
        return values
    return [json.dumps(v, sort_keys=True) if isinstance(v, _NESTED) else v for v in values]


def by_column(columns: Sequence[str], records: Sequence[Mapping[str, Any]]) -> Table:
    """The records (one mapping per row) as a :data:`Table` of ``columns``."""
    return {name: [r.get(name) for r in records] for name in columns}


def metrics_records(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]]) -> Table:
    """The metrics table (module docstring), column by column: one row per result row of each ``ok`` case, in
    case index order, then the rows' own key order."""
    params = param_columns(cases)
    head = ["case_index", "case_key", "case_id", *(f"case_{p}" for p in params)]
    # a row's own key that is a head column's name would make two columns of one name: the head's is kept
    extra = sorted({k for c in cases for r in results.get(c.id, {}).get("rows", []) for k in r
                    if k not in ROW_FIELDS and k not in head})
    table: Table = {name: [] for name in [*head, *ROW_FIELDS, *extra]}
    for c in sorted(cases, key=lambda c: c.index):
        doc = results.get(c.id)
        if doc is None or doc.get("status") != "ok":
            continue
        rows = sorted(doc["rows"], key=lambda r: tuple(str(r.get(k, "")) for k in ROW_KEY))
        m = len(rows)
        for name, value in (("case_index", c.index), ("case_key", c.key), ("case_id", c.id),
                            *((f"case_{p}", c.params.get(p)) for p in params)):
            table[name].extend([value] * m)
        for k in (*ROW_FIELDS, *extra):
            values = [r.get(k) for r in rows]
            if k == "undefined_at":
                values = [" ".join(str(int(x)) for x in v) if v else None for v in values]
            table[k].extend(_cells(values))
    return table


def cases_records(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]],
                  reports: Sequence[str] = ()) -> tuple[list[str], list[dict]]:
    """(columns, records) of the cases table: one record per case, in index order."""
    params = param_columns(cases)
    columns = ["case_index", "case_key", "case_id", *(f"case_{p}" for p in params), *CASE_FIELDS]
    have = set(reports)
    records = []
    for c in sorted(cases, key=lambda c: c.index):
        doc = results.get(c.id)
        err = (doc or {}).get("error") or {}
        rec = {"case_index": c.index, "case_key": c.key, "case_id": c.id,
               **{f"case_{p}": c.params.get(p) for p in params},
               "status": "missing" if doc is None else doc["status"], "error_type": err.get("type"),
               "error_message": err.get("message"), "error_internal": err.get("internal"),
               "rows": None if doc is None else len(doc.get("rows", [])),
               "notes": None if doc is None else json.dumps(doc.get("notes", {}), sort_keys=True),
               "warnings": None if doc is None else json.dumps(doc.get("warnings", [])),
               "report": f"cases/{c.key}/report" if c.id in have else None}
        records.append(rec)
    return columns, records


_SCALARS = {type(None), bool, int, float, str}


def _arrow_type(values: Sequence[Any]):
    """The column's pyarrow type: bool, int64, float64 (ints and floats), else string; all None: string."""
    import pyarrow as pa  # the optional sweep extra

    kinds = set(map(type, values))
    if kinds <= _SCALARS:  # the types JSON gives, told apart without a test per value
        kinds.discard(type(None))
        if not kinds:
            return pa.string()
        if kinds == {bool}:
            return pa.bool_()
        if kinds == {int}:
            return pa.int64()
        if kinds <= {int, float}:
            return pa.float64()
        return pa.string()
    present = [v for v in values if v is not None]
    if all(isinstance(v, bool) for v in present):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.int64()
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return pa.float64()
    return pa.string()


def arrow_table(table: Mapping[str, Sequence[Any]]):
    """A pyarrow Table with one explicitly typed column per name (ints, floats, bools, strings)."""
    import pyarrow as pa  # the optional sweep extra

    arrays, fields = [], []
    for name, values in table.items():
        values = list(values)
        typ = _arrow_type(values)
        kinds = set(map(type, values))
        if typ == pa.float64() and not kinds <= {float, type(None)}:
            values = [None if v is None else float(v) for v in values]
        elif typ == pa.string() and not kinds <= {str, type(None)}:
            values = [None if v is None else str(v) for v in values]
        arrays.append(pa.array(values, type=typ))
        fields.append(pa.field(name, typ))
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields))


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


#: How a CSV cell writes a value of each type JSON gives (as :func:`_csv_value`, looked up by type).
_CSV_WRITE = {type(None): lambda v: "", bool: lambda v: "true" if v else "false", float: float.__repr__,
              int: int.__repr__, str: str}


def _csv_column(values: Sequence[Any]) -> Sequence[str]:
    """A column's CSV cells (:func:`_csv_value` of each value; the usual columns without a call per cell)."""
    kinds = set(map(type, values))
    kinds.discard(type(None))
    if kinds <= {str}:
        return ["" if v is None else v for v in values]
    if kinds <= {float} or kinds <= {int}:  # repr is float's and int's CSV form
        distinct = set(values)
        if len(distinct) > len(values) // 2:
            return ["" if v is None else repr(v) for v in values]
        # a case's parameters repeat on each of its rows: each distinct value written once (not the zeros:
        # 0.0 == -0.0, whose cells differ; nor None, a miss: both written by the fallback)
        cell = {v: repr(v) for v in distinct if v}
        return [cell.get(v) or ("" if v is None else repr(v)) for v in values]
    return [_CSV_WRITE.get(type(v), _csv_value)(v) for v in values]


def csv_text(table: Mapping[str, Sequence[Any]]) -> str:
    """The table as CSV: a header, then one line per row (None empty, bools true/false, floats as repr)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(table)
    w.writerows(zip(*(_csv_column(values) for values in table.values())))
    return buf.getvalue()


def parquet_bytes(table: Mapping[str, Sequence[Any]]) -> bytes:
    import pyarrow as pa  # the optional sweep extra
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    pq.write_table(arrow_table(table), sink, compression="zstd", write_statistics=False)
    return sink.getvalue().to_pybytes()


# --- worst cases ---------------------------------------------------------------------------------------

def _largest_errors(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]],
                    key: Callable[[Mapping[str, Any]], Any]) -> dict[Any, dict[str, tuple[float, dict]]]:
    """key(row) -> case id -> (the largest max_rel_error of that case's rows with that key, the row that
    gives it; on ties the first such row). Cases not ``ok`` and rows without a max_rel_error are skipped."""
    out: dict[Any, dict[str, tuple[float, dict]]] = defaultdict(dict)
    for c in cases:
        doc = results.get(c.id)
        if doc is None or doc.get("status") != "ok":
            continue
        for r in doc["rows"]:
            x = r.get("max_rel_error")
            if x is None:
                continue
            k = key(r)
            best = out[k].get(c.id)
            if best is None or x > best[0]:
                out[k][c.id] = (float(x), r)
    return dict(out)


def worst_by_source(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]], n: int
                    ) -> dict[str, list[tuple[str, float, dict]]]:
    """source -> its ``n`` worst cases: (case id, largest max_rel_error of that source's rows, the row),
    largest first (ties: lower case index first)."""
    index = {c.id: c.index for c in cases}
    per = _largest_errors(cases, results, lambda r: r["source"])
    out = {}
    for source in sorted(per):
        ranked = sorted(per[source].items(), key=lambda kv: (-kv[1][0], index[kv[0]]))
        out[source] = [(cid, x, r) for cid, (x, r) in ranked[:n]]
    return out


def worst_case_ids(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]], n: int) -> list[str]:
    """The union of every source's ``n`` worst cases, in case order."""
    ids = {cid for lst in worst_by_source(cases, results, n).values() for cid, _, _ in lst}
    return [c.id for c in sorted(cases, key=lambda c: c.index) if c.id in ids]


def swept_parameters(cases: Sequence[Case]) -> list[tuple[str, list[Any]]]:
    """(parameter, its distinct values sorted) for every parameter that takes two or more values and
    splits the cases differently from every parameter before it (per-link factors excluded:
    ``mass_scale``/``perturbation_draw`` stand for them)."""
    out = []
    seen: list[frozenset] = []
    for p in param_columns(cases):
        if p.startswith(("mass_scale.", "inertia_scale.")):
            continue
        values = {c.params.get(p) for c in cases} - {None}
        if len(values) < 2:
            continue
        groups: dict[Any, set[str]] = defaultdict(set)
        for c in cases:
            groups[json.dumps(c.params.get(p))].add(c.id)
        partition = frozenset(frozenset(g) for g in groups.values())
        if partition in seen:  # e.g. perturbation_kind when each kind has one perturbation: nothing new
            continue
        seen.append(partition)
        out.append((p, sorted(values, key=_sort_value)))
    return out


def _sort_value(v: Any) -> tuple:
    return (0, float(v), "") if isinstance(v, (int, float)) and not isinstance(v, bool) else (1, 0.0, str(v))


def _is_numeric(values: Sequence[Any]) -> bool:
    return bool(values) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


# --- groups: (method, variant, quantity) per case ----------------------------------------------------------

Group = tuple[str, str, str, str]


def row_verdict(row: Mapping[str, Any]) -> str:
    """A row's verdict on the samples where it is defined (``undefined`` only when it has none)."""
    v = str(row.get("verdict", "pass"))
    return str(row.get("verdict_where_defined") or v) if v == "undefined" else v


def group_outcomes(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]]
                   ) -> dict[Group, dict[str, tuple[str, float | None]]]:
    """(source, variant, quantity, sampling) of the methods' rows -> case id -> (verdict, error) (module
    docstring): ``fail`` if any row fails where it is defined, else ``undefined`` if one is defined
    nowhere, else ``pass``; the largest ``max_rel_error`` (None when no row has one)."""
    out: dict[Group, dict[str, tuple[str, float | None]]] = defaultdict(dict)
    rank = {"pass": 0, "undefined": 1, "fail": 2}
    for c in cases:
        doc = results.get(c.id)
        if doc is None or doc.get("status") != "ok":
            continue
        for r in doc["rows"]:
            if not is_method_row(r):
                continue
            g = (str(r["source"]), str(r.get("variant") or ""), str(r["quantity"]), str(r["sampling"]))
            verdict, err = out[g].get(c.id, ("pass", None))
            v = row_verdict(r)
            if rank.get(v, 0) > rank[verdict]:
                verdict = v
            x = r.get("max_rel_error")
            if x is not None and (err is None or x > err):
                err = float(x)
            out[g][c.id] = (verdict, err)
    return {g: out[g] for g in sorted(out, key=_group_order)}


def _group_order(g: Group) -> tuple:
    order = {m: i for i, m in enumerate(METHODS)}
    return (order.get(g[0], len(order)), g[0], g[1], g[2], g[3])


def _group_label(g: Group) -> str:
    return " ".join(x for x in (g[1], g[2], f"({g[3]})") if x)


def pass_fail_tables(cases: Sequence[Case], groups: Mapping[Group, Mapping[str, tuple[str, float | None]]],
                     swept: Sequence[tuple[str, list[Any]]]) -> list[dict[str, Any]]:
    """For each varied parameter (at most :data:`MAX_LEVELS` values): each group's pass/fail/undefined
    counts of cases at each value."""
    value_of = {p: {c.id: c.params.get(p) for c in cases} for p, _ in swept}
    tables = []
    for p, values in swept:
        if len(values) > MAX_LEVELS:
            continue
        rows = []
        for g, per in groups.items():
            cells = []
            for v in values:
                verdicts = [verdict for cid, (verdict, _) in per.items() if value_of[p][cid] == v]
                cells.append({"pass": verdicts.count("pass"), "fail": verdicts.count("fail"),
                              "undefined": verdicts.count("undefined")} if verdicts else None)
            rows.append({"source": g[0], "variant": g[1], "quantity": g[2], "sampling": g[3], "cells": cells})
        tables.append({"parameter": p, "values": [_fmt(v) for v in values], "rows": rows})
    return tables


def _cell_text(cell: Mapping[str, int] | None) -> str:
    if cell is None:
        return "-"
    return f"{cell['pass']}/{cell['fail']}" + (f" ({cell['undefined']})" if cell["undefined"] else "")


# --- figures ---------------------------------------------------------------------------------------------

def _fmt(x: Any) -> str:
    if isinstance(x, float):
        return f"{x:.6g}"
    return str(x)


def figure_jobs(cases: Sequence[Case], groups: Mapping[Group, Mapping[str, tuple[str, float | None]]],
                swept: Sequence[tuple[str, list[Any]]], *, max_figures: int = MAX_FIGURES
                ) -> tuple[list[dict[str, Any]], list[str]]:
    """The error-against-parameter figures to draw, as plain data (so that a Dask worker can draw them),
    and the notes: one per (method, numeric varied parameter), slots going round the methods."""
    notes = []
    numeric = [(p, values) for p, values in swept if _is_numeric(values)]
    if not numeric:
        notes.append("No numeric parameter takes two or more values: no figures of errors against parameters.")
        return [], notes
    by_id = {c.id: c for c in cases}
    sources = list(dict.fromkeys(g[0] for g in groups))
    if not sources:
        notes.append("No method produced rows: no figures.")
        return [], notes
    jobs, left = [], []
    for p, _ in numeric:  # round robin: every method's figure for this parameter before the next parameter
        for source in sources:
            mine = {g: per for g, per in groups.items() if g[0] == source}
            top = sorted(mine, key=lambda g: (-max((e for _, e in mine[g].values() if e is not None),
                                                   default=-1.0), g))
            points = []
            for g in mine:
                for cid, (verdict, err) in mine[g].items():
                    c = by_id[cid]
                    x = c.params.get(p)
                    if err is None or x is None:
                        continue
                    points.append({"robot": str(c.params["robot"]), "variant": g[1], "quantity": g[2],
                                   "sampling": g[3], "value": float(x), "case_key": c.key, "error": float(err),
                                   "verdict": verdict})
            if not points:
                continue
            if len(jobs) >= max_figures:
                left.append(f"{source} against `{p}`")
                continue
            drawn = [_group_label(g) for g in top[:MAX_SERIES]]
            jobs.append({"name": _slug(f"error-{source}-{p}"), "source": source, "parameter": p,
                         "points": sorted(points, key=lambda q: (q["robot"], q["variant"], q["quantity"],
                                                                 q["sampling"], q["value"], q["case_key"])),
                         "drawn": drawn, "others": max(0, len(top) - MAX_SERIES)})
    if left:
        notes.append(f"At most {max_figures} figures (reports.max_figures in the spec): not drawn, see the "
                     "tables: " + "; ".join(left) + ".")
    return jobs, notes


def draw_error_figure(job: Mapping[str, Any], path) -> tuple[int, int, bool]:
    """One figure: a panel per robot, each drawn group's errors (points) and their median at each value
    (line) against the parameter. Returns (width, height in pixels, whether the y axis is logarithmic)."""
    robots = sorted({q["robot"] for q in job["points"]})
    ncol = min(3, len(robots))
    nrow = math.ceil(len(robots) / ncol)
    width, height = min(4.6 * ncol + 2.6, 16.0), 2.9 * nrow + 0.9
    drawn = list(job["drawn"])
    with figure_style():
        fig = new_figure(width, height)
        ys = np.asarray([q["error"] for q in job["points"] if _point_label(job, q) in drawn], dtype=float)
        use_log = log_helps(ys)
        axes = fig.subplots(nrow, ncol, squeeze=False, sharey=True)
        fig.subplots_adjust(left=0.75 / width, right=1 - 2.5 / width, bottom=0.7 / height, top=1 - 0.7 / height,
                            wspace=0.08, hspace=0.45)  # fixed margins (inches), room for the legend on the right
        for i, robot in enumerate(robots):
            ax = axes[i // ncol][i % ncol]
            for j, label in enumerate(drawn):
                pts = [q for q in job["points"] if q["robot"] == robot
                       and _point_label(job, q) == label]
                if not pts:
                    continue
                color = PALETTE[j % len(PALETTE)]
                xs = np.asarray([q["value"] for q in pts])
                yv = np.asarray([q["error"] for q in pts])
                if use_log:
                    yv = np.maximum(yv, LOG_FLOOR)
                ax.plot(xs, yv, linestyle="none", marker="o", markersize=3, color=color, alpha=0.6)
                levels = np.unique(xs)
                ax.plot(levels, [float(np.median(yv[xs == v])) for v in levels], color=color, linewidth=1.2,
                        label=label if i == 0 else None)
            ax.set_title(robot)
            if use_log:
                set_log_y(ax)
            if i % ncol == 0:
                ax.set_ylabel("max rel. error")
            ax.set_xlabel(job["parameter"])
        for k in range(len(robots), nrow * ncol):
            axes[k // ncol][k % ncol].set_visible(False)
        if len(ys):
            lo, hi = float(np.maximum(ys, LOG_FLOOR).min() if use_log else ys.min()), float(ys.max())
            if use_log:
                axes[0][0].set_ylim(lo / 3.0, max(hi, lo) * 3.0)
            else:
                pad = 0.06 * (hi - lo) or 0.06 * max(abs(hi), 1e-300)
                axes[0][0].set_ylim(lo - pad, hi + pad)
        handles, labels = axes[0][0].get_legend_handles_labels()
        if handles:
            fig.legend(handles, labels, loc="upper right", fontsize=7, title=job["source"], title_fontsize=8)
        fig.suptitle(f"{job['source']}: error against {job['parameter']}")
        w, h = save_png(fig, path)
        return w, h, use_log


def _point_label(job: Mapping[str, Any], q: Mapping[str, Any]) -> str:
    return _group_label((job["source"], q["variant"], q["quantity"], q["sampling"]))


def figure_csv(job: Mapping[str, Any]) -> str:
    """The figure's points (every group of the method, drawn or not) as CSV."""
    cols = ["robot", "source", "variant", "quantity", "sampling", job["parameter"], "case_key", "max_rel_error",
            "verdict"]
    recs = [{**q, "source": job["source"], job["parameter"]: q["value"], "max_rel_error": q["error"]}
            for q in job["points"]]
    return csv_text(by_column(cols, recs))


def render_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """Draw one job of :func:`figure_jobs` -> its page entry, the PNG bytes (``png``) and its CSV (``csv``)."""
    buf = io.BytesIO()
    w, h, log = draw_error_figure(job, buf)
    source, p = job["source"], job["parameter"]
    others = f" {job['others']} more groups are in the CSV." if job["others"] else ""
    return {"name": job["name"], "file": f"figures/{job['name']}.png", "data": f"figures/{job['name']}.csv",
            "width": w, "height": h, "title": f"{source}: error against {p}", "png": buf.getvalue(),
            "csv": figure_csv(job),
            "caption": (f"Each {source} group's error (the largest max_rel_error of its rows against every reference "
                        f"and coordinate set, on one sampling) in each case, against `{p}`, a panel per robot; the line joins "
                        f"the medians at each value. The {len(job['drawn'])} groups with the largest errors are "
                        "drawn." + others + (f" Log scale; a zero is drawn at {LOG_FLOOR:g}." if log else ""))}


def start_summary_figures(outcome: SweepOutcome, *, client=None
                          ) -> Callable[[], tuple[list[dict[str, Any]], list[str]]]:
    """Start drawing the summary's figures: on the Dask ``client``'s workers, one task per figure, from now
    on (queued behind what the workers already have); with no client, here when the result is called.
    -> a function returning (the drawn figures (:func:`render_job`'s entries), notes)."""
    jobs, notes = figure_jobs(outcome.cases, group_outcomes(outcome.cases, outcome.results),
                              swept_parameters(outcome.cases), max_figures=outcome.spec.max_figures)
    if client is not None and len(jobs) > 1:
        futures = client.map(render_job, jobs, key=[f"dynval-figure-{j['name']}" for j in jobs], pure=False)
        return lambda: (client.gather(futures), notes)
    return lambda: ([render_job(j) for j in jobs], notes)


def save_figures(drawn: Sequence[dict[str, Any]], folder: Path) -> list[dict[str, Any]]:
    """Write each drawn figure's PNG and CSV into ``folder`` -> its page entries (name, file, data, title,
    caption, width, height)."""
    if not drawn:
        return []
    folder.mkdir(parents=True, exist_ok=True)
    figures = []
    for f in drawn:
        f = dict(f)
        (folder / f"{f['name']}.png").write_bytes(f.pop("png"))
        (folder / f"{f['name']}.csv").write_text(f.pop("csv"), encoding="utf-8")
        figures.append(f)
    return figures


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


# --- the pages --------------------------------------------------------------------------------------------

def _g(x: float | None) -> str:
    return "-" if x is None else f"{x:.3g}"


def _params_text(case: Case, swept: Sequence[str]) -> str:
    keys = swept or ["robot", "trajectory"]
    return ", ".join(f"{k} = {_fmt(case.params.get(k))}" for k in keys)


def runs_records(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]]) -> tuple[list[str], list[dict]]:
    """(columns, records) of ``runs.csv``: where and how long each case with a result ran."""
    cols = ["case_index", "case_key", "case_id", "status", "worker", "seconds", "cpu_seconds"]
    recs = []
    for c in sorted(cases, key=lambda c: c.index):
        doc = results.get(c.id)
        if doc is not None:
            run = doc.get("run") or {}
            recs.append({"case_index": c.index, "case_key": c.key, "case_id": c.id, "status": doc["status"],
                         "worker": run.get("worker"), "seconds": run.get("seconds"),
                         "cpu_seconds": run.get("cpu_seconds")})
    return cols, recs


def page_data(outcome: SweepOutcome, *, figures: Sequence[Mapping[str, Any]], notes: Sequence[str]) -> dict[str, Any]:
    """Everything the Markdown and HTML pages show (the same content in both)."""
    cases = outcome.cases
    results = outcome.results
    by_id = {c.id: c for c in cases}
    swept = swept_parameters(cases)
    swept_names = [p for p, _ in swept]
    reports = set(outcome.reports)
    groups = group_outcomes(cases, results)
    overall = []
    for g, per in groups.items():
        verdicts = [v for v, _ in per.values()]
        errs = [e for _, e in per.values() if e is not None]
        worst = max(per, key=lambda cid: (per[cid][1] if per[cid][1] is not None else -1.0, -by_id[cid].index))
        overall.append({"source": g[0], "variant": g[1], "quantity": g[2], "sampling": g[3], "cases": len(per),
                        "pass": verdicts.count("pass"), "fail": verdicts.count("fail"),
                        "undefined": verdicts.count("undefined"),
                        "median": float(np.median(errs)) if errs else None, "max": max(errs) if errs else None,
                        "worst": by_id[worst].key, "worst_report": worst in reports})
    worst_rows = []
    for source, lst in worst_by_source(cases, results, max(outcome.spec.worst, 1)).items():
        for cid, x, r in lst:
            c = by_id[cid]
            worst_rows.append({"source": source, "case": c.key, "params": _params_text(c, swept_names), "value": x,
                               "quantity": r["quantity"], "variant": r["variant"], "reference": r["reference"],
                               "sampling": r["sampling"], "k_at_max": r.get("k_at_max"), "report": cid in reports,
                               "command": rerun_command(c)})
    failed = []
    for c in cases:
        doc = results.get(c.id)
        if doc is not None and doc["status"] == "error":
            failed.append({"case": c.key, "params": _params_text(c, swept_names), "type": doc["error"]["type"],
                           "message": doc["error"]["message"], "internal": bool(doc["error"].get("internal"))})
    missing = [{"case": c.key, "params": _params_text(c, swept_names), "why": outcome.lost.get(c.id, "no result")}
               for c in cases if c.id not in results]
    not_applicable: dict[tuple[str, str], set[str]] = defaultdict(set)
    for c in cases:
        for mid, note in (results.get(c.id) or {}).get("notes", {}).items():
            if str(note).startswith("not applicable"):
                not_applicable[(str(c.params["robot"]), mid)].add(str(note))
    runnable = {}
    for c in cases:
        runnable.setdefault(str(c.params["robot"]), (list(c.methods), list(c.references)))
    n_ok = sum(1 for c in cases if (results.get(c.id) or {}).get("status") == "ok")
    return {
        "name": outcome.spec.name, "n": len(cases), "ok": n_ok, "failed": failed, "missing": missing,
        "stopped": outcome.stopped is not None,
        "robots": [{"robot": r, "methods": m, "references": refs} for r, (m, refs) in runnable.items()],
        "swept": [(p, [_fmt(v) for v in values]) for p, values in swept],
        "overall": overall, "tables": pass_fail_tables(cases, groups, swept), "worst": worst_rows,
        "not_applicable": [{"robot": r, "id": mid, "notes": sorted(n)} for (r, mid), n in sorted(not_applicable.items())],
        "figures": list(figures), "notes": list(notes),
        "versions": dict(cases[0].versions) if cases else {},
    }


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    esc = [[str(c).replace("|", "\\|") for c in r] for r in rows]
    return ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|",
            *("| " + " | ".join(r) + " |" for r in esc)]


def _case_link_md(key: str, has_report: bool) -> str:
    return f"[`{key}`](cases/{key}/report/report.md)" if has_report else f"`{key}`"


def render_markdown(d: Mapping[str, Any]) -> str:
    lines = [f"# dynval sweep: {d['name']}", ""]
    if d["stopped"]:
        lines += ["**Partial**: the sweep stopped before its end; this summary covers the cases that finished "
                  "(rerun the same command to finish).", ""]
    lines.append(f"{d['n']} cases: {d['ok']} ok, {len(d['failed'])} failed, {len(d['missing'])} missing.")
    lines.append("")
    lines += _md_table(["robot", "methods", "references"],
                       [[r["robot"], ", ".join(r["methods"]) or "-", ", ".join(r["references"]) or "-"]
                        for r in d["robots"]])
    lines.append("")
    lines.append("Code: " + ", ".join(f"{k} {v}" for k, v in d["versions"].items()) + ".")
    lines.append("")
    lines.append("The tables: `metrics.parquet` / `metrics.csv` (every case's metrics rows, with its parameters in "
                 "`case_*` columns), `cases.parquet` / `cases.csv` (one row per case, with its status and error), "
                 "`runs.csv` (where and how long each case ran); `sweep.json` holds every case's generated "
                 "trajectory spec and the command that reruns it alone.")
    lines += ["", "## Varied parameters", ""]
    if d["swept"]:
        lines += _md_table(["parameter", "values"], [[f"`{p}`", ", ".join(v)] for p, v in d["swept"]])
    else:
        lines.append("None: every case has the same parameters.")
    lines += ["", "## Methods: pass/fail and errors", "",
              "A group is a method, variant, quantity and sampling; in a case it fails when any of its rows "
              "(every reference and coordinate set) fails where it is defined, and its error is the largest "
              "`max_rel_error` of its rows.", ""]
    lines += _md_table(["method", "variant", "quantity", "sampling", "cases", "pass", "fail", "undefined",
                        "median error", "max error", "worst case"],
                       [[r["source"], r["variant"] or "-", r["quantity"], r["sampling"], str(r["cases"]), str(r["pass"]),
                         str(r["fail"]), str(r["undefined"]), _g(r["median"]), _g(r["max"]),
                         _case_link_md(r["worst"], r["worst_report"])] for r in d["overall"]])
    for t in d["tables"]:
        lines += ["", f"### Pass/fail against `{t['parameter']}`", "",
                  "Cases passing/failing at each value (undefined in brackets).", ""]
        lines += _md_table(["method", "variant", "quantity", "sampling",
                            *(f"{t['parameter']} = {v}" for v in t["values"])],
                           [[r["source"], r["variant"] or "-", r["quantity"], r["sampling"],
                             *(_cell_text(c) for c in r["cells"])] for r in t["rows"]])
    lines += ["", "## Errors against the parameters", ""]
    for n in d["notes"]:
        lines.append(f"- {n}")
    if d["notes"]:
        lines.append("")
    for f in d["figures"]:
        lines += [f"### {f['title']}", "", f"![{f['title']}]({f['file']})", "",
                  f["caption"] + f" Points: [`{f['data']}`]({f['data']}).", ""]
    lines += ["## Worst cases", "",
              "For each source, the cases with its largest relative error (linked to their report folders where "
              "written), and the command that reruns each alone:", ""]
    lines += _md_table(["source", "case", "parameters", "max rel. error", "quantity", "variant", "reference",
                        "sampling", "k", "rerun"],
                       [[w["source"], _case_link_md(w["case"], w["report"]), w["params"], _g(w["value"]),
                         w["quantity"], w["variant"] or "-", w["reference"], w["sampling"], str(w["k_at_max"]),
                         f"`{w['command']}`"] for w in d["worst"]])
    lines += ["", "## Failed cases", ""]
    if d["failed"]:
        lines += _md_table(["case", "parameters", "error", "message"],
                           [[f"`{f['case']}`", f["params"], f["type"] + (" (internal)" if f["internal"] else ""),
                             f["message"]] for f in d["failed"]])
    else:
        lines.append("None.")
    if d["missing"]:
        lines += ["", "## Missing cases (no result: rerun the sweep to run them)", ""]
        lines += _md_table(["case", "parameters", "why"], [[f"`{m['case']}`", m["params"], m["why"]]
                                                           for m in d["missing"]])
    if d["not_applicable"]:
        lines += ["", "## Not applicable", ""]
        lines += _md_table(["robot", "method or reference", "why"],
                           [[n["robot"], n["id"], "; ".join(n["notes"])] for n in d["not_applicable"]])
    return "\n".join(lines).rstrip() + "\n"


HTML_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="dynval">
<title>dynval sweep: {{ d.name }}</title>
<style>
body { font-family: "DejaVu Sans", Verdana, Arial, sans-serif; color: #1f2328; margin: 0; line-height: 1.45; font-size: 15px; }
main { max-width: 1280px; margin: 0 auto; padding: 1.2rem 1.5rem 3rem; }
h1 { font-size: 1.55rem; } h2 { font-size: 1.2rem; border-bottom: 1px solid #d0d7de; margin-top: 2rem; }
h3 { font-size: 1.02rem; }
code { font-family: "DejaVu Sans Mono", Menlo, monospace; font-size: 0.88em; background: #f6f8fa; padding: 0 0.2em; }
.tablewrap { overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.82rem; margin: 0.5rem 0 1rem; }
th, td { border: 1px solid #d0d7de; padding: 0.18rem 0.45rem; text-align: left; vertical-align: top; }
thead th { background: #f6f8fa; }
.fail { color: #b42318; } .note { color: #59636e; } .partial { background: #fff4e5; padding: 0.5rem; }
figure { margin: 1rem 0 2rem; } figure img { max-width: 100%; height: auto; border: 1px solid #d0d7de; }
figcaption { color: #59636e; font-size: 0.88rem; }
</style>
</head>
<body><main>
{% macro table(header, rows) %}<div class="tablewrap"><table><thead><tr>{% for h in header %}<th>{{ h }}</th>{% endfor %}
</tr></thead><tbody>{% for r in rows %}<tr>{% for c in r %}<td>{{ c }}</td>{% endfor %}</tr>
{% endfor %}</tbody></table></div>{% endmacro %}
<h1>dynval sweep: {{ d.name }}</h1>
{% if d.stopped %}<p class="partial"><b>Partial</b>: the sweep stopped before its end; this summary covers the cases
that finished (rerun the same command to finish).</p>{% endif %}
<p>{{ d.n }} cases: {{ d.ok }} ok, <span class="{{ 'fail' if d.failed else '' }}">{{ d.failed|length }} failed</span>,
{{ d.missing|length }} missing.</p>
{{ table(["robot", "methods", "references"], robots) }}
<p class="note">Code: {% for k, v in d.versions.items() %}{{ k }} {{ v }}{{ ', ' if not loop.last }}{% endfor %}.
Tables: <code>metrics.parquet</code> / <code>metrics.csv</code> (every case's metrics rows with its <code>case_*</code>
parameters), <code>cases.parquet</code> / <code>cases.csv</code> (one row per case, status and error),
<code>runs.csv</code> (where and how long each case ran); <code>sweep.json</code> holds every case's generated trajectory
spec and the command that reruns it alone.</p>
<h2>Varied parameters</h2>
{% if d.swept %}{{ table(["parameter", "values"], swept) }}{% else %}<p>None: every case has the same parameters.</p>{% endif %}
<h2>Methods: pass/fail and errors</h2>
<p class="note">A group is a method, variant, quantity and sampling; in a case it fails when any of its rows (every
reference and coordinate set) fails where it is defined, and its error is the largest <code>max_rel_error</code> of its
rows.</p>
{{ table(["method", "variant", "quantity", "sampling", "cases", "pass", "fail", "undefined", "median error", "max error", "worst case"], overall) }}
{% for t in tables %}<h3>Pass/fail against <code>{{ t.parameter }}</code></h3>
<p class="note">Cases passing/failing at each value (undefined in brackets).</p>
{{ table(t.header, t.rows) }}{% endfor %}
<h2>Errors against the parameters</h2>
{% for n in d.notes %}<p class="note">{{ md(n) }}</p>{% endfor %}
{% for f in d.figures %}<figure id="{{ f.name }}"><img src="data:image/png;base64,{{ images[f.name] }}" alt="{{ f.title }}"
width="{{ f.width }}" height="{{ f.height }}"><figcaption><b>{{ f.title }}.</b> {{ md(f.caption) }} Points:
<a href="{{ f.data }}"><code>{{ f.data }}</code></a>.</figcaption></figure>
{% endfor %}
<h2>Worst cases</h2>
<p class="note">For each source, the cases with its largest relative error (linked to their report folders where
written), and the command that reruns each alone.</p>
{{ table(["source", "case", "parameters", "max rel. error", "quantity", "variant", "reference", "sampling", "k", "rerun"], worst) }}
<h2>Failed cases</h2>
{% if d.failed %}{{ table(["case", "parameters", "error", "message"], failed) }}{% else %}<p>None.</p>{% endif %}
{% if d.missing %}<h2>Missing cases</h2><p class="note">No result: rerun the sweep to run them.</p>
{{ table(["case", "parameters", "why"], missing) }}{% endif %}
{% if d.not_applicable %}<h2>Not applicable</h2>{{ table(["robot", "method or reference", "why"], na) }}{% endif %}
</main></body></html>
"""


def render_html(d: Mapping[str, Any], folder: Path) -> str:
    """One self-contained page (figures inlined) with the content of :func:`render_markdown`."""
    def code(text: str) -> Markup:
        return Markup(f"<code>{html.escape(text)}</code>")

    def link(key: str, has_report: bool) -> Markup:
        return Markup(f'<a href="cases/{html.escape(key)}/report/report.html">{code(key)}</a>') if has_report \
            else code(key)

    def md(text: str) -> Markup:
        return Markup(re.sub(r"`([^`]+)`", lambda m: f"<code>{m.group(1)}</code>", html.escape(text)))

    images = {f["name"]: base64.b64encode((folder / f["file"]).read_bytes()).decode("ascii") for f in d["figures"]}
    rows = {
        "robots": [[r["robot"], ", ".join(r["methods"]) or "-", ", ".join(r["references"]) or "-"] for r in d["robots"]],
        "swept": [[code(p), ", ".join(v)] for p, v in d["swept"]],
        "overall": [[r["source"], r["variant"] or "-", r["quantity"], r["sampling"], r["cases"], r["pass"], r["fail"],
                     r["undefined"],
                     _g(r["median"]), _g(r["max"]), link(r["worst"], r["worst_report"])] for r in d["overall"]],
        "tables": [{"parameter": t["parameter"],
                    "header": ["method", "variant", "quantity", "sampling",
                               *(f"{t['parameter']} = {v}" for v in t["values"])],
                    "rows": [[r["source"], r["variant"] or "-", r["quantity"], r["sampling"],
                              *(_cell_text(c) for c in r["cells"])] for r in t["rows"]]} for t in d["tables"]],
        "worst": [[w["source"], link(w["case"], w["report"]), w["params"], _g(w["value"]), w["quantity"],
                   w["variant"] or "-", w["reference"], w["sampling"], w["k_at_max"], code(w["command"])]
                  for w in d["worst"]],
        "failed": [[code(f["case"]), f["params"], Markup('<span class="fail">{}</span>').format(
            f["type"] + (" (internal)" if f["internal"] else "")), f["message"]] for f in d["failed"]],
        "missing": [[code(m["case"]), m["params"], m["why"]] for m in d["missing"]],
        "na": [[n["robot"], n["id"], "; ".join(n["notes"])] for n in d["not_applicable"]],
    }
    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    return env.from_string(HTML_TEMPLATE).render(d=d, images=images, md=md, **rows)


def write_metrics_table(outcome: SweepOutcome) -> None:
    """Write metrics.parquet and metrics.csv (each atomically): they depend on the cases' results only, so
    that a sweep writes them while its workers draw the worst cases' reports."""
    table = metrics_records(outcome.cases, outcome.results)
    write_atomically(outcome.out / "metrics.parquet", parquet_bytes(table))
    write_atomically(outcome.out / "metrics.csv", csv_text(table))


def write_outputs(outcome: SweepOutcome, *, figures: bool = True, client=None, metrics: bool = True,
                  drawing: Callable[[], tuple[list[dict[str, Any]], list[str]]] | None = None) -> None:
    """Write the tables, the figures and the summary pages into the sweep folder (each file atomically);
    the figures are drawn on ``client``'s workers when a Dask client is given. ``metrics``: also the metrics
    table (False: :func:`write_metrics_table` wrote it already from the same results). ``drawing``: the
    figures as :func:`start_summary_figures` started them earlier (None: started here)."""
    out = outcome.out

    def tables() -> None:
        if metrics:
            write_metrics_table(outcome)
        cases = by_column(*cases_records(outcome.cases, outcome.results, outcome.reports))
        write_atomically(out / "cases.parquet", parquet_bytes(cases))
        write_atomically(out / "cases.csv", csv_text(cases))
        write_atomically(out / "runs.csv", csv_text(by_column(*runs_records(outcome.cases, outcome.results))))

    tmp = out / f".figures.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        if figures:  # the tables are written while the workers draw
            drawing = drawing or start_summary_figures(outcome, client=client)
            tables()
            drawn, notes = drawing()
            drawn = save_figures(drawn, tmp / "figures")
        else:
            tables()
            drawn, notes = [], ["Figures not drawn (--no-figures, or a sweep stopped before its end)."]
        data = page_data(outcome, figures=drawn, notes=notes)
        write_atomically(out / "summary.md", render_markdown(data))
        write_atomically(out / "summary.html", render_html(data, tmp))
        replace_figures(out, tmp / "figures")  # only dynval's own figures are removed
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
