"""The human pages' content, built once from a study and its figures, and ``report.html``.

:func:`page_content` gathers what both pages show (summary with the study's own findings
(``meta.findings``), the per-pair details, rankings, error budget, the metrics table
grouped by source, figures with captions and the figures that were skipped, notes, conventions,
settings, versions, command); :mod:`dynval.report.markdown` writes it as Markdown and
:func:`render_html` as ONE self-contained HTML page: the template
``templates/report.html.j2`` (jinja2, autoescaped), CSS inline, figures inlined as base64 ``data:``
URIs, no network, nothing that needs a script to be read. A small inline script only adds sorting to
the metrics table's columns and records each figure's natural size on the page (data attributes), a
progressive enhancement.

Nothing here names a method or a reference; everything is iterated from the rows and figures given.
Deterministic: same study and figures, same bytes.
"""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any, Sequence

from . import markdown, summary
from .figures import LEAD_SECTIONS, SECTIONS, FigureFile, SkippedFigure
from .files import versions
from .markdown import DETAILS_INTRO, DETAILS_TITLE, EXIT_TEXT, FINDINGS_TITLE, METRICS_RULE
from .summary import (error_budget, fmt, headline_sentences, rank_variants, ranking_sentences, ranking_table,
                      rows_by_source, summary_sentences, target_sentences, verdict_counts)
from .verdicts import generalized_sections, note_text, study_verdicts

#: Column headers of the metrics table (the Markdown table uses the same).
METRICS_COLUMNS = ("quantity", "unit", "source", "variant", "reference", "sampling", "coordinates",
                   "max abs error", "k at max", "RMS error", "max rel error", "tolerance", "verdict")


def own_sampling(study) -> str:
    """The methods' input sampling: ``paper-fd`` where the study has it, else its first sampling."""
    return "paper-fd" if "paper-fd" in study.samples else sorted(study.samples)[0]


def verdict_text(r) -> str:
    """The verdict in words (``undefined`` says where, and what holds elsewhere)."""
    if r.verdict != "undefined":
        return r.verdict
    ks = ", ".join(str(k) for k in r.undefined_at[:6]) + (" ..." if len(r.undefined_at) > 6 else "")
    return (f"undefined at k = {ks} ({r.verdict_where_defined} elsewhere)" if r.verdict_where_defined
            else f"undefined at k = {ks}")


def metric_cells(r) -> list[str]:
    return [r.quantity, r.unit, r.source, r.variant or "-", r.reference, r.sampling, r.coordinates,
            fmt(r.max_abs_error), "-" if r.k_at_max is None else str(r.k_at_max), fmt(r.rms_error),
            fmt(r.max_rel_error), fmt(r.tolerance), verdict_text(r)]


def metric_groups(rows: Sequence[Any]) -> list[dict[str, Any]]:
    """The rows grouped by source (in row order), with per-group verdict counts."""
    out = []
    for source, rs in rows_by_source(rows):
        counts = verdict_counts(rs)
        out.append({"source": source, "counts": counts, "n": len(rs),
                    "rows": [_metric_row(metric_cells(r), r.verdict,
                                         [r.quantity, r.unit, r.source, r.variant, r.reference, r.sampling,
                                          r.coordinates, _num(r.max_abs_error), _num(r.k_at_max), _num(r.rms_error),
                                          _num(r.max_rel_error), _num(r.tolerance), r.verdict]) for r in rs]})
    return out


#: The metrics table's numeric columns (their cells get class="num").
_NUMERIC = range(7, 12)
#: markupsafe's escaping (the template's autoescape) as one translation table.
_HTML = str.maketrans({"&": "&amp;", "<": "&lt;", ">": "&gt;", "'": "&#39;", '"': "&#34;"})


def _escape(value: Any) -> str:
    """``markupsafe.escape(value)`` as a str, what the page's template writes for ``{{ value }}``."""
    if type(value) is not str and hasattr(value, "__html__"):
        return value.__html__()
    return str(value).translate(_HTML)


