"""The URDF read again with yourdfpy (never Pinocchio's model): the kinematic tree the Lagrangian is derived from
(yourdfpy's reading comes from :func:`dynval.urdf_reading.read_urdf`, kept on disk as data after a first run).

Angles rad, lengths m, masses kg, inertias kg*m^2 about the centre of mass in the link's axes."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...errors import ModelError
from ...robots import check_xml_safe
from ...urdf_reading import JointReading, read_urdf

#: Rotation-matrix and axis entries below this are exact zeros (round-off of rpy = +-pi/2).
SNAP = 1e-14
MOVING = ("revolute", "continuous", "prismatic")
SUPPORTED = (*MOVING, "fixed")

# --------------------------------------------------------------------------------------------------
# The URDF, as yourdfpy read it
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Joint:
    """A URDF joint: ``origin`` (4x4, parent link frame -> joint frame), unit ``axis`` (joint frame)."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray


@dataclass(frozen=True, eq=False)
class Inertial:
    """A link's mass (kg), centre of mass ``com`` (m, link frame) and inertia about it (kg*m^2, link axes)."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True, eq=False)
class Tree:
    """A fixed-base kinematic tree as the URDF gives it.

    Attributes:
        name: the URDF's robot name. root: the root link (fixed to the world at the identity).
        joints: every joint, parents before children (depth-first, children in file order).
        inertials: link name -> :class:`Inertial` (links without ``<inertial>`` are absent).
        coordinates: the moving joints' names, in ``joints`` order (the generated code's order).
        mimics: follower joint -> (leader joint, multiplier, offset): the ``<mimic>`` couplings,
            q_follower = multiplier * q_leader + offset (the generated code keeps every joint a coordinate;
            :class:`~dynval.references.lagrange.model.Bound` applies the coupling).
    """

    name: str
    root: str
    joints: tuple[Joint, ...]
    inertials: dict[str, Inertial]
    coordinates: tuple[str, ...]
    mimics: dict[str, tuple[str, float, float]] = field(default_factory=dict)

    @property
    def kinds(self) -> tuple[str, ...]:
        by = {j.name: j.kind for j in self.joints}
        return tuple(by[n] for n in self.coordinates)

    @property
    def links(self) -> tuple[str, ...]:
        return (self.root, *(j.child for j in self.joints))


def parse_urdf(data: bytes, *, label: str = "URDF") -> Tree:
    """The URDF bytes -> :class:`Tree`, read by yourdfpy (meshes never loaded; :func:`~dynval.urdf_reading.read_urdf`).

    Raises:
        ModelError: unreadable XML, a joint type other than revolute/continuous/prismatic/fixed,
            a zero joint axis, or not a single tree.
    """
    check_xml_safe(data, label)
    robot = read_urdf(data, label=label)
    by_child: dict[str, JointReading] = {}
    for j in robot.joints:
        if j.type not in SUPPORTED:
            raise ModelError(f"{label}: joint {j.name!r} is {j.type!r}; the lagrange reference supports "
                             f"{', '.join(SUPPORTED)} joints on a fixed base", path=label, element=j.name)
        if j.child in by_child:
            raise ModelError(f"{label}: link {j.child!r} has two parent joints (not a tree)", path=label,
                             element=j.child)
        by_child[j.child] = j
    link_names = [link.name for link in robot.links]
    roots = [n for n in link_names if n not in by_child]
    if len(roots) != 1:
        raise ModelError(f"{label}: expected one root link, found {len(roots)} ({', '.join(roots[:5])})",
                         path=label)
    joints: list[Joint] = []
    for j in robot.joints:
        origin = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)
        axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, dtype=float)
        norm = float(np.linalg.norm(axis))
        if j.type in MOVING and not norm > 0:
            raise ModelError(f"{label}: joint {j.name!r} has a zero axis", path=label, element=j.name)
        joints.append(Joint(j.name, j.type, j.parent, j.child, origin, axis / norm if norm > 0 else axis))
    order = _depth_first(roots[0], joints)
    if len(order) != len(joints):
        raise ModelError(f"{label}: some joints are not connected to the root link {roots[0]!r}", path=label)
    inertials: dict[str, Inertial] = {}
    for link in robot.links:
        ine = link.inertial
        if ine is None or ine.mass is None:
            continue
        o = np.eye(4) if ine.origin is None else np.asarray(ine.origin, dtype=float)
        inertia = np.eye(3) if ine.inertia is None else np.asarray(ine.inertia, dtype=float)
        rot = o[:3, :3]
        inertials[link.name] = Inertial(float(ine.mass), o[:3, 3].copy(), rot @ inertia @ rot.T)
    inertials = _fold_massless_inertias(roots[0], order, inertials)
    mimics = {j.name: (j.mimic[0], 1.0 if j.mimic[1] is None else j.mimic[1], 0.0 if j.mimic[2] is None else j.mimic[2])
              for j in robot.joints if j.mimic is not None and j.type in MOVING}
    return Tree(name=str(robot.name), root=roots[0], joints=tuple(order), inertials=inertials,
                coordinates=tuple(j.name for j in order if j.kind in MOVING), mimics=mimics)


def link_of(tree: Tree, frame: str) -> str | None:
    """The link whose origin is Pinocchio's frame ``frame``: a link of that name, the child link of a
    joint of that name, or the root link for Pinocchio's ``universe`` (the fixed base is at the world's
    origin in both models); None: neither."""
    if frame in tree.links:
        return frame
    if frame == "universe":
        return tree.root
    return next((j.child for j in tree.joints if j.name == frame), None)


def _depth_first(root: str, joints: list[Joint]) -> list[Joint]:
    """Pre-order over the tree (a joint, then its child's subtree), children in file order."""
    children: dict[str, list[Joint]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    out: list[Joint] = []
    stack = list(reversed(children.get(root, [])))
    while stack:
        j = stack.pop()
        out.append(j)
        stack.extend(reversed(children.get(j.child, [])))
    return out


def _fold_massless_inertias(root: str, joints: list[Joint], inertials: dict[str, Inertial]) -> dict[str, Inertial]:
    """Move the inertia of each link with mass 0 (and a non-zero inertia) to a link with mass welded to it.

    A link welded by fixed joints is part of its parent's rigid body. A mass-0 inertia is the same about
    every point (no parallel-axis term), so it moves to any link of the same body by its rotation alone,
    R I R^T; this keeps it in the Lagrangian, whose energy sums links with mass (Pinocchio and MuJoCo keep
    it in the body too). The target is the body's first link with mass (depth-first order); a body with
    no mass at all keeps nothing (the fixed base, or a body the URDF checks refuse).
    """
    folded = [name for name, ine in inertials.items() if ine.mass == 0.0 and np.any(ine.inertia != 0)]
    if not folded:
        return inertials
    by_child = {j.child: j for j in joints}
    # each link's body (the link at the top of its chain of fixed joints) and rotation in that top frame
    top: dict[str, tuple[str, np.ndarray]] = {root: (root, np.eye(3))}
    for j in joints:  # parents before children
        head, rot = top[j.parent]
        top[j.child] = (head, rot @ j.origin[:3, :3]) if j.kind == "fixed" else (j.child, np.eye(3))
    out = dict(inertials)
    for name in folded:
        head, rot = top[name]
        target = next((link for link in (head, *(j.child for j in joints)) if link in out and out[link].mass > 0
                       and top[link][0] == head), None)
        if target is None or name not in by_child:
            continue
        rel = top[target][1].T @ rot  # this link's axes -> the target's
        moved = out[target]
        out[target] = Inertial(moved.mass, moved.com, moved.inertia + rel @ out[name].inertia @ rel.T)
        out[name] = Inertial(0.0, out[name].com, np.zeros((3, 3)))
    return out
