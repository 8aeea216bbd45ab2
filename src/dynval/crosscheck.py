"""``dynval compare``: Pinocchio against the independent Lagrangian on every sample of a trajectory.

Four comparisons, each a row per quantity, coordinates and sampling (``reference = lagrange``):

* ``rnea`` vs ``lagrange``: the generalized forces with gravity and the load, named as
  :func:`~dynval.quantities.generalized_force_series` names them (``tau1`` ... ``tauN`` in ``joint``
  coordinates; the paper's ``M1``, ``M2`` in ``relative`` and ``absolute`` coordinates for its arms);
* ``crba`` vs ``lagrange``: the mass matrix, one row per entry of its upper triangle (it is symmetric),
  quantity ``M_i_j`` (1-based, in Pinocchio's joint order; unit kg*m^2 between two rotational
  coordinates, kg*m between a rotational and a prismatic one, kg between two prismatic ones); and the
  kinetic energy ``T = 1/2 qd^T M qd`` (J);
* ``nle`` (Pinocchio's ``nonLinearEffects``) vs ``lagrange``: the bias forces ``h = C(q, qd) qd + g(q)``,
  quantity ``h1`` ... ``hN`` (N*m, or N for a prismatic joint), gravity included, no load;
* with the optional extra (``pip install -e ".[mujoco]"``): ``mujoco`` vs ``lagrange``, all of the above
  from MuJoCo (``mj_inverse``, ``mj_energyVel``, ``mj_fullM``, ``qfrc_bias``; see
  :mod:`dynval.references.mujoco`).

A closed-loop arm (a URDF spanning tree and its closure file: the 6R2T arm) has no joint torques to
compare with RNEA: instead ``constraint`` (Pinocchio's constrained inverse dynamics) vs ``lagrange``
(the tree's Lagrangian with the closures as multipliers, :mod:`dynval.references.lagrange.loops`) on
the actuator forces (``F3``, ``F4``), and ``crba``/``nle`` vs ``lagrange`` on the spanning tree's M and
h at the samples' closed states; T is the closed motion's (each side completing the dependent
velocities its own way).

``M_i_j`` and ``h_i`` are not in REPORT-SCHEMA.md's quantity list: they are added by this command
(a schema addition, no rename). ``coordinates`` of M and h: the samples' own (``relative`` for the
paper's arms, ``joint`` otherwise); T: ``absolute`` for the paper's arms (as the ``crba`` reference
writes it), ``joint`` otherwise. The verdict tolerances are :class:`~dynval.metrics.Tolerance`'s
(absolute; 1e-6 in every unit): two exact engines agree to round-off, far below them.
"""

from __future__ import annotations

import os
import shlex
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import NotApplicableError, SettingsError
from .metrics import Series, Tolerance
from .robots import LoadOptions, Robot, load_robot, with_gravity
from .settings import Load, Settings
from .study import Study, cross_rows

#: The comparisons of the report: (source, reference) pairs.
PAIRS = (("rnea", "lagrange"), ("crba", "lagrange"), ("nle", "lagrange"))
#: A closed-loop arm's: the actuator forces of the constrained dynamics instead of RNEA's torques.
CLOSED_LOOP_PAIRS = (("constraint", "lagrange"), ("crba", "lagrange"), ("nle", "lagrange"))
#: With the optional extra: MuJoCo's tau, T, M entries and h against the Lagrangian.
MUJOCO_PAIRS = (("mujoco", "lagrange"),)

CONVENTIONS = (
    "`compare`: Pinocchio (rnea, crba, nle = nonLinearEffects) against the Lagrangian derived independently "
    "from the URDF (parsed with yourdfpy; energies, Euler-Lagrange equations, exact symbolic derivatives): every "
    "row's reference is `lagrange`.",
    "`M_i_j`: entry (i, j) of the mass matrix M(q), upper triangle, 1-based indices in Pinocchio's joint order "
    "(kg*m^2 between rotational coordinates, kg*m rotational-prismatic, kg prismatic-prismatic).",
    "`h_i`: the bias force h = C(q, qd) qd + g(q) (gravity included, no load); `T` = 1/2 qd^T M qd (J).",
    "Torques include gravity and the load (a world force at a frame's origin, -J^T F on the Lagrangian side).",
)
#: Added for a closed-loop arm.
CLOSED_LOOP_CONVENTIONS = (
    "Closed loop: `constraint` (Pinocchio: KKT system from crba, nonLinearEffects and the closure Jacobians) against "
    "`lagrange` (the spanning tree's Euler-Lagrange equations with the closures as Lagrange multipliers, the dependent "
    "coordinates' positions, velocities and accelerations completed from its own closure kinematics) on the actuator "
    "forces (N, conjugate to the actuator lengths; the independent coordinates' motion is imposed on both); `M_i_j` "
    "and `h_i` are the spanning tree's (every URDF joint, Pinocchio's joint order) at the samples' closed states.",
)


