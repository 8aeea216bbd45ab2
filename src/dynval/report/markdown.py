"""report.md: summary (with a study's own findings), per-pair details, error budget, metrics table, notes,
conventions, settings, versions, command."""

from __future__ import annotations

from .figures import LEAD_SECTIONS, SECTIONS, FigureFile, SkippedFigure
from .files import versions
from .summary import (error_budget, fmt, headline_sentences, merged_rankings, ranking_sentences, ranking_table,
                      summary_sentences, target_sentences)
from .verdicts import generalized_sections, note_text, study_verdicts


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


#: How a row's numbers relate (the Metrics section; report.html's conventions say the same).
METRICS_RULE = ("error = method - reference; max rel error = max |error| / scale, the scale being the largest |value| "
                "of the quantity's family over the trajectory (the mass matrix: its largest entry; a joint's torque: "
                "its largest, floored at 1e-3 of the family's largest and of the arm's gravity torque); verdict `pass` "
                "when max |error| <= tolerance and max rel error <= rel tolerance (each widened by a simulation's "
                "estimated integration error), `undefined` when the quantity does not exist at some samples (listed).")

#: What the exit code says, under the verdicts.
EXIT_TEXT = ("Exit code {code}: 0 when the engines agree (or did not run) and the simulations hold (or did not run), "
             "whatever the methods do (a method that fails is the finding, not an error); 3 when the engines disagree "
             "or a simulation drifts; 2 for bad input.")


def verdict_lines(verdicts) -> list[str]:
    """The verdict block of report.md: one bullet per verdict, the verdict in bold, then the exit code."""
    out = [f"- **{head}**: {text}" for head, text in verdicts.statements()]
    return out + ["", EXIT_TEXT.format(code=verdicts.exit_code)]


def metrics_table_rows(study) -> list[list[str]]:
    out = []
    for r in study.rows:
        verdict = r.verdict
        if r.verdict == "undefined":
            ks = ", ".join(str(k) for k in r.undefined_at[:6]) + (" ..." if len(r.undefined_at) > 6 else "")
            verdict = f"undefined at k = {ks} ({r.verdict_where_defined} elsewhere)" if r.verdict_where_defined \
                else f"undefined at k = {ks}"
        out.append([r.quantity, r.unit, r.source, r.variant or "-", r.reference, r.sampling, r.coordinates,
                    fmt(r.max_abs_error), "-" if r.k_at_max is None else str(r.k_at_max), fmt(r.rms_error),
                    fmt(r.max_rel_error), fmt(r.tolerance), verdict])
    return out


#: The summary's list of a study's own findings (``meta.findings``: short sentences with their numbers).
FINDINGS_TITLE = "This study's findings (the longer explanations are under Conventions):"
#: The section of the per-pair sentences, below the summary.
DETAILS_TITLE = "Details: every source against every reference"
DETAILS_INTRO = ("One statement per source, reading and reference. An absolute error is compared only with errors of "
                 "the same unit (max |error| per unit); where one row is picked among several units, it is the one "
                 "with the largest relative error (|error| / the scale of its quantity's family over the trajectory) and the "
                 "sentence says so.")

#: What the ranking section measures (report.md and report.html say the same).
RANKING_INTRO = ("For every source with several variants (readings of an ambiguous formula), against each "
                 "reference and sampling: each quantity's RMS and largest error relative to the reference's "
                 "scale (|error| / scale, %); the score is the geometric mean of the RMS ones over the "
                 "quantities in which the variants differ (RMS, so that one start-up or corner sample does not "
                 "decide alone).")

METRICS_HEADER = ["quantity", "unit", "source", "variant", "reference", "sampling", "coordinates",
                  "max abs error", "k at max", "RMS error", "max rel error", "tolerance", "verdict"]


