"""Method 1's premise solved exactly (the ``premise`` reference of ``method1``).

Method 1 (eq. 15) assumes the machine moves with constant kinetic energy, 2T = J*·omega*² = const.
This reference takes that assumption at its word and solves it exactly on the same path: the arm's end
point C runs along the path the samples trace, with the exact inertia reduced to the path parameter
and a kinetic energy T that does not change.

Path and parameter: C_k is the end point of the samples (forward kinematics of the paper's absolute
angles phi, m). The path is the polyline through the C_k, cut into straight runs at its corners (a
change of direction by more than CORNER_TOL rad); s is the arc length of C (m). On a straight run
the point moves along a fixed unit vector u, so with the 2R Jacobian J(phi) (dC = J dphi)

    phi'  = dphi/ds  = J^-1 u,            phi'' = -J^-1 (dJ/ds) phi'       (rad/m, rad/m^2)
    q' = T phi', q'' = T phi''            (Pinocchio's relative coordinates)
    m(s)  = q'^T M(q) q'                  (kg, M from CRBA: the inertia reduced to s)
    m'(s) = 2 q'^T [M(q) q'' + C(q, q') q'] = 2 q'^T RNEA_{g=0}(q, q', q'')

(the last line is exact: d/ds(q'^T M q') = 2 q'^T M q'' + q'^T (dM/ds) q', and q'^T (dM/ds) q' =
2 q'^T C(q, q') q' by the skew symmetry of dM/dt - 2C; RNEA without gravity returns M q'' + C q').
Inverse kinematics at points between samples takes the same elbow branch as the samples.

Constant energy: 1/2 m(s) sdot^2 = T, so sdot = sqrt(2T/m), sddot = -T m'/m^2, and at path point k

    omega = phi' sdot,     eps = phi'' sdot^2 + phi' sddot                  (absolute, rad/s, rad/s^2).

Energy level (``energy``): ``traverse-time`` (default) chooses T so that the premise's motion covers
the whole path in the plan's time D = t_N - t_0 (2 s on the paper path):
D = integral ds / sdot = integral sqrt(m/(2T)) ds, i.e. T = (integral sqrt(m) ds)^2 / (2 D^2); the
integral is Gauss-Legendre on every sample interval (GAUSS_NODES nodes; m is smooth inside a straight run).
``midrange`` takes the paper's midrange (max + min)/2 of the planned kinetic energy 1/2 qd^T M qd over
all samples (k = 0 included), as eq. 15's J*_med·omega_med^2.

At a corner the direction of motion jumps: omega takes the left-hand limit (the end of the run that
arrives there, as the ``exact`` sampling does at the paper's k = 50) and eps is an impulse, undefined.
The premise's own time at path point k differs from the plan's t_k; the series are indexed by the path
point k (their ``t`` column is the plan's t_k), and :func:`premise_solution` returns the premise's time too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..coordinates import absolute_to_relative, relative_to_absolute
from ..errors import NotApplicableError, SettingsError, UnreachableError
from ..methods.planar2r import Planar2R
from ..metrics import Series, sample_list
from ..robots import Robot
from ..settings import Settings
from ..trajectories import Samples
from .batched import rnea_batch, zero_gravity
from .crba import kinetic_energy, path_inertia

#: A change of direction of the path of C by more than this (rad) is a corner.
CORNER_TOL = 1e-9
#: |sin(phi2 - phi1)| at or below this is a stretched or folded arm (a singular Jacobian).
SINGULAR_SIN = 1e-12
#: Gauss-Legendre nodes per sample interval for the traverse-time integral.
GAUSS_NODES = 8
ENERGY_LEVELS = ("traverse-time", "midrange")


@dataclass(frozen=True)
class PathGeometry:
    """phi, phi', phi'' (absolute; rad, rad/m, rad/m^2) at points of the path of C, and m, m'."""

    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    m: np.ndarray
    dm: np.ndarray


def _ik(p, c: np.ndarray, branch: np.ndarray) -> np.ndarray:
    """Absolute angles (N, 2) placing C at ``c`` (N, 2) with the elbow on side ``branch`` (+1: B left of A->C)."""
    d2 = np.sum(c**2, axis=1)
    d = np.sqrt(d2)
    if np.any((d > p.ab + p.bc) | (d < abs(p.ab - p.bc)) | (d == 0)):
        i = int(np.argmax((d > p.ab + p.bc) | (d < abs(p.ab - p.bc)) | (d == 0)))
        raise UnreachableError(f"premise: path point C = ({c[i, 0]:.6g}, {c[i, 1]:.6g}) m is out of reach",
                               point=(float(c[i, 0]), float(c[i, 1])))
    a = (p.ab**2 - p.bc**2 + d2) / (2.0 * d)
    h = branch * np.sqrt(np.maximum(p.ab**2 - a**2, 0.0))
    ux, uy = c[:, 0] / d, c[:, 1] / d
    xb, yb = a * ux - h * uy, a * uy + h * ux
    return np.stack([np.arctan2(yb, xb), np.arctan2(c[:, 1] - yb, c[:, 0] - xb)], axis=1)


def link_geometry(p, c: np.ndarray, u: np.ndarray, branch: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """phi, phi', phi'' (absolute; rad, rad/m, rad/m^2) of a planar 2R arm (lengths ``p.ab``, ``p.bc``)
    whose C is at ``c`` (N, 2) moving along unit vectors ``u`` (N, 2), elbow on side ``branch``."""
    phi = _ik(p, c, branch)
    s1, c1 = np.sin(phi[:, 0]), np.cos(phi[:, 0])
    s2, c2 = np.sin(phi[:, 1]), np.cos(phi[:, 1])
    jac = np.empty((len(c), 2, 2))
    jac[:, 0, 0], jac[:, 0, 1] = -p.ab * s1, -p.bc * s2
    jac[:, 1, 0], jac[:, 1, 1] = p.ab * c1, p.bc * c2
    singular = singular_poses(phi)
    jac[singular] = np.eye(2)  # placeholders: no phi' exists there (zeros below), the caller marks them
    dphi = np.linalg.solve(jac, u[..., None])[..., 0]
    dphi[singular] = 0.0
    w1, w2 = dphi[:, 0], dphi[:, 1]
    jdot = np.stack([-p.ab * c1 * w1**2 - p.bc * c2 * w2**2, -p.ab * s1 * w1**2 - p.bc * s2 * w2**2], axis=1)
    ddphi = np.linalg.solve(jac, -jdot[..., None])[..., 0]
    ddphi[singular] = 0.0
    return phi, dphi, ddphi


def singular_poses(phi: np.ndarray) -> np.ndarray:
    """True (N,) where the 2R arm is stretched or folded (absolute angles phi1 = phi2 modulo pi): its Jacobian
    dC/dphi, of determinant AB*BC*sin(phi2 - phi1), is singular and C can move only across the arm, so no
    phi' = J^-1 u exists for a path direction u (below :data:`SINGULAR_SIN`)."""
    return np.abs(np.sin(phi[:, 1] - phi[:, 0])) <= SINGULAR_SIN


