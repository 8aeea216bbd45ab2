"""An independent closed-form model of a planar 2R arm, written for the tests only.

Textbook Lagrangian dynamics in relative coordinates q = (q1, q2): link lengths l1, l2, centres of mass
a1 (from A), a2 (from B) on the link axes, masses m1, m2, centroidal inertias I1, I2 (about z), gravity
g0 >= 0 along -y, a force (0, -rt) at the tip C. Nothing here calls dynval.
"""

import numpy as np


def tau_closed_form(q, qd, qdd, *, l1, l2, a1, a2, m1, m2, I1, I2, g0, rt):
    q1, q2 = q[:, 0], q[:, 1]
    d1, d2 = qd[:, 0], qd[:, 1]
    dd1, dd2 = qdd[:, 0], qdd[:, 1]
    c2 = np.cos(q2)
    s2 = np.sin(q2)
    M11 = I1 + I2 + m1 * a1**2 + m2 * (l1**2 + a2**2 + 2 * l1 * a2 * c2)
    M12 = I2 + m2 * (a2**2 + l1 * a2 * c2)
    M22 = I2 + m2 * a2**2
    h = m2 * l1 * a2 * s2
    cq1 = -h * (2 * d1 * d2 + d2**2)
    cq2 = h * d1**2
    g1 = g0 * ((m1 * a1 + m2 * l1) * np.cos(q1) + m2 * a2 * np.cos(q1 + q2))
    g2 = g0 * m2 * a2 * np.cos(q1 + q2)
    xb = l1 * np.cos(q1)
    xc = xb + l2 * np.cos(q1 + q2)
    t1 = M11 * dd1 + M12 * dd2 + cq1 + g1 + rt * xc
    t2 = M12 * dd1 + M22 * dd2 + cq2 + g2 + rt * (xc - xb)
    return np.stack([t1, t2], axis=1)


def paper_parameters(model):
    """The paper's table, from its own formulas: 3 kg/m, mid-link centres, JS = m*L/12 (printed) or m*L^2/12."""
    l1, l2 = 6.0, 5.0
    m1, m2 = 3.0 * l1, 3.0 * l2
    if model == "literal":
        I1, I2 = m1 * l1 / 12.0, m2 * l2 / 12.0
    else:
        I1, I2 = m1 * l1**2 / 12.0, m2 * l2**2 / 12.0
    return dict(l1=l1, l2=l2, a1=l1 / 2, a2=l2 / 2, m1=m1, m2=m2, I1=I1, I2=I2)
