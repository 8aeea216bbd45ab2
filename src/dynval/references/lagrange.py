"""An independent Lagrangian reference (``lagrange``) for fixed-base arms read from URDF.

Nothing here comes from Pinocchio's model: the URDF is parsed again with *yourdfpy* and the
dynamics are derived from the links' kinetic and potential energy:

* kinematics: world rotation ``R_i`` and origin ``p_i`` of every link, from the joints' origins
  (xyz, rpy: yourdfpy's 4x4 matrices, rpy = fixed-axis roll-pitch-yaw, R = Rz(y) Ry(p) Rx(r)) and unit
  joint axes in any direction (an axis is normalized; it is given in the joint frame). A revolute or
  continuous joint of angle theta turns by ``Rot(a, theta) = I + sin(theta) [a]x + (1 - cos(theta)) [a]x^2``;
  a prismatic joint of displacement x (m) slides by ``x * a``; a fixed joint only places its child.
* centre of mass ``c_i = p_i + R_i r_i`` and inertia about it in world axes ``R_i I_i R_i^T``, where
  ``r_i`` and ``I_i`` are the link's ``<inertial>`` (origin xyz/rpy: the inertia is rotated by its own
  rpy into the link frame first, then into the world).
* kinetic energy ``T = 1/2 qd^T M(q) qd`` with ``M`` the bilinear form of the links' Jacobians:
  ``M = sum_i m_i Jv_i^T Jv_i + Jw_i^T (R_i I_i R_i^T) Jw_i`` (Jv_i: velocity of c_i, Jw_i: angular
  velocity of link i, columns ``a_j x (c_i - o_j)``, ``a_j`` for a revolute ancestor joint j, ``a_j``,
  ``0`` for a prismatic one); potential energy ``V = -sum_i m_i g . c_i`` (g: gravity, m/s^2, world).
* the Euler-Lagrange equations ``d/dt(dT/dqd) - dT/dq + dV/dq = tau + Q_load``:
  ``tau = M(q) qdd + C(q, qd) qd + g(q) - J_p(q)^T F`` with ``C qd = Mdot qd - dT/dq``
  (``Mdot qd = sum_k dM/dq_k qd_k qd``), ``g = dV/dq``, and the load F (N, world) at the origin of a
  named frame entering by virtual work through the point Jacobian of this module's own kinematics,
  ``J_p`` with columns ``a_j x (p - o_j)`` (rotational ancestor j) or ``a_j`` (prismatic).

The derivation is symbolic (sympy) and exact: every quantity is a node of one expression graph (a
straight-line program in which each node is a small sympy expression of earlier nodes; identical
expressions are shared, which is common-subexpression elimination by construction), and the
derivatives are taken symbolically node by node with the chain rule, no finite differences:
``Mdot qd`` by one forward sweep along the motion (d/dt at fixed qd), ``dT/dq`` and ``dV/dq`` by one
reverse (adjoint) sweep each.
Revolute joints enter through ``cos(theta)``, ``sin(theta)`` (inputs ``c``, ``s`` with
``d c/d theta = -s``, ``d s/d theta = c``), so the graph is polynomial and Pinocchio's continuous-joint
coordinates ``(cos theta, sin theta)`` feed it directly. The graph is printed as numpy code,
vectorized over samples, and cached on disk (see :func:`cache_dir`) by the URDF's sha256 and the
version of this generator.

Coordinates and units: the generalized coordinates are the URDF's moving joints (revolute,
continuous: rad, torques N*m; prismatic: m, forces N); results are returned in Pinocchio's joint
order (``Robot.joint_names``, the layout of ``Samples.q``/``v``), mapped by joint name, with the
``(cos, sin)`` pair of a continuous joint (nq = 2, nv = 1) read where Pinocchio stores it.
Conventions shared with Pinocchio's URDF reader (so the two model the same machine): ``<mimic>`` is
ignored (a mimic joint is an independent coordinate); ``<dynamics>`` damping/friction and joint
limits do not enter the dynamics; massless links carry nothing; no armature. Rotation entries below
1e-14 (the round-off of rpy = +-pi/2) are taken as exact zeros.

Not supported (``ModelError``): floating and planar joints. Closed-loop arms (a URDF spanning tree and
a closure file, the 6R2T arm): this module gives the tree's Lagrangian and the pinned frames'
kinematics (``points``); :mod:`dynval.references.lagrange_loops` adds the closures as multipliers.
"""

from __future__ import annotations

import hashlib
import io
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ModelError, NotApplicableError, SettingsError
from ..metrics import Series
from ..quantities import generalized_force_series, joint_force_units
from ..robots import Robot
from ..settings import Settings
from ..trajectories import Samples

#: Bump when the generated code's meaning changes (the cache key also hashes this file's source).
CODE_VERSION = "2"
#: Rotation-matrix and axis entries below this are exact zeros (round-off of rpy = +-pi/2).
SNAP = 1e-14
MOVING = ("revolute", "continuous", "prismatic")
#: The pseudo-coordinate of the graph's time derivative along the motion (d/dt = sum_k qd_k d/dq_k).
TIME = -1
SUPPORTED = (*MOVING, "fixed")


