"""What every trajectory kind shares: spec field checks, the time grid, Samples for joint-space arms,
and the URDF joint-limit check.

A trajectory builds one :class:`~dynval.trajectories.Samples` per *sampling* (how v and a were
obtained): ``exact`` (analytic derivatives), ``paper-fd`` (the paper's backward differences of the
same positions, eq. 17), or a CSV's scheme (``central``, ``spline``, ``paper-fd``) or ``given``
(velocity and acceleration columns). Coordinates are ``joint`` (Pinocchio's joint coordinates; for
a continuous joint the angle, from which q = (cos, sin) is written).
"""

from __future__ import annotations

import warnings
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import TrajectoryError
from ..limits import MAX_ACCELERATION, MAX_COORDINATE, MAX_SPEED, MAX_TIME, SAMPLES, beyond
from ..settings import load_from_spec
from . import Samples
from .derivatives import paper_fd
from .joints import JointMap, finite_number

#: The samplings an analytic trajectory (quintic, Fourier) can give.
ANALYTIC_SAMPLINGS = ("exact", "paper-fd")


class JointLimitWarning(UserWarning):
    """A trajectory leaves a URDF joint limit and ``allow_limits`` was set."""


def require(spec: Mapping[str, Any], key: str, *, kind: str) -> Any:
    if key not in spec:
        raise TrajectoryError(f"{kind} trajectory: field {key!r} is missing", field=key)
    return spec[key]


def check_fields(spec: Mapping[str, Any], allowed: tuple[str, ...], *, kind: str) -> None:
    """Refuse unknown fields (a typo must not be silently ignored)."""
    for key in spec:
        if key not in allowed:
            raise TrajectoryError(f"{kind} trajectory: unknown field {key!r} (allowed: {', '.join(allowed)})",
                                  field=key)


def name_field(spec: Mapping[str, Any], *, kind: str, default: str) -> str:
    name = spec.get("name", default)
    if not isinstance(name, str) or not name.strip() or any(c in name for c in ",\n\r"):
        raise TrajectoryError(f"{kind} trajectory: name must be a non-empty string without commas or "
                              f"line breaks, got {name!r}", field="name")
    return name.strip()


def positive_number(value: Any, *, what: str, limit: float | None = None, unit: str = "") -> float:
    """``value`` as a float in (0, ``limit``] (a TrajectoryError naming ``what`` otherwise)."""
    x = finite_number(value, what=what, field=what)
    if x <= 0:
        raise TrajectoryError(f"{what} must be positive, got {value!r}", field=what)
    if limit is not None and x > limit:
        raise TrajectoryError(f"{what}: {beyond(x, limit)} {unit} is beyond the {limit:g} {unit} dynval accepts",
                              field=what)
    return x


def duration_field(value: Any) -> float:
    """A trajectory's ``duration`` (s): positive, at most :data:`~dynval.limits.MAX_TIME`."""
    return positive_number(value, what="duration", limit=MAX_TIME, unit="s")


def sample_count(value: Any, *, kind: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) and not (
            isinstance(value, float) and value.is_integer()):
        raise TrajectoryError(f"{kind} trajectory: samples must be an integer, got {value!r}", field="samples")
    n = int(value)
    if n < 3:
        raise TrajectoryError(f"{kind} trajectory: needs at least three samples, got {n}", field="samples")
    return SAMPLES.check(n, what=f"{kind} trajectory", error=TrajectoryError, field="samples")


def samplings_field(spec: Mapping[str, Any], *, kind: str) -> tuple[str, ...]:
    """The ``samplings`` field of an analytic spec: a subset of ``exact``, ``paper-fd`` (default both)."""
    value = spec.get("samplings", list(ANALYTIC_SAMPLINGS))
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, (list, tuple)) or not value:
        raise TrajectoryError(f"{kind} trajectory: samplings must be a non-empty list of "
                              f"{', '.join(ANALYTIC_SAMPLINGS)}", field="samplings")
    out = []
    for s in value:
        if s not in ANALYTIC_SAMPLINGS:
            raise TrajectoryError(f"{kind} trajectory: unknown sampling {s!r} (choose "
                                  f"{', '.join(ANALYTIC_SAMPLINGS)})", field="samplings")
        if s not in out:
            out.append(s)
    return tuple(sorted(out))


