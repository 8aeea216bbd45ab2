"""Constrained rigid-body dynamics of a closed-loop arm (the ``constraint`` reference; the 6R2T arm).

Inverse (every sampling): the actuator forces that make the closed loop follow the samples, from
the KKT system of :meth:`dynval.loop_dynamics.ClosedLoop.inverse_dynamics` (``pin.crba``,
``pin.nonLinearEffects``, the constraint Jacobian of the closures; the actuated joints' generalized
forces unknown, every other joint passive), with gravity from the settings and the load (a force,
N, world axes, at a named frame: the paper's RT at C) as ``J^T f``. The independent accelerations
imposed are those of the samples' ``independent`` joints (the 6R2T arm: A and B, whose
accelerations the paper's path gives), else the actuated joints'. For the 6R2T arm the forces are
``F3`` (actuator 3, L3 = |GD|) and ``F4`` (actuator 4, L4 = |EF|), N, ``joint`` coordinates (the
generalized forces conjugate to the actuator lengths; positive = pushing); for other closed-loop
arms ``tau<i>`` of the actuated joints (index in v, 1-based), ``joint`` coordinates.

Where the samples' acceleration does not exist (``a_defined`` False: the corner of the ``exact``
sampling) the forces are undefined. On the ``paper-fd`` sampling the corner k = 50 IS a number: the
backward-difference acceleration there is the velocity jump of C divided by one sample interval (a
discrete impulse), so the forces spike to thousands of N; that is the input's doing, not the
solver's, and the report says so.

Also the planned end point ``xC``, ``yC`` (m, forward kinematics of the samples' closed pose).

Forward (samples that carry their exact motion between samples, ``Samples.motion``: the ``exact``
sampling of the paper's path on the 6R2T arm): the inverse-dynamics forces of the exact motion,
evaluated at the solver's time t (continuous, not held between samples), applied
open-loop by ``pin.constraintDynamics`` (proximal solver; Baumgarte stabilisation
:class:`dynval.closures.Baumgarte`), integrated by DOP853 (:mod:`dynval.references.dop853`: solve_ivp's
scheme and numbers; rtol 1e-10, atol 1e-12) on each straight run of the path from its exact start state.
Series ``xC``, ``yC`` of
the simulated motion, with their targets (source ``plan``, variant ``path``: the planned C), which the
study turns into drift rows; :func:`forward_replay` also returns the closure drift (max |residual|,
m), which the 6R2T report states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..closures import SINGULAR_RCOND, actuated_joints, v_index
from ..loop_dynamics import Baumgarte, ClosedLoop
from ..errors import NotApplicableError, SettingsError
from ..metrics import TARGET_SOURCE, Series, sample_list
from ..profiles import profile_of
from ..robots import Robot, with_gravity
from ..settings import Settings
from ..trajectories import Samples
from .dop853 import solve

#: The integrator's tolerances for the forward replay.
RTOL, ATOL = 1e-10, 1e-12
#: ``source`` of target series (what a simulated motion should equal): :data:`dynval.metrics.TARGET_SOURCE`.
TARGET = TARGET_SOURCE


def actuator_quantities(robot: Robot, actuated: tuple[str, ...]) -> list[tuple[str, str, int]]:
    """(quantity, unit, v index) of each actuated joint, in the order of the output: the names the robot's
    profile gives its actuator forces (the paper's 6R2T arm: F3, F4), else ``tau{i}`` (i: v index, 1-based)."""
    prof = profile_of(robot)
    names = prof.actuator_quantities if prof is not None else ()
    model = robot.model
    by_joint = dict((j, q) for q, j in names)
    out = []
    if by_joint and set(actuated) == set(by_joint):
        for quantity, joint in names:
            out.append((quantity, "N", int(v_index(model, [joint])[0])))
        return out
    for joint in actuated:
        iv = int(v_index(model, [joint])[0])
        kind = model.joints[model.getJointId(joint)].shortname()
        out.append((f"tau{iv + 1}", "N" if kind.startswith("JointModelP") else "N*m", iv))
    return out


def _loop(robot: Robot, settings: Settings) -> ClosedLoop:
    if not robot.closures:
        raise NotApplicableError(f"{robot.name}: no loop closures (the constraint reference is for closed loops)")
    return ClosedLoop(with_gravity(robot.model, settings.gravity_vector), robot.closures)


def _load_spec(loop: ClosedLoop, settings: Settings) -> tuple[str, np.ndarray] | None:
    """The settings' load as (frame, force (N, world axes)) for :meth:`ClosedLoop.inverse_dynamics_batch`."""
    if settings.load is None:
        return None
    if not loop.model.existFrame(settings.load.frame):
        raise SettingsError(f"no frame {settings.load.frame!r} for the load", frame=settings.load.frame)
    return settings.load.frame, settings.load_force


def _load(loop: ClosedLoop, q: np.ndarray, settings: Settings) -> np.ndarray:
    """The load's generalized force J^T f (nv,) at q."""
    spec = _load_spec(loop, settings)
    if spec is None:
        return np.zeros(loop.model.nv)
    return loop.frame_force_torque(q, *spec)


def independent_of(robot: Robot, samples: Samples) -> tuple[str, ...]:
    """The independent coordinates whose accelerations the inverse dynamics imposes."""
    names = samples.independent
    if names:
        return tuple(names)

    return actuated_joints(robot.model, robot.closures)


def inverse_dynamics(robot: Robot, samples: Samples, *, settings: Settings,
                     independent: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """Actuator forces along the samples (the KKT systems of the defined samples, batched:
    :meth:`~dynval.loop_dynamics.ClosedLoop.inverse_dynamics_batch`).

    Returns ``F`` (N, n_act) in the order of :func:`actuator_quantities`, ``lam`` (N, nc) the closure forces
    (Pinocchio's convention), ``qdd`` (N, nv) the accelerations the KKT system solved for (equal to
    the samples' where they meet the closure), ``rcond`` (N,), ``defined`` (N,): ``a_defined`` and a
    regular KKT system, ``why`` (str): the samples where the KKT system is singular (a dead point: the
    actuators cannot drive the motion there), empty when none. Undefined rows are zero.
    """
    loop = _loop(robot, settings)
    actuated = loop.actuated
    names = actuator_quantities(robot, actuated)
    order = [next(i for i, j in enumerate(actuated) if int(v_index(robot.model, [j])[0]) == iv)
             for _, _, iv in names]
    independent = independent_of(robot, samples) if independent is None else independent
    iv = v_index(robot.model, independent)
    n = samples.n
    out = {"F": np.zeros((n, len(actuated))), "lam": np.zeros((n, loop.nc)), "qdd": np.zeros((n, robot.nv)),
           "rcond": np.zeros(n), "defined": np.asarray(samples.a_defined, dtype=bool).copy(), "why": ""}
    rows = np.flatnonzero(out["defined"])
    if not len(rows):
        return out
    load = _load_spec(loop, settings)
    q, v, a = (np.asarray(x, dtype=float)[rows] for x in (samples.q, samples.v, samples.a))
    sol = loop.inverse_dynamics_batch(q, v, a[:, iv], independent, actuated, load=load,
                                      k=np.asarray(samples.k)[rows], singular="mask")
    out["F"][rows] = sol["F"][:, order]
    out["lam"][rows] = sol["lam"]
    out["qdd"][rows] = sol["qdd"]
    out["rcond"][rows] = sol["rcond"]
    out["defined"][rows] = sol["solved"]
    dead = rows[~sol["solved"]]
    if len(dead):
        out["why"] = (f"dead point: the KKT system is singular (reciprocal condition below {SINGULAR_RCOND:g}); the "
                      f"actuators {', '.join(actuated)} cannot drive {', '.join(independent)} there "
                      f"(k = {sample_list(np.asarray(samples.k)[dead])})")
    return out


def end_point(robot: Robot, q: np.ndarray, frame: str = "C") -> np.ndarray:
    """World position (m, (N, 2)) of a frame's origin for each configuration."""
    import pinocchio as pin

    model = robot.model
    if not model.existFrame(frame):
        raise NotApplicableError(f"{robot.name}: no frame {frame!r} at the end effector")
    data = model.createData()
    fid = model.getFrameId(frame)
    out = np.zeros((len(q), 2))
    for i, qi in enumerate(np.atleast_2d(q)):
        pin.framesForwardKinematics(model, data, qi)
        out[i] = data.oMf[fid].translation[:2]
    return out


@dataclass(frozen=True)
class ReplayResult:
    """The forward replay of the exact path's inverse-dynamics forces.

    Attributes:
        k, t: the sample points the motion was read at. q: (N, nq) simulated configurations.
        c: (N, 2) simulated end point (m); c_plan: (N, 2) planned end point (m).
        closure_drift: (N,) max |closure residual| (m) at each sample. max_closure_drift: its max (m).
        max_c_drift: max |C - C_plan| (m). baumgarte: the stabilisation used. nfev: right-hand sides.
        success: the integrator reached the end of every run; message: its failure messages ("" when none).
    """

    k: np.ndarray
    t: np.ndarray
    q: np.ndarray
    c: np.ndarray
    c_plan: np.ndarray
    closure_drift: np.ndarray
    max_closure_drift: float
    max_c_drift: float
    baumgarte: Baumgarte
    nfev: int
    success: bool
    message: str


def forward_replay(robot: Robot, samples: Samples, *, settings: Settings, baumgarte: Baumgarte | None = None,
                   rtol: float = RTOL, atol: float = ATOL) -> ReplayResult:
    """Apply the exact motion's constraint-ID forces open-loop and integrate.

    ``samples`` must carry the continuous motion (``Samples.motion``: ``segments`` as sample ranges and
    ``state(t, segment)`` -> tree (q, v, a); the 6R2T arm's exact sampling has it). On each smooth piece
    the integration starts from the exact planned state at the piece's start (right-hand at a corner)
    and applies F(t) = the KKT inverse dynamics at the planned state at time t; passive joints get no
    drive; the load acts at the simulated pose. Read at the sample times (a corner sample belongs to
    the piece that ends there).

    Raises:
        NotApplicableError: no continuous motion in the samples.
    """
    motion = samples.motion
    if motion is None or not hasattr(motion, "state"):
        raise NotApplicableError("forward replay needs the exact motion between samples (Samples.motion)")
    loop = _loop(robot, settings)  # ID and forward dynamics with the study's gravity
    baumgarte = baumgarte or Baumgarte()
    model = loop.model
    nq, nv = model.nq, model.nv
    act = v_index(model, loop.actuated)
    independent = independent_of(robot, samples)
    iv = v_index(model, independent)
    load = _load_spec(loop, settings)  # the planned pose's load in the drive forces (J^T f in the same pass)
    k_all, t_all = np.asarray(samples.k), np.asarray(samples.t)
    q_out = np.array(samples.q, dtype=float, copy=True)
    done = np.zeros(len(k_all), dtype=bool)
    nfev, ok, messages = 0, True, []
    for seg, (k0, k1) in enumerate(motion.segments):
        t0, t1 = float(t_all[k_all == k0][0]), float(t_all[k_all == k1][0])

        def force(t: float, seg: int = seg) -> np.ndarray:
            q, v, a = motion.state(t, seg)
            sol = loop.inverse_dynamics(q, v, a[iv], independent, loop.actuated, load=load)
            tau = np.zeros(nv)
            tau[act] = sol["F"]
            return tau

        def rhs(t: float, y: np.ndarray) -> np.ndarray:
            q, v = y[:nq], y[nq:]
            tau = force(t) + _load(loop, q, settings)
            return np.concatenate([v, loop.forward_dynamics(q, v, tau, baumgarte=baumgarte)])

        q0, v0, _ = motion.state(t0, seg)
        sel = (k_all > k0) & (k_all <= k1) & ~done
        if seg == 0:
            sel |= k_all == k0
        sol = solve(rhs, t0, t1, np.concatenate([q0, v0]), t_eval=t_all[sel], rtol=rtol, atol=atol)
        nfev += sol.nfev
        ok &= sol.status == 0
        if sol.message:
            messages.append(sol.message)
        if sol.status == 0:
            q_out[sel] = sol.y[:nq].T
            done |= sel
    drift = np.array([np.max(np.abs(loop.residual(q))) for q in q_out])
    c = end_point(robot, q_out)
    c_plan = end_point(robot, samples.q)
    return ReplayResult(k=k_all, t=t_all, q=q_out, c=c, c_plan=c_plan, closure_drift=drift,
                        max_closure_drift=float(drift[done].max()) if done.any() else float("nan"),
                        max_c_drift=float(np.max(np.linalg.norm((c - c_plan)[done], axis=1))) if done.any()
                        else float("nan"), baumgarte=baumgarte, nfev=nfev, success=ok and bool(done.all()),
                        message="; ".join(messages))


#: The last forward replays, so that a report can state their closure drift without integrating twice:
#: (robot sha256, gravity, load, id(samples)) -> (samples, ReplayResult); the samples are kept alive so
#: that their id is not reused.
_REPLAYS: dict[tuple, tuple[Samples, ReplayResult]] = {}


def _replay_key(robot: Robot, samples: Samples, settings: Settings) -> tuple:
    load = None if settings.load is None else (settings.load.frame, tuple(settings.load.force))
    return (robot.sha256, tuple(settings.gravity), load, id(samples))


def replay_for(robot: Robot, samples: Samples, *, settings: Settings) -> ReplayResult:
    """:func:`forward_replay` of these samples, computed once (the ``constraint`` reference's own run)."""
    key = _replay_key(robot, samples, settings)
    hit = _REPLAYS.get(key)
    if hit is not None and hit[0] is samples:
        return hit[1]
    result = forward_replay(robot, samples, settings=settings)
    while len(_REPLAYS) >= 8:
        _REPLAYS.pop(next(iter(_REPLAYS)))
    _REPLAYS[key] = (samples, result)
    return result


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``constraint`` reference: actuator forces; with the exact motion, the forward replay too (when
    the study asks for family ``other``, as it does by default; ``dynval compare`` does not).

    Replay series: ``xC``, ``yC`` (m, ``absolute``) of the simulated motion (this reference's own series)
    and their targets (source ``plan``, variant ``path``: the planned C), so that the study's rows say
    how far the replay drifts from the path. The replay is open loop in the arm's degrees of freedom, so
    its integration errors grow with the motion (near a singular pose, enormously): where C ends off the
    path by more than the default length tolerance, a second run 100 times tighter estimates the
    integrator's global error and the targets carry it as their error bar and note
    (:func:`dynval.references.aba.replay_error_bar`; a bar too large to check anything is said so).
    """
    loop = _loop(robot, settings)
    names = actuator_quantities(robot, loop.actuated)
    sol = inverse_dynamics(robot, samples, settings=settings)
    impulse = "" if samples.a_defined.all() else "the acceleration is an impulse there (no finite force)"
    why = "; ".join(w for w in (impulse, sol["why"]) if w)
    common = dict(source="constraint", variant="", sampling=samples.sampling, k=samples.k, t=samples.t)
    series = [Series(quantity=q, unit=u, coordinates="joint", values=sol["F"][:, i], defined=sol["defined"],
                     why_undefined=why, **common) for i, (q, u, _) in enumerate(names)]
    if not settings.wants("other") or samples.motion is None or not robot.model.existFrame("C"):
        return series
    rep = replay_for(robot, samples, settings=settings)

    def tip_series(result: ReplayResult) -> list[Series]:
        ok = np.full(samples.n, result.success)
        why_rep = "" if result.success else f"the integration failed: {result.message}"
        return [Series(quantity=name, unit="m", coordinates="absolute", values=result.c[:, axis], defined=ok,
                       why_undefined=why_rep, **common) for axis, name in enumerate(("xC", "yC"))]

    own = tip_series(rep)
    targets = [Series(quantity=name, unit="m", source=TARGET, variant="path", sampling=samples.sampling,
                      coordinates="absolute", k=samples.k, t=samples.t, values=rep.c_plan[:, axis])
               for axis, name in enumerate(("xC", "yC"))]
    if rep.success and not rep.max_c_drift <= settings.tolerance.for_unit("m"):
        # off the path: the integrator's or the pipeline's doing? A second, tighter run estimates the
        # integration error and gives the rows their error bar (as aba-replay's, see aba.replay_error_bar)
        from .aba import REPLAY_CHECK, replay_targets

        _, rtol, atol = REPLAY_CHECK["smooth"]
        check = forward_replay(robot, samples, settings=settings, baumgarte=rep.baumgarte, rtol=rtol, atol=atol)
        targets = replay_targets(targets, own, tip_series(check))
    return series + own + targets
