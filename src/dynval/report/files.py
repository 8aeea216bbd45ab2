"""The machine-readable files (metrics.json, series.csv) and the atomic report folder.

Determinism: no clocks, no absolute paths, rows and series in a fixed sort order, floats written with
``repr`` (they read back exactly), JSON without NaN/inf (an undefined value is ``null`` plus an
``undefined_at`` list, or the word ``undefined`` in series.csv).

Safety of the report folder (:func:`check_target`, :func:`write_folder_atomically`): an output path
that is a file, a folder dynval did not write, the current folder (or one holding it), or a report
holding anything dynval does not write, anywhere in its tree (:func:`foreign_entries`: the regular files
of :data:`REPORT_ENTRIES`, and in ``figures/`` only the PNGs its report.md shows) is refused, with the
first such name, before any work and again before the swap; an existing report is replaced only with
``force``. A report is recognised by a bounded look (:func:`is_report_folder`: the first bytes of a
regular metrics.json of bounded size carry ``"schema": "dynval.``), never by parsing what is there. The folder
is filled as a hidden temporary sibling and renamed into place; SIGINT (KeyboardInterrupt), SIGTERM or SIGHUP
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
import os
import re
import shutil
import stat
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np

from ..documents import check_name_length, read_at_most
from ..errors import OutputError
from ..io import dumps_json, versions  # noqa: F401  (re-exported: report.files.dumps_json)
from .verdicts import study_verdicts

SCHEMA = "dynval.metrics/1"
#: What a report folder may hold (docs/report-schema.md); a folder with anything else is not replaced.
#: A writer that adds a file or folder to reports adds its name here.
REPORT_ENTRIES = frozenset({"metrics.json", "series.csv", "report.md", "report.html", "figures"})
#: Environment variable of the test hook (see the module docstring).
PAUSE_ENV = "DYNVAL_TEST_WRITE_PAUSE"
CSV_COLUMNS = ("k", "t", "quantity", "unit", "source", "variant", "sampling", "coordinates", "value")


def metrics_document(study) -> dict[str, Any]:
    """The metrics.json document of a study (docs/report-schema.md)."""
    samples = next(iter(study.samples.values()))
    doc: dict[str, Any] = {
        "schema": SCHEMA,
        "robot": study.robot.describe(),
        "trajectory": {**samples.describe(), "name": study.trajectory, "samplings": sorted(study.samples)},
        "settings": dict(study.settings.report),
        "versions": versions(),
        "command": study.command,
        "verdicts": study_verdicts(study).to_dict(),
        "tolerance": {k: v for k, v in vars(study.tolerance).items()},
        "rows": [r.to_dict() for r in study.rows],
    }
    if study.notes:
        doc["notes"] = {k: study.notes[k] for k in sorted(study.notes)}
    meta = study.meta.to_dict()
    if any(meta.values()):
        doc["meta"] = meta
    return doc


#: Samples of one series turned into series.csv text at a time (bounded memory: a million-sample study of a
#: hundred series is a ~6 GB file, which was built whole as a list of 1e8 strings and ran out of memory).
_CSV_BLOCK = 1 << 16


def series_csv_chunks(series) -> Iterator[str]:
    """The tidy series.csv text in pieces (each ending with a line break), rows sorted by (quantity, source,
    variant, sampling, coordinates, k): the header, then each series' rows, :data:`_CSV_BLOCK` at a time."""
    yield ",".join(CSV_COLUMNS) + "\n"
    for s in sorted(series, key=lambda s: s.key):
        order = np.argsort(np.asarray(s.k, dtype=np.int64), kind="stable")  # by k, ties in sample order
        head = f"{s.quantity},{s.unit},{s.source},{s.variant},{s.sampling},{s.coordinates}"
        k_all = np.asarray(s.k, dtype=np.int64)[order]
        t_all = np.asarray(s.t, dtype=float)[order]
        v_all = np.asarray(s.values, dtype=float)[order]
        ok_all = np.asarray(s.defined, dtype=bool)[order]
        for start in range(0, len(order), _CSV_BLOCK):
            block = slice(start, start + _CSV_BLOCK)
            # Python floats: repr is the shortest round trip
            yield "".join(f"{k},{t!r},{head},{v!r}\n" if ok else f"{k},{t!r},{head},undefined\n"
                          for k, t, v, ok in zip(k_all[block].tolist(), t_all[block].tolist(),
                                                 v_all[block].tolist(), ok_all[block].tolist()))


