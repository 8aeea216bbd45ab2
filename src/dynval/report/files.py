"""The machine-readable files (metrics.json, series.csv) and the atomic report folder.

Determinism: no clocks, no absolute paths, rows and series in a fixed sort order, floats written with
``repr`` (they read back exactly), JSON without NaN/inf (an undefined value is ``null`` plus an
``undefined_at`` list, or the word ``undefined`` in series.csv).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any, Callable

from ..errors import OutputError

SCHEMA = "dynval.metrics/1"
CSV_COLUMNS = ("k", "t", "quantity", "unit", "source", "variant", "sampling", "coordinates", "value")


def versions() -> dict[str, str]:
    """Versions of the packages that decide the numbers."""
    import platform

    import numpy
    import pinocchio
    import scipy

    from .. import __version__

    return {"dynval": __version__, "pinocchio": str(pinocchio.__version__), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "python": platform.python_version()}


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


def dumps_json(doc: Any) -> str:
    """JSON text: indented, insertion-ordered keys, no NaN/inf (raises ValueError on one)."""
    return json.dumps(_plain(doc), indent=2, allow_nan=False) + "\n"


def _plain(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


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
    if out.exists() or out.is_symlink():
        if not out.is_dir():
            raise OutputError(f"output {out} exists and is not a folder", path=str(out))
        if any(out.iterdir()):
            if not is_report_folder(out):
                raise OutputError(f"output folder {out} is not a dynval report: refusing to overwrite it",
                                  path=str(out))
            if not force:
                raise OutputError(f"output folder {out} holds a report already: use --force to replace it",
                                  path=str(out))
    parent = out.parent
    if parent.exists() and not parent.is_dir():
        raise OutputError(f"output {out}: {parent} is not a folder", path=str(out))


def write_folder_atomically(out: Path, fill: Callable[[Path], None], *, force: bool = False) -> Path:
    """Create ``out`` by filling a temporary sibling folder and renaming it into place.

    An exception or KeyboardInterrupt while filling leaves the previous folder (if any) untouched
    and no temporary folder behind.
    """
    out = Path(out)
    check_target(out, force=force)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {out.parent}: {exc.strerror}", path=str(out)) from None
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    old = out.parent / f".{out.name}.old-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        tmp.mkdir()
        fill(tmp)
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
        shutil.rmtree(tmp, ignore_errors=True)
    return out
