"""What the command line shows: a short summary table (rich) and progress for long runs.

The table has one line per source (method, or a reference checked by another), iterating over the rows
it is given: how many rows, their verdicts, and the largest relative error on the source's own samples
and on the other samplings. Progress goes to stderr and only when stderr is a terminal, so that tests,
pipes and CI logs stay clean.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import Any, Callable, Iterator, Sequence

from .pages import own_sampling
from .summary import fmt, rows_by_source, verdict_counts
from .verdicts import note_text, study_verdicts


def _pct(x: float | None) -> str:
    return "-" if x is None else fmt(100 * x)


def summary_rows(rows: Sequence[Any], *, own_sampling: str = "paper-fd") -> list[list[str]]:
    """[source, rows, pass, fail, undefined, largest rel. error on own samples, on other samples]."""
    out = []
    for source, rs in rows_by_source(rows):
        counts = verdict_counts(rs)

        def worst(sel):
            vals = [r.max_rel_error for r in sel if r.max_rel_error is not None]
            return max(vals) if vals else None

        out.append([source, str(len(rs)), str(counts["pass"]), str(counts["fail"]), str(counts["undefined"]),
                    _pct(worst([r for r in rs if r.sampling == own_sampling])),
                    _pct(worst([r for r in rs if r.sampling != own_sampling]))])
    return out


def verdict_block(study) -> list[str]:
    """The verdict lines the terminal prints first (plain text: Markdown's backticks dropped)."""
    return [line.replace("`", "") for line in study_verdicts(study).lines()]


def print_summary(study, report_path, *, file=None) -> None:
    """Print the verdicts, the summary table and the report's path (to ``file``, default stdout)."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table


    out = file or sys.stdout
    tty = bool(getattr(out, "isatty", lambda: False)())
    console = Console(file=out, highlight=False, soft_wrap=True, width=None if tty else 120)
    own = own_sampling(study)
    counts = verdict_counts(study.rows)
    for line in verdict_block(study):
        console.print(escape(line))
    table = Table(title=f"{study.robot.name} on {study.trajectory}: {len(study.rows)} rows", title_justify="left")
    for name, justify in (("source", "left"), ("rows", "right"), ("pass", "right"), ("fail", "right"),
                          ("undefined", "right"), (f"worst % ({own})", "right"), ("worst % (other)", "right")):
        table.add_column(name, justify=justify, no_wrap=True)
    for cells in summary_rows(study.rows, own_sampling=own):
        cells[2] = f"[green]{cells[2]}[/green]"
        cells[3] = f"[red]{cells[3]}[/red]" if cells[3] != "0" else cells[3]
        cells[4] = f"[yellow]{cells[4]}[/yellow]" if cells[4] != "0" else cells[4]
        table.add_row(*cells)
    console.print(table)
    console.print("worst %: the largest relative error (max |error| / the scale of its quantity's family) of the "
                  "source's rows, on "
                  f"the methods' own '{own}' samples and on the other samplings")
    console.print(f"{len(study.rows)} rows: {counts['pass']} pass, {counts['fail']} fail, "
                  f"{counts['undefined']} undefined")
    for line in note_lines(study.notes):
        console.print(escape(line))  # notes hold text like ".[mujoco]", not markup
    console.print(escape(f"report: {report_path / 'report.md'}"))
    if (report_path / "report.html").is_file():
        console.print(escape(f"report: {report_path / 'report.html'}"))


def print_failures(study, *, file=None, limit: int = 20) -> int:
    """On ``file`` (default stderr), one line per row that makes the verdicts fail (an engine row that
    disagrees, a judged simulation row that drifts; at most ``limit``); returns the exit code
    (:attr:`~dynval.report.verdicts.Verdicts.exit_code`)."""
    out = file or sys.stderr
    verdicts = study_verdicts(study)
    failing = [r for r in (*verdicts.engines.rows, *verdicts.simulations.rows)
               if (r.verdict_where_defined or r.verdict) == "fail"]
    for r in failing[:limit]:
        rel = "no scale" if r.max_rel_error is None else f"{r.max_rel_error:.3g} of its scale"
        print(f"dynval: FAIL: {r.quantity} ({r.coordinates}, {r.sampling}): {r.source} vs {r.reference} differ by "
              f"{r.max_abs_error:.3g} {r.unit} at k = {r.k_at_max} ({rel}; tolerance {r.tolerance:g} {r.unit}"
              + ("" if r.rel_tolerance is None else f", {r.rel_tolerance:g} relative") + ")", file=out)
    if len(failing) > limit:
        print(f"dynval: FAIL: ... and {len(failing) - limit} more rows", file=out)
    return verdicts.exit_code


def stderr_is_terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


@contextmanager
def progress(enabled: bool | None = None) -> Iterator[tuple[Callable[[str], None], Callable[[str, int, int], None]]]:
    """Progress on stderr, only on a terminal (``enabled`` None) or when forced.

    Yields ``(status, advance)``: ``status(text)`` names the current step (a spinner);
    ``advance(label, done, total)`` moves the bar of a counted step (the figures).
    """
    enabled = stderr_is_terminal() if enabled is None else enabled
    if not enabled:
        yield (lambda text: None), (lambda label, done, total: None)
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    console = Console(stderr=True)
    with Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console, transient=True) as bar:
        task = bar.add_task("starting", total=None)

        def status(text: str) -> None:
            bar.update(task, description=text, total=None, completed=0)

        def advance(label: str, done: int, total: int) -> None:
            bar.update(task, description=f"figures ({label})", total=total, completed=done)

        yield status, advance


def note_lines(notes: dict[str, str]) -> list[str]:
    """The study's notes (a method or reference that did not run, and why) as ``id: note`` lines, the id not
    said twice (:func:`~dynval.report.verdicts.note_text`)."""
    return [f"{key}: {note_text(key, notes[key])}" for key in sorted(notes)]
