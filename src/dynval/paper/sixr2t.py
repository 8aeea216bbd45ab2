"""The paper's 6R2T arm (section 4, Figure 15): the 2R arm driven by two linear actuators.

The geometry is this project's reconstruction (Figure 15 is not in the paper's text), fixed in
``docs/paper-6r2t.md`` and shipped as ``urdf/paper_6r2t_{literal,uniform}.urdf`` (the spanning tree)
with ``*.closures.yaml`` (the two pins at D and F). No number of the arm is written here: lengths,
masses and inertias are read from the loaded model; only the *roles* of its joints are named below.

Roles (joint names of the shipped URDF):

* independent coordinates: ``joint_A`` (phi1, absolute) and ``joint_B`` (phi2 - phi1, relative):
  the paper's path and the 2R inverse kinematics (:mod:`dynval.paper.path`) give them and their
  derivatives in both samplings;
* actuators: ``joint_L3`` (L3 = |GD|, force ``F3``) and ``joint_L4`` (L4 = |EF|, force ``F4``), N,
  positive when the actuator pushes (extends); A and B are passive;
* the paper's four elements (eqs. 6-14): element 1 = link 1 (the body of joint_A), element 2 = link 2
  (joint_B), element 3 = actuator 3 taken as ONE body of variable length (cylinder 3 on joint_G +
  rod 3 on joint_L3, turning about G), element 4 = actuator 4 (cylinder 4 on joint_E + rod 4 on
  joint_L4, turning about E). Element angles are ABSOLUTE (against the x-axis): phi1, phi2, theta3,
  theta4 (theta3 = joint_G, theta4 = phi1 + joint_E).

Kinematics along the path: the independent coordinates come from the 2R IK; every other tree
coordinate (theta3, L3, joint_E, L4) from closing the loops (Newton, :mod:`dynval.closures`), their
velocities and accelerations exactly from the closure equations' Jacobians (``Jc v = 0``,
``Jc a + gamma = 0``), on top of whichever independent derivatives the sampling carries (``paper-fd``:
the paper's backward differences of phi1, phi2; ``exact``: the path's analytic derivatives).

Transmission angles: mu3 = theta3 - phi1 (actuator 3 against link 1, the link it drives at D),
mu4 = theta4 - phi2 (actuator 4 against link 2 at F), rad, wrapped to (-pi, pi]. An actuator's
force has a lever sin(mu) about the joint it turns; at sin(mu) = 0 (a dead point: the actuator lines
up with the link it drives) the map from actuator lengths to link angles is singular. A sample at a
dead point, or a sign change of sin(mu) between two samples (the actuator passes one), raises
:class:`~dynval.closures.DeadPointError`; a coordinate outside its URDF travel raises TrajectoryError.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..closures import DeadPointError, check_limits, close_trajectory, v_index
from ..loop_dynamics import ClosedLoop
from ..coordinates import absolute_to_relative
from ..errors import NotApplicableError, SettingsError, TrajectoryError
from ..methods.bodies import forward
from ..methods.planar2r import Planar2R
from ..robots import Robot
from ..trajectories import Samples
from .case import PAPER, PaperCase
from .path import SAMPLINGS, exact_derivatives, ik_closed_form, link_angle, paper_path

INDEPENDENT = ("joint_A", "joint_B")
#: quantity name -> actuated (prismatic) joint.
ACTUATORS = (("F3", "joint_L3"), ("F4", "joint_L4"))
#: the paper's four elements: the joints whose bodies form element 1..4 (the first body sets its angle).
ELEMENTS = (("joint_A",), ("joint_B",), ("joint_G", "joint_L3"), ("joint_E", "joint_L4"))
#: transmission angle name -> (actuator element index, driven element index), 0-based.
TRANSMISSION = (("mu3", 2, 0), ("mu4", 3, 1))
#: named points of the geometry: name -> ("joint" origin | "frame" origin, name).
POINTS = (("A", "joint", "joint_A"), ("B", "joint", "joint_B"), ("C", "frame", "C"), ("D", "frame", "D"),
          ("E", "joint", "joint_E"), ("F", "frame", "F"), ("G", "joint", "joint_G"))
#: |sin(mu)| at or below this counts as a dead point.
DEAD_POINT_SIN = 1e-6


@dataclass(frozen=True)
class SixR2T:
    """The roles of the 6R2T arm's joints, checked against a loaded robot.

    Attributes:
        robot: the loaded robot (with its closures).
        loop: the closed loop (model with Pinocchio's default gravity; kinematics only).
    """

    robot: Robot
    loop: ClosedLoop

    @classmethod
    def from_robot(cls, robot: Robot) -> "SixR2T":
        """Check the robot has the 6R2T arm's joints and closures (NotApplicableError otherwise)."""
        model = robot.model
        if not robot.closures:
            raise NotApplicableError(f"{robot.name}: no loop closures; the 6R2T computations need its closure file")
        needed = set(INDEPENDENT) | {j for _, j in ACTUATORS} | {j for e in ELEMENTS for j in e}
        missing = sorted(n for n in needed if not model.existJointName(n))
        if missing:
            raise NotApplicableError(f"{robot.name}: not the paper's 6R2T arm (no joints {', '.join(missing)})")
        for name in needed:
            kind = model.joints[model.getJointId(name)].shortname()
            want = "JointModelPX" if name in {j for _, j in ACTUATORS} else "JointModelRZ"
            if kind != want:
                raise NotApplicableError(f"{robot.name}: joint {name} is {kind}, the 6R2T arm needs {want}")
        actuated = {j for c in robot.closures for j in c.actuated}
        if actuated != {j for _, j in ACTUATORS}:
            raise NotApplicableError(f"{robot.name}: the closures actuate {sorted(actuated)}, not the two actuators")
        if model.nv != len(INDEPENDENT) + sum(c.size for c in robot.closures):
            raise NotApplicableError(f"{robot.name}: {model.nv} tree coordinates do not leave mobility 2")
        return cls(robot=robot, loop=ClosedLoop(model, robot.closures))

    @property
    def model(self) -> Any:
        return self.robot.model

    def element_joint_ids(self) -> list[list[int]]:
        return [[int(self.model.getJointId(n)) for n in e] for e in ELEMENTS]

    def actuator_v_index(self) -> np.ndarray:
        return v_index(self.model, [j for _, j in ACTUATORS])


def body_states(model: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Planar state of every body (joint j's body, j = 1..njoints-1) per sample, from Pinocchio kinematics.

    Returns (N, nb, ...) arrays: ``angle`` (rad, absolute, of the body's x-axis), ``omega`` (rad/s),
    ``eps`` (rad/s^2, when ``a`` is given), ``com`` (N, nb, 2) centre-of-mass position (m, world),
    ``vcom`` (N, nb, 2) its velocity (m/s), ``origin`` (N, nb, 2) the joint frame's origin (m), plus
    per-body constants ``mass`` (nb,) kg, ``izz`` (nb,) kg*m^2 about the centre of mass, ``lever``
    (nb, 3) the centre of mass in the body frame (m). All revolute axes are along z (planar arm).
    """

    q, v = np.atleast_2d(q), np.atleast_2d(v)
    mass = np.array([float(model.inertias[j].mass) for j in range(1, model.njoints)])
    izz = np.array([float(model.inertias[j].inertia[2, 2]) for j in range(1, model.njoints)])
    lever = np.array([np.asarray(model.inertias[j].lever, float) for j in range(1, model.njoints)])
    kin = forward(model, q, v, a)  # Pinocchio's forward kinematics on arrays (data.oMi, data.v, data.a)
    rot, pos, lin, ang = kin.rotation, kin.position, kin.linear, kin.angular
    acc = kin.acc_angular[..., 2] if a is not None else np.zeros(ang.shape[:2])
    out = {"angle": np.arctan2(rot[..., 1, 0], rot[..., 0, 0]), "omega": ang[..., 2], "eps": acc,
           "origin": pos[..., :2],
           "com": (pos + np.einsum("nbij,bj->nbi", rot, lever))[..., :2],
           "vcom": np.einsum("nbij,nbj->nbi", rot, lin + np.cross(ang, lever[None]))[..., :2]}
    out.update(mass=mass, izz=izz, lever=lever)
    return out


def element_angles(arm: SixR2T, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
    """Absolute angles (rad), speeds (rad/s), accelerations (rad/s^2) of the four elements, (N, 4) each."""
    st = body_states(arm.model, q, v, a)
    first = [ids[0] - 1 for ids in arm.element_joint_ids()]
    return st["angle"][:, first], st["omega"][:, first], st["eps"][:, first]


def _wrap(x: np.ndarray) -> np.ndarray:
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def transmission_angles(phi: np.ndarray) -> np.ndarray:
    """mu3, mu4 (rad, (N, 2)) from the element angles (N, 4): actuator against the link it drives."""
    return np.stack([_wrap(phi[:, i] - phi[:, j]) for _, i, j in TRANSMISSION], axis=1)


def check_dead_points(mu: np.ndarray, k: np.ndarray) -> None:
    """Raise DeadPointError at a sample with |sin mu| <= DEAD_POINT_SIN or where sin mu changes sign."""
    s = np.sin(mu)
    for col, (name, i, j) in enumerate(TRANSMISSION):
        at = np.flatnonzero(np.abs(s[:, col]) <= DEAD_POINT_SIN)
        if len(at):
            kk = int(k[at[0]])
            raise DeadPointError(f"actuator {i + 1} is at a dead point at k = {kk}: it lines up with element "
                                 f"{j + 1} ({name} = {np.degrees(mu[at[0], col]):.4g} deg)", k=kk, actuator=i + 1)
        flips = np.flatnonzero(np.sign(s[1:, col]) != np.sign(s[:-1, col]))
        if len(flips):
            kk = int(k[flips[0] + 1])
            raise DeadPointError(f"actuator {i + 1} passes a dead point between k = {int(k[flips[0]])} and {kk}: "
                                 f"{name} crosses 0 or 180 deg (it lines up with element {j + 1})", k=kk,
                                 actuator=i + 1)


def sixr2t_samples(robot: Robot, case: PaperCase = PAPER, *, sampling: str = "paper-fd",
                   ik: str = "closed-form", base: Samples | None = None) -> Samples:
    """The paper's path on the 6R2T arm: every tree coordinate, velocity and acceleration.

    Args:
        robot: the 6R2T arm (with its closures). case: the paper's numbers (path, FV).
        sampling: ``paper-fd`` or ``exact`` (of the independent coordinates; see the module docstring).
        base: the 2R samples to start from (default: :func:`dynval.paper.path.paper_path`).

    Returns:
        Samples with q, v, a in Pinocchio's joint order (``coordinates`` = ``joint``; angles rad,
        lengths m), ``phi``/``omega``/``eps`` the four elements' absolute angles and rates (N, 4),
        ``a_defined`` as the 2R samples (False at the corner of the ``exact`` sampling), in
        ``case``: ``xc``, ``yc`` (the path of C, m), ``L``, ``Ldot``, ``Lddot`` (N, 2: L3, L4 in m,
        m/s, m/s^2), ``mu`` (N, 2: transmission angles, rad); ``joint_names``, ``independent`` (the
        joints the path drives) and, for the ``exact`` sampling, ``motion`` (:class:`SixR2TMotion`).

    Raises:
        NotApplicableError: not the 6R2T arm. ClosureError: a loop cannot be closed at some k.
        DeadPointError: an actuator at or through a dead point. TrajectoryError: a joint outside its travel.
    """

    arm = SixR2T.from_robot(robot)
    base = paper_path(case, sampling=sampling, ik=ik) if base is None else base
    q, v, a = close_trajectory(arm.loop, INDEPENDENT, base.q, base.v, base.a, k=base.k)
    check_limits(robot.model, q, base.k)
    # a 2R motion (if the 2R samples carry one) is not this arm's
    motion = SixR2TMotion(arm, case) if base.sampling == "exact" and base.name == "paper-path" else None
    closed = Samples(name=base.name, sampling=base.sampling, k=base.k, t=base.t, q=q, v=v, a=a,
                     a_defined=base.a_defined, coordinates="joint", kind=base.kind, joint_names=robot.joint_names,
                     independent=INDEPENDENT, warnings=base.warnings, motion=motion, case=dict(base.case))
    # the 2R samples' own angles for links 1 and 2 (the same numbers; avoids a 2*pi ambiguity)
    return element_samples(robot, closed, links=base.phi)


def element_samples(robot: Robot, samples: Samples, *, links: np.ndarray | None = None) -> Samples:
    """Closed 6R2T samples (every tree joint) with the paper's four elements added: ``phi``, ``omega``,
    ``eps`` (N, 4; absolute, rad, rad/s, rad/s^2) and in ``case`` ``L``, ``Ldot``, ``Lddot`` (N, 2: the
    actuator lengths, m, m/s, m/s^2), ``mu`` (N, 2: transmission angles, rad) and ``elements``.

    ``links``: the absolute angles of links 1 and 2 (N, 2) where the caller has them (the 2R path's own
    numbers, instead of the same angles read back from the pose, which may differ by 2*pi).

    Raises:
        NotApplicableError: not the 6R2T arm. DeadPointError: an actuator at or through a dead point.
    """
    import dataclasses

    arm = SixR2T.from_robot(robot)
    phi, omega, eps = element_angles(arm, samples.q, samples.v, samples.a)
    if links is not None:
        phi[:, :2] = links
    mu = transmission_angles(phi)
    check_dead_points(mu, samples.k)
    act = arm.actuator_v_index()
    case = {**samples.case, "L": samples.q[:, act], "Ldot": samples.v[:, act], "Lddot": samples.a[:, act],
            "mu": mu, "elements": ("link 1", "link 2", "actuator 3", "actuator 4")}
    return dataclasses.replace(samples, phi=phi, omega=omega, eps=eps, case=case)


def joint_positions(robot: Robot, samples: Samples, k: Sequence[int] | int) -> dict[str, np.ndarray]:
    """World positions (m) of the named points A, B, C, D, E, F, G at the samples ``k`` (for drawing).

    Returns name -> (len(k), 2) array (x, y); also ``rod3_tip``/``rod4_tip`` (equal to D/F when the
    loops are closed). A, G are fixed on the ground; B, D, E on link 1; C, F on link 2.
    """
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    ks = np.atleast_1d(np.asarray(k, dtype=int))
    index = {int(kk): i for i, kk in enumerate(samples.k)}
    missing = [int(kk) for kk in ks if int(kk) not in index]
    if missing:

        raise SettingsError(f"no sample k = {missing[0]} in {samples.name!r}", k=missing[0])
    points = list(POINTS) + [("rod3_tip", "frame", "rod3_tip"), ("rod4_tip", "frame", "rod4_tip")]
    out = {name: np.zeros((len(ks), 2)) for name, _, _ in points}
    for row, kk in enumerate(ks):
        pin.framesForwardKinematics(model, data, samples.q[index[int(kk)]])
        for name, kind, ref in points:
            if kind == "joint":
                out[name][row] = data.oMi[model.getJointId(ref)].translation[:2]
            else:
                out[name][row] = data.oMf[model.getFrameId(ref)].translation[:2]
    return out



def path_state(t: float, segment: int, case: PaperCase = PAPER) -> tuple[np.ndarray, np.ndarray]:
    """C (m) and dC/dt (m/s) of the paper's path at time t (s) on run ``segment`` (0: left, 1: up).

    The same path as :func:`dynval.paper.path.path_points` at t = k/FV, continued between samples;
    on each run C moves at constant velocity (so d2C/dt2 = 0). At the corner, segment 0 gives the
    left-hand velocity and segment 1 the right-hand one.
    """
    speed = case.c * case.fv
    t_corner = case.k_corner / case.fv
    if segment == 0:
        return np.array([case.x0 - speed * t, case.y0]), np.array([-speed, 0.0])
    return (np.array([case.x0 - case.c * case.k_corner, case.y0 + speed * (t - t_corner)]),
            np.array([0.0, speed]))


class SixR2TMotion:
    """The exact planned motion of the 6R2T arm at any time t (``Samples.motion``).

    The continuous-motion protocol of the exact sampling: ``segments`` are the smooth pieces as
    sample ranges ``(k_start, k_end)`` (the paper's path: ``(0, 50)`` and ``(50, 100)``);
    ``state(t, segment)`` gives the tree's (q, v, a) at time t (s) on that piece (Pinocchio's joint
    order; rad, m and their rates), from the 2R closed-form IK with the exact derivatives of C and the
    loop closure (Newton, started from the last state asked for). At the corner the first piece gives
    the left-hand state, the second the right-hand one.
    """

    def __init__(self, arm: SixR2T, case: PaperCase = PAPER) -> None:
        self.arm = arm
        self.case = case
        self.segments = ((0, case.k_corner), (case.k_corner, case.k_max))
        self._guess: np.ndarray | None = None

    def state(self, t: float, segment: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:

        case = self.case
        c, cdot = path_state(float(t), int(segment), case)
        xb, yb = ik_closed_form(np.array([c[0]]), np.array([c[1]]), ab=case.ab, bc=case.bc)
        phi = np.stack([link_angle(0.0, 0.0, xb, yb, case.ab), link_angle(xb, yb, c[0], c[1], case.bc)], axis=1)
        omega, eps = exact_derivatives(phi, cdot[None], np.zeros((1, 2)), ab=case.ab, bc=case.bc)
        q, v, a = close_trajectory(self.arm.loop, INDEPENDENT, absolute_to_relative(phi),
                                   absolute_to_relative(omega), absolute_to_relative(eps), guess=self._guess)
        self._guess = q[0]
        return q[0], v[0], a[0]


def planar_part(arm: SixR2T):
    """The 2R arm inside the 6R2T arm (links 1 and 2) as a :class:`~dynval.methods.planar2r.Planar2R`,
    read from the model: AB from joint_B's placement, BC from the frame C, masses and centroidal izz of
    the bodies of joint_A and joint_B (m, kg, kg*m^2)."""

    model = arm.model
    ja, jb = model.getJointId(INDEPENDENT[0]), model.getJointId(INDEPENDENT[1])
    if not model.existFrame("C") or model.frames[model.getFrameId("C")].parentJoint != jb:
        raise NotApplicableError(f"{arm.robot.name}: no frame C on link 2")
    ia, ib = model.inertias[ja], model.inertias[jb]
    return Planar2R(ab=float(model.jointPlacements[jb].translation[0]),
                    bc=float(model.frames[model.getFrameId("C")].placement.translation[0]),
                    as1=float(ia.lever[0]), bs2=float(ib.lever[0]), m1=float(ia.mass), m2=float(ib.mass),
                    js1=float(ia.inertia[2, 2]), js2=float(ib.inertia[2, 2]))


def sixr2t_samplings(robot: Robot, case: PaperCase = PAPER, *, trajectory: str = "paper-path") -> dict[str, Samples]:
    """Every sampling of a paper trajectory on the 6R2T arm: ``{"paper-fd": ..., "exact": ...}``.

    Raises:
        TrajectoryError: a trajectory other than ``paper-path`` (the paper drives its 6R2T arm along the
            same path with eq. 17 kinematics; the eq. 16 speed law commands the 2R arm's motors).
    """

    if trajectory != "paper-path":
        raise TrajectoryError(f"{trajectory} is not defined for the 6R2T arm (its inputs are the paper-path "
                              "kinematics of links 1 and 2)", trajectory=trajectory)
    return {s: sixr2t_samples(robot, case, sampling=s) for s in SAMPLINGS}