def load_field(spec: Mapping[str, Any]) -> Any:
    """The optional ``load`` field: ``{"frame": NAME, "force": [FX, FY, FZ]}`` (N, world axes) or
    ``"FRAME:FX,FY,FZ"`` -> :class:`~dynval.settings.Load` (None when absent)."""
    if spec.get("load") is None:
        return None
    return load_from_spec(spec["load"])


def time_grid(duration: float, samples: int) -> np.ndarray:
    """``samples`` instants from 0 to ``duration`` (s), both ends included."""
    return np.linspace(0.0, duration, samples)


def check_finite(x: np.ndarray, jmap: JointMap, *, what: str, name: str, k: np.ndarray | None = None) -> None:
    """Refuse NaN/inf in an (N, nv) array, naming the joint and the sample k."""
    bad = ~np.isfinite(x)
    if np.any(bad):
        i, j = (int(c) for c in np.argwhere(bad)[0])
        kk = int(k[i]) if k is not None else i
        raise TrajectoryError(f"trajectory {name!r}: {what} of joint {jmap.joints[j].name!r} is not finite "
                              f"at k = {kk}", joint=jmap.joints[j].name, k=kk)


def check_limits(jmap: JointMap, theta: np.ndarray, v: np.ndarray | None, *, name: str, allow: bool,
                 sampling: str = "", tol: float = 1e-9) -> list[str]:
    """Check positions (and velocities) against the URDF limits.

    Returns the warnings (one per joint and kind of limit) when ``allow``; otherwise raises.

    Raises:
        TrajectoryError: the first violation, naming the joint and the first sample k.
    """
    messages = []
    for j in jmap.joints:
        col = theta[:, j.index]
        if j.lower is not None:
            out = (col < j.lower - tol) | (col > j.upper + tol)
            if np.any(out):
                k = int(np.argmax(out))
                messages.append((j.name, k, f"trajectory {name!r}: joint {j.name!r} leaves its URDF position "
                                 f"limits [{j.lower:.6g}, {j.upper:.6g}] {j.unit} at k = {k} "
                                 f"(q = {col[k]:.6g} {j.unit})"))
        if v is not None and j.velocity is not None:
            vcol = v[:, j.index]
            out = np.abs(vcol) > j.velocity * (1 + tol)
            if np.any(out):
                k = int(np.argmax(out))
                unit = j.unit + "/s"
                where = f" in the {sampling} sampling" if sampling else ""
                messages.append((j.name, k, f"trajectory {name!r}: joint {j.name!r} exceeds its URDF velocity "
                                 f"limit {j.velocity:.6g} {unit} at k = {k}{where} (v = {vcol[k]:.6g} {unit})"))
    if messages and not allow:
        joint, k, text = messages[0]
        raise TrajectoryError(text + "; use --allow-limits (allow_limits=True) to run anyway", joint=joint, k=k)
    for _, _, text in messages:
        warnings.warn(text, JointLimitWarning, stacklevel=3)
    return [text for _, _, text in messages]


def check_range(x: np.ndarray, jmap: JointMap, *, what: str, limit: float, unit: str, name: str) -> None:
    """Refuse values beyond ``limit`` in an (N, nv) array (``unit`` per joint: rad or m, then ``unit``),
    naming the joint and the sample k: beyond it the dynamics' products overflow float64."""
    big = np.abs(x) > limit
    if np.any(big):
        i, j = (int(c) for c in np.argwhere(big)[0])
        joint = jmap.joints[j]
        raise TrajectoryError(f"trajectory {name!r}: {what} of joint {joint.name!r} at k = {i} is "
                              f"{beyond(float(x[i, j]), limit)} {joint.unit}{unit}, beyond the {limit:g} dynval accepts",
                              joint=joint.name, k=i)


