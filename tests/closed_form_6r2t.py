"""The 6R2T arm in closed form, written here from docs/paper-6r2t.md (no Pinocchio, no dynval code).

The spec's table; sympy positions, Jacobians and second derivatives of every body in the independent
absolute angles (phi1, phi2), from the points A, B, C, D, E, F, G; and the actuator forces F3, F4 by the
principle of virtual work. Used by the 6R2T tests of the constraint and lagrange references.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

# --- the spec's table (docs/paper-6r2t.md), written out ------------------------------------------------
G = (2.0, 0.0)
AD, AE, AB, BF, BC = 3.0, 4.0, 6.0, 1.5, 5.0
BODIES = {  # name: (mass kg, centre of mass in the body frame m, izz kg*m^2 {literal, uniform})
    "link1": (18.0, 3.0, {"literal": 9.0, "uniform": 54.0}),
    "link2": (15.0, 2.5, {"literal": 6.25, "uniform": 31.25}),
    "cylinder3": (4.0, 0.5, {"literal": 0.4, "uniform": 0.4}),
    "rod3": (2.0, -0.6, {"literal": 0.2, "uniform": 0.2}),  # 0.6 behind the tip (the rod frame's origin)
    "cylinder4": (4.0, 0.5, {"literal": 0.4, "uniform": 0.4}),
    "rod4": (2.0, -0.6, {"literal": 0.2, "uniform": 0.2}),
}

# --- the arm's closed form, from the points (independent of Pinocchio and of dynval's closure code) ------

def closed_form(model: str):
    """Lambdified positions, Jacobians and second derivatives of every body of the 6R2T arm in (phi1, phi2)."""
    p1, p2 = sp.symbols("p1 p2")
    e1 = sp.Matrix([sp.cos(p1), sp.sin(p1)])
    e2 = sp.Matrix([sp.cos(p2), sp.sin(p2)])
    g = sp.Matrix(G)
    d, e, b = AD * e1, AE * e1, AB * e1
    f, c = b + BF * e2, b + BC * e2
    d3, d4 = d - g, f - e
    l3, l4 = sp.sqrt(d3.dot(d3)), sp.sqrt(d4.dot(d4))
    u3, u4 = d3 / l3, d4 / l4
    th3, th4 = sp.atan2(d3[1], d3[0]), sp.atan2(d4[1], d4[0])
    bodies = {  # centre of mass, angle
        "link1": (BODIES["link1"][1] * e1, p1),
        "link2": (b + BODIES["link2"][1] * e2, p2),
        "cylinder3": (g + BODIES["cylinder3"][1] * u3, th3),
        "rod3": (d + BODIES["rod3"][1] * u3, th3),
        "cylinder4": (e + BODIES["cylinder4"][1] * u4, th4),
        "rod4": (f + BODIES["rod4"][1] * u4, th4),
    }
    q = sp.Matrix([p1, p2])
    out = {}

    def pack(name, expr):
        expr = sp.Matrix([expr]) if not isinstance(expr, sp.MatrixBase) else expr
        jac = expr.jacobian(q)
        hess = [jac[r, :].jacobian(q) for r in range(expr.shape[0])]
        out[name] = (sp.lambdify((p1, p2), expr, "numpy"), sp.lambdify((p1, p2), jac, "numpy"),
                     [sp.lambdify((p1, p2), h, "numpy") for h in hess])

    for name, (com, angle) in bodies.items():
        pack(name + ":com", com)
        pack(name + ":angle", angle)
    pack("C", c)
    pack("L3", l3)
    pack("L4", l4)
    pack("theta3", th3)
    pack("theta4", th4)
    return out


def evaluate(fun, phi):
    value, jac, hess = fun
    return (np.array([np.asarray(value(*p), float).ravel() for p in phi]),
            np.array([np.asarray(jac(*p), float) for p in phi]),
            np.array([[np.asarray(h(*p), float) for h in hess] for p in phi]))


def rates(fun, phi, omega, eps):
    """value, velocity, acceleration of one closed-form expression along (phi, omega, eps)."""
    value, jac, hess = evaluate(fun, phi)
    vel = np.einsum("nij,nj->ni", jac, omega)
    acc = np.einsum("nij,nj->ni", jac, eps) + np.einsum("nijk,nj,nk->ni", hess, omega, omega)
    return value, vel, acc, jac


def virtual_work_forces(model_label: str, geometry_model, phi, omega, eps, *, gy: float, rt: float):
    """F3, F4 (N) from the principle of virtual work on the closed-form arm (no Pinocchio):

    for each independent virtual displacement dphi_j, F3*dL3 + F4*dL4 + sum_b [(m_b*g - m_b*a_b).dr_b
    - JS_b*alpha_b*dtheta_b] + RT_force.dr_C = 0.
    """
    n = len(phi)
    rhs = np.zeros((n, 2))
    for name, (mass, _, izz) in BODIES.items():
        _, _, acc, jac = rates(geometry_model[name + ":com"], phi, omega, eps)
        _, _, alpha, jac_a = rates(geometry_model[name + ":angle"], phi, omega, eps)
        force = mass * (np.array([0.0, gy])[None] - acc)  # weight + inertia force, N
        rhs += np.einsum("ni,nij->nj", force, jac) - izz[model_label] * alpha[:, :1] * jac_a[:, 0]
    _, _, _, jac_c = rates(geometry_model["C"], phi, omega, eps)
    rhs += np.einsum("i,nij->nj", np.array([0.0, -rt]), jac_c)
    dl = np.stack([evaluate(geometry_model["L3"], phi)[1][:, 0], evaluate(geometry_model["L4"], phi)[1][:, 0]],
                  axis=1)  # (n, actuator, phi_j)
    return np.linalg.solve(np.swapaxes(dl, 1, 2), -rhs[..., None])[..., 0]