def _metric_row(cells: list[Any], verdict: str, sort: list[Any]) -> dict[str, Any]:
    """A metrics-table row: its cells, verdict and sort keys, and ``html``, the row's ``<tr>`` (escaped as the
    page's template escapes; written here, not by a template loop: a report has thousands of rows)."""
    from markupsafe import Markup  # jinja2's safe-string type; only the HTML page needs it

    last = len(cells) - 1
    v = _escape(verdict)
    tds = []
    for i, (c, key) in enumerate(zip(cells, sort)):
        if i == last:
            tds.append(f'<td class="verdict {v}" data-sort="{_escape(key)}"><span class="badge">{_escape(c)}</span></td>')
        else:
            numeric = ' class="num"' if i in _NUMERIC else ""
            tds.append(f'<td{numeric} data-sort="{_escape(key)}">{_escape(c)}</td>')
    return {"cells": cells, "verdict": verdict, "sort": sort, "html": Markup(f'<tr class="metric {v}">{"".join(tds)}</tr>')}


def _num(x) -> str:
    return "" if x is None else repr(float(x))


def _ranking_intro() -> str:

    return getattr(markdown, "RANKING_INTRO", "Every source's variants ranked by their errors.")


def _rankings(rows) -> list[tuple[str, str, list[str], Any]]:
    """(source, reference, samplings, scores) of the variant rankings, as report.md lists them."""

    if hasattr(summary, "merged_rankings"):
        return [(src, ref, list(samplings), scores) for src, ref, samplings, scores, _ in summary.merged_rankings(rows)]
    return [(src, ref, [smp], scores) for (src, ref, smp), scores, _ in rank_variants(rows)]


def page_content(study, figures: Sequence[FigureFile | SkippedFigure] | None = None) -> dict[str, Any]:
    """Everything the pages show, as plain data (strings, numbers, lists, dicts)."""

    robot = study.robot
    samples = next(iter(study.samples.values()))
    own = own_sampling(study)
    rows = list(study.rows)
    counts = {v: sum(r.verdict == v for r in rows) for v in ("pass", "fail", "undefined")}
    ranked = _rankings(rows)
    rankings = []
    for source, reference, samplings, scores in ranked:
        header, body = ranking_table(scores)
        rankings.append({"title": f"{source} against {reference}, {' and '.join(samplings)} samples",
                         "header": header, "rows": [[c.strip("`") for c in row] for row in body]})
    budget = []
    for b in (error_budget(rows, own_sampling=own) if len(study.samples) > 1 else ()):  # one sampling: no budget
        budget.append([b.source, b.variant or "-", b.reference, f"{b.quantity} ({b.coordinates})", b.unit,
                       fmt(b.same.max_abs_error) if b.same else "-", fmt(b.exact.max_abs_error) if b.exact else "-",
                       str(b.exact.k_at_max) if b.exact and b.exact.k_at_max is not None else "-"])
    sections = []
    figures = list(figures or ())
    for key, heading in SECTIONS.items():
        items = [f for f in figures if f.section == key]
        if items:
            sections.append({"key": key, "heading": heading, "lead": key in LEAD_SECTIONS,
                             "figures": [_figure_dict(f) for f in items if isinstance(f, FigureFile)],
                             "skipped": [_figure_dict(f) for f in items if isinstance(f, SkippedFigure)]})
    verdicts = study_verdicts(study)
    return {
        "verdicts": [{"head": head, "text": text, "state": _state(head)} for head, text in verdicts.statements()],
        "exit_text": EXIT_TEXT.format(code=verdicts.exit_code),
        "generalized": [{"title": g.title, "paragraphs": list(g.paragraphs), "header": list(g.header),
                         "rows": [list(r) for r in g.table]} for g in generalized_sections(verdicts, rows)],
        "title": study.meta.title or f"dynval report: {robot.name} on {study.trajectory}",
        "intro": (f"Robot `{robot.name}`" + (f" (model `{robot.model_label}`)" if robot.model_label else "")
                  + f" from `{robot.source}`; trajectory `{study.trajectory}`, {samples.n} samples; samplings "
                  + ", ".join(f"`{s}`" for s in sorted(study.samples)) + "."),
        "headline": headline_sentences(rows, own_sampling=own, marks=study.meta.marks),
        "findings": [str(f) for f in study.meta.findings],
        "findings_title": FINDINGS_TITLE,
        "details": summary_sentences(rows, own_sampling=own),
        "details_title": DETAILS_TITLE,
        "details_intro": DETAILS_INTRO,
        "simulations": target_sentences(rows),
        "not_run": [{"id": k, "why": note_text(k, study.notes[k])} for k in sorted(study.notes) if k not in verdicts.not_applicable],
        "warnings": list(study.meta.warnings),
        "counts": counts,
        "n_rows": len(rows),
        "ranking_sentences": ranking_sentences(rows) if ranked else [],
        "ranking_intro": _ranking_intro(),
        "rankings": rankings,
        "budget": budget,
        "columns": list(METRICS_COLUMNS),
        "groups": metric_groups(rows),
        "open_limit": 60,  # groups with more rows start folded (the page stays readable with hundreds of rows)
        "sections": sections,
        "figures_written": sum(isinstance(f, FigureFile) for f in figures),
        "figures_skipped": sum(isinstance(f, SkippedFigure) for f in figures),
        "conventions": list(study.meta.conventions) + list(GENERIC_CONVENTIONS),
        "settings": [f"{k} = {v}" for k, v in study.settings.report.items()]
        + [f"tolerance ({k}) = {v}" for k, v in vars(study.tolerance).items()],
        "versions": [f"{k} {v}" for k, v in versions().items()],
        "command": study.command,
    }