def joint_samples(jmap: JointMap, *, name: str, sampling: str, t: np.ndarray, theta: np.ndarray,
                  v: np.ndarray, a: np.ndarray, **fields: Any) -> Samples:
    """Samples in ``joint`` coordinates from joint coordinates theta (N, nv), v, a (N, nv); ``fields``: more
    :class:`Samples` fields (kind, derivatives, warnings, motion).

    Raises:
        TrajectoryError: a value that is not finite, or beyond :data:`~dynval.limits.MAX_COORDINATE`,
            :data:`~dynval.limits.MAX_SPEED` or :data:`~dynval.limits.MAX_ACCELERATION`.
    """
    n = len(t)
    k = np.arange(n)
    for label, arr, limit, unit in (("position", theta, MAX_COORDINATE, ""), ("velocity", v, MAX_SPEED, "/s"),
                                    ("acceleration", a, MAX_ACCELERATION, "/s^2")):
        check_finite(arr, jmap, what=label, name=name, k=k)
        check_range(np.asarray(arr, dtype=float), jmap, what=label, limit=limit, unit=unit, name=name)
    return Samples(name=name, sampling=sampling, k=k, t=np.asarray(t, dtype=float),
                   q=jmap.configuration(theta), v=np.asarray(v, dtype=float), a=np.asarray(a, dtype=float),
                   a_defined=np.ones(n, dtype=bool), coordinates="joint", theta=np.asarray(theta, dtype=float),
                   joint_names=tuple(jmap.names), **fields)


class AnalyticMotion:
    """The exact motion of an analytic trajectory at any time t: what ``Samples.motion`` holds
    on the ``exact`` sampling (the continuous-motion protocol of the ABA references, see
    :class:`dynval.paper.path.PathMotion`).

    ``segments`` = ``((0, N - 1),)`` (one smooth piece over all samples); ``state(t, segment)`` gives
    Pinocchio's (q (nq,), v (nv,), a (nv,)) at time t (s), in rad, rad/s, rad/s^2 (m... for prismatic
    joints); a float t gives one state, an array of times stacked states. ``fn`` maps times (S,) to
    (theta, v, a), each (S, nv); it may have ``at(t)`` giving the same numbers for one float t, (nv,) each.
    """

    def __init__(self, jmap: JointMap, n: int, fn: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]):
        self.segments = ((0, n - 1),)
        self._jmap = jmap
        self._fn = fn

    def state(self, t, segment: int = 0):
        at = getattr(self._fn, "at", None)
        if at is not None and np.ndim(t) == 0:  # one time (an integrator's right-hand side): the same numbers
            theta, v, a = at(float(t))
            return self._jmap.configuration_at(theta), v, a
        times = np.atleast_1d(np.asarray(t, dtype=float))
        theta, v, a = self._fn(times)
        q = self._jmap.configuration(theta)
        if np.ndim(t) == 0:
            return q[0], v[0], a[0]
        return q, v, a


def analytic_samplings(jmap: JointMap, *, name: str, samplings: tuple[str, ...], t: np.ndarray,
                       theta: np.ndarray, v: np.ndarray, a: np.ndarray, allow_limits: bool, kind: str = "",
                       motion: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None,
                       ) -> dict[str, Samples]:
    """``exact`` (the given analytic v, a; with ``motion``, the function t -> (theta, v, a) that gave them,
    kept as the samples' ``motion``) and/or ``paper-fd`` (eq. 17 on the same positions)."""
    warn = check_limits(jmap, theta, v, name=name, allow=allow_limits, sampling="exact")
    out = {}
    for s in samplings:
        exact_motion = None
        if s == "exact":
            vv, aa = v, a
            if motion is not None:
                exact_motion = AnalyticMotion(jmap, len(t), motion)
        else:
            vv, aa = paper_fd(t, theta)
        out[s] = joint_samples(jmap, name=name, sampling=s, t=t, theta=theta, v=vv, a=aa, kind=kind,
                               warnings=tuple(warn), motion=exact_motion)
    return out