def mass_entry(i: int, j: int) -> str:
    """The quantity name of mass-matrix entry (i, j) (0-based indices in): ``M_{i+1}_{j+1}``."""
    return f"M_{i + 1}_{j + 1}"


def _kinds(robot: Robot) -> list[str]:
    """``rotational``/``prismatic`` per velocity coordinate (Pinocchio's order), from the URDF."""
    from .references.lagrange import bind

    bound = bind(robot)
    out = ["rotational"] * robot.nv
    for kind, iv in zip(bound.model.tree.kinds, bound.idx_v):
        out[iv] = "prismatic" if kind == "prismatic" else "rotational"
    return out


def _mass_unit(a: str, b: str) -> str:
    return {0: "kg*m^2", 1: "kg*m", 2: "kg"}[(a == "prismatic") + (b == "prismatic")]


def matrix_series(samples, mass: np.ndarray, *, source: str, kinds: Sequence[str]) -> list[Series]:
    """One series per upper-triangle entry of ``mass`` (N, nv, nv)."""
    n = mass.shape[1]
    return [Series(quantity=mass_entry(i, j), unit=_mass_unit(kinds[i], kinds[j]), source=source, variant="",
                   sampling=samples.sampling, coordinates=samples.coordinates, k=samples.k, t=samples.t,
                   values=mass[:, i, j])
            for i in range(n) for j in range(i, n)]


def bias_series(samples, h: np.ndarray, *, source: str, kinds: Sequence[str]) -> list[Series]:
    """``h1`` ... ``hN`` (N*m, N for prismatic joints)."""
    return [Series(quantity=f"h{i + 1}", unit="N" if kinds[i] == "prismatic" else "N*m", source=source, variant="",
                   sampling=samples.sampling, coordinates=samples.coordinates, k=samples.k, t=samples.t,
                   values=h[:, i])
            for i in range(h.shape[1])]


def pinocchio_series(robot: Robot, samples, *, settings: Settings, kinds: Sequence[str]) -> list[Series]:
    """rnea (generalized forces), crba (M entries, T) and nle (h) series of one sampling; for a
    closed-loop arm the ``constraint`` reference's actuator forces instead of rnea's."""
    import pinocchio as pin

    from .references import crba, rnea
    from .references.lagrange import energy_coordinates

    if robot.closures:
        out = constraint_force_series(robot, samples, settings=settings)
    else:
        out = [s for s in rnea.run(robot, samples, settings=settings)
               if s.quantity.startswith("tau") or s.quantity in ("M1", "M2")]
    mass = crba.mass_matrices(robot.model, samples.q)
    energy = crba.kinetic_energy(robot.model, samples.q, samples.v, mass=mass)
    out += matrix_series(samples, mass, source="crba", kinds=kinds)
    out.append(Series(quantity="T", unit="J", source="crba", variant="", sampling=samples.sampling,
                      coordinates=energy_coordinates(samples), k=samples.k, t=samples.t, values=energy))
    model = with_gravity(robot.model, settings.gravity_vector)
    data = model.createData()
    h = np.array([pin.nonLinearEffects(model, data, q, v) for q, v in zip(samples.q, samples.v)]).reshape(
        len(samples.q), model.nv)
    out += bias_series(samples, h, source="nle", kinds=kinds)
    return out


def constraint_force_series(robot: Robot, samples, *, settings: Settings) -> list[Series]:
    """The ``constraint`` reference's actuator forces alone (its forward replay is not a comparison of
    the two engines)."""
    from .references import constraint

    return constraint.run(robot, samples, settings=settings, replay=False)


