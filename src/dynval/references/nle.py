"""Bias forces by Pinocchio's ``nonLinearEffects`` (the ``nle`` reference).

h(q, qd) = C(q, qd) qd + g(q) in Pinocchio's joint order (N*m, or N for a prismatic coordinate), gravity
included, no load: what an engine must agree on besides M and the torques. For a closed-loop arm, the
spanning tree's h at the samples' closed states. Family ``h`` (:func:`dynval.metrics.family`): the
reference produces it when a study asks for it (``dynval compare``, or a method that gives ``h``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..metrics import Series
from ..quantities import bias_series, joint_force_units
from ..robots import Robot, with_gravity
from ..settings import Settings
from ..trajectories import Samples


def bias_forces(robot: Robot, q: np.ndarray, v: np.ndarray, *, gravity: np.ndarray) -> np.ndarray:
    """h = C(q, qd) qd + g(q), (N, nv), for samples q (N, nq), v (N, nv) and gravity (m/s^2, world)."""
    model = with_gravity(robot.model, gravity)
    data = model.createData()
    return np.array([pin.nonLinearEffects(model, data, qi, vi) for qi, vi in zip(q, v)]).reshape(len(q), model.nv)


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``nle`` reference: ``h1`` ... ``hN`` (when the study asks for family ``h``)."""
    if not settings.wants("h", default=False):
        return []
    h = bias_forces(robot, samples.q, samples.v, gravity=settings.gravity_vector)
    return bias_series(samples, h, source="nle", units=joint_force_units(robot.model))
