"""Structural checks of a URDF, run on its bytes before yourdfpy or Pinocchio see it.

:func:`robots.load_robot` calls :func:`check_urdf` after the defusedxml check (no DTD, no entities)
and before yourdfpy and Pinocchio. Pinocchio's URDF parser (urdfdom) silently loads many broken
files (a mass of ``"heavy"`` becomes 0 kg, an ``<inertial>`` without ``<mass>`` becomes massless, a
zero joint axis is accepted, ``lower > upper`` is kept) and prints multi-line C++ diagnostics on
stderr for others; these checks turn every such case into one named :class:`DynvalError` that
carries the file (``path``), the element (``element``: a link or joint name) and its tag.

What is checked, in order (the first failure is raised):

1. the bytes are UTF-8 text and well-formed XML whose root is ``<robot name="...">``; at most
   ``max_joints`` joints (:data:`MAX_JOINTS`; Pinocchio's recursive parser is run on a thread whose
   stack is sized for the count, see :func:`parser_stack_bytes`);
2. every ``<link>`` and ``<joint>`` has a unique, printable name (no control or line-break
   character: names end up in messages, CSV headers and reports); every joint has a known type
   (revolute, continuous, prismatic, fixed, floating, planar), a parent and a child; numbers (origin,
   axis, limit, dynamics, mass, inertia) are finite decimal numbers, masses and inertias never
   subnormal, within the ranges of :data:`MAX_MASS`, :data:`MAX_INERTIA`, :data:`MAX_LENGTH`; a movable joint's axis has a
   norm that is neither zero nor overflows; revolute and prismatic joints have a ``<limit>`` with
   effort and velocity and ``lower <= upper``; a ``<mimic>`` names another moving joint, with a finite
   multiplier and offset, and is not itself followed;
3. joints name declared links only - except a parent link named ``world`` that the file does not
   declare (a simulator convention: the fixed world): it is the fixed base, and ``URDFSummary.world``
   says so (``strict`` refuses it as before); the joints form a tree: no cycle, no link with two parent
   joints, exactly one root link;
4. no floating or planar joint (dynval validates fixed-base arms: with ``fixed_base=False`` they pass);
5. masses and inertias, judged body by body (the rule below);
6. transmissions: a Drake ``drake:rotor_inertia`` / ``drake:gear_ratio`` pair on a simple
   transmission, or a ``<dynamics armature="...">`` on a joint, is the joint's rotor (reflected)
   inertia, ``URDFSummary.rotors``;
7. mesh and texture file names stay inside the robot's package (meshes are never loaded: dynamics
   does not need them; the check refuses files that point elsewhere).

The mass rule. Links joined by fixed joints form one rigid body (Pinocchio and MuJoCo merge them the
same way): masses add, each link's inertia moves to the body's common centre of mass (parallel axes).
What is judged is that merged body, and only when it moves (the root body, the fixed base, never
enters the dynamics): a moving body must have a mass > 0 and an inertia (kg*m^2, about its centre of
mass) that is positive definite and whose principal moments satisfy the triangle inequality
``I_a <= I_b + I_c`` (relative tolerance :data:`TRIANGLE_RTOL`, for the few digits URDF files print).
A link with no ``<inertial>``, or with mass 0 and an all-zero inertia, is a *massless frame* (the
paper's point C, a UR's ``tool0``). A link that would not be a rigid body on its own - mass 0 with a
non-zero inertia (a Panda's ``panda_link8``), a point mass (a 1e-9 kg calibration frame with zero
inertia), an inertia that is not positive definite or violates the triangle inequality - is kept as
part of its body, with a warning that names it (``URDFSummary.warnings``); zeroing its inertia instead
would change the machine. A negative mass is refused wherever it is. ``strict=True`` judges every link
on its own and refuses all of these, as dynval did before.

Mesh rule. ``package://PKG/REST``: REST must stay inside PKG (no ``..`` that climbs out, not
absolute). ``file:`` URIs (``file:///x``, ``file:/x``, ``file:x``) and plain paths (relative ones are
relative to the URDF's folder) must lie inside the *robot's package folder*: the nearest folder at or
above the URDF (up to three levels) that holds a ``package.xml``; failing that, the parent of the
URDF's folder when that folder is named ``urdf`` or ``robots`` (the ROS layout ``pkg/urdf/robot.urdf``,
``pkg/meshes/...``); failing that, the URDF's own folder. Other URI schemes are ignored (nothing is
ever fetched). A mesh that does not exist is never an error (dynamics does not need it).
"""

from __future__ import annotations

import contextlib
import math
import os
import posixpath
import re
import tempfile
import unicodedata
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Container, Iterator
from urllib.parse import unquote, urlsplit

import numpy as np

from .closures import actuated_joints
from .errors import (FloatingBaseError, InertialError, JointError, KinematicTreeError, MalformedURDFError,
                     UnsafeFileError, URDFSizeError)
