"""A sweep's outputs: the tidy tables (Parquet and CSV) and the summary report (Markdown, HTML, figures).

Tables (written with pyarrow; CSV by this module, floats by ``repr`` so they read back exactly):

* ``metrics``: one row per metrics row of every case that ran, columns ``case_index``, ``case_id``,
  ``case_<parameter>`` (:func:`dynval.sweep.case.param_columns`), then the metrics.json row fields
  (REPORT-SCHEMA.md; ``undefined_at`` as space-separated sample indices), then any extra row field.
  Sorted by case index, then the row key (quantity, source, variant, reference, sampling, coordinates).
* ``cases``: one row per case of the spec: index, id, parameters, ``status`` (``ok``, ``error``,
  ``missing``), ``error_type``, ``error_message``, ``error_internal``, ``rows``, ``notes``,
  ``warnings`` (JSON text), ``report`` (the case's report folder, relative, when written).

The summary measures a case by its *case error*: for each (source, variant, reference, sampling),
the largest ``max_rel_error`` (max |error| / max |reference|, dimensionless) over that case's rows of
that group (every quantity and coordinate set). For every method (a source in the METHODS registry)
its distributions over the cases are drawn as box plots against every swept parameter (a parameter
with 2 to :data:`MAX_LEVELS` values; references checked against each other are in the tables only); worst cases are
the ``worst`` cases with the largest case error of each source; they get their own report folders.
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

from ..methods import METHODS
from ..references import REFERENCES
from ..report.figures import PALETTE, figure_style, log_helps, new_figure, save_png, set_log_y
from .case import Case, param_columns
from .folder import SweepOutcome, write_atomically

ROW_FIELDS = ("quantity", "unit", "source", "variant", "reference", "sampling", "coordinates", "max_abs_error",
              "k_at_max", "rms_error", "max_rel_error", "tolerance", "verdict", "samples_compared", "undefined_at",
              "verdict_where_defined", "note")
ROW_KEY = ("quantity", "source", "variant", "reference", "sampling", "coordinates")
CASE_FIELDS = ("status", "error_type", "error_message", "error_internal", "rows", "notes", "warnings", "report")
#: A parameter with more distinct values than this is not drawn as boxes.
MAX_LEVELS = 12
#: At most this many summary figures by default (the spec's ``reports.max_figures``).
MAX_FIGURES = 16
#: Where a zero case error is drawn on a log axis.
LOG_FLOOR = 1e-17


# --- tables ---------------------------------------------------------------------------------------------

def _cell(value: Any) -> Any:
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, sort_keys=True)
    return value


def metrics_records(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]]) -> tuple[list[str], list[dict]]:
    """(columns, records) of the metrics table (module docstring)."""
    params = param_columns(cases)
    extra = sorted({k for c in cases for r in results.get(c.id, {}).get("rows", []) for k in r
                    if k not in ROW_FIELDS})
    columns = ["case_index", "case_id", *(f"case_{p}" for p in params), *ROW_FIELDS, *extra]
    records = []
    for c in sorted(cases, key=lambda c: c.index):
        doc = results.get(c.id)
        if doc is None or doc.get("status") != "ok":
            continue
        head = {"case_index": c.index, "case_id": c.id, **{f"case_{p}": c.params.get(p) for p in params}}
        rows = sorted(doc["rows"], key=lambda r: tuple(str(r.get(k, "")) for k in ROW_KEY))
        for r in rows:
            rec = dict(head)
            for k in ROW_FIELDS:
                v = r.get(k)
                if k == "undefined_at":
                    v = " ".join(str(int(x)) for x in v) if v else None
                rec[k] = _cell(v)
            for k in extra:
                rec[k] = _cell(r.get(k))
            records.append(rec)
    return columns, records


def cases_records(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]],
                  reports: Sequence[str] = ()) -> tuple[list[str], list[dict]]:
    """(columns, records) of the cases table: one record per case, in index order."""
    params = param_columns(cases)
    columns = ["case_index", "case_id", *(f"case_{p}" for p in params), *CASE_FIELDS]
    have = set(reports)
    records = []
    for c in sorted(cases, key=lambda c: c.index):
        doc = results.get(c.id)
        err = (doc or {}).get("error") or {}
        rec = {"case_index": c.index, "case_id": c.id, **{f"case_{p}": c.params.get(p) for p in params},
               "status": "missing" if doc is None else doc["status"], "error_type": err.get("type"),
               "error_message": err.get("message"), "error_internal": err.get("internal"),
               "rows": None if doc is None else len(doc.get("rows", [])),
               "notes": None if doc is None else json.dumps(doc.get("notes", {}), sort_keys=True),
               "warnings": None if doc is None else json.dumps(doc.get("warnings", [])),
               "report": f"cases/{c.id}/report" if c.id in have else None}
        records.append(rec)
    return columns, records


def _arrow_type(values: Sequence[Any]):
    import pyarrow as pa  # the optional sweep extra

    present = [v for v in values if v is not None]
    if not present:
        return pa.string()
    if all(isinstance(v, bool) for v in present):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.int64()
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return pa.float64()
    return pa.string()


def arrow_table(columns: Sequence[str], records: Sequence[Mapping[str, Any]]):
    """A pyarrow Table with one explicitly typed column per name (ints, floats, bools, strings)."""
    import pyarrow as pa  # the optional sweep extra

    arrays, fields = [], []
    for name in columns:
        values = [r.get(name) for r in records]
        typ = _arrow_type(values)
        if typ == pa.float64():
            values = [None if v is None else float(v) for v in values]
        elif typ == pa.string():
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


def csv_text(columns: Sequence[str], records: Sequence[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in records:
        w.writerow([_csv_value(r.get(c)) for c in columns])
    return buf.getvalue()


def parquet_bytes(columns: Sequence[str], records: Sequence[Mapping[str, Any]]) -> bytes:
    import pyarrow as pa  # the optional sweep extra
    import pyarrow.parquet as pq

    sink = pa.BufferOutputStream()
    pq.write_table(arrow_table(columns, records), sink, compression="zstd", write_statistics=False)
    return sink.getvalue().to_pybytes()


# --- case errors and worst cases ---------------------------------------------------------------------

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


def case_errors(cases: Sequence[Case], results: Mapping[str, Mapping[str, Any]]) -> dict[tuple, dict[str, tuple]]:
    """(source, variant, reference, sampling) -> case id -> (case error, the row that gives it)."""
    return _largest_errors(cases, results, lambda r: (r["source"], r["variant"], r["reference"], r["sampling"]))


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
        if "." in p:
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


# --- figures ---------------------------------------------------------------------------------------------

def _fmt(x: Any) -> str:
    if isinstance(x, float):
        return f"{x:.6g}"
    return str(x)


def box_stats(values) -> dict[str, Any]:
    """Tukey's box of a sample: quartiles (linear interpolation), whiskers at the furthest values
    within 1.5 IQR of the box, the values beyond them."""
    v = np.sort(np.asarray(values, dtype=float))
    q1, med, q3 = (float(x) for x in np.percentile(v, [25, 50, 75]))
    iqr = q3 - q1
    inside = v[(v >= q1 - 1.5 * iqr) & (v <= q3 + 1.5 * iqr)]
    return {"q1": q1, "median": med, "q3": q3, "lo": float(inside.min()), "hi": float(inside.max()),
            "fliers": v[(v < q1 - 1.5 * iqr) | (v > q3 + 1.5 * iqr)]}


def _draw_boxes(ax, stats: Sequence[Mapping[str, Any]], positions: Sequence[float], width: float, color: str) -> None:
    """Boxes drawn with a few collections (much faster than ``Axes.boxplot`` for many small panels)."""
    pos = np.asarray(positions, dtype=float)
    q1 = np.array([s["q1"] for s in stats])
    q3 = np.array([s["q3"] for s in stats])
    ax.bar(pos, q3 - q1, bottom=q1, width=width, color=color, alpha=0.55, edgecolor=color, linewidth=0.8)
    ax.vlines(pos, [s["lo"] for s in stats], q1, color=color, linewidth=0.9)
    ax.vlines(pos, q3, [s["hi"] for s in stats], color=color, linewidth=0.9)
    ax.hlines([s["median"] for s in stats], pos - width / 2, pos + width / 2, color="#222222", linewidth=1.2)
    fx = [p for p, s in zip(pos, stats) for _ in s["fliers"]]
    fy = [y for s in stats for y in s["fliers"]]
    if fx:
        ax.plot(fx, fy, linestyle="none", marker="o", markersize=2.5, markerfacecolor="none", markeredgecolor=color)


def draw_box_figure(source: str, reference: str, parameter: str, levels: Sequence[Any],
                    groups: Mapping[tuple[str, str], Mapping[str, float]], level_of: Mapping[str, Any], path
                    ) -> tuple[int, int, bool]:
    """One figure: a panel per variant, a box per (parameter value, sampling) of the case errors.

    Args:
        groups: (variant, sampling) -> case id -> case error. level_of: case id -> its parameter value.
        path: a file name or a binary file object the PNG is written to.

    Returns:
        (width, height in pixels, whether the y axis is logarithmic).
    """
    variants = sorted({v for v, _ in groups})
    samplings = sorted({s for _, s in groups})
    ncol = min(4, len(variants))
    nrow = math.ceil(len(variants) / ncol)
    panel = max(3.4, 1.0 + 0.32 * len(levels) * len(samplings))
    width, height = min(panel * ncol, 16.0), 2.3 * nrow + 0.9
    with figure_style():
        fig = new_figure(width, height)
        everything = [x for g in groups.values() for x in g.values()]
        use_log = log_helps(np.asarray(everything, dtype=float))
        axes = fig.subplots(nrow, ncol, squeeze=False, sharey=True)
        fig.subplots_adjust(left=0.75 / width, right=1 - 0.15 / width, bottom=0.75 / height, top=1 - 0.75 / height,
                            wspace=0.08, hspace=0.55)  # fixed margins (inches): no layout pass
        nlev, nsam = len(levels), len(samplings)
        span = 0.8 / nsam
        for i, variant in enumerate(variants):
            ax = axes[i // ncol][i % ncol]
            for j, sampling in enumerate(samplings):
                stats, pos = [], []
                for li, level in enumerate(levels):
                    vals = [x for cid, x in groups.get((variant, sampling), {}).items() if level_of.get(cid) == level]
                    if vals:
                        arr = np.asarray(vals, dtype=float)
                        stats.append(box_stats(np.maximum(arr, LOG_FLOOR) if use_log else arr))
                        pos.append(li + (j - (nsam - 1) / 2) * span)
                if not stats:
                    continue
                color = PALETTE[j % len(PALETTE)]
                _draw_boxes(ax, stats, pos, span * 0.85, color)
                ax.plot([], [], color=color, linewidth=6, alpha=0.55, label=sampling)
            ax.set_xticks(range(nlev))
            ax.set_xticklabels([_fmt(v) for v in levels], rotation=30 if nlev > 6 else 0)
            ax.set_xlim(-0.6, nlev - 0.4)
            ax.set_title(variant or "(no variant)")
            if use_log:
                set_log_y(ax)
            if i % ncol == 0:
                ax.set_ylabel("max rel. error")
            if i // ncol == nrow - 1 or i + ncol >= len(variants):
                ax.set_xlabel(parameter)
            if i == 0:
                ax.legend(loc="best", title="sampling")
        for k in range(len(variants), nrow * ncol):
            axes[k // ncol][k % ncol].set_visible(False)
        if everything:  # the shared y range, from the data (bars of zero height do not autoscale)
            ys = np.asarray(everything, dtype=float)
            if use_log:
                ys = np.maximum(ys, LOG_FLOOR)
                axes[0][0].set_ylim(float(ys.min()) / 3.0, float(ys.max()) * 3.0)
            else:
                pad = 0.06 * (float(ys.max()) - float(ys.min())) or 0.06 * max(abs(float(ys.max())), 1e-300)
                axes[0][0].set_ylim(float(ys.min()) - pad, float(ys.max()) + pad)
        fig.suptitle(f"{source} vs {reference}: case error against {parameter}")
        w, h = save_png(fig, path)
        return w, h, use_log


def figure_jobs(cases: Sequence[Case], errors: Mapping[tuple, Mapping[str, tuple]], *,
                max_figures: int = MAX_FIGURES) -> tuple[list[dict[str, Any]], list[str]]:
    """The box plots to draw, as plain data (so that a Dask worker can draw them), and the notes."""
    notes = []
    params = []
    for p, values in swept_parameters(cases):
        if len(values) > MAX_LEVELS:
            notes.append(f"`{p}` takes {len(values)} values (more than {MAX_LEVELS}): not drawn as boxes; "
                         "see the tables.")
        else:
            params.append((p, values))
    pairs: dict[tuple[str, str], dict[tuple[str, str], dict]] = defaultdict(dict)
    others = set()
    for (source, variant, reference, sampling), per in errors.items():
        if source in METHODS:  # the methods under test; references checked against each other: tables only
            pairs[(source, reference)][(variant, sampling)] = {cid: x for cid, (x, _) in per.items()}
        else:
            others.add(source)
    if others:
        notes.append(f"Rows whose source is not a method ({', '.join(f'`{x}`' for x in sorted(others))}: references "
                     "checked against each other, simulated motions against their plan) are in the tables, not drawn.")
    if not params:
        notes.append("No parameter takes two or more values: no box plots.")
        return [], notes
    # the core references first (registry order: rnea, crba, premise, ...), every method at each
    ref_rank = {r: i for i, r in enumerate(REFERENCES)}
    src_rank = {m: i for i, m in enumerate(METHODS)}
    order = sorted(pairs, key=lambda sr: (ref_rank.get(sr[1], len(ref_rank)), sr[1], src_rank.get(sr[0], 0), sr[0]))
    jobs = []
    left = []
    for (source, reference) in order:
        for p, values in params:
            if len(jobs) >= max_figures:
                left.append(f"{source} vs {reference} against `{p}`")
                continue
            jobs.append({"name": _slug(f"box-{source}-{reference}-{p}"), "source": source, "reference": reference,
                         "parameter": p, "levels": list(values), "groups": pairs[(source, reference)],
                         "level_of": {c.id: c.params.get(p) for c in cases}})
    if left:
        notes.append(f"At most {max_figures} figures (reports.max_figures in the spec): not drawn, see the tables: "
                     + "; ".join(left) + ".")
    return jobs, notes


def render_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """Draw one job of :func:`figure_jobs` -> its page entry and the PNG bytes (``png``)."""
    buf = io.BytesIO()
    w, h, log = draw_box_figure(job["source"], job["reference"], job["parameter"], job["levels"], job["groups"],
                                job["level_of"], buf)
    source, reference, p = job["source"], job["reference"], job["parameter"]
    return {"name": job["name"], "file": f"figures/{job['name']}.png", "width": w, "height": h,
            "title": f"{source} vs {reference} against {p}", "png": buf.getvalue(),
            "caption": (f"Case error (largest max_rel_error of the case's {source} rows against {reference}, per "
                        f"variant and sampling) for each value of `{p}`; each box spans the cases at that value (all "
                        "other parameters)." + (f" Log scale; a zero is drawn at {LOG_FLOOR:g}." if log else ""))}


def summary_figures(cases: Sequence[Case], errors: Mapping[tuple, Mapping[str, tuple]], folder: Path, *,
                    client=None, max_figures: int = MAX_FIGURES) -> tuple[list[dict[str, Any]], list[str]]:
    """Draw the box plots into ``folder`` (on the Dask ``client``'s workers when one is given, one task
    per figure; else here); returns (figures: name, file, title, caption, width, height; notes)."""
    jobs, notes = figure_jobs(cases, errors, max_figures=max_figures)
    if not jobs:
        return [], notes
    if client is not None and len(jobs) > 1:
        futures = client.map(render_job, jobs, key=[f"dynval-figure-{j['name']}" for j in jobs], pure=False)
        drawn = client.gather(futures)
    else:
        drawn = [render_job(j) for j in jobs]
    folder.mkdir(parents=True, exist_ok=True)
    figures = []
    for f in drawn:
        (folder / f"{f['name']}.png").write_bytes(f.pop("png"))
        figures.append(f)
    return figures, notes


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


# --- the pages --------------------------------------------------------------------------------------------

def _g(x: float | None) -> str:
    return "-" if x is None else f"{x:.3g}"


def _params_text(case: Case, swept: Sequence[str]) -> str:
    keys = swept or ["robot", "trajectory"]
    return ", ".join(f"{k} = {_fmt(case.params.get(k))}" for k in keys)


def page_data(outcome: SweepOutcome, *, lost: Mapping[str, str], figures: Sequence[Mapping[str, Any]], notes: Sequence[str]
              ) -> dict[str, Any]:
    """Everything the Markdown and HTML pages show (the same content in both)."""
    cases = outcome.cases
    results = outcome.results
    by_id = {c.id: c for c in cases}
    swept = swept_parameters(cases)
    swept_names = [p for p, _ in swept]
    reports = set(outcome.reports)
    errors = case_errors(cases, results)
    dist_rows = []
    for key in sorted(errors):
        per = errors[key]
        vals = np.asarray([x for x, _ in per.values()], dtype=float)
        worst_id = max(per, key=lambda cid: (per[cid][0], -by_id[cid].index))
        dist_rows.append({"source": key[0], "variant": key[1], "reference": key[2], "sampling": key[3],
                          "cases": len(per), "median": float(np.median(vals)),
                          "p90": float(np.quantile(vals, 0.9)), "max": float(vals.max()), "worst": worst_id,
                          "worst_report": worst_id in reports})
    worst = []
    for source, lst in worst_by_source(cases, results, max(outcome.spec.worst, 1)).items():
        for cid, x, r in lst:
            worst.append({"source": source, "case": cid, "params": _params_text(by_id[cid], swept_names),
                          "value": x, "quantity": r["quantity"], "variant": r["variant"],
                          "reference": r["reference"], "sampling": r["sampling"], "k_at_max": r.get("k_at_max"),
                          "report": cid in reports})
    failed = []
    for c in cases:
        doc = results.get(c.id)
        if doc is not None and doc["status"] == "error":
            failed.append({"case": c.id, "params": _params_text(c, swept_names), "type": doc["error"]["type"],
                           "message": doc["error"]["message"], "internal": bool(doc["error"].get("internal"))})
    missing = [{"case": c.id, "params": _params_text(c, swept_names), "why": lost.get(c.id, "no result")}
               for c in cases if c.id not in results]
    n_ok = sum(1 for d in results.values() if d["status"] == "ok")
    return {
        "name": outcome.spec.name, "n": len(cases), "ok": n_ok, "failed": failed, "missing": missing,
        "robots": sorted({c.params["robot"] for c in cases}),
        "methods": list(outcome.spec.methods) if outcome.spec.methods else ["(all registered)"],
        "references": list(outcome.spec.references) if outcome.spec.references else ["(all registered)"],
        "swept": [(p, [_fmt(v) for v in values]) for p, values in swept],
        "distribution": dist_rows, "worst": worst, "figures": list(figures), "notes": list(notes),
        "versions": dict(cases[0].versions) if cases else {},
    }


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    esc = [[str(c).replace("|", "\\|") for c in r] for r in rows]
    return ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|",
            *("| " + " | ".join(r) + " |" for r in esc)]


def _case_link_md(cid: str, has_report: bool) -> str:
    return f"[`{cid}`](cases/{cid}/report/report.md)" if has_report else f"`{cid}`"


def render_markdown(d: Mapping[str, Any]) -> str:
    lines = [f"# dynval sweep: {d['name']}", ""]
    lines.append(f"{d['n']} cases: {d['ok']} ok, {len(d['failed'])} failed, {len(d['missing'])} missing. "
                 f"Robots: {', '.join(d['robots'])}. Methods: {', '.join(d['methods'])}. "
                 f"References: {', '.join(d['references'])}.")
    lines.append("")
    lines.append("Versions: " + ", ".join(f"{k} {v}" for k, v in d["versions"].items()) + ".")
    lines.append("")
    lines.append("The tables: `metrics.parquet` / `metrics.csv` (every case's metrics rows, with its parameters in "
                 "`case_*` columns) and `cases.parquet` / `cases.csv` (one row per case, with its status and error).")
    lines += ["", "## Swept parameters", ""]
    if d["swept"]:
        lines += _md_table(["parameter", "values"], [[f"`{p}`", ", ".join(v)] for p, v in d["swept"]])
    else:
        lines.append("None: every case has the same parameters.")
    lines += ["", "## Error distributions by method and variant", "",
              "Case error: the largest `max_rel_error` (max |error| / max |reference|) of a case's rows of that "
              "source, variant, reference and sampling (every quantity and coordinate set). Over the cases:", ""]
    lines += _md_table(["source", "variant", "reference", "sampling", "cases", "median", "90 %", "max", "worst case"],
                       [[r["source"], r["variant"] or "-", r["reference"], r["sampling"], str(r["cases"]),
                         _g(r["median"]), _g(r["p90"]), _g(r["max"]), _case_link_md(r["worst"], r["worst_report"])]
                        for r in d["distribution"]])
    lines += ["", "## Worst cases", "",
              "For each source, the cases with its largest relative error (linked to their report folders "
              "where written):", ""]
    lines += _md_table(["source", "case", "parameters", "max rel. error", "quantity", "variant", "reference",
                        "sampling", "k"],
                       [[w["source"], _case_link_md(w["case"], w["report"]), w["params"], _g(w["value"]),
                         w["quantity"], w["variant"] or "-", w["reference"], w["sampling"], str(w["k_at_max"])]
                        for w in d["worst"]])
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
    lines += ["", "## Figures", ""]
    for n in d["notes"]:
        lines.append(f"- {n}")
    if d["notes"]:
        lines.append("")
    for f in d["figures"]:
        lines += [f"### {f['title']}", "", f"![{f['title']}]({f['file']})", "", f["caption"], ""]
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
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.fail { color: #b42318; } .note { color: #59636e; }
figure { margin: 1rem 0 2rem; } figure img { max-width: 100%; height: auto; border: 1px solid #d0d7de; }
figcaption { color: #59636e; font-size: 0.88rem; }
</style>
</head>
<body><main>
<h1>dynval sweep: {{ d.name }}</h1>
<p>{{ d.n }} cases: {{ d.ok }} ok, <span class="{{ 'fail' if d.failed else '' }}">{{ d.failed|length }} failed</span>,
{{ d.missing|length }} missing. Robots: {{ d.robots|join(', ') }}. Methods: {{ d.methods|join(', ') }}.
References: {{ d.references|join(', ') }}.</p>
<p class="note">Versions: {% for k, v in d.versions.items() %}{{ k }} {{ v }}{{ ', ' if not loop.last }}{% endfor %}.
Tables: <code>metrics.parquet</code> / <code>metrics.csv</code> (every case's metrics rows with its <code>case_*</code>
parameters), <code>cases.parquet</code> / <code>cases.csv</code> (one row per case, status and error).</p>
<h2>Swept parameters</h2>
{% if d.swept %}<div class="tablewrap"><table><thead><tr><th>parameter</th><th>values</th></tr></thead><tbody>
{% for p, v in d.swept %}<tr><td><code>{{ p }}</code></td><td>{{ v|join(', ') }}</td></tr>{% endfor %}
</tbody></table></div>{% else %}<p>None: every case has the same parameters.</p>{% endif %}
<h2>Error distributions by method and variant</h2>
<p class="note">Case error: the largest <code>max_rel_error</code> (max |error| / max |reference|) of a case's rows of
that source, variant, reference and sampling (every quantity and coordinate set). Over the cases:</p>
<div class="tablewrap"><table><thead><tr><th>source</th><th>variant</th><th>reference</th><th>sampling</th><th>cases</th>
<th>median</th><th>90 %</th><th>max</th><th>worst case</th></tr></thead><tbody>
{% for r in d.distribution %}<tr><td>{{ r.source }}</td><td>{{ r.variant or '-' }}</td><td>{{ r.reference }}</td>
<td>{{ r.sampling }}</td><td class="num">{{ r.cases }}</td><td class="num">{{ g(r.median) }}</td>
<td class="num">{{ g(r.p90) }}</td><td class="num">{{ g(r.max) }}</td><td>{{ link(r.worst, r.worst_report) }}</td></tr>
{% endfor %}</tbody></table></div>
<h2>Worst cases</h2>
<p class="note">For each source, the cases with its largest relative error (linked to their report folders where written).</p>
<div class="tablewrap"><table><thead><tr><th>source</th><th>case</th><th>parameters</th><th>max rel. error</th>
<th>quantity</th><th>variant</th><th>reference</th><th>sampling</th><th>k</th></tr></thead><tbody>
{% for w in d.worst %}<tr><td>{{ w.source }}</td><td>{{ link(w.case, w.report) }}</td><td>{{ w.params }}</td>
<td class="num">{{ g(w.value) }}</td><td>{{ w.quantity }}</td><td>{{ w.variant or '-' }}</td><td>{{ w.reference }}</td>
<td>{{ w.sampling }}</td><td class="num">{{ w.k_at_max }}</td></tr>
{% endfor %}</tbody></table></div>
<h2>Failed cases</h2>
{% if d.failed %}<div class="tablewrap"><table><thead><tr><th>case</th><th>parameters</th><th>error</th><th>message</th></tr></thead><tbody>
{% for f in d.failed %}<tr><td><code>{{ f.case }}</code></td><td>{{ f.params }}</td><td class="fail">{{ f.type }}{{ ' (internal)' if f.internal }}</td>
<td>{{ f.message }}</td></tr>{% endfor %}</tbody></table></div>{% else %}<p>None.</p>{% endif %}
{% if d.missing %}<h2>Missing cases</h2><p class="note">No result: rerun the sweep to run them.</p>
<div class="tablewrap"><table><thead><tr><th>case</th><th>parameters</th><th>why</th></tr></thead><tbody>
{% for m in d.missing %}<tr><td><code>{{ m.case }}</code></td><td>{{ m.params }}</td><td>{{ m.why }}</td></tr>{% endfor %}
</tbody></table></div>{% endif %}
<h2>Figures</h2>
{% for n in d.notes %}<p class="note">{{ md(n) }}</p>{% endfor %}
{% for f in d.figures %}<figure id="{{ f.name }}"><img src="data:image/png;base64,{{ images[f.name] }}" alt="{{ f.title }}"
width="{{ f.width }}" height="{{ f.height }}"><figcaption><b>{{ f.title }}.</b> {{ md(f.caption) }}</figcaption></figure>
{% endfor %}
</main></body></html>
"""


