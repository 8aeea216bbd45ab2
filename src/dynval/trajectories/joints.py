"""Joint coordinates of a robot by NAME: what a trajectory spec's keys mean and where they go in q, v.

Pinocchio orders ``q`` and ``v`` depth-first over the URDF tree, not in the order the file lists the
joints, so a trajectory never maps columns by position: :class:`JointMap` looks every name up.

Each actuated joint has one generalized coordinate ``theta`` in a spec (rad for revolute and
continuous joints, m for prismatic ones) and one velocity entry. Pinocchio stores a continuous
joint (``JointModelRUB*``, unbounded revolute) with ``nq = 2``: ``(cos theta, sin theta)``;
:meth:`JointMap.configuration` writes that from the angle, so continuous joints are handled, not
refused. Joints with more than one degree of freedom (spherical, planar, free-flyer) have no single
angle a spec could give and are refused with :class:`~dynval.errors.TrajectoryError`.

A ``<mimic>`` joint (Pinocchio's ``JointModelMimic``: q_m = multiplier * q_leader + offset) is no
coordinate of its own: :attr:`JointMap.followers` lists them, a trajectory gives its leader only, and a
follower given anyway is checked against its coupling where it is given (:meth:`JointMap.check_coupling`:
a value that differs names the leader and the sample k).

Limits (URDF ``<limit lower upper velocity>`` as Pinocchio read them): a position range counts only
when ``lower < upper`` and both are finite (example-robot-data's double pendulum declares
``lower = upper = 0``, i.e. none); a velocity limit only when it is positive and finite. Continuous
joints have no position limit.
"""

from __future__ import annotations

import functools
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


@dataclass(frozen=True)
class Follower:
    """A mimic joint: ``name`` = ``multiplier`` * ``leader`` + ``offset`` (rad or m, as the joints' units)."""

    name: str
    leader: str
    multiplier: float
    offset: float

    def value(self, leader: np.ndarray, *, rate: bool = False) -> np.ndarray:
        """The follower's coordinate from its leader's (``rate``: a velocity or acceleration: no offset)."""
        return self.multiplier * np.asarray(leader, dtype=float) + (0.0 if rate else self.offset)


#: A follower given anyway must match its coupling to this (rad or m, relative to the larger of 1 and |q|).
COUPLING_TOL = 1e-9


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


def position_limits(model, iq: int, kind: str | None) -> tuple[float | None, float | None]:
    """The position range of the one-coordinate joint whose q starts at ``iq`` (rad or m; module docstring),
    (None, None) when the URDF gives none (a continuous joint never has one)."""
    if kind not in ("revolute", "prismatic"):
        return None, None
    lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
    return (lo, hi) if np.isfinite(lo) and np.isfinite(hi) and lo < hi else (None, None)


def positive_limit(value: float) -> float | None:
    """A velocity or effort limit as the URDF gives it: positive and finite, else None (no limit)."""
    value = float(value)
    return value if np.isfinite(value) and value > 0 else None


def joint_table(model) -> list[dict[str, Any]]:
    """Every joint of a Pinocchio model in its order (that of q and v), for the report's ``robot`` block:
    name, ``type`` (``revolute``, ``continuous``, ``prismatic``, else Pinocchio's own name of the joint
    model, e.g. ``JointModelMimic``), ``q_index`` and ``nq`` (its coordinates q[q_index : q_index + nq]),
    ``v_index`` and ``nv`` (its velocities), and ``limits``: ``lower``, ``upper`` (rad or m), ``velocity``
    (rad/s or m/s), ``effort`` (N*m or N), each None where the URDF gives none."""
    out = []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        kind = _kind(jm.shortname()) if jm.nv == 1 else None
        iq, iv = int(jm.idx_q), int(jm.idx_v)
        lower, upper = position_limits(model, iq, kind)
        one = jm.nv == 1
        out.append({"name": str(model.names[j]), "type": kind or jm.shortname(), "q_index": iq, "nq": int(jm.nq),
                    "v_index": iv, "nv": int(jm.nv),
                    "limits": {"lower": lower, "upper": upper,
                               "velocity": positive_limit(model.velocityLimit[iv]) if one else None,
                               "effort": positive_limit(model.effortLimit[iv]) if one else None}})
    return out