from .limits import beyond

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
#: Most ``<joint>`` elements read by default (``max_joints`` raises it). Pinocchio's URDF parser recurses
#: once per joint of a chain: on the main thread's 8 MiB stack it crashed (SIGSEGV) at 3,765 joints of a
#: serial chain (3,757 passed; 1,867 with a 4 MiB stack, 937 with 2 MiB: about 2.2 KiB per joint), so
#: dynval runs it on a thread whose stack is sized for the count (:func:`parser_stack_bytes`). What bounds
#: the limit is memory: Pinocchio 4.1's Data (every study makes one or two) grows as the cube of the joints
#: of a chain, measured as 70 MB at 100 joints, 525 MB at 200, 1.0 GB at 250, 1.7 GB at 300, so that a
#: study of a 1,000-joint chain (the previous default) was killed by the out-of-memory killer at 23 GB;
#: a 200-joint chain's study peaks at 1.0 GB. Real arms have tens of joints.
MAX_JOINTS = 200
#: Largest link mass accepted, kg (a mass beyond it is a typo or a unit error; and m * L^2 stays finite).
MAX_MASS = 1e12
#: Largest |inertia entry| accepted, kg*m^2 (the largest mass at 1 km).
MAX_INERTIA = 1e18
#: Largest |coordinate| of an origin, m (1000 km).
MAX_LENGTH = 1e6
#: Largest |mimic multiplier| and |gear ratio| accepted.
MAX_RATIO = 1e6
#: The simulator convention's name of the fixed world link (accepted undeclared as a parent).
WORLD = "world"
#: The smallest positive normal float64: a non-zero number below it is subnormal (no physical value is
#: that small, and products with it underflow).
TINY = float(np.finfo(float).tiny)

_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_SCHEME = re.compile(r"^([A-Za-z][A-Za-z0-9+.\-]+):")


def parser_stack_bytes(joints: int) -> int:
    """The thread stack (bytes) Pinocchio's URDF parser runs on for a file of ``joints`` joints: 8 MiB
    plus 16 KiB per joint (seven times the 2.2 KiB per joint measured, see :data:`MAX_JOINTS`)."""
    return 8 * 1024 * 1024 + 16 * 1024 * max(0, int(joints))


def shown(name: str) -> str:
    """A name as messages print it: quoted, with control and line-break characters escaped (repr)."""
    return repr(str(name))


@dataclass(frozen=True, eq=False)
class LinkInfo:
    """One ``<link>``: its name, mass (kg; 0 for a massless frame), whether it declared ``<inertial>``,
    its centre of mass ``com`` (m, link frame) and inertia about it (kg*m^2, link axes: the
    ``<inertial>`` rpy applied), and ``problem``: why it is not a rigid body on its own ('' if it is)."""

    name: str
    mass: float
    has_inertial: bool
    com: np.ndarray
    inertia: np.ndarray
    problem: str = ""

    @property
    def massless(self) -> bool:
        return self.mass == 0.0


@dataclass(frozen=True)
class Mimic:
    """A ``<mimic>``: joint ``follower`` = ``multiplier`` * joint ``leader`` + ``offset`` (rad or m)."""

    follower: str
    leader: str
    multiplier: float
    offset: float


@dataclass(frozen=True, eq=False)
class JointInfo:
    """One ``<joint>``: name, type, parent and child link names, ``origin`` (4x4, parent link frame ->
    joint frame), the ``<mimic>`` it follows (or None), and its ``<dynamics>`` damping and friction."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    mimic: Mimic | None = None
    damping: float = 0.0
    friction: float = 0.0


@dataclass(frozen=True)
class Rotor:
    """A joint's rotor: ``rotor_inertia`` (kg*m^2, about the motor's axis) behind a gear of ``gear_ratio``
    (motor turns per joint turn); the joint sees the reflected inertia rotor_inertia * gear_ratio^2
    (kg*m^2, or kg for a prismatic joint). ``source``: ``drake`` (a transmission's drake:rotor_inertia /
    drake:gear_ratio) or ``armature`` (``<dynamics armature>``, already reflected: gear ratio 1)."""

    joint: str
    rotor_inertia: float
    gear_ratio: float
    source: str

    @property
    def reflected(self) -> float:
        return self.rotor_inertia * self.gear_ratio ** 2


@dataclass(frozen=True, eq=False)
class Body:
    """Links welded by fixed joints: ``top`` (the link at the top of the chain of fixed joints), the
    joint that moves it (None for the fixed base), its ``links``, and the merged mass (kg), centre of
    mass ``com`` (m) and inertia about it (kg*m^2), both in ``top``'s frame."""

    top: str
    joint: str | None
    links: tuple[str, ...]
    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True, eq=False)
class URDFSummary:
    """What :func:`check_urdf` found: the robot name, links and joints in file order, the root link, the
    massless frame links (sorted), whether an undeclared ``world`` was taken as the fixed base, the
    bodies (file order of their top links), the mimic couplings, the rotors, and the warnings (what was
    tolerated, each naming its link or joint)."""

    name: str
    links: tuple[LinkInfo, ...]
    joints: tuple[JointInfo, ...]
    root: str
    frames: tuple[str, ...]
    world: bool = False
    bodies: tuple[Body, ...] = ()
    mimics: tuple[Mimic, ...] = ()
    rotors: tuple[Rotor, ...] = ()
    warnings: tuple[str, ...] = ()

    @property
    def damped(self) -> tuple[str, ...]:
        """The joints whose ``<dynamics>`` give a non-zero damping or friction."""
        return tuple(j.name for j in self.joints if j.damping or j.friction)


def check_size(path: Path) -> None:
    """Refuse a URDF larger than :data:`MAX_URDF_BYTES` before reading it."""
    try:
        size = path.stat().st_size
    except OSError:
        return  # the read that follows reports it
    if size > MAX_URDF_BYTES:
        raise UnsafeFileError(f"{path.name}: refused: {size} bytes, more than any robot description needs "
                              f"({MAX_URDF_BYTES} max)", path=str(path), element=None)


