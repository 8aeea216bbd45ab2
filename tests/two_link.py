"""The example two-link arm (examples/two_link.urdf) written out by hand for the tests: the textbook Lagrangian of
a planar 2R arm in the x-z plane (angles from the x axis, z up, gravity -z). Nothing here calls dynval."""

import numpy as np

#: the URDF's numbers (kg, m, kg*m^2 about the centre of mass around the joint axes, m/s^2)
M1, M2, L1, LC1, LC2, I1, I2, G = 2.0, 1.5, 0.5, 0.25, 0.2, 0.05, 0.03, 9.81


def terms(q, v, *, coriolis=1.0, m2=M2):
    """M (N, 2, 2), h = C v + g (N, 2); ``coriolis`` scales the term -2 k v1 v2 of joint 1 (0: the classic
    mistake); ``m2`` the forearm's mass."""
    c1, c2, s2, c12 = np.cos(q[:, 0]), np.cos(q[:, 1]), np.sin(q[:, 1]), np.cos(q[:, 0] + q[:, 1])
    m11 = M1 * LC1**2 + I1 + m2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * c2) + I2
    m12 = m2 * (LC2**2 + L1 * LC2 * c2) + I2
    m22 = np.full_like(m11, m2 * LC2**2 + I2)
    k = m2 * L1 * LC2 * s2
    h1 = -k * (coriolis * 2 * v[:, 0] * v[:, 1] + v[:, 1]**2) + (M1 * LC1 + m2 * L1) * G * c1 + m2 * LC2 * G * c12
    h2 = k * v[:, 0]**2 + m2 * LC2 * G * c12
    return np.stack([np.stack([m11, m12], 1), np.stack([m12, m22], 1)], 1), np.stack([h1, h2], 1)


def inverse_dynamics(q, v, a, **options):
    M, h = terms(q, v, **options)
    return np.einsum("nij,nj->ni", M, a) + h
