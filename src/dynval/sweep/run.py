"""Running a sweep on Dask: one task per case, results written as they arrive, resumable.

``run_sweep(spec, out)`` expands the spec (:mod:`dynval.sweep.case`), skips the cases whose result of
the same id is already in ``out`` (a result of the same key but another id - other code, other
installed references - is recomputed, and ``SweepOutcome.stale`` says why), and submits every other
case as one task (:func:`dynval.sweep.task.compute_case`) to a ``dask.distributed`` cluster: a
:class:`~distributed.LocalCluster` by default (worker processes, one thread each, one BLAS/OpenMP
thread each - Dask's ``distributed.nanny.pre-spawn-environ``, set again here -, no dashboard, Ctrl-C
left to the client: the workers ignore SIGINT), or an existing scheduler (``scheduler =
"tcp://host:8786"``, or a :class:`~distributed.Client`). Dask schedules, retries a task whose worker
died (on another worker), and moves the data. The local cluster's scheduler sends every task to a
worker at once (``worker-saturation: inf``): the cases are independent, so a worker never waits for
the scheduler between two cases (``benchmarks/sweep_scaling.py`` measures it).

Each computed study stays on its worker while its case may still be one of the worst (the running
top ``reports.worst`` of each method); the worst cases' report folders are then written there from
those studies, not computed again.

The output folder: :mod:`dynval.sweep.folder`.

What can go wrong, and what the sweep then does (the command line's exit codes in
:mod:`dynval.cli_sweep`): a case that fails records its named error in its result and the others go
on (``retry_errors`` runs those again). A worker that dies is named in one line (``on_event``); Dask
runs its cases on the other workers, and a case that kills its worker three times (``KilledWorker``)
has no result: it is listed as missing and a rerun runs it. The scheduler's loss (or no worker left
for :data:`NO_WORKER_TIMEOUT` seconds) raises :class:`~dynval.errors.ClusterLostError` and Ctrl-C or
SIGTERM :class:`~dynval.errors.SweepInterrupted`, both after the finished cases are kept and the
tables and the summary are written for them (without figures). No Dask log reaches the terminal
unless ``verbose``.

Determinism. A case's numbers do not depend on where or when it ran; the tables and the summary are
sorted by case index and row key and carry no clock, so the same spec gives the same bytes whatever the
number of workers, the interruptions and the resumes (``runs.csv`` alone says where and how long).
"""

from __future__ import annotations

import contextlib
import heapq
import logging
import os
import signal
import sys
import threading
import time
import warnings
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

from ..errors import ClusterLostError, OutputError, SettingsError, SweepInterrupted
from ..report.files import _sigterm_interrupts
from ..report.terminal import stderr_is_terminal
from .case import Case, canonical_json, expand
from .folder import SweepOutcome, check_sweep_folder, has_report, read_result, store_report, store_result, write_marker
from .report import start_summary_figures, worst_case_ids, write_metrics_table, write_outputs
from .spec import SweepSpec, load_sweep
from .task import compute_after, compute_case, prepare_case, report_files, result_doc, run_case

#: Seconds without any worker after which a sweep on a cluster gives up (ClusterLostError).
NO_WORKER_TIMEOUT = 60.0
#: Seconds the client may spend reconnecting to its scheduler before the scheduler counts as lost.
RECONNECT_GRACE = 5.0
#: One BLAS/OpenMP thread per worker process: two cases on two cores, not two cases x N threads.
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "DYNVAL_THREADS": "1",
              "VECLIB_MAXIMUM_THREADS": "1", "NUMEXPR_NUM_THREADS": "1"}
_LOGGERS = ("distributed", "tornado", "bokeh", "asyncio")


# --- Dask ----------------------------------------------------------------------------------------------

def default_workers() -> int:
    """The CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


#: Dask's periodic monitors, slowed or off on dynval's local clusters: the workers' statistical profiler
#: (a stack sample of the running case every 10 ms, sent to the scheduler), the GIL monitor, the system monitor
#: (every 0.5 s) and the event loop's tick check (every 20 ms). Idle, they cost each worker process 4.5 % of a
#: core and the client (which holds the scheduler) 5.6 %, measured on a two-worker cluster; 1.1 % and 2.3 %
#: with these settings. They feed Dask's dashboard, which a local sweep does not start.
QUIET_MONITORS = {"distributed.worker.profile.enabled": False, "distributed.admin.system-monitor.gil.enabled": False,
                  "distributed.admin.system-monitor.interval": "2s", "distributed.admin.tick.interval": "1s"}


def local_cluster_config() -> dict[str, Any]:
    """The Dask settings of dynval's LocalCluster (set while it starts; its worker processes take them): every
    task sent to a worker at once (no scheduler-side queue: no idle gap between two cases), one BLAS/OpenMP
    thread per worker (:data:`ONE_THREAD`), Dask's monitors slowed (:data:`QUIET_MONITORS`)."""
    import dask  # the optional sweep extra

    environ = {**dask.config.get("distributed.nanny.pre-spawn-environ", {}), **ONE_THREAD}
    return {"distributed.scheduler.worker-saturation": float("inf"), "distributed.nanny.pre-spawn-environ": environ,
            **QUIET_MONITORS}


