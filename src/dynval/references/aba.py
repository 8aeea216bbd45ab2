"""Forward dynamics: Pinocchio's ABA integrated in five named scenarios (DOP853 as scipy's ``solve_ivp``
steps it, :mod:`dynval.references.dop853`, and scipy's LSODA; the shooting replay by a batched fixed-step
Runge-Kutta scheme).

One implementation, the scenario as a parameter (:func:`run`); the registry's ``aba-replay``,
``aba-shooting``, ``aba-paper-torques``, ``aba-free-coast`` and ``aba-servo`` are :func:`reference` of a
scenario.

The state is y = [q, v] in Pinocchio's relative joint coordinates (rad, rad/s); dy/dt = [v, ABA(q, v,
tau + J(q)^T F)] with gravity from the settings (m/s^2, world) and the load F (N, world, at a frame's
origin) as its generalized force J^T F - the same as RNEA's ``fext`` on the frame's parent joint (see
:class:`Arm`). Continuous joints (q holds (cos, sin), nq > nv) are integrated on the configuration
manifold: the state is the displacement from a piece's start, q = integrate(q_start, dq), and the servo's
errors are Pinocchio's ``difference`` (:class:`Chart`). A model with ``<mimic>`` joints, which Pinocchio's
ABA does not take, solves M a = tau - h instead. Integrators (:func:`solve_piece`), with the methods and
tolerances of :data:`INTEGRATORS`: DOP853 at rtol 1e-10, atol 1e-12 (:func:`dynval.references.dop853.solve`:
solve_ivp's steps and numbers, bit for bit, 1.25-1.3x cheaper per run); the servo's smooth runs
scipy's ``solve_ivp`` LSODA at the same tolerances, its held intervals DOP853 at rtol 1e-8, atol 1e-10;
output at the sample times. Where a torque is discontinuous
(a segment boundary, a held torque changing at a sample) the integration is restarted there, so the
integrator never steps across a jump.

What each scenario drives the arm with, and from which state (``samples`` = the sampling it is fed):

* ``replay`` - the exact RNEA torque of the continuous motion ``samples.motion`` (see
  :class:`dynval.paper.path.PathMotion`: RNEA evaluated on the exact path at the integrator's t),
  open loop, each smooth segment from its own exact start state (on the paper's path: k 0..50, then
  k 50..100 restarted from the right-hand state at the corner). C must follow the path: a check of the
  pipeline and the integrator. Only samples that carry a continuous motion (the ``exact`` sampling)
  have one; on others the scenario gives no series (``aba-paper-torques`` is its sampled counterpart).
  eps is undefined where ``samples.a_defined`` is False (the restart is an impulse of the plan).
* ``shooting`` - the replay judged in short shots (:func:`shooting`): each sample interval (k-1, k] of
  each smooth segment of the same continuous motion starts on the motion (its exact state at t_k-1) and
  is integrated under the motion's exact RNEA torque to t_k, where it is compared with sample k. An
  error made in one shot is not carried into the next, so an arm that is unstable without its drives
  (whose open-loop ``replay`` diverges whatever the engine does) is checked as closely as a stable one:
  what is left is the local error of one interval, which the integrator bounds. All shots step
  together (one ``pin.abaInParallel`` per Runge-Kutta stage over all of them), with the
  Dormand-Prince 5th-order formula (:data:`DOPRI5`) at fixed steps; the steps per interval are doubled
  from one until a run and the run at half its step agree within :data:`SHOOTING_TOL`, and the rows'
  error bar is :data:`REPLAY_MARGIN` times their largest difference (:func:`replay_error_bar`, as the
  replay's). Only samples with a continuous motion; the first sample is the exact start state; at a
  restart (the paper path's corner) the shot ends on the left-hand state, as the replay's first segment.
* ``paper-torques`` - the paper's M1, M2 (kinetostatics, variant ``x-component``, which agrees with
  RNEA) computed from the samples, mapped to joint torques tau = (M1 + M2, M2), held constant over each
  sample interval, open loop from the samples' state at k = 0. Hold alignment: the torque of sample k
  acts on the interval (t_k-1, t_k] that ENDS at k, because eq. 17's eps_k = FV*(omega_k - omega_k-1)
  is the change of speed over that interval (a precomputed open-loop table may do this; holding tau_k
  over [t_k, t_k+1) would add one more sample of delay). tau_0 (at rest, eps_0 = 0) holds k = 0.
  Needs a torque at every sample: samples with an impulse (``a_defined`` False) give no series.
  The paper's planar 2R arm only (``NotApplicableError`` otherwise).
* ``free-coast`` - no torques, no gravity (cg = 0), no load (RT = 0), through the samples' state at
  k = 1 (integrated forward to the last sample and backward to k = 0): the kinetic energy must stay
  constant, the situation Method 1's eq. 15 assumes.
* ``servo`` - joint PD drives tracking the samples (gains: :class:`dynval.settings.Servo`,
  Kp = diag(M(q0))*omega_n^2, Kd = 2*zeta*omega_n*diag(M(q0)), relative coordinates), with the RNEA
  feed-forward of the plan when ``settings.servo.feedforward``; closed loop from the samples' state at
  k = 0. Set-points: on samples with a continuous motion, that motion (q, v and RNEA at t; no restart at
  a corner: the servo carries its state through); otherwise the positions interpolated linearly between
  samples, the speed v_k and the feed-forward RNEA(q_k, v_k, a_k) held over (t_k-1, t_k] (as above).

Series, at the samples k: ``omega1``, ``omega2`` and ``eps1``, ``eps2`` (rad/s, rad/s^2) in ABSOLUTE
coordinates for the paper's arms (the paper's link speeds, what the methods' omega^D are), ``joint``
coordinates for other arms (rotating joints only, numbered by their velocity index as Method 1 does);
``xC``, ``yC`` (m, the frame ``C``, paper arms); ``T`` (J). eps at a sample is the acceleration the
torque acting up to that sample gives there (the left-hand value where the torque jumps).

Targets (:data:`dynval.metrics.TARGET_SOURCE`, ``plan``): each scenario also returns what its series
should equal: variant ``path`` - the samples' own omega, eps, C and T (replay, paper-torques, servo);
variant ``coast`` - T held at its value at k = 1 (free-coast). The study compares each with the
reference's own series: those rows are the drift of C from the path, the servo's speed error, the
coast's energy drift (``max_rel_error`` is then the relative drift). The coast's target carries an error
bar as the replay's does (a second run at :data:`REPLAY_CHECK`, :data:`COAST_HOW`). Targets whose rows inform rather
than judge the engine carry the reason in ``Series.informational`` (:func:`informational`: the open-loop
replay, the paper's torques, the servo on held set-points or across a velocity jump); the study's
``simulations`` verdict is made of the others (the shooting replay, the free coast, the servo on a smooth
exact motion). The judged servo's rows are each judged to the study's relative tolerance times the plan's
size (:func:`servo_targets`); a row beyond it is checked by a second run at :data:`SERVO_CHECK`, whose
difference from the first bounds the integrator's error (:func:`servo_checked`).

The replay's targets carry their own error bar (``Series.tolerance``, with a ``row_note``): the replay
is open loop, and an arm without its drives may amplify every step's integration error enormously
(the Panda on a 2 s quintic reach: its linearized motion has eigenvalues up to ~11 1/s, a perturbation
of the start state grows ~1.5e8 times over the 2 s, and DOP853 at rtol 1e-10 ends ~5e-5 rad/s^2 from
the plan although each step is within ~0.1 of the requested tolerance; the mass matrix's condition
number, 400-700, plays no part: ABA(RNEA(a)) = a to 6e-14). The global error is estimated by a second
run at :data:`REPLAY_CHECK` and the rows are judged by the larger of the study's tolerance and
:data:`REPLAY_MARGIN` times that estimate (:func:`replay_error_bar`). eps is ABA at the integrated
state, never a derivative of it, so it carries the state's error times ABA's sensitivity, nothing more.

A failed integration (the solver's own failure or warning, a state that is no longer finite, or more
evaluations of the dynamics than one simulation may spend, :data:`~dynval.limits.EVALUATIONS`: an open-loop
arm diverging over a long trajectory takes ever smaller steps) leaves the samples from that piece on
undefined, with the time and the solver's message in ``why_undefined``; nothing of it reaches the terminal.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..coordinates import forces_absolute_to_relative, relative_to_absolute
from ..errors import NotApplicableError, SettingsError
from ..limits import EVALUATIONS
from ..methods.bodies import rotating_joints
from ..methods.kinetostatics import kinetostatics_arrays
from ..methods.planar2r import Planar2R, planar_loads
from ..metrics import TARGET_SOURCE, Series
from ..robots import Robot, with_gravity
from ..settings import Settings
from ..trajectories import Samples
from .dop853 import solve as dop853_solve
from .batched import aba_batch, has_mimic, kinetic_energy, load_model, rnea_batch
from .rnea import joint_torques

SCENARIOS = ("replay", "shooting", "paper-torques", "free-coast", "servo")

#: The integrator (method, rtol, atol; :func:`solve_piece`) per scenario and kind of piece (atol on q in rad, v in rad/s):
#: ``smooth`` = a segment of a continuous motion or a coast, ``held`` = one sample interval under a held
#: torque or set-point. The servo's closed loop is mildly stiff (with gains diag(M)*omega_n^2 the coupled
#: loop frequencies are up to ~2.3*omega_n on the paper's arm), where LSODA (switching to BDF) needs a
#: third of DOP853's work; its 0.02 s held intervals are too short for LSODA's start-up, and there 1e-8
#: keeps the servo's own error below 1e-10 rad and 1e-8 rad/s (against 1e-12 runs), far below the
#: millimetres and tenths of rad/s it deviates from the plan.
INTEGRATORS = {
    "replay": {"smooth": ("DOP853", 1e-10, 1e-12)},
    "paper-torques": {"held": ("DOP853", 1e-10, 1e-12)},
    "free-coast": {"smooth": ("DOP853", 1e-10, 1e-12)},
    "servo": {"smooth": ("LSODA", 1e-10, 1e-12), "held": ("DOP853", 1e-8, 1e-10)},
}

#: The replay's second run, whose difference from the first estimates the first's global integration
#: error (see :func:`replay_error_bar`): the same method at 100 times tighter tolerances.
REPLAY_CHECK = {"smooth": ("DOP853", 1e-12, 1e-14)}
#: The judged servo's second run, made only when one of its rows leaves its bar (:func:`servo_checked`): the
#: same method at 100 times tighter tolerances.
SERVO_CHECK = {"smooth": ("LSODA", 1e-12, 1e-14)}
#: A replay row's own tolerance = this times the estimated global error (the margin covers the second
#: run's own error, ~1 % of the first's where the error scales with the tolerance).
REPLAY_MARGIN = 2.0
#: ... given only while it is at most this fraction of the plan's largest |value| (beyond it the
#: open-loop integration no longer follows the motion closely enough to check the pipeline).
REPLAY_RESOLUTION = 1e-3

#: The shooting replay's scheme (:func:`shoot`): the Dormand-Prince 5th-order Runge-Kutta formula (c, A, b;
#: its 4th-order companion is not used), fixed steps, every shot stepping together.
DOPRI5 = (
    (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0),
    ((), (1 / 5,), (3 / 40, 9 / 40), (44 / 45, -56 / 15, 32 / 9),
     (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
     (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656)),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
#: The steps per shot are doubled (1, 2, 4, ...) until a run and the run at half its step differ by at most
#: atol + rtol * |y| in every state component (rad, rad/s; as the replay's DOP853 tolerances), or until
#: :data:`SHOOTING_MAX_STEPS`.
SHOOTING_TOL = (1e-10, 1e-12)
SHOOTING_MAX_STEPS = 64

#: What the free coast's error bar is (its note; :func:`replay_error_bar` adds the estimate): a coast keeps
#: its kinetic energy exactly, so any drift is the integrator's, e.g. 1.1e-6 J of the 6.7e3 J of the paper's
#: arm on its speed law (1.6e-10 relative, the integrator's rtol 1e-10), beyond an absolute 1e-6 J.
COAST_HOW = ("a free coast keeps its kinetic energy exactly, so its drift is the integrator's; its global error, "
             "estimated as the largest difference from a second run ({} at rtol {:g}, atol {:g})"
             .format(*REPLAY_CHECK["smooth"]))

#: The end-effector frame whose x, y are reported (the paper's point C).
TIP_FRAME = "C"

Torque = Callable[[float, np.ndarray, np.ndarray], np.ndarray]

#: What the report says about the forward-dynamics references (the paper's study prints them).
REPORT_NOTES = (
    "Forward dynamics (`aba-*`): Pinocchio's ABA with gravity and the load at C, integrated by DOP853 "
    "(scipy solve_ivp's scheme and step control, rtol 1e-10, atol 1e-12; the servo: scipy's LSODA at the same "
    "tolerances on smooth runs, DOP853 at rtol 1e-8, atol 1e-10 on held intervals), restarted wherever the "
    "torque jumps. omega, eps are the ABSOLUTE link speeds (as the methods' omega^D); eps at a sample is the "
    "acceleration under the torque acting up to it.",
    "`aba-replay` (on `exact` only): the exact path's RNEA torque evaluated at the integrator's t, open loop, "
    "each segment from its exact start state (k 0..50, then k 50..100 from the right-hand state at the corner); "
    "open loop, its integration errors grow with the arm's own motion, so each of its `plan` rows is judged by "
    "the larger of the study's tolerance and twice the integrator's global error, estimated by a second run at "
    "rtol 1e-12, atol 1e-14 (the row's note gives the estimate). "
    "`aba-shooting` (on `exact` only): the same torques, each sample interval integrated alone from the exact "
    "state at its start (all intervals together, Dormand-Prince 5 at fixed steps, doubled until two runs agree "
    "within rtol 1e-10, atol 1e-12) and compared with the next sample: a local error the integrator bounds, "
    "so an arm that is unstable open loop is checked as closely as a stable one; its rows' error bar is twice "
    "the difference from the shots at half the step (the row's note gives it). "
    "`aba-paper-torques` (on `paper-fd` only): the paper's M1, M2 (kinetostatics `x-component`) as joint "
    "torques (M1 + M2, M2), sample k's torque held over the interval (t_k-1, t_k] that ends at k (eq. 17's "
    "eps_k is the change of speed over that interval), open loop from the state at k = 0. `aba-free-coast`: no "
    "torque, cg = 0, RT = 0, through the samples' state at k = 1 (forward and backward). `aba-servo`: joint "
    "PD, Kp = diag(M(q0))*omega_n^2, Kd = 2*zeta*omega_n*diag(M(q0)) (relative coordinates; omega_n, zeta and "
    "the RNEA feed-forward switch in the settings), from the state at k = 0, tracking the exact motion on "
    "`exact` and, on `paper-fd`, the positions interpolated linearly between samples with v_k and the "
    "feed-forward held over (t_k-1, t_k].",
    "Rows with source `plan` compare a forward-dynamics reference with the motion it was asked to follow "
    "(variant `path`: the samples' own C, omega, eps and T; variant `coast`: T constant at its k = 1 value): "
    "their max |error| is the drift of C from the path, the servo's speed error, the coast's energy drift "
    "(max rel error = relative drift).",
)


def require_aba(model, what: str) -> None:
    """Refuse (``NotApplicableError``) to call Pinocchio's ABA on a model with mimic joints."""
    if has_mimic(model):
        raise NotApplicableError(f"{what}: Pinocchio's ABA does not take mimic joints (abaInParallel crashes on "
                                 "them); dynval's forward dynamics solves M a = tau - h instead")