def render_markdown(study, figures=None) -> str:
    """The human report as Markdown text (deterministic).

    ``figures``: the :class:`~dynval.report.figures.FigureFile` / ``SkippedFigure`` list of the report
    (None: a report without figures); figures are linked as ``figures/NAME.png`` with their captions,
    skipped ones get a line saying why.
    """
    robot = study.robot
    samples = next(iter(study.samples.values()))
    title = study.meta.title or f"dynval report: {robot.name} on {study.trajectory}"
    lines = [f"# {title}", ""]
    lines += [f"Robot `{robot.name}`" + (f" (model `{robot.model_label}`)" if robot.model_label else "")
              + f" from `{robot.source}`; trajectory `{study.trajectory}`, {samples.n} samples; "
              f"samplings {', '.join(f'`{s}`' for s in sorted(study.samples))}.", ""]
    lines += ["## Summary", ""]
    verdicts = study_verdicts(study)
    lines += verdict_lines(verdicts) + [""]
    own = "paper-fd" if "paper-fd" in study.samples else sorted(study.samples)[0]  # the methods' input
    head = headline_sentences(study.rows, own_sampling=own, marks=study.meta.marks)
    lines += [head[0], ""]
    lines += [f"- {s}" for s in head[1:]]
    lines += [f"- **`{k}` did not run**: {note_text(k, study.notes[k])}." for k in sorted(study.notes)
              if k not in verdicts.not_applicable]  # a method that does not apply: one line, in the verdicts
    lines += [f"- **Warning**: {w}." for w in study.meta.warnings]
    lines.append("")
    for section in generalized_sections(verdicts, study.rows):
        lines += [f"## {section.title}", ""]
        lines += [p + "\n" for p in section.paragraphs]
        lines += _table(list(section.header), [list(r) for r in section.table]) + [""]
    found = list(study.meta.findings)
    if found:
        lines += [f"**{FINDINGS_TITLE}**", ""] + [f"- {f}" for f in found] + [""]
    sentences = summary_sentences(study.rows, own_sampling=own)
    if sentences:
        lines += [f"## {DETAILS_TITLE}", "", DETAILS_INTRO, ""]
        lines += [f"- {s}" for s in sentences]
        lines.append("")


    drift = target_sentences(study.rows)
    if drift:
        lines += ["## Simulations against the motion asked for", "",
                  "Forward-dynamics references integrate the arm's equations of motion; each is compared here with "
                  "the motion it was asked to follow (source `plan`: the samples' own C, speeds and energy, or "
                  "for a free coast its energy at k = 1). Largest |error| over the samples.", ""]
        lines += [f"- {s}" for s in drift]
        lines.append("")
    if figures is not None:
        lines += figure_sections(figures, lead=True)

    ranked = merged_rankings(study.rows)
    if ranked:
        lines += ["## Readings ranked by error", "", RANKING_INTRO, ""]
        lines += [f"- {s}" for s in ranking_sentences(study.rows)]
        lines.append("")
        for source, reference, samplings, scores, _ in ranked:
            lines += [f"### `{source}` against `{reference}`, " + " and ".join(f"`{x}`" for x in samplings)
                      + " samples", ""]
            header, body = ranking_table(scores)
            lines += _table(header, body)
            lines.append("")

    budget = error_budget(study.rows, own_sampling=own) if len(study.samples) > 1 else []
    if budget:
        lines += ["## Error budget: formula vs finite differences", "",
                  "Each line is one output of one method. *Same samples*: the reference is fed exactly the "
                  "samples the method used, so the error is the method's formula alone. *Exact samples*: the "
                  "reference uses the exact derivatives of the path, so the error is formula plus finite "
                  "differences. Max |error| where defined.", ""]
        rows = []
        for b in budget:
            rows.append([b.source, b.variant or "-", b.reference, f"{b.quantity} ({b.coordinates})", b.unit,
                         fmt(b.same.max_abs_error) if b.same else "-",
                         fmt(b.exact.max_abs_error) if b.exact else "-",
                         (str(b.exact.k_at_max) if b.exact and b.exact.k_at_max is not None else "-")])
        lines += _table(["source", "variant", "reference", "quantity", "unit", "same samples",
                         "exact samples", "k at max (exact)"], rows)
        lines.append("")

    lines += ["## Metrics", "",
              f"{METRICS_RULE}", ""]
    lines += _table(METRICS_HEADER, metrics_table_rows(study))
    lines.append("")
    if figures is not None:
        lines += figure_sections(figures, lead=False)
    if study.notes:
        lines += ["## Not run", ""]
        lines += [f"- `{k}`: {note_text(k, study.notes[k])}" for k in sorted(study.notes)]
        lines.append("")
    conventions = list(study.meta.conventions)
    lines += ["## Conventions", ""]
    lines += [f"- {c}" for c in conventions]
    lines += ["- Units SI: N*m, N, kg*m^2, rad/s, rad/s^2, m, J; angles in rad.",
              "- `coordinates`: `absolute` = the paper's link angles phi against the x-axis and the generalized "
              "forces conjugate to them; `relative` = Pinocchio's joint angles q and joint torques; `joint` = "
              "joint coordinates of other arms.",
              "- `sampling`: the samples the *reference* was fed; methods always run on their own input "
              "samples.", ""]
    lines += ["## Settings", ""]
    lines += [f"- {k} = {v}" for k, v in study.settings.report.items()]
    lines += [f"- tolerance ({k}) = {v}" for k, v in vars(study.tolerance).items()]
    lines += ["", "## Versions", ""]
    lines += [f"- {k} {v}" for k, v in versions().items()]
    lines += ["", "## Command", "", f"    {study.command}", ""]
    return "\n".join(lines)


def figure_sections(figures, *, lead: bool | None = None) -> list[str]:
    """Markdown of the figures: one section per figure section, skipped figures first (one line each);
    ``lead``: only the sections shown after the summary (True) or only the others (False)."""

    lines: list[str] = []
    for key, heading in SECTIONS.items():
        if lead is not None and (key in LEAD_SECTIONS) != lead:
            continue
        items = [f for f in figures if f.section == key]
        if not items:
            continue
        lines += [f"## {heading}", ""]
        skipped = [f for f in items if isinstance(f, SkippedFigure)]
        lines += [f"- **{_md(f.title)}**: skipped, {_md(f.reason)}." for f in skipped]
        if skipped:
            lines.append("")
        for f in items:
            if isinstance(f, FigureFile):
                head = [f"**{_md(f.title)}.** {_md(f.see)}", ""] if f.see else []
                body = [_md(f.caption)] if f.see else [f"**{_md(f.title)}.** {_md(f.caption)}"]
                lines += [f"![{_md(f.title)}]({f.file})", "", *head, *body, ""]
    return lines


def _md(text: str) -> str:
    """Plain text for Markdown: asterisks (J*, N*m) and underscores escaped, backtick spans kept."""
    return str(text).replace("\\", "\\\\").replace("*", "\\*").replace("_", "\\_")
