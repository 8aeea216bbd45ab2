"""The cases of a sweep: :func:`expand` turns a :class:`~dynval.sweep.spec.SweepSpec` into typed
:class:`Case` objects, each one task of the sweep (what a Dask worker gets, pickled).

Cases. :func:`expand` gives the cases in a fixed order (robots, then trajectories, perturbations,
settings, as written); each case has a stable id: the first 16 hex digits of the sha256 of its
canonical JSON (the robot's file hash, the trajectory spec after generation, the perturbation's
factors, cg, rt, methods, references, and the versions of dynval, Pinocchio, NumPy and SciPy). The
same case in another spec (a sweep extended) has the same id, so a rerun reuses it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio
import scipy

from .. import __version__
from ..errors import DynvalError, SettingsError
from ..paper.case import PAPER
from ..robots import PAPER_ROBOTS, _default_closures, load_robot
from ..trajectories.closed_loop import actuated_view
from ..trajectories.joints import JointMap
from .perturb import Factors, massive_links
from .spec import (PAPER_KINDS, PerturbationEntry, RobotEntry, SweepSpec, TrajectoryEntry, _number,
                   _random_fourier_fields, _where, grid_points)

CASE_ID_SCHEMA = "dynval.sweep-case/1"


@dataclass(frozen=True)
class RobotRef:
    """The robot of a case: ``label`` as written in the spec, ``arg`` what
    :func:`~dynval.robots.load_robot` gets (a name, or an absolute path on this machine), ``model``
    (paper arms), ``closures`` (a closure file or None), ``sha256`` of the URDF the sweep was expanded with."""

    label: str
    arg: str
    model: str
    closures: str | None
    sha256: str


@dataclass(frozen=True)
class TrajectoryTask:
    """The trajectory of a case: ``spec`` the trajectory spec after generation (TRAJECTORY-SPEC.md; a
    paper kind without its ``fv``), ``fv`` the paper's velocity factor (1/s; paper kinds, else None),
    ``base_dir`` the folder relative file names in ``spec`` are relative to."""

    spec: Mapping[str, Any]
    fv: float | None
    base_dir: str | None


@dataclass(frozen=True)
class Case:
    """One task of a sweep.

    Attributes:
        index: its place in :func:`expand`'s order (0-based). id: the stable id (module docstring).
        params: the flat parameters the tables carry (column ``case_<key>``).
        robot, trajectory, perturbation (None: the robot as loaded): what the case runs on.
        cg: the gravity switch (0 or 1). rt: the technological resistance RT at C (N; the paper's arms).
        methods, references: the ids to run (None: every registered one).
        derivatives, allow_limits: as :func:`~dynval.validate.validate` takes them.
        versions: the client's :func:`code_versions` (a worker with others refuses the case).
    """

    index: int
    id: str
    params: Mapping[str, Any]
    robot: RobotRef
    trajectory: TrajectoryTask
    perturbation: Factors | None
    cg: int
    rt: float | None
    methods: tuple[str, ...] | None
    references: tuple[str, ...] | None
    derivatives: str | None
    allow_limits: bool
    versions: Mapping[str, str]


def code_versions() -> dict[str, str]:
    """The versions that decide a case's numbers (part of every case id)."""
    return {"dynval": __version__, "pinocchio": str(pinocchio.__version__), "numpy": np.__version__,
            "scipy": scipy.__version__}


def canonical_json(doc: Any) -> str:
    """Sorted keys, no spaces, floats by repr: the text a case id hashes."""
    return json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)


def case_id(identity: Mapping[str, Any]) -> str:
    return hashlib.sha256(canonical_json(identity).encode("utf-8")).hexdigest()[:16]


def _file_sha(path: str | os.PathLike[str]) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def closures_file(robot) -> str | None:
    """The closure file a loaded robot uses: the one given, else the one found beside its URDF."""
    if not robot.closures or robot.path is None:
        return None
    found = _default_closures(Path(robot.path))
    return None if found is None else str(found)