def render_html(d: Mapping[str, Any], folder: Path) -> str:
    """One self-contained page (figures inlined) with the content of :func:`render_markdown`."""
    def link(cid: str, has_report: bool) -> Markup:
        code = f"<code>{html.escape(cid)}</code>"
        return Markup(f'<a href="cases/{html.escape(cid)}/report/report.html">{code}</a>' if has_report else code)

    def md(text: str) -> Markup:
        return Markup(re.sub(r"`([^`]+)`", lambda m: f"<code>{m.group(1)}</code>", html.escape(text)))

    images = {f["name"]: base64.b64encode((folder / f["file"]).read_bytes()).decode("ascii") for f in d["figures"]}
    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    return env.from_string(HTML_TEMPLATE).render(d=d, images=images, g=_g, link=link, md=md)


def write_outputs(outcome: SweepOutcome, *, lost: Mapping[str, str] | None = None, figures: bool = True, client=None) -> None:
    """Write the tables, the figures and the summary pages into the sweep folder (each file atomically);
    the figures are drawn on ``client``'s workers when a Dask client is given."""
    out = outcome.out
    lost = lost or {}
    columns, records = metrics_records(outcome.cases, outcome.results)
    write_atomically(out / "metrics.parquet", parquet_bytes(columns, records))
    write_atomically(out / "metrics.csv", csv_text(columns, records))
    ccols, crecs = cases_records(outcome.cases, outcome.results, outcome.reports)
    write_atomically(out / "cases.parquet", parquet_bytes(ccols, crecs))
    write_atomically(out / "cases.csv", csv_text(ccols, crecs))
    tmp = out / f".figures.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        if figures:
            drawn, notes = summary_figures(outcome.cases, case_errors(outcome.cases, outcome.results), tmp / "figures",
                                           client=client, max_figures=outcome.spec.max_figures)
        else:
            drawn, notes = [], ["Figures not drawn (--no-figures)."]
        data = page_data(outcome, lost=lost, figures=drawn, notes=notes)
        write_atomically(out / "summary.md", render_markdown(data))
        write_atomically(out / "summary.html", render_html(data, tmp))
        old = out / "figures"
        if old.exists():
            shutil.rmtree(old)
        if (tmp / "figures").exists():
            (tmp / "figures").rename(old)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
