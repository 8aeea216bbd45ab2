"""Random states for the tests (seeded): inputs to feed the code under test, not expected values."""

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
                   a_defined=np.ones(n, bool), coordinates="relative", phi=phi, omega=omega, eps=eps, extra={})
