"""Method 2's premise solved exactly: eq. 3 integrated as an ODE in phi1, phi2 (part of ``premise``).

Eq. 3 (see :mod:`dynval.methods.method2`) is two equations E(phi) @ eps = r(phi, omega) for the two
accelerations: with phi' = omega, omega' = eps = E^-1 r it is a second-order ODE in the paper's
absolute angles (rad, rad/s, rad/s^2; gravity -g*cg along y and RT (N) a -y force at C, from the
settings). Its solutions are the motions in which the reaction at A is zero, i.e. the centre of
mass of the arm falls freely with acceleration -(g*cg + RT/(m1 + m2)) along y.

Decisions (stated in the report):

* Start: the state at the second sample (k = 1) of the samples given: phi_1 and omega_1 of that
  sampling (for ``paper-fd`` omega_1 = FV*(phi_1 - phi_0), for ``exact`` the path's exact speed),
  since ``paper-fd`` starts from a standstill the path does not have. Earlier samples (k = 0) are
  reached by integrating backwards from k = 1.
* Integrator: DOP853 as scipy's ``solve_ivp`` steps it (:func:`dynval.references.dop853.solve`),
  rtol = :data:`RTOL`, atol = :data:`ATOL`, evaluated at the sample times.
* Singularity: det E = A1*B2*sin(phi2 - phi1) vanishes where the arm is stretched or folded, which the
  free-falling centre of mass reaches in finite time. A terminal event stops the integration where
  the condition number of E exceeds :data:`COND_MAX`; the samples beyond are undefined and
  ``why_undefined`` gives the time and the condition number there. An integrator failure likewise
  leaves the remaining samples undefined, with its message.

Series: ``omega1``, ``omega2`` (rad/s), ``eps1``, ``eps2`` (rad/s^2), coordinates ``absolute``,
source ``premise``, ``applies_to=("method2",)``. Their ``variant`` is ``method2``: Method 1's premise
emits the same quantities from the same source, and without it the two would share one key in
series.csv.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import NotApplicableError
from ..methods.method2 import cond_2x2, eq3_coefficients, eq3_system, link_motion, sample_rate
from ..methods.planar2r import Planar2R, planar_loads
from ..metrics import Series
from ..robots import Robot
from ..settings import Settings
from ..trajectories import Samples
from .dop853 import solve

RTOL = 1e-10
ATOL = 1e-12
METHOD = "DOP853"
#: The integration stops where the condition number of eq. 3's matrix E exceeds this bound. Near the
#: singularity |sin(phi2 - phi1)| ~ sqrt(t_s - t), so the accelerations grow like cond: on the paper's
#: path cond = 1e3 is reached less than 1e-6 s before the singular pose (a bound of 1e6 moves the stop
#: by 6e-7 s, changes no sample and doubles the integrator's work). A 2x2 solve at cond 1e3 still
#: loses only three digits.
COND_MAX = 1e3
SINGULAR = "eq. 3's matrix turned singular"
#: The sample whose state the integration starts from.
START_INDEX = 1

#: What the report states about this premise.
REPORT_NOTES = (
    f"Method 2's premise (`premise`, series variant `method2`): eq. 3 integrated by {METHOD} (solve_ivp's scheme, "
    f"rtol {RTOL:g}, atol {ATOL:g}) from each sampling's own state at k = {START_INDEX} (backwards to k = 0); it "
    f"stops where the condition number of eq. 3's matrix exceeds {COND_MAX:g}, and the samples after are undefined.",
)


@dataclass(frozen=True, eq=False)
class PremiseSolution:
    """Eq. 3's solution at the sample times.

    Attributes:
        t: times (s, (N,)). phi, omega, eps: (N, 2) absolute (rad, rad/s, rad/s^2), zero where undefined.
        defined: (N,) bool. cond: condition number of E(phi) at the samples (inf where undefined).
        start_index: the sample the integration starts from.
        t_stop: the time the forward integration stopped early (None: it reached the last sample);
        cond_stop: the condition number of E there; message: why it stopped (empty if it did not).
        t_stop_back, message_back: the same for the backward leg (towards k = 0).
        q2_stop: the relative angle phi2 - phi1 (rad) where the forward leg stopped.
    """

    t: np.ndarray
    phi: np.ndarray
    omega: np.ndarray
    eps: np.ndarray
    defined: np.ndarray
    cond: np.ndarray
    start_index: int
    t_stop: float | None
    cond_stop: float | None
    message: str
    t_stop_back: float | None = None
    message_back: str = ""
    q2_stop: float | None = None


def _rhs_factory(a1: float, b2: float, g: float):
    def rhs(_t: float, y: np.ndarray) -> list[float]:
        p1, p2, w1, w2 = y
        s1, c1, s2, c2 = math.sin(p1), math.cos(p1), math.sin(p2), math.cos(p2)
        r1 = -a1 * c1 * w1 * w1 - b2 * c2 * w2 * w2
        r2 = g - a1 * s1 * w1 * w1 - b2 * s2 * w2 * w2
        det = a1 * b2 * (s2 * c1 - s1 * c2)
        return [w1, w2, (-b2 * c2 * r1 - b2 * s2 * r2) / det, (a1 * c1 * r1 + a1 * s1 * r2) / det]

    frob = a1 * a1 + b2 * b2  # |E|_F^2: each column of E is a1 resp. b2 times a unit vector

    def singular(_t: float, y: np.ndarray) -> float:
        # > 0 while cond(E) < COND_MAX; cond = (F + sqrt(F^2 - 4 D^2)) / (2 D)
        d = abs(a1 * b2 * math.sin(y[1] - y[0]))
        return 2.0 * d * COND_MAX - frob - math.sqrt(max(frob * frob - 4.0 * d * d, 0.0))

    singular.terminal = True
    singular.direction = -1
    return rhs, singular


def _leg(rhs, event, y0: np.ndarray, t0: float, t_eval: np.ndarray):
    """One integration leg: (states at the reached t_eval (M, 4), t_stop or None, state at t_stop, message)."""
    if len(t_eval) == 0:
        return np.empty((0, 4)), None, None, ""
    sol = solve(rhs, t0, float(t_eval[-1]), y0, t_eval=t_eval, rtol=RTOL, atol=ATOL, event=event,
                event_direction=event.direction)
    y = sol.y.T
    if sol.status == 1:
        return y, sol.t_event, sol.y_event, SINGULAR
    if sol.status != 0:
        y_last = y[-1] if len(y) else y0
        t_last = float(sol.t[-1]) if len(sol.t) else t0
        return y, t_last, y_last, f"the integrator failed ({' '.join(str(sol.message).split())})"
    return y, None, None, ""


def solve_premise(p: Planar2R, t: np.ndarray, phi_start: np.ndarray, omega_start: np.ndarray, *, gy: float,
                  rt: float, start_index: int = START_INDEX) -> PremiseSolution:
    """Integrate eq. 3 from (phi_start, omega_start) at t[start_index] forwards and backwards over ``t`` (s)."""
    coeffs = eq3_coefficients(p, gy=gy, rt=rt)
    rhs, event = _rhs_factory(*coeffs)
    n = len(t)
    y = np.zeros((n, 4))
    defined = np.zeros(n, dtype=bool)
    y0 = np.concatenate([phi_start, omega_start]).astype(float)
    t0 = float(t[start_index])
    if event(t0, y0) <= 0:
        c0 = float(cond_2x2(eq3_system(y0[None, :2], y0[None, 2:], coeffs)[0])[0])
        return PremiseSolution(t=t, phi=y[:, :2], omega=y[:, 2:], eps=np.zeros((n, 2)), defined=defined,
                               cond=np.full(n, np.inf), start_index=start_index, t_stop=t0, cond_stop=c0,
                               message="eq. 3's matrix is singular at the start")
    y[start_index], defined[start_index] = y0, True
    fwd, t_stop, y_stop, message = _leg(rhs, event, y0, t0, t[start_index + 1:])
    y[start_index + 1:start_index + 1 + len(fwd)] = fwd
    defined[start_index + 1:start_index + 1 + len(fwd)] = True
    back, t_stop_back, _, message_back = _leg(rhs, event, y0, t0, t[:start_index][::-1])
    if len(back):
        y[start_index - len(back):start_index] = back[::-1]
        defined[start_index - len(back):start_index] = True
    phi, omega = y[:, :2], y[:, 2:]
    E, r = eq3_system(phi, omega, coeffs)
    cond = np.where(defined, cond_2x2(E), np.inf)
    eps = np.zeros((n, 2))
    if defined.any():
        eps[defined] = np.linalg.solve(E[defined], r[defined][..., None])[..., 0]
    cond_stop = q2_stop = None
    if y_stop is not None:
        cond_stop = float(cond_2x2(eq3_system(y_stop[None, :2], y_stop[None, 2:], coeffs)[0])[0])
        q2_stop = float(y_stop[1] - y_stop[0])
    return PremiseSolution(t=t, phi=phi, omega=omega, eps=eps, defined=defined, cond=cond,
                           start_index=start_index, t_stop=t_stop, cond_stop=cond_stop, message=message,
                           t_stop_back=t_stop_back, message_back=message_back, q2_stop=q2_stop)


def why_undefined(sol: PremiseSolution) -> str:
    """The report's sentence for the samples the premise does not reach."""
    parts = []
    if sol.t_stop is not None:
        head = f"Method 2's premise (eq. 3 as an ODE from k = {sol.start_index}) stops at t = {sol.t_stop:.6g} s: "
        if sol.message == SINGULAR:
            pose = "stretched" if math.cos(sol.q2_stop) > 0 else "folded"
            parts.append(head + f"{sol.message} (condition number {sol.cond_stop:.4g}, bound {COND_MAX:g}): the arm "
                         f"is {pose} there (phi2 - phi1 = {math.degrees(sol.q2_stop):.3g} deg) and the freely falling "
                         "centre of mass of eq. 2 leaves its reach")
        else:
            cond = "" if sol.cond_stop is None else f" (condition number of eq. 3's matrix {sol.cond_stop:.3g})"
            parts.append(head + sol.message + cond)
    if sol.t_stop_back is not None:
        parts.append(f"backwards from k = {sol.start_index} it stops at t = {sol.t_stop_back:.6g} s: {sol.message_back}")
    return "; ".join(parts)


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """omega1, omega2, eps1, eps2 of eq. 3's exact solution through the samples' state at k = 1."""
    p = Planar2R.from_robot(robot)
    gy, rt = planar_loads(settings, robot.name)
    phi, omega = link_motion(samples)
    if samples.n <= START_INDEX:
        raise NotApplicableError(f"method2's premise starts at sample {START_INDEX}: {samples.n} samples are too few")
    sample_rate(samples, "method2's premise")  # uniform samples, as Method 2 itself needs
    sol = solve_premise(p, samples.t, phi[START_INDEX], omega[START_INDEX], gy=gy, rt=rt)
    common = dict(source="premise", variant="method2", sampling=samples.sampling, coordinates="absolute",
                  k=samples.k, t=samples.t, defined=sol.defined, applies_to=("method2",),
                  why_undefined=why_undefined(sol))
    series = []
    for i in (0, 1):
        series.append(Series(quantity=f"omega{i + 1}", unit="rad/s", values=sol.omega[:, i], **common))
        series.append(Series(quantity=f"eps{i + 1}", unit="rad/s^2", values=sol.eps[:, i], **common))
    return series
