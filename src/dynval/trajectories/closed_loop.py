"""Trajectories of a closed-loop arm (a URDF spanning tree and its closure file): given on the actuated
joints, closed through the loops.

A closed loop has fewer degrees of freedom than its tree has joints, so a trajectory cannot give every
tree joint freely: as docs/trajectory-spec.md says, it gives every *actuated* joint (the closure file's
``actuated`` joints; the 6R2T arm: the actuator lengths ``joint_L3``, ``joint_L4`` in m) and nothing
else. Every kind (quintic, Fourier, CSV) is sampled as usual on the actuated joints alone (their limits
checked as usual), then each sampling is closed through the loops:

* positions of the other (passive) joints by Newton on the closures (:func:`dynval.closures.close_trajectory`:
  each sample started from the previous one's solution, the first from the middle of each joint's travel);
* their velocities and accelerations from the closure Jacobians (``Jc v = 0``, ``Jc a + gamma = 0``), exact
  for the given actuated rates (so on ``paper-fd`` the passive rates are exact functions of the differenced
  actuated ones, as the paper's 6R2T samples are);
* the passive joints' URDF travel (an error, or a warning with ``allow_limits``).

The samples then hold every tree joint in Pinocchio's layout (``coordinates = joint``), with
``independent`` the actuated joints (the coordinates whose motion was imposed) and, on ``exact``,
``motion`` the closed motion at any time (what the forward replay of the ``constraint``
reference integrates against). On a robot whose profile completes its samples (the paper's 6R2T arm) they also carry what it adds (its four
elements' absolute angles and rates: the paper's Method 1 on four elements
and on six bodies then runs on the user's motion too), and an actuator through a dead point is an error.

Errors: a joint other than the actuated ones in the spec (:class:`~dynval.errors.TrajectoryError` naming
the joints the trajectory must give); a sample where the loops cannot be closed
(:class:`~dynval.closures.ClosureError`, with k).
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Callable

import numpy as np

from ..closures import (LoopKinematics, ClosureError, actuated_joints, check_limits, close_trajectory, initial_guess,
                        q_index, v_index)
from ..errors import ModelError, TrajectoryError
from ..profiles import profile_of
from . import Samples
from .common import JointLimitWarning
from .joints import JointMap


def actuated_view(robot):
    """The robot reduced to its actuated joints (the others locked at the neutral pose) for sampling a spec.

    Raises:
        ModelError: the closure file declares no actuated joint.
    """
    import pinocchio as pin


    model = robot.model
    actuated = actuated_joints(model, robot.closures)
    if not actuated:
        raise ModelError(f"{robot.name}: its closure file declares no actuated joint, so a trajectory cannot say "
                         "what drives the loop (add `actuated: [...]` to a closure)", robot=robot.name)
    lock = [j for j in range(1, model.njoints) if model.names[j] not in actuated]
    reduced = pin.buildReducedModel(model, lock, pin.neutral(model))
    reduced.name = model.name
    return dataclasses.replace(robot, name=f"{robot.name} (closed loop: a trajectory gives its actuated joints "
                                            f"{', '.join(actuated)})", model=reduced, joint_names=tuple(actuated),
                               closures=()), actuated


class ClosedMotion:
    """The closed motion at any time t: the actuated joints' exact motion (a ``motion`` of the
    reduced samples) closed through the loops by Newton (started from the nearest sample's pose).

    ``segments`` are the inner motion's; ``state(t, segment)`` gives the tree's (q (nq,), v (nv,), a (nv,)).
    """

    def __init__(self, loop, independent: tuple[str, ...], inner, t: np.ndarray, q: np.ndarray,
                 reduce: Callable[[np.ndarray], np.ndarray]):
        self.segments = inner.segments
        self._loop, self._independent, self._inner = loop, independent, inner
        self._t, self._q, self._reduce = np.asarray(t, dtype=float), q, reduce

    def state(self, t, segment: int = 0):

        times = np.atleast_1d(np.asarray(t, dtype=float))
        out_q, out_v, out_a = [], [], []
        for ti in times:
            q_red, v_red, a_red = self._inner.state(float(ti), segment)
            q_ind, v_ind, a_ind = self._reduce(np.atleast_2d(q_red), np.atleast_2d(v_red), np.atleast_2d(a_red))
            guess = self._q[int(np.argmin(np.abs(self._t - ti)))]
            q, v, a = close_trajectory(self._loop, self._independent, q_ind, v_ind, a_ind, guess=guess)
            out_q.append(q[0])
            out_v.append(v[0])
            out_a.append(a[0])
        if np.ndim(t) == 0:
            return out_q[0], out_v[0], out_a[0]
        return np.array(out_q), np.array(out_v), np.array(out_a)


#: Starting values per passive revolute joint tried when the loops do not close from the middle of the
#: joints' travel at the first sample (a grid: STARTS ** (passive revolute joints) Newton starts).
STARTS = 3


def first_pose(loop, actuated: tuple[str, ...], q_first: np.ndarray, *, k: int = 0) -> tuple[np.ndarray, int]:
    """A closed pose at the first sample: Newton from the middle of every joint's travel
    (:func:`dynval.closures.initial_guess`) with the closure file's ``near`` joints set to their values, else
    from a grid of starts over the passive revolute joints (their travel; continuous ones a full turn); among
    the distinct closed poses within the URDF limits, the one nearest that start (in the passive joints' q
    entries).

    Returns the pose and how many distinct assembly modes were found (1 when the first start closed).

    Raises:
        ClosureError: no start closes the loops.
    """
    import itertools


    model = loop.model
    iq = q_index(model, actuated)
    middle = initial_guess(model)
    for closure in loop.closures:  # the closure file's hints of its assembly mode
        for name, value in closure.near:
            middle[int(model.joints[model.getJointId(name)].idx_q)] = value
    middle[iq] = q_first
    try:
        return loop.solve_positions(middle, actuated, k=k), 1
    except ClosureError as exc:
        first_error = exc
    lo, hi = np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float)
    axes = []  # (first q index, nq, start angles): revolute joints over their travel, continuous ones a full turn
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if model.names[j] in actuated or not jm.shortname().startswith("JointModelR") or jm.nv != 1:
            continue
        i, nq = int(jm.idx_q), int(jm.nq)
        bounded = nq == 1 and np.isfinite(lo[i]) and np.isfinite(hi[i]) and hi[i] - lo[i] < 1e10
        a, b = (lo[i], hi[i]) if bounded else (-np.pi, np.pi)
        axes.append((i, nq, a + (np.arange(STARTS) + 0.5) * (b - a) / STARTS))
    found: list[np.ndarray] = []
    for values in itertools.product(*(vals for _, _, vals in axes)):
        start = middle.copy()
        for (i, nq, _), x in zip(axes, values):
            if nq == 2:  # continuous: (cos, sin)
                start[i], start[i + 1] = np.cos(x), np.sin(x)
            else:
                start[i] = x
        try:
            q = loop.solve_positions(start, actuated, k=k)
        except ClosureError:
            continue
        if np.any(q < lo - 1e-12) or np.any(q > hi + 1e-12):
            continue
        if all(np.max(np.abs(q - f)) > 1e-6 for f in found):
            found.append(q)
    if not found:
        raise first_error
    passive = [i + d for i, nq, _ in axes for d in range(nq)]
    best = min(found, key=lambda q: (float(np.sum((q[passive] - middle[passive]) ** 2)), tuple(q)))
    return best, len(found)


def close_samplings(robot, view, actuated: tuple[str, ...], samplings: dict[str, Samples], *,
                    allow_limits: bool) -> dict[str, Samples]:
    """Each sampling of the actuated joints (on ``view``, see :func:`actuated_view`) closed through the loops.

    The first sample's pose is :func:`first_pose`'s; every later sample starts Newton from the previous
    one's, so the motion stays in one assembly mode. When several modes close the first sample, the
    samples' ``warnings`` say which one was taken.
    """

    loop = LoopKinematics(robot.model, robot.closures)
    iq, iv = q_index(view.model, actuated), v_index(view.model, actuated)

    def reduce(q, v, a):
        return q[:, iq], v[:, iv], a[:, iv]

    full = JointMap.from_model(robot.model, robot_name=robot.name)
    out = {}
    first: dict[bytes, tuple[np.ndarray, int]] = {}  # the samplings share their positions: search once
    for label, s in samplings.items():
        q_ind, v_ind, a_ind = reduce(np.asarray(s.q), np.asarray(s.v), np.asarray(s.a))
        key = q_ind[0].tobytes()
        if key not in first:
            first[key] = first_pose(loop, actuated, q_ind[0], k=int(s.k[0]))
        guess, modes = first[key]
        q, v, a = close_trajectory(loop, actuated, q_ind, v_ind, a_ind, k=s.k, guess=guess)
        messages = list(s.warnings)
        if modes > 1:
            theta0 = full.coordinates(q[:1])[0]
            pose = ", ".join(f"{n} = {theta0[full[n].index]:.4g}" for n in full.names if n not in actuated)
            messages.append(f"trajectory {s.name!r}: the loops close in {modes} assembly modes at k = {int(s.k[0])} "
                            "within the URDF limits; the one nearest the start (the middle of the joints' travel, "
                            f"and the closure file's `near` joints) was taken ({pose}) and followed")
        try:
            check_limits(robot.model, q, s.k)
        except TrajectoryError as exc:
            if not allow_limits:
                raise TrajectoryError(f"trajectory {s.name!r}: {exc} (a passive joint of the closed loop; use "
                                      "--allow-limits to run anyway)", **exc.data) from None

            warnings.warn(str(exc), JointLimitWarning, stacklevel=3)
            messages.append(str(exc))
        motion = None if s.motion is None else ClosedMotion(loop, tuple(actuated), s.motion, s.t, q, reduce)
        out[label] = _with_elements(robot, dataclasses.replace(
            s, q=q, v=v, a=a, coordinates="joint", independent=tuple(actuated), joint_names=tuple(robot.joint_names),
            theta=full.coordinates(q), warnings=tuple(messages), motion=motion))
    return out


def _with_elements(robot, samples: Samples) -> Samples:
    """What a registered case adds to its closed-loop samples (:attr:`dynval.profiles.RobotProfile.complete_samples`;
    the paper's 6R2T arm: its four elements' angles and rates); any other loop as it is."""
    prof = profile_of(robot)
    return samples if prof is None or prof.complete_samples is None else prof.complete_samples(robot, samples)
