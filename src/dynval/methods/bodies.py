"""Body kinematics of any fixed-base arm, as a method computes it for itself (not a reference).

Method 1 needs, per sample, twice the kinetic energy of the whole machine summed body by body the way
the paper writes it (eq. 6, Appendix step 7),

    2T = sum_b ( m_b * |v_Sb|^2 + omega_b^T * I_Sb * omega_b ),

with v_Sb the velocity of body b's centre of mass S_b (m/s), omega_b its angular velocity (rad/s) and
I_Sb its inertia tensor about S_b (kg*m^2), all from Pinocchio's forward kinematics and velocities
(``data.v[j]``, body b = the rigid body carried by joint j, links welded by fixed joints merged as
Pinocchio merges them). It is *not* the CRBA's 1/2 v^T M v, which is a reference (the two agree to
round-off: a test checks it).

The element of joint i (Method 1's "element i") is joint i's own body; its own inertia is the moment
of inertia of that body about the joint axis through its centre of mass, j_own_i = a_i^T I_Si a_i
(a_i the joint's unit axis) - the paper's JS_i for a planar arm. Its speed is joint i's speed
(``joint`` coordinates). Prismatic joints are not elements (the paper's J* is the inertia of an
element that rotates; a slider would give a reduced *mass* in kg): :func:`rotating_joints` lists the
joints that are.
"""

from __future__ import annotations

import numpy as np


def body_velocities(model, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spatial velocities of every body in its own joint frame, (N, njoints-1, 3) linear and angular.

    ``q`` (N, nq) Pinocchio configurations, ``v`` (N, nv) joint velocities.
    """
    import pinocchio as pin

    data = model.createData()
    n = len(q)
    nb = model.njoints - 1
    lin = np.empty((n, nb, 3))
    ang = np.empty((n, nb, 3))
    for i in range(n):
        pin.forwardKinematics(model, data, q[i], v[i])
        for j in range(1, model.njoints):
            lin[i, j - 1] = data.v[j].linear
            ang[i, j - 1] = data.v[j].angular
    return lin, ang


def twice_kinetic_energy(model, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """2T (J) per sample as the sum over bodies of m*|v_S|^2 + omega^T I_S omega (module docstring)."""
    lin, ang = body_velocities(model, q, v)
    total = np.zeros(len(q))
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        mass = float(inertia.mass)
        lever = np.asarray(inertia.lever, dtype=float)
        i_s = np.asarray(inertia.inertia, dtype=float)
        w = ang[:, j - 1]
        v_s = lin[:, j - 1] + np.cross(w, lever)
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
