"""Writing a study's report folder: metrics.json, series.csv, report.md, report.html, figures/ (atomically)."""

from __future__ import annotations

from pathlib import Path

from . import engine_figures  # noqa: F401  (registers the figures every report draws first)
from .figures import figure_choice, write_figures
from .files import dumps_json, metrics_document, series_csv_chunks, write_folder_atomically, write_text
from .markdown import render_markdown
from .pages import render_html


def write_report(study, out: str | Path, *, force: bool = False, figures: str | bool = "default", html: bool = True,
                 workers: int | None = None, progress=None, drawing=None) -> Path:
    """Write the report folder ``out`` for ``study``; returns its path.

    The folder is filled as a temporary sibling and renamed into place. Refuses (OutputError) a path
    that is a file, a folder dynval did not write, or an existing report unless ``force``.

    Args:
        figures: which ``figures/*.png`` to draw and show in the pages: ``default`` (the engines, the
            simulations and the study's figure set), ``all`` (also every error plot) or ``none`` (the
            numbers and pages only, fast); True is ``default``, False ``none``
            (:data:`~dynval.report.figures.FIGURE_CHOICES`).
        html: write ``report.html`` (one self-contained page) next to ``report.md``.
        workers: processes drawing the figures (default: the CPUs available, at most 4).
        progress: ``progress(label, done, total)`` after each figure (e.g. a progress bar).
        drawing: drawing processes started before the study (:func:`~dynval.report.figures.start_drawing`),
            which then draw the figures (``workers`` is theirs); None: processes forked when the figures are drawn.
    """

    which = figure_choice(figures)

    def fill(tmp: Path) -> None:
        early = drawing is not None and which != "none"
        if early:  # drawn while the tables are written
            drawing.start(study, tmp / "figures", which=which)
        write_text(tmp / "metrics.json", dumps_json(metrics_document(study)))
        write_text(tmp / "series.csv", series_csv_chunks(study.series))
        drawn = None
        if early:
            drawn = drawing.results(progress)
        elif which != "none":
            drawn = write_figures(study, tmp / "figures", workers=workers, which=which, progress=progress)
        write_text(tmp / "report.md", render_markdown(study, drawn))
        if html:

            write_text(tmp / "report.html", render_html(study, drawn, folder=tmp))

    return write_folder_atomically(Path(out), fill, force=force)


__all__ = ["write_report"]