@dataclass(frozen=True)
class _LoadedRobot:
    entry: RobotEntry
    sha256: str
    closures_sha256: str | None
    is_paper: bool
    joint_names: tuple[str, ...]
    joint_limits: tuple[tuple[float | None, float | None], ...]
    links: tuple[str, ...]  # URDF links that carry mass, in document order


def _load(entry: RobotEntry) -> _LoadedRobot:
    try:
        robot = load_robot(entry.arg, model=entry.model, closures=entry.closures)
    except DynvalError as exc:
        raise SettingsError(f"sweep spec: robot {entry.label!r}: {exc}", field="robots") from None
    closures_path = entry.closures if entry.closures is not None else closures_file(robot)
    if robot.closures:  # a closed loop's trajectories give its actuated joints (trajectories.closed_loop)
        view, _ = actuated_view(robot)
        jmap = JointMap.from_model(view.model, robot_name=robot.name)
    else:
        jmap = JointMap.from_model(robot.model, robot_name=robot.name)
    limits = tuple((j.lower, j.upper) for j in jmap.joints)
    return _LoadedRobot(entry=entry, sha256=robot.sha256,
                        closures_sha256=None if closures_path is None else _file_sha(closures_path),
                        is_paper=robot.name in PAPER_ROBOTS, joint_names=tuple(jmap.names), joint_limits=limits,
                        links=massive_links(Path(robot.path).read_bytes()))
def _trajectories_for(entry: TrajectoryEntry, robot: _LoadedRobot) -> list[tuple[TrajectoryTask, dict[str, Any]]]:
    """(spec to build, table parameters) for every trajectory of the entry on this robot."""
    out = []
    for point in grid_points(entry):
        kind = point.get("kind")
        if kind == "random-fourier":
            out += _random_fourier(point, robot, where=_where("trajectories", entry.index), base_dir=entry.base_dir)
            continue
        spec = dict(point)
        fv = None
        if kind in PAPER_KINDS:  # the paper's FV unless the entry gives one (recorded either way)
            fv = float(spec.pop("fv")) if "fv" in spec else float(PAPER.fv)
        params = {"trajectory": str(spec.get("name", kind)), "trajectory_kind": str(kind),
                  "fv": fv, "duration": _maybe_float(spec.get("duration")),
                  "samples": spec.get("samples") if isinstance(spec.get("samples"), int) else None,
                  "base_frequency": _maybe_float(spec.get("base_frequency")),
                  "trajectory_seed": None, "trajectory_draw": None}
        out.append((TrajectoryTask(spec=spec, fv=fv, base_dir=entry.base_dir), params))
    return out


def _maybe_float(x: Any) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else None


def _random_fourier(point: Mapping[str, Any], robot: _LoadedRobot, *, where: str,
                    base_dir: str | None) -> list[tuple[TrajectoryTask, dict[str, Any]]]:
    f = _random_fourier_fields(point, where=where)
    names = robot.joint_names
    offset_doc = point.get("offset") or {}
    offset = {}
    for name, (lo, hi) in zip(names, robot.joint_limits):
        if name in offset_doc:
            offset[name] = _number(offset_doc[name], where=f"{where}.offset.{name}")
        else:
            offset[name] = 0.5 * (lo + hi) if lo is not None and hi is not None else 0.0
    unknown = sorted(set(offset_doc) - set(names))
    if unknown:
        raise SettingsError(f"{where}.offset: {robot.entry.label} has no joint {unknown[0]!r}", field="trajectories")
    out = []
    for d in range(f["count"]):
        rng = np.random.default_rng([f["seed"], d])
        a: dict[str, list[float]] = {}
        b: dict[str, list[float]] = {}
        for name in names:
            draws = rng.uniform(-f["amplitude"], f["amplitude"], size=(f["harmonics"], 2))
            a[name] = [float(x) for x in draws[:, 0]]
            b[name] = [float(x) for x in draws[:, 1]]
        spec = {"kind": "fourier", "name": str(point.get("name", "random-fourier")), "duration": f["duration"],
                "samples": f["samples"], "base_frequency": f["base_frequency"], "offset": offset, "a": a, "b": b}
        for key in ("samplings", "load"):
            if key in point:
                spec[key] = point[key]
        params = {"trajectory": spec["name"], "trajectory_kind": "random-fourier", "fv": None,
                  "duration": f["duration"], "samples": f["samples"], "base_frequency": f["base_frequency"],
                  "trajectory_seed": f["seed"], "trajectory_draw": d}
        out.append((TrajectoryTask(spec=spec, fv=None, base_dir=base_dir), params))
    return out


