"""``kind: fourier``: the finite Fourier series excitation trajectory of Swevers et al. (docs/trajectory-spec.md).

For every joint j, with w_f = 2*pi*base_frequency (rad/s) and harmonics l = 1..L_j:

    q_j(t)   = offset_j + sum_l (a_jl/(w_f l)) sin(w_f l t) - (b_jl/(w_f l)) cos(w_f l t)
    q_j'(t)  = sum_l a_jl cos(w_f l t) + b_jl sin(w_f l t)
    q_j''(t) = sum_l w_f l (-a_jl sin(w_f l t) + b_jl cos(w_f l t))

Units: rad (m for prismatic joints); a_jl, b_jl are velocity amplitudes (rad/s). ``offset`` must name
every joint; ``a`` and ``b`` may omit a joint (no harmonics) and may have lists of different lengths
(the shorter one is padded with zeros). Samplings: ``exact`` and ``paper-fd`` (eq. 17).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import TrajectoryError
from ..limits import HARMONICS
from . import Samples
from .common import (analytic_samplings, check_fields, duration_field, load_field, name_field, positive_number,
                     require, sample_count, samplings_field, time_grid)
from .joints import JointMap, finite_number, shown_value

KIND = "fourier"
#: Sines (and as many cosines) evaluated at once: rows of samples x harmonics, ~8 MB each.
_BLOCK_VALUES = 1 << 20
FIELDS = ("kind", "name", "duration", "samples", "base_frequency", "offset", "a", "b", "samplings", "load")


def _coefficients(value: Any, *, what: str) -> dict[str, tuple[float, ...]]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise TrajectoryError(f"{KIND} trajectory: {what} must map joint names to lists of numbers", field=what)
    out = {}
    for joint, coeffs in value.items():
        if isinstance(coeffs, (int, float)) and not isinstance(coeffs, bool):
            coeffs = [coeffs]
        if not isinstance(coeffs, (list, tuple)):
            raise TrajectoryError(f"{KIND} trajectory: {what}[{joint!r}] must be a list of numbers", joint=str(joint))
        HARMONICS.check(len(coeffs), what=f"{KIND} trajectory: {what}[{joint!r}]", error=TrajectoryError,
                        joint=str(joint))
        row = []
        for c in coeffs:
            if isinstance(c, bool) or not isinstance(c, (int, float)):
                raise TrajectoryError(f"{KIND} trajectory: {what}[{joint!r}] holds {shown_value(c)}, not a finite "
                                      "number", joint=str(joint))
            row.append(finite_number(c, what=f"{KIND} trajectory: {what}[{joint!r}]", joint=str(joint)))
        out[str(joint)] = tuple(row)
    return out


@dataclass(frozen=True)
class FourierSpec:
    """A finite Fourier series per joint (module docstring): ``duration`` (s), ``samples`` (>= 3),
    ``base_frequency`` (Hz), ``offset`` (rad or m, every joint), ``a``/``b`` (rad/s, per harmonic)."""

    name: str
    duration: float
    samples: int
    base_frequency: float
    offset: Mapping[str, Any]
    a: Mapping[str, tuple[float, ...]]
    b: Mapping[str, tuple[float, ...]]
    samplings: tuple[str, ...] = ("exact", "paper-fd")
    kind: str = KIND
    load: Any = None

    @classmethod
    def from_dict(cls, spec: Mapping[str, Any], *, base_dir: Path | None = None) -> "FourierSpec":
        check_fields(spec, FIELDS, kind=KIND)
        offset = require(spec, "offset", kind=KIND)
        if not isinstance(offset, Mapping):
            raise TrajectoryError(f"{KIND} trajectory: offset must map joint names to numbers", field="offset")
        return cls(name=name_field(spec, kind=KIND, default="fourier"),
                   duration=duration_field(require(spec, "duration", kind=KIND)),
                   samples=sample_count(require(spec, "samples", kind=KIND), kind=KIND),
                   base_frequency=positive_number(require(spec, "base_frequency", kind=KIND),
                                                  what="base_frequency"),
                   offset={str(k): v for k, v in offset.items()},
                   a=_coefficients(spec.get("a"), what="a"), b=_coefficients(spec.get("b"), what="b"),
                   samplings=samplings_field(spec, kind=KIND), load=load_field(spec))

    def coefficient_arrays(self, jmap: JointMap) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """offset (nv,), a (nv, L), b (nv, L) in Pinocchio's joint order (zero-padded to L harmonics)."""
        what = f"{KIND} trajectory {self.name!r}"
        offset = jmap.vector(self.offset, what=f"{what}: offset")
        jmap.check_names(self.a, what=f"{what}: a", required=False)
        jmap.check_names(self.b, what=f"{what}: b", required=False)
        n_h = max([len(c) for c in (*self.a.values(), *self.b.values())] + [0])
        a = np.zeros((jmap.nv, n_h))
        b = np.zeros((jmap.nv, n_h))
        for j in jmap.joints:
            ca, cb = self.a.get(j.name, ()), self.b.get(j.name, ())
            a[j.index, :len(ca)] = ca
            b[j.index, :len(cb)] = cb
        return offset, a, b

    def check_followers(self, jmap: JointMap, t: np.ndarray, theta: np.ndarray, wf: float) -> None:
        """A mimic joint given anyway (in offset, a or b) must follow its leader at every sample: its own
        series (its offset required, missing harmonics zero) against the coupling of its leader's."""
        given = jmap.given_followers([*self.offset, *self.a, *self.b])
        if not given:
            return
        what = f"{KIND} trajectory {self.name!r}"
        for f in given:
            if f.name not in self.offset:
                raise TrajectoryError(f"{what}: mimic joint {f.name!r} has harmonics but no offset: give it (= "
                                      f"{f.multiplier:g} * the offset of {f.leader!r} + {f.offset:g}) or leave the joint "
                                      "out: a mimic joint follows its leader", joint=f.name)
        n_h = max([len(c) for c in (*self.a.values(), *self.b.values())] + [0])
        off = np.array([jmap.follower_values(self.offset, what=f"{what}: offset")[f.name] for f in given])
        a = np.zeros((len(given), n_h))
        b = np.zeros((len(given), n_h))
        for i, f in enumerate(given):
            ca, cb = self.a.get(f.name, ()), self.b.get(f.name, ())
            a[i, :len(ca)] = ca
            b[i, :len(cb)] = cb
        own, _, _ = fourier_series(t, off, a, b, wf)
        jmap.check_coupling(theta, {f.name: own[:, i] for i, f in enumerate(given)}, what=what,
                            k=np.arange(len(t)))

    def sample(self, robot, *, allow_limits: bool = False, derivatives: str | None = None) -> dict[str, Samples]:
        """Samples of this excitation on ``robot`` (``derivatives`` is ignored: they are exact)."""
        jmap = JointMap.from_model(robot.model, robot_name=robot.name)
        offset, a, b = self.coefficient_arrays(jmap)
        t = time_grid(self.duration, self.samples)
        wf = 2 * np.pi * self.base_frequency
        theta, v, acc = fourier_series(t, offset, a, b, wf)
        self.check_followers(jmap, t, theta, wf)
        return analytic_samplings(jmap, name=self.name, samplings=self.samplings, t=t, theta=theta, v=v, a=acc,
                                  allow_limits=allow_limits, kind=KIND,
                                  motion=lambda times: fourier_series(times, offset, a, b, wf))


def fourier_series(t: np.ndarray, offset: np.ndarray, a: np.ndarray, b: np.ndarray,
                   wf: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q, q', q'' (N, n) of the series (module docstring); a, b (n, L); wf in rad/s."""
    t = np.asarray(t, dtype=float)
    n_h = a.shape[1]
    if n_h == 0:
        zeros = np.zeros((len(t), len(offset)))
        return np.broadcast_to(offset, zeros.shape).copy(), zeros, zeros.copy()
    w = wf * np.arange(1, n_h + 1)  # (L,)
    pos = np.empty((len(t), len(offset)))
    vel, acc = np.empty_like(pos), np.empty_like(pos)
    rows = max(1, _BLOCK_VALUES // n_h)  # (rows, L) sines and cosines at a time: bounded memory
    for start in range(0, len(t), rows):
        sl = slice(start, start + rows)
        s = np.sin(np.outer(t[sl], w))  # (rows, L)
        c = np.cos(np.outer(t[sl], w))
        pos[sl] = offset[None, :] + s @ (a / w).T - c @ (b / w).T
        vel[sl] = c @ a.T + s @ b.T
        acc[sl] = -s @ (a * w).T + c @ (b * w).T
    return pos, vel, acc