def lagrange_series(robot: Robot, samples, *, settings: Settings, kinds: Sequence[str]) -> list[Series]:
    """The Lagrangian's generalized forces and T (the ``lagrange`` reference), M entries and h."""
    from .references import lagrange

    out = lagrange.run(robot, samples, settings=settings)
    terms = lagrange.bind(robot).terms(samples.q, samples.v, settings.gravity_vector)
    out += matrix_series(samples, terms["M"], source="lagrange", kinds=kinds)
    out += bias_series(samples, terms["Cqd"] + terms["g"], source="lagrange", kinds=kinds)
    return out


def family(quantity: str) -> str:
    """The group a quantity is summarized in: ``tau`` (generalized forces), ``F`` (a closed loop's
    actuator forces), ``M``, ``h`` or ``T``."""
    if quantity[:1] == "F" and quantity[1:].isdigit():
        return "F"
    if quantity.startswith("M_"):
        return "M"
    if quantity.startswith("h"):
        return "h"
    if quantity == "T":
        return "T"
    return "tau"


def agreement(series: Sequence[Series], pairs: Sequence[tuple[str, str]]) -> list[dict[str, Any]]:
    """Per (source, reference, family): max |difference| and its size relative to the family's largest
    reference value (over every entry, sample and sampling where both are defined).

    A relative error per entry would be meaningless for entries that are zero up to round-off (e.g.
    M_5_6 of the UR5): this is the scale-aware summary the command prints and metrics.json keeps
    under ``meta.agreement``.
    """
    out = []
    for a, b in pairs:
        right = {(s.quantity, s.coordinates, s.sampling): s for s in series if s.source == b}
        acc: dict[str, list[float]] = {}
        for s in series:
            r = right.get((s.quantity, s.coordinates, s.sampling))
            if s.source != a or r is None:
                continue
            both = s.defined & r.defined
            entry = acc.setdefault(family(s.quantity), [0.0, 0.0])
            if np.any(both):
                entry[0] = max(entry[0], float(np.max(np.abs(s.values[both] - r.values[both]))))
                entry[1] = max(entry[1], float(np.max(np.abs(r.values[both]))))
        for fam in sorted(acc):
            diff, scale = acc[fam]
            out.append({"source": a, "reference": b, "quantities": fam, "max_abs_error": diff,
                        "reference_scale": scale, "max_rel_error": diff / scale if scale > 0 else None})
    return out


def crosscheck_samples(robot: Robot, samples: Mapping[str, Any], *, settings: Settings,
                       tolerance: Tolerance | None = None, command: str = "",
                       meta: Mapping[str, Any] | None = None, mujoco: bool | None = None) -> Study:
    """The comparison study on given samples (sampling label -> Samples of one trajectory).

    ``mujoco``: also compare MuJoCo with the Lagrangian (None: when the optional extra is installed,
    else a note says why not; True: required; False: never).

    Raises:
        NotApplicableError: ``mujoco=True`` and MuJoCo cannot be used (not installed, or it refuses
            the URDF or a closed loop).
    """
    from .references import mujoco as mujoco_reference

    tolerance = tolerance or Tolerance()
    kinds = _kinds(robot)
    notes: dict[str, str] = {}
    series: list[Series] = []
    pairs = list(CLOSED_LOOP_PAIRS if robot.closures else PAIRS)
    use_mujoco = mujoco_reference.available() if mujoco is None else bool(mujoco)
    if mujoco is None and not use_mujoco:
        notes["mujoco"] = "the optional extra is not installed (pip install -e \".[mujoco]\")"
    if use_mujoco:
        try:
            mujoco_reference.engine(robot)
        except NotApplicableError as exc:
            if mujoco:
                raise
            notes["mujoco"] = f"not applicable: {exc}"
            use_mujoco = False
    for label in sorted(samples):
        s = samples[label]
        series += pinocchio_series(robot, s, settings=settings, kinds=kinds)
        series += lagrange_series(robot, s, settings=settings, kinds=kinds)
        if use_mujoco:
            series += mujoco_reference.compare_series(robot, s, settings=settings, kinds=kinds)
    if use_mujoco:
        pairs += list(MUJOCO_PAIRS)
    rows = cross_rows(series, pairs, tolerance)
    first = next(iter(samples.values()))
    info: dict[str, Any] = {"title": f"dynval compare: {robot.name} on {first.name}: Pinocchio"
                                     + (" and MuJoCo" if use_mujoco else "") + " against the Lagrangian",
                            "conventions": list(CONVENTIONS) + (list(CLOSED_LOOP_CONVENTIONS) if robot.closures
                                                                else [])
                                           + (list(mujoco_reference.CONVENTIONS) if use_mujoco else [])}
    info["agreement"] = agreement(series, pairs)
    if robot.warnings:
        info["warnings"] = sorted(robot.warnings)
    if meta:
        extra = dict(meta)
        info["conventions"] = list(extra.pop("conventions", [])) + info["conventions"]
        info.update(extra)
    return Study(robot=robot, trajectory=first.name, samples=dict(samples), settings=settings, tolerance=tolerance,
                 series=tuple(sorted(series, key=lambda x: x.key)), rows=tuple(rows), notes=notes, command=command,
                 meta=info)