def _perturbations_for(p: PerturbationEntry, robot: _LoadedRobot, *, index: int
                       ) -> list[tuple[Factors | None, dict[str, Any]]]:
    """(the links' factors or None, table parameters) per case."""
    where = _where("perturbations", index)
    base = {"perturbation": p.name, "perturbation_kind": p.kind, "perturbation_seed": p.seed,
            "perturbation_draw": None, "mass_scale": None, "inertia_scale": None}
    if p.kind == "none":
        return [(None, {**base, "mass_scale": 1.0, "inertia_scale": 1.0})]
    links = robot.links if p.links is None else p.links
    missing = [x for x in links if x not in robot.links]
    if missing:
        raise SettingsError(f"{where}.links: {robot.entry.label} has no link {missing[0]!r} with mass "
                            f"(links with mass: {', '.join(robot.links)})", field="perturbations")
    if not links:
        raise SettingsError(f"{where}: {robot.entry.label} has no link with mass to perturb", field="perturbations")
    out = []
    if p.kind == "scale":
        inertias = [None] if p.inertia == "mass" else list(p.inertia)
        for fm, fi in itertools.product(p.mass, inertias):
            gi = fm if fi is None else fi
            factors = Factors(mass={x: fm for x in links}, inertia={x: gi for x in links})
            out.append((factors, {**base, "mass_scale": fm, "inertia_scale": gi, **_link_columns(factors)}))
        return out
    rng = np.random.default_rng(p.seed)
    for d in range(p.count):
        fm = p.mass.draw(rng, len(links)) if p.mass is not None else np.ones(len(links))
        if p.inertia == "mass":
            fi = fm
        elif p.inertia is None:
            fi = np.ones(len(links))
        else:
            fi = p.inertia.draw(rng, len(links))
        for what, arr in (("mass", fm), ("inertia", fi)):
            bad = np.flatnonzero(~(np.asarray(arr) > 0))
            if bad.size:
                raise SettingsError(f"{where}: draw {d} gives the {what} factor {float(arr[bad[0]])!r} for link "
                                    f"{links[bad[0]]!r}: factors must be > 0 (choose a narrower distribution)",
                                    field="perturbations")
        factors = Factors(mass={x: float(v) for x, v in zip(links, fm)},
                          inertia={x: float(v) for x, v in zip(links, fi)})
        common_m = float(fm[0]) if np.all(fm == fm[0]) else None
        common_i = float(fi[0]) if np.all(fi == fi[0]) else None
        out.append((factors, {**base, "perturbation_draw": d, "mass_scale": common_m, "inertia_scale": common_i,
                              **_link_columns(factors)}))
    return out


def _link_columns(factors: Factors) -> dict[str, float]:
    out = {}
    for what, table in (("mass", factors.mass), ("inertia", factors.inertia)):
        for link, f in table.items():
            out[f"{what}_scale.{link}"] = f
    return out


