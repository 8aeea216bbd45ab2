"""Structural checks of a URDF, run on its bytes before yourdfpy or Pinocchio see it.

:func:`robots.load_robot` calls :func:`check_urdf` after the defusedxml check (no DTD, no entities)
and before yourdfpy and Pinocchio. Pinocchio's URDF parser (urdfdom) silently loads many broken
files (a mass of ``"heavy"`` becomes 0 kg, an ``<inertial>`` without ``<mass>`` becomes massless, a
zero joint axis is accepted, ``lower > upper`` is kept) and prints multi-line C++ diagnostics on
stderr for others; these checks turn every such case into one named :class:`DynvalError` that
carries the file (``path``), the element (``element``: a link or joint name) and its tag.

What is checked, in order (the first failure is raised):

1. the bytes are UTF-8 text and well-formed XML whose root is ``<robot name="...">``;
2. every ``<link>`` and ``<joint>`` has a unique name; every joint has a known type (revolute,
   continuous, prismatic, fixed, floating, planar), a parent and a child; numbers (origin, axis,
   limit, dynamics, mass, inertia) are finite decimal numbers; a movable joint's axis is not zero;
   revolute and prismatic joints have a ``<limit>`` with effort and velocity and ``lower <= upper``;
3. joints name declared links only; the joints form a tree: no cycle, no link with two parent joints,
   exactly one root link;
4. no floating or planar joint (dynval validates fixed-base arms: with ``fixed_base=False`` they pass);
5. masses and inertias (see the rule below);
6. mesh and texture file names stay inside the robot's package (meshes are never loaded: dynamics
   does not need them; the check refuses files that point elsewhere).

The mass rule. Links joined by fixed joints form one rigid body (Pinocchio merges them the same
way). A link with no ``<inertial>``, or with mass 0 and an all-zero inertia, is a *massless frame*
(the paper's point C, a UR's ``tool0``, a Panda's ``panda_link8``). Massless frames are fine anywhere
in a body that has mass, and anywhere in the root body (it does not move). A body moved by a joint
must carry mass on at least one of its links, else its joint has no inertia of its own and the
dynamics are singular: that body is refused (a missing ``<inertial>`` on a moving link). A link that
declares mass must declare a mass > 0 and an inertia (kg*m^2, about its centre of mass) that is
positive definite and whose principal moments satisfy the triangle inequality
``I_a <= I_b + I_c`` (relative tolerance :data:`TRIANGLE_RTOL`, for the few digits URDF files print).

Mesh rule. ``package://PKG/REST``: REST must stay inside PKG (no ``..`` that climbs out, not
absolute). ``file://PATH`` and plain paths (relative ones are relative to the URDF's folder) must lie
inside the *robot's package folder*: the nearest folder at or above the URDF (up to three levels)
that holds a ``package.xml``; failing that, the parent of the URDF's folder when that folder is
named ``urdf`` or ``robots`` (the ROS layout ``pkg/urdf/robot.urdf``, ``pkg/meshes/...``); failing
that, the URDF's own folder. Other URI schemes are ignored (nothing is ever fetched).
"""

from __future__ import annotations

import contextlib
import os
import posixpath
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Container, Iterator
from urllib.parse import unquote, urlsplit

import numpy as np

from .errors import (FloatingBaseError, InertialError, JointError, KinematicTreeError, MalformedURDFError,
                     UnsafeFileError)

#: Joint types of the URDF specification.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: One-degree-of-freedom joint types (the ones dynval validates).
MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
#: Relative tolerance of the triangle inequality on principal moments of inertia.
TRIANGLE_RTOL = 1e-6
#: Largest URDF file read (bytes): real arms are a few hundred kB; anything larger is refused.
MAX_URDF_BYTES = 32 * 1024 * 1024
#: Deepest element nesting accepted (robot/link/visual/geometry/mesh is 5 levels).
MAX_DEPTH = 64

_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_SCHEME = re.compile(r"^([A-Za-z][A-Za-z0-9+.\-]+)://")


