"""The synthetic trajectory every item is timed on: a seeded finite Fourier series with exact derivatives
(:func:`synthetic_samples`; rad, rad/s, rad/s^2 and m for prismatic joints, sampled every DT s)."""

from __future__ import annotations

import copy
import dataclasses
from typing import Callable

import numpy as np

from ..coordinates import absolute_to_relative
from ..errors import TrajectoryError
from ..paper.case import PAPER
from ..paper.path import paper_path
from ..paper.sixr2t import sixr2t_samples
from ..settings import Load, Settings
from ..trajectories import Samples
from ..trajectories.fourier import fourier_series
from ..trajectories.joints import JointMap
from .common import BASE_FREQUENCY, DT, HARMONICS, SEED

# --- the synthetic trajectory --------------------------------------------------------------------------

def _fourier_coefficients(rng: np.random.Generator, amplitude: np.ndarray, wf: float,
                          harmonics: int) -> tuple[np.ndarray, np.ndarray]:
    """Swevers coefficients a, b (n, L) (rad/s) whose position terms sum to at most ``amplitude`` (rad or m)."""
    n = len(amplitude)
    a = rng.standard_normal((n, harmonics))
    b = rng.standard_normal((n, harmonics))
    w = wf * np.arange(1, harmonics + 1)
    bound = np.sum(np.hypot(a, b) / w, axis=1)  # the largest |q - offset| the series can reach
    scale = np.where(bound > 0, amplitude / np.where(bound > 0, bound, 1.0), 0.0)
    return a * scale[:, None], b * scale[:, None]


class FourierMotion:
    """The synthetic trajectory at any time t: the continuous-motion protocol of ``Samples.motion``
    (as :class:`dynval.paper.path.PathMotion`), so that the forward-dynamics references can replay it.

    ``segments`` = ((0, N - 1),): one smooth piece. ``state(t, 0)`` = Pinocchio's (q, v, a) at t (s), from
    the series' coordinates by ``to_pinocchio`` (theta, thetadot, thetaddot -> q, v, a).
    """

    def __init__(self, offset: np.ndarray, a: np.ndarray, b: np.ndarray, wf: float, n: int,
                 to_pinocchio: Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, ...]]) -> None:
        self.offset, self.a, self.b, self.wf = offset, a, b, wf
        self.segments = ((0, n - 1),)
        self._to = to_pinocchio

    def state(self, t, segment: int):

        scalar = np.ndim(t) == 0
        q, v, acc = fourier_series(np.atleast_1d(np.asarray(t, dtype=float)), self.offset, self.a, self.b, self.wf)
        q, v, acc = self._to(q, v, acc)
        return (q[0], v[0], acc[0]) if scalar else (q, v, acc)


def _fourier(n: int, offset: np.ndarray, amplitude: np.ndarray, *, seed: int, dt: float = DT):
    """t (N,), q, qd, qdd (N, len(offset)) of a seeded finite Fourier series (exact derivatives), and
    (offset, a, b, wf), its coefficients."""

    wf = 2 * np.pi * BASE_FREQUENCY
    offset = np.asarray(offset, float)
    a, b = _fourier_coefficients(np.random.default_rng(seed), np.asarray(amplitude, float), wf, HARMONICS)
    t = np.arange(n) * dt
    q, v, acc = fourier_series(t, offset, a, b, wf)
    return t, q, v, acc, (offset, a, b, wf)


def period_samples(dt: float = DT) -> int:
    """Samples in one period of the synthetic series (1 / (BASE_FREQUENCY * dt), an integer)."""
    p = 1.0 / (BASE_FREQUENCY * dt)
    if abs(p - round(p)) > 1e-9:
        raise ValueError(f"the period {p} is not a whole number of samples")
    return int(round(p))


def _paper_2r_samples(n: int, *, seed: int, amplitude: float, name: str):
    """Fourier series in the paper's absolute angles around the paper path's start pose."""

    phi0 = paper_path(sampling="exact").phi[0]  # the paper's elbow-up start pose (rad)
    t, phi, omega, eps, coeffs = _fourier(n, phi0, np.full(2, amplitude), seed=seed)

    def relative(*xs):
        return tuple(absolute_to_relative(x) for x in xs)

    return Samples(name=name, sampling="exact", k=np.arange(n), t=t, q=absolute_to_relative(phi),
                   v=absolute_to_relative(omega), a=absolute_to_relative(eps), a_defined=np.ones(n, dtype=bool),
                   coordinates="relative", phi=phi, omega=omega, eps=eps, kind="fourier",
                   motion=FourierMotion(*coeffs, n, relative), case={"amplitude": amplitude})


