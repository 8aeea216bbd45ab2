"""xacro robot descriptions: detected, and expanded to URDF with the ``xacro`` package (optional extra).

A file is xacro when it uses the xacro language: an element in the xacro namespace (``<xacro:macro>``,
``<xacro:include>``, ``<xacro:property>``...) or a ``${...}`` / ``$(...)`` substitution in an attribute.
A URDF that only declares ``xmlns:xacro`` (many expanded files keep it) is read as it is.

Expansion runs the PyPI ``xacro`` package (``pip install -e ".[xacro]"``) in-process. Its ``$(find PKG)``
normally asks ROS's package index; here a package is found, in this order, in ``package_dirs``
(``--package-dir PKG=PATH``, repeatable), in the folders of ``ROS_PACKAGE_PATH`` (a folder named PKG, or
holding a ``package.xml`` whose ``<name>`` is PKG, up to two levels down), and among the xacro file's
own ancestors (a folder holding a ``package.xml`` named PKG, or a folder named PKG). ``xacro_args``
(``--xacro-arg NAME:=VALUE``) are xacro's ``$(arg NAME)`` values. What xacro prints on stderr is kept
out of dynval's output; its first line becomes the error.

xacro reads the files the description includes (as ROS's xacro does); the expanded text is checked like
any URDF (no DTD, no entities, size cap) before anything else parses it.
"""

from __future__ import annotations

import contextlib
import io
import os
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Iterator, Mapping

from .errors import XacroError
from .urdf_checks import MAX_URDF_BYTES

#: The xacro namespaces seen in the wild (ROS 1 and ROS 2 spellings).
XACRO_NAMESPACES = ("http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro", "http://wiki.ros.org/xacro",
                    "http://www.ros.org/xacro")
#: Largest package.xml read while looking for a package (bytes).
MAX_PACKAGE_XML = 1 << 20
#: How to install the extra, for messages.
INSTALL = 'pip install -e ".[xacro]" (or pip install xacro)'


def is_xacro(data: bytes) -> bool:
    """True when the XML uses the xacro language (module docstring); False for any other document,
    including one that is not well-formed (the URDF checks report that)."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError:
        return False
    for el in root.iter():
        tag = str(el.tag)
        if tag.startswith("{") and ("xacro" in tag.split("}", 1)[0]):
            return True
        if any("${" in v or "$(" in v for v in el.attrib.values()):
            return True
    return False


def expand_if_xacro(data: bytes, path: Path, *, package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
                    xacro_args: Mapping[str, str] | None = None) -> bytes | None:
    """The URDF a xacro file expands to (UTF-8 bytes), or None when ``data`` is not xacro.

    Raises:
        XacroError: the extra is not installed, a package is not found, or xacro refuses the file.
    """
    if not is_xacro(data):
        return None
    try:
        import xacro
        import xacro.substitution_args as subst
    except ImportError:
        raise XacroError(f"{path.name} is a xacro file: expanding it needs the optional extra xacro ({INSTALL}), "
                         f"or expand it by hand (xacro {path.name} > {path.stem}.urdf) and give dynval the URDF",
                         path=str(path)) from None
    dirs = {str(k): Path(v) for k, v in (package_dirs or {}).items()}

    missing: list[XacroError] = []

    def find(package: str) -> str:
        try:
            return str(find_package(package, dirs, path))
        except XacroError as exc:  # xacro wraps what its substitutions raise: keep ours to raise as it is
            missing.append(exc)
            raise

    captured = io.StringIO()
    try:
        with _find_resolver(subst, find), contextlib.redirect_stderr(captured), contextlib.redirect_stdout(captured):
            doc = xacro.process_file(str(path), mappings=dict(xacro_args or {}))
            for node in list(doc.childNodes):  # xacro's banner names the path as given: not part of the robot
                if node.nodeType == node.COMMENT_NODE:
                    doc.removeChild(node)
            text = doc.toprettyxml(indent="  ")
    except Exception as exc:  # xacro.XacroException, expat errors, a failed $(find), a bad expression
        if missing:
            raise XacroError(f"{path.name}: {missing[0]}", path=str(path), package=missing[0].data.get("package")) \
                from None
        detail = " ".join(str(exc).split()) or type(exc).__name__
        first = next((line.strip() for line in captured.getvalue().splitlines() if line.strip()), "")
        if first and first not in detail:
            detail = f"{detail} ({first})"
        raise XacroError(f"{path.name}: xacro cannot expand it: {detail}", path=str(path)) from None
    out = text.encode("utf-8")

    if len(out) > MAX_URDF_BYTES:
        raise XacroError(f"{path.name}: refused: it expands to {len(out)} bytes, more than any robot description "
                         f"needs ({MAX_URDF_BYTES} max)", path=str(path))
    return out


@contextlib.contextmanager
def _find_resolver(subst: Any, find: Any) -> Iterator[None]:
    """Route xacro's ``$(find PKG)`` (``_eval_find``, also held in its eval table) to ``find`` while the
    block runs (xacro has no hook for it: without ROS it imports ament_index_python)."""
    saved = subst._eval_find, subst._eval_dict.get("find")
    subst._eval_find = find
    subst._eval_dict["find"] = find
    try:
        yield
    finally:
        subst._eval_find, subst._eval_dict["find"] = saved


def _package_name(folder: Path) -> str | None:
    """The ``<name>`` in ``folder/package.xml`` (None: no readable package.xml)."""
    manifest = folder / "package.xml"
    try:
        if not manifest.is_file() or manifest.stat().st_size > MAX_PACKAGE_XML:
            return None
        import defusedxml.ElementTree as DET

        name = DET.fromstring(manifest.read_bytes(), forbid_dtd=True).findtext("name")
    except Exception:  # unreadable or not XML: not a package here
        return None
    return name.strip() if name else None


def find_package(package: str, package_dirs: Mapping[str, Path], near: Path) -> Path:
    """The folder of ROS package ``package`` (module docstring for the order of the search).

    Raises:
        XacroError: not found anywhere.
    """
    if package in package_dirs:
        folder = package_dirs[package]
        if not folder.is_dir():
            raise XacroError(f"--package-dir {package}={folder}: not a folder", package=package)
        return folder.resolve()
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry and Path(entry).is_dir():
            for folder in _folders(Path(entry), depth=2):
                if _package_name(folder) == package or (folder.name == package and folder != Path(entry)):
                    return folder.resolve()
    for folder in Path(near).resolve().parents:
        if _package_name(folder) == package or folder.name == package:
            return folder
    raise XacroError(f"xacro: package {package!r} ($(find {package})) not found: give --package-dir "
                     f"{package}=FOLDER or add its parent folder to ROS_PACKAGE_PATH", package=package)


def _folders(base: Path, *, depth: int, budget: list[int] | None = None) -> Iterator[Path]:
    """``base`` and the folders below it, ``depth`` levels down, in name order (at most 2000 visited)."""
    budget = [2000] if budget is None else budget
    if budget[0] <= 0:
        return
    budget[0] -= 1
    yield base
    if depth > 0:
        try:
            subs = sorted(p for p in base.iterdir() if p.is_dir() and not p.is_symlink())
        except OSError:
            return
        for sub in subs:
            yield from _folders(sub, depth=depth - 1, budget=budget)
