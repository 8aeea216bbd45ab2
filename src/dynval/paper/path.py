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
  every quantity that needs it is reported as undefined at k = 50. ``Samples.motion`` holds the
  same motion at any time t (:class:`PathMotion`).

The second speed law (eq. 16), trajectory ``paper-speed-law``: :func:`speed_law_samplings`.
"""

from __future__ import annotations

import dataclasses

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
                   coordinates="relative", phi=phi, omega=omega, eps=eps, kind=name,
                   case={"xc": base["xc"], "yc": base["yc"], "xb": base["xb"], "yb": base["yb"]})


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
    samples = _samples_from_absolute("paper-path", sampling, base, omega, eps, a_defined)
    if sampling == "exact":  # the same motion at any t (the ABA references use it)
        samples = dataclasses.replace(samples, motion=PathMotion(case))
    return samples


# --- the exact motion at any time t (the ABA references integrate through it) -----------------------


def _segment_kinematics(t, start: tuple[float, float], t0: float, velocity: tuple[float, float], *, ab: float,
                        bc: float, sqrt, atan2, sin, cos):
    """phi, omega, eps (absolute) of the 2R arm whose C moves at constant ``velocity`` (m/s) from ``start``
    (m) at time ``t0`` (s), at time ``t`` (s): elbow-up closed-form IK and the Jacobian's inverse.

    Written with plain arithmetic and the given functions, so that it runs on floats (``math``, fast for
    one t inside an integrator) and on arrays (``numpy``) alike: one formula, two backends.
    Returns six floats or arrays: phi1, phi2 (rad), omega1, omega2 (rad/s), eps1, eps2 (rad/s^2).
    """
    vx, vy = velocity
    x = start[0] + vx * (t - t0)
    y = start[1] + vy * (t - t0)
    d2 = x * x + y * y
    d = sqrt(d2)
    a = (ab * ab - bc * bc + d2) / (2.0 * d)
    h = sqrt(ab * ab - a * a)
    xb = (a * x - h * y) / d
    yb = (a * y + h * x) / d
    phi1 = atan2(yb, xb)
    phi2 = atan2(y - yb, x - xb)
    s1, c1, s2, c2 = sin(phi1), cos(phi1), sin(phi2), cos(phi2)
    det = ab * bc * (s2 * c1 - s1 * c2)  # det J, J = dC/dphi = [[-ab s1, -bc s2], [ab c1, bc c2]]
    w1 = bc * (c2 * vx + s2 * vy) / det
    w2 = -ab * (c1 * vx + s1 * vy) / det
    r0 = ab * c1 * w1 * w1 + bc * c2 * w2 * w2  # -dJ/dt * omega (C's acceleration is zero on a segment)
    r1 = ab * s1 * w1 * w1 + bc * s2 * w2 * w2
    e1 = bc * (c2 * r0 + s2 * r1) / det
    e2 = -ab * (c1 * r0 + s1 * r1) / det
    return phi1, phi2, w1, w2, e1, e2


class PathMotion:
    """The exact motion along the paper's path at any time t: what ``Samples.motion`` holds.

    This is the continuous-motion protocol the ABA references use (``aba-replay`` and the servo's
    set-points on the ``exact`` sampling): ``segments`` lists the smooth pieces as sample ranges
    ``(k_start, k_end)``; ``state(t, segment)`` gives Pinocchio's relative (q, v, a) at time t (s) on
    that piece, in rad, rad/s, rad/s^2. On the paper's path the pieces are ``(0, k_corner)`` (C moves
    left at c*FV m/s) and ``(k_corner, k_max)`` (C moves up); at the corner the first piece gives the
    left-hand state and the second the right-hand one (the velocity of C jumps there).

    Agrees with the ``exact`` samples at the sample times to round-off (a test checks it).
    """

    def __init__(self, case: PaperCase = PAPER):
        self.case = case
        self.segments = ((0, case.k_corner), (case.k_corner, case.k_max))
        k, xc, yc = path_points(case)
        vel = path_velocity(np.array([0, case.k_max]), case)
        self._pieces = tuple(((float(xc[k0]), float(yc[k0])), k0 / case.fv, (float(v[0]), float(v[1])))
                             for (k0, _), v in zip(self.segments, vel))

    def absolute(self, t, segment: int):
        """phi, omega, eps (absolute, rad, rad/s, rad/s^2) at time(s) t on a segment: three arrays
        (2,) for a float t, (N, 2) for an array t."""
        start, t0, vel = self._pieces[segment]
        ab, bc = self.case.ab, self.case.bc
        if np.ndim(t) == 0:
            import math

            p1, p2, w1, w2, e1, e2 = _segment_kinematics(float(t), start, t0, vel, ab=ab, bc=bc, sqrt=math.sqrt,
                                                         atan2=math.atan2, sin=math.sin, cos=math.cos)
            return np.array([p1, p2]), np.array([w1, w2]), np.array([e1, e2])
        out = _segment_kinematics(np.asarray(t, dtype=float), start, t0, vel, ab=ab, bc=bc, sqrt=np.sqrt,
                                  atan2=np.arctan2, sin=np.sin, cos=np.cos)
        return np.stack(out[0:2], axis=-1), np.stack(out[2:4], axis=-1), np.stack(out[4:6], axis=-1)

    def state(self, t, segment: int):
        """Pinocchio's relative (q, v, a) at time(s) t (s) on a segment (see :meth:`absolute`)."""
        if np.ndim(t) == 0:  # one t inside an integrator: floats, no array conversions
            import math

            start, t0, vel = self._pieces[segment]
            p1, p2, w1, w2, e1, e2 = _segment_kinematics(float(t), start, t0, vel, ab=self.case.ab, bc=self.case.bc,
                                                         sqrt=math.sqrt, atan2=math.atan2, sin=math.sin,
                                                         cos=math.cos)
            return np.array([p1, p2 - p1]), np.array([w1, w2 - w1]), np.array([e1, e2 - e1])
        phi, omega, eps = self.absolute(t, segment)
        return absolute_to_relative(phi), absolute_to_relative(omega), absolute_to_relative(eps)


