"""The paper's path of C, its inverse kinematics and its two samplings (Appendix A, steps 1-4).

Coordinates: world plane x-y, A = (0, 0) the base joint, B the elbow, C the end effector (m).
Angles: the paper's absolute phi1, phi2 (link against the x-axis, rad) and Pinocchio's relative
q = (phi1, phi2 - phi1) (see :mod:`dynval.coordinates`).

Samplings:

* ``paper-fd``: eq. 17 backward differences, omega_k = FV*(phi_k - phi_{k-1}), omega_0 = 0, and
  eps likewise from omega (eps_0 = 0) - exactly what the paper computes.
* ``exact``: the analytic derivatives of the path. C moves at constant velocity on each segment, so
  omega = J^-1 * dC/dt and eps = -J^-1 * (dJ/dt * omega) there. Decisions, stated in the report:
  the motion is taken to be already under way at k = 0 (right-hand derivative); at the corner
  k = 50 the velocity is the left-hand limit (k = 50 belongs to the first segment, as in the
  paper's ``k <= 50``), and the acceleration there is an impulse (the velocity of C jumps from
  (-2.5, 0) to (0, 2.5) m/s): it does not exist as a number, so ``a_defined[50]`` is False and
  every quantity that needs it is reported as undefined at k = 50.
"""

from __future__ import annotations

import numpy as np

from ..coordinates import absolute_to_relative
from ..errors import SettingsError, UnreachableError
from ..trajectories import Samples
from .case import PAPER, PaperCase

SAMPLINGS = ("paper-fd", "exact")


def path_points(case: PaperCase = PAPER) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """k (0..k_max) and the path of C: XC_k, YC_k (m), Appendix step 1."""
    k = np.arange(case.k_max + 1)
    first = k <= case.k_corner
    xc = np.where(first, case.x0 - case.c * k, case.x0 - case.c * case.k_corner)
    yc = np.where(first, case.y0, case.y0 + case.c * (k - case.k_corner))
    return k, xc, yc


def path_velocity(k: np.ndarray, case: PaperCase = PAPER) -> np.ndarray:
    """dC/dt (m/s), (N, 2): the segment's constant velocity; k = corner takes the left-hand limit."""
    v = case.c * case.fv
    out = np.zeros((len(k), 2))
    first = np.asarray(k) <= case.k_corner
    out[first, 0] = -v
    out[~first, 1] = v
    return out