def path_geometry(robot: Robot, p, c: np.ndarray, u: np.ndarray, branch: np.ndarray) -> PathGeometry:
    """Geometry of a straight-run path at points ``c`` (N, 2) moving along unit vectors ``u`` (N, 2)."""

    phi, dphi, ddphi = link_geometry(p, c, u, branch)
    q, dq, ddq = absolute_to_relative(phi), absolute_to_relative(dphi), absolute_to_relative(ddphi)
    m = path_inertia(robot.model, q, dq)  # q'^T M(q) q', batched (no loop of pin.crba per point)
    tau0 = rnea_batch(zero_gravity(robot.model), q, dq, ddq)  # M q'' + C(q, q') q', no gravity, no load
    dm = 2.0 * np.einsum("ni,ni->n", dq, tau0)
    return PathGeometry(phi, dphi, ddphi, m, dm)


@dataclass(frozen=True)
class PremiseSolution:
    """The constant-energy motion at the path points k.

    Attributes:
        s: arc length of C at each k (m). corner: bool (N,), True at corners (eps undefined there).
        T: the constant kinetic energy (J). energy: which level (``traverse-time`` or ``midrange``).
        traverse_time: time the premise's motion takes over the whole path (s).
        time: the premise's own time at each path point (s, from 0 at the first point).
        omega, eps: absolute link speeds (rad/s) and accelerations (rad/s^2), (N, 2).
        m, dm: inertia reduced to s (kg) and its derivative (kg/m) at each k (left-hand values at corners).
    """

    s: np.ndarray
    corner: np.ndarray
    T: float
    energy: str
    traverse_time: float
    time: np.ndarray
    omega: np.ndarray
    eps: np.ndarray
    m: np.ndarray
    dm: np.ndarray
    singular: np.ndarray | None = None

    def series(self, samples: Samples, *, applies_to: tuple[str, ...]) -> list[Series]:
        """T (J, constant), omega_i (rad/s) and eps_i (rad/s^2) as the ``premise`` reference's series; omega
        and eps undefined at a singular pose (stretched or folded arm), eps also at a corner (an impulse)."""
        common = dict(source="premise", variant="", sampling=samples.sampling, coordinates="absolute", k=samples.k,
                      t=samples.t, applies_to=applies_to)
        singular = np.zeros(samples.n, dtype=bool) if self.singular is None else self.singular
        ks = sample_list(samples.k[singular])
        stretched = f"the arm is stretched or folded at k = {ks}: C cannot move along the path there" if ks else ""
        ks = sample_list(samples.k[self.corner & ~singular])
        turn = f"the path of C turns a corner at k = {ks}: the direction of motion jumps, eps is an impulse" if ks else ""
        series = [Series(quantity="T", unit="J", values=np.full(samples.n, self.T), **common)]
        for i in range(self.omega.shape[1]):
            series.append(Series(quantity=f"omega{i + 1}", unit="rad/s", values=self.omega[:, i], defined=~singular,
                                 why_undefined=stretched, **common))
            series.append(Series(quantity=f"eps{i + 1}", unit="rad/s^2", values=self.eps[:, i],
                                 defined=~(self.corner | singular), why_undefined="; ".join(filter(None, (stretched, turn))),
                                 **common))
        return series


