"""``kind: quintic``: a rest-to-rest point-to-point motion in joint space (docs/trajectory-spec.md).

For every joint, with s = t/T in [0, 1] and D = goal - start:

    q(t)   = start + D*(10 s^3 - 15 s^4 + 6 s^5)
    q'(t)  = D*(30 s^2 - 60 s^3 + 30 s^4)/T
    q''(t) = D*(60 s - 180 s^2 + 120 s^3)/T^2

so q(0) = start, q(T) = goal and velocity and acceleration are zero at both ends. Units: rad (or m
for a prismatic joint), s. Samplings: ``exact`` (the formulas above) and ``paper-fd`` (eq. 17 on the
same positions).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import TrajectoryError
from . import Samples
from .common import (analytic_samplings, check_fields, duration_field, load_field, name_field, require,
                     sample_count, samplings_field, time_grid)
from .joints import JointMap

KIND = "quintic"
FIELDS = ("kind", "name", "duration", "samples", "start", "goal", "samplings", "load")


def _joint_dict(value: Any, *, what: str) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise TrajectoryError(f"{KIND} trajectory: {what} must map joint names to numbers", field=what)
    return {str(k): v for k, v in value.items()}


@dataclass(frozen=True)
class QuinticSpec:
    """A rest-to-rest quintic: ``duration`` (s), ``samples`` (>= 3, both ends included), ``start`` and
    ``goal`` joint coordinates by joint name (rad or m)."""

    name: str
    duration: float
    samples: int
    start: Mapping[str, Any]
    goal: Mapping[str, Any]
    samplings: tuple[str, ...] = ("exact", "paper-fd")
    kind: str = KIND
    load: Any = None

    @classmethod
    def from_dict(cls, spec: Mapping[str, Any], *, base_dir: Path | None = None) -> "QuinticSpec":
        check_fields(spec, FIELDS, kind=KIND)
        return cls(name=name_field(spec, kind=KIND, default="quintic"),
                   duration=duration_field(require(spec, "duration", kind=KIND)),
                   samples=sample_count(require(spec, "samples", kind=KIND), kind=KIND),
                   start=_joint_dict(require(spec, "start", kind=KIND), what="start"),
                   goal=_joint_dict(require(spec, "goal", kind=KIND), what="goal"),
                   samplings=samplings_field(spec, kind=KIND), load=load_field(spec))

    def sample(self, robot, *, allow_limits: bool = False, derivatives: str | None = None) -> dict[str, Samples]:
        """Samples of this motion on ``robot`` (``derivatives`` is ignored: the derivatives are exact)."""
        jmap = JointMap.from_model(robot.model, robot_name=robot.name)
        q0 = jmap.vector(self.start, what=f"{KIND} trajectory {self.name!r}: start")
        q1 = jmap.vector(self.goal, what=f"{KIND} trajectory {self.name!r}: goal")
        t = time_grid(self.duration, self.samples)
        theta, v, a = quintic(t, q0, q1, self.duration)
        return analytic_samplings(jmap, name=self.name, samplings=self.samplings, t=t, theta=theta, v=v, a=a,
                                  allow_limits=allow_limits, kind=KIND, motion=QuinticMotion(q0, q1, self.duration))


class QuinticMotion:
    """One quintic as a function of time: times (S,) -> :func:`quintic`'s (theta, v, a), each (S, n), and
    :meth:`at` one float time -> the same numbers, (n,) each (the same floating-point operations in the same
    order on floats instead of 1-element arrays: an integrator's right-hand side asks for one time)."""

    def __init__(self, q0: np.ndarray, q1: np.ndarray, duration: float) -> None:
        self.q0 = np.asarray(q0, dtype=float)
        self.d = np.asarray(q1, dtype=float) - self.q0
        self.q1 = np.asarray(q1, dtype=float)
        self.duration = duration

    def __call__(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return quintic(times, self.q0, self.q1, self.duration)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        duration, d = self.duration, self.d
        s = float(t) / duration
        s2 = s * s  # numpy's s**2 is a square (s * s); s**3 .. s**5 are pow(), as Python's
        pos = self.q0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
        vel = d * (30 * s2 - 60 * s**3 + 30 * s**4) / duration
        acc = d * (60 * s - 180 * s2 + 120 * s**3) / duration**2
        return pos, vel, acc


def quintic(t: np.ndarray, q0: np.ndarray, q1: np.ndarray, duration: float) -> tuple[np.ndarray, np.ndarray,
                                                                                     np.ndarray]:
    """Positions, velocities, accelerations (N, n) of the rest-to-rest quintic (module docstring)."""
    s = (np.asarray(t, dtype=float) / duration)[:, None]
    d = (np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float))[None, :]
    pos = q0[None, :] + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    vel = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    acc = d * (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    return pos, vel, acc
