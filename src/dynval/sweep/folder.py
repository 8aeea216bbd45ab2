"""The sweep folder: its marker, each case's result written atomically, the worst cases' reports.

The layout (a *sweep folder*, marked by ``sweep.json``)::

    DIR/sweep.json               the spec as given, the versions, and every case: index, key, id,
                                 parameters, its generated trajectory spec, perturbation, settings,
                                 methods and references, and the command that reruns it alone
    DIR/cases/<key>/result.json  one case's result (rows, or its named error), written atomically
    DIR/cases/<key>/robot.urdf   the perturbed URDF the case ran on (perturbed cases only)
    DIR/cases/<key>/report/      the full report folder (write_report) of a worst case
    DIR/metrics.parquet, .csv    every case's metrics rows with its parameters (case_* columns)
    DIR/cases.parquet, .csv      one row per case: parameters, status, error
    DIR/runs.csv                 where and how long each case ran (worker, wall and CPU seconds): the one file that
                                 differs from one run of the same sweep to the next
    DIR/summary.md, .html        pass/fail counts and errors against each varied parameter, worst cases
    DIR/figures/*.png

``result.json`` is written to a temporary file and renamed (never half a file); a result that does
not read back whole (e.g. after a power cut) counts as not done, and one of another id (other code,
other installed references: :mod:`dynval.sweep.case`) as stale: the case runs again. The folder refuses to be a file, a
symbolic link or a non-empty folder that is not a sweep folder.

Reading its own earlier outputs back is bounded: the folder is recognised by the first bytes of ``sweep.json``
(never parsed), a ``result.json`` is read only as a regular file of at most :data:`MAX_RESULT_BYTES` (a FIFO, a
device, a huge or sparse file, text nested too deep to parse: not a result, the case runs again). What dynval
replaces - ``figures/`` and a case's ``report/`` - is replaced only when it holds nothing dynval did not write
(figures: the summary figures' ``.png`` and ``.csv`` pairs; a report: :func:`~dynval.report.files.foreign_entries`), and a case folder
must be a folder, not a link to one; anything else is refused by name before any case runs, nothing deleted.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shlex
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..documents import check_name_length, read_regular_file
from ..errors import DynvalError, OutputError
from ..io import dumps_json, write_atomically
from ..report.files import _test_pause, file_head, foreign_entries, write_folder_atomically
from .case import Case, code_versions, stale_reason
from .spec import SCHEMA, SweepSpec
from .task import RESULT_SCHEMA

RESULT = "result.json"
URDF = "robot.urdf"
REPORT = "report"
MARKER = "sweep.json"
FIGURES = "figures"
#: The first bytes of every sweep.json dynval writes (its first key, whitespace aside): the folder's marker.
_MARKER_HEAD = re.compile(rb'\A\s*\{\s*"schema"\s*:\s*"' + re.escape(SCHEMA.split("/")[0].encode()) + rb'/')
#: Largest result.json read back (bytes; a case's rows take kilobytes to a few megabytes).
MAX_RESULT_BYTES = 64 * 1024 * 1024


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes:
        out: the sweep folder. spec: the spec. cases: every case of the spec.
        results: case id -> result document (every case with a result of its id).
        computed: ids computed by this run. skipped: ids whose result was already there.
        stale: id -> why its stored result was not reused (other code, other installed references).
        missing: ids without a result (lost with their worker, or not run: the cluster was lost, or
            the sweep interrupted). lost: id -> why a case is missing. reports: ids with a report folder.
        stopped: None, or why the sweep stopped before its end (the cluster lost, interrupted).
    """

    out: Path
    spec: SweepSpec
    cases: list[Case]
    results: dict[str, dict[str, Any]]
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    stale: dict[str, str] = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)
    lost: dict[str, str] = field(default_factory=dict)
    reports: list[str] = field(default_factory=list)
    stopped: str | None = None

    @property
    def errors(self) -> list[str]:
        return [c.id for c in self.cases if self.results.get(c.id, {}).get("status") == "error"]


