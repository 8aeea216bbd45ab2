"""Trajectories -> :class:`Samples` (positions, velocities, accelerations per sample)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np

from ..errors import TrajectoryError


@runtime_checkable
class Motion(Protocol):
    """The exact motion between samples, what the forward-dynamics references integrate against.

    ``segments``: the smooth pieces, pairs ``(k_first, k_last)`` of sample indices (a corner or an impulse
    between two pieces); ``state(t, segment)``: Pinocchio's (q (nq,), v (nv,), a (nv,)) at time t (s) on that
    piece, in rad, rad/s, rad/s^2 (m, m/s, m/s^2 for prismatic joints); an array of times gives stacked states.
    """

    segments: tuple[tuple[int, int], ...]

    def state(self, t, segment: int = 0) -> tuple[Any, Any, Any]:  # pragma: no cover - a protocol
        ...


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
        kind: the trajectory's kind (``quintic``, ``fourier``, ``csv``, a case's named trajectory), "" if unknown.
        derivatives: how v and a were estimated from positions (a CSV's scheme), "" when they were not.
        joint_names: the joints of the coordinates, in q's order (a closed loop: every tree joint), or ()
            when they are the robot's own (``Robot.joint_names``).
        theta: the positions in joint coordinates (N, nv): rad for revolute and continuous joints (the angle,
            where q holds cos and sin), m for prismatic ones; None when not kept.
        independent: a closed loop's coordinates whose motion is imposed (the actuated joints, or a case's
            own choice), () for an open chain.
        warnings: what building the samples tolerated (a joint limit left with ``allow_limits``...).
        motion: the exact motion between samples (:class:`Motion`), or None (a sampling with differenced
            derivatives, a CSV).
        case: a case's own per-sample data, by name (the paper's path points ``xc``, ``yc``, ``xb``, ``yb``
            in m; the 6R2T arm's actuator lengths ``L``, ``Ldot``, ``Lddot`` and transmission angles ``mu``).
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
    kind: str = ""
    derivatives: str = ""
    joint_names: tuple[str, ...] = ()
    theta: np.ndarray | None = None
    independent: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    motion: Motion | None = None
    case: Mapping[str, Any] = field(default_factory=dict)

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
