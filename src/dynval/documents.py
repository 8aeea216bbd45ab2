"""Reading the JSON/YAML documents users give (trajectory specs, sweep specs), with the guards they need.

One reader for every such file: a regular file only (opened without blocking, so a FIFO, a device such as
/dev/zero or a socket is refused at once, never read), a size cap checked on the open file, UTF-8, JSON without NaN/Infinity constants, YAML by
``safe_load`` (no tags that build Python objects), and refusal of what is small on disk but huge or
endless in memory: a YAML alias that refers to itself, a "billion laughs" of aliases, nesting deep
enough to exhaust the recursion limit. Each refusal is the caller's ``DynvalError`` subclass, one line.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from .errors import DynvalError

#: Largest document read (bytes).
MAX_DOCUMENT_BYTES = 4 * 1024 * 1024
#: Most values a document may hold with its YAML aliases expanded (an alias bomb is small on disk).
MAX_DOCUMENT_VALUES = 100_000
SUFFIXES = (".json", ".yaml", ".yml")


def check_expanded_size(doc: Any, path: Path, *, error: type[DynvalError]) -> None:
    """Refuse a document that holds itself (a recursive YAML alias) or too many values once aliases are
    expanded (a YAML "billion laughs"); shared nodes are counted once per reference, each computed once."""
    sizes: dict[int, int] = {}
    busy: set[int] = set()

    def size(node: Any) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if not isinstance(node, (Mapping, list, tuple)):
            return 1
        if key in busy:
            raise error(f"{path.name}: refused: a YAML alias refers to itself", path=str(path))
        busy.add(key)
        items = [x for kv in node.items() for x in kv] if isinstance(node, Mapping) else list(node)
        total = 1 + sum(size(x) for x in items)
        busy.discard(key)
        sizes[key] = total
        return total

    total = size(doc)
    if total > MAX_DOCUMENT_VALUES:
        raise error(f"{path.name}: refused: {total} values once YAML aliases are expanded "
                    f"(at most {MAX_DOCUMENT_VALUES})", path=str(path))


def read_at_most(fd: int, size: int) -> bytes:
    """Up to ``size`` bytes from the open file ``fd`` (fewer at its end), read in chunks of at most 1 MB."""
    chunks, total = [], 0
    while total < size:
        chunk = os.read(fd, min(1 << 20, size - total))
        if not chunk:
            break
        chunks.append(chunk)
        total += len(chunk)
    return b"".join(chunks)


def read_regular_file(path: str | Path, *, limit: int, error: type[DynvalError]) -> bytes:
    """The bytes of ``path`` if it is a regular file of at most ``limit`` bytes.

    Opened with ``O_NONBLOCK`` and checked by ``fstat`` on the open file (no race between a check and the
    read): a FIFO, a device (/dev/zero), a socket or a folder is refused without waiting or reading, and at
    most ``limit + 1`` bytes are ever read (a file that grows while it is read is refused too).

    Raises:
        ``error``: missing, not a regular file, larger than ``limit``, unreadable (each said by name).
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise error(f"{path}: no such file", path=str(path)) from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder, not a file", path=str(path)) from None
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror}", path=str(path)) from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise error(f"{path}: is a folder, not a file", path=str(path))
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{path}: not a regular file (a FIFO, device or socket is not read)", path=str(path))
        if st.st_size > limit:
            raise error(f"{path.name}: larger than {limit} bytes", path=str(path), limit=limit)
        data = read_at_most(fd, limit + 1)
        if len(data) > limit:
            raise error(f"{path.name}: larger than {limit} bytes", path=str(path), limit=limit)
        return data
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror}", path=str(path)) from None
    finally:
        os.close(fd)


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading numbers as YAML 1.2 (and JSON) do: ``1e308``, ``1e-3``, ``2.5e3`` are
    floats. YAML 1.1's float needs a dot and a signed exponent, so that ``samples: 1e8`` or ``sigma: 1e3``
    were the strings '1e8' and '1e3', refused as "must be a number, got '1e3'" (or read as numbers by
    some fields and not others)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                   |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
                   |\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
                   |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
                   |[-+]?\.(?:inf|Inf|INF)
                   |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def check_name_length(path: str | os.PathLike[str], *, error: type[DynvalError], what: str, **data: Any) -> None:
    """Refuse (``error``) a path the file system cannot even look up because a name in it is too long
    (``ENAMETOOLONG``: a file name over 255 bytes, a path over 4096): Python's ``Path.exists()``,
    ``is_file()`` and ``is_symlink()`` raise OSError then instead of answering False. Any other answer of
    the look-up (the path exists or not) is the caller's to judge."""
    try:
        os.lstat(path)
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            text = os.fspath(path)
            shown = text if len(text) <= 60 else text[:57] + "..."
            raise error(f"{what} {shown!r}: a name in it is longer than the file system allows "
                        f"({len(text)} characters; {exc.strerror})", path=text, **data) from None


def read_document(path: str | Path, *, error: type[DynvalError], what: str) -> Any:
    """The parsed content of a ``.json``/``.yaml``/``.yml`` file ``path``.

    Args:
        error: the DynvalError subclass to raise (TrajectoryError, SettingsError, ...).
        what: what the file is, for messages ("a trajectory spec", "a sweep spec").

    Raises:
        ``error``: a wrong suffix, unreadable, too large, not UTF-8, not valid JSON/YAML, a NaN/Infinity
        constant in JSON, a self-referring or exploding YAML alias, nesting too deep.
    """
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise error(f"{path.name}: {what} is a .json, .yaml or .yml file", path=str(path))
    try:
        text = read_regular_file(path, limit=MAX_DOCUMENT_BYTES, error=error).decode("utf-8-sig")
    except UnicodeDecodeError:
        raise error(f"{path.name}: not UTF-8 text", path=str(path)) from None

    def refused(exc: ValueError, what: str) -> DynvalError:
        """A parser's ValueError as the named error: an integer beyond Python's int() digits limit, else bad syntax."""
        if "digits" in str(exc):
            return error(f"{path.name}: refused: an integer of over 4,300 digits", path=str(path))
        return error(f"{path.name}: not valid {what}: {' '.join(str(exc).split())}", path=str(path))

    def no_constant(name: str) -> Any:
        raise error(f"{path.name}: {name} is not a number JSON allows", path=str(path))

    try:
        if path.suffix.lower() == ".json":
            try:
                return json.loads(text, parse_constant=no_constant)
            except ValueError as exc:
                raise refused(exc, "JSON") from None
        try:
            doc = yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader (no tags that build objects)
        except yaml.YAMLError as exc:
            raise error(f"{path.name}: not valid YAML: {' '.join(str(exc).split())}", path=str(path)) from None
        except ValueError as exc:  # a constructor's: an integer of over 4,300 digits (Python's int() limit)
            raise refused(exc, "YAML") from None
        check_expanded_size(doc, path, error=error)
        return doc
    except RecursionError:
        raise error(f"{path.name}: refused: nested too deeply", path=str(path)) from None