def expand(spec: SweepSpec) -> list[Case]:
    """Every case of the sweep, in a fixed order (module docstring).

    Loads each robot once (to know its joints and links; a bad robot is a SettingsError).

    Raises:
        SettingsError: a robot that does not load, a perturbation that names no link of a robot, a
            random factor <= 0, two cases that are the same.
    """
    versions = code_versions()
    robots = [_load(r) for r in spec.robots]
    cases: list[Case] = []
    seen: dict[str, int] = {}
    for robot in robots:
        for entry in spec.trajectories:
            if entry.robots is not None and robot.entry.label not in entry.robots:
                continue
            trajs = _trajectories_for(entry, robot)
            for pi, p in enumerate(spec.perturbations):
                perts = _perturbations_for(p, robot, index=pi)
                rts = _paper_rt(spec.rt) if robot.is_paper else (None,)
                for (traj, tparams), (factors, pparams), cg, rt in itertools.product(trajs, perts, spec.cg, rts):
                    identity = {
                        "schema": CASE_ID_SCHEMA,
                        "robot": {"label": robot.entry.label, "model": robot.entry.model, "sha256": robot.sha256,
                                  "closures_sha256": robot.closures_sha256},
                        "trajectory": _trajectory_identity(traj),
                        "perturbation": None if factors is None else factors.to_dict(),
                        "settings": {"cg": cg, "rt": rt},
                        "methods": None if spec.methods is None else list(spec.methods),
                        "references": None if spec.references is None else list(spec.references),
                        "derivatives": spec.derivatives, "allow_limits": spec.allow_limits,
                        "versions": versions,
                    }
                    cid = case_id(identity)
                    if cid in seen:
                        raise SettingsError(f"sweep spec: cases {seen[cid]} and {len(cases)} are the same case "
                                            "(a value listed twice?)", field="trajectories")
                    seen[cid] = len(cases)
                    params = {"robot": robot.entry.label, "model": robot.entry.model if robot.is_paper else "",
                              **tparams, **pparams, "cg": cg, "rt": rt}
                    ref = RobotRef(label=robot.entry.label, arg=robot.entry.arg, model=robot.entry.model,
                                   closures=robot.entry.closures, sha256=robot.sha256)
                    cases.append(Case(index=len(cases), id=cid, params=params, robot=ref, trajectory=traj,
                                      perturbation=factors, cg=cg, rt=rt, methods=spec.methods,
                                      references=spec.references, derivatives=spec.derivatives,
                                      allow_limits=spec.allow_limits, versions=versions))
    if not cases:
        raise SettingsError("sweep spec: no case (every trajectory is restricted to other robots)", field="robots")
    return cases


def _paper_rt(values: Sequence[float | None]) -> tuple[float, ...]:
    """RT values of a paper arm's cases (N): the paper's 500 where the spec gives none."""
    return tuple(float(PAPER.rt) if v is None else float(v) for v in values)


def _trajectory_identity(traj: TrajectoryTask) -> dict[str, Any]:
    """The trajectory part of a case id: the spec and, for a CSV, the data file's sha256 (not its path)."""
    spec = dict(traj.spec)
    out: dict[str, Any] = {"spec": spec, "fv": traj.fv}
    if spec.get("kind") == "csv" and isinstance(spec.get("path"), str) and traj.base_dir is not None:
        path = Path(traj.base_dir) / spec["path"]
        out["csv_sha256"] = _file_sha(path) if path.is_file() else None
    return out


#: The parameter columns every table has, in this order (then ``mass_scale.<link>``/``inertia_scale.<link>``).
PARAM_ORDER = ("robot", "model", "trajectory", "trajectory_kind", "fv", "duration", "samples", "base_frequency",
               "trajectory_seed", "trajectory_draw", "perturbation", "perturbation_kind", "perturbation_seed",
               "perturbation_draw", "mass_scale", "inertia_scale", "cg", "rt")


def param_columns(cases: Sequence[Case]) -> list[str]:
    """The parameter keys of the cases: :data:`PARAM_ORDER`, then the per-link factors (sorted)."""
    extra = sorted({k for c in cases for k in c.params if k not in PARAM_ORDER})
    return list(PARAM_ORDER) + extra
