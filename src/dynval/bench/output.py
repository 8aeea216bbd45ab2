"""The benchmark's outputs: terminal tables, the Markdown summary, the per-robot plot and JSON."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..io import dumps_json, write_atomically
from .common import BARE, COST, PIPELINE, STAT

# --- output ----------------------------------------------------------------------------------------

def _fmt_time(s: float | None) -> str:
    if s is None:
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if s >= scale:
            return f"{s / scale:.3g} {unit}"
    return f"{s / 1e-9:.3g} ns"


def _fmt_bytes(b: float | None) -> str:
    if b is None:
        return "-"
    return f"{b:.3g} B" if b < 1e4 else f"{b / 1e3:.3g} kB"


def table_rows(doc: dict[str, Any], sizes: Sequence[int]) -> list[list[str]]:
    """[item, kind, CPU per sample at each size, ratio to bare and wall/CPU at the largest size, B/sample, note]."""
    rows = []
    for it in doc.get("items", ()):
        by_n = {e["n"]: e for e in it["sizes"]}
        cells = [it["id"], it["kind"]]
        for n in sizes:
            e = by_n.get(n)
            if e is None or e.get("status") != "measured":
                cells.append({"capped": "capped", "skipped": "n/a", "error": "error"}.get(
                    (e or {}).get("status", ""), "-"))
                continue
            cells.append(_fmt_time(e[COST][STAT]))
        measured = [e for e in it["sizes"] if e.get("status") == "measured"]
        last = measured[-1] if measured else None
        cells.append(f"{last['ratio_to_bare']:.3g}x" if last and "ratio_to_bare" in last else "-")
        cells.append(f"{last['run_s']['median'] / last['cpu_s']['median']:.2g}" if last and last["cpu_s"]["median"] > 0
                     else "-")
        cells.append(_fmt_bytes(last.get("bytes_per_sample")) if last else "-")
        note = it["reason"] if it["status"] != "ok" else "; ".join(x for x in (it.get("note"), it.get("capped")) if x)
        if it["variants"] > 1:
            note = (f"{it['variants']} variants per call" + (f"; {note}" if note else ""))
        cells.append(note)
        rows.append(cells)
    return rows


def _n_label(n: int) -> str:
    exp = int(round(np.log10(n))) if n > 0 else 0
    return f"N=1e{exp}" if 10**exp == n else f"N={n}"


def print_tables(docs: Sequence[dict[str, Any]], targets: Sequence[dict[str, Any]], sizes: Sequence[int],
                 paper: dict[str, Any] | None = None, *, file=None) -> None:
    """The results as rich tables (one per robot, then the paper study and the targets)."""
    from rich.console import Console
    from rich.table import Table

    out = file or sys.stdout
    tty = bool(getattr(out, "isatty", lambda: False)())
    console = Console(file=out, highlight=False, soft_wrap=False, width=None if tty else 200)
    for doc in docs:
        stem = doc["robot"]["file"]
        if doc.get("status") != "ok":
            console.print(f"{stem}: not benchmarked ({doc.get('reason', '')})")
            continue
        table = Table(title=f"{stem}: CPU time per sample (median of the repeats); x bare = that / bare {BARE} "
                            "(1 thread) at the item's largest N; wall/cpu = how much the machine's load added",
                      title_justify="left")
        for col, justify in (("item", "left"), ("kind", "left"), *[(_n_label(n), "right") for n in sizes],
                             ("x bare", "right"), ("wall/cpu", "right"), ("mem/sample", "right"),
                             ("note", "left")):
            table.add_column(col, justify=justify, overflow="fold")
        for cells in table_rows(doc, sizes):
            table.add_row(*cells)
        console.print(table)
    if paper and "study_total_s" in paper:
        line = (f"paper study (both trajectories, literal, no files): {paper['study_total_s']:.3g} s wall, "
                f"{paper['study_total_cpu_s']:.3g} s CPU")
        if "with_figures_total_s" in paper:
            line += f"; with write_report and figures: {paper['with_figures_total_s']['median']:.3g} s wall"
        if "with_figures_error" in paper:
            line += f"; write_report failed: {paper['with_figures_error']}"
        console.print(line)
    elif paper:
        console.print(f"paper study: {paper.get('error', 'not measured')}")
    if targets:
        table = Table(title="targets", title_justify="left")
        for col in ("target", "robot", "what", "value", "limit", "met"):
            table.add_column(col, overflow="fold")
        for t in targets:
            if t["id"].startswith("linear") and t["met"]:
                continue  # only failing linearity checks are listed (all are in the JSON)
            value = "-" if t["value"] is None else f"{t['value']:.3g}"
            met = {True: "yes", False: "NO", None: "?"}[t["met"]]
            table.add_row(t["id"], t["robot"], t["what"] + (f" ({t['note']})" if t["note"] else ""), value,
                          f"{t['comparison']} {t['limit']:g}", met)
        linear = [t for t in targets if t["id"].startswith("linear")]
        console.print(table)
        console.print(f"linearity checks: {sum(bool(t['met']) for t in linear)} of {len(linear)} within "
                      "1.5x (failures listed above)")


def markdown_summary(docs: Sequence[dict[str, Any]], targets: Sequence[dict[str, Any]],
                     paper: dict[str, Any] | None = None) -> str:
    """A compact Markdown summary (for the README): per robot, each measured item's CPU time per sample at
    N = 10^4 and at its largest N, its ratio to bare there; then the paper study and the targets."""
    lines = []
    for doc in docs:
        if doc.get("status") != "ok":
            lines += [f"**{doc['robot']['file']}**: not benchmarked ({doc.get('reason', '')})", ""]
            continue
        m = doc["machine"]
        lines += [f"**{doc['robot']['file']}** ({doc['robot']['nv']} dof; {m['cpu_model']}, {m['cpus_available']} CPUs, "
                  f"load average {doc['load_average_at_start'][0]:.1f} at the start)", "",
                  "| item | kind | CPU/sample at N=1e4 | at largest N | largest N | x bare there | note |",
                  "|---|---|---:|---:|---:|---:|---|"]
        for it in doc["items"]:
            measured = [e for e in it["sizes"] if e.get("status") == "measured"]
            if not measured:
                continue
            at4 = next((e for e in measured if e["n"] == 10_000), None)
            last = measured[-1]
            note = "; ".join(x for x in (it.get("note"), it.get("capped")) if x)
            note = note.replace("|", "/")
            lines.append(f"| {it['id']} | {it['kind']} | {_fmt_time(at4[COST][STAT]) if at4 else '-'} | "
                         f"{_fmt_time(last[COST][STAT])} | {last['n']:.0e} | "
                         f"{last.get('ratio_to_bare', float('nan')):.3g} | {note} |")
        skipped = [it["id"] for it in doc["items"] if it["status"] != "ok"]
        if skipped:
            lines.append(f"\nNot applicable here: {', '.join(skipped)}.")
        lines.append("")
    if paper and "study_total_s" in paper:
        text = (f"Paper study (every method, variant and reference, both trajectories, literal model, no files): "
                f"{paper['study_total_cpu_s']:.3g} s CPU, {paper['study_total_s']:.3g} s wall")
        if "with_figures_total_s" in paper:
            text += f"; with `write_report` and its figures: {paper['with_figures_total_s']['median']:.3g} s wall"
        lines += [text + ".", ""]
    if targets:
        lines += ["| target | robot | value | limit | met |", "|---|---|---:|---:|---|"]
        for t in targets:
            if t["id"].startswith("linear"):
                continue
            value = "-" if t["value"] is None else f"{t['value']:.3g}"
            lines.append(f"| {t['id']} | {t['robot']} | {value} | {t['comparison']} {t['limit']:g} | "
                         f"{ {True: 'yes', False: 'no', None: '?'}[t['met']]} |")
        linear = [t for t in targets if t["id"].startswith("linear")]
        bad = [f"{t['robot']}: {t['what']} = {t['value']:.3g}" for t in linear if t["met"] is False]
        lines += ["", f"Linear cost (per-sample CPU time at the largest N / at N/100 <= 1.5, and the same for bytes "
                      f"per sample): {sum(bool(t['met']) for t in linear)} of {len(linear)} checks pass"
                  + (f"; not: {'; '.join(bad)}." if bad else ".")]
    return "\n".join(lines) + "\n"


#: Matplotlib settings of the plots (fixed, independent of the user's matplotlibrc).
PLOT_STYLE = {"font.family": "DejaVu Sans", "font.size": 8.0, "axes.grid": True, "grid.alpha": 0.35,
              "lines.linewidth": 1.2, "lines.markersize": 3.5, "legend.fontsize": 6.5, "axes.unicode_minus": True,
              "svg.hashsalt": "dynval", "path.simplify": False}
PLOT_DPI = 100
KIND_STYLE = {"method": "-", "reference": "-.", "pipeline": "-", "baseline": "--"}
KIND_MARKER = {"method": "o", "reference": "s", "pipeline": "D", "baseline": "^"}


def plot(doc: dict[str, Any], path: Path) -> Path:
    """Log-log plot of the per-sample median time against N for every measured item (PNG, no metadata)."""
    import matplotlib

    if matplotlib.get_backend().lower() != "agg":
        matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    colors = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#8c564b", "#7f7f7f",
              "#bcbd22", "#17becf", "#9467bd", "#F0E442", "#ff9896", "#98df8a", "#c5b0d5", "#c49c94", "#f7b6d2")
    with matplotlib.rc_context({**matplotlib.rcParamsDefault, **PLOT_STYLE}):
        fig = Figure(figsize=(10.0, 6.0), dpi=PLOT_DPI)
        ax = fig.add_subplot(1, 1, 1)
        drawn = 0
        for i, it in enumerate(doc.get("items", ())):
            pts = [(e["n"], e[COST][STAT], e[COST]["min"], e[COST]["max"])
                   for e in it["sizes"] if e.get("status") == "measured"]
            if not pts:
                continue
            n, med, lo, hi = (np.array(c, dtype=float) for c in zip(*pts))
            color = colors[i % len(colors)]
            style = KIND_STYLE.get(it["kind"], "-")
            width = 2.4 if it["id"] in (BARE, PIPELINE) else 1.2
            ax.plot(n, med, style, marker=KIND_MARKER.get(it["kind"], "o"), color=color, linewidth=width,
                    label=f"{it['id']} ({it['kind']})")
            ax.fill_between(n, lo, hi, color=color, alpha=0.15, linewidth=0)
            drawn += 1
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("N (samples)")
        ax.set_ylabel("CPU time per sample (s), median; band: min to max")
        ax.set_title(f"{doc['robot']['file']}: CPU time per sample against N")
        if drawn:
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
        fig.subplots_adjust(left=0.08, right=0.68, top=0.93, bottom=0.09)
        fig.savefig(path, format="png", dpi=PLOT_DPI, metadata={"Software": None})
    return path


def write_json(doc: dict[str, Any], path: Path) -> Path:
    """``doc`` as indented JSON (no NaN: a non-finite number is null), written atomically."""
    return write_atomically(path, dumps_json(doc, nonfinite_as_null=True))