def series_csv(series) -> str:
    """The tidy series.csv text (:func:`series_csv_chunks` joined)."""
    return "".join(series_csv_chunks(series))


#: The first bytes of every metrics.json dynval writes (its first key, whitespace aside): the marker of a report.
_MARKER = re.compile(rb'\A\s*\{\s*"schema"\s*:\s*"dynval\.')
#: How much of a metrics.json is read to recognise a report (its marker is in the first bytes).
_MARKER_BYTES = 256
#: Largest metrics.json / report.md taken as dynval's (bytes): anything larger is not looked into.
MAX_REPORT_FILE_BYTES = 256 * 1024 * 1024
#: How report.md links a figure (markdown.figure_sections): ``](figures/NAME.png)``.
_FIGURE_LINK = re.compile(r"\]\(figures/([^/()\s]+\.png)\)")


def _regular(path: Path) -> os.stat_result | None:
    """``lstat`` of ``path`` if it is a regular file (not a link, FIFO, device or folder), else None."""
    try:
        st = os.lstat(path)
    except OSError:
        return None
    return st if stat.S_ISREG(st.st_mode) else None


def file_head(path: Path, size: int) -> bytes | None:
    """The first ``size`` bytes of the regular file ``path`` (opened without following a link or blocking on a
    FIFO, checked by ``fstat``) if it is at most :data:`MAX_REPORT_FILE_BYTES` long; else None."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_REPORT_FILE_BYTES:
            return None
        return read_at_most(fd, size)
    except OSError:
        return None
    finally:
        os.close(fd)


def is_report_folder(path: Path) -> bool:
    """True for a folder dynval wrote: its metrics.json is a regular file of at most
    :data:`MAX_REPORT_FILE_BYTES` that begins with dynval's ``"schema": "dynval.`` key.

    A bounded look (its first 256 bytes), never a parse: a huge, sparse, endless (FIFO) or deeply nested
    file is simply not a report.
    """
    head = file_head(Path(path) / "metrics.json", _MARKER_BYTES)
    return head is not None and _MARKER.match(head) is not None


def foreign_entries(path: Path, *, complete: bool = True) -> list[str]:
    """What in the report folder ``path`` dynval did not write (paths relative to it, sorted; at most a few).

    dynval writes the regular files of :data:`REPORT_ENTRIES` and a real folder ``figures/`` of regular
    ``*.png`` files that its report.md links (``](figures/NAME.png)``). Anything else anywhere in the tree
    (another name, a link, a subfolder, a file the pages do not show) is foreign. ``complete=False`` (a
    half-written temporary folder, whose report.md may not exist yet): any ``*.png`` file in ``figures/``.
    """
    path = Path(path)
    foreign: list[str] = []
    try:
        top = sorted(os.scandir(path), key=lambda e: e.name)
    except OSError:
        return ["."]
    figures = None
    for entry in top:
        if entry.name == "figures" and entry.is_dir(follow_symlinks=False):
            figures = Path(entry.path)
        elif entry.name not in REPORT_ENTRIES or entry.name == "figures" or _regular(Path(entry.path)) is None:
            foreign.append(entry.name)
    if figures is not None:
        shown: set[str] | None = None
        if complete:
            text = file_head(path / "report.md", MAX_REPORT_FILE_BYTES)
            shown = set(_FIGURE_LINK.findall(text.decode("utf-8", "replace"))) if text is not None else set()
        try:
            with os.scandir(figures) as it:
                for entry in it:
                    ours = entry.name.endswith(".png") and (shown is None or entry.name in shown)
                    if not ours or _regular(Path(entry.path)) is None:
                        foreign.append(f"figures/{entry.name}")
                        if len(foreign) >= 10:
                            break
        except OSError:
            foreign.append("figures")
    return sorted(foreign)


def _absolute(out: Path) -> Path:
    """``out`` made absolute by name (``.`` and ``..`` folded as a shell's ``cd`` does; links not followed)."""
    return Path(os.path.abspath(out))


def check_target(out: Path, *, force: bool) -> None:
    """Refuse an output path that is a file, a folder dynval did not write, a report holding anything dynval
    did not write (:func:`foreign_entries`, the whole tree), a report without ``force``, or the current
    folder or one that holds it (the whole folder is replaced)."""
    out = Path(out)
    target = _absolute(out)
    if not target.name:
        raise OutputError(f"output {out} names no folder (a root or a drive)", path=str(out))
    try:
        here: Path | None = _absolute(Path.cwd())
    except OSError:  # the current folder was removed
        here = None
    if here is not None and (here == target or target in here.parents):
        raise OutputError(f"output {out} is the current folder or holds it: a report folder is replaced whole; "
                          "give a path to a folder outside the current one", path=str(out))
    check_name_length(target, error=OutputError, what="output")
    if target.is_symlink():
        raise OutputError(f"output {out} is a symbolic link: give the folder itself", path=str(out))
    if target.exists():
        if not target.is_dir():
            raise OutputError(f"output {out} exists and is not a folder", path=str(out))
        try:
            entries = sorted(p.name for p in target.iterdir())
        except OSError as exc:
            raise OutputError(f"output folder {out} cannot be read: {exc.strerror}", path=str(out)) from None
        if entries:
            if not is_report_folder(target):
                raise OutputError(f"output folder {out} is not a dynval report: refusing to overwrite it",
                                  path=str(out))
            foreign = foreign_entries(target)
            if foreign:
                raise OutputError(f"output folder {out} holds a report and {foreign[0]!r}, which dynval did not "
                                  "write: refusing to replace it (nothing was deleted)", path=str(out),
                                  entry=foreign[0])
            if not force:
                raise OutputError(f"output folder {out} holds a report already: use --force to replace it",
                                  path=str(out))
    parent = target.parent
    if parent.exists() and not parent.is_dir():
        raise OutputError(f"output {out}: {out.parent} is not a folder", path=str(out))
    for above in parent.parents:  # a file on the way (a/file/b): refused now, not when the folder is created
        if above.exists() and not above.is_dir():
            raise OutputError(f"output {out}: {above} is not a folder", path=str(out))
        if above.exists():
            break


def write_text(path: Path, text: str | Iterable[str]) -> None:
    """Write one report file (UTF-8, ``\\n`` line ends) from its text or its text's pieces (written as they
    come: a file larger than memory is never held whole); then the test hook's pause, if set."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        for piece in (text,) if isinstance(text, str) else text:
            fh.write(piece)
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


def _handle(names: tuple[str, ...], handler) -> dict:
    """Install ``handler`` for the signals of these names that exist here; their previous handlers by number."""
    import signal

    previous = {}
    for name in names:
        signum = getattr(signal, name, None)
        if signum is None:
            continue
        try:
            previous[signum] = signal.signal(signum, handler)
        except (ValueError, OSError):
            continue
    return previous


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

    previous = _handle(("SIGINT", "SIGTERM", "SIGHUP"), hold)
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
    """While the block runs, SIGTERM and SIGHUP (a closed terminal or ssh session) raise KeyboardInterrupt
    (so the clean-up runs) instead of killing."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):  # noqa: ARG001
        raise KeyboardInterrupt(f"signal {signum}")

    previous = _handle(("SIGTERM", "SIGHUP"), interrupt)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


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
        pid, kind = int(match.group(2)), match.group(1)
        if pid == os.getpid() or pid > 2**31 - 1 or _pid_alive(pid):
            continue
        try:
            if path.is_symlink() or not path.is_dir():
                continue
            if foreign_entries(path, complete=kind == "old"):
                continue
        except OSError:
            continue
        found.append((path, kind))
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
    given = Path(out)
    out = _absolute(given)  # "." and ".." folded: the temporary sibling is beside the target, never in it
    if out.parent.is_dir():
        clean_stale_siblings(out)
    check_target(given, force=force)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {given.parent}: {exc.strerror}", path=str(given)) from None
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    old = out.parent / f".{out.name}.old-{os.getpid()}"
    # a killed writer of this PID left it (PIDs are reused): removed only when it holds only dynval's files
    if tmp.is_symlink() or (tmp.exists() and (not tmp.is_dir() or foreign_entries(tmp, complete=False))):
        raise OutputError(f"{tmp} is in the way and holds what dynval did not write: move it away",
                          path=str(given), entry=str(tmp))
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        with _sigterm_interrupts():
            tmp.mkdir()
            fill(tmp)
        with _signals_held():
            check_target(given, force=force)  # again: the folder may have changed while we computed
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
        raise OutputError(f"cannot write {given}: {exc.strerror or exc}", path=str(given)) from None
    finally:
        with _signals_held():
            shutil.rmtree(tmp, ignore_errors=True)
    return given