def _dask_loggers() -> list[logging.Logger]:
    """Dask's, tornado's and asyncio's loggers, their children too (Dask sets some children's levels itself)."""
    names = set(_LOGGERS) | {n for n in logging.root.manager.loggerDict if n.startswith(tuple(f"{p}." for p in _LOGGERS))}
    return [logging.getLogger(n) for n in sorted(names)]


def quiet_dask(verbose: bool = False) -> None:
    """Dask's logs off for the rest of the process (what ``dynval sweep`` does): a client's background
    reconnection to a lost scheduler logs its traceback after the sweep has said what happened."""
    for lg in _dask_loggers():
        lg.setLevel(logging.WARNING if verbose else logging.CRITICAL + 1)


@contextlib.contextmanager
def _quiet(verbose: bool) -> Iterator[None]:
    """Dask's and tornado's logs off (their tracebacks too) while the block runs, unless ``verbose``."""
    loggers = _dask_loggers()
    levels = [lg.level for lg in loggers]
    quiet_dask(verbose)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored while the block runs (main thread only): processes spawned meanwhile inherit it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _ignore_sigint_plugin():
    """A worker plugin that makes every worker of the local cluster, restarted ones too, ignore SIGINT:
    a Ctrl-C in the terminal reaches the whole process group, and it is the client's to handle."""
    from distributed import WorkerPlugin  # the optional sweep extra

    class IgnoreSigint(WorkerPlugin):
        name = "dynval-ignore-sigint"

        def setup(self, worker) -> None:  # noqa: ARG002
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreSigint()


def _close(client: Any, cluster: Any = None) -> None:
    """Close the client (and the cluster) without letting a dead scheduler hold the process long."""
    with contextlib.suppress(Exception):
        client.close(timeout=5 if getattr(client, "status", None) == "running" else 1)
    if cluster is not None:
        with contextlib.suppress(Exception):
            cluster.close(timeout=10)


