"""dynval's per-user disk store: entries that only this user's own dynval wrote are ever read back.

Two caches use it: the ``lagrange`` reference's generated code (:mod:`dynval.references.lagrange.cache`, an
entry of which is executed when read) and yourdfpy's reading of a URDF (:mod:`dynval.urdf_reading`, plain
JSON data). The rules are the same for both:

* **signed**: each entry carries an HMAC-SHA256 of its key and body, made with a per-user secret key that
  lives outside the cache, in the user's config folder (:func:`key_path`: ``$XDG_CONFIG_HOME/dynval/cache-key``
  or ``~/.config/dynval/cache-key``; 32 random bytes, hex, created mode 0600 in a folder created 0700; used
  only while it is a regular file owned by the user with no group or other permissions). A file with the
  right name and a correct checksum but no valid signature (planted by another user, restored from a shared
  CI cache, copied from another machine) is refused before any of it is used: the signature is checked on the
  bytes read, and only those bytes are returned.
* **owned**: the cache folder and the entry must be owned by the current user and writable by nobody else
  (no group/other write bit); a shared or world-writable folder (mode 1777, ``DYNVAL_CACHE`` pointing at
  one) is neither read nor written.
* **regular files, bounded**: the folder is opened once and every entry is opened relative to it
  (``dir_fd``) with ``O_NOFOLLOW | O_NONBLOCK`` and checked by ``fstat`` (a FIFO, device or link is refused
  without blocking), and read up to a size limit (:data:`MAX_ENTRY_BYTES`).

Writes are atomic (a ``O_EXCL`` temporary file of mode 0600 in the same folder, then a rename) and go only to
a folder that passes the same checks. The store is optional: when it cannot be used (no home folder, an
unknown ``~user`` in ``DYNVAL_CACHE``, an unsafe folder or key), :class:`CacheUnavailable` says why and the
caller computes without it.

This module knows nothing of the entries' content: it stores, authenticates and returns text.
"""

from __future__ import annotations

import errno
import hashlib
import hmac
import os
import secrets
import stat
from dataclasses import dataclass
from pathlib import Path

from .documents import read_at_most

#: Largest entry read or written (bytes); a larger one is kept in memory only.
MAX_ENTRY_BYTES = 64 * 1024 * 1024
#: Size of the per-user signing key (bytes; stored as hex).
KEY_BYTES = 32


