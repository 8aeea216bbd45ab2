"""Loop closures: a URDF spanning tree + a closure file -> constrained kinematics and dynamics.

URDF describes trees only. A closed-loop arm ships its tree as a URDF and its loop closures in a
closure file beside it (``<stem>.closures.yaml`` or ``.json``; :func:`dynval.robots.load_robot`
picks it up)::

    schema: dynval.closures/1
    closures:
      - name: pin_D            # any unique name
        type: planar-pin       # or: point
        frame1: D              # frames of the URDF (links or fixed-joint children)
        frame2: rod3_tip
        axis: [0, 0, 1]        # planar-pin only: the pin axis in frame1's coordinates (default z)
        actuated: [joint_L3]   # the joints of this loop that carry a drive (optional)
        near: {joint_A: 0.9}   # optional: a pose near the intended assembly mode (rad or m; see below)

A closure pins the origin of ``frame2`` to the origin of ``frame1``. Its residual (m) is
``R1^T (p1 - p2)``: the position of frame1's origin relative to frame2's, in frame1's axes, as
Pinocchio's ``RigidConstraintModel(CONTACT_3D, ..., LOCAL)`` defines it (so the Jacobian rows here
are Pinocchio's ``getConstraintsJacobian`` rows, with its sign). ``point`` keeps all three rows (a
spherical joint); ``planar-pin`` keeps the two rows orthogonal to ``axis`` (a revolute pin in a
plane: the row along the axis is identically zero for planar motion and would make the KKT system
singular, so it is dropped).

``near`` matters where the loops close in more than one way (assembly modes: an elbow up or down):
a trajectory given on the actuated joints is closed by Newton from the middle of the joints' travel
with these joints set to these values, and the closed pose nearest that start is taken.

:class:`LoopKinematics` gives, for a model and its closures: the residual, the constraint Jacobian
``Jc`` (rows selected as above), the acceleration drift ``gamma`` (``Jc*qdd + gamma = 0``) and the
completion of independent coordinates into a closed pose, velocity and acceleration (Newton on the
positions, the Jacobian's null space for the rates: exact, no differencing). The dynamics built on it
are :class:`dynval.loop_dynamics.ClosedLoop`: the constrained inverse dynamics (a KKT system from
``pin.crba``, ``pin.nonLinearEffects`` and ``Jc`` with the actuated joints' forces unknown and every
other joint passive) and the forward dynamics (``pin.constraintDynamics`` with a proximal solver and
Baumgarte stabilisation).

Conventions: SI units; ``q`` and ``v`` in Pinocchio's joint order (map by joint name, never by
position); generalized forces conjugate to ``v`` (N*m for revolute joints, N for prismatic ones).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from .documents import read_document
from .errors import ModelError, TrajectoryError


class UnknownFrameError(ModelError):
    """A closure file names a frame the robot does not have (carries ``frame``, ``path``, ``element``)."""


class ClosureError(TrajectoryError):
    """A loop closure that cannot be met at a sample (carries ``k``, ``closure``, ``residual`` in m)."""


class DeadPointError(TrajectoryError):
    """The actuators lose control of the motion at (or pass through) a dead point near sample ``k``."""


SCHEMA = "dynval.closures/1"
TYPES = ("planar-pin", "point")
_KEYS = {"name", "type", "frame1", "frame2", "axis", "actuated", "near"}

#: Newton on the closure positions stops when the residual's max norm is below this (m).
POSITION_TOL = 1e-13
#: A KKT (or closure Jacobian) whose reciprocal condition number is below this is singular.
SINGULAR_RCOND = 1e-12


@dataclass(frozen=True, eq=False)
class Closure:
    """One loop closure, validated against a Pinocchio model.

    Attributes:
        name: its name in the closure file. type: ``planar-pin`` or ``point``.
        frame1, frame2: frame names; joint1, joint2: their parent joints (Pinocchio indices);
        placement1, placement2: the frames' placements in their joints (4x4 homogeneous, m).
        axis: the pin axis in frame1's coordinates (unit 3-vector; ``point``: unused).
        rows: (r, 3) the kept constraint directions in frame1's coordinates (orthonormal rows).
        actuated: names of the joints of this loop that carry a drive.
        near: (joint name, value) pairs: a pose near the assembly mode the loop is built in (rad or m,
            one-coordinate joints), where Newton starts when a trajectory is given on the actuated joints
            (:func:`dynval.trajectories.closed_loop.first_pose`); empty: the middle of the joints' travel.
    """

    name: str
    type: str
    frame1: str
    frame2: str
    joint1: int
    joint2: int
    placement1: np.ndarray = field(repr=False)
    placement2: np.ndarray = field(repr=False)
    axis: tuple[float, float, float]
    rows: np.ndarray = field(repr=False)
    actuated: tuple[str, ...] = ()
    near: tuple[tuple[str, float], ...] = ()

    @property
    def size(self) -> int:
        """Number of independent constraint rows."""
        return int(self.rows.shape[0])

    def constraint_model(self, model: Any) -> Any:
        """A ``pin.RigidConstraintModel`` (CONTACT_3D, LOCAL) for this closure (3 rows, all kept)."""
        import pinocchio as pin

        c = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, self.joint1, pin.SE3(self.placement1),
                                     self.joint2, pin.SE3(self.placement2), pin.ReferenceFrame.LOCAL)
        c.name = self.name
        return c

    def describe(self) -> dict[str, Any]:
        """A plain dict for reports."""
        out: dict[str, Any] = {"name": self.name, "type": self.type, "frame1": self.frame1, "frame2": self.frame2}
        if self.type == "planar-pin":
            out["axis"] = list(self.axis)
        if self.actuated:
            out["actuated"] = list(self.actuated)
        if self.near:
            out["near"] = dict(self.near)
        return out


def _rows_for(kind: str, axis: np.ndarray) -> np.ndarray:
    if kind == "point":
        return np.eye(3)
    # two orthonormal directions orthogonal to the axis (for axis z: x and y, in that order)
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    if abs(axis[2]) > 1 - 1e-12:
        e1 = np.array([1.0, 0.0, 0.0])
    else:
        e1 = helper - axis * float(helper @ axis)
        e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    return np.stack([e1, e2])


def parse_closures(doc: Any, model: Any, *, source: str = "closure file") -> list[Closure]:
    """Validate a closure document (already parsed: dict with a ``closures`` list) against ``model``.

    Raises:
        ModelError: a malformed document (unknown keys or types, duplicate names, a closure between
            two frames of one body, an actuated joint that is not a one-degree-of-freedom joint).
        UnknownFrameError: a frame the model does not have.
    """
    if not isinstance(doc, dict) or not isinstance(doc.get("closures"), list) or not doc["closures"]:
        raise ModelError(f"{source}: expected a mapping with a non-empty list 'closures'", path=source)
    schema = doc.get("schema", SCHEMA)
    if schema != SCHEMA:
        raise ModelError(f"{source}: unknown schema {schema!r} (expected {SCHEMA})", path=source)
    extra = sorted(set(doc) - {"schema", "closures"})
    if extra:
        raise ModelError(f"{source}: unknown top-level keys {', '.join(map(str, extra))}", path=source)
    out: list[Closure] = []
    names: set[str] = set()
    for i, entry in enumerate(doc["closures"]):
        where = f"{source}: closure {i + 1}"
        if not isinstance(entry, dict):
            raise ModelError(f"{where}: expected a mapping", path=source)
        unknown = sorted(set(map(str, entry)) - _KEYS)
        if unknown:
            raise ModelError(f"{where}: unknown keys {', '.join(unknown)} (allowed: {', '.join(sorted(_KEYS))})",
                             path=source)
        name = str(entry.get("name", f"closure{i + 1}"))
        if name in names:
            raise ModelError(f"{where}: duplicate closure name {name!r}", path=source, element=name)
        names.add(name)
        kind = entry.get("type")
        if kind not in TYPES:
            raise ModelError(f"{where} ({name}): type must be one of {', '.join(TYPES)}, got {kind!r}",
                             path=source, element=name)
        frames = []
        for key in ("frame1", "frame2"):
            fname = entry.get(key)
            if not isinstance(fname, str) or not fname:
                raise ModelError(f"{where} ({name}): {key} must be a frame name", path=source, element=name)
            if not model.existFrame(fname):
                raise UnknownFrameError(f"{where} ({name}): unknown frame {fname!r} in {key} (the URDF has no "
                                        "such link or frame)", path=source, frame=fname, element=name)
            frames.append(model.frames[model.getFrameId(fname)])
        if frames[0].parentJoint == frames[1].parentJoint:
            raise ModelError(f"{where} ({name}): {entry['frame1']} and {entry['frame2']} are on the same body; "
                             "a closure must join two different bodies", path=source, element=name)
        axis_in = entry.get("axis", [0.0, 0.0, 1.0])
        try:
            axis = np.asarray(axis_in, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise ModelError(f"{where} ({name}): axis must be three numbers, got {axis_in!r}", path=source,
                             element=name) from None
        norm = float(np.linalg.norm(axis))
        if not np.isfinite(norm) or norm == 0:
            raise ModelError(f"{where} ({name}): axis must be a non-zero finite vector", path=source, element=name)
        axis = axis / norm
        actuated = entry.get("actuated", [])
        if isinstance(actuated, str):
            actuated = [actuated]
        if not isinstance(actuated, list):
            raise ModelError(f"{where} ({name}): actuated must be a list of joint names", path=source, element=name)
        for jname in actuated:
            if not isinstance(jname, str) or not model.existJointName(jname):
                raise ModelError(f"{where} ({name}): unknown actuated joint {jname!r}", path=source, element=name)
            if model.joints[model.getJointId(jname)].nv != 1:
                raise ModelError(f"{where} ({name}): actuated joint {jname!r} is not a one-degree-of-freedom joint",
                                 path=source, element=name)
        near_in = entry.get("near", {})
        if not isinstance(near_in, dict):
            raise ModelError(f"{where} ({name}): near must map joint names to numbers", path=source, element=name)
        near = []
        for jname, value in near_in.items():
            if not isinstance(jname, str) or not model.existJointName(jname) or \
                    model.joints[model.getJointId(jname)].nq != 1:
                raise ModelError(f"{where} ({name}): near: {jname!r} is not a one-coordinate joint of the URDF",
                                 path=source, element=name)
            try:
                x = float(value)
            except (TypeError, ValueError):
                x = float("nan")
            if isinstance(value, bool) or not np.isfinite(x):
                raise ModelError(f"{where} ({name}): near: {jname} must be a finite number, got {value!r}",
                                 path=source, element=name)
            near.append((jname, x))
        out.append(Closure(name=name, type=kind, frame1=entry["frame1"], frame2=entry["frame2"],
                           joint1=int(frames[0].parentJoint), joint2=int(frames[1].parentJoint),
                           placement1=np.array(frames[0].placement.homogeneous),
                           placement2=np.array(frames[1].placement.homogeneous),
                           axis=tuple(float(a) for a in axis), rows=_rows_for(kind, axis),
                           actuated=tuple(actuated), near=tuple(near)))
    return out


def load_closures(path: str | Path, model: Any) -> list[Closure]:
    """Read a closure file (YAML or JSON) and validate it against the Pinocchio ``model``.

    The file is read by :func:`dynval.documents.read_document`, with the guards every document has (a
    regular file, 4 MB at most, no YAML alias bomb, no nesting beyond the recursion limit).

    Raises:
        ModelError: unreadable or malformed file; UnknownFrameError: a frame the model does not have.
    """
    path = Path(path)
    return parse_closures(read_document(path, error=ModelError, what="a closure file"), model, source=path.name)


def actuated_joints(model: Any, closures: Iterable[Closure]) -> tuple[str, ...]:
    """The actuated joint names of all closures, in Pinocchio's joint order."""
    names = {j for c in closures for j in c.actuated}
    return tuple(n for n in list(model.names)[1:] if n in names)