@dataclass(frozen=True, eq=False)
class JointMap:
    """The actuated joints of a model, in Pinocchio's order, looked up by name.

    Build it with :meth:`from_model`. ``joints[i]`` is the joint of ``v[i]``.
    """

    joints: tuple[JointInfo, ...]
    nq: int
    nv: int
    robot_name: str = ""
    followers: tuple[Follower, ...] = ()

    @classmethod
    def from_model(cls, model, *, robot_name: str = "") -> "JointMap":
        """Read the joints of a Pinocchio model.

        Raises:
            TrajectoryError: a joint with several degrees of freedom (spherical, planar, free-flyer).
        """
        joints = []
        leaders = dict(zip((int(i) for i in model.mimicking_joints), (int(i) for i in model.mimicked_joints)))
        followers = []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.shortname() == "JointModelMimic":
                inner = jm.extract()
                followers.append(Follower(str(model.names[j]), str(model.names[leaders[j]]), float(inner.scaling),
                                          float(inner.offset)))
                continue
            if jm.nv == 0:
                continue
            kind = _kind(jm.shortname())
            if kind is None or jm.nv != 1:
                raise TrajectoryError(
                    f"{robot_name or model.name}: joint {model.names[j]!r} is a {jm.shortname()} with "
                    f"{jm.nv} degrees of freedom; trajectories give one coordinate per joint (revolute, "
                    "continuous or prismatic)", joint=str(model.names[j]))
            iq, iv = int(jm.idx_q), int(jm.idx_v)
            lower, upper = position_limits(model, iq, kind)
            velocity = positive_limit(model.velocityLimit[iv])
            joints.append(JointInfo(name=str(model.names[j]), kind=kind, index=iv, idx_q=iq, nq=int(jm.nq),
                                    lower=lower, upper=upper, velocity=velocity))
        joints.sort(key=lambda ji: ji.index)
        return cls(joints=tuple(joints), nq=int(model.nq), nv=int(model.nv), robot_name=robot_name or str(model.name),
                   followers=tuple(followers))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def __getitem__(self, name: str) -> JointInfo:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(name)

    def follower(self, name: str) -> Follower | None:
        return next((f for f in self.followers if f.name == name), None)

    def given_followers(self, given: Iterable[str]) -> list[Follower]:
        """The mimic joints among ``given`` names (in ``followers`` order)."""
        names = set(given)
        return [f for f in self.followers if f.name in names]

    def check_coupling(self, theta: np.ndarray, values: Mapping[str, np.ndarray], *, what: str,
                       k: np.ndarray | None = None, rate: bool = False) -> None:
        """Refuse a mimic joint's given values (name -> (N,)) that differ from its coupling to its leader,
        whose values are ``theta`` (N, nv) (``rate``: velocities or accelerations, no offset); ``k``: the
        sample index of each row (None: one vector that is no sample, e.g. a quintic's start).

        Raises:
            TrajectoryError: naming the follower, its leader and the first sample k where they differ.
        """
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        for f in self.followers:
            if f.name not in values:
                continue
            given = np.asarray(values[f.name], dtype=float).reshape(-1)
            want = f.value(theta[:, self[f.leader].index], rate=rate)
            bad = np.abs(given - want) > COUPLING_TOL * np.maximum(1.0, np.abs(want))
            if np.any(bad):
                i = int(np.argmax(bad))
                kk = None if k is None else int(k[i])
                coupling = f"{f.multiplier:g} * {f.leader}" + ("" if rate else f" + {f.offset:g}")
                at = "" if kk is None else f" at k = {kk}"
                raise TrajectoryError(f"{what}: joint {f.name!r} is a mimic joint of {f.leader!r} ({f.name} = "
                                      f"{coupling}) but is given {given[i]:.9g}{at} where its coupling gives "
                                      f"{want[i]:.9g}; leave it out: a mimic joint follows its leader", joint=f.name,
                                      leader=f.leader, k=kk)

    def check_names(self, given: Iterable[str], *, what: str, required: bool = True) -> None:
        """Refuse unknown names, repeated names and (if ``required``) missing ones; a mimic joint's name is
        known and never required (:meth:`check_coupling` checks its values).

        Raises:
            TrajectoryError: with ``joint`` the first offending name.
        """
        given = list(given)
        known = set(self.names) | {f.name for f in self.followers}
        seen: set[str] = set()
        for name in given:
            if name not in known:
                raise TrajectoryError(f"{what}: unknown joint {name!r} (the robot {self.robot_name!r} has "
                                      f"{', '.join(self.names)}{self._follower_note()})", joint=name)
            if name in seen:
                raise TrajectoryError(f"{what}: joint {name!r} appears twice", joint=name)
            seen.add(name)
        if required:
            for name in self.names:
                if name not in seen:
                    raise TrajectoryError(f"{what}: joint {name!r} is missing (every joint of "
                                          f"{self.robot_name!r} must be given)", joint=name)

    def _follower_note(self) -> str:
        if not self.followers:
            return ""
        return "; mimic joints, which follow: " + ", ".join(f"{f.name} (of {f.leader})" for f in self.followers)

    def follower_values(self, values: Mapping[str, Any], *, what: str) -> dict[str, float]:
        """The mimic joints' entries of a name -> value mapping, as finite numbers."""
        return {f.name: finite_number(values[f.name], what=f"{what}[{f.name!r}]", joint=f.name)
                for f in self.given_followers(values)}

    def vector(self, values: Mapping[str, float], *, what: str) -> np.ndarray:
        """A (nv,) vector from a name -> value mapping (all joints required, finite numbers; a mimic
        joint's entry is checked with :meth:`check_coupling`, never part of the vector)."""
        self.check_names(values, what=what)
        out = np.empty(self.nv)
        for j in self.joints:
            out[j.index] = finite_number(values[j.name], what=f"{what}[{j.name!r}]", joint=j.name)
        self.check_coupling(out[None, :], self.follower_values(values, what=what), what=what)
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

    @functools.cached_property
    def _layout(self) -> tuple[np.ndarray, np.ndarray, tuple[JointInfo, ...]]:
        """(q indices, theta indices) of the joints stored as themselves, and the continuous joints."""
        plain = [j for j in self.joints if j.kind != "continuous"]
        return (np.array([j.idx_q for j in plain], dtype=int), np.array([j.index for j in plain], dtype=int),
                tuple(j for j in self.joints if j.kind == "continuous"))

    def configuration_at(self, theta: np.ndarray) -> np.ndarray:
        """One configuration q (nq,) from one theta (nv,): :meth:`configuration`'s values, with one indexing
        instead of a loop over the joints (the integrators ask for one state per right-hand side)."""
        iq, ix, continuous = self._layout
        q = np.zeros(self.nq)
        q[iq] = theta[ix]
        for j in continuous:
            q[j.idx_q] = np.cos(theta[[j.index]])[0]
            q[j.idx_q + 1] = np.sin(theta[[j.index]])[0]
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
        raise TrajectoryError(f"{what} must be a number, got {shown_value(value)}", **data)
    try:
        x = float(value)
    except OverflowError:  # a whole number beyond float64 (JSON and YAML read 1 and 400 zeros as an int)
        raise TrajectoryError(f"{what} must be finite, got {shown_value(value)}", **data) from None
    except (TypeError, ValueError):
        raise TrajectoryError(f"{what} must be a number, got {shown_value(value)}", **data) from None
    if not np.isfinite(x):
        raise TrajectoryError(f"{what} must be finite, got {shown_value(value)}", **data)
    return x


def shown_value(value: Any, limit: int = 40) -> str:
    """``repr(value)`` for an error line, at most ``limit`` characters: a whole number of 400 digits is said
    as "an integer of 401 digits", anything else longer is cut with "..."."""
    if isinstance(value, int) and not isinstance(value, bool):
        digits = len(str(abs(value))) if abs(value) < 10 ** 4000 else None
        if digits is not None and digits <= limit:
            return repr(value)
        return f"an integer of {digits} digits" if digits is not None else "an integer of over 4000 digits"
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."