# --- the second speed law (eq. 16) -------------------------------------------------------------------


def speed_law_speeds(phi: np.ndarray, case: PaperCase = PAPER) -> np.ndarray:
    """Eq. 16: omega_i,k = w_i * sign(phi_i,k - phi_i,k-1) for k >= 1, omega_0 = 0 (absolute, rad/s).

    ``w`` = ``case.speed_law`` (|omega1| = 5, |omega2| = 3 rad/s); ``sign(0) = 0`` (as Mathcad's sign).
    """
    w = np.asarray(case.speed_law, dtype=float)
    out = np.zeros_like(np.asarray(phi, dtype=float))
    out[1:] = w * np.sign(np.diff(phi, axis=0))
    return out


def speed_law_integrated(case: PaperCase = PAPER, *, ik: str = "closed-form") -> dict[str, np.ndarray]:
    """Where the arm would go if it moved at the speed law's speeds: each omega_k held over the sample
    interval that ends at k (the inverse of eq. 17: phi_k = phi_k-1 + omega_k / FV), from phi_0.

    Returns ``phi`` (N, 2) rad, ``xc``, ``yc`` (m) of that motion, and ``deviation`` (m): its distance
    from the path's C at every k.
    """
    base = paper_angles(case, ik=ik)
    omega = speed_law_speeds(base["phi"], case)
    phi = base["phi"][0] + np.cumsum(omega, axis=0) / case.fv
    xc = case.ab * np.cos(phi[:, 0]) + case.bc * np.cos(phi[:, 1])
    yc = case.ab * np.sin(phi[:, 0]) + case.bc * np.sin(phi[:, 1])
    return {"phi": phi, "xc": xc, "yc": yc, "deviation": np.hypot(xc - base["xc"], yc - base["yc"])}