def check_sweep_folder(out: Path) -> None:
    """Refuse a path that is a file, a symlink, or a non-empty folder without a sweep marker."""
    out = Path(out)
    check_name_length(out, error=OutputError, what="sweep folder")
    if out.is_symlink():
        raise OutputError(f"sweep folder {out} is a symbolic link: give the folder itself", path=str(out))
    if not out.exists():
        return
    if not out.is_dir():
        raise OutputError(f"sweep folder {out} exists and is not a folder", path=str(out))
    try:
        entries = list(out.iterdir())
    except OSError as exc:
        raise OutputError(f"sweep folder {out} cannot be read: {exc.strerror}", path=str(out)) from None
    if not entries:
        return
    head = file_head(out / MARKER, 256)  # a bounded look, never a parse
    if head is None or _MARKER_HEAD.match(head) is None:
        raise OutputError(f"folder {out} is not a dynval sweep folder ({MARKER} missing or not dynval's): refusing "
                          "to write into it", path=str(out))
    foreign = foreign_in_sweep(out)
    if foreign:
        raise OutputError(f"sweep folder {out} holds {foreign[0]!r}, which dynval did not write: refusing to write "
                          "into it (nothing was deleted)", path=str(out), entry=foreign[0])


def foreign_in_sweep(out: Path) -> list[str]:
    """What dynval would replace in the sweep folder ``out`` but did not write (paths relative to it, sorted;
    at most a few): in ``figures/`` anything but a summary figure (:func:`_not_figures`); in ``cases/`` anything but a
    folder; in a case's ``report/`` what :func:`~dynval.report.files.foreign_entries` finds. Other files
    of the folder are left alone (dynval writes only its own names there)."""
    out = Path(out)
    found = _foreign_figures(out)
    cases = out / "cases"
    if cases.is_symlink() or (cases.exists() and not cases.is_dir()):
        return sorted(found + ["cases"])
    try:
        with os.scandir(cases) as it:
            entries = sorted(it, key=lambda e: e.name)
    except FileNotFoundError:
        entries = []
    except OSError:
        entries = []
        found.append("cases")
    for entry in entries:
        if len(found) >= 10:
            break
        if not entry.is_dir(follow_symlinks=False):
            found.append(f"cases/{entry.name}")
            continue
        report = Path(entry.path) / REPORT
        if report.is_symlink() or report.exists():
            found += [f"cases/{entry.name}/{REPORT}" + ("" if rel == "." else f"/{rel}")
                      for rel in (foreign_entries(report) if report.is_dir() and not report.is_symlink() else ["."])]
    return sorted(found)


def _foreign_figures(out: Path) -> list[str]:
    """What in the sweep folder's ``figures/`` dynval did not write (``figures`` itself if it is no folder)."""
    figures = Path(out) / FIGURES
    if figures.is_symlink() or (figures.exists() and not figures.is_dir()):
        return [FIGURES]
    return [f"{FIGURES}/{name}" for name in _not_figures(figures)] if figures.exists() else []


def _not_figures(folder: Path) -> list[str]:
    """The names in the figures folder ``folder`` that are not dynval's: each summary figure is a regular
    ``NAME.png`` with its data as a regular ``NAME.csv`` beside it (sweep/report.py); anything else (another
    name, a link, a folder, a file without its pair) is not."""
    try:
        with os.scandir(folder) as it:
            entries = {e.name: e.is_file(follow_symlinks=False) for e in it}
    except OSError:
        return ["."]
    names = sorted(entries)
    files = {n for n, regular in entries.items() if regular}
    stems = {n[:-4] for n in files if n.endswith(".png")} & {n[:-4] for n in files if n.endswith(".csv")}
    return [n for n in names if n not in files or n[-4:] not in (".png", ".csv") or n[:-4] not in stems]


def replace_figures(out: Path, new: Path | None) -> None:
    """Put the folder ``new`` (or nothing) in place of the sweep folder's ``figures/``, which is removed only
    when it holds nothing but dynval's figures.

    Raises:
        OutputError: ``figures/`` holds something else (named; nothing is deleted).
    """
    old = Path(out) / FIGURES
    foreign = _foreign_figures(out)
    if foreign:
        raise OutputError(f"sweep folder {out} holds {foreign[0]!r}, which dynval did not write: its summary "
                          "figures were not replaced (nothing was deleted)", path=str(out), entry=foreign[0])
    if old.exists():
        shutil.rmtree(old)
    if new is not None and new.exists():
        new.rename(old)


def dumps(doc: Any) -> str:
    """JSON text of a result (floats by repr, so they read back exactly; no NaN/inf)."""
    return dumps_json(doc, indent=1)


