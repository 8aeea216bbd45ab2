"""Body kinematics of any fixed-base arm, as a method computes it for itself (not a reference).

Method 1 needs, per sample, twice the kinetic energy of the whole machine summed body by body the way
the paper writes it (eq. 6, Appendix step 7),

    2T = sum_b ( m_b * |v_Sb|^2 + omega_b^T * I_Sb * omega_b ),

with v_Sb the velocity of body b's centre of mass S_b (m/s), omega_b its angular velocity (rad/s) and
I_Sb its inertia tensor about S_b (kg*m^2), from the forward kinematics and velocities of Pinocchio's
model (body b = the rigid body carried by joint j, links welded by fixed joints merged as Pinocchio
merges them). It is *not* the CRBA's 1/2 v^T M v, which is a reference (the two agree to round-off:
a test checks it).

The kinematics (:func:`forward`) is Pinocchio's forward-kinematics recursion written on arrays of
samples (one numpy step per joint, none per sample), with Pinocchio's conventions: joint j's
placement in its parent ``liMi = jointPlacements[j] * M_j(q_j)``, world placement
``oMi = oMi[parent] * liMi``, and the spatial velocity and acceleration of body j in its own joint
frame ``v_j = liMi^-1 . v_parent + S_j qd_j``, ``a_j = liMi^-1 . a_parent + S_j qdd_j + v_j x (S_j qd_j)``
(what ``pin.forwardKinematics`` leaves in ``data.oMi``, ``data.v``, ``data.a``; the same numbers to
round-off). It covers the one-coordinate joints of fixed-base arms: revolute and continuous (the
rotation ``R = c (I - a a^T) + s [a]x + a a^T`` about the unit axis a, from q or from the continuous
joint's (cos, sin) pair) and prismatic (the displacement ``x a``), in any axis direction. A model with
any other joint is computed sample by sample with ``pin.forwardKinematics`` (:func:`_forward_loop`).

The element of joint i (Method 1's "element i") is joint i's own body; its own inertia is the moment
of inertia of that body about the joint axis through its centre of mass, j_own_i = a_i^T I_Si a_i
(a_i the joint's unit axis) - the paper's JS_i for a planar arm. Its speed is joint i's speed
(``joint`` coordinates). Prismatic joints are not elements (the paper's J* is the inertia of an
element that rotates; a slider would give a reduced *mass* in kg): :func:`rotating_joints` lists the
joints that are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..blocks import BLOCK, blocks

#: Pinocchio joint models :func:`forward` computes on arrays, by family (``shortname()``).
REVOLUTE = frozenset({"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"})
CONTINUOUS = frozenset({"JointModelRUBX", "JointModelRUBY", "JointModelRUBZ",
                        "JointModelRevoluteUnboundedUnaligned"})
PRISMATIC = frozenset({"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"})


@dataclass(frozen=True)
class Kinematics:
    """Forward kinematics of every body j = 1..njoints-1 (index j - 1) on N samples.

    Attributes:
        rotation: (N, nb, 3, 3) world rotation of joint j's frame (``data.oMi[j].rotation``).
        position: (N, nb, 3) world origin of joint j's frame, m (``data.oMi[j].translation``).
        linear, angular: (N, nb, 3) body j's spatial velocity in its own frame, m/s and rad/s
            (``data.v[j]``).
        acc_linear, acc_angular: (N, nb, 3) its spatial acceleration in its own frame, m/s^2 and rad/s^2
            (``data.a[j]``); None when no accelerations were given.
    """

    rotation: np.ndarray
    position: np.ndarray
    linear: np.ndarray
    angular: np.ndarray
    acc_linear: np.ndarray | None = None
    acc_angular: np.ndarray | None = None


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for (N, 3) stacks (or a (3,) vector), as np.cross computes it, without its axis handling."""
    a, b = np.broadcast_arrays(a, b)
    out = np.empty(a.shape)
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _families(model) -> list[str] | None:
    """The family (``revolute``, ``continuous``, ``prismatic``) of every joint, or None if one is another."""
    out = []
    for j in range(1, model.njoints):
        name = model.joints[j].shortname()
        family = ("revolute" if name in REVOLUTE else "continuous" if name in CONTINUOUS
                  else "prismatic" if name in PRISMATIC else None)
        if family is None:
            return None
        out.append(family)
    return out


