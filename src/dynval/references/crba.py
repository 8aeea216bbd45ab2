"""Mass matrix and kinetic energy by Pinocchio's CRBA (the ``crba`` reference).

* ``M(q)`` (kg*m^2 for revolute joints) from ``pin.crba``, completed to the full symmetric matrix from
  its upper triangle (pin 4.1.0 fills both triangles, older releases only the upper one; completing
  from the upper triangle is right for both).
* ``T = 1/2 * qd^T M(q) qd`` (J), in Pinocchio's joint coordinates (the energy does not depend on them).
  The reference computes the product ``M(q) qd`` batched over the samples, as RNEA without gravity at zero
  velocity with ``qd`` as the acceleration (:func:`dynval.references.batched.mass_times`; the same M(q)
  as ``pin.crba``, a test checks it), so that no Python loop runs per sample; :func:`mass_matrices` (the
  full matrices, one ``pin.crba`` per sample) is for callers that need M itself.
* ``Jred_i = 2T / omega_i^2`` (kg*m^2): the exact moment of inertia of the whole machine reduced to
  element i, i.e. the inertia a single body turning at omega_i must have to carry the machine's
  kinetic energy. For the paper's arms omega_i is the ABSOLUTE speed of link i (the paper's
  omega_i, coordinates ``absolute``); for other arms it is the speed of revolute joint i (``joint``;
  prismatic joints get no Jred, as Method 1 takes only rotating elements; i is the joint's index in v + 1).
* ``path_inertia`` (the ``Jpath`` helper): ``q'^T M(q) q'``, the inertia reduced to a path parameter
  (q' = dq/ds); see :mod:`dynval.references.premise_method1`.

Where ``omega_i`` is zero (|omega_i| <= ZERO_SPEED_RTOL * max_k |omega_i|, the same threshold as Method 1)
the ratio does not exist: ``Jred_i`` is undefined there (on the paper's backward differences: k = 0).
Near a zero crossing the ratio is finite but grows like 1/omega_i^2 (on the paper path omega1 passes
through zero between k = 99 and k = 100, where 2T/omega1^2 reaches ~1e9 kg*m^2): such rows are
dominated by those samples, and :func:`small_speed_samples` names them for the report.
"""

from __future__ import annotations

import numpy as np

from ..methods.bodies import rotating_joints
from ..methods.method1 import ZERO_SPEED_RTOL
from ..metrics import Series
from ..quantities import energy_coordinates, joint_force_units, matrix_series
from ..robots import Robot
from ..settings import Settings
from ..trajectories import Samples
from .batched import mass_matrices, mass_times  # mass_matrices: re-exported (its callers import it here)

#: |omega_i| below this fraction of max|omega_i| makes 2T/omega_i^2 over 1e4 times its size at full speed.
SMALL_SPEED_RTOL = 1e-2


def _quadratic_form(model, q: np.ndarray, x: np.ndarray, mass: np.ndarray | None) -> np.ndarray:
    """x^T M(q) x per sample: with precomputed ``mass`` (N, nv, nv), else batched M(q) x (module docstring)."""
    x = np.asarray(x, dtype=float)
    if mass is not None:
        return np.einsum("ni,nij,nj->n", x, mass, x)

    return np.einsum("ni,ni->n", x, mass_times(model, q, x))


def kinetic_energy(model, q: np.ndarray, v: np.ndarray, *, mass: np.ndarray | None = None) -> np.ndarray:
    """T = 1/2 v^T M(q) v per sample (J), (N,). ``mass`` = precomputed :func:`mass_matrices` (optional)."""
    return 0.5 * _quadratic_form(model, q, v, mass)


def path_inertia(model, q: np.ndarray, dq_ds: np.ndarray, *, mass: np.ndarray | None = None) -> np.ndarray:
    """Jpath(s) = q'^T M(q) q' per sample, the inertia reduced to the path parameter s.

    Units: kg*m^2 * (rad per unit of s)^2, e.g. kg when s is an arc length in m.
    ``mass`` = precomputed :func:`mass_matrices` (optional).
    """
    return _quadratic_form(model, q, dq_ds, mass)


def reduced_inertia(two_t: np.ndarray, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """2T / speed_i^2 for each column of ``speed`` (N, n): (values (N, n), defined (N, n) bool).

    Undefined (value 0) where |speed_i| <= ZERO_SPEED_RTOL * max|speed_i|, and where the quotient is not a
    finite double (speed_i^2 underflowing to 0 on a motion of ~1e-160 rad/s).
    """
    speed = np.asarray(speed, dtype=float)
    scale = np.abs(speed).max(axis=0) if len(speed) else np.zeros(speed.shape[1])
    ok = (np.abs(speed) > ZERO_SPEED_RTOL * scale) & (scale > 0)
    safe = np.where(ok, speed, 1.0)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # judged just below
        value = np.asarray(two_t)[:, None] / safe**2
    ok = ok & np.isfinite(value)
    return np.where(ok, value, 0.0), ok


def small_speed_samples(speed: np.ndarray, k: np.ndarray) -> list[list[int]]:
    """For each column, the k where 0 < |speed| < SMALL_SPEED_RTOL * max|speed| (ratios there explode)."""
    speed = np.asarray(speed, dtype=float)
    scale = np.abs(speed).max(axis=0)
    small = (np.abs(speed) < SMALL_SPEED_RTOL * scale) & (np.abs(speed) > ZERO_SPEED_RTOL * scale)
    return [[int(x) for x in np.asarray(k)[small[:, i]]] for i in range(speed.shape[1])]


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``crba`` reference: T (J), Jred_i = 2T/omega_i^2 (kg*m^2) on every sample, and the mass-matrix
    entries M_i_j when the study asks for family ``M`` (as ``dynval compare`` does)."""
    model = robot.model
    want_m = settings.wants("M", default=False)
    mass = mass_matrices(model, samples.q) if want_m else None
    energy = kinetic_energy(model, samples.q, samples.v, mass=mass)
    common = dict(source="crba", variant="", sampling=samples.sampling, k=samples.k, t=samples.t)
    series = []
    if want_m:
        series += matrix_series(samples, mass, source="crba", units=joint_force_units(model))
    if settings.wants("T"):
        series.append(Series(quantity="T", unit="J", values=energy, coordinates=energy_coordinates(samples),
                             **common))
    if not settings.wants("other"):
        return series
    if samples.phi is not None:
        speed, coords, numbers = samples.omega, "absolute", list(range(1, samples.omega.shape[1] + 1))
    else:
        columns = [iv for _, iv in rotating_joints(model)]  # prismatic joints carry no kg*m^2 inertia
        speed, coords, numbers = np.asarray(samples.v)[:, columns], "joint", [iv + 1 for iv in columns]
    jred, ok = reduced_inertia(2.0 * energy, speed)
    small = small_speed_samples(speed, samples.k)
    for i, n in enumerate(numbers):
        why = ""
        if not ok[:, i].all():
            why = (f"2T/omega{n}^2 does not exist where omega{n} = 0 "
                   f"(|omega| <= {ZERO_SPEED_RTOL:g}*max|omega|)")
            if small[i]:
                why += (f"; it is finite but over 1e4 times its full-speed size at k = "
                        f"{', '.join(str(x) for x in small[i])} (|omega{n}| < {SMALL_SPEED_RTOL:g}*max)")
        series.append(Series(quantity=f"Jred{n}", unit="kg*m^2", values=jred[:, i], defined=ok[:, i],
                             why_undefined=why, coordinates=coords, **common))
    return series
