"""Batched rigid-body quantities over many samples, without a Python loop per sample.

Everything here is built on Pinocchio's ``rneaInParallel`` (RNEA over column-stacked samples in C++),
using three identities of inverse dynamics tau = RNEA_g(q, v, a) = M(q) a + C(q, v) v + g(q):

* mass-matrix products: with gravity off, RNEA_0(q, 0, x) = M(q) x, so T = 1/2 v . RNEA_0(q, 0, v)
  (kinetic energy, J) and column j of M(q) is RNEA_0(q, 0, e_j);
* a constant world force F (N) at the origin of a frame: its generalized force is J(q)^T F, and the
  torque that balances it, -J(q)^T F, is exactly the static torque that holds a point mass of 1 kg at
  that point under a "gravity" F (m/s^2) in a model with every other inertia zero:
  tau_load(q) = RNEA_load(q, 0, 0).

Arrays are (N, nq) / (N, nv) in and out (samples along the first axis, Pinocchio's joint order);
units SI (N*m for revolute joints, N for prismatic ones).
"""

from __future__ import annotations

import numpy as np


def _pool(model):
    import pinocchio as pin

    return pin.ModelPool(model, 1)


def rnea_batch(model, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, threads: int = 1) -> np.ndarray:
    """RNEA on every sample (N, nv), gravity as set in ``model``."""
    import pinocchio as pin

    q = np.asfortranarray(np.asarray(q, dtype=float).T)
    v = np.asfortranarray(np.asarray(v, dtype=float).T)
    a = np.asfortranarray(np.asarray(a, dtype=float).T)
    if q.shape[1] == 0:
        return np.zeros((0, model.nv))
    out = pin.rneaInParallel(threads, _pool(model), q, v, a)
    return np.asarray(out).T.copy()


def zero_gravity(model):
    """A copy of ``model`` with gravity off."""
    import pinocchio as pin

    m = pin.Model(model)
    m.gravity = pin.Motion.Zero()
    return m


def load_model(model, frame: str, force: np.ndarray):
    """The point-mass model whose static RNEA is the torque balancing ``force`` (N, world) at ``frame``.

    Every inertia of ``model`` is set to zero except a 1 kg point at the frame's origin on its parent
    joint, and gravity is set to ``force`` (so the "weight" of that point is the load).
    """
    import pinocchio as pin

    m = pin.Model(model)
    fid = m.getFrameId(frame)
    f = m.frames[fid]
    for j in range(m.njoints):
        m.inertias[j] = pin.Inertia.Zero()
    m.inertias[f.parentJoint] = pin.Inertia(1.0, f.placement.translation.copy(), np.zeros((3, 3)))
    m.gravity = pin.Motion(np.asarray(force, dtype=float), np.zeros(3))
    return m


def load_torques(model, q: np.ndarray, *, frame: str, force: np.ndarray) -> np.ndarray:
    """-J(q)^T F per sample (N, nv): the joint torques that balance a world force F at ``frame``."""
    n = len(q)
    lm = load_model(model, frame, force)
    zeros = np.zeros((n, model.nv))
    return rnea_batch(lm, q, zeros, zeros)


def kinetic_energy(model, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """T = 1/2 v^T M(q) v per sample (J), from RNEA_0(q, 0, v) = M(q) v."""
    m0 = zero_gravity(model)
    mv = rnea_batch(m0, q, np.zeros_like(v), v)
    return 0.5 * np.einsum("ij,ij->i", v, mv)


def mass_matrices(model, q: np.ndarray) -> np.ndarray:
    """M(q) per sample, (N, nv, nv), column j from RNEA_0(q, 0, e_j)."""
    m0 = zero_gravity(model)
    n, nv = len(q), model.nv
    out = np.empty((n, nv, nv))
    zeros = np.zeros((n, nv))
    for j in range(nv):
        e = np.zeros((n, nv))
        e[:, j] = 1.0
        out[:, :, j] = rnea_batch(m0, q, zeros, e)
    return out


__all__ = ["rnea_batch", "load_torques", "kinetic_energy", "mass_matrices", "zero_gravity", "load_model"]
