"""The machine-readable files (metrics.json, series.csv) and the atomic report folder.

Determinism: no clocks, no absolute paths, rows and series in a fixed sort order, floats written with
``repr`` (they read back exactly), JSON without NaN/inf (an undefined value is ``null`` plus an
``undefined_at`` list, or the word ``undefined`` in series.csv).

Safety of the report folder (:func:`check_target`, :func:`write_folder_atomically`): an output path
that is a file, a folder dynval did not write, or a report holding entries dynval does not write
(:data:`REPORT_ENTRIES`) is refused; an existing report is replaced only with ``force``. The folder
is filled as a hidden temporary sibling and renamed into place; SIGINT (KeyboardInterrupt) or SIGTERM
while filling leaves the previous folder as it was and removes the temporary one, and those signals
are held back during the two renames and the clean-up so that they cannot split them.

A writer killed outright (SIGKILL, a power cut) cannot clean up: it leaves its ``.NAME.tmp-PID`` (and,
killed between the two renames, ``.NAME.old-PID`` holding the previous report). The next write of the
same target first tidies these up (:func:`clean_stale_siblings`): only folders named exactly by that
pattern for this target, whose PID is no process alive on this machine, that are real folders (not
links) holding nothing but entries dynval writes. A stale ``tmp`` is removed; a stale ``old`` is put
back in place when the target is missing (the previous report is not lost) and removed otherwise.
Folders of live processes, other targets, other names and anything holding foreign files are left alone.

Test hook (harmless, for the interrupt test only): when the environment variable
``DYNVAL_TEST_WRITE_PAUSE`` holds a number of seconds in (0, 10], :func:`write_text` sleeps that long
after each file it writes, so that a test can send a signal while a report is half-written. Any other
value is ignored; it never changes what is written.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from pathlib import Path
from typing import Any, Callable, Iterator

from ..io import dumps_json, versions  # noqa: F401  (re-exported: report.files.dumps_json)
from ..errors import OutputError

SCHEMA = "dynval.metrics/1"
#: What a report folder may hold (REPORT-SCHEMA.md); a folder with anything else is not replaced.
#: A writer that adds a file or folder to reports adds its name here.
REPORT_ENTRIES = frozenset({"metrics.json", "series.csv", "report.md", "report.html", "figures"})
#: Environment variable of the test hook (see the module docstring).
PAUSE_ENV = "DYNVAL_TEST_WRITE_PAUSE"
CSV_COLUMNS = ("k", "t", "quantity", "unit", "source", "variant", "sampling", "coordinates", "value")


def metrics_document(study) -> dict[str, Any]:
    """The metrics.json document of a study (REPORT-SCHEMA.md)."""
    samples = next(iter(study.samples.values()))
    doc: dict[str, Any] = {
        "schema": SCHEMA,
        "robot": study.robot.describe(),
        "trajectory": {**samples.describe(), "name": study.trajectory, "samplings": sorted(study.samples)},
        "settings": dict(study.settings.report),
        "versions": versions(),
        "command": study.command,
        "tolerance": {k: v for k, v in vars(study.tolerance).items()},
        "rows": [r.to_dict() for r in study.rows],
    }
    if study.notes:
        doc["notes"] = {k: study.notes[k] for k in sorted(study.notes)}
    if study.meta:
        doc["meta"] = dict(study.meta)
    return doc


def series_csv(series) -> str:
    """The tidy series.csv text, rows sorted by (quantity, source, variant, sampling, coordinates, k)."""
    lines = [",".join(CSV_COLUMNS)]
    for s in sorted(series, key=lambda s: s.key):
        order = sorted(range(len(s.k)), key=lambda i: int(s.k[i]))
        head = f"{s.quantity},{s.unit},{s.source},{s.variant},{s.sampling},{s.coordinates}"
        for i in order:
            value = repr(float(s.values[i])) if s.defined[i] else "undefined"
            lines.append(f"{int(s.k[i])},{float(s.t[i])!r},{head},{value}")
    return "\n".join(lines) + "\n"


def is_report_folder(path: Path) -> bool:
    """True for a folder dynval wrote (its metrics.json carries a ``dynval.metrics/`` schema)."""
    metrics = path / "metrics.json"
    if not metrics.is_file():
        return False
    try:
        doc = json.loads(metrics.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and str(doc.get("schema", "")).startswith("dynval.")


def check_target(out: Path, *, force: bool) -> None:
    """Refuse an output path that is a file, a folder dynval did not write, or a report without ``force``."""
    out = Path(out)
    if not Path(os.path.abspath(out)).name:
        raise OutputError(f"output {out} names no folder (a root or a drive)", path=str(out))
    if out.is_symlink():
        raise OutputError(f"output {out} is a symbolic link: give the folder itself", path=str(out))
    if out.exists():
        if not out.is_dir():
            raise OutputError(f"output {out} exists and is not a folder", path=str(out))
        try:
            entries = sorted(p.name for p in out.iterdir())
        except OSError as exc:
            raise OutputError(f"output folder {out} cannot be read: {exc.strerror}", path=str(out)) from None
        if entries:
            if not is_report_folder(out):
                raise OutputError(f"output folder {out} is not a dynval report: refusing to overwrite it",
                                  path=str(out))
            foreign = [e for e in entries if e not in REPORT_ENTRIES]
            if foreign:
                raise OutputError(f"output folder {out} holds a report and {foreign[0]!r}, which dynval did not "
                                  "write: refusing to replace it", path=str(out), entry=foreign[0])
            if not force:
                raise OutputError(f"output folder {out} holds a report already: use --force to replace it",
                                  path=str(out))
    parent = out.parent
    if parent.exists() and not parent.is_dir():
        raise OutputError(f"output {out}: {parent} is not a folder", path=str(out))


def write_text(path: Path, text: str) -> None:
    """Write one report file (UTF-8, ``\\n`` line ends); then the test hook's pause, if set."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(text)
    _test_pause()


