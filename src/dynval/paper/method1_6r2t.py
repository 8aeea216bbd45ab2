"""The paper's Method 1 on the 6R2T arm: four elements (``method1-4``, eqs. 6-14) and six bodies (``method1-6``).

Both reuse Method 1's core (:func:`dynval.methods.method1.method1_core`, the same 12 readings
``DEN-AVG-NUM``); they differ only in how twice the kinetic energy 2T and each element's own
inertia JS_i are summed. The elements are always the paper's four (eqs. 7-14): link 1 (reduced to A,
J_A*(1)), link 2 (to B, J_B*(2)), actuator 3 (to G, J_G*(3)) and actuator 4 (to E, J_E*(4)); their speeds
are the ABSOLUTE angular speeds omega1 = dphi1/dt, omega2 = dphi2/dt, omega3 = dtheta3/dt (the
direction G->D of actuator 3), omega4 = dtheta4/dt (E->F), so the coordinates are ``absolute``.
Velocities are those of the samples the method is fed (the paper's backward differences of phi1,
phi2 and the closure's exact map to the other coordinates, in the paper study).

``method1-4`` (eq. 6 as printed, four moving elements): actuator 3 (cylinder 3 + rod 3) is ONE body of
variable length, with the actuator's total mass m3 = m_cyl + m_rod, its instantaneous centre of mass
S3 (which moves along G->D as L3 changes) and its instantaneous centroidal inertia
JS3(L3) = izz_cyl + izz_rod + m_cyl*d_cyl^2 + m_rod*d_rod^2 (d = distance of each part's centre from
S3); likewise actuator 4. Its term in eq. 6 is JS3*omega3^2 + m3*|v_S3|^2 with v_S3 the true velocity
of S3. By Koenig's theorem the two parts' real kinetic energy exceeds that by exactly the energy of
their relative sliding, 1/2 * mu * dL^2 with the reduced mass mu = m_cyl*m_rod/(m_cyl + m_rod): the
four-element model's 2T misses mu3*dL3^2 + mu4*dL4^2, and that is all it misses.

``method1-6``: 2T summed over the six real bodies (links 1, 2, both cylinders and both rods), each
with its own centre-of-mass velocity and izz; JS_i of actuator i = izz_cyl + izz_rod (the rotational
terms turning at omega_i; constant). It equals the constrained system's kinetic energy 1/2 v^T M v.

Outputs (per variant): ``T`` (J), ``Jred1..4`` (kg*m^2), ``omega1..4`` (omega_i^D, rad/s), ``eps1..4``
(eps_i^D, rad/s^2), coordinates ``absolute``. ``settings`` is not used (Method 1 has no loads).
"""

from __future__ import annotations

import numpy as np

from ..errors import NotApplicableError, TrajectoryError
from ..methods.method1 import VARIANTS, Method1Variant, _why, method1_core
from ..metrics import Series
from .sixr2t import SixR2T, body_states

__all__ = ["VARIANTS", "element_energy", "run_four", "run_six"]

ELEMENT_MODELS = ("four", "six")


def element_energy(robot, samples, *, bodies: str) -> dict[str, np.ndarray]:
    """2T (N,) and the elements' own inertias j_own (N, 4) of the 6R2T arm on the samples.

    ``bodies``: ``four`` (actuators as one variable-length body each) or ``six`` (the real bodies).
    Also returns ``sliding`` (N,): mu3*dL3^2 + mu4*dL4^2 (J), the energy the four-element model omits
    (twice the relative kinetic energy of each actuator's cylinder and rod).
    """

    if bodies not in ELEMENT_MODELS:
        raise ValueError(f"bodies must be one of {ELEMENT_MODELS}")
    arm = SixR2T.from_robot(robot)
    st = body_states(robot.model, samples.q, samples.v)
    n = samples.n
    omega = np.asarray(samples.omega, dtype=float)
    two_t = np.zeros(n)
    j_own = np.zeros((n, 4))
    sliding = np.zeros(n)
    for e, joints in enumerate(arm.element_joint_ids()):
        b = [j - 1 for j in joints]
        m = st["mass"][b]
        if bodies == "six" or len(b) == 1:
            two_t += np.sum(m * np.sum(st["vcom"][:, b] ** 2, axis=2) + st["izz"][b] * st["omega"][:, b] ** 2, axis=1)
            j_own[:, e] = np.sum(st["izz"][b])
        else:
            total = m.sum()
            com = np.einsum("b,nbi->ni", m, st["com"][:, b]) / total
            vcom = np.einsum("b,nbi->ni", m, st["vcom"][:, b]) / total
            js = np.sum(st["izz"][b]) + np.einsum("b,nb->n", m, np.sum((st["com"][:, b] - com[:, None]) ** 2, axis=2))
            two_t += total * np.sum(vcom**2, axis=1) + js * omega[:, e] ** 2
            j_own[:, e] = js
        if len(b) == 2:
            mu = m[0] * m[1] / m.sum()
            rel = st["vcom"][:, b[1]] - st["vcom"][:, b[0]]
            along = st["com"][:, b[1]] - st["com"][:, b[0]]
            unit = along / np.linalg.norm(along, axis=1, keepdims=True)
            sliding += mu * np.sum(rel * unit, axis=1) ** 2
    return {"two_t": two_t, "j_own": j_own, "sliding": sliding}


def _run(robot, samples, *, variant: str, source: str, bodies: str) -> list[Series]:
    if samples.omega is None or np.asarray(samples.omega).shape[1] != 4:
        raise NotApplicableError(f"{source}: needs the 6R2T arm's samples (four element speeds)")
    v = Method1Variant.parse(variant)
    try:
        dt = samples.dt
    except TrajectoryError:
        raise NotApplicableError(f"{source}: eps^D is a backward difference over a constant step") from None
    en = element_energy(robot, samples, bodies=bodies)
    out = method1_core(en["two_t"], en["j_own"], samples.omega, variant=v, dt=dt)
    common = dict(source=source, variant=str(v), sampling=samples.sampling, coordinates="absolute", k=samples.k,
                  t=samples.t)
    series = [Series(quantity="T", unit="J", values=0.5 * en["two_t"], **common)]
    for i in range(4):
        for quantity, key, unit in (("Jred", "Jred", "kg*m^2"), ("omega", "omega_D", "rad/s"),
                                    ("eps", "eps_D", "rad/s^2")):
            series.append(Series(quantity=f"{quantity}{i + 1}", unit=unit, values=out[key][:, i],
                                 defined=out[f"{key}_defined"][:, i], why_undefined=_why(out, i, v, key), **common))
    return series


def run_four(robot, samples, *, variant: str, settings) -> list[Series]:
    """``method1-4``: the paper's four elements, each actuator one body of variable length (module doc)."""
    return _run(robot, samples, variant=variant, source="method1-4", bodies="four")


def run_six(robot, samples, *, variant: str, settings) -> list[Series]:
    """``method1-6``: the same elements, 2T over the six real bodies (module doc)."""
    return _run(robot, samples, variant=variant, source="method1-6", bodies="six")