# --------------------------------------------------------------------------------------------------
# The URDF, parsed with yourdfpy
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
    """

    name: str
    root: str
    joints: tuple[Joint, ...]
    inertials: dict[str, Inertial]
    coordinates: tuple[str, ...]

    @property
    def kinds(self) -> tuple[str, ...]:
        by = {j.name: j.kind for j in self.joints}
        return tuple(by[n] for n in self.coordinates)

    @property
    def links(self) -> tuple[str, ...]:
        return (self.root, *(j.child for j in self.joints))


def parse_urdf(data: bytes, *, label: str = "URDF") -> Tree:
    """The URDF bytes -> :class:`Tree`, read by yourdfpy (meshes never loaded).

    Raises:
        ModelError: unreadable XML, a joint type other than revolute/continuous/prismatic/fixed,
            a zero joint axis, or not a single tree.
    """
    import logging

    import yourdfpy

    from ..robots import check_xml_safe

    check_xml_safe(data, label)
    logging.getLogger("yourdfpy").setLevel(logging.ERROR)
    try:
        urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False)
    except Exception as exc:
        raise ModelError(f"{label}: yourdfpy cannot read it: {' '.join(str(exc).split())}", path=label) from None
    robot = urdf.robot
    by_child: dict[str, Any] = {}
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
    return Tree(name=str(robot.name), root=roots[0], joints=tuple(order), inertials=inertials,
                coordinates=tuple(j.name for j in order if j.kind in MOVING))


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


# --------------------------------------------------------------------------------------------------
# The expression graph: small sympy expressions of earlier nodes, with exact derivatives
# --------------------------------------------------------------------------------------------------

class _Graph:
    """A straight-line program of sympy expressions with forward-mode symbolic derivatives.

    ``let(e)`` names a small expression (sharing identical ones); ``d(e, k)`` is the exact
    derivative of an expression of nodes with respect to coordinate k, by the chain rule over the
    nodes (each node's derivative is itself a node, computed once).
    """

    def __init__(self) -> None:
        import sympy

        self.sp = sympy
        self.zero = sympy.Integer(0)
        self.defs: dict[Any, Any] = {}
        self.order: list[Any] = []
        self.memo: dict[Any, Any] = {}
        self.deps: dict[Any, frozenset[int]] = {}
        self.base: dict[Any, dict[int, Any]] = {}
        self.dmemo: dict[tuple[Any, int], Any] = {}

    def input(self, name: str, deps: tuple[int, ...] = ()) -> Any:
        s = self.sp.Symbol(name)
        self.deps[s] = frozenset(deps)
        self.base[s] = {}
        return s

    def deps_of(self, e: Any) -> frozenset[int]:
        """The coordinates (and TIME) an expression depends on."""
        out: set[int] = set()
        for y in e.free_symbols:
            out |= self.deps[y]
        return frozenset(out)

    def let(self, e: Any) -> Any:
        e = self.sp.sympify(e)
        if e.is_Number or e.is_Symbol:
            return e
        hit = self.memo.get(e)
        if hit is not None:
            return hit
        s = self.sp.Symbol(f"v{len(self.order)}")
        self.defs[s] = e
        self.order.append(s)
        self.memo[e] = s
        self.deps[s] = self.deps_of(e)
        return s

    def _derive(self, e: Any, leaf: Any) -> Any:
        """Sum, product and integer-power rules over an expression; ``leaf(symbol)`` differentiates a symbol."""
        sp = self.sp
        if e.is_Symbol:
            return leaf(e)
        if e.is_Number:
            return self.zero
        if e.is_Add:
            return sp.Add(*[self._derive(t, leaf) for t in e.args])
        if e.is_Mul:
            args = e.args
            terms = []
            for i, a in enumerate(args):
                if a.is_Number:
                    continue
                da = self._derive(a, leaf)
                if da != 0:
                    terms.append(sp.Mul(*args[:i], da, *args[i + 1:]))
            return sp.Add(*terms)
        if e.is_Pow and e.exp.is_Integer and e.exp > 0:
            db = self._derive(e.base, leaf)
            return e.exp * e.base ** (e.exp - 1) * db if db != 0 else self.zero
        raise TypeError(f"lagrange: cannot differentiate {type(e).__name__}")  # a generator bug

    def d(self, e: Any, k: int) -> Any:
        """d e / d q_k by the chain rule through the nodes."""
        return self._derive(e, lambda y: self.dsym(y, k))

    def dsym(self, y: Any, k: int) -> Any:
        """d y / d q_k for a node or an input (a node, or a number)."""
        if k not in self.deps[y]:
            return self.zero
        if y in self.base:
            return self.base[y].get(k, self.zero)
        key = (y, k)
        if key not in self.dmemo:
            self.dmemo[key] = self.let(self.d(self.defs[y], k))
        return self.dmemo[key]

    def partial(self, e: Any, z: Any) -> Any:
        """The partial derivative of one small expression with respect to one symbol (no chain rule)."""
        one = self.sp.Integer(1)
        return self._derive(e, lambda y: one if y == z else self.zero)

    def gradient(self, y: Any) -> dict[Any, Any]:
        """Reverse mode: d y / d (every input y depends on), one sweep over the nodes y needs.

        Each node's adjoint ``dy/dnode = sum over its consumers c of dy/dc * d c/d node`` is a node itself;
        the consumers of a node all come after it in the program, so one backward sweep completes them.
        """
        if y.is_Number:
            return {}
        need = self.needed([y])
        nodes = [v for v in self.order if v in need]
        terms: dict[Any, list[Any]] = {y: [self.sp.Integer(1)]}
        adjoint: dict[Any, Any] = {}
        for v in reversed(nodes):
            if v not in terms:
                continue
            adjoint[v] = bar = self.let(self.sp.Add(*terms.pop(v)))
            if bar == 0:
                continue
            e = self.defs[v]
            for z in e.free_symbols:
                if not self.deps[z]:
                    continue  # does not depend on the coordinates
                dz = self.partial(e, z)
                if dz != 0:
                    terms.setdefault(z, []).append(bar * dz)
        return {z: self.let(self.sp.Add(*ts)) for z, ts in terms.items()}  # what is left: the inputs

    def needed(self, outputs: list[Any]) -> set[Any]:
        """The nodes the outputs depend on (dead-code elimination)."""
        need: set[Any] = set()
        stack = [e for e in outputs if not e.is_Number]
        while stack:
            e = stack.pop()
            for y in (e.free_symbols if not e.is_Symbol else (e,)):
                if y in need or y not in self.defs:
                    continue
                need.add(y)
                stack.extend(self.defs[y].free_symbols)
        return need


def _code(e: Any) -> str:
    """A node's expression as Python/numpy code (floats written with repr: they read back exactly)."""
    if e.is_Symbol:
        return e.name
    if e.is_Integer:
        return str(int(e)) if e >= 0 else f"({int(e)})"
    if e.is_Number:
        v = float(e)
        return repr(v) if v >= 0 else f"({v!r})"
    if e.is_Add:
        return "(" + " + ".join(_code(a) for a in e.args) + ")"
    if e.is_Mul:
        return "*".join(_code(a) for a in e.args)
    if e.is_Pow and e.exp.is_Integer and e.exp > 0:
        return f"{_code(e.base)}**{int(e.exp)}"
    raise TypeError(f"lagrange: cannot print {type(e).__name__}")  # a generator bug


def _number(x: float, snap: float = 0.0) -> Any:
    import sympy

    x = float(x)
    if abs(x) <= snap:
        return sympy.Integer(0)
    if x == round(x) and abs(x) < 2**53:
        return sympy.Integer(int(round(x)))
    return sympy.Float(x)


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


# --------------------------------------------------------------------------------------------------
# The derivation: energies -> Euler-Lagrange -> numpy source
# --------------------------------------------------------------------------------------------------

def generate_source(tree: Tree, *, key: str = "", points: tuple[str, ...] = ()) -> str:
    """Derive M(q), C(q, qd) qd, g(q) and the links' kinematics; return them as Python source.

    The source defines ``dynamics(c, s, x, qd, g) -> (M, Cqd, G)`` and ``kinematics(c, s, x) -> (P, Z, O)``
    (world link origins, coordinate axes and joint origins; ``LINKS``, and ``CHAINS``: link -> its
    moving ancestor coordinates), with inputs
    (N, n) arrays in ``tree.coordinates`` order: ``c``, ``s`` the cosine and sine of revolute and
    continuous coordinates, ``x`` the prismatic displacements (m), ``qd`` the speeds; ``g`` the
    gravity vector (m/s^2, world). Unused columns of c, s, x are ignored.

    ``points`` (link names; a closed loop's pinned frames): also ``points(c, s, x, qd) -> (P, R, J, A)``
    for those links' origins, in ``POINTS`` order: position P (N, np, 3, m), rotation R (N, np, 3, 3,
    link axes -> world), Jacobian J = dP/dq (N, np, 3, n; m/rad or m/m) and the convective acceleration
    A = d^2 P/dt^2 at qdd = 0 (N, np, 3, m/s^2; the point's acceleration is ``J qdd + A``), all exact
    derivatives of the graph (d/dq_k node by node, d/dt twice along the motion), no cross products.
    """
    G = _Graph()
    sp = G.sp
    n = len(tree.coordinates)
    index = {name: i for i, name in enumerate(tree.coordinates)}
    gvec = [G.input(name) for name in ("gx", "gy", "gz")]
    qd = [G.input(f"qd{i}") for i in range(n)]
    one, zero = sp.Integer(1), sp.Integer(0)
    eye = [[one if a == b else zero for b in range(3)] for a in range(3)]

    def rot_num(m: np.ndarray) -> list[list[Any]]:
        return [[_number(m[a, b], SNAP) for b in range(3)] for a in range(3)]

    def matmul(A: list[list[Any]], B: list[list[Any]]) -> list[list[Any]]:
        return [[G.let(sum((A[a][m] * B[m][b] for m in range(3)), zero)) for b in range(3)] for a in range(3)]

    def matvec(A: list[list[Any]], v: list[Any]) -> list[Any]:
        return [G.let(sum((A[a][m] * v[m] for m in range(3)), zero)) for a in range(3)]

    # kinematics: link -> (R, p, chain of moving ancestor joints (k, kind, world axis, world origin))
    frames: dict[str, tuple[list[list[Any]], list[Any], list[tuple[int, str, list[Any], list[Any]]]]] = {
        tree.root: (eye, [zero, zero, zero], [])}
    inputs: dict[str, tuple[Any, Any, Any]] = {}
    for j in tree.joints:
        R, p, chain = frames[j.parent]
        t_o = [_number(v) for v in j.origin[:3, 3]]
        r_o = j.origin[:3, :3]
        pj = [G.let(p[a] + sum((R[a][m] * t_o[m] for m in range(3)), zero)) for a in range(3)]
        if j.kind == "fixed":
            frames[j.child] = (matmul(R, rot_num(r_o)), pj, chain)
            continue
        k = index[j.name]
        a_vec = j.axis
        z = matvec(R, [_number(v, SNAP) for v in r_o @ a_vec])  # world axis (turning about it keeps it)
        if j.kind == "prismatic":
            x = G.input(f"x{k}", (k, TIME))
            G.base[x] = {k: one, TIME: qd[k]}
            inputs[j.name] = (None, None, x)
            Rc = matmul(R, rot_num(r_o))
            pc = [G.let(pj[a] + z[a] * x) for a in range(3)]
        else:
            c = G.input(f"c{k}", (k, TIME))
            s = G.input(f"s{k}", (k, TIME))
            G.base[c] = {k: -s, TIME: -s * qd[k]}
            G.base[s] = {k: c, TIME: c * qd[k]}
            inputs[j.name] = (c, s, None)
            K = _skew(a_vec)
            A, B, C = r_o @ (np.eye(3) + K @ K), -r_o @ (K @ K), r_o @ K  # R_o Rot(a) = A + c B + s C
            local = [[_number(A[m, b], SNAP) + c * _number(B[m, b], SNAP) + s * _number(C[m, b], SNAP)
                      for b in range(3)] for m in range(3)]
            Rc = matmul(R, local)
            pc = pj
        frames[j.child] = (Rc, pc, chain + [(k, j.kind, z, pj)])

    # energies: M from the Jacobians' bilinear form, V from the centres of mass
    m_terms: dict[tuple[int, int], list[Any]] = {}
    V = zero
    for link in tree.links:
        ine = tree.inertials.get(link)
        R, p, chain = frames[link]
        if ine is None or ine.mass == 0.0 or not chain:
            continue  # massless, or fixed to the ground (constant energy)
        mass = _number(ine.mass)
        com = [G.let(p[a] + sum((R[a][m] * _number(ine.com[m]) for m in range(3)), zero)) for a in range(3)]
        scale = float(np.max(np.abs(ine.inertia))) if ine.inertia.size else 0.0
        inertia = [[_number(ine.inertia[a, b], SNAP * scale) for b in range(3)] for a in range(3)]
        U = [[G.let(sum((inertia[a][m] * R[b][m] for m in range(3)), zero)) for b in range(3)] for a in range(3)]
        Iw = [[zero] * 3 for _ in range(3)]
        for a in range(3):
            for b in range(a, 3):
                Iw[a][b] = Iw[b][a] = G.let(sum((R[a][m] * U[m][b] for m in range(3)), zero))
        cols: list[tuple[int, list[Any], list[Any] | None, list[Any] | None]] = []
        for k, kind, z, o in chain:
            if kind == "prismatic":
                cols.append((k, z, None, None))
                continue
            dd = [G.let(com[a] - o[a]) for a in range(3)]
            jv = [G.let(z[1] * dd[2] - z[2] * dd[1]), G.let(z[2] * dd[0] - z[0] * dd[2]),
                  G.let(z[0] * dd[1] - z[1] * dd[0])]
            w = [G.let(sum((Iw[a][b] * z[b] for b in range(3)), zero)) for a in range(3)]
            cols.append((k, jv, z, w))
        for i1, (ka, jva, za, wa) in enumerate(cols):
            for kb, jvb, zb, wb in cols[i1:]:
                term = mass * sum((jva[a] * jvb[a] for a in range(3)), zero)
                if za is not None and wb is not None:
                    term = term + sum((za[a] * wb[a] for a in range(3)), zero)
                m_terms.setdefault((min(ka, kb), max(ka, kb)), []).append(G.let(term))
        V = V - mass * sum((gvec[a] * com[a] for a in range(3)), zero)
    Mnode = {key_: G.let(sp.Add(*terms)) for key_, terms in m_terms.items()}

    def M(a: int, b: int) -> Any:
        return Mnode.get((min(a, b), max(a, b)), zero)

    # Euler-Lagrange: p = dT/dqd = M qd; d/dt p - dT/dq + dV/dq = tau  (at qdd = 0: Mdot qd - dT/dq + g)
    # Mdot qd = d/dt (M qd) at fixed qd: one forward sweep along the motion (the pseudo-coordinate TIME,
    # with d c_k/dt = -s_k qd_k, d s_k/dt = c_k qd_k, d x_k/dt = qd_k); dT/dq and dV/dq: one reverse sweep each.
    momentum = [G.let(sum((M(a, b) * qd[b] for b in range(n)), zero)) for a in range(n)]
    T = G.let(sum((momentum[a] * qd[a] for a in range(n)), zero) / 2)
    Vn = G.let(V)
    mdot_qd = [G.dsym(momentum[a], TIME) if not momentum[a].is_Number else zero for a in range(n)]

    def by_coordinate(grad: dict[Any, Any]) -> list[Any]:
        out = []
        for i, name in enumerate(tree.coordinates):
            c, s, x = inputs[name]
            if x is not None:
                out.append(grad.get(x, zero))
            else:  # theta enters through (cos, sin): d/dtheta = -sin d/dcos + cos d/dsin
                out.append(G.let(-s * grad.get(c, zero) + c * grad.get(s, zero)))
        return out

    dT_dq = by_coordinate(G.gradient(T))
    grav = by_coordinate(G.gradient(Vn))
    cqd = [G.let(mdot_qd[a] - dT_dq[a]) for a in range(n)]

    # the frames: every link origin, every moving joint's world axis and origin (for point Jacobians)
    axes = {k: (z, o) for link in tree.links for k, _, z, o in frames[link][2]}
    chains = {link: [k for k, _, _, _ in frames[link][2]] for link in tree.links}

    lines = ["# generated by dynval.references.lagrange: do not edit", "import numpy as np", "",
             f"KEY = {key!r}", f"COORDINATES = {list(tree.coordinates)!r}", f"KINDS = {list(tree.kinds)!r}", ""]

    def unpack(used: set[Any], with_qd: bool) -> list[str]:
        out = ["    N = len(c)"]
        for i in range(n):
            for name, arr in ((f"c{i}", "c"), (f"s{i}", "s"), (f"x{i}", "x")):
                if sp.Symbol(name) in used:
                    out.append(f"    {name} = {arr}[:, {i}]")
            if with_qd and sp.Symbol(f"qd{i}") in used:
                out.append(f"    qd{i} = qd[:, {i}]")
        for a, name in enumerate(("gx", "gy", "gz")):
            if sp.Symbol(name) in used:
                out.append(f"    {name} = float(g[{a}])")
        return out

    def body(outputs: list[Any]) -> tuple[list[str], set[Any]]:
        need = G.needed(outputs)
        used: set[Any] = set()
        for y in need:
            used |= G.defs[y].free_symbols
        for e in outputs:
            used |= e.free_symbols
        return [f"    {y.name} = {_code(G.defs[y])}" for y in G.order if y in need], used

    outs = [M(a, b) for a in range(n) for b in range(a, n)] + cqd + grav
    code, used = body(outs)
    lines += ["def dynamics(c, s, x, qd, g):",
              '    """(M (N, n, n), C qd (N, n), g(q) (N, n)) at the samples (see generate_source)."""']
    lines += unpack(used, True) + code
    lines += [f"    M = np.zeros((N, {n}, {n}))", f"    Cqd = np.zeros((N, {n}))", f"    G = np.zeros((N, {n}))"]
    for a in range(n):
        for b in range(a, n):
            if M(a, b) != 0:
                lhs = f"M[:, {a}, {b}]" if a == b else f"M[:, {a}, {b}] = M[:, {b}, {a}]"
                lines.append(f"    {lhs} = {_code(M(a, b))}")
        if cqd[a] != 0:
            lines.append(f"    Cqd[:, {a}] = {_code(cqd[a])}")
        if grav[a] != 0:
            lines.append(f"    G[:, {a}] = {_code(grav[a])}")
    lines += ["    return M, Cqd, G", ""]
    kin = [e for link in tree.links for e in frames[link][1]]
    kin += [e for k in range(n) for e in axes[k][0]] + [e for k in range(n) for e in axes[k][1]]
    code, used = body(kin)
    lines += ["def kinematics(c, s, x):",
              '    """Link origins P (N, links, 3), coordinate axes Z and joint origins O (N, n, 3), world, m."""']
    lines += unpack(used, False) + code
    lines += [f"    P = np.zeros((N, {len(tree.links)}, 3))", f"    Z = np.zeros((N, {n}, 3))",
              f"    O = np.zeros((N, {n}, 3))"]
    for i, link in enumerate(tree.links):
        for a in range(3):
            if frames[link][1][a] != 0:
                lines.append(f"    P[:, {i}, {a}] = {_code(frames[link][1][a])}")
    for k in range(n):
        for a in range(3):
            for arr, vec in (("Z", axes[k][0]), ("O", axes[k][1])):
                if vec[a] != 0:
                    lines.append(f"    {arr}[:, {k}, {a}] = {_code(vec[a])}")
    lines += ["    return P, Z, O", "", f"LINKS = {list(tree.links)!r}", f"CHAINS = {chains!r}",
              f"POINTS = {list(points)!r}"]
    if points:
        lines += [""] + _points_source(G, frames, points, n, body, unpack)
    return "\n".join(lines) + "\n"


def _points_source(G: _Graph, frames: dict, points: tuple[str, ...], n: int, body, unpack) -> list[str]:
    """The ``points`` function of :func:`generate_source` (position, rotation, Jacobian, convective
    acceleration of each point link's origin)."""
    outputs: list[tuple[str, Any]] = []
    for i, link in enumerate(points):
        R, p, _ = frames[link]
        for a in range(3):
            pa = p[a]
            outputs.append((f"P[:, {i}, {a}]", pa))
            for b in range(3):
                outputs.append((f"R[:, {i}, {a}, {b}]", R[a][b]))
            for k in range(n):
                outputs.append((f"J[:, {i}, {a}, {k}]", G.let(G.d(pa, k))))
            velocity = G.let(G.d(pa, TIME))  # J qd: d/dt along the motion at fixed qd
            outputs.append((f"A[:, {i}, {a}]", G.let(G.d(velocity, TIME))))  # qd^T (d J/dq) qd
    code, used = body([e for _, e in outputs])
    m = len(points)
    lines = ["def points(c, s, x, qd):",
             '    """Point links\' origins: P (N, np, 3), R (N, np, 3, 3), J (N, np, 3, n), A (N, np, 3); world, SI."""']
    lines += unpack(used, True) + code
    lines += [f"    P = np.zeros((N, {m}, 3))", f"    R = np.zeros((N, {m}, 3, 3))", f"    J = np.zeros((N, {m}, 3, {n}))",
              f"    A = np.zeros((N, {m}, 3))"]
    for target, e in outputs:
        if e != 0:
            lines.append(f"    {target} = {_code(e)}")
    lines.append("    return P, R, J, A")
    return lines


# --------------------------------------------------------------------------------------------------
# The disk cache
# --------------------------------------------------------------------------------------------------

def cache_dir() -> Path:
    """The cache folder: ``$DYNVAL_CACHE`` if set, else ``~/.cache/dynval`` (created when first written)."""
    env = os.environ.get("DYNVAL_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "dynval"


def _generator_id() -> str:
    return CODE_VERSION + "-" + hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:16]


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


# --------------------------------------------------------------------------------------------------
# The model: generated functions for one URDF
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class LagrangeModel:
    """The generated dynamics of one URDF, in the URDF's own coordinate order (``tree.coordinates``).

    Attributes:
        tree: the parsed URDF. key: cache key. sha256: of the URDF bytes.
        cache: how the code was obtained: ``memory``, ``disk``, ``generated (written)``,
            ``regenerated (corrupt entry; written)``, ``generated (not written: ...)``.
        generation_s: seconds spent deriving (0.0 when loaded from a cache); not written to reports.
    """

    tree: Tree
    key: str
    sha256: str
    namespace: dict[str, Any] = field(repr=False)
    cache: str = ""
    generation_s: float = 0.0

    @property
    def n(self) -> int:
        return len(self.tree.coordinates)

    def dynamics(self, c: np.ndarray, s: np.ndarray, x: np.ndarray, qd: np.ndarray,
                 gravity: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M (N, n, n), C(q, qd) qd (N, n) and g(q) (N, n) (SI; the URDF's coordinate order).

        The generated code is per sample; long trajectories are evaluated on cache-sized blocks
        (:mod:`dynval.blocks`: its many temporaries then stay in the CPU cache).
        """
        from ..blocks import BLOCK, blocks

        fn, gravity = self.namespace["dynamics"], np.asarray(gravity, dtype=float)
        if len(c) <= BLOCK:
            return fn(c, s, x, qd, gravity)
        out = None
        for sl in blocks(len(c)):
            part = fn(c[sl], s[sl], x[sl], qd[sl], gravity)
            if out is None:
                out = tuple(np.empty((len(c),) + p.shape[1:]) for p in part)
            for whole, p in zip(out, part):
                whole[sl] = p
        return out

    def frame(self, link: str, c: np.ndarray, s: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World origin (N, 3) of ``link`` (m) and its Jacobian d p / d q (N, 3, n).

        Column k: ``z_k x (p - o_k)`` for a rotational ancestor coordinate k (world axis z_k through
        the joint origin o_k), ``z_k`` for a prismatic one, zero for the others.
        """
        P, Z, O = self.namespace["kinematics"](c, s, x)
        p = P[:, self.namespace["LINKS"].index(link)]
        J = np.zeros((len(p), 3, self.n))
        for k in self.namespace["CHAINS"][link]:
            if self.tree.kinds[k] == "prismatic":
                J[:, :, k] = Z[:, k]
            else:
                J[:, :, k] = np.cross(Z[:, k], p - O[:, k])
        return p, J

    def points(self, c: np.ndarray, s: np.ndarray, x: np.ndarray, qd: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The point links' origins (``namespace["POINTS"]`` order; see :func:`generate_source`):
        P (N, np, 3) m, R (N, np, 3, 3), J (N, np, 3, n) and convective acceleration A (N, np, 3) m/s^2.

        Raises:
            NotApplicableError: the model was generated without points.
        """
        if not self.namespace.get("POINTS"):
            raise NotApplicableError("this lagrange model was generated without point links")
        return self.namespace["points"](c, s, x, qd)


_MEMORY: dict[str, LagrangeModel] = {}


def load_model(data: bytes, *, label: str = "URDF", use_disk: bool = True,
               points: tuple[str, ...] = ()) -> LagrangeModel:
    """The :class:`LagrangeModel` of a URDF (bytes): from memory, the disk cache, or derived now.

    ``points``: frames (link names, or joint names for their child links, as Pinocchio names frames)
    whose origins' position, rotation, Jacobian and convective acceleration are generated too
    (:meth:`LagrangeModel.points`, in this order; a closed loop's pinned frames).

    A cache entry that is incomplete, altered or does not compile is derived again and replaced.
    The cache holds Python source that is executed when loaded: it is as trusted as the venv.
    """
    sha = hashlib.sha256(data).hexdigest()
    points = tuple(points)
    key = cache_key(sha, points)
    if key in _MEMORY:
        hit = _MEMORY[key]
        return LagrangeModel(hit.tree, hit.key, hit.sha256, hit.namespace, cache="memory")
    tree = parse_urdf(data, label=label)
    links = tuple(link_of(tree, p) for p in points)
    for name, link in zip(points, links):
        if link is None:
            raise ModelError(f"{label}: no link or joint {name!r} (asked for as a point)", path=label, element=name)
    path = cache_dir() / f"lagrange-{key[:32]}.py"
    status = ""
    if use_disk:
        body = _read_cache(path, key)
        namespace = _compile(body, key, links) if body is not None else None
        if namespace is not None and namespace.get("COORDINATES") == list(tree.coordinates):
            model = LagrangeModel(tree, key, sha, namespace, cache="disk")
            _MEMORY[key] = model
            return model
        status = "regenerated (corrupt entry; {})" if path.exists() else "generated ({})"
    start = time.perf_counter()
    body = generate_source(tree, key=key, points=links)
    namespace = _compile(body, key, links)
    elapsed = time.perf_counter() - start
    if namespace is None:  # pragma: no cover - a generator bug, not a user error
        raise RuntimeError("lagrange: the generated code does not compile")
    written = _write_cache(path, key, body) if use_disk else "not written (disk cache off)"
    model = LagrangeModel(tree, key, sha, namespace, cache=(status or "generated ({})").format(written),
                          generation_s=elapsed)
    _MEMORY[key] = model
    return model


def clear_memory_cache() -> None:
    """Forget the models derived in this process (the disk cache stays)."""
    _MEMORY.clear()


# --------------------------------------------------------------------------------------------------
# Binding to a Robot: Pinocchio's q/v layout (by joint name) <-> the URDF's coordinates
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Bound:
    """A :class:`LagrangeModel` bound to a robot's sample layout (Pinocchio's q, v order).

    ``idx_q[i]``, ``idx_v[i]``: where URDF coordinate i sits in q and v; a continuous joint's q holds
    ``(cos, sin)`` at ``idx_q, idx_q + 1``.
    """

    model: LagrangeModel
    idx_q: tuple[int, ...]
    idx_v: tuple[int, ...]
    nv: int

    def split(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pinocchio's q (N, nq) -> (c, s, x) (N, n) in the URDF's order."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = self.model.n
        c = np.zeros((len(q), n))
        s = np.zeros((len(q), n))
        x = np.zeros((len(q), n))
        for i, (kind, iq) in enumerate(zip(self.model.tree.kinds, self.idx_q)):
            if kind == "continuous":
                c[:, i], s[:, i] = q[:, iq], q[:, iq + 1]
            elif kind == "revolute":
                c[:, i], s[:, i] = np.cos(q[:, iq]), np.sin(q[:, iq])
            else:
                x[:, i] = q[:, iq]
        return c, s, x

    def to_urdf_v(self, v: np.ndarray) -> np.ndarray:
        return np.atleast_2d(np.asarray(v, dtype=float))[:, list(self.idx_v)]

    def to_pin_v(self, w: np.ndarray) -> np.ndarray:
        """A vector (N, n) in the URDF's order -> Pinocchio's v order (N, nv)."""
        out = np.zeros((len(w), self.nv))
        out[:, list(self.idx_v)] = w
        return out

    def to_pin_matrix(self, m: np.ndarray) -> np.ndarray:
        out = np.zeros((len(m), self.nv, self.nv))
        idx = np.asarray(self.idx_v)
        out[:, idx[:, None], idx[None, :]] = m
        return out

    def terms(self, q: np.ndarray, v: np.ndarray, gravity: np.ndarray) -> dict[str, np.ndarray]:
        """M (N, nv, nv), C qd, g (N, nv), T (N,), in Pinocchio's order (SI)."""
        c, s, x = self.split(q)
        qd = self.to_urdf_v(v)
        M, cqd, g = self.model.dynamics(c, s, x, qd, gravity)
        energy = 0.5 * np.einsum("ni,nij,nj->n", qd, M, qd)
        return {"M": self.to_pin_matrix(M), "Cqd": self.to_pin_v(cqd), "g": self.to_pin_v(g), "T": energy}

    def load_torque(self, q: np.ndarray, frame: str, force: np.ndarray) -> np.ndarray:
        """J_p(q)^T F (N, nv): the generalized force of a world force F (N) at a frame's origin.

        ``frame`` is a link name, or a joint name (its child link's origin, as Pinocchio's joint frames).

        Raises:
            SettingsError: no such link or joint.
        """
        tree = self.model.tree
        link = link_of(tree, frame)
        if link is None:
            raise SettingsError(f"{tree.name}: no frame {frame!r} for the load", frame=frame)
        c, s, x = self.split(q)
        _, J = self.model.frame(link, c, s, x)
        return self.to_pin_v(np.einsum("nak,a->nk", J, np.asarray(force, dtype=float)))


_BOUND: dict[tuple[str, str, tuple[str, ...]], Bound] = {}


def closure_frames(robot: Robot) -> tuple[str, ...]:
    """The frames a robot's loop closures pin together (frame1, frame2 of each, in closure order)."""
    return tuple(dict.fromkeys(name for c in robot.closures for name in (c.frame1, c.frame2)))


def bind(robot: Robot, model: LagrangeModel | None = None) -> Bound:
    """The lagrange model of ``robot``'s URDF (read again from ``robot.path``), bound to its q layout.

    For a closed-loop arm this is its spanning tree (the URDF), with the closures' pinned frames
    generated as points (:func:`closure_frames`); :mod:`dynval.references.lagrange_loops` adds the
    closures.

    Raises:
        NotApplicableError: no URDF file behind the robot.
        ModelError: the URDF changed since the robot was loaded, or its joints differ from the
            model's (then they do not describe the same machine).
    """
    if model is None:
        if robot.path is None:
            raise NotApplicableError(f"{robot.name}: no URDF file to derive the Lagrangian from", robot=robot.name)
        try:
            data = Path(robot.path).read_bytes()
        except OSError as exc:
            raise ModelError(f"{robot.source}: cannot read: {exc.strerror}", path=robot.source) from None
        if hashlib.sha256(data).hexdigest() != robot.sha256:
            raise ModelError(f"{robot.source}: the file changed since the robot was loaded", path=robot.source)
        model = load_model(data, label=Path(robot.path).name, points=closure_frames(robot))
    key = (model.key, robot.sha256, robot.joint_names)
    hit = _BOUND.get(key)
    if hit is not None and hit.model is model:
        return hit
    pmodel = robot.model
    names = set(robot.joint_names)
    if set(model.tree.coordinates) != names:
        missing = sorted(names ^ set(model.tree.coordinates))
        raise ModelError(f"{robot.source}: the URDF's moving joints and the robot's differ ({', '.join(missing)})",
                         path=robot.source)
    idx_q, idx_v = [], []
    for name, kind in zip(model.tree.coordinates, model.tree.kinds):
        joint = pmodel.joints[pmodel.getJointId(name)]
        want = 2 if kind == "continuous" else 1
        if joint.nq != want or joint.nv != 1:
            raise ModelError(f"{robot.source}: joint {name!r} ({kind}) has nq = {joint.nq}, nv = {joint.nv} "
                             "in the robot's model", path=robot.source, element=name)
        idx_q.append(int(joint.idx_q))
        idx_v.append(int(joint.idx_v))
    out = Bound(model, tuple(idx_q), tuple(idx_v), int(pmodel.nv))
    _BOUND[key] = out
    return out


def inverse_dynamics(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, settings: Settings,
                     defined: np.ndarray | None = None, bound: Bound | None = None) -> tuple[np.ndarray, dict]:
    """tau = M qdd + C qd + g - J_p^T F (N, nv) in Pinocchio's order, and the terms (see :meth:`Bound.terms`).

    Rows where ``defined`` is False get tau = 0 (the caller marks them undefined).
    """
    bound = bind(robot) if bound is None else bound
    terms = bound.terms(q, v, settings.gravity_vector)
    a = np.asarray(a, dtype=float)
    if defined is not None:
        a = np.where(np.asarray(defined, bool)[:, None], a, 0.0)
    tau = np.einsum("nij,nj->ni", terms["M"], a) + terms["Cqd"] + terms["g"]
    if settings.load is not None:
        tau = tau - bound.load_torque(q, settings.load.frame, settings.load_force)
    if defined is not None:
        tau = np.where(np.asarray(defined, bool)[:, None], tau, 0.0)
    return tau, terms


def energy_coordinates(samples: Samples) -> str:
    """The coordinates label of T (as the ``crba`` reference writes it): ``absolute`` for the paper's arms."""
    return "absolute" if samples.phi is not None else "joint"


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``lagrange`` reference: generalized forces (as :func:`generalized_force_series` names them) and T (J).

    A closed-loop arm (closures): the actuator forces and T of the closed loop, from the tree's
    Lagrangian with the closures as multipliers (:func:`dynval.references.lagrange_loops.run`).
    """
    if robot.closures:
        from .lagrange_loops import run as run_closed

        return run_closed(robot, samples, settings=settings)
    tau, terms = inverse_dynamics(robot, samples.q, samples.v, samples.a, settings=settings,
                                  defined=samples.a_defined)
    why = "" if samples.a_defined.all() else "the acceleration is an impulse there (no finite torque)"
    series = generalized_force_series(samples, tau, source="lagrange", defined=samples.a_defined, why_undefined=why,
                                      units=joint_force_units(robot.model))
    series.append(Series(quantity="T", unit="J", source="lagrange", variant="", sampling=samples.sampling,
                         coordinates=energy_coordinates(samples), k=samples.k, t=samples.t, values=terms["T"]))
    return series