def check_urdf(data: bytes, path: Path | str, *, fixed_base: bool = True, strict: bool = False,
               max_joints: int = MAX_JOINTS) -> URDFSummary:
    """Check a URDF's bytes (already cleared by ``robots.check_xml_safe``); see the module docstring.

    Args:
        data: the file's bytes (the very bytes later given to yourdfpy and Pinocchio).
        path: the file, for messages (its name) and for mesh paths (its folder).
        fixed_base: refuse floating and planar joints (True: dynval's arms have a fixed base).
        strict: judge every link on its own and refuse an undeclared ``world`` (dynval's rules before
            it judged merged bodies).
        max_joints: the most ``<joint>`` elements read.

    Returns:
        A :class:`URDFSummary`.

    Raises:
        MalformedURDFError, KinematicTreeError, JointError, FloatingBaseError, InertialError,
        UnsafeFileError, URDFSizeError: the first problem found, as one line naming the file and the
        element.
    """
    return _Checker(data, Path(path), fixed_base=fixed_base, strict=strict, max_joints=max_joints).run()


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw (rad) as a rotation matrix: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


#: Largest plausible density of a link, kg/m^3, taken as a uniform ellipsoid with the link's mass and principal
#: moments (44 x osmium's 2.26e4: real arms' links give 1 to 7e3 - hollow castings - and a CAD export with a wrong
#: density or grams written as kg gives ~1e8 and more).
MAX_DENSITY = 1e6


def _semi_axes_squared(mass: float, moments) -> list[float]:
    """The squared semi-axes (m^2) of the uniform ellipsoid of ``mass`` (kg) with these principal moments about
    its centre (kg*m^2): I_x = m (b^2 + c^2) / 5 and its two companions, solved for a^2, b^2, c^2."""
    i1, i2, i3 = (float(x) for x in moments)
    return [2.5 / mass * (i2 + i3 - i1), 2.5 / mass * (i3 + i1 - i2), 2.5 / mass * (i1 + i2 - i3)]


def equivalent_density(mass: float, moments) -> float | None:
    """The density (kg/m^3) of the uniform ellipsoid of ``mass`` with these principal moments; None when it has
    no volume (a rod, a plate or a point: a semi-axis of zero)."""
    if not mass > 0:
        return None
    a2 = _semi_axes_squared(mass, moments)
    if min(a2) <= 0:
        return None
    volume = 4.0 / 3.0 * math.pi * math.sqrt(a2[0]) * math.sqrt(a2[1]) * math.sqrt(a2[2])
    return mass / volume if volume > 0 else None


def density_size(mass: float, moments) -> float:
    """The largest diameter (m) of that ellipsoid."""
    return 2.0 * math.sqrt(max(_semi_axes_squared(mass, moments)))


def merge_inertias(parts: list[tuple[float, np.ndarray, np.ndarray]]) -> tuple[float, np.ndarray, np.ndarray]:
    """Rigid parts (mass kg, centre of mass m, inertia about it kg*m^2, all in one frame) -> the whole:
    masses add, the centre of mass is the mass-weighted mean, each inertia moves to it by the parallel
    axis theorem, I += m * (|d|^2 E - d d^T). Massless parts keep their inertia; with no mass at all the
    centre of mass is the frame's origin."""
    mass = float(sum(m for m, _, _ in parts))
    com = sum((m * c for m, c, _ in parts), np.zeros(3)) / mass if mass > 0 else np.zeros(3)
    inertia = np.zeros((3, 3))
    for m, c, i in parts:
        d = c - com
        inertia += i + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def principal_moments(inertia: np.ndarray) -> np.ndarray:
    """Ascending principal moments (kg*m^2) of a symmetric inertia."""
    return np.linalg.eigvalsh(0.5 * (inertia + inertia.T))


def inertia_problem(moments: np.ndarray) -> str:
    """Why principal moments (ascending) are no rigid body's: '' when they are one."""
    shown_m = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] <= 0:
        return f"inertia is not positive definite (principal moments {shown_m} kg*m^2)"
    if moments[2] > moments[0] + moments[1] + TRIANGLE_RTOL * float(np.sum(moments)):
        return (f"inertia violates the triangle inequality: principal moments {shown_m} kg*m^2 "
                f"({moments[2]:.6g} > {moments[0]:.6g} + {moments[1]:.6g}): no rigid body has it")
    return ""


