"""Two descriptions of one arm side by side along a trajectory (``dynval diff A.urdf B.urdf --trajectory SPEC``).

A and B are the same arm with two parameter sets (a CAD export and an identified model; before and after an
edit). Their joints must have the same names, order and types (else :class:`~dynval.errors.DiffError`).

What is computed, on A's samples of the trajectory (the same q, qd, qdd for both; the study's gravity and load):

* per joint, tau_B - tau_A (Pinocchio's RNEA of each; N*m or N) and per entry M_B - M_A (CRBA): the usual rows
  (``source`` ``B``, ``reference`` ``A``, kind method; max |difference| and where, RMS) and the series;
* which links' parameters differ and by how much: mass (kg), centre of mass (m, link frame), inertia about it
  (kg*m^2, link axes), from each URDF read by yourdfpy (:func:`dynval.references.lagrange.parse_urdf`); rotor
  inertias (``model.armature``, kg*m^2) per joint;
* why the torques differ: the inverse dynamics is linear in each body's 10 inertial parameters
  pi = (m, m c, I about the joint origin) (``pin.computeJointTorqueRegressor`` gives Y(q, qd, qdd) with
  tau = Y pi, exactly), so with A's kinematics the difference is tau_B - tau_A = Y_A (pi_B - pi_A) + (armature_B -
  armature_A) qdd, to round-off (metrics.json ``meta.diff.prediction.max_abs_measured_minus_predicted`` says how
  close, beside the series ``B`` ``predicted``). Each single change - one link's mass, or
  its centre of mass, or its inertia, taken from B with everything else A's - moves pi by an exact
  d pi (the link's inertia placed in its joint's frame by Pinocchio's own body frame), and Y_A d pi is the
  torque that change alone makes: the ranking sorts the changes by the RMS of that torque over every joint and
  sample, with the share of the measured difference it explains alone (1 - |dtau - Y dpi|^2 / |dtau|^2). The
  changes' sum differs from the whole by the interaction of two changes of one link (its mass times its
  centre's shift, in m c); the ``interaction`` entry gives its size.
* When the kinematics differ (a joint's origin or axis), the inertial parameters explain only part: the rest,
  (Y_B - Y_A) pi_B, is given as ``kinematics``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pinocchio as pin

from ..errors import DiffError
from ..metrics import Row, Series, Tolerance, compare_all
from ..quantities import generalized_force_series, joint_force_units, matrix_series
from ..references.crba import mass_matrices
from ..references.lagrange import parse_urdf
from ..references.rnea import joint_torques
from ..report.figures import FIGURE_SETS
from ..robots import LoadOptions, Robot, load_robot, tree_coordinates, tree_model, urdf_bytes, with_gravity
from ..settings import Load
from ..study import ReportMeta, Study, StudyRequest, study_settings
from ..trajectories import Samples
from ..trajectories.spec import build_trajectory, resolve_trajectory

#: The report's sources: the first description is the reference, the second is compared with it.
SOURCE_A, SOURCE_B = "A", "B"
#: The parameter groups of a link a single change takes from B.
GROUPS = ("mass", "com", "inertia")
#: Relative difference below which two parameters are the same (round-off of a file's decimals).
SAME_RTOL = 1e-12
FIGURE_SETS["diff"] = "dynval.checks.figures:diff_jobs"


@dataclass(frozen=True)
class LinkDifference:
    """One link's parameters in A and B: mass (kg), centre of mass (m, link frame), inertia about it (kg*m^2,
    link axes); ``in_a``/``in_b`` False when the link (or its ``<inertial>``) is absent from that file."""

    link: str
    joint: str | None
    mass: tuple[float, float]
    com: tuple[tuple[float, ...], tuple[float, ...]]
    inertia: tuple[tuple[float, ...], tuple[float, ...]]
    in_a: bool = True
    in_b: bool = True

    def changed(self) -> tuple[str, ...]:
        out = []
        if not np.isclose(self.mass[0], self.mass[1], rtol=SAME_RTOL, atol=0.0):
            out.append("mass")
        if not np.allclose(self.com[0], self.com[1], rtol=SAME_RTOL, atol=0.0):
            out.append("com")
        if not np.allclose(self.inertia[0], self.inertia[1], rtol=SAME_RTOL, atol=0.0):
            out.append("inertia")
        return tuple(out)

    def describe(self) -> dict[str, Any]:
        dc = np.subtract(self.com[1], self.com[0])
        di = np.subtract(self.inertia[1], self.inertia[0])
        return {"link": self.link, "body_of_joint": self.joint, "changed": list(self.changed()),
                "mass": {"a": self.mass[0], "b": self.mass[1], "difference": self.mass[1] - self.mass[0]},
                "com": {"a": list(self.com[0]), "b": list(self.com[1]), "shift": float(np.linalg.norm(dc))},
                "inertia": {"a": list(self.inertia[0]), "b": list(self.inertia[1]),
                            "largest_entry_difference": float(np.abs(di).max())},
                **({} if self.in_a and self.in_b else {"in_a": self.in_a, "in_b": self.in_b})}


@dataclass(frozen=True)
class Contribution:
    """The torque one parameter change makes alone, Y_A d pi (N, nv): its RMS and largest |value| over joints
    and samples, and the share of the measured difference it explains alone."""

    link: str
    group: str
    joint: str | None
    torque: np.ndarray
    rms: float
    largest: float
    explains: float | None

    def describe(self) -> dict[str, Any]:
        return {"link": self.link, "parameter": self.group, "body_of_joint": self.joint, "rms": self.rms,
                "max_abs": self.largest, "explains": self.explains}


@dataclass(frozen=True, eq=False)
class UrdfDiff:
    """What ``dynval diff`` found (module docstring): the study (rows B vs A, series, report meta), the links
    that differ, the ranked contributions, and the measured and predicted torque differences (N, nv)."""

    study: Study
    links: tuple[LinkDifference, ...]
    ranking: tuple[Contribution, ...]
    measured: np.ndarray
    predicted: np.ndarray
    kinematics: np.ndarray


def _check_same_joints(a: Robot, b: Robot) -> None:
    if a.joint_names != b.joint_names:
        i = next((i for i, (x, y) in enumerate(zip(a.joint_names, b.joint_names)) if x != y),
                 min(len(a.joint_names), len(b.joint_names)))
        raise DiffError(f"diff: the two descriptions' joints differ at index {i}: A has "
                        f"{', '.join(a.joint_names)}; B has {', '.join(b.joint_names)} (names and order must match)",
                        index=i, a=a.joint_names, b=b.joint_names)
    for name in a.joint_names:
        ja, jb = (r.model.joints[r.model.getJointId(name)] for r in (a, b))
        if ja.shortname() != jb.shortname() or ja.nq != jb.nq:
            raise DiffError(f"diff: joint {name!r} is {ja.shortname()} in A and {jb.shortname()} in B", joint=name)


def _link_frames(robot: Robot) -> dict[str, tuple[int, Any]]:
    """link name -> (its parent joint id, the link frame in that joint's frame), from Pinocchio's body frames."""
    out = {}
    for f in robot.model.frames:
        if f.type == pin.FrameType.BODY:
            out[str(f.name)] = (int(f.parentJoint), f.placement)
    return out


def _link_parameters(inertial, placement) -> np.ndarray:
    """The 10 inertial parameters (m, m c, I about the origin) of a link, in its joint's frame."""
    if inertial is None:
        return np.zeros(10)
    own = pin.Inertia(float(inertial.mass), np.asarray(inertial.com, dtype=float), np.asarray(inertial.inertia, float))
    return np.asarray(placement.act(own).toDynamicParameters(), dtype=float)


def _mixed(a, b, group: str):
    """Link inertial ``a`` with ``group`` taken from ``b`` (either may be None: no inertial)."""
    if b is None:
        return None if group == "mass" else a
    if a is None:
        return b if group == "mass" else None
    return dataclasses.replace(a, **{group: getattr(b, group)})


def _body_parameters(robot: Robot) -> np.ndarray:
    m = robot.model
    return np.concatenate([np.asarray(m.inertias[j].toDynamicParameters(), dtype=float) for j in range(1, m.njoints)])


def _regressors(robot: Robot, gravity: np.ndarray, samples: Samples) -> np.ndarray:
    """Y (N, nv, 10 (njoints - 1)) with tau = Y pi on every sample (pi: :func:`_body_parameters`, N*m or N).

    Pinocchio's regressor does not take mimic joints: on an arm with some it is the regressor of the same tree
    with every follower a coordinate (:func:`~dynval.robots.tree_model`), at q_f = multiplier q_l + offset,
    v_f = multiplier v_l, a_f = multiplier a_l, projected by virtual work, Y = S^T Y_tree (S = d v_tree / d v).
    """
    tree = tree_model(robot)
    q, v, a, select = tree_coordinates(robot, tree, samples.q, samples.v, samples.a)
    tree = with_gravity(tree, gravity)
    data = tree.createData()
    y = np.stack([pin.computeJointTorqueRegressor(tree, data, qk, vk, ak).copy() for qk, vk, ak in zip(q, v, a)])
    return y if not robot.mimics else np.einsum("ji,njc->nic", select, y)


def diff_urdfs(a: str | Path | Robot, b: str | Path | Robot, trajectory: Any, *, model: str | None = None,
               derivatives: str | None = None, allow_limits: bool = False,
               gravity: Sequence[float] | str | None = None, load: Load | str | None = None,
               tolerance: Tolerance | None = None, load_options: LoadOptions | None = None,
               argv: Sequence[str] | None = None) -> UrdfDiff:
    """Compare two descriptions of one arm along a trajectory (module docstring).

    Args:
        a, b: robot names, URDF (or xacro) files or loaded robots; ``model`` and ``load_options`` as
            ``dynval validate`` takes them, for both. trajectory: a spec or file (sampled on A).

    Raises:
        DiffError: the joints' names, order or types differ.
        DynvalError: a bad file, trajectory or option.
    """
    opts = (load_options or LoadOptions()).kwargs()
    ra = a if isinstance(a, Robot) else load_robot(a, model=model or "literal", **opts)
    rb = b if isinstance(b, Robot) else load_robot(b, model=model or "literal", **opts)
    _check_same_joints(ra, rb)
    tol = tolerance or Tolerance()
    request = StudyRequest(robot=ra, trajectory=trajectory, gravity=gravity, load=load, tolerance=tol)
    spec = resolve_trajectory(trajectory)
    if load is None and getattr(spec, "load", None) is not None:
        request = dataclasses.replace(request, load=spec.load)
    settings = study_settings(ra, request)
    built = build_trajectory(ra, spec, derivatives=derivatives, allow_limits=allow_limits)
    label = "exact" if "exact" in built else sorted(built)[0]
    samples = built[label]
    ok = samples.a_defined
    acc = np.where(ok[:, None], samples.a, 0.0)
    tau_a = joint_torques(ra, samples.q, samples.v, acc, settings=settings)
    tau_b = joint_torques(rb, samples.q, samples.v, acc, settings=settings)
    mass_a, mass_b = mass_matrices(ra.model, samples.q), mass_matrices(rb.model, samples.q)
    # the regressor: exact for A's kinematics; what B's kinematics change is the remainder
    moving = dataclasses.replace(samples, a=acc)
    ya = _regressors(ra, settings.gravity_vector, moving)
    pia, pib = _body_parameters(ra), _body_parameters(rb)
    darm = np.asarray(rb.model.armature, float) - np.asarray(ra.model.armature, float)
    predicted = np.einsum("nij,j->ni", ya, pib - pia) + acc * darm
    kin = np.einsum("nij,j->ni", _regressors(rb, settings.gravity_vector, moving) - ya, pib)
    measured = tau_b - tau_a
    links, ranking, interaction, consistent = _explain(ra, rb, ya, measured, acc, darm, predicted)
    units = joint_force_units(ra.model)
    series_a = (generalized_force_series(samples, tau_a, source=SOURCE_A, units=units, defined=ok)
                + matrix_series(samples, mass_a, source=SOURCE_A, units=units))
    series_b = (generalized_force_series(samples, tau_b, source=SOURCE_B, variant="measured", units=units, defined=ok)
                + matrix_series(samples, mass_b, source=SOURCE_B, units=units, variant="measured"))
    series_p = generalized_force_series(samples, tau_a + predicted, source=SOURCE_B, variant="predicted",
                                        units=units, defined=ok)
    rows = tuple(compare_all([s for s in series_b], series_a, tol))
    names = ra.joint_names
    kin_size = float(np.abs(kin[ok]).max()) if ok.any() else 0.0
    off = float(np.abs((measured - predicted - kin)[ok]).max()) if ok.any() else 0.0
    big = [r for r in rows if r.quantity.startswith("tau")]
    mass_rows = [r for r in rows if r.quantity.startswith("M_")]
    findings = []
    unit = " / ".join(dict.fromkeys(units))  # N*m for rotating joints, N for prismatic ones
    for r in sorted(big, key=lambda r: -(r.max_abs_error or 0.0)):
        i = int(r.quantity[3:]) - 1
        findings.append(f"{names[i]} ({r.quantity}): tau_B - tau_A up to {r.max_abs_error:.3g} {r.unit} at k = "
                        f"{r.k_at_max}, RMS {r.rms_error:.3g} {r.unit}")
    worst_m = max(mass_rows, key=lambda r: r.max_abs_error or 0.0, default=None)
    if worst_m is not None:
        findings.append(f"mass matrix: largest |M_B - M_A| {worst_m.max_abs_error:.3g} {worst_m.unit} ({worst_m.quantity}, "
                        f"k = {worst_m.k_at_max})")
    for c in ranking[:5]:
        findings.append(f"{c.link} {c.group}: makes {c.rms:.3g} {unit} RMS (max {c.largest:.3g} {unit}) of the torque difference "
                        "alone" + (f", explains {100 * c.explains:.4g} % of it" if c.explains is not None else ""))
    if kin_size > tol.torque:
        findings.append(f"the kinematics differ: (Y_B - Y_A) pi_B is up to {kin_size:.3g} {unit} of the difference "
                        "(joint origins or axes), beyond what the inertial parameters explain")
    block = {
        "sources": [SOURCE_A, SOURCE_B], "a": ra.describe(), "b": rb.describe(),
        "links": [d.describe() for d in links if d.changed() or not (d.in_a and d.in_b)],
        "armature_difference": {n: float(x) for n, x in zip(names, darm) if x != 0.0},
        "ranking": [c.describe() for c in ranking], "interaction_rms": interaction,
        "by_link": consistent,
        "prediction": {"max_abs_measured_minus_predicted": off, "kinematics_max_abs": kin_size,
                       "note": "measured = tau_B - tau_A (RNEA of each); predicted = Y_A (pi_B - pi_A) + "
                               "(armature_B - armature_A) qdd; kinematics = (Y_B - Y_A) pi_B"},
    }
    conventions = (
        f"`{SOURCE_A}` = {ra.source}, `{SOURCE_B}` = {rb.source}: the same samples (A's joint order, "
        f"{', '.join(names)}), the same gravity and load; rows: B against A (error = B - A).",
        f"`{SOURCE_B}` `predicted`: tau_A + Y_A (pi_B - pi_A) + (armature_B - armature_A) qdd, the torque the "
        "inertial-parameter differences predict (pin.computeJointTorqueRegressor; exact when the kinematics agree).",
    )
    words = list(argv) if argv is not None else ["diff", ra.source, rb.source]
    meta = ReportMeta(title=f"dynval diff: {ra.source} (A) and {rb.source} (B) on {samples.name}",
                      conventions=conventions, figure_set="diff", findings=tuple(findings), blocks={"diff": block})
    study = Study(robot=ra, trajectory=samples.name, samples={label: samples}, settings=settings, tolerance=tol,
                  series=tuple(sorted(series_a + series_b + series_p, key=lambda s: s.key)),
                  rows=tuple(sorted(rows, key=lambda r: r.sort_key)), notes={},
                  command=" ".join(["dynval", *words]), meta=meta)
    return UrdfDiff(study=study, links=links, ranking=ranking, measured=measured, predicted=predicted,
                    kinematics=kin)


def _explain(ra: Robot, rb: Robot, ya: np.ndarray, measured: np.ndarray, acc: np.ndarray, darm: np.ndarray,
             predicted: np.ndarray) -> tuple[tuple[LinkDifference, ...], tuple[Contribution, ...], float, bool]:
    """The links' differences and the single changes ranked (module docstring); the interaction's RMS (the
    whole ``predicted`` difference Y_A (pi_B - pi_A) + darm qdd against the single changes' sum); whether the
    links' parameters placed by Pinocchio's body frames sum to its bodies' (if not, the ranking is by body)."""
    ta = parse_urdf(urdf_bytes(ra), label=ra.source)
    tb = parse_urdf(urdf_bytes(rb), label=rb.source)
    frames = _link_frames(ra)
    nb = ra.model.njoints - 1
    names = [str(n) for n in ra.model.names]
    links: list[LinkDifference] = []
    sums = np.zeros((nb + 1, 10))
    changes: list[tuple[str, str, str | None, np.ndarray]] = []
    zero = (0.0, 0.0, 0.0)
    for link in dict.fromkeys([*ta.links, *tb.links]):
        ia, ib = ta.inertials.get(link), tb.inertials.get(link)
        joint_id, placement = frames.get(link, (0, pin.SE3.Identity()))
        joint = names[joint_id] if joint_id > 0 else None
        links.append(LinkDifference(
            link=link, joint=joint, mass=(ia.mass if ia else 0.0, ib.mass if ib else 0.0),
            com=(tuple(ia.com) if ia else zero, tuple(ib.com) if ib else zero),
            inertia=(tuple(np.asarray(ia.inertia).ravel()) if ia else (0.0,) * 9,
                     tuple(np.asarray(ib.inertia).ravel()) if ib else (0.0,) * 9),
            in_a=link in ta.links, in_b=link in tb.links))
        base = _link_parameters(ia, placement)
        sums[joint_id] += base
        for group in GROUPS:
            mixed = _link_parameters(_mixed(ia, ib, group), placement)
            if joint_id > 0 and not np.allclose(mixed, base, rtol=SAME_RTOL, atol=0.0):
                full = np.zeros(10 * nb)
                full[10 * (joint_id - 1): 10 * joint_id] = mixed - base
                changes.append((link, group, joint, full))
    pia = _body_parameters(ra).reshape(nb, 10)
    consistent = bool(np.allclose(sums[1:], pia, rtol=1e-9, atol=1e-12))
    if not consistent:  # the links do not add up to Pinocchio's bodies: rank the bodies' own differences
        changes = []
        pib = _body_parameters(rb).reshape(nb, 10)
        for j in range(nb):
            if not np.allclose(pia[j], pib[j], rtol=SAME_RTOL, atol=0.0):
                full = np.zeros(10 * nb)
                full[10 * j: 10 * (j + 1)] = pib[j] - pia[j]
                changes.append((f"body of {names[j + 1]}", "inertial parameters", names[j + 1], full))
    torques = [(link, group, joint, np.einsum("nij,j->ni", ya, d)) for link, group, joint, d in changes]
    for i, x in enumerate(darm):
        if x != 0.0:
            col = np.zeros_like(measured)
            col[:, i] = acc[:, i] * x
            joint = ra.joint_names[i]
            torques.append((joint, "rotor inertia", joint, col))
    total = float(np.sum(measured**2))
    ranking = []
    for link, group, joint, tq in torques:
        explains = 1.0 - float(np.sum((measured - tq) ** 2)) / total if total > 0 else None
        ranking.append(Contribution(link, group, joint, tq, float(np.sqrt(np.mean(tq**2))), float(np.abs(tq).max()),
                                    explains))
    ranking.sort(key=lambda c: (-c.rms, c.link, c.group))
    summed = np.sum([c.torque for c in ranking], axis=0) if ranking else np.zeros_like(measured)
    interaction = float(np.sqrt(np.mean((predicted - summed) ** 2)))
    return tuple(links), tuple(ranking), interaction, consistent
