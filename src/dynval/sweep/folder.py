"""The sweep folder: its marker, each case's result written atomically, the worst cases' reports.

The layout (a *sweep folder*, marked by ``sweep.json``)::

    DIR/sweep.json              the spec as given, the cases (index, id, parameters), the versions
    DIR/cases/<id>/result.json  one case's result (rows, or its named error), written atomically
    DIR/cases/<id>/robot.urdf   the perturbed URDF the case ran on (perturbed cases only)
    DIR/cases/<id>/report/      the full report folder (write_report) of a worst case
    DIR/metrics.parquet, .csv   every case's metrics rows with its parameters (case_* columns)
    DIR/cases.parquet, .csv     one row per case: parameters, status, error
    DIR/summary.md, .html       error distributions per method and variant, worst and failed cases
    DIR/figures/*.png

``result.json`` is written to a temporary file and renamed (never half a file); a result that does
not read back whole (e.g. after a power cut) counts as not done. The folder refuses to be a file, a
symbolic link or a non-empty folder that is not a sweep folder.
"""

from __future__ import annotations

import contextlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import OutputError
from ..report.files import _test_pause, write_folder_atomically
from .case import Case, code_versions
from .spec import SCHEMA, SweepSpec
from .task import RESULT_SCHEMA

RESULT = "result.json"
URDF = "robot.urdf"
REPORT = "report"
MARKER = "sweep.json"


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes:
        out: the sweep folder. cases: every case of the spec.
        results: case id -> result document (every case with a result).
        computed: ids computed by this run. skipped: ids whose result was already there.
        missing: ids without a result (their task was lost). reports: ids with a report folder.
    """

    out: Path
    spec: SweepSpec
    cases: list[Case]
    results: dict[str, dict[str, Any]]
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    reports: list[str] = field(default_factory=list)

    @property
    def errors(self) -> list[str]:
        return [c.id for c in self.cases if self.results.get(c.id, {}).get("status") == "error"]


def check_sweep_folder(out: Path) -> None:
    """Refuse a path that is a file, a symlink, or a non-empty folder without a sweep marker."""
    out = Path(out)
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
    marker = out / MARKER
    try:
        doc = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        doc = None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise OutputError(f"folder {out} is not a dynval sweep folder (no {MARKER}): refusing to write into it",
                          path=str(out))


def write_atomically(path: Path, data: bytes | str) -> None:
    """Write ``path`` through a temporary sibling and a rename (never half a file)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    payload = data.encode("utf-8") if isinstance(data, str) else data
    try:
        with open(tmp, "wb") as fh:  # no fsync: after a power cut a result may read back empty or cut,
            fh.write(payload)       # and read_result() then takes the case as not done (it runs again)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}", path=str(path)) from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def _plain(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON")


def dumps(doc: Any) -> str:
    """JSON text of a result (floats by repr, so they read back exactly; no NaN/inf)."""
    return json.dumps(doc, indent=1, sort_keys=False, allow_nan=False, default=_plain) + "\n"


def read_result(out: Path, case: Case) -> dict[str, Any] | None:
    """The case's stored result, or None if there is none or it is not a whole result of this case."""
    path = Path(out) / "cases" / case.id / RESULT
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("schema") != RESULT_SCHEMA or doc.get("id") != case.id:
        return None
    if doc.get("status") not in ("ok", "error") or not isinstance(doc.get("rows"), list):
        return None
    return doc


def store_result(out: Path, case: Case, doc: Mapping[str, Any]) -> dict[str, Any]:
    """Write a finished case: ``robot.urdf`` (perturbed cases) first, then ``result.json``."""
    folder = Path(out) / "cases" / case.id
    folder.mkdir(parents=True, exist_ok=True)
    doc = dict(doc)
    text = doc.pop("urdf", None)
    doc.pop("report", None)
    if text:
        write_atomically(folder / URDF, text)
    doc["urdf_file"] = URDF if text else None
    write_atomically(folder / RESULT, dumps(doc))
    _test_pause()  # the interrupt test's hook ($DYNVAL_TEST_WRITE_PAUSE, see report/files.py); no-op otherwise
    return doc


def store_report(out: Path, case: Case, files: Mapping[str, bytes]) -> Path:
    """Write a case's report folder ``cases/<id>/report`` atomically from its files' bytes."""
    def fill(tmp: Path) -> None:
        for rel, data in sorted(files.items()):
            target = tmp / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)

    return write_folder_atomically(Path(out) / "cases" / case.id / REPORT, fill, force=True)


def has_report(out: Path, case: Case) -> bool:
    return (Path(out) / "cases" / case.id / REPORT / "metrics.json").is_file()


def write_marker(out: Path, spec: SweepSpec, cases: Sequence[Case]) -> None:
    doc = {"schema": SCHEMA, "name": spec.name, "spec": spec.document, "versions": code_versions(),
           "cases": [{"index": c.index, "id": c.id, "params": dict(c.params)} for c in cases]}
    write_atomically(Path(out) / MARKER, dumps(doc))
