"""Method 1's premise on the 6R2T arm (the ``premise`` reference of ``method1-4`` and ``method1-6``).

The same constant-kinetic-energy motion as the 2R arm's premise (:mod:`dynval.references.premise_method1`:
C runs along the samples' path with T constant, energy level from the plan's traverse time), with the
6R2T arm's exact inertia reduced to the path parameter: at every path point the 2R part gives
phi1, phi2 and their derivatives per metre of path (phi', phi''), the loop closure completes them to
every tree coordinate (q' from ``Jc q' = 0``, q'' from ``Jc q'' + gamma(q, q') = 0``), and

    m(s)  = q'^T M(q) q'               (kg; M from CRBA of the tree: the constrained system's inertia)
    m'(s) = 2 q'^T RNEA_{g=0}(q, q', q'')

The element rates per metre (omega_i' of link 1, link 2, actuator 3, actuator 4, absolute) come from the
closed tree's body kinematics with v = q', a = q''. Outputs ``T`` (J, constant), ``omega1..4`` (rad/s),
``eps1..4`` (rad/s^2, undefined at the corner), coordinates ``absolute``.
"""

from __future__ import annotations

import numpy as np

from ..closures import close_trajectory
from ..coordinates import absolute_to_relative
from ..metrics import Series
from ..references.batched import rnea_batch, zero_gravity
from ..references.crba import mass_matrices, path_inertia
from ..references.premise_method1 import PathGeometry, link_geometry, premise_solution
from ..robots import Robot
from ..settings import Settings
from ..trajectories import Samples
from .sixr2t import INDEPENDENT, SixR2T, element_angles, planar_part

APPLIES_TO = ("method1-4", "method1-6")


def geometry_6r2t(arm, planar):
    """``(c, u, branch) -> PathGeometry`` of the 6R2T arm (elements as columns), for premise_solution."""

    model = arm.model

    def geometry(c: np.ndarray, u: np.ndarray, branch: np.ndarray) -> PathGeometry:
        phi, dphi, ddphi = link_geometry(planar, c, u, branch)
        q, dq, ddq = close_trajectory(arm.loop, INDEPENDENT, absolute_to_relative(phi), absolute_to_relative(dphi),
                                      absolute_to_relative(ddphi))
        angle, rate, rate2 = element_angles(arm, q, dq, ddq)
        angle[:, :2] = phi
        mass = mass_matrices(model, q)
        m = path_inertia(model, q, dq, mass=mass)
        tau0 = rnea_batch(zero_gravity(model), q, dq, ddq)
        dm = 2.0 * np.einsum("ni,ni->n", dq, tau0)
        return PathGeometry(angle, rate, rate2, m, dm)

    return geometry


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The premise of ``method1-4``/``method1-6``: T, omega1..4, eps1..4 (NotApplicableError on other arms)."""

    arm = SixR2T.from_robot(robot)
    planar = planar_part(arm)
    sol = premise_solution(robot, samples, planar=planar, geometry=geometry_6r2t(arm, planar))
    return sol.series(samples, applies_to=APPLIES_TO)