def case_folder(out: Path, case: Case) -> Path:
    return Path(out) / "cases" / case.key


def read_result(out: Path, case: Case) -> tuple[dict[str, Any] | None, str | None]:
    """(the case's stored result, None) when it is a whole result of this case's id; else (None, why not):
    ``None`` when there is no whole result of its key, the reason (:func:`~dynval.sweep.case.stale_reason`)
    when the result is of another id."""
    path = case_folder(out, case) / RESULT
    try:  # a regular file of bounded size, never blocking; JSON nested too deep is no result either
        doc = json.loads(read_regular_file(path, limit=MAX_RESULT_BYTES, error=OutputError).decode("utf-8"))
    except (DynvalError, ValueError, RecursionError):
        return None, None
    if not isinstance(doc, dict) or doc.get("schema") != RESULT_SCHEMA or doc.get("key") != case.key:
        return None, None
    if doc.get("status") not in ("ok", "error") or not isinstance(doc.get("rows"), list):
        return None, None
    if doc.get("id") != case.id:
        return None, stale_reason(doc, case)
    return doc, None


def store_result(out: Path, case: Case, doc: Mapping[str, Any]) -> dict[str, Any]:
    """Write a finished case: ``robot.urdf`` (perturbed cases) first, then ``result.json``; a report
    folder of an earlier result of the case's key is removed (it is not this result's)."""
    folder = case_folder(out, case)
    folder.mkdir(parents=True, exist_ok=True)
    doc = dict(doc)
    text = doc.pop("urdf", None)
    doc.pop("report", None)
    report = folder / REPORT
    if report.is_symlink() or report.exists():
        foreign = foreign_entries(report) if report.is_dir() and not report.is_symlink() else ["."]
        if foreign:
            raise OutputError(f"{report} holds {foreign[0]!r}, which dynval did not write: refusing to replace it "
                              "(nothing was deleted)", path=str(report), entry=foreign[0])
        shutil.rmtree(report)
    if text:
        write_atomically(folder / URDF, text)
    doc["urdf_file"] = URDF if text else None
    write_atomically(folder / RESULT, dumps(doc))
    _test_pause()  # the interrupt test's hook ($DYNVAL_TEST_WRITE_PAUSE, see report/files.py); no-op otherwise
    return doc


def store_report(out: Path, case: Case, files: Mapping[str, bytes]) -> Path:
    """Write a case's report folder ``cases/<key>/report`` atomically from its files' bytes."""
    def fill(tmp: Path) -> None:
        for rel, data in sorted(files.items()):
            target = tmp / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)

    return write_folder_atomically(case_folder(out, case) / REPORT, fill, force=True)


def has_report(out: Path, case: Case) -> bool:
    return (case_folder(out, case) / REPORT / "metrics.json").is_file()


def rerun_command(case: Case) -> str:
    """The command that reruns one case alone, in this process without Dask, and writes its full report
    folder: ``dynval sweep SPEC --case KEY --out KEY-alone`` (SPEC: the spec file relative to the working
    directory when it is under it, else its name)."""
    return " ".join(shlex.quote(w) for w in ("dynval", *case.command, "--out", f"{case.key}-alone"))


def case_record(case: Case) -> dict[str, Any]:
    """What ``sweep.json`` says of a case: enough to read it, and to run it again alone."""
    return {"index": case.index, "key": case.key, "id": case.id, "params": dict(case.params),
            "robot": case.robot.label, "trajectory": {"spec": dict(case.trajectory.spec), "fv": case.trajectory.fv},
            "perturbation": None if case.perturbation is None else case.perturbation.to_dict(),
            "settings": {"cg": case.cg, "rt": case.rt, "gravity": None if case.gravity is None else list(case.gravity),
                         "servo": None if case.servo is None else dataclasses.asdict(case.servo)},
            "methods": list(case.methods), "references": list(case.references),
            "derivatives": case.derivatives, "allow_limits": case.allow_limits,
            "command": rerun_command(case)}


def write_marker(out: Path, spec: SweepSpec, cases: Sequence[Case]) -> None:
    doc = {"schema": SCHEMA, "name": spec.name, "spec": spec.document, "versions": code_versions(),
           "cases": [case_record(c) for c in cases]}
    write_atomically(Path(out) / MARKER, dumps(doc))
