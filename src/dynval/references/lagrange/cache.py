"""The disk cache of the ``lagrange`` reference's generated code, keyed by the URDF's sha256 and the generator's
own source."""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path
from typing import Any

#: Bump when the generated code's meaning changes (the cache key also hashes the generator's source).
CODE_VERSION = "2"
#: The modules whose source decides what the generated code means (hashed into every cache key).
GENERATOR_MODULES = ("tree.py", "symbolic.py", "codegen.py")

# --------------------------------------------------------------------------------------------------
# The disk cache
# --------------------------------------------------------------------------------------------------

def cache_dir() -> Path:
    """The cache folder: ``$DYNVAL_CACHE`` if set, else ``~/.cache/dynval`` (created when first written)."""
    env = os.environ.get("DYNVAL_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "dynval"


def _generator_id() -> str:
    digest = hashlib.sha256()
    for name in GENERATOR_MODULES:
        digest.update((Path(__file__).parent / name).read_bytes())
    return CODE_VERSION + "-" + digest.hexdigest()[:16]


def cache_key(urdf_sha256: str, points: tuple[str, ...] = ()) -> str:
    """The key of one URDF's generated code: its sha256, the point links asked for (see
    :func:`generate_source`) and this generator's version and source."""
    extra = "\0".join(points)
    return hashlib.sha256(f"dynval-lagrange\0{_generator_id()}\0{urdf_sha256}\0{extra}".encode()).hexdigest()


_HEADER = "# dynval-lagrange-cache key={key} body-sha256={body}\n"


def _read_cache(path: Path, key: str) -> str | None:
    """The cached source if the entry is complete and belongs to ``key``; None for a miss or a corrupt entry."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    head, sep, body = text.partition("\n")
    if not sep:
        return None
    expected = _HEADER.format(key=key, body=hashlib.sha256(body.encode("utf-8")).hexdigest())
    return body if head + "\n" == expected else None


def _write_cache(path: Path, key: str, body: str) -> str:
    """Write atomically (a temporary file in the same folder, then a rename); returns a status word."""
    text = _HEADER.format(key=key, body=hashlib.sha256(body.encode("utf-8")).hexdigest()) + body
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".lagrange-", suffix=".tmp")
    except OSError as exc:
        return f"not written ({exc.strerror or exc})"
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        return f"not written ({exc.strerror or exc})"
    return "written"


def _compile(body: str, key: str, points: tuple[str, ...] = ()) -> dict[str, Any] | None:
    namespace: dict[str, Any] = {}
    try:
        exec(compile(body, f"<dynval-lagrange {key[:12]}>", "exec"), namespace)
    except Exception:
        return None
    if namespace.get("KEY") != key or not callable(namespace.get("dynamics")) or \
            not callable(namespace.get("kinematics")) or not isinstance(namespace.get("CHAINS"), dict):
        return None
    if namespace.get("POINTS", []) != list(points) or (points and not callable(namespace.get("points"))):
        return None
    return namespace