class _Checker:
    def __init__(self, data: bytes, path: Path, *, fixed_base: bool, strict: bool, max_joints: int) -> None:
        self.data = data
        self.path = path
        self.file = path.name
        self.fixed_base = fixed_base
        self.strict = strict
        self.max_joints = int(max_joints)
        self.world = False
        self.warnings: list[str] = []
        self.negative_limits: dict[str, list[str]] = {}  # joint -> its negative limits (effort, velocity)

    # -- errors -------------------------------------------------------------------------------------
    def fail(self, cls: type, message: str, *, tag: str | None = None, element: str | None = None) -> None:
        where = f"{tag} {shown(element)}: " if tag and element is not None else ""
        raise cls(f"{self.file}: {where}{message}", path=str(self.path), tag=tag, element=element)

    # -- numbers ------------------------------------------------------------------------------------
    def number(self, text: str | None, what: str, tag: str, element: str, *, default: float | None = None,
               limit: float | None = None, unit: str = "", normal: bool = False) -> float:
        """A finite decimal number; with ``limit``, |value| <= limit (``unit`` for the message); ``normal``:
        not subnormal either (masses and inertias: their products would underflow)."""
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
        if normal and value != 0 and abs(value) < TINY:
            self.fail(MalformedURDFError, f"{what}={text!r} is subnormal (below {TINY:.3g}): no physical value "
                      "is that small and products with it underflow; write 0 or a normal number", tag=tag,
                      element=element)
        if limit is not None and abs(value) > limit:
            self.fail(MalformedURDFError, f"{what}={text!r} is beyond the {limit:g} {unit} dynval accepts "
                      "(a typo or a unit error?)".replace("  ", " "), tag=tag, element=element)
        return value

    def vector(self, text: str | None, what: str, tag: str, element: str, default: str, *,
               limit: float | None = None, unit: str = "") -> np.ndarray:
        parts = (default if text is None else text).split()
        if len(parts) != 3:
            self.fail(MalformedURDFError, f"{what}={text!r} must be 3 numbers", tag=tag, element=element)
        return np.array([self.number(p, what, tag, element, limit=limit, unit=unit) for p in parts])

    def origin(self, el: Any, what: str, tag: str, element: str) -> np.ndarray:
        """The 4x4 transform of an ``<origin>`` child of ``el`` (identity when absent)."""
        out = np.eye(4)
        origin = el.find("origin")
        if origin is not None:
            out[:3, 3] = self.vector(origin.get("xyz"), f"{what}xyz", tag, element, "0 0 0", limit=MAX_LENGTH,
                                     unit="m")
            out[:3, :3] = rpy_matrix(self.vector(origin.get("rpy"), f"{what}rpy", tag, element, "0 0 0"))
        return out

    # -- the checks ---------------------------------------------------------------------------------
    def run(self) -> URDFSummary:
        root = self.parse()
        name = root.get("name")
        if not name or not name.strip():
            self.fail(MalformedURDFError, "<robot> has no name")
        self.printable(name, "robot", "the robot's name")
        count = len(root.findall("joint"))
        if count > self.max_joints:
            self.fail(URDFSizeError, f"refused: {count} joints, more than the {self.max_joints} dynval reads "
                      "(--max-joints N, max_joints=N in the API, raises the limit)")
        links = self.links(root)
        joints = self.joints(root, links)
        tree_root = self.tree(links, joints)
        bodies = self.bodies(links, joints, tree_root)
        mimics = self.mimics(joints)
        rotors = self.rotors(root, joints)
        if self.negative_limits:
            said = [f"{j} ({', '.join(w)})" for j, w in self.negative_limits.items()]
            self.warnings.append(f"{len(said)} joint(s) with a negative limit, read as no limit (exporters write -1 "
                                 f"for none): {', '.join(said[:4])}" + (f" and {len(said) - 4} more" if len(said) > 4
                                                                       else ""))
        self.meshes(root)
        frames = tuple(sorted(link.name for link in links.values() if link.massless and not link.problem))
        return URDFSummary(name=str(name), links=tuple(links.values()), joints=tuple(joints), root=tree_root,
                           frames=frames, world=self.world, bodies=bodies, mimics=mimics, rotors=rotors,
                           warnings=tuple(self.warnings))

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

    def printable(self, name: str, tag: str | None, what: str) -> None:
        """Refuse a name holding a control, format or line-break character (it could forge output lines)."""
        bad = next((ch for ch in name if unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp")), None)
        if bad is not None:
            where = f"{what} {shown(name)}" if tag is None else f"{what}"
            self.fail(MalformedURDFError, f"{where} holds the control character {bad!r}: names must be printable "
                      "(they end up in messages, CSV columns and reports)", tag=tag,
                      element=name if tag is not None else None)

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
        """The ``name`` of a <link> or <joint> element ``el``; it must be there, printable and not in ``seen``."""
        name = el.get("name")
        if not name:
            self.fail(MalformedURDFError, f"a <{tag}> has no name")
        self.printable(name, tag, "the name")
        if name in seen:
            self.fail(KinematicTreeError, f"declared twice ({tag} names must be unique)", tag=tag, element=name)
        return name

    def inertial(self, link: Any, name: str) -> LinkInfo:
        el = link.find("inertial")
        if el is None:
            return LinkInfo(name, 0.0, False, np.zeros(3), np.zeros((3, 3)))
        placement = self.origin(el, "inertial origin ", "link", name)
        mass_el = el.find("mass")
        if mass_el is None:
            self.fail(MalformedURDFError, "<inertial> has no <mass>", tag="link", element=name)
        mass = self.number(mass_el.get("value"), "mass value", "link", name, normal=True)
        if mass < 0:
            self.fail(InertialError, f"mass must be > 0 kg, got {mass:g}", tag="link", element=name)
        if mass > MAX_MASS:
            self.fail(InertialError, f"mass {beyond(mass, MAX_MASS)} kg is beyond the {MAX_MASS:g} kg dynval accepts (a typo or "
                      "a unit error?)", tag="link", element=name)
        inertia_el = el.find("inertia")
        if inertia_el is None:
            self.fail(MalformedURDFError, "<inertial> has no <inertia>", tag="link", element=name)
        c = {a: self.number(inertia_el.get(a), f"inertia {a}", "link", name, limit=MAX_INERTIA, unit="kg*m^2",
                            normal=True)
             for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array([[c["ixx"], c["ixy"], c["ixz"]],
                           [c["ixy"], c["iyy"], c["iyz"]],
                           [c["ixz"], c["iyz"], c["izz"]]])
        rot = placement[:3, :3]
        info = dict(name=name, mass=mass, has_inertial=True, com=placement[:3, 3].copy(),
                    inertia=rot @ tensor @ rot.T)
        if mass == 0:
            if not np.any(tensor != 0):
                return LinkInfo(**info)
            problem = "mass must be > 0 kg, got 0 with a non-zero inertia (a massless frame has mass 0 and a zero " \
                      "inertia)"
        else:
            problem = inertia_problem(principal_moments(tensor))
        if problem and self.strict:
            self.fail(InertialError, problem, tag="link", element=name)
        return LinkInfo(**info, problem=problem)

    def joints(self, root: Any, links: dict[str, LinkInfo]) -> list[JointInfo]:
        joints: list[JointInfo] = []
        seen: set[str] = set()
        children = {sub.get("link") for el in root.findall("joint") for sub in el.findall("child")}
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
                    if end == "parent" and link == WORLD and WORLD not in children and not self.strict:
                        links[WORLD] = LinkInfo(WORLD, 0.0, False, np.zeros(3), np.zeros((3, 3)))
                        self.world = True
                    else:
                        self.fail(KinematicTreeError, f"{end} link {shown(link)} is not declared", tag="joint",
                                  element=name)
                ends[end] = link
            origin, mimic, damping, friction = self.joint_numbers(el, name, kind)
            joints.append(JointInfo(name, kind, ends["parent"], ends["child"], origin, mimic, damping, friction))
        return joints

    def joint_numbers(self, el: Any, name: str, kind: str) -> tuple[np.ndarray, Mimic | None, float, float]:
        origin = self.origin(el, "origin ", "joint", name)
        if kind in MOVABLE_TYPES or kind == "planar":
            axis_el = el.find("axis")
            axis = self.vector(None if axis_el is None else axis_el.get("xyz"), "axis xyz", "joint", name,
                               "1 0 0")
            squares = sum(float(x) * float(x) for x in axis)  # the norm Pinocchio computes, squared (inf on overflow)
            if not np.isfinite(squares):
                self.fail(JointError, f"axis xyz={axis_el.get('xyz')!r} has a norm that overflows float64 "  # type: ignore[union-attr]
                          "(Pinocchio would normalize it to 0 0 0): write a unit vector", tag="joint", element=name)
            if not squares >= TINY:
                self.fail(JointError, "axis is the zero vector" if not np.any(axis) else
                          f"axis xyz={axis_el.get('xyz')!r} is too short to normalize (its squared norm "  # type: ignore[union-attr]
                          "underflows): write a unit vector", tag="joint", element=name)
        limit = el.find("limit")
        if kind in ("revolute", "prismatic") and limit is None:
            self.fail(JointError, f"a {kind} joint needs a <limit> (lower, upper, effort, velocity)",
                      tag="joint", element=name)
        if limit is not None:
            lower = self.number(limit.get("lower"), "limit lower", "joint", name, default=0.0)
            upper = self.number(limit.get("upper"), "limit upper", "joint", name, default=0.0)
            for what in ("effort", "velocity"):
                value = self.number(limit.get(what), f"limit {what}", "joint", name)
                if value < 0:  # exporters write -1 for "none" (Halodi's Eve); no dynamics uses these limits
                    self.negative_limits.setdefault(name, []).append(f"{what} {value:g}")
            if kind in ("revolute", "prismatic") and lower > upper:
                self.fail(JointError, f"limit lower {lower:g} > upper {upper:g}", tag="joint", element=name)
        damping = friction = 0.0
        dyn = el.find("dynamics")
        if dyn is not None:
            damping = self.number(dyn.get("damping"), "dynamics damping", "joint", name, default=0.0)
            friction = self.number(dyn.get("friction"), "dynamics friction", "joint", name, default=0.0)
        mimic = None
        mel = el.find("mimic")
        if mel is not None and kind in MOVABLE_TYPES:
            leader = mel.get("joint")
            if not leader:
                self.fail(JointError, "<mimic> names no joint", tag="joint", element=name)
            mimic = Mimic(name, str(leader),
                          self.number(mel.get("multiplier"), "mimic multiplier", "joint", name, default=1.0,
                                      limit=MAX_RATIO),
                          self.number(mel.get("offset"), "mimic offset", "joint", name, default=0.0,
                                      limit=MAX_LENGTH, unit="rad or m"))
        return origin, mimic, damping, friction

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
                        self.fail(KinematicTreeError, f"joint cycle through link {shown(j.child)} (joints {loop}): "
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
                self.fail(KinematicTreeError, f"has two parent joints, {shown(parents[j.child].name)} and "
                          f"{shown(j.name)}: URDF describes trees; declare loop closures in a closure file",
                          tag="link", element=j.child)
            parents[j.child] = j
        roots = [name for name in links if name not in parents]
        if len(roots) > 1:
            listed = ", ".join(shown(r) for r in roots[:4]) + (", ..." if len(roots) > 4 else "")
            self.fail(KinematicTreeError, f"{len(roots)} root links ({listed}): a robot has one root; "
                      "connect the others with joints", tag="link", element=roots[1])
        return roots[0]

    def bodies(self, links: dict[str, LinkInfo], joints: list[JointInfo], root: str) -> tuple[Body, ...]:
        by_child = {j.child: j for j in joints}
        if self.fixed_base:
            for j in joints:
                if j.type in ("floating", "planar"):
                    where = "the base" if j.parent == root else f"link {shown(j.child)}"
                    dof = 6 if j.type == "floating" else 3
                    self.fail(FloatingBaseError, f"is {j.type}: it frees {where} ({dof} degrees of freedom); "
                              "dynval validates fixed-base arms with 1-dof joints: make it fixed",
                              tag="joint", element=j.name)
        # each link's body = the link at the top of its chain of fixed joints; its pose in that link's frame
        top: dict[str, tuple[str, np.ndarray]] = {}

        def body_of(name: str) -> tuple[str, np.ndarray]:
            chain = []
            while name not in top:
                j = by_child.get(name)
                if j is None or j.type != "fixed":
                    top[name] = (name, np.eye(4))
                    break
                chain.append((name, j))
                name = j.parent
            head, pose = top[name]
            for n, j in reversed(chain):
                pose = pose @ j.origin
                top[n] = (head, pose)
            return top[chain[0][0]] if chain else top[name]

        members: dict[str, list[tuple[str, np.ndarray]]] = {}
        for name in links:  # file order
            head, pose = body_of(name)
            members.setdefault(head, []).append((name, pose))
        out = []
        for head, parts in members.items():
            pieces = []
            for name, pose in parts:
                link = links[name]
                rot = pose[:3, :3]
                pieces.append((link.mass, pose[:3, :3] @ link.com + pose[:3, 3], rot @ link.inertia @ rot.T))
            mass, com, inertia = merge_inertias(pieces)
            joint = by_child.get(head)
            body = Body(head, None if joint is None else joint.name, tuple(n for n, _ in parts), mass, com, inertia)
            if head != root:
                self.judge(body, links)
            self.tolerated(body, links, root)
            out.append(body)
        return tuple(out)

    def judge(self, body: Body, links: dict[str, LinkInfo]) -> None:
        """Refuse a moving body that is no rigid body (mass <= 0, inertia not positive definite or not
        satisfying the triangle inequality, after merging)."""
        head = links[body.top]
        others = [n for n in body.links if n != body.top]
        if body.mass <= 0:
            if not head.has_inertial:
                what = "has no <inertial>"
            elif np.any(head.inertia != 0):
                what = "has mass 0 (with a non-zero inertia)"
            else:
                what = "has mass 0"
            self.fail(InertialError, f"moves with joint {shown(body.joint)} but {what}, and no link fixed to it "
                      "has mass: mass must be > 0 kg on a moving body (give it an <inertial>; massless frames "
                      "must hang on a body with mass by a fixed joint). Dynamics needs each moving link's "
                      "inertial data: the manufacturer's, a CAD export or an identification", tag="link",
                      element=body.top)
        moments = principal_moments(body.inertia)
        problem = inertia_problem(moments)
        density = equivalent_density(body.mass, moments) if not problem else None
        if density is not None and density > MAX_DENSITY:
            self.warnings.append(
                f"{body.top}: mass {body.mass:.6g} kg in an inertia of a uniform body {density_size(body.mass, moments):.3g} m "
                f"across: a density of {density:.3g} kg/m^3, beyond {MAX_DENSITY:g} (osmium: 2.26e4): a unit error in "
                "the mass or the inertia, or a placeholder inertia? (the dynamics are computed as given)")
        if problem:
            if others:
                problem = (f"its body (with {', '.join(shown(n) for n in others)} fixed to it, merged: mass "
                           f"{body.mass:.6g} kg) has an {problem} about its centre of mass")
            self.fail(InertialError, problem, tag="link", element=body.top)

    def tolerated(self, body: Body, links: dict[str, LinkInfo], root: str) -> None:
        """A warning for each link of ``body`` that is no rigid body on its own (kept in the body)."""
        for name in body.links:
            link = links[name]
            if not link.problem:
                continue
            moments = ", ".join(f"{m:.3g}" for m in principal_moments(link.inertia))
            if link.mass == 0:
                what = f"mass 0 with inertia (principal moments {moments} kg*m^2)"
            elif not np.any(link.inertia):
                what = f"mass {link.mass:.3g} kg with inertia 0 (a point mass)"
            else:
                what = f"mass {link.mass:.3g} kg with an inertia that is no rigid body's (principal moments " \
                       f"{moments} kg*m^2)"
            if body.top == root:
                where = "part of the fixed base (it does not move: no effect on the dynamics)"
            elif name == body.top:
                where = f"merged with {', '.join(n for n in body.links if n != name)} into one body"
            else:
                where = f"kept as part of {body.top}'s body"
            self.warnings.append(f"{name}: {what}: {where}")

    def mimics(self, joints: list[JointInfo]) -> tuple[Mimic, ...]:
        kinds = {j.name: j.type for j in joints}
        out = tuple(j.mimic for j in joints if j.mimic is not None)
        followers = {m.follower for m in out}
        for m in out:
            if m.leader not in kinds:
                self.fail(JointError, f"<mimic> follows joint {shown(m.leader)}, which is not declared", tag="joint",
                          element=m.follower)
            if kinds[m.leader] not in MOVABLE_TYPES:
                self.fail(JointError, f"<mimic> follows joint {shown(m.leader)}, a {kinds[m.leader]} joint (a mimic "
                          "joint follows a revolute, continuous or prismatic one)", tag="joint", element=m.follower)
            if m.leader == m.follower or m.leader in followers:
                self.fail(JointError, f"<mimic> follows joint {shown(m.leader)}, which is itself a mimic joint "
                          "(follow the independent joint directly)", tag="joint", element=m.follower)
            if kinds[m.leader] == "continuous" or kinds[m.follower] == "continuous":
                self.fail(JointError, f"<mimic> couples a continuous joint ({shown(m.follower)} follows "
                          f"{shown(m.leader)}): Pinocchio builds mimic joints on bounded joints only", tag="joint",
                          element=m.follower)
        return out

    def rotors(self, root: Any, joints: list[JointInfo]) -> tuple[Rotor, ...]:
        kinds = {j.name: j.type for j in joints}
        found: dict[str, Rotor] = {}
        for el in root.findall("joint"):
            dyn = el.find("dynamics")
            name = str(el.get("name"))
            if dyn is not None and dyn.get("armature") is not None and kinds.get(name) in MOVABLE_TYPES:
                value = self.number(dyn.get("armature"), "dynamics armature", "joint", name, limit=MAX_INERTIA,
                                    unit="kg*m^2", normal=True)
                if value < 0:
                    self.fail(JointError, f"dynamics armature must be >= 0, got {value:g}", tag="joint", element=name)
                if value:
                    found[name] = Rotor(name, value, 1.0, "armature")
        for tr in root.findall("transmission"):
            label = str(tr.get("name") or "")
            values: dict[str, str] = {}
            for el in tr.iter():
                local = str(el.tag).rsplit("}", 1)[-1]
                if local in ("rotor_inertia", "gear_ratio") and str(el.tag).startswith("{"):
                    values[local] = el.get("value") if el.get("value") is not None else (el.text or "").strip()
            if "rotor_inertia" not in values:
                continue
            names = [str(j.get("name")) for j in tr.findall("joint")]
            if len(names) != 1 or names[0] not in kinds or kinds[names[0]] not in MOVABLE_TYPES:
                self.fail(JointError, f"transmission {shown(label)} gives a rotor inertia but drives "
                          f"{', '.join(shown(n) for n in names) or 'no joint'}: a rotor inertia belongs to a simple "
                          "transmission of one moving joint", tag="transmission", element=label)
            joint = names[0]
            rotor = self.number(values["rotor_inertia"], "drake:rotor_inertia", "transmission", label,
                                limit=MAX_INERTIA, unit="kg*m^2", normal=True)
            gear = self.number(values.get("gear_ratio"), "drake:gear_ratio", "transmission", label, default=1.0,
                               limit=MAX_RATIO)
            if rotor < 0:
                self.fail(JointError, f"drake:rotor_inertia must be >= 0, got {rotor:g}", tag="transmission",
                          element=label)
            if joint in found:
                self.fail(JointError, f"joint {shown(joint)} gets a rotor inertia twice (a transmission and "
                          f"{'an armature' if found[joint].source == 'armature' else 'another transmission'}): "
                          "keep one", tag="transmission", element=label)
            if rotor * gear * gear > MAX_INERTIA:
                self.fail(JointError, f"reflected inertia {rotor:g} * {gear:g}^2 is beyond {MAX_INERTIA:g} kg*m^2",
                          tag="transmission", element=label)
            found[joint] = Rotor(joint, rotor, gear, "drake")
        order = {j.name: i for i, j in enumerate(joints)}
        return tuple(sorted(found.values(), key=lambda r: order[r.joint]))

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
            if scheme:  # file:///x, file://host/x, file:/x, file:x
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
        if not name[len("package:"):].startswith("//"):
            self.refuse_mesh(name, owner, "is not a package://PACKAGE/FILE URI")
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


def with_world_link(data: bytes) -> bytes:
    """The URDF with ``<link name="world"/>`` declared first in ``<robot>`` (for a file that names the
    fixed world without declaring it; urdfdom refuses such a file). Parsed and written back by
    ElementTree (the bytes change, the robot does not)."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(data)
    link = ET.Element("link", {"name": WORLD})
    link.tail = "\n"
    root.insert(0, link)
    return ET.tostring(root, encoding="utf-8")


_PREFIXED_NAME = re.compile(rb"""(?:</?|\s)([A-Za-z_][\w.-]*):[A-Za-z_][\w.-]*""")
_DECLARED_PREFIX = re.compile(rb"""xmlns:([A-Za-z_][\w.-]*)\s*=""")
_ROBOT_TAG = re.compile(rb"<robot(?=[\s>/])")
_COMMENT_OR_CDATA = re.compile(rb"<!--.*?-->|<!\[CDATA\[.*?\]\]>", re.DOTALL)
_TAG = re.compile(rb"</?[A-Za-z_][^<>]*>")  # an element's start or end tag (its name and attributes)


def undeclared_prefixes(data: bytes) -> list[str]:
    """The XML name prefixes (``sensor`` of ``<sensor:camera>``) a URDF uses without declaring them: urdfdom
    (TinyXML, no namespaces) reads such a file, a namespace-aware parser refuses it ("unbound prefix": Fetch's
    URDF has ``<sensor:camera>`` in a ``<gazebo>`` block)."""
    tags = _COMMENT_OR_CDATA.sub(b" ", data)  # "<!-- NOTE:reflect -->" (PR2's URDF) names no prefix
    used = {m.group(1).decode() for tag in _TAG.findall(tags) for m in _PREFIXED_NAME.finditer(tag)}
    declared = {m.group(1).decode() for m in _DECLARED_PREFIX.finditer(data)}
    return sorted(used - declared - {"xml", "xmlns"})


def with_declared_prefixes(data: bytes) -> tuple[bytes, list[str]]:
    """``data`` with each undeclared prefix declared on ``<robot>`` (``xmlns:sensor="urn:dynval:undeclared:
    sensor"``), and the prefixes; the bytes unchanged when there is none (or no ``<robot`` tag to put them on).
    The elements keep their local names (a ``drake:rotor_inertia`` is still read)."""
    prefixes = undeclared_prefixes(data) if b":" in data else []
    match = _ROBOT_TAG.search(data) if prefixes else None
    if match is None:
        return data, []
    decl = b"".join(b' xmlns:%s="urn:dynval:undeclared:%s"' % (p.encode(), p.encode()) for p in prefixes)
    return data[:match.end()] + decl + data[match.end():], prefixes


_NEGATIVE_LIMIT = re.compile(rb"""\b(effort|velocity)\s*=\s*["']\s*-""")


def without_negative_limits(data: bytes) -> bytes:
    """The URDF with every negative ``<limit effort|velocity>`` written as 0 (no limit, as dynval reads a
    non-positive one): exporters write -1 for "none" and Pinocchio refuses a file whose effort limit is
    negative ("min_effort greater than max_effort"). The bytes unchanged when there is none; else parsed and
    written back by ElementTree (the robot does not change: no dynamics uses these limits)."""
    if not _NEGATIVE_LIMIT.search(data):
        return data
    import xml.etree.ElementTree as ET

    root = ET.fromstring(data)
    for limit in root.iter("limit"):
        for what in ("effort", "velocity"):
            try:
                negative = float(limit.get(what, "0")) < 0
            except ValueError:
                negative = False
            if negative:
                limit.set(what, "0")
    return ET.tostring(root, encoding="utf-8")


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
    """A short human summary of a loaded :class:`~dynval.robots.Robot` (what ``dynval check-urdf`` prints).

    Names are printed as the file writes them (they are printable: :func:`check_urdf` refuses control
    characters); a continuous joint's limits print as ``continuous`` (Pinocchio stores its (cos, sin)
    with bounds +-1.01, which are no angles)."""
    import pinocchio as pin

    model = robot.model
    summary = robot.summary
    lines = [f"{robot.name}: {robot.source} (sha256 {robot.sha256[:16]})",
             f"{len(robot.joint_names)} joints, nq = {model.nq}, nv = {model.nv}, total mass "
             f"{pin.computeTotalMass(model):.6g} kg"]
    if summary is not None and summary.world:
        lines.append(f"base: {WORLD!r} (named by the file without being declared: the fixed base)")
    mimic = {m.follower: m for m in robot.mimics}
    armature = {r.joint: r for r in robot.rotors}
    for i in range(1, model.njoints):
        joint = model.joints[i]
        name = str(model.names[i])
        body = model.inertias[i]
        if name in mimic:
            m = mimic[name]
            rotor = (f", rotor inertia {armature[name].reflected:.6g} (on {m.leader}'s diagonal entry of M as "
                     f"{m.multiplier:g}^2 x {armature[name].reflected:.6g})") if name in armature else ""
            lines.append(f"  {name}: mimic, = {m.multiplier:g} * {m.leader} + {m.offset:g} (follows its leader; "
                         f"not a coordinate of its own), body mass {body.mass:.6g} kg{rotor}")
            continue
        if joint.shortname().startswith(("JointModelRUB", "JointModelRevoluteUnbounded")):
            limits = "continuous"
        else:
            lo = model.lowerPositionLimit[joint.idx_q:joint.idx_q + joint.nq]
            hi = model.upperPositionLimit[joint.idx_q:joint.idx_q + joint.nq]
            limits = "limits " + " ".join(f"[{a:.6g}, {b:.6g}]" for a, b in zip(lo, hi))
        rotor = f", rotor inertia {armature[name].reflected:.6g}" if name in armature else ""
        total = float(np.sum(model.armature[joint.idx_v:joint.idx_v + joint.nv])) if robot.rotors else 0.0
        if total and (name not in armature or abs(total - armature[name].reflected) > 1e-15 * total):
            rotor += f" ({total:.6g} on its diagonal entry of M with its mimic followers')"
        lines.append(f"  {name}: {joint.shortname()}, {limits}, body mass {body.mass:.6g} kg{rotor}")
    frames = sorted(f.name for f in model.frames if f.type == pin.FrameType.BODY)
    lines.append(f"bodies and frames: {', '.join(frames)}")
    if summary is not None:
        if summary.rotors and not robot.rotors:
            lines.append("rotor inertias left out (--no-rotor-inertia): " + ", ".join(r.joint for r in summary.rotors))
        if summary.damped:
            lines.append("joint damping/friction ignored (not part of inverse dynamics): " + ", ".join(summary.damped))
        lines += [f"warning: {w}" for w in robot.warnings]
    if robot.closures:

        rows = sum(c.size for c in robot.closures)
        lines.append(f"loop closures: {len(robot.closures)} ({rows} constraint rows: {model.nv - rows} degrees of "
                     "freedom if they are independent)")
        for c in robot.closures:
            drive = f", actuated {', '.join(c.actuated)}" if c.actuated else ""
            lines.append(f"  {c.name}: {c.type} pins {c.frame2} to {c.frame1}{drive}")
        actuated = actuated_joints(model, robot.closures)
        lines.append("a trajectory gives the actuated joints: " + (", ".join(actuated) if actuated else
                                                                   "none declared (add `actuated: [...]`)"))
    elif mimic:
        lines.append("a trajectory gives the joints: " + ", ".join(robot.joint_names) + " (mimic joints follow)")
    return lines