def forward(model, q: np.ndarray, v: np.ndarray, a: np.ndarray | None = None, *, world: bool = True) -> Kinematics:
    """Forward kinematics, velocities and (with ``a``) accelerations of every body on the samples.

    ``q`` (N, nq) Pinocchio configurations, ``v``, ``a`` (N, nv) joint velocities and accelerations (SI).
    ``world=False``: without the world placements (``rotation``, ``position`` None; velocities need only
    the joints' placements in their parents). Long inputs are computed on cache-sized blocks
    (:mod:`dynval.blocks`).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    v = np.atleast_2d(np.asarray(v, dtype=float))
    a = None if a is None else np.atleast_2d(np.asarray(a, dtype=float))
    families = _families(model)
    if families is None:
        return _forward_loop(model, q, v, a)
    if len(q) <= BLOCK:
        return _forward_arrays(model, families, q, v, a, world=world)
    parts = [_forward_arrays(model, families, q[sl], v[sl], None if a is None else a[sl], world=world)
             for sl in blocks(len(q))]
    return Kinematics(*(None if getattr(parts[0], f) is None else np.concatenate([getattr(p, f) for p in parts])
                        for f in Kinematics.__dataclass_fields__))


class _Joint:
    """Joint j's placement in its parent, liMi = jointPlacements[j] * M_j(q), on N samples.

    The rotation's entries ``R_ab = c A_ab + s B_ab + C_ab`` (revolute, continuous; A, B, C constant
    3x3) or ``C_ab`` (prismatic) are kept one by one, each an (N,) array or a constant where A_ab and
    B_ab vanish (most entries for a joint along a frame axis); p is the origin (N, 3), m.
    """

    def __init__(self, model, j: int, family: str, axis: np.ndarray, q: np.ndarray) -> None:
        place, jm = model.jointPlacements[j], model.joints[j]
        r0 = np.asarray(place.rotation, dtype=float)
        p0 = np.asarray(place.translation, dtype=float)
        self.n = len(q)
        if family == "prismatic":
            self.p = p0 + q[:, jm.idx_q, None] * (r0 @ axis)
            self.entries = [[float(r0[a, b]) for b in range(3)] for a in range(3)]
            return
        if family == "continuous":
            c, s = q[:, jm.idx_q], q[:, jm.idx_q + 1]
        else:
            c, s = np.cos(q[:, jm.idx_q]), np.sin(q[:, jm.idx_q])
        aa = np.outer(axis, axis)
        A, B, C = r0 @ (np.eye(3) - aa), r0 @ _skew(axis), r0 @ aa
        self.p = np.broadcast_to(p0, (self.n, 3))
        self.entries = [[c * A[a, b] + s * B[a, b] + C[a, b] if A[a, b] or B[a, b] else float(C[a, b])
                         for b in range(3)] for a in range(3)]

    def rotation(self) -> np.ndarray:
        """R (N, 3, 3)."""
        out = np.empty((self.n, 3, 3))
        for a in range(3):
            for b in range(3):
                out[:, a, b] = self.entries[a][b]
        return out

    def _column_dot(self, k: int, columns) -> np.ndarray | float:
        """sum_j columns(j) * R_jk in j order, the exact zeros of R skipped."""
        acc = None
        for j in range(3):
            r = self.entries[j][k]
            if isinstance(r, float) and r == 0.0:
                continue
            term = columns(j) * r
            acc = term if acc is None else acc + term
        return 0.0 if acc is None else acc

    def rotate_t(self, x: np.ndarray) -> np.ndarray:
        """R^T x for x (N, 3): (R^T x)_k = sum_j R_jk x_j."""
        out = np.empty_like(x)
        for k in range(3):
            out[:, k] = self._column_dot(k, lambda j: x[:, j])
        return out

    def compose(self, rot: np.ndarray, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """oMi = oMparent * liMi from the parent's world rotation (N, 3, 3) and origin (N, 3):
        ``R_ik = sum_j Rp_ij R_jk``, ``p = pp + sum_j Rp_:j p_j`` (the sums in j order)."""
        out = np.empty_like(rot)
        for i in range(3):
            for k in range(3):
                out[:, i, k] = self._column_dot(k, lambda j: rot[:, i, j])
        moved = rot[:, :, 0] * self.p[:, 0, None] + rot[:, :, 1] * self.p[:, 1, None]
        return out, pos + (moved + rot[:, :, 2] * self.p[:, 2, None])

    def act_inv(self, lin: np.ndarray, ang: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """liMi^-1 . (lin, ang): a spatial motion of the parent's frame in this joint's frame."""
        return self.rotate_t(lin - _cross(self.p, ang)), self.rotate_t(ang)


def _forward_arrays(model, families: list[str], q: np.ndarray, v: np.ndarray, a: np.ndarray | None, *,
                    world: bool) -> Kinematics:
    n, nb = len(q), model.njoints - 1
    axes = joint_axes(model)
    rot = np.empty((n, nb, 3, 3)) if world else None
    pos = np.empty((n, nb, 3)) if world else None
    lin = np.empty((n, nb, 3))
    ang = np.empty((n, nb, 3))
    alin = np.empty((n, nb, 3)) if a is not None else None
    aang = np.empty((n, nb, 3)) if a is not None else None
    zero = np.zeros((n, 3))
    for j in range(1, model.njoints):
        b, parent, jm, family = j - 1, int(model.parents[j]) - 1, model.joints[j], families[j - 1]
        joint = _Joint(model, j, family, axes[j], q)
        axis = axes[j]
        if world:
            if parent < 0:
                rot[:, b], pos[:, b] = joint.rotation(), joint.p
            else:
                rot[:, b], pos[:, b] = joint.compose(rot[:, parent], pos[:, parent])
        v_l, w_l = (zero, zero) if parent < 0 else joint.act_inv(lin[:, parent], ang[:, parent])
        joint_v = v[:, jm.idx_v, None] * axis  # S qd: angular (revolute) or linear (prismatic), local frame
        if family == "prismatic":
            lin[:, b], ang[:, b] = v_l + joint_v, w_l
        else:
            lin[:, b], ang[:, b] = v_l, w_l + joint_v
        if a is None:
            continue
        al, aw = (zero, zero) if parent < 0 else joint.act_inv(alin[:, parent], aang[:, parent])
        joint_a = a[:, jm.idx_v, None] * axis
        # + v_j x (S qd): the spatial cross product (w x u_lin + v x u_ang, w x u_ang) with u = S qd
        if family == "prismatic":
            alin[:, b] = al + joint_a + _cross(ang[:, b], joint_v)
            aang[:, b] = aw
        else:
            alin[:, b] = al + _cross(lin[:, b], joint_v)
            aang[:, b] = aw + joint_a + _cross(ang[:, b], joint_v)
    return Kinematics(rot, pos, lin, ang, alin, aang)


def _forward_loop(model, q: np.ndarray, v: np.ndarray, a: np.ndarray | None) -> Kinematics:
    """:func:`forward` sample by sample with ``pin.forwardKinematics`` (models with joints other than
    the one-coordinate revolute, continuous and prismatic ones)."""
    import pinocchio as pin

    data = model.createData()
    n, nb = len(q), model.njoints - 1
    out = {name: np.empty((n, nb, 3)) for name in ("position", "linear", "angular")}
    rot = np.empty((n, nb, 3, 3))
    acc = {name: np.empty((n, nb, 3)) for name in ("acc_linear", "acc_angular")} if a is not None else {}
    for i in range(n):
        if a is None:
            pin.forwardKinematics(model, data, q[i], v[i])
        else:
            pin.forwardKinematics(model, data, q[i], v[i], a[i])
        for j in range(1, model.njoints):
            rot[i, j - 1] = data.oMi[j].rotation
            out["position"][i, j - 1] = data.oMi[j].translation
            out["linear"][i, j - 1] = data.v[j].linear
            out["angular"][i, j - 1] = data.v[j].angular
            if a is not None:
                acc["acc_linear"][i, j - 1] = data.a[j].linear
                acc["acc_angular"][i, j - 1] = data.a[j].angular
    return Kinematics(rotation=rot, **out, **acc)


def body_velocities(model, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spatial velocities of every body in its own joint frame, (N, njoints-1, 3) linear and angular.

    ``q`` (N, nq) Pinocchio configurations, ``v`` (N, nv) joint velocities.
    """
    kin = forward(model, q, v, world=False)
    return kin.linear, kin.angular