def _test_pause() -> None:
    """The interrupt test's hook: sleep ``$DYNVAL_TEST_WRITE_PAUSE`` seconds if it is in (0, 10]."""
    text = os.environ.get(PAUSE_ENV)
    if not text:
        return
    try:
        seconds = float(text)
    except ValueError:
        return
    if 0 < seconds <= 10:
        import time

        time.sleep(seconds)


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back while the block runs; deliver them after it (main thread only).

    Python handlers always run in the main thread, so the held signals are recorded by a temporary
    handler (a signal mask would not do: the kernel hands a signal to any thread not masking it).
    After the block the previous handlers are restored and called (or the signal re-sent when the
    previous disposition is the default one).
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def hold(signum, frame):  # noqa: ARG001
        pending.append(signum)

    previous = {}
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        signum = getattr(signal, name, None)
        if signum is None:
            continue
        try:
            previous[signum] = signal.signal(signum, hold)
        except (ValueError, OSError):
            continue
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if pending:
            signum = pending[0]
            handler = previous.get(signum)
            if callable(handler):
                handler(signum, None)
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), signum)


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """While the block runs, SIGTERM raises KeyboardInterrupt (so the clean-up runs) instead of killing."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):  # noqa: ARG001
        raise KeyboardInterrupt(f"signal {signum}")

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except (ValueError, OSError):
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _pid_alive(pid: int) -> bool:
    """True unless no process with this PID exists on this machine (another user's counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def stale_siblings(out: Path) -> list[tuple[Path, str]]:
    """The temporary folders (``.NAME.tmp-PID``, ``.NAME.old-PID``) of target ``out`` that a writer no
    longer alive left behind: (path, ``tmp`` or ``old``), sorted by name. See the module docstring for
    what qualifies; PID 0, our own PID and PIDs beyond the system's range never do.
    """
    import re

    out = Path(out)
    name = Path(os.path.abspath(out)).name
    pattern = re.compile(rf"\.{re.escape(name)}\.(tmp|old)-([1-9][0-9]{{0,9}})")
    found = []
    try:
        siblings = sorted(out.parent.iterdir(), key=lambda p: p.name)
    except OSError:
        return []
    for path in siblings:
        match = pattern.fullmatch(path.name)
        if match is None:
            continue
        pid = int(match.group(2))
        if pid == os.getpid() or pid > 2**31 - 1 or _pid_alive(pid):
            continue
        try:
            if path.is_symlink() or not path.is_dir():
                continue
            if any(e.name not in REPORT_ENTRIES for e in path.iterdir()):
                continue
        except OSError:
            continue
        found.append((path, match.group(1)))
    return found


def clean_stale_siblings(out: Path) -> None:
    """Tidy up after killed writers of ``out`` (:func:`stale_siblings`): remove a stale ``tmp``; put a
    stale ``old`` (the previous report, set aside by a writer killed between its two renames) back in
    place when ``out`` is missing, remove it otherwise. Races with another writer doing the same are
    harmless (a rename that fails or a folder already gone is skipped).
    """
    out = Path(out)
    for path, kind in stale_siblings(out):
        if kind == "old" and not out.exists() and not out.is_symlink():
            try:
                path.rename(out)
                continue
            except OSError:
                pass
        shutil.rmtree(path, ignore_errors=True)


def write_folder_atomically(out: Path, fill: Callable[[Path], None], *, force: bool = False) -> Path:
    """Create ``out`` by filling a temporary sibling folder and renaming it into place.

    An exception, KeyboardInterrupt or SIGTERM while filling leaves the previous folder (if any)
    untouched and no temporary folder behind; the renames and the clean-up run with those signals
    held back, so they complete once started. Before anything else, what killed writers of the same
    target left behind is tidied up (:func:`clean_stale_siblings`).
    """
    out = Path(out)
    if out.parent.is_dir():
        clean_stale_siblings(out)
    check_target(out, force=force)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {out.parent}: {exc.strerror}", path=str(out)) from None
    name = Path(os.path.abspath(out)).name
    tmp = out.parent / f".{name}.tmp-{os.getpid()}"
    old = out.parent / f".{name}.old-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        with _sigterm_interrupts():
            tmp.mkdir()
            fill(tmp)
        with _signals_held():
            check_target(out, force=force)  # again: the folder may have changed while we computed
            if out.exists():
                out.rename(old)
                try:
                    tmp.rename(out)
                except BaseException:
                    old.rename(out)
                    raise
                shutil.rmtree(old, ignore_errors=True)
            else:
                tmp.rename(out)
    except OSError as exc:
        raise OutputError(f"cannot write {out}: {exc.strerror or exc}", path=str(out)) from None
    finally:
        with _signals_held():
            shutil.rmtree(tmp, ignore_errors=True)
    return out
