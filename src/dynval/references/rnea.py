"""Inverse dynamics by Pinocchio's RNEA, with gravity and an external load (the ``rnea`` reference).

tau = RNEA(q, v, a, fext) in Pinocchio's joint coordinates (N*m for revolute joints), with gravity
from the settings (m/s^2, world frame) and the load: a force F (N, world frame) applied at the origin
of a named frame, passed to RNEA as ``fext`` on the frame's parent joint (expressed in that joint's
local frame, as Pinocchio requires). The base reaction is the force the first joint transmits from
the ground to link 1 (``data.f[1]``), in world axes (N).

Samples whose acceleration does not exist (``Samples.a_defined`` False) give undefined torques there.
"""

from __future__ import annotations

import numpy as np

from ..errors import SettingsError
from ..metrics import Series
from ..quantities import generalized_force_series, joint_force_units, world_force_series
from ..robots import Robot, with_gravity
from ..settings import Settings
from ..trajectories import Samples
from .batched import load_torques, rnea_batch, torques_and_joint_forces


def inverse_dynamics(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, settings: Settings,
                     defined: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Joint torques (N, nv) and the forces the joints transmit (N, njoints - 1, 3), per sample.

    ``forces[:, j]`` is the force (N, world axes) that joint j+1 transmits from its parent body to
    its child body (for the paper's arm: RA at A, ground on link 1, and RB at B, link 1 on link 2).

    Entries where ``defined`` is False are left at zero (the caller marks them undefined).
    """
    import pinocchio as pin

    model = with_gravity(robot.model, settings.gravity_vector)
    data = model.createData()
    n = len(q)
    defined = np.ones(n, dtype=bool) if defined is None else defined
    tau = np.zeros((n, model.nv))
    base = np.zeros((n, model.njoints - 1, 3))
    force = settings.load_force
    joint = None
    if settings.load is not None:
        if not model.existFrame(settings.load.frame):
            raise SettingsError(f"{robot.name}: no frame {settings.load.frame!r} for the load",
                                frame=settings.load.frame)
        frame = model.frames[model.getFrameId(settings.load.frame)]
        joint = frame.parentJoint
        r_local = frame.placement.translation.copy()
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    for i in range(n):
        if not defined[i]:
            continue
        if joint is not None:
            pin.forwardKinematics(model, data, q[i])
            f_local = data.oMi[joint].rotation.T @ force
            fext[joint] = pin.Force(f_local, np.cross(r_local, f_local))
            tau[i] = pin.rnea(model, data, q[i], v[i], a[i], fext)
        else:
            tau[i] = pin.rnea(model, data, q[i], v[i], a[i])
            pin.forwardKinematics(model, data, q[i])
        for j in range(1, model.njoints):
            base[i, j - 1] = data.oMi[j].act(data.f[j]).linear
    return tau, base


def joint_torques(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, settings: Settings,
                  threads: int | None = None) -> np.ndarray:
    """Joint torques (N, nv) with gravity and the load, batched (no Python loop per sample).

    tau = RNEA_g(q, v, a) + tau_load(q), tau_load = -J(q)^T F (see :mod:`dynval.references.batched`;
    ``threads`` as there). Equal to :func:`inverse_dynamics`'s torques to round-off (a test checks it).
    """

    model = with_gravity(robot.model, settings.gravity_vector)
    if settings.load is not None and not model.existFrame(settings.load.frame):
        raise SettingsError(f"{robot.name}: no frame {settings.load.frame!r} for the load",
                            frame=settings.load.frame)
    tau = rnea_batch(model, q, v, a, threads=threads)
    if settings.load is not None:
        tau += load_torques(model, q, frame=settings.load.frame, force=settings.load_force, threads=threads)
    return tau


def torques_and_base_forces(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, settings: Settings,
                            threads: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Joint torques (N, nv) with gravity and the load, and the forces joints 1 and 2 transmit (N, 2, 3; N,
    world axes; for the paper's arm RA at A and RB at B), batched: zero-motion translation joints inserted
    before joints 1 and 2 carry those forces (:func:`dynval.references.batched.torques_and_joint_forces`).
    The same numbers as :func:`inverse_dynamics` to round-off (a test checks it); that loop is used where the
    batched form cannot write a joint's rotation.
    """

    model = with_gravity(robot.model, settings.gravity_vector)
    load = None
    if settings.load is not None:
        if not model.existFrame(settings.load.frame):
            raise SettingsError(f"{robot.name}: no frame {settings.load.frame!r} for the load",
                                frame=settings.load.frame)
        load = (settings.load.frame, settings.load_force)
    joints = tuple(range(1, min(3, model.njoints)))
    out = torques_and_joint_forces(model, q, v, a, joints, load=load, threads=threads)
    if out is None:
        tau = joint_torques(robot, q, v, a, settings=settings, threads=threads)
        return tau, inverse_dynamics(robot, q, v, a, settings=settings)[1][:, :2]
    return out


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``rnea`` reference: generalized forces (and for the paper's arms, the joint forces at A and B)."""
    if robot.closures:  # open-tree torques would ignore the loops (the 6R2T arm: see the constraint reference)
        from ..errors import NotApplicableError

        raise NotApplicableError(f"rnea: {robot.name} has loop closures; the tree's RNEA ignores them (the "
                                 "constraint reference solves the closed loop)")
    ok = samples.a_defined
    a = np.where(ok[:, None], samples.a, 0.0)
    if samples.phi is not None:  # the paper's arms: the torques and the joint forces at A and B, batched
        tau, forces = torques_and_base_forces(robot, samples.q, samples.v, a, settings=settings)
    else:
        tau, forces = joint_torques(robot, samples.q, samples.v, a, settings=settings), None
    why = "" if ok.all() else "the acceleration is an impulse there (no finite torque)"
    series = generalized_force_series(samples, tau, source="rnea", defined=ok, why_undefined=why,
                                      units=joint_force_units(robot.model))
    if forces is not None and settings.wants("other"):
        for j, name in enumerate(("RA", "RB")):
            series += world_force_series(samples, forces[:, j, :2], name=name, source="rnea",
                                         defined=ok, why_undefined=why)
    return series