@dataclass(frozen=True)
class LinkInfo:
    """One ``<link>``: its name, mass (kg; 0 for a massless frame) and whether it declared ``<inertial>``."""

    name: str
    mass: float
    has_inertial: bool

    @property
    def massless(self) -> bool:
        return self.mass == 0.0


@dataclass(frozen=True)
class JointInfo:
    """One ``<joint>``: name, type, parent and child link names."""

    name: str
    type: str
    parent: str
    child: str


@dataclass(frozen=True)
class URDFSummary:
    """What :func:`check_urdf` found: the robot name, links and joints in file order, the root link,
    and the massless frame links (sorted)."""

    name: str
    links: tuple[LinkInfo, ...]
    joints: tuple[JointInfo, ...]
    root: str
    frames: tuple[str, ...]


def check_size(path: Path) -> None:
    """Refuse a URDF larger than :data:`MAX_URDF_BYTES` before reading it."""
    try:
        size = path.stat().st_size
    except OSError:
        return  # the read that follows reports it
    if size > MAX_URDF_BYTES:
        raise UnsafeFileError(f"{path.name}: refused: {size} bytes, more than any robot description needs "
                              f"({MAX_URDF_BYTES} max)", path=str(path), element=None)


def check_urdf(data: bytes, path: Path | str, *, fixed_base: bool = True) -> URDFSummary:
    """Check a URDF's bytes (already cleared by ``robots.check_xml_safe``); see the module docstring.

    Args:
        data: the file's bytes (the very bytes later given to yourdfpy and Pinocchio).
        path: the file, for messages (its name) and for mesh paths (its folder).
        fixed_base: refuse floating and planar joints (True: dynval's arms have a fixed base).

    Returns:
        A :class:`URDFSummary`.

    Raises:
        MalformedURDFError, KinematicTreeError, JointError, FloatingBaseError, InertialError,
        UnsafeFileError: the first problem found, as one line naming the file and the element.
    """
    return _Checker(data, Path(path), fixed_base=fixed_base).run()