class Chart:
    """Steps on the configuration manifold of a model whose joints have one degree of freedom each.

    ``advance(q, dq)`` is the configuration reached from q (nq,) or (S, nq) by the displacement dq (nv,) or
    (S, nv) (rad, m) and ``diff(q0, q1)`` the displacement from q0 to q1: q + dq and q1 - q0 when nq = nv,
    Pinocchio's ``integrate``/``difference`` otherwise (a continuous joint stores (cos, sin): its
    displacement turns the pair; a free sum of (cos, sin) would leave the unit circle). For 1-dof joints
    the displacements add, advance(advance(q, a), b) = advance(q, a + b), so integrating the displacement
    from a fixed configuration (:func:`integrate`) or stepping Runge-Kutta stages with it (:func:`shoot`)
    is exact on the manifold.
    """

    def __init__(self, model) -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = model
        self.euclidean = int(model.nq) == int(model.nv)

    def advance(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        if self.euclidean:
            return q + dq
        q, dq = np.asarray(q, dtype=float), np.asarray(dq, dtype=float)
        if q.ndim == 1:
            return np.asarray(self.pin.integrate(self.model, q, dq))
        return np.array([self.pin.integrate(self.model, a, b) for a, b in zip(q, np.broadcast_to(dq, (len(q), dq.shape[-1])))])

    def diff(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        if self.euclidean:
            return q1 - q0
        q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
        if q0.ndim == 1 and q1.ndim == 1:
            return np.asarray(self.pin.difference(self.model, q0, q1))
        q0, q1 = np.broadcast_arrays(np.atleast_2d(q0), np.atleast_2d(q1))
        return np.array([self.pin.difference(self.model, a, b) for a, b in zip(q0, q1)])


class Arm:
    """A Pinocchio model with the study's gravity and load: forward and inverse dynamics of one state.

    The load (a world force F at a frame's origin) enters as its generalized force J(q)^T F, the same
    as RNEA's ``fext`` on the frame's parent joint (virtual work). It is evaluated with one RNEA call
    on the point-mass "load model" of :mod:`dynval.references.batched` (tau_load(q) = RNEA_load(q, 0, 0)
    = -J(q)^T F), which costs a microsecond instead of a forward-kinematics pass and a frame change
    per call; a test checks ``accel``/``torque`` against RNEA with ``fext`` as ``rnea.py`` passes it.

    Args:
        robot: the robot. gravity: m/s^2, world frame. load_frame, load_force: the load (N, world) at a
            frame's origin, or None for no load.
    """

    def __init__(self, robot: Robot, *, gravity: np.ndarray, load_frame: str | None, load_force: np.ndarray):
        import pinocchio as pin


        self.pin = pin
        self.model = with_gravity(robot.model, np.asarray(gravity, dtype=float))
        self.data = self.model.createData()
        self.zero = np.zeros(self.model.nv)
        self.mimic = has_mimic(self.model)
        if self.mimic:  # LAPACK's Cholesky factor and solve, as scipy's cho_factor/cho_solve call them
            from scipy.linalg.lapack import dpotrf, dpotrs  # scipy.linalg: only models with mimic joints

            self._potrf, self._potrs = dpotrf, dpotrs
        self.chart = Chart(self.model)
        self.load = None
        if load_frame is not None and np.any(np.asarray(load_force) != 0):
            if not self.model.existFrame(load_frame):
                raise SettingsError(f"{robot.name}: no frame {load_frame!r} for the load", frame=load_frame)
            self.load = load_model(self.model, load_frame, np.asarray(load_force, dtype=float))
            self.load_data = self.load.createData()

    def load_torque(self, q: np.ndarray) -> np.ndarray:
        """The joint torques (N*m) that balance the load at configuration q: -J(q)^T F."""
        if self.load is None:
            return self.zero
        return self.pin.rnea(self.load, self.load_data, q, self.zero, self.zero)

    def accel(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """ABA: the joint accelerations (rad/s^2) under tau (N*m), gravity and the load.

        A model with mimic joints (which Pinocchio's ABA does not take) solves M(q) a = tau - h(q, v) with
        CRBA's M and RNEA's h = C v + g of the coupled coordinates instead (Cholesky of the SPD M, from its
        upper triangle: LAPACK's potrf and potrs called as scipy's cho_factor and cho_solve call them, without
        their per-call checks; a non-finite result is the caller's to refuse)."""
        pin = self.pin
        if self.load is not None:
            tau = tau - pin.rnea(self.load, self.load_data, q, self.zero, self.zero)
        if not self.mimic:
            return pin.aba(self.model, self.data, q, v, tau).copy()
        mass = pin.crba(self.model, self.data, q)
        factor, info = self._potrf(mass, lower=0, clean=0, overwrite_a=0)
        if info > 0:
            raise np.linalg.LinAlgError(f"{info}-th leading minor of the mass matrix is not positive definite")
        rhs = tau - pin.rnea(self.model, self.data, q, v, self.zero)
        return self._potrs(factor, rhs, lower=0, overwrite_b=0)[0]

    def torque(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """RNEA: the joint torques (N*m) that give accelerations a (rad/s^2) under gravity and the load."""
        tau = np.array(self.pin.rnea(self.model, self.data, q, v, a))
        return tau if self.load is None else tau + self.load_torque(q)


@dataclass(frozen=True)
class Piece:
    """One integration piece: from t0 to t1 (s; t1 < t0 integrates backward) under ``torque``.

    ``ks``: the sample indices whose states this piece gives (times in [t0, t1]); ``start``: the state
    [q, v] to start from, or None to continue from the previous piece's end state; ``kind``: ``smooth``
    or ``held`` (which integrator settings apply, :data:`INTEGRATORS`).
    """

    t0: float
    t1: float
    ks: np.ndarray
    torque: Torque
    start: np.ndarray | None = None
    kind: str = "smooth"


@dataclass(frozen=True)
class Simulation:
    """States at the samples: q, v, a (N, nv; relative coordinates), ``defined`` (N,) and why not."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    defined: np.ndarray
    why_undefined: str = ""


def solve_piece(rhs: Callable[[float, np.ndarray], np.ndarray], t0: float, t1: float, y0: np.ndarray, *,
                method: str, rtol: float, atol: float, t_eval: np.ndarray | None, first_step: float | None = None):
    """One run of an integrator from t0 to t1 (s): ``DOP853`` by :func:`dynval.references.dop853.solve`
    (solve_ivp's steps and numbers, without importing scipy.integrate), any other ``method`` by scipy's
    ``solve_ivp``. The result has solve_ivp's fields ``t``, ``y``, ``status``, ``message``."""
    if method == "DOP853":
        return dop853_solve(rhs, t0, t1, y0, rtol=rtol, atol=atol, t_eval=t_eval, first_step=first_step)
    from scipy.integrate import solve_ivp  # 0.6 s to import (scipy.special, optimize): only for LSODA

    options = {} if first_step is None else {"first_step": first_step}
    return solve_ivp(rhs, (t0, t1), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval, **options)


def integrate(arm: Arm, pieces: Sequence[Piece], t: np.ndarray, nv: int,
              integrators: dict[str, tuple[str, float, float]]) -> Simulation:
    """Integrate the pieces in order (``integrators[piece.kind]`` = solve_ivp's method, rtol, atol); the
    states and ABA accelerations at their samples.

    The integrated state is [q, v] where nq = nv; otherwise (continuous joints) it is [dq, v], the
    displacement from the piece's start configuration on the manifold (:class:`Chart`), so that every
    configuration the integrator sees is Pinocchio's (unit (cos, sin) pairs).
    A piece that reports only its end sample (a held-torque interval) takes the integrator's end state
    and hands its last step size on as the next piece's first step; others use dense output at the
    sample times.
    """
    budget = EVALUATIONS.value()
    spent = 0
    n = len(t)
    nq = int(arm.model.nq)
    chart = arm.chart
    q = np.zeros((n, nq))
    v = np.zeros((n, nv))
    a = np.zeros((n, nv))
    defined = np.zeros(n, dtype=bool)
    y = None  # the state [q (nq), v (nv)]
    why = ""
    step = None
    for piece in pieces:
        y = piece.start if piece.start is not None else y
        ks = np.asarray(piece.ks, dtype=int)
        if piece.t1 == piece.t0:
            states = np.repeat(y[None, :], len(ks), axis=0)
        else:
            torque = piece.torque
            base = None if chart.euclidean else y[:nq]  # the chart's origin: this piece's start

            def point(local: np.ndarray, base: np.ndarray | None = base) -> np.ndarray:
                return local if base is None else chart.advance(base, local)

            def rhs(time: float, state: np.ndarray) -> np.ndarray:
                nonlocal spent
                spent += 1
                if spent > budget:
                    raise _Budget(time)
                qq, vv = point(state[:nv]), state[nv:]
                acc = arm.accel(qq, vv, torque(time, qq, vv))
                if not np.isfinite(acc).all():  # scipy's step control would loop on NaN: stop here
                    raise _NotFinite(time)
                return np.concatenate((vv, acc))

            method, rtol, atol = integrators[piece.kind]

            span = abs(piece.t1 - piece.t0)
            end_only = len(ks) == 1 and t[ks[0]] == piece.t1
            y0 = y if base is None else np.concatenate((np.zeros(nv), y[nq:]))
            between = f"the integrator ({method}) failed between t = {piece.t0:.6g} s and {piece.t1:.6g} s"
            try:  # the solver's own warnings (LSODA's, numpy's on a diverging state) end the piece, said in why
                with warnings.catch_warnings(record=True) as heard, \
                        np.errstate(over="warn", invalid="warn", divide="warn", under="ignore"):
                    warnings.simplefilter("always")
                    sol = solve_piece(rhs, piece.t0, piece.t1, y0, method=method, rtol=rtol, atol=atol,
                                      t_eval=None if end_only else t[ks],
                                      first_step=min(step, span) if step else None)
            except _NotFinite as exc:
                why = f"{between}: the state's derivative is not finite at t = {exc.args[0]:.6g} s"
                break
            except _Budget as exc:
                why = (f"the integration stopped at t = {exc.args[0]:.6g} s after {budget:,} evaluations of the "
                       f"dynamics, the limit of one simulation ({EVALUATIONS.how()})")
                break
            got = sol.y[:, -1:] if end_only else sol.y
            if sol.status != 0 or got.shape[1] != len(ks) or not np.all(np.isfinite(got)) or heard:
                reached = float(sol.t[-1]) if len(sol.t) else piece.t0
                said = "; ".join(dict.fromkeys(" ".join(str(w.message).split()) for w in heard))
                why = f"{between} (reached {reached:.6g} s): " + "; ".join(
                    filter(None, (" ".join(str(sol.message).split()) if sol.status != 0 else "", said)))
                break
            states = got.T if base is None else np.array([np.concatenate((point(s[:nv]), s[nv:])) for s in got.T])
            y = states[-1]
            step = float(abs(sol.t[-1] - sol.t[-2])) if end_only and len(sol.t) > 1 else None
        for k, state in zip(ks, states):
            q[k], v[k] = state[:nq], state[nq:]
            a[k] = arm.accel(q[k], v[k], piece.torque(float(t[k]), q[k], v[k]))
            defined[k] = True
    return Simulation(q, v, a, defined, why)


# --- the drives -----------------------------------------------------------------------------------


def _zero_torque(nv: int) -> Torque:
    zero = np.zeros(nv)
    return lambda t, q, v: zero


def _held(tau: np.ndarray) -> Torque:
    tau = np.array(tau, dtype=float)
    return lambda t, q, v: tau


def _hold_pieces(samples: Samples, torque_at: Callable[[int], Torque]) -> list[Piece]:
    """Sample k's torque over (t_k-1, t_k]; k = 0 is the start state (torque_at(0) gives its eps)."""
    start = np.concatenate([samples.q[0], samples.v[0]])
    t = samples.t
    pieces = [Piece(float(t[0]), float(t[0]), np.array([0]), torque_at(0), start, kind="held")]
    pieces += [Piece(float(t[k - 1]), float(t[k]), np.array([k]), torque_at(k), kind="held")
               for k in range(1, samples.n)]
    return pieces


def _segment_ks(motion, k0: int, k1: int, first: bool) -> np.ndarray:
    """Samples a motion segment reports: k0..k1 for the first, k0+1..k1 after (k0 ends the previous one)."""
    return np.arange(k0 if first else k0 + 1, k1 + 1)


def _motion_torque(arm: Arm, motion, segment: int) -> Torque:
    """RNEA of the motion at the integrator's t (the exact torque of the segment)."""
    def torque(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        qr, vr, ar = motion.state(t, segment)
        return arm.torque(qr, vr, ar)

    return torque


def replay_pieces(arm: Arm, samples: Samples, motion) -> list[Piece]:
    """Open-loop exact torques, each segment from its own exact start state."""
    pieces = []
    for i, (k0, k1) in enumerate(motion.segments):
        q0, v0, _ = motion.state(float(samples.t[k0]), i)
        pieces.append(Piece(float(samples.t[k0]), float(samples.t[k1]), _segment_ks(motion, k0, k1, i == 0),
                            _motion_torque(arm, motion, i), np.concatenate([q0, v0])))
    return pieces


# --- the shooting replay: every sample interval from the motion, all shots stepping together ------------

class BatchArm:
    """:class:`Arm`'s ABA and RNEA on many states at once (``pin.abaInParallel``/``rneaInParallel``, one
    thread, pools kept): arrays (S, nq) / (S, nv), SI, the same gravity and load as the arm."""

    def __init__(self, arm: Arm) -> None:
        import pinocchio as pin

        self.arm = arm
        self.pool = pin.ModelPool(arm.model, 1)
        self.load_pool = pin.ModelPool(arm.load, 1) if arm.load is not None else None

    def load_torque(self, q: np.ndarray) -> np.ndarray:
        """-J(q)^T F (S, nv), as :meth:`Arm.load_torque`."""
        zeros = np.zeros((len(q), self.arm.model.nv))
        return rnea_batch(self.arm.load, q, zeros, zeros, pool=self.load_pool)

    def accel(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """ABA (S, nv) under tau, gravity and the load, as :meth:`Arm.accel`."""
        if self.arm.load is not None:
            tau = tau - self.load_torque(q)
        return aba_batch(self.arm.model, q, v, tau, pool=self.pool)

    def torque(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """RNEA (S, nv) under gravity and the load, as :meth:`Arm.torque`."""
        tau = rnea_batch(self.arm.model, q, v, a, pool=self.pool)
        return tau if self.arm.load is None else tau + self.load_torque(q)


def shoot(accel: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray], t0: np.ndarray, h: np.ndarray,
          q0: np.ndarray, v0: np.ndarray, steps: int, *,
          advance: Callable[[np.ndarray, np.ndarray], np.ndarray] = np.add) -> tuple[np.ndarray, np.ndarray]:
    """Integrate independent shots together: shot i from (q0[i], v0[i]) at t0[i] over h[i] s (times in s,
    q in rad or m, v in rad/s or m/s) in ``steps`` equal steps of :data:`DOPRI5`.

    ``accel(t (S,), q (S, nq), v (S, nv)) -> (S, nv)`` is the joint acceleration of every shot at its own
    time (one batched ABA per stage). ``advance(q, dq)``: the configuration reached by a displacement
    (:meth:`Chart.advance`; q + dq by default, nq = nv). Returns the end states (q (S, nq), v (S, nv)).
    """
    c, A, b = DOPRI5
    dt = (np.asarray(h, dtype=float) / steps)[:, None]
    q, v = np.array(q0, dtype=float), np.array(v0, dtype=float)

    def combine(weights, ks):
        return sum(w * k for w, k in zip(weights, ks) if w)

    for i in range(steps):
        t = t0 + i * dt[:, 0]
        kq: list[np.ndarray] = []
        kv: list[np.ndarray] = []
        for cs, row in zip(c, A):
            qs = advance(q, dt * combine(row, kq)) if row else q
            vs = v + dt * combine(row, kv) if row else v
            kq.append(vs)
            kv.append(accel(t + cs * dt[:, 0], qs, vs))
        q = advance(q, dt * combine(b, kq))
        v = v + dt * combine(b, kv)
    return q, v


def shooting(robot: Robot, samples: Samples, *, settings: Settings) -> tuple[Simulation, Simulation, int] | None:
    """The shooting replay's states at the samples, and the same shots at half the step (its error estimate).

    Every sample interval (k-1, k] of every smooth segment of ``samples.motion`` is one shot: it
    starts on the motion (its exact state at t_k-1) and integrates ABA under the motion's exact RNEA torque
    (evaluated at the integrator's t) to t_k; sample k gets the shot's end state, and eps_k = ABA there
    under the torque at t_k. The first segment's first sample is its exact start state. All shots step
    together (:func:`shoot`); their steps are doubled from one per interval until two runs agree within
    :data:`SHOOTING_TOL` (or :data:`SHOOTING_MAX_STEPS`). Returns (the run, the run at half its step, its
    steps per interval), or None without a continuous motion.
    """
    motion = samples.motion
    if motion is None:
        return None
    _check_robot(robot, "shooting")
    load_frame = settings.load.frame if settings.load is not None else None
    batch = BatchArm(Arm(robot, gravity=settings.gravity_vector, load_frame=load_frame,
                         load_force=settings.load_force))
    t, nq, nv = samples.t, robot.model.nq, robot.model.nv
    advance = batch.arm.chart.advance
    start = np.concatenate([np.arange(k0, k1) for k0, k1 in motion.segments])
    segment = np.concatenate([np.full(k1 - k0, i) for i, (k0, k1) in enumerate(motion.segments)])

    def exact(times: np.ndarray, seg: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        out = [np.empty((len(times), n)) for n in (nq, nv, nv)]
        for i in np.unique(seg):
            mask = seg == i
            for whole, part in zip(out, motion.state(times[mask], int(i))):
                whole[mask] = part
        return out[0], out[1], out[2]

    def accel(times: np.ndarray, q: np.ndarray, v: np.ndarray, seg: np.ndarray = segment) -> np.ndarray:
        return batch.accel(q, v, batch.torque(*exact(times, seg)))

    q0, v0, _ = exact(t[start], segment)
    rtol, atol = SHOOTING_TOL
    steps = 1
    own = shoot(accel, t[start], t[start + 1] - t[start], q0, v0, steps, advance=advance)
    while True:
        again = shoot(accel, t[start], t[start + 1] - t[start], q0, v0, 2 * steps, advance=advance)
        gap = max(float(np.max(np.abs(x - y) - (atol + rtol * np.abs(y)), initial=-1.0))
                  for x, y in zip(own, again))
        if not gap > 0 or 2 * steps >= SHOOTING_MAX_STEPS:  # NaN (a shot that blew up) ends it too
            break
        steps *= 2
        own = again
    first = motion.segments[0][0]
    ks = np.concatenate([[first], start + 1])
    seg_k = np.concatenate([[0], segment])
    q_first, v_first, _ = exact(t[[first]], np.array([0]))
    runs = []
    for q_end, v_end in (own, again):
        q = np.zeros((samples.n, nq))
        v = np.zeros((samples.n, nv))
        a = np.zeros((samples.n, nv))
        q[ks] = np.concatenate([q_first, q_end])
        v[ks] = np.concatenate([v_first, v_end])
        a[ks] = accel(t[ks], q[ks], v[ks], seg_k)
        defined = np.zeros(samples.n, dtype=bool)
        defined[ks] = np.all(np.isfinite(q[ks]), axis=1) & np.all(np.isfinite(v[ks]), axis=1) & \
            np.all(np.isfinite(a[ks]), axis=1)
        q[~defined], v[~defined], a[~defined] = 0.0, 0.0, 0.0
        bad = [int(samples.k[k]) for k in ks if not defined[k]]
        why = (f"the shot ending there did not stay finite ({len(bad)} samples, first k = {bad[0]})" if bad else "")
        runs.append(Simulation(q, v, a, defined, why))
    return runs[0], runs[1], steps


def paper_torques(robot: Robot, samples: Samples, settings: Settings) -> np.ndarray:
    """The paper's M1, M2 (kinetostatics ``x-component``) as joint torques (N, 2): tau = (M1 + M2, M2)."""

    if samples.phi is None:
        raise NotApplicableError("aba-paper-torques: the paper's torques exist for its planar 2R arm only")
    p = Planar2R.from_robot(robot)
    gy, rt = planar_loads(settings, robot.name)
    out = kinetostatics_arrays(p, samples.phi, samples.omega, samples.eps, gy=gy, rt=rt, variant="x-component")
    return forces_absolute_to_relative(np.stack([out["M1"], out["M2"]], axis=1))


def servo_gains(robot: Robot, q0: np.ndarray, settings: Settings) -> tuple[np.ndarray, np.ndarray]:
    """Kp (N*m/rad) and Kd (N*m*s/rad) per joint: diag(M(q0)) * omega_n^2 and 2*zeta*omega_n*diag(M(q0))."""
    import pinocchio as pin

    model = robot.model
    m = np.array(pin.crba(model, model.createData(), np.asarray(q0, dtype=float)))
    d = np.diag(m).copy()
    s = settings.servo
    return d * s.omega_n**2, 2.0 * s.zeta * s.omega_n * d


def servo_pieces(robot: Robot, arm: Arm, samples: Samples, settings: Settings) -> list[Piece]:
    """PD (+ RNEA feed-forward) tracking the samples; set-points as the module docstring says."""
    kp, kd = servo_gains(robot, samples.q[0], settings)
    ff_on = settings.servo.feedforward
    nv = samples.v.shape[1]
    chart = arm.chart
    motion = samples.motion
    start = np.concatenate([samples.q[0], samples.v[0]])
    if motion is not None:
        pieces = []
        for i, (k0, k1) in enumerate(motion.segments):
            def torque(t: float, q: np.ndarray, v: np.ndarray, segment: int = i) -> np.ndarray:
                qr, vr, ar = motion.state(t, segment)
                pd = kp * chart.diff(q, qr) + kd * (vr - v)
                return pd + arm.torque(qr, vr, ar) if ff_on else pd

            pieces.append(Piece(float(samples.t[k0]), float(samples.t[k1]), _segment_ks(motion, k0, k1, i == 0),
                                torque, start if i == 0 else None))
        return pieces
    if ff_on:

        if not samples.a_defined.all():
            bad = int(samples.k[np.argmin(samples.a_defined)])
            raise _Skip(f"the feed-forward torque does not exist at k = {bad} (an impulse)")
        ff = joint_torques(robot, samples.q, samples.v, samples.a, settings=settings)
    else:
        ff = np.zeros((samples.n, nv))
    t = samples.t

    def torque_at(k: int) -> Torque:
        # ff_k + Kp*(q_ref(t) - q) + Kd*(v_k - v) with q_ref(t) = q_k-1 + (t - t_k-1)*slope: where nq = nv as
        # c0 + c1*t - Kp*q (the same sum, fewer operations per call), else on the manifold (Chart)
        k_prev = max(k - 1, 0)
        span = float(t[k] - t[k_prev])
        step = chart.diff(samples.q[k_prev], samples.q[k])
        slope = np.zeros(nv) if span == 0 else step / span
        if not chart.euclidean:
            hold = ff[k] + kd * samples.v[k]
            q_prev, t_prev = samples.q[k_prev], float(t[k_prev])

            def torque(time: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
                ref = chart.advance(q_prev, (time - t_prev) * slope)
                return hold + kp * chart.diff(q, ref) - kd * v

            return torque
        q_at_zero = samples.q[k] - float(t[k]) * slope  # q_ref extrapolated to t = 0
        c0 = ff[k] + kp * q_at_zero + kd * samples.v[k]
        c1 = kp * slope

        def torque(time: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
            return c0 + c1 * time - kp * q - kd * v

        return torque

    return _hold_pieces(samples, torque_at)


def coast_pieces(samples: Samples) -> list[Piece]:
    """No torque through the state at k = 1: backward to k = 0, forward to the last sample."""
    if samples.n < 2:
        raise NotApplicableError("aba-free-coast: needs at least two samples (it starts at k = 1)")
    nv = samples.v.shape[1]
    start = np.concatenate([samples.q[1], samples.v[1]])
    t = samples.t
    zero = _zero_torque(nv)
    return [Piece(float(t[1]), float(t[0]), np.array([0]), zero, start),
            Piece(float(t[1]), float(t[-1]), np.arange(1, samples.n), zero, start)]


class _Budget(Exception):
    """The simulation has spent :data:`~dynval.limits.EVALUATIONS` evaluations of the dynamics (args: the time, s)."""


class _NotFinite(Exception):
    """The right-hand side gave a non-finite derivative (args: the time, s)."""


class _Skip(Exception):
    """A scenario that has nothing to say on these samples (no series for this sampling)."""


# --- series -----------------------------------------------------------------------------------------


def _check_robot(robot: Robot, scenario: str) -> None:
    if robot.closures:
        raise NotApplicableError(f"aba-{scenario}: {robot.name} has loop closures; the tree's ABA does not "
                                 "hold them (the `constraint` reference does)")
    if any(int(j.nv) > 1 for j in robot.model.joints):
        raise NotApplicableError(f"aba-{scenario}: {robot.name} has joints of several degrees of freedom; the "
                                 "integration on the manifold (Chart) is written for 1-dof joints")


def _speed_columns(robot: Robot, samples: Samples) -> tuple[list[int], list[int], str]:
    """(columns of v to report, their quantity numbers, coordinates)."""
    if samples.phi is not None:
        n = samples.q.shape[1]
        return list(range(n)), list(range(1, n + 1)), "absolute"

    cols = [iv for _, iv in rotating_joints(robot.model)]
    return cols, [c + 1 for c in cols], "joint"


def kinematic_series(robot: Robot, samples: Samples, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, source: str,
                     variant: str, defined: np.ndarray, a_defined: np.ndarray, why: str = "",
                     why_a: str = "") -> list[Series]:
    """omega_i, eps_i (absolute for the paper's arms), xC, yC (frame C, paper arms) and T of states."""
    import pinocchio as pin


    cols, numbers, coords = _speed_columns(robot, samples)
    if coords == "absolute":
        speeds, accs = relative_to_absolute(v), relative_to_absolute(a)
    else:
        speeds, accs = v, a
    common = dict(source=source, variant=variant, sampling=samples.sampling, coordinates=coords, k=samples.k,
                  t=samples.t)
    why_eps = "; ".join(w for w in (why, why_a) if w)
    out = []
    for col, number in zip(cols, numbers):
        out.append(Series(quantity=f"omega{number}", unit="rad/s", values=speeds[:, col], defined=defined,
                          why_undefined=why, **common))
        out.append(Series(quantity=f"eps{number}", unit="rad/s^2", values=accs[:, col], defined=defined & a_defined,
                          why_undefined=why_eps, **common))
    model = robot.model
    if samples.phi is not None and model.existFrame(TIP_FRAME):
        data = model.createData()
        fid = model.getFrameId(TIP_FRAME)
        xy = np.zeros((samples.n, 2))
        for i in range(samples.n):
            pin.framesForwardKinematics(model, data, q[i])
            xy[i] = data.oMf[fid].translation[:2]
        out.append(Series(quantity="xC", unit="m", values=xy[:, 0], defined=defined, why_undefined=why, **common))
        out.append(Series(quantity="yC", unit="m", values=xy[:, 1], defined=defined, why_undefined=why, **common))
    energy = kinetic_energy(model, q, v)
    out.append(Series(quantity="T", unit="J", values=energy, defined=defined, why_undefined=why, **common))
    return out


def plan_series(robot: Robot, samples: Samples) -> list[Series]:
    """The target ``plan``/``path``: the samples' own omega, eps, C and T."""

    ok = np.ones(samples.n, dtype=bool)
    return kinematic_series(robot, samples, samples.q, samples.v, samples.a, source=TARGET_SOURCE, variant="path",
                            defined=ok, a_defined=samples.a_defined,
                            why_a="the plan's acceleration is an impulse there")


def coast_target(robot: Robot, samples: Samples) -> Series:
    """The target ``plan``/``coast``: T (J) held at its value at k = 1 on every sample."""
    import pinocchio as pin


    q1, v1 = np.asarray(samples.q[1], dtype=float), np.asarray(samples.v[1], dtype=float)
    t1 = 0.5 * float(v1 @ np.array(pin.crba(robot.model, robot.model.createData(), q1)) @ v1)
    coords = "absolute" if samples.phi is not None else "joint"
    return Series(quantity="T", unit="J", source=TARGET_SOURCE, variant="coast", sampling=samples.sampling,
                  coordinates=coords, k=samples.k, t=samples.t, values=np.full(samples.n, t1))


def simulate(robot: Robot, samples: Samples, *, settings: Settings, scenario: str,
             integrators: dict[str, tuple[str, float, float]] | None = None) -> Simulation | None:
    """The scenario's motion at the samples (relative coordinates), or None where it has none (see module).

    ``integrators``: the integrators' (method, rtol, atol; :func:`solve_piece`) per kind of piece instead of
    :data:`INTEGRATORS`' (the replay's error estimate runs with :data:`REPLAY_CHECK`).
    """
    if scenario not in SCENARIOS:
        raise SettingsError(f"unknown ABA scenario {scenario!r}: choose {', '.join(SCENARIOS)}", scenario=scenario)
    if scenario == "shooting":
        raise SettingsError("the shooting replay steps all its shots together: use shooting(), not simulate()",
                            scenario=scenario)
    _check_robot(robot, scenario)
    nv = robot.model.nv
    integrators = INTEGRATORS[scenario] if integrators is None else integrators
    if scenario == "free-coast":
        arm = Arm(robot, gravity=np.zeros(3), load_frame=None, load_force=np.zeros(3))
        return integrate(arm, coast_pieces(samples), samples.t, nv, integrators)
    load_frame = settings.load.frame if settings.load is not None else None
    arm = Arm(robot, gravity=settings.gravity_vector, load_frame=load_frame, load_force=settings.load_force)
    try:
        if scenario == "replay":
            motion = samples.motion
            if motion is None:
                return None
            pieces = replay_pieces(arm, samples, motion)
        elif scenario == "paper-torques":
            if not samples.a_defined.all():
                return None
            tau = paper_torques(robot, samples, settings)
            pieces = _hold_pieces(samples, lambda k: _held(tau[k]))
        else:
            pieces = servo_pieces(robot, arm, samples, settings)
    except _Skip:
        return None
    return integrate(arm, pieces, samples.t, nv, integrators)


def shooting_series(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``aba-shooting`` reference: the shots' omega, eps, (C,) T at the samples and the plan targets,
    each with the error bar of :func:`replay_error_bar` from the same shots at half the step."""
    shot = shooting(robot, samples, settings=settings)
    if shot is None:
        return []
    own, again, steps = shot
    source = "aba-shooting"
    why_a = "the plan's velocity jumps there: the shot ends on the left-hand state"
    series = kinematic_series(robot, samples, own.q, own.v, own.a, source=source, variant="", defined=own.defined,
                              a_defined=samples.a_defined, why=own.why_undefined, why_a=why_a)
    check = kinematic_series(robot, samples, again.q, again.v, again.a, source=source, variant="",
                             defined=again.defined, a_defined=samples.a_defined, why=again.why_undefined)
    how = (f"each shot starts on the motion at sample k - 1 and integrates one sample interval ({steps} "
           f"Dormand-Prince 5 step{'s' if steps > 1 else ''}); its integration error, estimated as the largest "
           f"difference from the same shots at {2 * steps} steps")
    cannot = (f"the shots cannot be integrated closely enough to check the pipeline at {2 * steps} steps per "
              "interval (shorter sample intervals can)")
    return series + replay_targets(plan_series(robot, samples), series, check, how=how, cannot=cannot)


def run(robot: Robot, samples: Samples, *, settings: Settings, scenario: str) -> list[Series]:
    """The ``aba-<scenario>`` reference: its series and its targets (module docstring)."""
    if scenario == "shooting":
        return shooting_series(robot, samples, settings=settings)
    sim = simulate(robot, samples, settings=settings, scenario=scenario)
    if sim is None:
        return []
    source = f"aba-{scenario}"
    a_ok = samples.a_defined if scenario == "replay" else np.ones(samples.n, dtype=bool)
    why_a = "the plan's velocity jumps there: the replay restarts from the right-hand state" if scenario == "replay" \
        else ""
    series = kinematic_series(robot, samples, sim.q, sim.v, sim.a, source=source, variant="", defined=sim.defined,
                              a_defined=a_ok, why=sim.why_undefined, why_a=why_a)
    if scenario in ("replay", "free-coast"):  # open loop: the integration error estimated by a tighter run
        check = simulate(robot, samples, settings=settings, scenario=scenario, integrators=REPLAY_CHECK)
        again = kinematic_series(robot, samples, check.q, check.v, check.a, source=source, variant="",
                                 defined=check.defined, a_defined=a_ok, why=check.why_undefined)
        if scenario == "free-coast":
            return series + replay_targets([coast_target(robot, samples)], series, again, how=COAST_HOW)
        targets = replay_targets(plan_series(robot, samples), series, again)
    else:
        targets = plan_series(robot, samples)
    why = informational(scenario, samples)
    if scenario == "servo" and not why:  # rows that judge: their tolerance follows the motion's size
        targets = servo_targets(targets, relative=settings.tolerance.relative)
        beyond = {t.quantity for t in targets if _beyond(series, t, settings)}
        if beyond:  # the integrator's error, or the engine's?
            check = simulate(robot, samples, settings=settings, scenario=scenario, integrators=SERVO_CHECK)
            again = kinematic_series(robot, samples, check.q, check.v, check.a, source=source, variant="",
                                     defined=check.defined, a_defined=a_ok, why=check.why_undefined)
            targets = servo_checked(targets, series, again, beyond, absolute=settings.tolerance.for_unit)
    return series + [dataclasses.replace(s, informational=why) for s in targets] if why else series + targets


def informational(scenario: str, samples: Samples) -> str:
    """Why a scenario's target rows inform rather than judge the engine ("" when they judge it):

    * ``replay``: open loop over the whole motion, its drift grows with the arm's own instability (an
      arm without its drives falls, whatever the engine does); ``aba-shooting`` judges the same torques
      one sample interval at a time;
    * ``paper-torques``: the paper's torques, not the exact ones: the drift is the paper's error carried
      through the motion, a finding about the paper, not a check of the engine;
    * ``servo`` on samples without a continuous motion (set-points held between samples), or on a motion
      whose velocity jumps (the paper path's corner: a drive cannot follow a jump): the tracking error is
      the drives' response to what they were given. On a smooth exact motion the servo starts on the
      plan with the exact feed-forward and must follow it to the integrator's accuracy: it judges.
    """
    if scenario == "replay":
        return ("open loop over the whole motion: its drift grows with the arm's own instability, whatever the "
                "engine does (`aba-shooting` judges the same torques one sample interval at a time)")
    if scenario == "paper-torques":
        return "the paper's torques, not the exact ones: their drift is the paper's error carried through the motion"
    if scenario == "servo":
        motion = samples.motion
        if motion is None:
            return ("the drives track set-points held between samples (no continuous motion on these samples): "
                    "their error is the drives' response, not the engine's")
        if len(motion.segments) > 1:
            jumps = ", ".join(str(int(samples.k[k1])) for _, k1 in motion.segments[:-1])
            return (f"the plan's velocity jumps at k = {jumps}: a drive cannot follow a jump, so its error from "
                    "there on is the drives' response, not the engine's")
    return ""


def replay_error_bar(own: Series, again: Series, plan: Series, *, how: str | None = None,
                     cannot: str = "this open-loop replay cannot be integrated closely enough to check the "
                                   "pipeline (a shorter or slower motion can)") -> tuple[float | None, str, bool]:
    """The replay row's own tolerance (in the quantity's unit, or None: the study's applies), its note, and
    whether the integration resolves the plan at all (False: the row cannot check the engine, it informs).

    The replay is open loop, so its integration error is not the solver's rtol but the errors of every
    step carried along by the arm's own dynamics, which may amplify them (a 7-axis arm in gravity is
    unstable without its drives: the Panda's linearized motion has eigenvalues up to ~11 1/s, an error
    made at t = 0 is ~1e8 times larger 2 s later). The global error of ``own`` (run at
    :data:`INTEGRATORS` ``replay``) is estimated as est = max |own - again| over the samples both define,
    ``again`` being the same integration at :data:`REPLAY_CHECK` (100 times tighter: for a solver whose
    global error scales with its tolerance, again's error is ~1 % of own's, so |own - exact| <= est +
    |again - exact| ~ 1.01 est). The bar is :data:`REPLAY_MARGIN` * est, the margin covering the second
    run's own error; it is given only while it resolves the plan, i.e. is at most
    :data:`REPLAY_RESOLUTION` times the plan's largest |value|: beyond that the integration cannot follow
    the open-loop motion closely enough to check anything, the study's tolerance stays and the note says
    why (``cannot``). ``how``: what ``again`` is, for the note (default: the replay's second run).
    """
    both = own.defined & again.defined & plan.defined
    method, rtol, atol = REPLAY_CHECK["smooth"]
    if how is None:
        how = (f"the replay is open loop, so integration errors grow with the arm's own motion; the integrator's "
               f"global error, estimated as the largest difference from a second run ({method} at rtol {rtol:g}, "
               f"atol {atol:g})")
    if not np.any(both):
        return None, f"{how}, is unknown here (the second run gave no sample): the study's tolerance applies", True
    est = float(np.max(np.abs(own.values[both] - again.values[both])))
    scale = float(np.max(np.abs(plan.values[both])))
    bar = REPLAY_MARGIN * est
    if bar > REPLAY_RESOLUTION * scale:
        return None, (f"{how}, is {est:.3g} {own.unit}, more than {REPLAY_RESOLUTION / REPLAY_MARGIN:g} of the "
                      f"plan's largest |{own.quantity}| ({scale:.3g} {own.unit}): {cannot}; the study's tolerance "
                      "applies"), False
    return bar, (f"{how}, is {est:.3g} {own.unit}; the row's tolerance is the larger of the study's and "
                 f"{REPLAY_MARGIN:g} x that estimate ({bar:.3g} {own.unit})"), True


def servo_targets(plan: list[Series], *, relative: float | None) -> list[Series]:
    """The servo's plan targets, each judged relative to its size: tolerance = ``relative`` (the study's
    relative tolerance) times the plan's largest |value| where that exceeds the study's absolute tolerance.

    The servo's error is its integration's (LSODA at rtol 1e-10 on a stable closed loop: 1e-9 to 5e-8 of the
    plan's size on the UR5, the Panda and the two-link arm), which is relative to the motion's size, not a
    number of J or rad/s^2: a two-link arm of 10 t (T ~ 4e3 J) drifts 1e-5 J in T where the 5 kg one drifts
    1e-8 J, and the study's 1e-6 J absolute tolerance failed it although it follows the plan to 2e-9. No
    bar with ``relative`` None (a study judged on absolute tolerances alone)."""
    if relative is None:
        return plan
    out = []
    for target in plan:
        values = target.values[target.defined]
        scale = float(np.max(np.abs(values))) if len(values) else 0.0
        bar = float(relative) * scale
        out.append(dataclasses.replace(target, tolerance=bar, row_note=(
            f"the servo's integration error is relative to the motion's size: the row's tolerance is the larger of "
            f"the study's and its relative tolerance times the plan's largest |{target.quantity}| "
            f"({bar:.3g} {target.unit})")) if np.isfinite(bar) and bar > 0 else target)
    return out


def _beyond(own: list[Series], target: Series, settings: Settings) -> bool:
    """Whether the reference's series of ``target``'s quantity leaves it by more than the row may: by more than
    the target's own bar (:func:`servo_targets`: the study's relative tolerance times the plan's size, which is
    the relative condition on the plan's own scale; a study's family scale is at least that), else by more
    than the study's absolute tolerance, on the samples both define."""
    mine = next((s for s in own if s.quantity == target.quantity), None)
    if mine is None:
        return False
    both = mine.defined & target.defined
    if not np.any(both):
        return False
    with np.errstate(over="ignore", invalid="ignore"):
        err = float(np.max(np.abs(mine.values[both] - target.values[both])))
    bar = target.tolerance if target.tolerance is not None else settings.tolerance.for_unit(target.unit)
    return bool(np.isfinite(err)) and err > bar


def servo_checked(plan: list[Series], own: list[Series], again: list[Series], beyond: set[str], *,
                  absolute: Callable[[str], float]) -> list[Series]:
    """The judged servo's targets whose quantity is in ``beyond`` (rows that leave their bar): each bar widened to
    :data:`REPLAY_MARGIN` times the integrator's global error, estimated as the largest difference from a second
    run at :data:`SERVO_CHECK` (as the replay's, :func:`replay_error_bar`), where that is larger; the note says
    which. An engine that is wrong makes both runs leave the plan alike: their difference stays small and the
    row still fails; so does one whose estimate exceeds :data:`REPLAY_RESOLUTION` of the plan's size (two runs
    that far apart do not resolve the motion: no bar is given). ``absolute(unit)``: the study's absolute
    tolerance, below which no bar is needed. The other targets are returned as they are.

    Measured: Valkyrie (58 joints, a 3 s quintic of 31 samples): eps of three joints 1.03-1.21e-6 of their scale
    from the plan at LSODA rtol 1e-10, where the bar is 1e-6 of it; the second run puts the integrator's error
    at 6.2-7.3e-8 rad/s^2, the rows' own 6.1-7.2e-8."""
    mine = {s.quantity: s for s in own}
    check = {s.quantity: s for s in again}
    method, rtol, atol = SERVO_CHECK["smooth"]
    out = []
    for target in plan:
        a, b = mine.get(target.quantity), check.get(target.quantity)
        both = None if a is None or b is None or target.quantity not in beyond else \
            a.defined & b.defined & target.defined
        if both is None or not np.any(both):
            out.append(target)
            continue
        est = float(np.max(np.abs(a.values[both] - b.values[both])))
        bar = REPLAY_MARGIN * est
        how = (f"{target.row_note}; " if target.row_note else "") + (
            f"the servo's integration error, estimated as the largest difference from a second run ({method} at "
            f"rtol {rtol:g}, atol {atol:g}), is {est:.3g} {target.unit}")
        size = float(np.max(np.abs(target.values[target.defined]))) if np.any(target.defined) else 0.0
        if not np.isfinite(bar) or bar > REPLAY_RESOLUTION * size:  # the runs do not resolve the motion
            out.append(dataclasses.replace(target, row_note=f"{how}, more than {REPLAY_RESOLUTION / REPLAY_MARGIN:g} "
                                                            "of the plan's size: no bar is given for it"))
            continue
        if bar <= max(target.tolerance or 0.0, absolute(target.unit)):  # the row's tolerance stays
            out.append(dataclasses.replace(target, row_note=f"{how}: no wider than the row's tolerance, which stays"))
            continue
        out.append(dataclasses.replace(target, tolerance=bar, row_note=(
            f"{how}: the row's tolerance is {REPLAY_MARGIN:g} x that estimate ({bar:.3g} {target.unit})")))
    return out


def replay_targets(plan: list[Series], own: list[Series], again: list[Series], **note) -> list[Series]:
    """The replay's plan targets, each with its error bar and note (:func:`replay_error_bar`; ``note``: its
    ``how`` and ``cannot``). A target the integration cannot resolve is informational (its drift is the
    integrator's, not a verdict on the engine: the ``simulations`` verdict leaves it out)."""
    mine = {s.quantity: s for s in own}
    check = {s.quantity: s for s in again}
    out = []
    for target in plan:
        if target.quantity not in mine or target.quantity not in check:
            out.append(target)
            continue
        bar, text, resolved = replay_error_bar(mine[target.quantity], check[target.quantity], target, **note)
        out.append(dataclasses.replace(target, tolerance=bar, row_note=text,
                                       informational=target.informational or ("" if resolved else
                                                                               "the integration cannot follow the "
                                                                               "motion closely enough to check it")))
    return out


def reference(scenario: str) -> Callable[..., list[Series]]:
    """The registry's entry point of one scenario: ``run`` with ``scenario`` bound."""
    if scenario not in SCENARIOS:
        raise SettingsError(f"unknown ABA scenario {scenario!r}: choose {', '.join(SCENARIOS)}", scenario=scenario)
    return functools.partial(run, scenario=scenario)
