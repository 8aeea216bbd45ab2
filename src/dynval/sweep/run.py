"""Running a sweep on Dask: one task per case, results written as they arrive, resumable.

``run_sweep(spec, out)`` expands the spec (:mod:`dynval.sweep.case`), skips the cases whose result is
already in ``out`` and submits every other case as one task (:func:`dynval.sweep.task.run_case`) to
a ``dask.distributed`` cluster: a :class:`~distributed.LocalCluster` by default (worker processes,
one thread each, no dashboard, its logs silenced), or an existing scheduler (``scheduler =
"tcp://host:8786"``, or a :class:`~distributed.Client`). There is no process pool or queue of our own:
Dask schedules, retries a task whose worker died (on another worker), and moves the data. The local
cluster's scheduler sends every task to a worker at once (``worker-saturation: inf``): the cases are
independent, so there is nothing to gain from holding them back, and a worker never waits for the
scheduler between two cases (``benchmarks/sweep_scaling.py`` measures the difference).

The output folder: :mod:`dynval.sweep.folder`.

Safety. ``result.json`` is written to a temporary file and renamed when its case finishes (by the
client, as each task completes), so an interrupted sweep (Ctrl-C, SIGTERM, a killed worker or
client) leaves only whole results (a result that does not read back whole, e.g. after a power cut,
counts as not done); a rerun skips every case with a result (same id: same spec part,
code versions; see :func:`dynval.sweep.case.case_id`) and runs the rest. A case that fails records its
error in its result and the others go on; ``retry_errors`` runs those again. A task lost with its
worker after Dask's retries (``KilledWorker``) has no result: the tables list it as ``missing``
and a rerun runs it. The folder refuses to be a file, a symbolic link or a non-empty folder that is
not a sweep folder.

Determinism. A case's numbers do not depend on where or when it ran; the tables are sorted by case
index and row key and carry no clock, so the same spec gives the same bytes whatever the number of
workers.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

from ..errors import OutputError, SettingsError
from ..report.terminal import stderr_is_terminal
from .case import Case, expand
from .folder import (SweepOutcome, check_sweep_folder, has_report, read_result, store_report, store_result,
                     write_marker)
from .report import worst_case_ids, write_outputs
from .spec import SweepSpec, load_sweep
from .task import run_case


# --- Dask ----------------------------------------------------------------------------------------------

def default_workers() -> int:
    """The CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def dask_client(scheduler: Any = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: to ``scheduler`` (an address or a Client, used as it is), else to a new
    LocalCluster of ``workers`` processes (one thread each, no dashboard, logs silenced), closed after."""
    try:  # the optional sweep extra
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - the sweep extra is not installed
        raise SettingsError("dynval sweep needs dask.distributed: pip install 'dynval[sweep]'") from None
    quiet = [logging.getLogger(n) for n in ("distributed", "tornado", "bokeh")]
    levels = [lg.level for lg in quiet]
    for lg in quiet:
        lg.setLevel(logging.ERROR)
    try:
        if scheduler is not None and not isinstance(scheduler, str):
            yield scheduler
            return
        if scheduler is not None:
            try:
                client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise SettingsError(f"cannot reach the Dask scheduler at {scheduler}: {' '.join(str(exc).split())}",
                                    scheduler=scheduler) from None
            try:
                yield client
            finally:
                client.close()
            return
        n = default_workers() if workers is None else int(workers)
        if n < 1:
            raise SettingsError(f"--workers must be >= 1, got {n}", workers=n)
        import dask  # the optional sweep extra (with distributed above)

        # every task is sent to a worker at once (no scheduler-side queue): no idle gap between two cases
        with dask.config.set({"distributed.scheduler.worker-saturation": float("inf")}):
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
            cluster.close()
    finally:
        for lg, level in zip(quiet, levels):
            lg.setLevel(level)


def _task_key(prefix: str, case: Case) -> str:
    return f"dynval-{prefix}-{case.id}"


def _gather(client, cases: Sequence[Case], *, report: bool, figures: bool,
            on_done: Callable[[Case, Any, BaseException | None], None]) -> None:
    """Submit one task per case and call ``on_done(case, result, error)`` as each one completes."""
    from distributed import as_completed  # the optional sweep extra

    futures = {}
    for c in cases:
        kwargs = {"report": True, "figures": figures} if report else {}
        fut = client.submit(run_case, c, key=_task_key("report" if report else "case", c),
                            pure=False, **kwargs)
        futures[fut] = c
    try:
        for fut in as_completed(futures):
            case = futures[fut]
            try:
                doc = fut.result()
            except Exception as exc:  # the task was lost (KilledWorker...), not a case error
                on_done(case, None, exc)
            else:
                on_done(case, doc, None)
            fut.release()
    finally:
        for fut in futures:
            fut.cancel()


# --- progress -----------------------------------------------------------------------------------------

@contextlib.contextmanager
def _progress(enabled: bool | None, total: int, label: str) -> Iterator[Callable[[str], None]]:
    """``advance(text)`` for a rich progress bar on stderr (only when stderr is a terminal)."""
    if enabled is None:
        enabled = stderr_is_terminal()
    if not enabled or total == 0:
        yield lambda text: None
        return
    from rich.console import Console  # start-up time: only a sweep on a terminal draws a bar
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("{task.fields[info]}"), console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task(label, total=total, info="")

        def advance(text: str) -> None:
            bar.update(task, advance=1, info=text)

        yield advance


# --- the sweep ----------------------------------------------------------------------------------------

def run_sweep(spec: SweepSpec | str | os.PathLike[str], out: str | os.PathLike[str], *, scheduler: Any = None,
              workers: int | None = None, retry_errors: bool = False, progress: bool | None = None,
              on_result: Callable[[Case, Mapping[str, Any]], None] | None = None,
              summary: bool = True, figures: bool = True) -> SweepOutcome:
    """Run every case of a sweep on Dask and write the sweep folder (module docstring).

    Args:
        spec: a :class:`~dynval.sweep.SweepSpec` or a spec file.
        out: the sweep folder (created; reused by a rerun).
        scheduler: an existing scheduler's address (``tcp://...``) or a ``distributed.Client``;
            default: a new LocalCluster.
        workers: the LocalCluster's worker processes (default: the CPUs available).
        retry_errors: run the cases whose stored result is an error again.
        progress: a progress bar on stderr (default: when stderr is a terminal).
        on_result: called ``(case, result)`` after each case's result is written (this run's cases).
        summary: write the tables and the summary report (and the worst cases' report folders).
        figures: draw the summary's box plots (False: tables and pages only, faster).

    Raises:
        SettingsError: a bad spec, an unreachable scheduler. OutputError: the folder cannot be used.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_sweep(spec)
    out = Path(out)
    check_sweep_folder(out)
    cases = expand(spec)
    try:
        (out / "cases").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {out / 'cases'}: {exc.strerror}", path=str(out)) from None
    write_marker(out, spec, cases)
    results: dict[str, dict[str, Any]] = {}
    todo: list[Case] = []
    skipped: list[str] = []
    for c in cases:
        doc = read_result(out, c)
        if doc is not None and not (retry_errors and doc["status"] == "error"):
            results[c.id] = doc
            skipped.append(c.id)
        else:
            todo.append(c)
    outcome = SweepOutcome(out=out, spec=spec, cases=cases, results=results, skipped=skipped)
    lost: dict[str, str] = {}
    with contextlib.ExitStack() as stack:
        clients: list[Any] = []

        def client() -> Any:  # the cluster is started only when there is something to run
            if not clients:
                clients.append(stack.enter_context(dask_client(scheduler, workers)))
            return clients[0]

        if todo:
            failed = [sum(1 for d in results.values() if d["status"] == "error")]
            with _progress(progress, len(todo), f"{spec.name}: cases") as advance:
                def done(case: Case, doc: Any, exc: BaseException | None) -> None:
                    if exc is not None:
                        lost[case.id] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
                        advance(f"lost {case.id}")
                        return
                    results[case.id] = store_result(out, case, doc)
                    outcome.computed.append(case.id)
                    failed[0] += doc["status"] == "error"
                    advance(f"{failed[0]} failed" if failed[0] else "")
                    if on_result is not None:
                        on_result(case, results[case.id])

                _gather(client(), todo, report=False, figures=False, on_done=done)
        if summary and spec.worst > 0:
            _write_worst_reports(client, outcome, progress)
        outcome.missing = [c.id for c in cases if c.id not in results]
        outcome.reports = [c.id for c in cases if has_report(out, c)]
        if summary:
            # the box plots are drawn on the workers when the cluster is up anyway (else here)
            write_outputs(outcome, lost=lost, figures=figures, client=clients[0] if clients else None)
    return outcome


def _write_worst_reports(client: Callable[[], Any], outcome: SweepOutcome, progress: bool | None) -> None:
    by_id = {c.id: c for c in outcome.cases}
    wanted = [by_id[i] for i in worst_case_ids(outcome.cases, outcome.results, outcome.spec.worst)]
    todo = [c for c in wanted if not has_report(outcome.out, c)]
    if not todo:
        return
    with _progress(progress, len(todo), f"{outcome.spec.name}: worst-case reports") as advance:
        def done(case: Case, doc: Any, exc: BaseException | None) -> None:
            if exc is None and doc.get("status") == "ok" and doc.get("report"):
                store_report(outcome.out, case, doc["report"])
            advance(case.id)

        _gather(client(), todo, report=True, figures=outcome.spec.figures, on_done=done)


def main_summary(outcome: SweepOutcome, *, file=None) -> list[str]:
    """The lines the command line prints after a sweep."""
    out = file or sys.stdout
    n = len(outcome.cases)
    lines = [f"{outcome.spec.name}: {n} cases: {n - len(outcome.errors) - len(outcome.missing)} ok, "
             f"{len(outcome.errors)} failed, {len(outcome.missing)} missing "
             f"({len(outcome.computed)} computed now, {len(outcome.skipped)} already done)"]
    for cid in outcome.errors[:10]:
        err = outcome.results[cid]["error"]
        lines.append(f"case {cid}: {err['type']}: {err['message']}")
    if len(outcome.errors) > 10:
        lines.append(f"... and {len(outcome.errors) - 10} more failed cases (see cases.csv)")
    for name in ("metrics.parquet", "summary.md", "summary.html"):
        if (outcome.out / name).is_file():
            lines.append(f"{name}: {outcome.out / name}")
    for line in lines:
        print(line, file=out)
    return lines