def speed_law_samplings(case: PaperCase = PAPER, *, ik: str = "closed-form") -> dict[str, Samples]:
    """The trajectory ``paper-speed-law`` (eq. 16) in its two samplings.

    * ``paper-fd`` - what the paper's methods are fed under the second speed law, "phi stepped as the
      paper steps it": the positions are the path's (the same IK, k = 0..k_max: eq. 16 reads its signs
      from them), the speeds are eq. 16's constant moduli with the sign of the planned step
      (``speed_law_speeds``), and eps is eq. 17's backward difference of those speeds,
      eps_k = FV*(omega_k - omega_k-1), eps_0 = 0 (so eps is zero except where a sign flips, and the
      start-up step FV*w at k = 1). These samples are not one motion: the speeds (5 and 3 rad/s) are
      several times the path's own (at most about 0.7 rad/s); ``case`` carries where C would go if they
      were integrated (``xc_integrated``, ``yc_integrated``, ``deviation_integrated``, m; see
      :func:`speed_law_integrated`).
    * ``exact`` - the exact derivatives of the same positions, i.e. the motion along the path itself:
      the same samples as ``paper-path``'s ``exact`` sampling under this trajectory's name. References fed
      them give the exact dynamics of the planned path, against which the methods fed the speed law
      are measured. (The speed law's own integrated motion is no counterpart: it leaves the path.)
    """
    base = paper_angles(case, ik=ik)
    omega = speed_law_speeds(base["phi"], case)
    eps = _finite_difference(omega, case.fv)
    fd = _samples_from_absolute("paper-speed-law", "paper-fd", base, omega, eps, np.ones(len(base["k"]), bool))
    flown = speed_law_integrated(case, ik=ik)
    fd = dataclasses.replace(fd, case={**fd.case, "xc_integrated": flown["xc"], "yc_integrated": flown["yc"],
                                       "deviation_integrated": flown["deviation"]})
    exact = dataclasses.replace(paper_path(case, sampling="exact", ik=ik), name="paper-speed-law")
    return {"paper-fd": fd, "exact": exact}


def speed_law_summary(case: PaperCase = PAPER) -> dict[str, float | int]:
    """How far C leaves the path if the speed law's speeds are integrated (m): max, its k, at the last k."""
    dev = speed_law_integrated(case)["deviation"]
    k_max = int(np.argmax(dev))
    return {"c_deviation_integrated_max_m": float(dev[k_max]), "k_at_max": k_max,
            "c_deviation_integrated_last_m": float(dev[-1])}


def speed_law_notes(case: PaperCase = PAPER) -> tuple[str, ...]:
    """What the report says about ``paper-speed-law``, with its numbers."""
    dev = speed_law_integrated(case)["deviation"]
    k_max = int(np.argmax(dev))
    w1, w2 = case.speed_law
    top = np.max(np.abs(paper_path(case, sampling="exact").omega), axis=0)
    return (
        f"`paper-speed-law` (eq. 16), `paper-fd` sampling: the path's positions (same IK), the speeds "
        f"|omega1| = {w1:g}, |omega2| = {w2:g} rad/s with the sign of the planned step (0 at k = 0), and eps by "
        f"eq. 17's backward differences of those speeds. The path itself needs at most {top[0]:.3g} and "
        f"{top[1]:.3g} rad/s: the samples are not one motion. Integrated (phi_k = phi_k-1 + omega_k/FV from "
        f"phi_0), these speeds would take C up to {dev[k_max]:.3g} m from the path (k = {k_max}; "
        f"{dev[-1]:.3g} m at k = {len(dev) - 1}).",
        "`paper-speed-law`, `exact` sampling: the exact derivatives of the same positions, i.e. the motion "
        "along the path (the same samples as `paper-path`'s `exact`): rows against it measure the methods fed "
        "the speed law against the exact dynamics of the planned path.",
    )