def _tile(samples, n: int):
    """The first period of periodic samples repeated to n samples (t = k * DT)."""

    p = samples.n
    reps = -(-n // p)

    def tile(x):
        if isinstance(x, np.ndarray) and x.ndim >= 1 and len(x) == p:
            return np.concatenate([x] * reps, axis=0)[:n]
        return x

    k = np.arange(n)
    return dataclasses.replace(samples, k=k, t=k * DT, q=tile(samples.q), v=tile(samples.v), a=tile(samples.a),
                               a_defined=tile(samples.a_defined), phi=tile(samples.phi), omega=tile(samples.omega),
                               eps=tile(samples.eps), theta=tile(samples.theta),
                               case={key: tile(value) for key, value in samples.case.items()})


def head(samples, m: int):
    """The first ``m`` samples (arrays of ``case`` cut too; a continuous motion ends at sample m - 1)."""
    n = samples.n

    def cut(x):
        return x[:m] if isinstance(x, np.ndarray) and x.ndim >= 1 and len(x) == n else x

    motion = samples.motion
    if isinstance(motion, FourierMotion):
        motion = copy.copy(motion)
        motion.segments = ((0, m - 1),)
    return dataclasses.replace(samples, k=samples.k[:m], t=samples.t[:m], q=samples.q[:m], v=samples.v[:m],
                               a=samples.a[:m], a_defined=samples.a_defined[:m], phi=cut(samples.phi),
                               omega=cut(samples.omega), eps=cut(samples.eps), theta=cut(samples.theta),
                               motion=motion, case={key: cut(value) for key, value in samples.case.items()})


def _joint_amplitudes(jmap) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (mid-travel, 0 without limits) and amplitudes (a quarter of the half travel, at most 0.5)."""
    offset = np.zeros(jmap.nv)
    amplitude = np.full(jmap.nv, 0.5)
    for j in jmap.joints:
        if j.lower is not None:
            offset[j.index] = 0.5 * (j.lower + j.upper)
            amplitude[j.index] = min(0.5, 0.25 * 0.5 * (j.upper - j.lower))
    return offset, amplitude


#: Amplitudes (rad) tried for the paper's arms, largest first (a closed loop must stay closable).
PAPER_AMPLITUDES = (0.2, 0.1, 0.05)


def synthetic_samples(robot, n: int, *, seed: int = SEED, name: str = "bench-fourier"):
    """A smooth seeded trajectory of ``n`` samples, ``DT`` apart, with exact derivatives (``exact``).

    * the paper's 2R arm: phi = phi0 + Fourier (absolute angles, phi0 the paper path's first pose, amplitude
      ``PAPER_AMPLITUDES[0]`` rad per link), q = T phi (relative), phi/omega/eps set;
    * the paper's 6R2T arm: the same 2R motion for one period, closed by :func:`dynval.paper.sixr2t.sixr2t_samples`
      (Newton per sample), tiled to n samples; a smaller amplitude is tried if the loop cannot follow;
    * any other arm: every joint around mid-travel (rad or m, :func:`_joint_amplitudes`), ``joint`` coordinates.

    ``case["amplitude"]`` records the amplitude used (paper arms).
    """
    if robot.name == "paper-2r":
        return _paper_2r_samples(n, seed=seed, amplitude=PAPER_AMPLITUDES[0], name=name)
    if robot.closures:

        last: Exception | None = None
        for amplitude in PAPER_AMPLITUDES:
            base = _paper_2r_samples(period_samples(), seed=seed, amplitude=amplitude, name=name)
            base = dataclasses.replace(base, motion=None)  # the 2R motion is not the closed loop's
            try:
                one = sixr2t_samples(robot, base=base)
            except TrajectoryError as exc:  # ClosureError, DeadPointError, a joint out of its travel
                last = exc
                continue
            one = dataclasses.replace(one, case={**one.case, "amplitude": amplitude, "tiled_period": one.n})
            return _tile(one, n)
        raise last  # type: ignore[misc]
    from ..trajectories.common import joint_samples

    jmap = JointMap.from_model(robot.model, robot_name=robot.name)
    offset, amplitude = _joint_amplitudes(jmap)
    t, q, v, a, coeffs = _fourier(n, offset, amplitude, seed=seed)

    def configuration(theta, vel, acc):
        return jmap.configuration(theta), vel, acc

    return joint_samples(jmap, name=name, sampling="exact", t=t, theta=q, v=v, a=a,
                         kind="fourier", motion=FourierMotion(*coeffs, n, configuration))


def bench_settings(robot):
    """The settings of a robot's benchmark: the paper's for its arms (gravity -y, RT at C); for other arms
    gravity -z and a 10 N downward load at the model's last frame (so that the load path is timed too)."""

    if robot.name in ("paper-2r", "paper-6r2t"):
        return PAPER.settings()
    frame = str(robot.model.frames[len(robot.model.frames) - 1].name)
    return Settings(gravity=(0.0, 0.0, -9.81), load=Load(frame=frame, force=(0.0, 0.0, -10.0)),
                    report={"load_frame": frame, "load_force": [0.0, 0.0, -10.0]})
