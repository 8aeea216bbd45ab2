"""What a relative error is relative to: the scale of each quantity's family over the trajectory.

A row's ``max_rel_error`` is its ``max_abs_error`` divided by the ``scale`` of the quantity it compares
(:func:`family_scales`), never by that one entry's own range: a mass-matrix entry that is zero up to
round-off (the UR5's M_5_6, 3e-17 kg*m^2) divided by itself says nothing about the arm.

The scale of a quantity q (of one source, variant, sampling and coordinates, i.e. one series and the
series of the same family beside it), all maxima taken over the samples where the series exist:

* mass matrix (family ``M``, entries ``M_i_j``): the largest |M_ij| over every entry and every sample, one
  scale for the whole matrix: S_r (kg*m^2) over the entries between rotational coordinates and S_p (kg)
  between prismatic ones; an entry coupling a rotational and a prismatic coordinate (kg*m) has
  sqrt(S_r * S_p), the bound |M_ij| <= sqrt(M_ii * M_jj) of a positive definite matrix (for a matrix of one
  unit, the largest entry is a diagonal one: this is the same rule);
* kinetic energy (family ``T``): the largest |T|;
* generalized forces (``tau``: tau_i, the paper's M1, M2; ``h``: the bias forces h_i) and actuator forces
  (``F``): per coordinate, the largest |x_i| of that coordinate, floored at :data:`SCALE_FLOOR` times the
  larger of the family's largest |x_j| (over its coordinates of the same unit) and, for ``tau`` and
  ``h``, the arm's gravity torque G (the largest |g_j(q)| over its joints of that unit and the samples,
  :func:`gravity_torque_scale`);
* speeds omega_i and accelerations eps_i: per coordinate, the largest |x_i|, floored at
  :data:`SCALE_FLOOR` times the largest |x_j| of the same group (``omega``, ``eps``; same unit): a joint
  that hardly moves is measured against a thousandth of the fastest one;
* every other quantity (reduced inertias Jred_i, points xC, yC, base reactions, ...): the largest |x| of
  that quantity alone. A reduced inertia 2T/omega_i^2 grows without bound where omega_i passes zero
  while other joints move, so one element's values say nothing about another's: no floor across them.

A scale of zero (a quantity that is zero everywhere, or never defined) is None: the row then has no
relative error (``max_rel_error`` null) and is judged on its absolute error alone.

Which series a row takes its scale from: the exact side, over the trajectory. A method or engine row:
its reference's series (``reference``), except that a simulated motion (a reference that returns
targets: the ``aba-*`` scenarios, the closed loop's ``constraint`` replay) is measured on the trajectory
it was asked to follow: the samples' own speeds, accelerations, C and T (the ``plan`` targets of variant
``path`` on the same sampling), where the study has them; a simulation's row (kind ``target``): that
plan, never the simulated motion, which may have left it by any amount (or, coasting from a standstill,
hardly move).
"""

from __future__ import annotations

import re
from collections import defaultdict
from typing import Mapping, Sequence

import numpy as np

from .metrics import Series, family
from .references.batched import rnea_batch
from .robots import with_gravity

#: A coordinate's scale is at least this fraction of its family's largest value (and, for generalized
#: forces, of the arm's gravity torque): a joint that carries a thousandth of the arm's load or less is
#: measured against that thousandth, so that its near-zero values do not inflate relative errors.
SCALE_FLOOR = 1e-3
#: Families whose scale is one number over all their entries.
WHOLE_FAMILIES = frozenset({"M", "T"})
#: The mass matrix's units between rotational coordinates and between prismatic ones, and between the two.
MASS_UNITS = ("kg*m^2", "kg")
COUPLING_UNIT = "kg*m"
#: Families floored by the arm's gravity torque (generalized forces in joint or the paper's coordinates).
GRAVITY_FAMILIES = frozenset({"tau", "h"})
#: Groups whose coordinates are floored by the group's largest value (:func:`scale_group`'s names).
FLOORED_GROUPS = frozenset({"tau", "h", "F", "other:omega", "other:eps"})

ScaleKey = tuple[str, str, str, str, str]  # Series.key: (quantity, source, variant, sampling, coordinates)


def scale_group(quantity: str) -> str:
    """The group whose largest value floors a quantity's scale: its family (:func:`dynval.metrics.family`)
    where it has one, else the quantity's name without its trailing index (``omega3`` -> ``omega``)."""
    fam = family(quantity)
    return fam if fam != "other" else "other:" + re.sub(r"\d+$", "", quantity)


def _largest(s: Series) -> float:
    values = s.values[s.defined]
    return float(np.max(np.abs(values))) if len(values) else 0.0


def family_scales(series: Sequence[Series], *, gravity: Mapping[str, float] | None = None
                  ) -> dict[ScaleKey, float | None]:
    """The scale of every series (module docstring), by :attr:`Series.key`; None where it is zero.

    ``gravity``: the arm's gravity torque per unit (``N*m``, ``N``), as :func:`gravity_torque_scale` gives
    it; it floors the scales of the ``tau`` and ``h`` families of that unit.
    """
    gravity = gravity or {}
    groups: dict[tuple, list[Series]] = defaultdict(list)
    for s in series:
        groups[(s.source, s.variant, s.sampling, s.coordinates, scale_group(s.quantity), s.unit)].append(s)
    tops = {key: max(_largest(s) for s in members) for key, members in groups.items()}
    out: dict[ScaleKey, float | None] = {}
    for (source, variant, sampling, coordinates, group, unit), members in groups.items():
        own = {s.key: _largest(s) for s in members}
        top = max(own.values())
        if group == "M" and unit == COUPLING_UNIT:  # rotational-prismatic entries: sqrt(S_r * S_p)
            rot, pri = (tops.get((source, variant, sampling, coordinates, group, u)) for u in MASS_UNITS)
            top = float(np.sqrt(rot * pri)) if rot and pri else top
        if group in WHOLE_FAMILIES:
            scales = {key: top for key in own}
        elif group not in FLOORED_GROUPS:
            scales = own
        else:
            floor = SCALE_FLOOR * max(top, float(gravity.get(unit, 0.0)) if group in GRAVITY_FAMILIES else 0.0)
            scales = {key: max(value, floor) for key, value in own.items()}
        out.update({key: (value if value > 0 and np.isfinite(value) else None) for key, value in scales.items()})
    return out


def gravity_torque_scale(model, q: np.ndarray, gravity: np.ndarray, units: Sequence[str]) -> dict[str, float]:
    """The arm's gravity torque G per unit: the largest |g_j(q_k)| over the joints j whose generalized force
    has that unit (``units``, in v's order: N*m or N) and the configurations q_k ((N, nq), Pinocchio's
    order), g(q) = RNEA(q, 0, 0) with ``gravity`` (m/s^2, world frame) and no load."""
    q = np.asarray(q, dtype=float)
    if len(q) == 0 or not np.any(np.asarray(gravity, dtype=float)):
        return {}
    zeros = np.zeros((len(q), model.nv))
    g = np.abs(rnea_batch(with_gravity(model, np.asarray(gravity, dtype=float)), q, zeros, zeros))
    out: dict[str, float] = {}
    for j, unit in enumerate(units):
        out[unit] = max(out.get(unit, 0.0), float(np.max(g[:, j])))
    return out