class _Checker:
    def __init__(self, data: bytes, path: Path, *, fixed_base: bool) -> None:
        self.data = data
        self.path = path
        self.file = path.name
        self.fixed_base = fixed_base

    # -- errors -------------------------------------------------------------------------------------
    def fail(self, cls: type, message: str, *, tag: str | None = None, element: str | None = None) -> None:
        where = f"{tag} {element!r}: " if tag and element is not None else ""
        raise cls(f"{self.file}: {where}{message}", path=str(self.path), tag=tag, element=element)

    # -- numbers ------------------------------------------------------------------------------------
    def number(self, text: str | None, what: str, tag: str, element: str, *, default: float | None = None) -> float:
        if text is None:
            if default is None:
                self.fail(MalformedURDFError, f"{what} is missing", tag=tag, element=element)
            return float(default)  # type: ignore[arg-type]
        if not _NUMBER.match(text.strip()):
            self.fail(MalformedURDFError, f"{what}={text!r} is not a finite decimal number", tag=tag,
                      element=element)
        value = float(text)
        if not np.isfinite(value):
            self.fail(MalformedURDFError, f"{what}={text!r} is not finite", tag=tag, element=element)
        return value

    def vector(self, text: str | None, what: str, tag: str, element: str, default: str) -> np.ndarray:
        parts = (default if text is None else text).split()
        if len(parts) != 3:
            self.fail(MalformedURDFError, f"{what}={text!r} must be 3 numbers", tag=tag, element=element)
        return np.array([self.number(p, what, tag, element) for p in parts])

    # -- the checks ---------------------------------------------------------------------------------
    def run(self) -> URDFSummary:
        root = self.parse()
        name = root.get("name")
        if not name or not name.strip():
            self.fail(MalformedURDFError, "<robot> has no name")
        links = self.links(root)
        joints = self.joints(root, links)
        tree_root = self.tree(links, joints)
        self.bodies(links, joints, tree_root)
        self.meshes(root)
        frames = tuple(sorted(link.name for link in links.values() if link.massless))
        return URDFSummary(name=str(name), links=tuple(links.values()), joints=tuple(joints), root=tree_root,
                           frames=frames)

    def parse(self) -> Any:
        import defusedxml.ElementTree as DET

        try:
            self.data.decode("utf-8")
        except UnicodeDecodeError as exc:
            self.fail(MalformedURDFError, f"not UTF-8 text (byte {exc.start}): URDF files are UTF-8")
        try:
            root = DET.fromstring(self.data, forbid_dtd=True, forbid_entities=True, forbid_external=True)
        except Exception as exc:  # robots.check_xml_safe has refused DTDs and entities already
            self.fail(MalformedURDFError, f"not well-formed XML: {' '.join(str(exc).split())}")
        if root.tag != "robot":
            self.fail(MalformedURDFError, f"the root element is <{root.tag}>, not <robot>: not a URDF")
        stack, deepest = [(root, 1)], 1  # iterative: a hostile file may nest thousands of levels
        while stack:
            el, depth = stack.pop()
            deepest = max(deepest, depth)
            if deepest > MAX_DEPTH:
                self.fail(MalformedURDFError, f"refused: elements nested more than {MAX_DEPTH} levels deep "
                          "(a URDF needs about 6)")
            stack.extend((child, depth + 1) for child in el)
        return root

    def links(self, root: Any) -> dict[str, LinkInfo]:
        links: dict[str, LinkInfo] = {}
        elements = root.findall("link")
        if not elements:
            self.fail(MalformedURDFError, "no <link>: not a robot")
        for el in elements:
            name = self.unique_name(el, "link", links)
            links[name] = self.inertial(el, name)
        return links

    def unique_name(self, el: Any, tag: str, seen: Container[str]) -> str:
        """The ``name`` of a <link> or <joint> element ``el``; it must be there and not in ``seen``."""
        name = el.get("name")
        if not name:
            self.fail(MalformedURDFError, f"a <{tag}> has no name")
        if name in seen:
            self.fail(KinematicTreeError, f"declared twice ({tag} names must be unique)", tag=tag, element=name)
        return name

    def inertial(self, link: Any, name: str) -> LinkInfo:
        el = link.find("inertial")
        if el is None:
            return LinkInfo(name, 0.0, False)
        origin = el.find("origin")
        if origin is not None:
            self.vector(origin.get("xyz"), "inertial origin xyz", "link", name, "0 0 0")
            self.vector(origin.get("rpy"), "inertial origin rpy", "link", name, "0 0 0")
        mass_el = el.find("mass")
        if mass_el is None:
            self.fail(MalformedURDFError, "<inertial> has no <mass>", tag="link", element=name)
        mass = self.number(mass_el.get("value"), "mass value", "link", name)
        inertia_el = el.find("inertia")
        if inertia_el is None:
            self.fail(MalformedURDFError, "<inertial> has no <inertia>", tag="link", element=name)
        c = {a: self.number(inertia_el.get(a), f"inertia {a}", "link", name)
             for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array([[c["ixx"], c["ixy"], c["ixz"]],
                           [c["ixy"], c["iyy"], c["iyz"]],
                           [c["ixz"], c["iyz"], c["izz"]]])
        if mass < 0:
            self.fail(InertialError, f"mass must be > 0 kg, got {mass:g}", tag="link", element=name)
        if mass == 0:
            if np.any(tensor != 0):
                self.fail(InertialError, "mass must be > 0 kg, got 0 with a non-zero inertia "
                          "(a massless frame has mass 0 and a zero inertia)", tag="link", element=name)
            return LinkInfo(name, 0.0, True)
        moments = np.linalg.eigvalsh(tensor)  # ascending principal moments, kg*m^2
        shown = ", ".join(f"{m:.6g}" for m in moments)
        if moments[0] <= 0:
            self.fail(InertialError, f"inertia is not positive definite (principal moments {shown} kg*m^2)",
                      tag="link", element=name)
        big, rest = moments[2], moments[0] + moments[1]
        if big > rest + TRIANGLE_RTOL * float(np.sum(moments)):
            self.fail(InertialError, f"inertia violates the triangle inequality: principal moments {shown} "
                      f"kg*m^2 ({moments[2]:.6g} > {moments[0]:.6g} + {moments[1]:.6g}): no rigid body has it",
                      tag="link", element=name)
        return LinkInfo(name, mass, True)

    def joints(self, root: Any, links: dict[str, LinkInfo]) -> list[JointInfo]:
        joints: list[JointInfo] = []
        seen: set[str] = set()
        for el in root.findall("joint"):
            name = self.unique_name(el, "joint", seen)
            seen.add(name)
            kind = el.get("type")
            if kind is None:
                self.fail(JointError, "has no type", tag="joint", element=name)
            if kind not in JOINT_TYPES:
                self.fail(JointError, f"unknown joint type {kind!r} (URDF knows {', '.join(JOINT_TYPES)})",
                          tag="joint", element=name)
            ends = {}
            for end in ("parent", "child"):
                sub = el.find(end)
                link = None if sub is None else sub.get("link")
                if not link:
                    self.fail(MalformedURDFError, f"has no <{end} link=...>", tag="joint", element=name)
                if link not in links:
                    self.fail(KinematicTreeError, f"{end} link {link!r} is not declared", tag="joint",
                              element=name)
                ends[end] = link
            self.joint_numbers(el, name, kind)
            joints.append(JointInfo(name, kind, ends["parent"], ends["child"]))
        return joints

    def joint_numbers(self, el: Any, name: str, kind: str) -> None:
        origin = el.find("origin")
        if origin is not None:
            self.vector(origin.get("xyz"), "origin xyz", "joint", name, "0 0 0")
            self.vector(origin.get("rpy"), "origin rpy", "joint", name, "0 0 0")
        if kind in MOVABLE_TYPES or kind == "planar":
            axis_el = el.find("axis")
            axis = self.vector(None if axis_el is None else axis_el.get("xyz"), "axis xyz", "joint", name,
                               "1 0 0")
            if not np.linalg.norm(axis) > 0:
                self.fail(JointError, "axis is the zero vector", tag="joint", element=name)
        limit = el.find("limit")
        if kind in ("revolute", "prismatic") and limit is None:
            self.fail(JointError, f"a {kind} joint needs a <limit> (lower, upper, effort, velocity)",
                      tag="joint", element=name)
        if limit is not None:
            lower = self.number(limit.get("lower"), "limit lower", "joint", name, default=0.0)
            upper = self.number(limit.get("upper"), "limit upper", "joint", name, default=0.0)
            for what in ("effort", "velocity"):
                value = self.number(limit.get(what), f"limit {what}", "joint", name)
                if value < 0:
                    self.fail(JointError, f"limit {what} must be >= 0, got {value:g}", tag="joint",
                              element=name)
            if kind in ("revolute", "prismatic") and lower > upper:
                self.fail(JointError, f"limit lower {lower:g} > upper {upper:g}", tag="joint", element=name)
        dyn = el.find("dynamics")
        if dyn is not None:
            for what in ("damping", "friction"):
                self.number(dyn.get(what), f"dynamics {what}", "joint", name, default=0.0)

    def tree(self, links: dict[str, LinkInfo], joints: list[JointInfo]) -> str:
        children: dict[str, list[JointInfo]] = {name: [] for name in links}
        for j in joints:
            children[j.parent].append(j)
        # a cycle: depth-first search with colours, in file order (deterministic messages)
        state = dict.fromkeys(links, 0)  # 0 new, 1 on the stack, 2 done
        for start in links:
            if state[start]:
                continue
            stack: list[tuple[str, int]] = [(start, 0)]
            via: list[JointInfo] = []
            state[start] = 1
            while stack:
                link, i = stack[-1]
                if i < len(children[link]):
                    stack[-1] = (link, i + 1)
                    j = children[link][i]
                    if state[j.child] == 1:  # j closes a loop back to a link on the stack
                        at = [entry[0] for entry in stack].index(j.child)
                        loop = " -> ".join([v.name for v in via[at:]] + [j.name])
                        self.fail(KinematicTreeError, f"joint cycle through link {j.child!r} (joints {loop}): "
                                  "URDF describes trees; declare loop closures in a closure file",
                                  tag="joint", element=j.name)
                    if state[j.child] == 0:
                        state[j.child] = 1
                        via.append(j)
                        stack.append((j.child, 0))
                else:
                    state[link] = 2
                    stack.pop()
                    if via:
                        via.pop()
        parents: dict[str, JointInfo] = {}
        for j in joints:
            if j.child in parents:
                self.fail(KinematicTreeError, f"has two parent joints, {parents[j.child].name!r} and {j.name!r}: "
                          "URDF describes trees; declare loop closures in a closure file", tag="link",
                          element=j.child)
            parents[j.child] = j
        roots = [name for name in links if name not in parents]
        if len(roots) > 1:
            shown = ", ".join(repr(r) for r in roots[:4]) + (", ..." if len(roots) > 4 else "")
            self.fail(KinematicTreeError, f"{len(roots)} root links ({shown}): a robot has one root; "
                      "connect the others with joints", tag="link", element=roots[1])
        return roots[0]

    def bodies(self, links: dict[str, LinkInfo], joints: list[JointInfo], root: str) -> None:
        by_child = {j.child: j for j in joints}
        if self.fixed_base:
            for j in joints:
                if j.type in ("floating", "planar"):
                    where = "the base" if j.parent == root else f"link {j.child!r}"
                    dof = 6 if j.type == "floating" else 3
                    self.fail(FloatingBaseError, f"is {j.type}: it frees {where} ({dof} degrees of freedom); "
                              "dynval validates fixed-base arms with 1-dof joints: make it fixed",
                              tag="joint", element=j.name)
        # each link's body = the link at the top of its chain of fixed joints
        top: dict[str, str] = {}

        def body_of(name: str) -> str:
            chain = []
            while name not in top:
                chain.append(name)
                j = by_child.get(name)
                if j is None or j.type != "fixed":
                    top[name] = name
                    break
                name = j.parent
            for n in chain:
                top[n] = top[name]
            return top[name]

        mass: dict[str, float] = {}
        for name in links:  # file order
            b = body_of(name)
            mass[b] = mass.get(b, 0.0) + links[name].mass
        for b in mass:
            if b == root or mass[b] > 0:
                continue
            j = by_child[b]
            what = "has no <inertial>" if not links[b].has_inertial else "has mass 0"
            self.fail(InertialError, f"moves with joint {j.name!r} but {what}, and no link fixed to it has "
                      "mass: give it an <inertial> with mass > 0 (massless frames must hang on a body "
                      "with mass by a fixed joint)", tag="link", element=b)

    # -- meshes -------------------------------------------------------------------------------------
    def package_root(self) -> Path:
        here = self.path.resolve().parent
        for folder in [here, *list(here.parents)[:3]]:
            if (folder / "package.xml").is_file():
                return folder
        if here.name in ("urdf", "robots"):
            return here.parent
        return here

    def meshes(self, root: Any) -> None:
        root_dir: Path | None = None
        owners: dict[int, tuple[str, str]] = {}
        for tag in ("link", "joint"):
            for el in root.findall(tag):
                for sub in el.iter():
                    owners[id(sub)] = (tag, str(el.get("name")))
        for el in root.iter():
            if el.tag not in ("mesh", "texture"):
                continue
            name = el.get("filename")
            if not name:
                continue
            owner = owners.get(id(el))
            scheme = _SCHEME.match(name)
            if scheme and scheme.group(1).lower() == "package":
                self.check_package_uri(name, owner)
                continue
            if scheme and scheme.group(1).lower() != "file":
                continue  # never fetched, never loaded
            if root_dir is None:
                root_dir = self.package_root()
            if scheme:  # file://
                parts = urlsplit(name)
                if parts.netloc not in ("", "localhost"):
                    self.refuse_mesh(name, owner, "names a file on another host")
                target = unquote(parts.path)
            else:
                target = unquote(name)
            target = target.replace("\\", "/")
            if not (target.startswith("/") or re.match(r"^[A-Za-z]:/", target)):
                target = posixpath.join(self.path.resolve().parent.as_posix(), target)
            target = posixpath.normpath(target)
            base = root_dir.as_posix()
            if not (target == base or target.startswith(base.rstrip("/") + "/")):
                self.refuse_mesh(name, owner, "lies outside the robot's package folder")

    def check_package_uri(self, name: str, owner: tuple[str, str] | None) -> None:
        rest = unquote(name[len("package://"):]).replace("\\", "/")
        package, _, inner = rest.partition("/")
        if package in ("", ".", "..") or not inner:
            self.refuse_mesh(name, owner, "has no package name and file")
        if inner.startswith("/") or re.match(r"^[A-Za-z]:/", inner):
            self.refuse_mesh(name, owner, "is an absolute path inside a package URI")
        norm = posixpath.normpath(inner)
        if norm == ".." or norm.startswith("../"):
            self.refuse_mesh(name, owner, f"climbs out of package {package!r}")

    def refuse_mesh(self, name: str, owner: tuple[str, str] | None, why: str) -> None:
        tag, element = owner if owner else (None, None)
        self.fail(UnsafeFileError, f"refused: mesh file {name!r} {why} (meshes are never loaded)", tag=tag,
                  element=element)


@contextlib.contextmanager
def native_stderr_captured() -> Iterator[list[str]]:
    """Capture what C/C++ code writes to file descriptor 2 (urdfdom's diagnostics) while the block runs.

    Yields a list that holds the captured text (one string) after the block. If fd 2 cannot be
    duplicated, nothing is captured and the block runs as is.
    """
    import sys

    out: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            sys.stderr.flush()
        except (AttributeError, ValueError, OSError):
            pass
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            try:
                sys.stderr.flush()
            except (AttributeError, ValueError, OSError):
                pass
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def first_native_error(text: str) -> str:
    """The first ``Error: ...`` line of urdfdom's diagnostics, without the prefix ('' if none)."""
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("Error:"):
            return " ".join(line[len("Error:"):].split())
    return ""


def summary_lines(robot: Any) -> list[str]:
    """A short human summary of a loaded :class:`~dynval.robots.Robot` (what ``dynval check-urdf`` prints)."""
    import pinocchio as pin

    model = robot.model
    lines = [f"{robot.name}: {robot.source} (sha256 {robot.sha256[:16]})",
             f"{model.njoints - 1} joints, nq = {model.nq}, nv = {model.nv}, total mass "
             f"{pin.computeTotalMass(model):.6g} kg"]
    for i in range(1, model.njoints):
        joint = model.joints[i]
        lo = model.lowerPositionLimit[joint.idx_q:joint.idx_q + joint.nq]
        hi = model.upperPositionLimit[joint.idx_q:joint.idx_q + joint.nq]
        limits = " ".join(f"[{a:.6g}, {b:.6g}]" for a, b in zip(lo, hi))
        body = model.inertias[i]
        lines.append(f"  {model.names[i]}: {joint.shortname()}, limits {limits}, body mass {body.mass:.6g} kg")
    frames = sorted(f.name for f in model.frames if f.type == pin.FrameType.BODY)
    lines.append(f"bodies and frames: {', '.join(frames)}")
    if robot.closures:
        from .closures import actuated_joints

        rows = sum(c.size for c in robot.closures)
        lines.append(f"loop closures: {len(robot.closures)} ({rows} constraint rows: {model.nv - rows} degrees of "
                     "freedom if they are independent)")
        for c in robot.closures:
            drive = f", actuated {', '.join(c.actuated)}" if c.actuated else ""
            lines.append(f"  {c.name}: {c.type} pins {c.frame2} to {c.frame1}{drive}")
        actuated = actuated_joints(model, robot.closures)
        lines.append("a trajectory gives the actuated joints: " + (", ".join(actuated) if actuated else
                                                                   "none declared (add `actuated: [...]`)"))
    return lines
