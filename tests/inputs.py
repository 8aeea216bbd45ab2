"""Inputs the tests feed the code under test (poses, seeded random states): never expected values."""

from __future__ import annotations

import numpy as np

from dynval.coordinates import absolute_to_relative
from dynval.trajectories import Samples


def random_2r_base(n: int, seed: int) -> Samples:
    """Random 2R states (the paper's absolute angles, rad; rad/s; rad/s^2) around the paper's path, away
    from the 6R2T arm's dead points: the independent coordinates to close the 6R2T loops from."""
    rng = np.random.default_rng(seed)
    phi = np.stack([rng.uniform(0.55, 1.25, n), rng.uniform(-0.5, 0.4, n)], axis=1)
    omega = rng.uniform(-1.5, 1.5, (n, 2))
    eps = rng.uniform(-4.0, 4.0, (n, 2))
    return Samples(name="random", sampling="random", k=np.arange(n), t=np.arange(n) * 0.01,
                   q=absolute_to_relative(phi), v=absolute_to_relative(omega), a=absolute_to_relative(eps),
                   a_defined=np.ones(n, bool), coordinates="relative", phi=phi, omega=omega, eps=eps)


#: A reach of the Panda (example-robot-data) from a bent pose, rad and m (fingers), for quintic specs.
PANDA_START = {"panda_joint1": 0.0, "panda_joint2": -0.5, "panda_joint3": 0.0, "panda_joint4": -2.0,
               "panda_joint5": 0.0, "panda_joint6": 1.5, "panda_joint7": 0.7, "panda_finger_joint1": 0.02,
               "panda_finger_joint2": 0.02}
PANDA_GOAL = {"panda_joint1": 1.0, "panda_joint2": 0.3, "panda_joint3": 0.5, "panda_joint4": -1.2,
              "panda_joint5": 0.6, "panda_joint6": 2.2, "panda_joint7": -0.3, "panda_finger_joint1": 0.035,
              "panda_finger_joint2": 0.035}