def v_index(model: Any, joint_names: Sequence[str]) -> np.ndarray:
    """Velocity indices (into v) of one-dof joints given by name.

    Raises:
        ModelError: an unknown joint or one with more than one degree of freedom.
    """
    out = []
    for name in joint_names:
        if not model.existJointName(name):
            raise ModelError(f"no joint {name!r} in the model", element=name)
        joint = model.joints[model.getJointId(name)]
        if joint.nv != 1:
            raise ModelError(f"joint {name!r} has {joint.nv} degrees of freedom; one expected", element=name)
        out.append(joint.idx_v)
    return np.asarray(out, dtype=int)


class LoopKinematics:
    """A Pinocchio model with loop closures: the closures' residuals, Jacobians and drift, and the dependent
    coordinates completed from the independent ones (positions by Newton, rates by linear solves). Its
    constrained dynamics are :class:`dynval.loop_dynamics.ClosedLoop`'s.

    Args:
        model: the Pinocchio model of the spanning tree, with the gravity of the study (m/s^2).
        closures: its closures (:func:`load_closures`).
    """

    def __init__(self, model: Any, closures: Sequence[Closure]) -> None:
        import pinocchio as pin

        if not closures:
            raise ModelError("a closed loop needs at least one closure")
        self.model = model
        self.data = model.createData()
        self.closures = tuple(closures)
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for c in self.closures:
            self.constraint_models.append(c.constraint_model(model))
        self.constraint_datas = pin.StdVec_RigidConstraintData()
        for cm in self.constraint_models:
            self.constraint_datas.append(cm.createData())
        blocks = [c.rows for c in self.closures]
        self.selection = np.zeros((sum(b.shape[0] for b in blocks), 3 * len(blocks)))
        r = 0
        for i, b in enumerate(blocks):
            self.selection[r:r + b.shape[0], 3 * i:3 * i + 3] = b
            r += b.shape[0]
        self.nc = int(self.selection.shape[0])
        self._frames = [(model.getFrameId(c.frame1), model.getFrameId(c.frame2)) for c in self.closures]
        self.actuated = actuated_joints(model, self.closures)
        self._splits: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray]] = {}
        # (independent, actuated) joint names -> (ind, act, the KKT matrix's constant entries): _kkt_layout
        self._layouts: dict[tuple[tuple[str, ...], tuple[str, ...]], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._pass: tuple | None = None  # what dynamics_terms' per-sample loop needs, bound once
        # revolute one-coordinate joints (a turn is the same pose): v index -> (q index, middle of travel)
        self._joint_of_v: dict[int, tuple[int, float] | None] = {}
        lo, hi = np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float)
        for j in range(1, model.njoints):
            jm = model.joints[j]
            revolute = jm.nq == 1 and jm.shortname().startswith(("JointModelR", "JointModelRevolute"))
            if revolute and "Unbounded" not in jm.shortname():
                iq = jm.idx_q
                mid = 0.5 * (lo[iq] + hi[iq]) if np.isfinite(lo[iq]) and np.isfinite(hi[iq]) else 0.0
                self._joint_of_v[jm.idx_v] = (iq, float(mid))
            else:
                self._joint_of_v[jm.idx_v] = None

    # -- kinematics ---------------------------------------------------------------------------------
    def residual(self, q: np.ndarray) -> np.ndarray:
        """The closure residuals (nc,) in m: kept rows of ``R1^T (p1 - p2)``, per closure in file order."""
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self._residual_from_data()

    def _residual_from_data(self) -> np.ndarray:
        out = []
        for i1, i2 in self._frames:
            m1, m2 = self.data.oMf[i1], self.data.oMf[i2]
            out.append(m1.rotation.T @ (m1.translation - m2.translation))
        return self.selection @ np.concatenate(out)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The constraint Jacobian (nc, nv): Pinocchio's ``getConstraintsJacobian`` with the kept rows."""
        import pinocchio as pin

        q = np.asarray(q, dtype=float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        for cm, cd in zip(self.constraint_models, self.constraint_datas):
            cm.calc(self.model, self.data, cd)
        full = pin.getConstraintsJacobian(self.model, self.data, self.constraint_models, self.constraint_datas)
        return self.selection @ full

    def drift(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """gamma (nc,): the constraint acceleration at zero joint acceleration, so ``Jc*qdd + gamma = 0``.

        ``gamma = R1^T (a1 - a2)`` with a1, a2 the classical accelerations (m/s^2, world) of the two
        frames' origins at qdd = 0; exact when (q, v) meet the closure (then the terms of the
        rotating frame1 vanish).
        """
        import pinocchio as pin

        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float), np.asarray(v, dtype=float),
                              np.zeros(self.model.nv))
        pin.updateFramePlacements(self.model, self.data)
        out = []
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i1, i2 in self._frames:
            a1 = pin.getFrameClassicalAcceleration(self.model, self.data, i1, world).linear
            a2 = pin.getFrameClassicalAcceleration(self.model, self.data, i2, world).linear
            out.append(self.data.oMf[i1].rotation.T @ (a1 - a2))
        return self.selection @ np.concatenate(out)

    def _split(self, independent: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        key = tuple(independent)
        cached = self._splits.get(key)
        if cached is not None:
            return cached
        ind = v_index(self.model, independent)
        dep = np.setdiff1d(np.arange(self.model.nv), ind)
        if len(dep) != self.nc:
            raise ModelError(f"{len(independent)} independent coordinates and {self.nc} closure rows do not leave a "
                             f"square system for the {len(dep)} other coordinates of a {self.model.nv}-dof tree")
        self._splits[key] = (ind, dep)
        return ind, dep

    def solve_positions(self, q_guess: np.ndarray, independent: Sequence[str], *, k: int | None = None,
                        max_iter: int = 50) -> np.ndarray:
        """Close the loops: Newton on the dependent coordinates, the independent ones held at q_guess's values.

        Raises:
            ClosureError: the residual does not fall below POSITION_TOL (the loop cannot be closed
                there, e.g. an actuator too short or too long for the pose) or the Jacobian turns singular.
        """
        import pinocchio as pin

        ind, dep = self._split(independent)
        q = np.array(q_guess, dtype=float)
        res = self.residual(q)
        for _ in range(max_iter):
            if np.max(np.abs(res)) <= POSITION_TOL:
                return self._unwrap(q, dep)
            jd = self.jacobian(q)[:, dep]
            if _rcond(jd) < SINGULAR_RCOND:
                break
            # residual r = R1^T (p1 - p2); its Jacobian is Jc up to terms that vanish with r
            step = np.zeros(self.model.nv)
            step[dep] = -np.linalg.solve(jd, res)
            q = pin.integrate(self.model, q, step)
            res = self.residual(q)
        if np.max(np.abs(res)) <= POSITION_TOL:
            return self._unwrap(q, dep)
        worst = int(np.argmax(np.abs(res)))
        closure = self._row_closure(worst)
        where = f" at k = {k}" if k is not None else ""
        raise ClosureError(f"loop closure {closure!r} cannot be met{where}: residual {np.max(np.abs(res)):.3g} m "
                           "after Newton (the pose is out of the loop's reach)", k=k, closure=closure,
                           residual=float(np.max(np.abs(res))))

    def _unwrap(self, q: np.ndarray, dep: np.ndarray) -> np.ndarray:
        """Dependent revolute angles shifted by whole turns to the turn nearest the middle of their travel
        (the same pose; Newton may land a turn or more away after a large step)."""
        for iv in dep:
            joint = self._joint_of_v[int(iv)]
            if joint is None:
                continue
            iq, mid = joint
            q[iq] -= 2.0 * np.pi * np.round((q[iq] - mid) / (2.0 * np.pi))
        return q

    def _row_closure(self, row: int) -> str:
        r = 0
        for c in self.closures:
            r += c.size
            if row < r:
                return c.name
        return self.closures[-1].name

    def complete_velocities(self, q: np.ndarray, v: np.ndarray, independent: Sequence[str]) -> np.ndarray:
        """v with its dependent entries from ``Jc v = 0`` (the independent entries of ``v`` are kept)."""
        ind, dep = self._split(independent)
        jc = self.jacobian(q)
        out = np.array(v, dtype=float)
        out[dep] = -np.linalg.solve(jc[:, dep], jc[:, ind] @ out[ind])
        return out

    def complete_accelerations(self, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                               independent: Sequence[str]) -> np.ndarray:
        """a with its dependent entries from ``Jc a + gamma(q, v) = 0`` (exact; v must meet the closure)."""
        ind, dep = self._split(independent)
        jc = self.jacobian(q)
        gamma = self.drift(q, v)
        out = np.array(a, dtype=float)
        out[dep] = -np.linalg.solve(jc[:, dep], jc[:, ind] @ out[ind] + gamma)
        return out

    def complete_rates(self, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                       independent: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """(v, a) with their dependent entries from ``Jc v = 0`` and ``Jc a + gamma = 0`` (one Jacobian)."""
        ind, dep = self._split(independent)
        jc = self.jacobian(q)
        jd = jc[:, dep]
        v_out = np.array(v, dtype=float)
        v_out[dep] = -np.linalg.solve(jd, jc[:, ind] @ v_out[ind])
        a_out = np.array(a, dtype=float)
        a_out[dep] = -np.linalg.solve(jd, jc[:, ind] @ a_out[ind] + self.drift(q, v_out))
        return v_out, a_out

    def actuation_map(self, q: np.ndarray, independent: Sequence[str], actuated: Sequence[str]) -> np.ndarray:
        """d(actuated coordinates)/d(independent coordinates) at a closed pose, (n_act, n_ind).

        Singular at a dead point: there the actuators cannot move (or hold) the independent coordinates.
        """
        ind, dep = self._split(independent)
        act = v_index(self.model, actuated)
        jc = self.jacobian(q)
        dq = np.zeros((self.model.nv, len(ind)))
        dq[ind] = np.eye(len(ind))
        dq[dep] = -np.linalg.solve(jc[:, dep], jc[:, ind])
        return dq[act]


def rcond_stack(a: np.ndarray) -> np.ndarray:
    """Reciprocal 2-norm condition numbers (N,) of a stack of matrices (N, r, c): smallest / largest
    singular value of each, as :func:`_rcond` (0 for a zero or non-finite one). Compared with
    :data:`SINGULAR_RCOND` by the constrained dynamics here and by the ``lagrange`` closed loops."""
    finite = np.isfinite(a).all(axis=(1, 2))
    if not finite.all():
        out = np.zeros(len(a))
        if finite.any():
            out[finite] = rcond_stack(a[finite])
        return out
    s = np.linalg.svd(a, compute_uv=False)
    top = s[:, 0]
    return np.divide(s[:, -1], top, out=np.zeros(len(a)), where=top > 0)


def regular_stack(a: np.ndarray, threshold: float = SINGULAR_RCOND) -> tuple[np.ndarray, np.ndarray]:
    """Which of a stack of square matrices (N, m, m) are regular, ``1/cond_2 >= threshold``, decided exactly,
    from a cheaper estimate than their singular values where it suffices.

    The estimate is the Frobenius condition number's reciprocal, ``r_F = 1 / (||A||_F ||A^-1||_F)`` (one
    batched inverse, a few times cheaper than a batched SVD): since ``||X||_2 <= ||X||_F <= sqrt(m) ||X||_2``,
    ``r_2 / m <= r_F <= r_2`` for the reciprocal 2-norm condition r_2 (:func:`rcond_stack`). Where r_F
    alone cannot tell the side of ``threshold`` (``threshold / (2m) <= r_F < 2 * threshold``: the bound's
    factor m and a factor 2 for the inverse's own round-off), where the inverse is not finite, or when a
    matrix of the stack is exactly singular (no inverse at all), r_2 is computed by SVD for those.

    Returns:
        ``rcond`` (N,): r_F, or r_2 where it was computed (0 for a non-finite matrix), a lower estimate of
        r_2 within a factor m; ``regular`` (N,) bool: ``r_2 >= threshold``, the same verdicts as
        ``rcond_stack(a) >= threshold``.
    """
    a = np.asarray(a, dtype=float)
    n, m = len(a), a.shape[-1]
    rcond = np.zeros(n)
    finite = np.isfinite(a).all(axis=(1, 2))
    try:
        inverse = np.linalg.inv(a[finite])
    except np.linalg.LinAlgError:  # an exactly singular matrix in the stack: no inverse for any of them
        rcond[finite] = rcond_stack(a[finite])
        return rcond, rcond >= threshold
    product = np.linalg.norm(a[finite], axis=(1, 2)) * np.linalg.norm(inverse, axis=(1, 2))
    estimate = np.divide(1.0, product, out=np.zeros(len(product)), where=np.isfinite(product) & (product > 0))
    undecided = ~np.isfinite(product) | ((estimate >= threshold / (2 * m)) & (estimate < 2 * threshold))
    rows = np.flatnonzero(finite)
    rcond[rows] = estimate
    if undecided.any():
        rcond[rows[undecided]] = rcond_stack(a[rows[undecided]])
    regular = np.zeros(n, dtype=bool)
    regular[rows] = np.where(undecided, rcond[rows] >= threshold, estimate >= threshold)
    return rcond, regular


def _rcond(a: np.ndarray) -> float:
    """Reciprocal 2-norm condition number (0 for a singular or non-finite matrix)."""
    if not np.all(np.isfinite(a)):
        return 0.0
    s = np.linalg.svd(a, compute_uv=False)
    return float(s[-1] / s[0]) if s[0] > 0 else 0.0


# -- along a trajectory ------------------------------------------------------------------------------

def q_index(model: Any, joint_names: Sequence[str]) -> np.ndarray:
    """Configuration indices (into q) of one-coordinate joints given by name (ModelError otherwise)."""
    out = []
    for name in joint_names:
        if not model.existJointName(name):
            raise ModelError(f"no joint {name!r} in the model", element=name)
        joint = model.joints[model.getJointId(name)]
        if joint.nq != 1 or joint.nv != 1:
            raise ModelError(f"joint {name!r} is not a one-coordinate joint (nq = {joint.nq})", element=name)
        out.append(joint.idx_q)
    return np.asarray(out, dtype=int)


def initial_guess(model: Any) -> np.ndarray:
    """A start for Newton: the middle of each one-coordinate joint's travel where it is finite, else the
    neutral value (a continuous joint's (cos, sin) stays at the neutral (1, 0): Pinocchio gives those two
    entries limits of +-1.01, whose middle (0, 0) is no angle at all)."""
    import pinocchio as pin

    q = np.array(pin.neutral(model), dtype=float)
    lo, hi = np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float)
    finite = np.isfinite(lo) & np.isfinite(hi) & (hi - lo < 1e10)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        i = int(jm.idx_q)
        if jm.nq == 1 and finite[i]:
            q[i] = 0.5 * (lo[i] + hi[i])
    return q


def close_trajectory(loop: LoopKinematics, independent: Sequence[str], q_ind: np.ndarray, v_ind: np.ndarray,
                     a_ind: np.ndarray, *, k: np.ndarray | None = None,
                     guess: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every tree coordinate along a trajectory given by its independent coordinates.

    Positions by Newton (each sample started from the previous sample's solution, the first from
    ``guess`` or :func:`initial_guess`), velocities from ``Jc v = 0``, accelerations from
    ``Jc a + gamma = 0``: the dependent rates are exact for the given independent rates.

    Args:
        independent: joint names of the independent coordinates (one-coordinate joints).
        q_ind, v_ind, a_ind: (N, n_ind) their positions, velocities, accelerations (SI).
        k: sample indices, for error messages.

    Returns:
        q (N, nq), v (N, nv), a (N, nv) in Pinocchio's joint order.

    Raises:
        ClosureError: a sample where the loops cannot be closed.
    """
    model = loop.model
    iq = q_index(model, independent)
    iv = v_index(model, independent)
    q_ind, v_ind, a_ind = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q_ind, v_ind, a_ind))
    n = len(q_ind)
    ks = np.arange(n) if k is None else np.asarray(k)
    q = np.empty((n, model.nq))
    v = np.zeros((n, model.nv))
    a = np.zeros((n, model.nv))
    current = initial_guess(model) if guess is None else np.array(guess, dtype=float)
    for i in range(n):
        current = current.copy()
        current[iq] = q_ind[i]
        current = loop.solve_positions(current, independent, k=int(ks[i]))
        q[i] = current
        vi = np.zeros(model.nv)
        vi[iv] = v_ind[i]
        ai = np.zeros(model.nv)
        ai[iv] = a_ind[i]
        v[i], a[i] = loop.complete_rates(current, vi, ai, independent)
    return q, v, a


def check_limits(model: Any, q: np.ndarray, k: np.ndarray | None = None) -> None:
    """Raise TrajectoryError naming the first joint and sample outside the URDF's position limits."""
    lo, hi = np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float)
    q = np.atleast_2d(q)
    bad = (q < lo - 1e-12) | (q > hi + 1e-12)
    if not bad.any():
        return
    i, j = (int(x) for x in np.argwhere(bad)[0])
    kk = int(k[i]) if k is not None else i
    name = next(str(model.names[jj]) for jj in range(1, model.njoints)
                if model.joints[jj].idx_q <= j < model.joints[jj].idx_q + model.joints[jj].nq)
    raise TrajectoryError(f"joint {name} leaves its travel at k = {kk}: {q[i, j]:.6g} outside "
                          f"[{lo[j]:.6g}, {hi[j]:.6g}] (URDF limits)", k=kk, joint=name, value=float(q[i, j]))
