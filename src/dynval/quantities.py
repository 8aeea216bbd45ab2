"""Naming rules shared by methods and references: which quantity names a series gets.

Generalized forces of the paper's planar arms (samples with absolute angles ``phi``) are the paper's
motor moments ``M1, M2, ...``, written twice: in ``relative`` coordinates (Pinocchio's joint torques,
N*m) and in ``absolute`` coordinates (the generalized forces conjugate to the paper's phi; see
:mod:`dynval.coordinates`). Other arms get ``tau1 ... tauN`` in ``joint`` coordinates.
"""

from __future__ import annotations

import numpy as np

from .coordinates import forces_relative_to_absolute
from .metrics import Series
from .trajectories import Samples


def joint_force_units(model) -> tuple[str, ...]:
    """The unit of each generalized force of a Pinocchio model, in v's order: ``N`` for a prismatic
    degree of freedom, ``N*m`` for everything else (revolute, continuous, ...)."""
    units: list[str] = []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        unit = "N" if "Prismatic" in kind or kind.startswith("JointModelP") else "N*m"
        units += [unit] * joint.nv
    return tuple(units)


def generalized_force_series(samples: Samples, tau: np.ndarray, *, source: str, variant: str = "",
                             sampling: str | None = None, defined: np.ndarray | None = None,
                             why_undefined: str = "", applies_to: tuple[str, ...] | None = None,
                             units: tuple[str, ...] | None = None) -> list[Series]:
    """Series of generalized forces ``tau`` ((N, nv), Pinocchio's coordinates) under the schema's names.

    ``units`` gives each coordinate's unit (see :func:`joint_force_units`); default N*m for all.
    """
    sampling = samples.sampling if sampling is None else sampling
    tau = np.asarray(tau, dtype=float)
    units = ("N*m",) * tau.shape[1] if units is None else tuple(units)
    common = dict(source=source, variant=variant, sampling=sampling, k=samples.k, t=samples.t,
                  defined=defined, why_undefined=why_undefined, applies_to=applies_to)
    if samples.phi is None:
        return [Series(quantity=f"tau{i + 1}", coordinates="joint", unit=units[i], values=tau[:, i], **common)
                for i in range(tau.shape[1])]
    common["unit"] = "N*m"  # the paper's planar arms: all revolute
    absolute = forces_relative_to_absolute(tau)
    out = []
    for i in range(tau.shape[1]):
        out.append(Series(quantity=f"M{i + 1}", coordinates="relative", values=tau[:, i], **common))
        out.append(Series(quantity=f"M{i + 1}", coordinates="absolute", values=absolute[:, i], **common))
    return out


def world_force_series(samples: Samples, force: np.ndarray, *, name: str, source: str, variant: str = "",
                       defined: np.ndarray | None = None, why_undefined: str = "",
                       applies_to: tuple[str, ...] | None = None) -> list[Series]:
    """x and y components of a world-frame force (N) as ``{name}x``, ``{name}y`` (planar arms)."""
    coords = "absolute" if samples.phi is not None else "joint"
    return [Series(quantity=f"{name}{axis}", unit="N", source=source, variant=variant, sampling=samples.sampling,
                   coordinates=coords, k=samples.k, t=samples.t, values=np.asarray(force)[:, i], defined=defined,
                   why_undefined=why_undefined, applies_to=applies_to)
            for i, axis in enumerate("xy")]


def mass_entry(i: int, j: int) -> str:
    """The quantity name of mass-matrix entry (i, j) (0-based indices in): ``M_{i+1}_{j+1}``."""
    return f"M_{i + 1}_{j + 1}"


def _mass_unit(a: str, b: str) -> str:
    """kg*m^2 between two rotational coordinates, kg*m between a rotational and a prismatic one, kg otherwise."""
    return {0: "kg*m^2", 1: "kg*m", 2: "kg"}[(a == "N") + (b == "N")]


def matrix_series(samples: Samples, mass: np.ndarray, *, source: str, units: tuple[str, ...],
                  variant: str = "") -> list[Series]:
    """One series per upper-triangle entry of the mass matrix ``mass`` ((N, nv, nv), Pinocchio's order; it is
    symmetric), quantity ``M_i_j`` (1-based); ``units`` are the generalized forces' (:func:`joint_force_units`),
    from which each entry's unit follows."""
    n = mass.shape[1]
    return [Series(quantity=mass_entry(i, j), unit=_mass_unit(units[i], units[j]), source=source, variant=variant,
                   sampling=samples.sampling, coordinates=samples.coordinates, k=samples.k, t=samples.t,
                   values=mass[:, i, j])
            for i in range(n) for j in range(i, n)]


def bias_series(samples: Samples, h: np.ndarray, *, source: str, units: tuple[str, ...],
                variant: str = "") -> list[Series]:
    """The bias forces h = C(q, qd) qd + g(q) ((N, nv), N*m or N per coordinate) as ``h1`` ... ``hN``."""
    return [Series(quantity=f"h{i + 1}", unit=units[i], source=source, variant=variant, sampling=samples.sampling,
                   coordinates=samples.coordinates, k=samples.k, t=samples.t, values=h[:, i])
            for i in range(h.shape[1])]


def energy_coordinates(samples: Samples) -> str:
    """The coordinates label of the kinetic energy T: ``absolute`` for the paper's arms (samples with phi),
    ``joint`` otherwise (T itself is the same number in any coordinates)."""
    return "absolute" if samples.phi is not None else "joint"


def acceleration_units(units: tuple[str, ...]) -> tuple[str, ...]:
    """The unit of each acceleration, from the generalized forces' units (:func:`joint_force_units`):
    ``m/s^2`` for a prismatic coordinate (force in N), ``rad/s^2`` otherwise."""
    return tuple("m/s^2" if u == "N" else "rad/s^2" for u in units)


def acceleration_series(samples: Samples, ddq: np.ndarray, *, source: str, units: tuple[str, ...],
                        variant: str = "", defined: np.ndarray | None = None, why_undefined: str = ""
                        ) -> list[Series]:
    """Forward-dynamics accelerations ((N, nv), Pinocchio's order) as ``ddq1`` ... ``ddqN`` (family ``ddq``);
    ``units`` are the generalized forces' (:func:`joint_force_units`), from which each unit follows."""
    acc = acceleration_units(units)
    return [Series(quantity=f"ddq{i + 1}", unit=acc[i], source=source, variant=variant, sampling=samples.sampling,
                   coordinates=samples.coordinates, k=samples.k, t=samples.t, values=ddq[:, i], defined=defined,
                   why_undefined=why_undefined)
            for i in range(ddq.shape[1])]