def premise_solution(robot: Robot, samples: Samples, *, energy: str = "traverse-time",
                     duration: float | None = None, planar=None, geometry=None) -> PremiseSolution:
    """Solve Method 1's premise on the path of the samples' end point C (see the module docstring).

    Args:
        robot: a planar 2R arm (NotApplicableError otherwise).
        samples: positions phi (or q) at the path points; for ``midrange`` also their velocities.
        energy: ``traverse-time`` (default) or ``midrange``.
        duration: the traverse time for ``traverse-time`` (s; default: t_N - t_0 of the samples).
        planar: the arm's planar 2R part (lengths ``ab``, ``bc``; default ``Planar2R.from_robot(robot)``),
            which places C from the samples' phi1, phi2.
        geometry: ``(c, u, branch) -> PathGeometry`` at path points (default :func:`path_geometry` of the
            2R arm); an arm built on the same 2R arm (the 6R2T) passes its own, whose ``phi`` columns are
            its elements (omega, eps then have as many columns).

    Raises:
        SettingsError: unknown energy level, a non-positive duration.
        NotApplicableError: the end point stands still between two samples (no path to run along).
    """

    if energy not in ENERGY_LEVELS:
        raise SettingsError(f"premise: unknown energy level {energy!r} (choose {', '.join(ENERGY_LEVELS)})",
                            energy=energy)
    p = Planar2R.from_robot(robot) if planar is None else planar
    if geometry is None:
        def geometry(c, u, branch):
            return path_geometry(robot, p, c, u, branch)
    phi = samples.phi if samples.phi is not None else relative_to_absolute(samples.q)
    b = p.ab * np.stack([np.cos(phi[:, 0]), np.sin(phi[:, 0])], axis=1)
    c = b + p.bc * np.stack([np.cos(phi[:, 1]), np.sin(phi[:, 1])], axis=1)
    branch = np.where(c[:, 0] * b[:, 1] - c[:, 1] * b[:, 0] >= 0, 1.0, -1.0)  # B left of the ray A->C: +1
    step = np.diff(c, axis=0)
    length = np.linalg.norm(step, axis=1)
    if len(length) == 0 or not np.all(length > 0):
        bad = int(np.argmin(length)) if len(length) else 0
        raise NotApplicableError(f"premise: the end point does not move between k = {int(samples.k[bad])} and the "
                                 "next sample: no path to run along (a trajectory that stops or stands still is "
                                 "no constant-energy motion)", k=int(samples.k[bad]))
    u = step / length[:, None]
    turn = np.abs(np.arctan2(u[1:, 0] * u[:-1, 1] - u[1:, 1] * u[:-1, 0], np.sum(u[1:] * u[:-1], axis=1)))
    corner = np.zeros(len(c), dtype=bool)
    corner[1:-1] = turn > CORNER_TOL
    s = np.concatenate([[0.0], np.cumsum(length)])

    # Geometry at the path points: left-hand direction (the run arriving), except k = 0 (right-hand).
    u_at = np.concatenate([u[:1], u], axis=0)
    at = geometry(c, u_at, branch)

    # Traverse-time integral: Gauss-Legendre nodes inside every sample interval (within one straight run).
    x, w = np.polynomial.legendre.leggauss(GAUSS_NODES)
    frac = 0.5 * (x + 1.0)
    nodes = c[:-1, None, :] + frac[None, :, None] * step[:, None, :]
    br = np.repeat(branch[:-1], GAUSS_NODES)
    dense = geometry(nodes.reshape(-1, 2), np.repeat(u, GAUSS_NODES, axis=0), br)
    if np.any(dense.m <= 0):
        raise SettingsError("premise: the inertia reduced to the path is not positive (singular Jacobian)")
    sqrt_m = np.sqrt(dense.m).reshape(len(length), GAUSS_NODES)
    pieces = 0.5 * length * (sqrt_m @ w)  # integral of sqrt(m) ds over each interval
    integral = float(np.sum(pieces))
    if energy == "traverse-time":
        d = float(samples.t[-1] - samples.t[0]) if duration is None else float(duration)
        if not d > 0:
            raise SettingsError(f"premise: the traverse time must be positive, got {d!r} s", duration=d)
        level = integral**2 / (2.0 * d**2)
    else:
        q = samples.q
        t_plan = kinetic_energy(robot.model, q, samples.v)
        level = 0.5 * (float(np.max(t_plan)) + float(np.min(t_plan)))
        if not level > 0:
            raise SettingsError("premise: the planned kinetic energy's midrange is zero")
    time = np.concatenate([[0.0], np.cumsum(pieces)]) / np.sqrt(2.0 * level)
    singular = singular_poses(at.phi[:, :2])  # no speed along the path exists there (m is 0 or meaningless)
    m = np.where(singular, 1.0, at.m)
    sdot = np.sqrt(2.0 * level / m)
    sddot = -level * at.dm / m**2
    omega = at.dphi * sdot[:, None]
    eps = at.ddphi * (sdot**2)[:, None] + at.dphi * sddot[:, None]
    omega[singular], eps[singular] = 0.0, 0.0
    return PremiseSolution(s=s, corner=corner, T=float(level), energy=energy, traverse_time=float(time[-1]),
                           time=time, omega=omega, eps=eps, m=at.m, dm=at.dm, singular=singular)


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``premise`` reference of ``method1``: T (constant), omega1, omega2, eps1, eps2 (absolute)."""
    return premise_solution(robot, samples).series(samples, applies_to=("method1",))