def _state(head: str) -> str:
    """The badge class of a verdict line: pass (agree, hold), fail (disagree, drift), else undefined."""
    words = head.lower()
    if "disagree" in words or "drift" in words:
        return "fail"
    if "agree" in words or "hold" in words:
        return "pass"
    return "undefined" if "not run" in words else "method"


GENERIC_CONVENTIONS = (
    "Units SI: N*m, N, kg*m^2, rad/s, rad/s^2, m, J; angles in rad (degrees only where a figure says so).",
    "`coordinates`: `absolute` = the paper's link angles phi against the x-axis and the generalized forces "
    "conjugate to them; `relative` = Pinocchio's joint angles q and joint torques; `joint` = joint coordinates "
    "of other arms.",
    "`sampling`: the samples the *reference* was fed; methods always run on their own input samples.",
    METRICS_RULE,
)


def _figure_dict(f: FigureFile | SkippedFigure) -> dict[str, Any]:
    if isinstance(f, FigureFile):
        return {"name": f.name, "title": f.title, "see": f.see, "caption": f.caption, "file": f.file,
                "width": f.width, "height": f.height}
    return {"name": f.name, "title": f.title, "reason": f.reason}


def _environment():
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("dynval.report", "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"], default=True),
                             trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
                             undefined=jinja2.StrictUndefined)
    env.filters["code"] = _code_spans
    return env


def _code_spans(text: str):
    """Escape ``text`` and turn `...` spans into <code> (the sentences use Markdown's backticks)."""
    from markupsafe import Markup, escape

    parts = str(text).split("`")
    out = []
    for i, part in enumerate(parts):
        out.append(f"<code>{escape(part)}</code>" if i % 2 == 1 and i < len(parts) - 1 else str(escape(part)))
    if len(parts) % 2 == 0:  # an unmatched backtick: keep it literally
        out[-1] = "`" + out[-1]
    return Markup("".join(out))


def render_html(study, figures: Sequence[FigureFile | SkippedFigure] | None = None, *,
                folder: Path | None = None) -> str:
    """``report.html``: one self-contained page; PNGs are read from ``folder`` and inlined."""
    content = page_content(study, figures)
    images: dict[str, str] = {}
    if folder is not None:
        for section in content["sections"]:
            for f in section["figures"]:
                data = (Path(folder) / f["file"]).read_bytes()
                images[f["name"]] = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
    for section in content["sections"]:
        for f in section["figures"]:
            f["src"] = images.get(f["name"], f["file"])
    return _environment().get_template("report.html.j2").render(**content)


__all__ = ["METRICS_COLUMNS", "metric_cells", "metric_groups", "page_content", "render_html", "verdict_text"]
