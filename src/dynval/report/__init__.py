"""Writing a study's report folder: metrics.json, series.csv, report.md (atomically)."""

from __future__ import annotations

from pathlib import Path

from .files import dumps_json, metrics_document, series_csv, write_folder_atomically, write_text
from .markdown import render_markdown


def write_report(study, out: str | Path, *, force: bool = False) -> Path:
    """Write the report folder ``out`` for ``study``; returns its path.

    The folder is filled as a temporary sibling and renamed into place. Refuses (OutputError) a path
    that is a file, a folder dynval did not write, or an existing report unless ``force``.
    """

    def fill(tmp: Path) -> None:
        write_text(tmp / "metrics.json", dumps_json(metrics_document(study)))
        write_text(tmp / "series.csv", series_csv(study.series))
        write_text(tmp / "report.md", render_markdown(study))

    return write_folder_atomically(Path(out), fill, force=force)


__all__ = ["write_report"]