@contextlib.contextmanager
def dask_client(scheduler: Any = None, workers: int | None = None, *, verbose: bool = False,
                on_event: Callable[[str], None] | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: to ``scheduler`` (an address, or a Client used as it is), else to a new
    LocalCluster of ``workers`` processes (module docstring), closed after. ``on_event(line)`` is told
    of every worker lost while the block runs (one line each).

    Raises:
        SettingsError: the sweep extra is not installed, the scheduler cannot be reached, workers < 1.
    """
    try:
        from distributed import Client, LocalCluster  # the optional sweep extra
    except ImportError:  # pragma: no cover - the sweep extra is not installed
        raise SettingsError("dynval sweep needs dask.distributed: pip install 'dynval[sweep]'") from None
    import dask  # the optional sweep extra (with distributed above)

    with _quiet(verbose):
        cluster = None
        if scheduler is not None and not isinstance(scheduler, str):
            client, owned = scheduler, False
        elif scheduler is not None:
            try:
                client = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise SettingsError(f"cannot reach the Dask scheduler at {scheduler}: {' '.join(str(exc).split())}",
                                    scheduler=scheduler) from None
            owned = True
        else:
            n = default_workers() if workers is None else int(workers)
            if n < 1:
                raise SettingsError(f"--workers must be >= 1, got {n}", workers=n)
            with dask.config.set(local_cluster_config()), _sigint_ignored(), warnings.catch_warnings():
                if not verbose:  # e.g. "Port 8787 is already in use" when another cluster runs here
                    warnings.simplefilter("ignore")
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=logging.WARNING if verbose else logging.CRITICAL + 1)
                client = Client(cluster)
                client.register_plugin(_ignore_sigint_plugin())
            owned = True
        if on_event is not None:
            _watch_workers(client, on_event)
        try:
            yield client
        finally:
            if on_event is not None and getattr(client, "status", None) == "running":
                with contextlib.suppress(Exception):
                    client.unsubscribe_topic("all")
            if owned:
                _close(client, cluster)


def _watch_workers(client: Any, on_event: Callable[[str], None]) -> None:
    """Tell ``on_event`` of each worker the scheduler removes unexpectedly (a worker lost)."""
    def handler(event: Any) -> None:
        msg = event[1] if isinstance(event, tuple) and len(event) == 2 else event
        if not isinstance(msg, Mapping) or msg.get("action") != "remove-worker" or msg.get("expected"):
            return
        running = len(msg.get("processing-tasks") or ())
        on_event(f"worker {msg.get('worker')} lost (it was running {running} case(s)); Dask runs its cases on "
                 "the other workers")

    with contextlib.suppress(Exception):
        client.subscribe_topic("all", handler)


def _address(client: Any) -> str:
    with contextlib.suppress(Exception):
        return str(client.scheduler.address)
    return "?"


def _lost(client: Any, since: list[float], *, workers: bool = True) -> str | None:
    """Why the cluster counts as lost now (None while it is usable). ``since``: [when the client lost
    its scheduler, when the last worker went, when the workers were last counted] (0: not), updated here.
    The workers are counted (a round trip to the scheduler) at most once a second, and only with ``workers``."""
    status = str(getattr(client, "status", "running"))
    now = time.monotonic()
    if status in ("closing", "closed", "failed"):
        return f"the Dask scheduler at {_address(client)} went away (client {status})"
    if status != "running":
        since[0] = since[0] or now
        if now - since[0] > RECONNECT_GRACE:
            return f"the Dask scheduler at {_address(client)} went away (no reply for {RECONNECT_GRACE:g} s)"
        return None
    since[0] = 0.0
    if not workers or now - since[2] < 1.0:
        return None
    since[2] = now
    try:
        n = len(client.scheduler_info().get("workers", {}))
    except Exception:  # noqa: BLE001 - no answer: the client's status will say why
        return None
    if n == 0:
        since[1] = since[1] or now
        if now - since[1] > NO_WORKER_TIMEOUT:
            return f"no worker left on the Dask scheduler at {_address(client)} for {NO_WORKER_TIMEOUT:g} s"
    else:
        since[1] = 0.0
    return None


def _gather(client: Any, futures: Mapping[Any, Case],
            on_done: Callable[[Case, Any, BaseException | None], None]) -> None:
    """Call ``on_done(case, result, error)`` as each future completes (``error``: the task was lost, e.g.
    ``KilledWorker``); raise ClusterLostError (``reason``) when the cluster is lost; the futures left are
    cancelled on the way out."""
    from distributed import as_completed  # the optional sweep extra

    pending = as_completed(list(futures))
    since = [0.0, 0.0, time.monotonic()]
    try:
        while not pending.is_empty():
            batch = pending.next_batch(block=False) if pending.has_ready() else []
            if not batch:
                why = _lost(client, since)
                if why is not None:
                    raise ClusterLostError(why, scheduler=_address(client), reason=why)
                time.sleep(0.02)
                continue
            for fut in batch:
                case = futures[fut]
                try:
                    doc = fut.result()
                except Exception as exc:  # the task was lost (KilledWorker...) or the cluster was
                    why = None
                    if type(exc).__name__ in ("FutureCancelledError", "CancelledError"):  # not by us: the cluster
                        why = (_lost(client, since, workers=False)
                               or f"the Dask scheduler at {_address(client)} went away "
                                  f"({getattr(exc, 'reason', None) or type(exc).__name__})")
                    if why is not None:
                        raise ClusterLostError(why, scheduler=_address(client), reason=why) from None
                    on_done(case, None, exc)
                else:
                    on_done(case, doc, None)
                fut.release()
    finally:
        if getattr(client, "status", None) == "running":  # (a lost scheduler would hold each cancel)
            with contextlib.suppress(Exception):
                client.cancel([f for f in futures if not f.done()])


class _Worst:
    """The running worst ``n`` cases of each source (by its largest max_rel_error, ties: lower index; as
    :func:`~dynval.sweep.report.worst_by_source` ranks them at the end), to keep on the workers only the
    studies that may still be reported."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.heaps: dict[str, list[tuple[float, int, str]]] = {}
        self.count: dict[str, int] = {}

    def add(self, case: Case, doc: Mapping[str, Any]) -> list[str]:
        """Take a finished case in -> the ids that are no longer among any method's worst."""
        worst: dict[str, float] = {}
        for r in doc.get("rows", ()):
            x = r.get("max_rel_error")
            if x is not None:
                worst[r["source"]] = max(worst.get(r["source"], float("-inf")), float(x))
        dropped = [case.id]  # unless it enters a heap below
        self.count[case.id] = 0
        for source, x in worst.items():
            heap = self.heaps.setdefault(source, [])
            item = (x, -case.index, case.id)  # the heap's smallest is the least bad
            if len(heap) < self.n:
                heapq.heappush(heap, item)
            elif item > heap[0]:
                out = heapq.heapreplace(heap, item)
                self.count[out[2]] -= 1
                if self.count[out[2]] == 0:
                    dropped.append(out[2])
            else:
                continue
            self.count[case.id] += 1
        return [i for i in dropped if self.count.get(i, 0) == 0]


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


def _say(line: str) -> None:
    print(f"dynval: {line}", file=sys.stderr, flush=True)


# --- the sweep ----------------------------------------------------------------------------------------

def run_sweep(spec: SweepSpec | str | os.PathLike[str], out: str | os.PathLike[str], *, scheduler: Any = None,
              workers: int | None = None, retry_errors: bool = False, progress: bool | None = None,
              on_result: Callable[[Case, Mapping[str, Any]], None] | None = None,
              on_event: Callable[[str], None] | None = _say, summary: bool = True, figures: bool = True,
              verbose: bool = False) -> SweepOutcome:
    """Run every case of a sweep on Dask and write the sweep folder (module docstring).

    Args:
        spec: a :class:`~dynval.sweep.spec.SweepSpec` or a spec file.
        out: the sweep folder (created; reused by a rerun).
        scheduler: an existing scheduler's address (``tcp://...``) or a ``distributed.Client``;
            default: a new LocalCluster.
        workers: the LocalCluster's worker processes (default: the CPUs available).
        retry_errors: run the cases whose stored result is an error again.
        progress: a progress bar on stderr (default: when stderr is a terminal).
        on_result: called ``(case, result)`` after each case's result is written (this run's cases).
        on_event: called with one line for each worker lost (default: printed on stderr).
        summary: write the tables and the summary report (and the worst cases' report folders).
        figures: draw the summary's figures (False: tables and pages only, faster).
        verbose: let Dask's logs through.

    Raises:
        SettingsError: a bad spec, an unreachable scheduler. OutputError: the folder cannot be used.
        ClusterLostError: the scheduler went away or no worker was left (what finished is written).
        SweepInterrupted: Ctrl-C or SIGTERM (what finished is written).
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
    outcome = SweepOutcome(out=out, spec=spec, cases=cases, results={})
    todo: list[Case] = []
    for c in cases:
        doc, why = read_result(out, c)
        if doc is not None and not (retry_errors and doc["status"] == "error"):
            outcome.results[c.id] = doc
            outcome.skipped.append(c.id)
        else:
            todo.append(c)
            if why is not None:
                outcome.stale[c.id] = why
    stop: BaseException | None = None
    with contextlib.ExitStack() as stack:
        stack.enter_context(_sigterm_interrupts())
        clients: list[Any] = []

        def client() -> Any:  # the cluster is started only when there is something to run
            if not clients:
                clients.append(stack.enter_context(dask_client(scheduler, workers, verbose=verbose,
                                                               on_event=on_event)))
            return clients[0]

        studies: dict[str, Any] = {}
        metrics_written = False
        drawing = None  # the summary's figures, once they are being drawn on the workers

        try:
            if todo:
                _compute(client(), todo, outcome, studies, progress=progress, on_result=on_result,
                         keep=spec.worst if summary else 0, on_event=on_event)
            if summary:
                # the workers draw the worst cases' reports, then the summary's figures (when the cluster is up
                # anyway), while the metrics table is written here: it depends on the cases' results only
                reports = _start_worst_reports(client, outcome, studies) if spec.worst > 0 else {}
                if figures and clients:
                    drawing = start_summary_figures(outcome, client=clients[0])
                write_metrics_table(outcome)
                metrics_written = True
                if reports:
                    _gather_worst_reports(clients[0], outcome, reports, progress)
        except ClusterLostError as exc:
            stop, outcome.stopped = exc, str(exc)
        except KeyboardInterrupt:
            stop, outcome.stopped = SweepInterrupted(outcome), "interrupted"
        finally:
            studies.clear()
        outcome.missing = [c.id for c in cases if c.id not in outcome.results]
        for cid in outcome.missing:
            outcome.lost.setdefault(cid, outcome.stopped or "no result")
        outcome.reports = [c.id for c in cases if c.id in outcome.results and has_report(out, c)]
        if summary:
            # the figures are drawn on the workers when the cluster is up anyway (else here); none
            # after a stop: the point then is to keep what finished, quickly
            alive = clients[0] if clients and stop is None else None
            write_outputs(outcome, figures=figures and stop is None, client=alive, metrics=not metrics_written,
                          drawing=drawing if stop is None else None)
    if stop is not None:
        if isinstance(stop, ClusterLostError):
            raise ClusterLostError(f"{stop}: {len(outcome.results)} of {len(cases)} cases finished and kept, "
                                   f"{len(outcome.missing)} missing; the tables and the summary in {out} are "
                                   "partial (rerun the same command on a running cluster to finish)",
                                   scheduler=stop.data.get("scheduler"), done=len(outcome.results),
                                   missing=len(outcome.missing), out=str(out))
        raise stop
    return outcome


def _compute(client: Any, todo: Sequence[Case], outcome: SweepOutcome, studies: dict[str, Any], *,
             progress: bool | None, on_result: Callable[[Case, Mapping[str, Any]], None] | None, keep: int,
             on_event: Callable[[str], None] | None) -> None:
    """Run ``todo`` on the cluster, writing each result as it arrives; with ``keep`` > 0 each study stays on
    its worker (``studies``: id -> its future) while its case is among a method's ``keep`` worst."""
    failed = [sum(1 for d in outcome.results.values() if d["status"] == "error")]
    worst = _Worst(keep)
    futures: dict[Any, Case] = {}
    prepared = _prepare(client, todo)
    for c in todo:
        ready = prepared.get(_urdf_of(c))
        if keep:
            run = (client.submit(compute_case, c, key=f"dynval-study-{c.id}", pure=False) if ready is None else
                   client.submit(compute_after, c, ready, key=f"dynval-study-{c.id}", pure=False))
            studies[c.id] = run
            futures[client.submit(result_doc, run, key=f"dynval-case-{c.id}", pure=False)] = c
        elif ready is None:
            futures[client.submit(run_case, c, key=f"dynval-case-{c.id}", pure=False)] = c
        else:
            run = client.submit(compute_after, c, ready, key=f"dynval-study-{c.id}", pure=False)
            futures[client.submit(result_doc, run, key=f"dynval-case-{c.id}", pure=False)] = c
    with _progress(progress, len(todo), f"{outcome.spec.name}: cases") as advance:
        def done(case: Case, doc: Any, exc: BaseException | None) -> None:
            if exc is None and doc.get("refused"):  # a worker with other code or extras: not a result
                why = f"refused by worker {doc['run']['worker']}: {doc['error']['message']}"
                if on_event is not None and why not in outcome.lost.values():
                    on_event(f"case {case.key} {why}")
                outcome.lost[case.id] = why
                studies.pop(case.id, None)
                advance(f"refused {case.key}")
                return
            if exc is not None:
                outcome.lost[case.id] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
                studies.pop(case.id, None)
                advance(f"lost {case.id}")
                return
            outcome.results[case.id] = store_result(outcome.out, case, doc)
            outcome.computed.append(case.id)
            failed[0] += doc["status"] == "error"
            if keep:
                for cid in worst.add(case, doc):
                    fut = studies.pop(cid, None)
                    if fut is not None:
                        fut.release()
            advance(f"{failed[0]} failed" if failed[0] else "")
            if on_result is not None:
                on_result(case, outcome.results[case.id])

        _gather(client, futures, done)


def _urdf_of(case: Case) -> str:
    """What decides a case's URDF: the robot's file and the perturbation."""
    return canonical_json([case.robot.sha256, None if case.perturbation is None else case.perturbation.to_dict()])


def _prepare(client: Any, todo: Sequence[Case]) -> dict[str, Any]:
    """One :func:`~dynval.sweep.task.prepare_case` task per URDF that two or more ``lagrange`` cases share
    (URDF -> its future): the cases on it run after it, so that the Lagrangian is derived once, not once per
    worker that happens to start one of them at the same time."""
    groups: dict[str, list[Case]] = {}
    for c in todo:
        if "lagrange" in c.references:
            groups.setdefault(_urdf_of(c), []).append(c)
    return {u: client.submit(prepare_case, cs[0], key=f"dynval-prepare-{cs[0].key}", pure=False)
            for u, cs in groups.items() if len(cs) > 1}


def _report_alone(case: Case, *, figures: bool) -> dict[str, bytes]:
    """A worst case's report folder when its study is not on the cluster (computed by an earlier run)."""
    return report_files(compute_case(case), figures=figures)


def _start_worst_reports(client: Callable[[], Any], outcome: SweepOutcome, studies: Mapping[str, Any]
                         ) -> dict[Any, Case]:
    """Submit the worst cases' report folders that are not written yet (future -> case): from the studies
    kept on the workers, else computed again (the cluster is started for them if need be)."""
    by_id = {c.id: c for c in outcome.cases}
    wanted = [by_id[i] for i in worst_case_ids(outcome.cases, outcome.results, outcome.spec.worst)]
    figures = outcome.spec.figures
    futures = {}
    for c in wanted:
        if has_report(outcome.out, c):
            continue
        if c.id in studies:
            fut = client().submit(report_files, studies[c.id], figures=figures, key=f"dynval-report-{c.id}",
                                  pure=False)
        else:
            fut = client().submit(_report_alone, c, figures=figures, key=f"dynval-report-{c.id}", pure=False)
        futures[fut] = c
    return futures


def _gather_worst_reports(client: Any, outcome: SweepOutcome, futures: Mapping[Any, Case],
                          progress: bool | None) -> None:
    """Write each report folder of :func:`_start_worst_reports` as it arrives."""
    with _progress(progress, len(futures), f"{outcome.spec.name}: worst-case reports") as advance:
        def done(case: Case, files: Any, exc: BaseException | None) -> None:
            if exc is None and files:
                store_report(outcome.out, case, files)
            advance(case.id)

        _gather(client, futures, done)


def run_one(spec: SweepSpec | str | os.PathLike[str], case_key: str, out: str | os.PathLike[str], *,
            figures: bool = True, force: bool = False) -> tuple[Case, dict[str, Any], Path | None]:
    """Run one case of a sweep alone, in this process without Dask, and write its full report folder to
    ``out`` (what ``dynval sweep SPEC --case KEY --out DIR`` does) -> (the case, its result, the folder or
    None when the case failed).

    Raises:
        SettingsError: no case of that key (or id) in the spec. OutputError: ``out`` cannot be written.
    """
    from ..report import write_report  # start-up time: the report machinery only when a case runs alone

    if not isinstance(spec, SweepSpec):
        spec = load_sweep(spec)
    cases = expand(spec)
    found = [c for c in cases if case_key in (c.key, c.id)]
    if not found:
        raise SettingsError(f"sweep {spec.name!r} has no case {case_key!r} (case keys are in sweep.json and in "
                            "the cases table)", case=case_key)
    case = found[0]
    run = compute_case(case)
    if run.study is None:
        return case, run.doc, None
    return case, run.doc, write_report(run.study, Path(out), force=force, figures=figures)


def main_summary(outcome: SweepOutcome, *, file=None) -> list[str]:
    """The lines the command line prints after a sweep (also after a partial one)."""
    out = file or sys.stdout
    n = len(outcome.cases)
    lines = [f"{outcome.spec.name}: {n} cases: {n - len(outcome.errors) - len(outcome.missing)} ok, "
             f"{len(outcome.errors)} failed, {len(outcome.missing)} missing "
             f"({len(outcome.computed)} computed now, {len(outcome.skipped)} already done)"]
    if outcome.stale:
        why: dict[str, int] = {}
        for reason in outcome.stale.values():
            why[reason] = why.get(reason, 0) + 1
        lines.append(f"resume: {len(outcome.stale)} case(s) recomputed instead of reused: "
                     + "; ".join(f"{k} ({v} case(s))" for k, v in sorted(why.items())))
    for cid in outcome.errors[:10]:
        err = outcome.results[cid]["error"]
        lines.append(f"case {cid}: {err['type']}: {err['message']}")
    if len(outcome.errors) > 10:
        lines.append(f"... and {len(outcome.errors) - 10} more failed cases (see cases.csv)")
    lost = [cid for cid in outcome.missing if not outcome.stopped or outcome.lost.get(cid) != outcome.stopped]
    for cid in lost[:10]:
        lines.append(f"case {cid} lost: {outcome.lost.get(cid, 'no result')} (a rerun runs it)")
    for name in ("metrics.parquet", "summary.md", "summary.html"):
        if (outcome.out / name).is_file():
            lines.append(f"{name}: {outcome.out / name}")
    for line in lines:
        print(line, file=out)
    return lines


