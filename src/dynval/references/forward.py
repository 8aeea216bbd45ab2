"""Forward dynamics under the torque that drives the samples' motion: the ``aba`` reference (family ``ddq``).

The driving torque (:func:`driving_torque`) is the inverse dynamics of the samples, tau = RNEA(q, v, a)
with the study's gravity (m/s^2, world) and load (a world force F in N at a frame's origin, entering as
-J^T F): N*m for rotational coordinates, N for prismatic ones, in Pinocchio's joint order. It is what a
user's forward-dynamics function is called with (``tau=``, :mod:`dynval.methods.user`), so that the exact
answer is the samples' own acceleration, and what every ``ddq`` reference is given:

* ``aba``: Pinocchio's articulated-body algorithm, ddq = ABA(q, v, tau + J^T F), batched
  (:func:`dynval.references.batched.aba_batch`; a model with mimic joints solves M ddq = tau - h there);
* ``lagrange``: the Lagrangian's own M^-1 (tau - C qd - g + J^T F) (:mod:`dynval.references.lagrange`).

Both run on request only: when a method of the study gives family ``ddq`` (``ReferenceSpec.serves``).
Samples whose acceleration does not exist (``Samples.a_defined`` False: an impulse) have no driving
torque: their ddq is undefined. Closed-loop arms: not applicable (the tree's forward dynamics ignores
the closures).
"""

from __future__ import annotations

import numpy as np

from ..errors import NotApplicableError
from ..metrics import Series
from ..quantities import acceleration_series, joint_force_units
from ..robots import Robot, with_gravity
from ..settings import Settings
from ..trajectories import Samples
from .batched import aba_batch, load_torques
from .rnea import joint_torques

#: Why a driving torque (and so ddq) is undefined at a sample.
UNDEFINED = "the acceleration is an impulse there (no finite driving torque)"


def driving_torque(robot: Robot, samples: Samples, *, settings: Settings) -> tuple[np.ndarray, np.ndarray]:
    """The torque that produces the samples' motion, (N, nv) (module docstring), and where it exists (N,)
    bool; zero where it does not."""
    ok = np.asarray(samples.a_defined, dtype=bool)
    a = np.where(ok[:, None], samples.a, 0.0)
    tau = joint_torques(robot, samples.q, samples.v, a, settings=settings)
    return np.where(ok[:, None], tau, 0.0), ok


def accelerations(robot: Robot, samples: Samples, *, settings: Settings) -> tuple[np.ndarray, np.ndarray]:
    """ddq = ABA(q, v, tau + J^T F) under the driving torque (N, nv), and where it exists."""
    tau, ok = driving_torque(robot, samples, settings=settings)
    if settings.load is not None:  # joint_torques' tau holds -J^T F: add J^T F back (the load's own work)
        tau = tau - load_torques(with_gravity(robot.model, settings.gravity_vector), samples.q,
                                 frame=settings.load.frame, force=settings.load_force)
    ddq = aba_batch(with_gravity(robot.model, settings.gravity_vector), samples.q, samples.v, tau)
    return np.where(ok[:, None], ddq, 0.0), ok


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``aba`` reference: ``ddq1`` ... ``ddqN`` when the study asks for family ``ddq``."""
    if not settings.wants("ddq", default=False):
        return []
    if robot.closures:
        raise NotApplicableError(f"aba: {robot.name} has loop closures; the tree's forward dynamics ignores them")
    ddq, ok = accelerations(robot, samples, settings=settings)
    return acceleration_series(samples, ddq, source="aba", units=joint_force_units(robot.model), defined=ok,
                               why_undefined="" if ok.all() else UNDEFINED)