def twice_kinetic_energy(model, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """2T (J) per sample as the sum over bodies of m*|v_S|^2 + omega^T I_S omega (module docstring)."""
    lin, ang = body_velocities(model, q, v)
    total = np.zeros(len(lin))
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        mass = float(inertia.mass)
        lever = np.asarray(inertia.lever, dtype=float)
        i_s = np.asarray(inertia.inertia, dtype=float)
        w = ang[:, j - 1]
        v_s = lin[:, j - 1] + _cross(w, lever)
        total += mass * np.einsum("ni,ni->n", v_s, v_s) + np.einsum("ni,ij,nj->n", w, i_s, w)
    return total


def joint_axes(model) -> dict[int, np.ndarray]:
    """Joint id -> unit axis (local frame) of every one-degree-of-freedom joint (angular for revolute,
    linear for prismatic), from the joint's motion subspace."""
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    out = {}
    for j in range(1, model.njoints):
        if model.joints[j].nv != 1:
            continue
        s = np.asarray(data.joints[j].S, dtype=float).reshape(6, -1)[:, 0]
        out[j] = s[3:] / np.linalg.norm(s[3:]) if np.linalg.norm(s[3:]) > 0 else s[:3] / np.linalg.norm(s[:3])
    return out


def rotating_joints(model) -> list[tuple[int, int]]:
    """(joint id, v index) of the joints whose element rotates (revolute and continuous), v order."""
    import pinocchio as pin

    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    out = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nv != 1:
            continue
        s = np.asarray(data.joints[j].S, dtype=float).reshape(6, -1)[:, 0]
        if np.linalg.norm(s[3:]) > 0:
            out.append((j, int(jm.idx_v)))
    return sorted(out, key=lambda x: x[1])


def own_inertias(model, joints: list[tuple[int, int]]) -> np.ndarray:
    """j_own_i = a_i^T I_Si a_i (kg*m^2) for each (joint id, v index) in ``joints`` (module docstring)."""
    axes = joint_axes(model)
    out = np.empty(len(joints))
    for n, (j, _) in enumerate(joints):
        a = axes[j]
        out[n] = float(a @ np.asarray(model.inertias[j].inertia, dtype=float) @ a)
    return out
