"""The disk cache of the ``lagrange`` reference's generated code, keyed by the URDF's sha256 and the generator's
own source.

What is cached is Python source, and loading an entry means executing it (beside each source entry, the code
it compiles to, signed the same way and keyed by that source's hash and this Python's bytecode format, so that
a second load does not compile it again: :func:`_code`). So an entry is executed only when
dynval can tell that this user's own dynval wrote it (:mod:`dynval.store`: signed with a per-user key, owned
by the user in a folder of the user's, a bounded regular file); anything else is derived again (and said so,
by a :class:`CacheWarning`), never run. When the cache cannot be used at all (no home folder, an unknown
``~user`` in ``DYNVAL_CACHE``, an unsafe folder or key), the code is derived in memory and the reason is given
(:class:`CacheUnavailable`).

This module knows nothing of the generated code's content: it stores, authenticates and returns text.
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import importlib.util
import marshal
import sys
import warnings
from pathlib import Path
from types import CodeType
from typing import Any

from ...errors import CacheWarning
from ...urdf_reading import reader_versions
from ...store import (KEY_BYTES, MAX_ENTRY_BYTES, CacheUnavailable, Lookup, _mac, cache_dir, key_path,  # noqa: F401
                      read_signed, signing_key, write_signed)

#: Bump when the generated code's meaning changes (the cache key also hashes the generator's source).
CODE_VERSION = "3"
#: The entries' file format (header, signature); part of every key, so entries of another format are never read.
ENTRY_FORMAT = "hmac-sha256/1"
#: The modules whose source decides what the generated code means (hashed into every cache key): paths
#: relative to this folder (the URDF's reading, dynval/urdf_reading.py, gives the tree the code is derived from).
GENERATOR_MODULES = ("tree.py", "symbolic.py", "codegen.py", "../../urdf_reading.py")
#: The tag of an entry's signed first line.
TAG = "dynval-lagrange-cache"
#: ... and of an entry of compiled code (:func:`_code`).
CODE_TAG = "dynval-lagrange-code"


# --------------------------------------------------------------------------------------------------
# Keys and entries
# --------------------------------------------------------------------------------------------------

def _generator_id() -> str:
    digest = hashlib.sha256()
    for name in GENERATOR_MODULES:
        digest.update((Path(__file__).parent / name).resolve().read_bytes())
    return CODE_VERSION + "-" + digest.hexdigest()[:16]


def cache_key(urdf_sha256: str, points: tuple[str, ...] = ()) -> str:
    """The key of one URDF's generated code: its sha256, the point links asked for (see
    :func:`generate_source`), this generator's version and source, the entry format, and the versions of the
    packages that read the URDF for it (yourdfpy, trimesh: :func:`dynval.urdf_reading.reader_versions`; an
    upgrade that reads a file differently derives the Lagrangian again)."""
    extra = "\0".join(points)
    return hashlib.sha256(f"dynval-lagrange\0{ENTRY_FORMAT}\0{_generator_id()}\0{reader_versions()}\0"
                          f"{urdf_sha256}\0{extra}".encode()).hexdigest()


def entry_name(key: str) -> str:
    """The file name of ``key``'s entry in the cache folder."""
    return f"lagrange-{key[:32]}.py"


def read_entry(folder: Path, key: str, *, secret: bytes) -> Lookup:
    """The cached source of ``key`` if its entry in ``folder`` is a regular file of this user, in a folder
    of this user, signed with ``secret``; else why not (:func:`dynval.store.read_signed`). Nothing of a
    refused entry is executed or kept.

    Raises:
        CacheUnavailable: the folder is unsafe or cannot be opened.
    """
    return read_signed(folder, entry_name(key), key, secret=secret, tag=TAG)


def write_entry(folder: Path, key: str, body: str, *, secret: bytes) -> str:
    """Write ``key``'s entry (signed with ``secret``) atomically into ``folder`` (created 0700); a status word:
    ``written`` or ``not written (why)``."""
    return write_signed(folder, entry_name(key), key, body, secret=secret, tag=TAG)


def code_key(key: str, body: str) -> str:
    """The key of the compiled code of one entry's source: the entry's key, the sha256 of that very source, and
    this Python's bytecode format (its magic number and cache tag: another Python compiles the source again)."""
    digest = hashlib.sha256(body.encode("utf-8")).hexdigest()
    return hashlib.sha256(f"dynval-lagrange-code\0{key}\0{digest}\0{importlib.util.MAGIC_NUMBER.hex()}\0"
                          f"{sys.implementation.cache_tag}".encode()).hexdigest()


def _code(body: str, key: str, folder: Path | None, secret: bytes) -> CodeType:
    """``body`` compiled: from its signed entry of compiled code in ``folder`` (what :func:`marshal.dumps` wrote
    there, as base64, signed like the source; a Panda's source takes 0.23 s to compile, its code 0.01 s to load),
    else compiled now and written there (best effort: a cache that cannot take it compiles again next time).
    Only source that is authenticated or generated here reaches this function, and the code's key hashes it."""
    name = f"{key[:12]}"
    if folder is None:
        return compile(body, f"<dynval-lagrange {name}>", "exec")
    ck = code_key(key, body)
    entry = f"lagrange-{ck[:32]}.code"
    with contextlib.suppress(CacheUnavailable, OSError):  # no usable code entry: the source is compiled
        found = read_signed(folder, entry, ck, secret=secret, tag=CODE_TAG)
        if found.body is not None:
            with contextlib.suppress(Exception):  # not this Python's after all: compiled again
                code = marshal.loads(base64.b64decode(found.body))
                if isinstance(code, CodeType):
                    return code
    code = compile(body, f"<dynval-lagrange {name}>", "exec")
    with contextlib.suppress(OSError, CacheUnavailable):
        write_signed(folder, entry, ck, base64.b64encode(marshal.dumps(code)).decode("ascii"), secret=secret,
                     tag=CODE_TAG)
    return code


def _compile(body: str, key: str, points: tuple[str, ...] = (), *, folder: Path | None = None,
             secret: bytes = b"") -> dict[str, Any] | None:
    """Execute ``body`` (source this process generated, or an authenticated entry: :func:`read_entry`) and
    check that it defines what a model needs; None if it does not. With ``folder`` (the cache's) and its
    ``secret``, the compiled code is read from there or written there (:func:`_code`)."""
    namespace: dict[str, Any] = {}
    try:
        exec(_code(body, key, folder, secret), namespace)
    except Exception:
        return None
    if namespace.get("KEY") != key or not callable(namespace.get("dynamics")) or \
            not callable(namespace.get("kinematics")) or not isinstance(namespace.get("CHAINS"), dict) or \
            not isinstance(namespace.get("ROWS"), dict) or not isinstance(namespace.get("SHAPES"), dict):
        return None
    if namespace.get("POINTS", []) != list(points) or (points and not callable(namespace.get("points"))):
        return None
    return namespace


def warn(message: str) -> None:
    """Say that the disk cache was not used as it could have been (:class:`CacheWarning`)."""
    warnings.warn(f"lagrange cache: {message}", CacheWarning, stacklevel=3)
