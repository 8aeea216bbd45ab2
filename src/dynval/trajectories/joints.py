"""Joint coordinates of a robot by NAME: what a trajectory spec's keys mean and where they go in q, v.

Pinocchio orders ``q`` and ``v`` depth-first over the URDF tree, not in the order the file lists the
joints, so a trajectory never maps columns by position: :class:`JointMap` looks every name up.

Each actuated joint has one generalized coordinate ``theta`` in a spec (rad for revolute and
continuous joints, m for prismatic ones) and one velocity entry. Pinocchio stores a continuous
joint (``JointModelRUB*``, unbounded revolute) with ``nq = 2``: ``(cos theta, sin theta)``;
:meth:`JointMap.configuration` writes that from the angle, so continuous joints are handled, not
refused. Joints with more than one degree of freedom (spherical, planar, free-flyer) have no single
angle a spec could give and are refused with :class:`~dynval.errors.TrajectoryError`.

Limits (URDF ``<limit lower upper velocity>`` as Pinocchio read them): a position range counts only
when ``lower < upper`` and both are finite (example-robot-data's double pendulum declares
``lower = upper = 0``, i.e. none); a velocity limit only when it is positive and finite. Continuous
joints have no position limit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Mapping

import numpy as np

from ..errors import TrajectoryError


@dataclass(frozen=True)
class JointInfo:
    """One actuated joint.

    Attributes:
        name: the URDF joint name. kind: ``revolute``, ``continuous`` or ``prismatic``.
        index: 0-based index in ``v`` (= the ``i`` of ``tau{i+1}``). idx_q: first index in ``q``.
        nq: 1, or 2 for a continuous joint (cos, sin).
        lower, upper: position limits (rad or m), None when the URDF gives none.
        velocity: velocity limit (rad/s or m/s), None when the URDF gives none.
        unit: ``rad`` or ``m``.
    """

    name: str
    kind: str
    index: int
    idx_q: int
    nq: int
    lower: float | None
    upper: float | None
    velocity: float | None

    @property
    def unit(self) -> str:
        return "m" if self.kind == "prismatic" else "rad"


def _kind(shortname: str) -> str | None:
    if shortname.startswith("JointModelRUB"):
        return "continuous"
    if shortname.startswith("JointModelR") and not shortname.startswith("JointModelRevoluteUnbounded"):
        return "revolute"
    if shortname.startswith("JointModelRevoluteUnbounded"):
        return "continuous"
    if shortname.startswith("JointModelP") and not shortname.startswith("JointModelPlanar"):
        return "prismatic"
    return None


@dataclass(frozen=True, eq=False)
class JointMap:
    """The actuated joints of a model, in Pinocchio's order, looked up by name.

    Build it with :meth:`from_model`. ``joints[i]`` is the joint of ``v[i]``.
    """

    joints: tuple[JointInfo, ...]
    nq: int
    nv: int
    robot_name: str = ""

    @classmethod
    def from_model(cls, model, *, robot_name: str = "") -> "JointMap":
        """Read the joints of a Pinocchio model.

        Raises:
            TrajectoryError: a joint with several degrees of freedom (spherical, planar, free-flyer).
        """
        joints = []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nv == 0:
                continue
            kind = _kind(jm.shortname())
            if kind is None or jm.nv != 1:
                raise TrajectoryError(
                    f"{robot_name or model.name}: joint {model.names[j]!r} is a {jm.shortname()} with "
                    f"{jm.nv} degrees of freedom; trajectories give one coordinate per joint (revolute, "
                    "continuous or prismatic)", joint=str(model.names[j]))
            iq, iv = int(jm.idx_q), int(jm.idx_v)
            lower = upper = None
            if kind != "continuous":
                lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
                if np.isfinite(lo) and np.isfinite(hi) and lo < hi:
                    lower, upper = lo, hi
            vel = float(model.velocityLimit[iv])
            velocity = vel if np.isfinite(vel) and vel > 0 else None
            joints.append(JointInfo(name=str(model.names[j]), kind=kind, index=iv, idx_q=iq, nq=int(jm.nq),
                                    lower=lower, upper=upper, velocity=velocity))
        joints.sort(key=lambda ji: ji.index)
        return cls(joints=tuple(joints), nq=int(model.nq), nv=int(model.nv), robot_name=robot_name or str(model.name))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def __getitem__(self, name: str) -> JointInfo:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(name)

    def check_names(self, given: Iterable[str], *, what: str, required: bool = True) -> None:
        """Refuse unknown names, repeated names and (if ``required``) missing ones.

        Raises:
            TrajectoryError: with ``joint`` the first offending name.
        """
        given = list(given)
        known = set(self.names)
        seen: set[str] = set()
        for name in given:
            if name not in known:
                raise TrajectoryError(f"{what}: unknown joint {name!r} (the robot {self.robot_name!r} has "
                                      f"{', '.join(self.names)})", joint=name)
            if name in seen:
                raise TrajectoryError(f"{what}: joint {name!r} appears twice", joint=name)
            seen.add(name)
        if required:
            for name in self.names:
                if name not in seen:
                    raise TrajectoryError(f"{what}: joint {name!r} is missing (every joint of "
                                          f"{self.robot_name!r} must be given)", joint=name)

    def vector(self, values: Mapping[str, float], *, what: str) -> np.ndarray:
        """A (nv,) vector from a name -> value mapping (all joints required, finite numbers)."""
        self.check_names(values, what=what)
        out = np.empty(self.nv)
        for j in self.joints:
            out[j.index] = finite_number(values[j.name], what=f"{what}[{j.name!r}]", joint=j.name)
        return out

    def configuration(self, theta: np.ndarray) -> np.ndarray:
        """Pinocchio configurations q (N, nq) from joint coordinates theta (N, nv).

        A continuous joint's two entries are (cos theta, sin theta); every other joint's is theta.
        """
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        q = np.zeros((theta.shape[0], self.nq))
        for j in self.joints:
            if j.kind == "continuous":
                q[:, j.idx_q] = np.cos(theta[:, j.index])
                q[:, j.idx_q + 1] = np.sin(theta[:, j.index])
            else:
                q[:, j.idx_q] = theta[:, j.index]
        return q

    def coordinates(self, q: np.ndarray) -> np.ndarray:
        """Joint coordinates theta (N, nv) from configurations q (N, nq) (atan2 for continuous joints)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        theta = np.zeros((q.shape[0], self.nv))
        for j in self.joints:
            if j.kind == "continuous":
                theta[:, j.index] = np.arctan2(q[:, j.idx_q + 1], q[:, j.idx_q])
            else:
                theta[:, j.index] = q[:, j.idx_q]
        return theta


def finite_number(value: Any, *, what: str, **data: Any) -> float:
    """``value`` as a finite float, else a TrajectoryError naming ``what`` (booleans are not numbers);
    ``data`` (e.g. ``joint=`` or ``field=``) is the error's offending data."""
    if isinstance(value, bool):
        raise TrajectoryError(f"{what} must be a number, got {value!r}", **data)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{what} must be a number, got {value!r}", **data) from None
    if not np.isfinite(x):
        raise TrajectoryError(f"{what} must be finite, got {value!r}", **data)
    return x
