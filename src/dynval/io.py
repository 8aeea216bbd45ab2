"""Plain JSON, atomic file writes and the version block: the I/O every output of dynval shares.

* :func:`plain` turns numpy scalars and arrays, tuples and non-string keys into JSON's own types;
  :func:`dumps_json` writes indented JSON with insertion-ordered keys and floats by ``repr`` (they read
  back exactly); a NaN or an infinity is refused (``ValueError``), never written.
* :func:`write_atomically` writes one file through a temporary sibling and a rename: a reader sees the
  previous file or the new one, never half of one. (A whole report folder is written atomically by
  :func:`dynval.report.files.write_folder_atomically`, which uses the same rename.)
* :func:`versions` names the packages that decide the numbers.
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
from pathlib import Path
from typing import Any

import numpy as np

from ._version import __version__
from .errors import OutputError


def plain(obj: Any, *, nonfinite_as_null: bool = False) -> Any:
    """``obj`` with numpy scalars/arrays as Python numbers/lists, tuples as lists, keys as strings.

    ``nonfinite_as_null``: a NaN or infinite float becomes None (JSON null: a timing that was not measured);
    by default it stays, and :func:`dumps_json` refuses it.
    """
    if isinstance(obj, dict):
        return {str(k): plain(v, nonfinite_as_null=nonfinite_as_null) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v, nonfinite_as_null=nonfinite_as_null) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist(), nonfinite_as_null=nonfinite_as_null)
    if isinstance(obj, np.generic):
        obj = obj.item()
    if nonfinite_as_null and isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def dumps_json(doc: Any, *, indent: int = 2, nonfinite_as_null: bool = False) -> str:
    """JSON text of ``doc`` (through :func:`plain`): indented, insertion-ordered keys, a final newline.

    Raises:
        ValueError: a NaN or an infinity in ``doc`` (an undefined value must be said, not written as a number).
    """
    return json.dumps(plain(doc, nonfinite_as_null=nonfinite_as_null), indent=indent, allow_nan=False) + "\n"


def write_atomically(path: str | os.PathLike[str], data: bytes | str) -> Path:
    """Write ``path`` through a temporary sibling ``.NAME.tmp-PID`` and a rename (never half a file).

    No fsync: after a power cut the file may read back empty or cut; readers must check what they read.

    Raises:
        OutputError: the file cannot be written (the temporary sibling is removed).
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    payload = data.encode("utf-8") if isinstance(data, str) else data
    try:
        with open(tmp, "wb") as fh:
            fh.write(payload)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}", path=str(path)) from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    return path


def versions(*, python: bool = True) -> dict[str, str]:
    """Versions of the packages that decide the numbers (``python``: the interpreter's too)."""
    import pinocchio  # already imported by any study; here so that io stays cheap to import
    import scipy

    out = {"dynval": __version__, "pinocchio": str(pinocchio.__version__), "numpy": np.__version__,
           "scipy": scipy.__version__}
    if python:
        out["python"] = platform.python_version()
    return out