class CacheUnavailable(Exception):
    """The disk cache cannot be used at all (``reason``: one line, e.g. ``HOME is empty``)."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


# --------------------------------------------------------------------------------------------------
# Where: the cache folder and the key file
# --------------------------------------------------------------------------------------------------

def _home() -> Path:
    """The user's home folder from ``$HOME`` (the password database's when HOME is unset).

    Raises:
        CacheUnavailable: HOME is set but empty or not an absolute path, or no home is known.
    """
    env = os.environ.get("HOME")
    if env is not None:
        if not env or not os.path.isabs(env):
            raise CacheUnavailable(f"HOME is {'empty' if not env else 'not an absolute path: ' + repr(env)} "
                                   "(set HOME, or DYNVAL_CACHE and XDG_CONFIG_HOME)")
        return Path(env)
    try:
        import pwd

        return Path(pwd.getpwuid(os.getuid()).pw_dir)
    except (ImportError, KeyError, AttributeError):
        raise CacheUnavailable("no home folder is known (set HOME)") from None


def _expand(text: str, variable: str) -> Path:
    """``text`` (the value of ``variable``) with a leading ``~`` or ``~user`` expanded."""
    if text.startswith("~"):
        user = text[1:].split("/", 1)[0]
        if not user:
            return _home() / text[1:].lstrip("/")
        expanded = os.path.expanduser(text)
        if expanded == text:
            raise CacheUnavailable(f"{variable}={text!r}: no user {user!r}")
        return Path(expanded)
    return Path(text)


def cache_dir() -> Path:
    """The cache folder: ``$DYNVAL_CACHE`` if set (``~`` and ``~user`` expanded), else
    ``$XDG_CACHE_HOME/dynval`` (when absolute), else ``~/.cache/dynval`` (created when first written).

    Raises:
        CacheUnavailable: an unknown ``~user``, an empty or relative HOME.
    """
    env = os.environ.get("DYNVAL_CACHE")
    if env:
        return _expand(env, "DYNVAL_CACHE")
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if os.path.isabs(xdg):
        return Path(xdg) / "dynval"
    return _home() / ".cache" / "dynval"


def key_path() -> Path:
    """The per-user signing key: ``$XDG_CONFIG_HOME/dynval/cache-key`` (when absolute), else
    ``~/.config/dynval/cache-key``.

    Raises:
        CacheUnavailable: an empty or relative HOME.
    """
    xdg = os.environ.get("XDG_CONFIG_HOME", "")
    base = Path(xdg) if os.path.isabs(xdg) else _home() / ".config"
    return base / "dynval" / "cache-key"


# --------------------------------------------------------------------------------------------------
# Safe opening: owner, permissions, file type, size
# --------------------------------------------------------------------------------------------------

def _uid() -> int | None:
    getuid = getattr(os, "getuid", None)
    return getuid() if getuid is not None else None


def _unsafe(st: os.stat_result, *, what: str, private: bool = False) -> str | None:
    """Why a file or folder (its ``fstat``) may not be trusted, or None: owned by another user,
    writable by group or others (``private``: any group/other permission)."""
    uid = _uid()
    if uid is not None and st.st_uid != uid:
        return f"{what} is owned by uid {st.st_uid}, not by this user (uid {uid})"
    mode = stat.S_IMODE(st.st_mode)
    if private and mode & 0o077:
        return f"{what} has mode {mode:04o} (group or others may use it; it must be 0600)"
    if mode & 0o022:
        return f"{what} is writable by others (mode {mode:04o})"
    return None


_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)
_DIRECTORY = getattr(os, "O_DIRECTORY", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


def _open_folder(folder: Path, *, create: bool) -> int:
    """A file descriptor of ``folder`` (followed if a link) once it passes :func:`_unsafe`.

    Raises:
        FileNotFoundError: missing and not ``create``. CacheUnavailable: unsafe, or cannot be created/opened.
    """
    if create:
        try:
            os.makedirs(folder, mode=0o700, exist_ok=True)
        except OSError as exc:
            raise CacheUnavailable(f"cannot create {folder}: {exc.strerror or exc}") from None
    try:
        fd = os.open(folder, os.O_RDONLY | _DIRECTORY | _CLOEXEC | _NONBLOCK)
    except FileNotFoundError:
        if create:
            raise CacheUnavailable(f"{folder} vanished") from None
        raise
    except OSError as exc:
        raise CacheUnavailable(f"cannot open {folder}: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        why = _unsafe(st, what=f"cache folder {folder}") if stat.S_ISDIR(st.st_mode) else f"{folder} is not a folder"
    except OSError as exc:
        why = f"cannot inspect {folder}: {exc.strerror or exc}"
    if why is not None:
        os.close(fd)
        raise CacheUnavailable(why)
    return fd


def _read_regular(name: str, *, dir_fd: int, what: str, limit: int, private: bool = False) -> bytes:
    """The bytes of the regular file ``name`` in the folder ``dir_fd`` (never a link, FIFO or device;
    owned by this user, see :func:`_unsafe`; at most ``limit`` bytes).

    Raises:
        FileNotFoundError: no such entry. ValueError: the entry is refused (the message says why).
    """
    try:
        fd = os.open(name, os.O_RDONLY | _NOFOLLOW | _NONBLOCK | _CLOEXEC, dir_fd=dir_fd)
    except FileNotFoundError:
        raise
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ValueError(f"{what} is a symbolic link") from None
        raise ValueError(f"{what} cannot be opened: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"{what} is not a regular file")
        why = _unsafe(st, what=what, private=private)
        if why is not None:
            raise ValueError(why)
        if st.st_size > limit:
            raise ValueError(f"{what} is larger than {limit} bytes")
        data = read_at_most(fd, limit + 1)
        if len(data) > limit:
            raise ValueError(f"{what} is larger than {limit} bytes")
        return data
    except OSError as exc:
        raise ValueError(f"{what} cannot be read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)


def _temporary(name: str, data: bytes, *, dir_fd: int) -> str:
    """A new file (``O_EXCL``, mode 0600) beside ``name`` in the folder ``dir_fd`` holding ``data``; its name."""
    tmp = f".{name}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC, 0o600, dir_fd=dir_fd)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    except BaseException:
        os.unlink(tmp, dir_fd=dir_fd)
        raise
    finally:
        os.close(fd)
    return tmp


def _write_new(name: str, data: bytes, *, dir_fd: int) -> None:
    """Write ``data`` to ``name`` in the folder ``dir_fd`` atomically: a :func:`_temporary` file, then a rename
    over ``name`` (a link or FIFO in its place is replaced, never followed)."""
    tmp = _temporary(name, data, dir_fd=dir_fd)
    try:
        os.replace(tmp, name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
    except BaseException:
        try:
            os.unlink(tmp, dir_fd=dir_fd)
        except OSError:
            pass
        raise


# --------------------------------------------------------------------------------------------------
# The per-user signing key
# --------------------------------------------------------------------------------------------------

def signing_key(*, create: bool = True) -> bytes:
    """This user's cache signing key (:func:`key_path`), created on first use (``create``).

    Raises:
        CacheUnavailable: no home, the key file or its folder unsafe or unreadable, not a key.
    """
    path = key_path()
    if create:
        try:
            os.makedirs(path.parent, mode=0o700, exist_ok=True)
        except OSError as exc:
            raise CacheUnavailable(f"cannot create {path.parent}: {exc.strerror or exc}") from None
    try:
        dfd = os.open(path.parent, os.O_RDONLY | _DIRECTORY | _CLOEXEC | _NONBLOCK)
    except OSError as exc:
        raise CacheUnavailable(f"cannot open {path.parent}: {exc.strerror or exc}") from None
    try:
        why = _unsafe(os.fstat(dfd), what=f"the key's folder {path.parent}")
        if why is not None:
            raise CacheUnavailable(why)
        for _ in range(2):
            try:
                text = _read_regular(path.name, dir_fd=dfd, what=f"the cache key {path}", limit=4 * KEY_BYTES,
                                     private=True)
            except FileNotFoundError:
                if not create:
                    raise CacheUnavailable(f"no cache key {path}") from None
                _create_key(path.name, dir_fd=dfd)
                continue
            except ValueError as exc:
                raise CacheUnavailable(str(exc)) from None
            try:
                key = bytes.fromhex(text.decode("ascii").strip())
            except (UnicodeDecodeError, ValueError):
                key = b""
            if len(key) != KEY_BYTES:
                raise CacheUnavailable(f"the cache key {path} is not {KEY_BYTES} bytes of hex (remove it: a new "
                                       "one is made)")
            return key
        raise CacheUnavailable(f"the cache key {path} cannot be created")  # pragma: no cover - a race lost twice
    finally:
        os.close(dfd)


def _create_key(name: str, *, dir_fd: int) -> None:
    """A new random key published without ever showing a partial file: a :func:`_temporary` file, then
    hard-linked to ``name`` (fails if another process made one first; then that one is used)."""
    try:
        tmp = _temporary(name, (secrets.token_hex(KEY_BYTES) + "\n").encode("ascii"), dir_fd=dir_fd)
    except OSError as exc:
        raise CacheUnavailable(f"cannot create the cache key: {exc.strerror or exc}") from None
    try:
        os.link(tmp, name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd, follow_symlinks=False)
    except FileExistsError:
        pass
    except OSError as exc:
        raise CacheUnavailable(f"cannot create the cache key: {exc.strerror or exc}") from None
    finally:
        try:
            os.unlink(tmp, dir_fd=dir_fd)
        except OSError:
            pass


# --------------------------------------------------------------------------------------------------
# Signed entries
# --------------------------------------------------------------------------------------------------

def _mac(secret: bytes, key: str, body: bytes) -> str:
    return hmac.new(secret, key.encode("ascii") + b"\0" + body, hashlib.sha256).hexdigest()


def _header(tag: str, key: str, mac: str) -> bytes:
    """An entry's first line: ``# TAG key=KEY hmac-sha256=MAC``."""
    return f"# {tag} key={key} hmac-sha256={mac}\n".encode("ascii")


