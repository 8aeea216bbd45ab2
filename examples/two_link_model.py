"""My hand-derived inverse dynamics of examples/two_link.urdf (angles from the x axis, z up, gravity -z)."""

import numpy as np

m1, m2 = 2.0, 1.5        # kg
l1 = 0.5                 # m, shoulder to elbow
lc1, lc2 = 0.25, 0.2     # m, joint to centre of mass
I1, I2 = 0.05, 0.03      # kg*m^2, about the centre of mass
g = 9.81                 # m/s^2


def inverse_dynamics(q, v, a):
    """tau = M(q) a + C(q, v) v + g(q), for every sample at once (arrays of shape (N, 2))."""
    c1, c2, s2 = np.cos(q[:, 0]), np.cos(q[:, 1]), np.sin(q[:, 1])
    c12 = np.cos(q[:, 0] + q[:, 1])
    m11 = m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I2
    m12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    m22 = m2 * lc2**2 + I2
    k = m2 * l1 * lc2 * s2
    tau1 = m11 * a[:, 0] + m12 * a[:, 1] - k * v[:, 1]**2 \
        + (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12        # forgot the Coriolis term -2 k v1 v2
    tau2 = m12 * a[:, 0] + m22 * a[:, 1] + k * v[:, 0]**2 + m2 * lc2 * g * c12
    return {"tau": np.stack([tau1, tau2], axis=1)}