def canonical_command(*, robot: Any, trajectory: Any, model: str | None, derivatives: str | None,
                      allow_limits: bool, gravity, load: Load | None, sampling: str) -> str:
    """The ``dynval compare`` command that reproduces a study (without ``--out``)."""
    import shlex

    from .validate import _label, _trajectory_options

    words = ["dynval", "compare", _label(robot), "--trajectory", _label(trajectory), "--sampling", sampling]
    if model:
        words += ["--model", model]
    words += _trajectory_options(derivatives=derivatives, allow_limits=allow_limits, gravity=gravity, load=load)
    return " ".join(shlex.quote(w) for w in words)


def crosscheck(robot: str | os.PathLike[str] | Robot, trajectory: Any, *, model: str | None = None,
            derivatives: str | None = None, allow_limits: bool = False, gravity: Sequence[float] | None = None,
            load: Load | str | None = None, settings: Settings | None = None, tolerance: Tolerance | None = None,
            sampling: str | None = None, mujoco: bool | None = None, load_options: LoadOptions | None = None) -> Study:
    """``dynval compare ROBOT --trajectory SPEC``: the study (write it with :func:`~dynval.report.write_report`).

    Robot, trajectory, gravity and load are read as :func:`dynval.validate.validate` reads them
    (a paper name, an example-robot-data name or a URDF path; a trajectory name or spec file).
    Both engines are fed the same samples of ONE sampling of the trajectory: ``sampling`` (default
    ``exact`` when the trajectory has it, else its only one); other samplings would only add other
    states, not another kind of check.

    Raises:
        DynvalError: bad robot, trajectory or option (one line naming the problem).
    """
    from .trajectories.spec import build_trajectory, resolve_trajectory
    from .validate import check_load_frame, default_settings, parse_load

    if isinstance(load, str):
        load = parse_load(load)
    options = load_options or LoadOptions()
    rob = robot if isinstance(robot, Robot) else load_robot(robot, model=model or "literal", **options.kwargs())
    spec = resolve_trajectory(trajectory)
    effective_load = load if load is not None else getattr(spec, "load", None)
    if settings is None:
        settings = default_settings(rob, gravity=gravity, load=effective_load)
    check_load_frame(rob, settings.load)
    samples = build_trajectory(rob, spec, derivatives=derivatives, allow_limits=allow_limits)
    label = sampling or ("exact" if "exact" in samples else sorted(samples)[0])
    if label not in samples:
        raise SettingsError(f"trajectory {next(iter(samples.values())).name!r} has no sampling {label!r} "
                            f"(it has {', '.join(sorted(samples))})", sampling=label)
    samples = {label: samples[label]}
    command = canonical_command(robot=robot, trajectory=trajectory, model=model, derivatives=derivatives,
                                allow_limits=allow_limits, gravity=gravity, load=load, sampling=label)
    command += "".join(" " + shlex.quote(w) for w in options.argv())
    return crosscheck_samples(rob, samples, settings=settings, tolerance=tolerance, command=command, mujoco=mujoco)
