"""The paper's absolute link angles phi and Pinocchio's relative joint angles q, for planar serial arms.

Conventions (plane x-y, all axes along +z, angles in rad, counter-clockwise positive):

* absolute ``phi_i`` = angle of link i against the world x-axis (the paper's phi1, phi2);
* relative ``q_i`` = angle of link i against link i-1 (Pinocchio's joint coordinate),
  ``q = T @ phi`` with ``T`` the lower bidiagonal matrix of ones and minus ones
  (``q1 = phi1``, ``q2 = phi2 - phi1``, ...). Velocities and accelerations map the same way.

Generalized forces map by virtual work: ``Q_phi . dphi = tau_q . dq`` for every ``dphi`` gives
``Q_phi = T.T @ tau_q`` and ``tau_q = inv(T).T @ Q_phi``. For the 2R arm:
``Q_phi1 = tau1 - tau2`` (the moment about A balancing link 1 alone, which is the paper's M1),
``Q_phi2 = tau2`` (the paper's M2), and back ``tau1 = Q_phi1 + Q_phi2``, ``tau2 = Q_phi2``.
"""

from __future__ import annotations

import numpy as np


def t_matrix(n: int) -> np.ndarray:
    """``T = dq/dphi`` for an n-link planar chain: identity minus the first sub-diagonal."""
    return np.eye(n) - np.eye(n, k=-1)


def absolute_to_relative(phi: np.ndarray) -> np.ndarray:
    """Angles (or speeds, accelerations) ``(..., n)`` absolute -> relative: ``q = T phi``."""
    phi = np.asarray(phi, dtype=float)
    q = phi.copy()
    q[..., 1:] -= phi[..., :-1]
    return q


def relative_to_absolute(q: np.ndarray) -> np.ndarray:
    """Angles (or speeds, accelerations) ``(..., n)`` relative -> absolute: ``phi = cumsum(q)``."""
    return np.cumsum(np.asarray(q, dtype=float), axis=-1)


def forces_relative_to_absolute(tau: np.ndarray) -> np.ndarray:
    """Generalized forces ``(..., n)`` conjugate to q -> conjugate to phi: ``Q = T.T tau`` (N*m)."""
    tau = np.asarray(tau, dtype=float)
    out = tau.copy()
    out[..., :-1] -= tau[..., 1:]
    return out


def forces_absolute_to_relative(Q: np.ndarray) -> np.ndarray:
    """Generalized forces ``(..., n)`` conjugate to phi -> conjugate to q: ``tau = inv(T).T Q`` (N*m).

    ``inv(T)`` is the lower triangle of ones, so ``tau_i = sum_{j >= i} Q_j`` (a reversed cumsum).
    """
    Q = np.asarray(Q, dtype=float)
    return np.flip(np.cumsum(np.flip(Q, axis=-1), axis=-1), axis=-1)
