"""Trajectories -> :class:`Samples` (positions, velocities, accelerations per sample)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import TrajectoryError


@dataclass(frozen=True, eq=False)
class Samples:
    """A trajectory sampled at N instants.

    Arrays are (N,) or (N, nv), in SI units (rad, rad/s, rad/s^2 for revolute joints; m... for
    prismatic ones).

    Attributes:
        name: the trajectory's name (``paper-path``, ``paper-speed-law``, a user's name).
        sampling: how v and a were obtained: ``paper-fd`` (the paper's backward differences, eq. 17),
            ``exact`` (analytic derivatives), ``central``, ``spline``, ...
        k: sample indices (int).
        t: times, s.
        q, v, a: joint positions, velocities, accelerations in Pinocchio's joint order
            (``coordinates`` says which set: ``relative`` for the paper's arms, ``joint`` otherwise).
        a_defined: False where the acceleration does not exist (an impulse, e.g. the paper path's
            corner in the exact sampling); values there are not to be used.
        phi, omega, eps: for the paper's arms, the paper's absolute link angles against the x-axis
            (rad), their speeds (rad/s) and accelerations (rad/s^2); None otherwise.
        extra: anything else a trajectory knows (e.g. the target point C, m).
    """

    name: str
    sampling: str
    k: np.ndarray
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    a_defined: np.ndarray
    coordinates: str = "joint"
    phi: np.ndarray | None = None
    omega: np.ndarray | None = None
    eps: np.ndarray | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.k)
        for label in ("t", "q", "v", "a", "a_defined"):
            arr = getattr(self, label)
            if len(arr) != n:
                raise TrajectoryError(f"samples {self.name!r}: {label} has {len(arr)} rows, k has {n}")
        for label in ("q", "v"):
            arr = getattr(self, label)
            if not np.all(np.isfinite(arr)):
                bad = int(np.argwhere(~np.isfinite(arr))[0][0])
                raise TrajectoryError(f"samples {self.name!r}: {label} is not finite at k = {int(self.k[bad])}",
                                      k=int(self.k[bad]))

    @property
    def n(self) -> int:
        return len(self.k)

    @property
    def dt(self) -> float:
        """The sample spacing (s) when uniform; raises otherwise."""
        steps = np.diff(self.t)
        if len(steps) == 0 or not np.allclose(steps, steps[0], rtol=1e-9, atol=0.0):
            raise TrajectoryError(f"samples {self.name!r} are not uniformly spaced in time")
        return float(steps[0])

    def describe(self) -> dict[str, Any]:
        """The ``trajectory`` block of metrics.json."""
        out: dict[str, Any] = {"name": self.name, "samples": self.n}
        try:
            out["dt"] = round(self.dt, 12)
        except TrajectoryError:
            out["dt"] = None
        return out