def ik_closed_form(xc: np.ndarray, yc: np.ndarray, *, ab: float, bc: float,
                   k: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Elbow-up inverse kinematics of the planar 2R arm, closed form (vectorized).

    B is the intersection of the circles |AB| = ab about A = (0, 0) and |BC| = bc about C that
    lies to the left of the ray A -> C (above the line AC for the paper's path).

    Returns:
        XB, YB (m).

    Raises:
        UnreachableError: a point with |AC| > ab + bc or |AC| < |ab - bc|, naming the first k.
    """
    xc = np.asarray(xc, dtype=float)
    yc = np.asarray(yc, dtype=float)
    d2 = xc**2 + yc**2
    d = np.sqrt(d2)
    bad = (d > ab + bc) | (d < abs(ab - bc)) | (d == 0)
    if np.any(bad):
        i = int(np.argmax(bad))
        kk = int(k[i]) if k is not None else i
        raise UnreachableError(
            f"path point k = {kk} at C = ({xc[i]:.6g}, {yc[i]:.6g}) m is out of reach "
            f"(|AC| = {d[i]:.6g} m, reach {abs(ab - bc):.6g}..{ab + bc:.6g} m)", k=kk,
            point=(float(xc[i]), float(yc[i])))
    a = (ab**2 - bc**2 + d2) / (2.0 * d)
    h = np.sqrt(np.maximum(ab**2 - a**2, 0.0))
    ux, uy = xc / d, yc / d
    return a * ux - h * uy, a * uy + h * ux


def ik_numeric(xc: np.ndarray, yc: np.ndarray, *, ab: float, bc: float,
               start: tuple[float, float] = (1.0, 1.0), k: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The paper's IK (Appendix step 2): solve |AB| = ab, |BC| = bc for B with scipy, from ``start``
    at every k (as Mathcad's Given/Find does), then two Newton polishing steps.

    Raises:
        UnreachableError: the solver finds no root at some k.
    """
    from scipy.optimize import root

    xb = np.empty(len(xc))
    yb = np.empty(len(xc))
    for i, (x, y) in enumerate(zip(xc, yc)):
        def f(p: np.ndarray) -> np.ndarray:
            return np.array([p[0] ** 2 + p[1] ** 2 - ab**2, (p[0] - x) ** 2 + (p[1] - y) ** 2 - bc**2])

        def jac(p: np.ndarray) -> np.ndarray:
            return np.array([[2 * p[0], 2 * p[1]], [2 * (p[0] - x), 2 * (p[1] - y)]])

        sol = root(f, np.asarray(start, dtype=float), jac=jac, method="hybr", options={"xtol": 1e-12})
        p = sol.x
        for _ in range(2):
            try:
                p = p - np.linalg.solve(jac(p), f(p))
            except np.linalg.LinAlgError:
                break
        if not np.all(np.isfinite(p)) or np.max(np.abs(f(p))) > 1e-9:
            kk = int(k[i]) if k is not None else i
            raise UnreachableError(f"path point k = {kk} at C = ({x:.6g}, {y:.6g}) m: the IK solver "
                                   f"found no B ({sol.message.strip()})", k=kk, point=(float(x), float(y)))
        xb[i], yb[i] = p
    return xb, yb


def link_angle(x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray, length: float) -> np.ndarray:
    """The paper's angle of a link from point 0 to point 1: sign(s)*acos(c) (rad, Appendix step 3)."""
    c = np.clip((x1 - x0) / length, -1.0, 1.0)
    s = (y1 - y0) / length
    return np.sign(s) * np.arccos(c)


def _finite_difference(x: np.ndarray, fv: float) -> np.ndarray:
    """Eq. 17: d_k = FV*(x_k - x_{k-1}) for k >= 1, d_0 = 0."""
    out = np.zeros_like(x)
    out[1:] = fv * (x[1:] - x[:-1])
    return out


def exact_derivatives(phi: np.ndarray, cdot: np.ndarray, cddot: np.ndarray, *, ab: float,
                      bc: float) -> tuple[np.ndarray, np.ndarray]:
    """omega, eps (absolute, rad/s, rad/s^2) from the motion of C by the 2R Jacobian.

    C = ab*(cos phi1, sin phi1) + bc*(cos phi2, sin phi2); J = dC/dphi;
    omega = J^-1 dC/dt; eps = J^-1 (d2C/dt2 - dJ/dt omega).
    """
    s1, c1 = np.sin(phi[:, 0]), np.cos(phi[:, 0])
    s2, c2 = np.sin(phi[:, 1]), np.cos(phi[:, 1])
    J = np.empty((len(phi), 2, 2))
    J[:, 0, 0], J[:, 0, 1] = -ab * s1, -bc * s2
    J[:, 1, 0], J[:, 1, 1] = ab * c1, bc * c2
    omega = np.linalg.solve(J, cdot[..., None])[..., 0]
    w1, w2 = omega[:, 0], omega[:, 1]
    jdot_w = np.stack([-ab * c1 * w1**2 - bc * c2 * w2**2, -ab * s1 * w1**2 - bc * s2 * w2**2], axis=1)
    eps = np.linalg.solve(J, (cddot - jdot_w)[..., None])[..., 0]
    return omega, eps


def paper_angles(case: PaperCase = PAPER, *, ik: str = "closed-form") -> dict[str, np.ndarray]:
    """k, t, C, B and the absolute angles phi (N, 2) along the paper's path."""
    k, xc, yc = path_points(case)
    if ik == "closed-form":
        xb, yb = ik_closed_form(xc, yc, ab=case.ab, bc=case.bc, k=k)
    elif ik == "scipy":
        xb, yb = ik_numeric(xc, yc, ab=case.ab, bc=case.bc, start=case.ik_start, k=k)
    else:
        raise SettingsError(f"unknown IK {ik!r}: choose closed-form or scipy", ik=ik)
    phi = np.stack([link_angle(0.0, 0.0, xb, yb, case.ab), link_angle(xb, yb, xc, yc, case.bc)], axis=1)
    return {"k": k, "t": k / case.fv, "xc": xc, "yc": yc, "xb": xb, "yb": yb, "phi": phi}


def _samples_from_absolute(name: str, sampling: str, base: dict[str, np.ndarray], omega: np.ndarray,
                           eps: np.ndarray, a_defined: np.ndarray) -> Samples:
    phi = base["phi"]
    return Samples(name=name, sampling=sampling, k=base["k"], t=base["t"], q=absolute_to_relative(phi),
                   v=absolute_to_relative(omega), a=absolute_to_relative(eps), a_defined=a_defined,
                   coordinates="relative", phi=phi, omega=omega, eps=eps,
                   extra={"xc": base["xc"], "yc": base["yc"], "xb": base["xb"], "yb": base["yb"]})


def paper_path(case: PaperCase = PAPER, *, sampling: str = "paper-fd", ik: str = "closed-form") -> Samples:
    """The paper's path (``paper-path``) sampled as ``paper-fd`` (eq. 17) or ``exact``."""
    base = paper_angles(case, ik=ik)
    k = base["k"]
    n = len(k)
    if sampling == "paper-fd":
        omega = _finite_difference(base["phi"], case.fv)
        eps = _finite_difference(omega, case.fv)
        a_defined = np.ones(n, dtype=bool)
    elif sampling == "exact":
        cdot = path_velocity(k, case)
        omega, eps = exact_derivatives(base["phi"], cdot, np.zeros_like(cdot), ab=case.ab, bc=case.bc)
        a_defined = k != case.k_corner
    else:
        raise SettingsError(f"unknown sampling {sampling!r}: choose one of {', '.join(SAMPLINGS)}",
                            sampling=sampling)
    return _samples_from_absolute("paper-path", sampling, base, omega, eps, a_defined)