@dataclass(frozen=True)
class Lookup:
    """What the store gave for one key: ``body`` (the authenticated text) or None, and ``refused``
    (why an entry that was there was not used; empty for a plain miss)."""

    body: str | None
    refused: str = ""


def read_signed(folder: Path, name: str, key: str, *, secret: bytes, tag: str,
                limit: int = MAX_ENTRY_BYTES) -> Lookup:
    """The body of the entry ``name`` in ``folder`` if it is a regular file of this user, in a folder of this
    user, whose first line is ``tag``'s header for ``key`` signed with ``secret``; else why not. Nothing of a
    refused entry is returned.

    Raises:
        CacheUnavailable: the folder is unsafe or cannot be opened.
    """
    try:
        dfd = _open_folder(folder, create=False)
    except FileNotFoundError:
        return Lookup(None)
    try:
        data = _read_regular(name, dir_fd=dfd, what=f"cache entry {folder / name}", limit=limit)
    except FileNotFoundError:
        return Lookup(None)
    except ValueError as exc:
        return Lookup(None, str(exc))
    finally:
        os.close(dfd)
    head, sep, body = data.partition(b"\n")
    if not sep or not hmac.compare_digest(head + sep, _header(tag, key, _mac(secret, key, body))):
        return Lookup(None, f"cache entry {folder / name} is not signed with this user's key (altered, "
                            "truncated, or written by someone else)")
    try:
        return Lookup(body.decode("utf-8"))
    except UnicodeDecodeError:  # pragma: no cover - signed by us, so written by us as UTF-8
        return Lookup(None, f"cache entry {folder / name} is not UTF-8")


def write_signed(folder: Path, name: str, key: str, body: str, *, secret: bytes, tag: str,
                 limit: int = MAX_ENTRY_BYTES) -> str:
    """Write the entry ``name`` (``tag``'s header for ``key``, signed with ``secret``, then ``body``) atomically
    into ``folder`` (created 0700); a status word: ``written`` or ``not written (why)``."""
    data = body.encode("utf-8")
    data = _header(tag, key, _mac(secret, key, data)) + data
    if len(data) > limit:
        return f"not written (larger than {limit} bytes)"
    try:
        dfd = _open_folder(folder, create=True)
    except CacheUnavailable as exc:
        return f"not written ({exc.reason})"
    try:
        _write_new(name, data, dir_fd=dfd)
    except OSError as exc:
        return f"not written ({exc.strerror or exc})"
    finally:
        os.close(dfd)
    return "written"
