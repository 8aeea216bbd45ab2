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
import math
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


class _NotPlain(Exception):
    """A value :func:`_encode` does not write itself (a subclass of a JSON type, an unknown object)."""


_STRING = json.encoder.encode_basestring_ascii  # json.dumps' own (C) string escaping, ensure_ascii


def _encode(obj: Any, out: list[str], newline: str, step: str, nonfinite_as_null: bool) -> None:
    """Append ``plain(obj)``'s JSON text to ``out`` as ``json.dumps(indent=..., allow_nan=False)`` writes it
    (``newline``: a newline and the current indentation; ``step``: one level of it): the same bytes, with
    plain's conversions made on the way, a few times faster than the json module's indented (pure Python)
    encoder on a sweep's result documents."""
    t = type(obj)
    if t is str:
        out.append(_STRING(obj))
    elif t is float:
        if obj != obj or obj in (math.inf, -math.inf):
            if not nonfinite_as_null:
                raise ValueError("Out of range float values are not JSON compliant: " + repr(obj))
            out.append("null")
        else:
            out.append(float.__repr__(obj))
    elif t is int:
        out.append(int.__repr__(obj))
    elif obj is None:
        out.append("null")
    elif obj is True:
        out.append("true")
    elif obj is False:
        out.append("false")
    elif t is dict:
        if not obj:
            out.append("{}")
            return
        inner = newline + step
        sep = "{" + inner
        for k, v in obj.items():
            if type(k) is not str:  # plain's str(k) may make two keys one: json.dumps(plain(...)) says which
                raise _NotPlain(type(k))
            out.append(sep)
            out.append(_STRING(k))
            out.append(": ")
            _encode(v, out, inner, step, nonfinite_as_null)
            sep = "," + inner
        out.append(newline + "}")
    elif t is list or t is tuple or t is np.ndarray:
        items = obj.tolist() if t is np.ndarray else obj
        if t is np.ndarray and not isinstance(items, list):  # a 0-d array: its scalar
            _encode(items, out, newline, step, nonfinite_as_null)
            return
        if not items:
            out.append("[]")
            return
        inner = newline + step
        sep = "[" + inner
        for v in items:
            out.append(sep)
            _encode(v, out, inner, step, nonfinite_as_null)
            sep = "," + inner
        out.append(newline + "]")
    elif isinstance(obj, np.generic):
        item = obj.item()
        if isinstance(item, np.generic):  # e.g. a longdouble, which has no Python type: json.dumps refuses it
            raise _NotPlain(t)
        _encode(item, out, newline, step, nonfinite_as_null)
    else:
        raise _NotPlain(t)


def dumps_json(doc: Any, *, indent: int = 2, nonfinite_as_null: bool = False) -> str:
    """JSON text of ``doc`` (through :func:`plain`): indented, insertion-ordered keys, a final newline.

    The text is ``json.dumps(plain(doc), indent=indent, allow_nan=False)``'s, byte for byte (written by
    :func:`_encode`; a document holding other types than plain's goes through json.dumps itself).

    Raises:
        ValueError: a NaN or an infinity in ``doc`` (an undefined value must be said, not written as a number).
    """
    out: list[str] = []
    try:
        _encode(doc, out, "\n", " " * indent, nonfinite_as_null)
    except _NotPlain:
        return json.dumps(plain(doc, nonfinite_as_null=nonfinite_as_null), indent=indent, allow_nan=False) + "\n"
    out.append("\n")
    return "".join(out)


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
