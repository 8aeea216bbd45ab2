"""The cases of a sweep: :func:`expand` turns a :class:`~dynval.sweep.spec.SweepSpec` into typed
:class:`Case` objects, each one task of the sweep (what a Dask worker gets, pickled).

Order. Robots, then trajectories, perturbations and settings (cg, rt, gravity, servo, derivatives), as
written in the spec.

Identity. A case has a *key* and an *id*, 16 hex digits of a sha256 each:

* ``key``: what the case is - the robot's file hash (and its closure file's), the trajectory spec after
  generation (a CSV's data hash, not its path), the perturbation, the settings, the methods and
  references asked for, derivatives and allow_limits. The same case in another spec (a sweep extended)
  has the same key; the case's folder is ``cases/<key>``.
* ``id``: the key plus the code that computes it - a sha256 of dynval's own files
  (:func:`source_hash`, not its version string) and the versions of Pinocchio, NumPy and SciPy - plus the
  methods and references that can run here (:func:`runnable`: those asked for whose optional extras
  are installed, e.g. ``mujoco``). A stored result is reused only when its id is the case's id; a
  resume that finds another id recomputes the case and says why (:func:`stale_reason`).

Columns. ``Case.params`` holds the flat, typed parameters of the tables (``case_<name>``): every field
a spec varies has its own column - a number, a string or a boolean; a mapping is flattened as
``name.key``, a list of three numbers as ``name.x``/``.y``/``.z``, another list of numbers as
``name.0``, ``name.1``..., a list of strings as one string joined by ``,``.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..documents import MAX_DOCUMENT_BYTES, read_regular_file
from ..errors import DynvalError, SettingsError
from ..io import versions as package_versions
from ..methods import METHODS
from ..paper.case import PAPER
from ..references import REFERENCES
from ..robots import PAPER_ROBOTS, _default_closures, load_robot
from ..settings import Servo
from ..trajectories.closed_loop import actuated_view
from ..trajectories.csv_file import MAX_BYTES as CSV_MAX_BYTES
from ..trajectories.joints import JointMap
from .perturb import Factors, massive_links
from .spec import (AXES, PAPER_KINDS, PerturbationEntry, RobotEntry, SweepSpec, TrajectoryEntry, _number,
                   _random_fourier_fields, _where, grid_points)

CASE_KEY_SCHEMA = "dynval.sweep-case/2"
#: Parameter names a trajectory's varied field may not take (they are other columns): prefixed ``trajectory_``.
_RESERVED = ("robot", "model", "trajectory", "trajectory_kind", "perturbation", "perturbation_kind", "cg", "rt",
             "g", "gravity", "servo", "derivatives", "seed", "count", "name")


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
    """The trajectory of a case: ``spec`` the trajectory spec after generation (docs/trajectory-spec.md; a
    paper kind without its ``fv``), ``fv`` the paper's velocity factor (1/s; paper kinds, else None),
    ``base_dir`` the folder relative file names in ``spec`` are relative to."""

    spec: Mapping[str, Any]
    fv: float | None
    base_dir: str | None


@dataclass(frozen=True)
class Case:
    """One task of a sweep.

    Attributes:
        index: its place in :func:`expand`'s order (0-based).
        key, id: its identity (module docstring).
        params: the flat parameters the tables carry (column ``case_<name>``).
        robot, trajectory, perturbation (None: the robot as loaded): what the case runs on.
        cg: the gravity switch (0 or 1). rt: the technological resistance RT at C (N; the paper's arms).
        gravity: the gravity vector (m/s^2, world axes; cg applied) when the spec gives one (``gravity``
            or ``g``), else None: the robot's default (the paper's arms: -9.81*cg along y; others
            (0, 0, -9.81*cg)).
        servo: the PD drives of ``aba-servo`` when the spec gives them, else None (the defaults).
        methods, references: the ids this case runs (asked for and installed: :func:`runnable`).
        derivatives, allow_limits: as :func:`~dynval.validate.validate` takes them.
        versions: the code of the client (:func:`code_versions`): a worker with other code refuses the case.
        command: the words after ``dynval`` that rerun the case alone (``sweep SPEC --case KEY``): its
            study's recorded command.
    """

    index: int
    id: str
    key: str
    params: Mapping[str, Any]
    robot: RobotRef
    trajectory: TrajectoryTask
    perturbation: Factors | None
    cg: int
    rt: float | None
    gravity: tuple[float, float, float] | None
    servo: Servo | None
    methods: tuple[str, ...]
    references: tuple[str, ...]
    derivatives: str | None
    allow_limits: bool
    versions: Mapping[str, str]
    command: tuple[str, ...] = ()

    @property
    def identity(self) -> dict[str, Any]:
        """What the id hashes besides the key: the code and the runnable methods and references."""
        return {"code": dict(self.versions), "methods": list(self.methods), "references": list(self.references)}


# --- identity ------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """sha256 of dynval's own files (every file of the installed package but byte code), by relative path.

    Computed once per process: a long-lived worker reports the code it hashed first.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        rel = path.relative_to(root)
        if "__pycache__" in rel.parts or path.suffix in (".pyc", ".pyo"):
            continue
        h.update(rel.as_posix().encode("utf-8") + b"\0")
        h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


def code_versions() -> dict[str, str]:
    """The code that decides a case's numbers (part of every case id): dynval's source hash and the
    versions of Pinocchio, NumPy and SciPy (and dynval's version string, for the reader)."""
    return {**package_versions(python=False), "dynval_source": source_hash()}


def _available(entry: Any) -> bool:
    """Whether a registered method or reference can run in this process (its optional extra installed)."""
    check = getattr(entry, "available", None)
    return True if check is None else bool(check())


def installed() -> tuple[frozenset[str], frozenset[str]]:
    """(method ids, reference ids) that can run in this process."""
    return (frozenset(m for m, spec in METHODS.items() if _available(spec)),
            frozenset(r for r, spec in REFERENCES.items() if _available(spec)))


def _default_ids(registry: Mapping[str, Any]) -> tuple[str, ...]:
    return tuple(i for i, spec in registry.items() if getattr(spec, "default", True))


def runnable(methods: Sequence[str] | None, references: Sequence[str] | None
             ) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The methods and references a case runs here: those asked for (None: every one a study runs by
    default), in the registries' order, less those whose optional extra is not installed."""
    have_m, have_r = installed()
    want_m = _default_ids(METHODS) if methods is None else tuple(methods)
    want_r = _default_ids(REFERENCES) if references is None else tuple(references)
    return (tuple(m for m in METHODS if m in want_m and m in have_m),
            tuple(r for r in REFERENCES if r in want_r and r in have_r))


def stale_reason(stored: Mapping[str, Any], case: Case) -> str:
    """Why a stored result of this case's key is not this case's result (its identity block against the
    case's): the code changed, or the runnable methods/references did."""
    old = stored.get("identity") or {}
    new = case.identity
    reasons = []
    old_code, new_code = old.get("code") or {}, new["code"]
    if old_code.get("dynval_source") != new_code["dynval_source"]:
        reasons.append("dynval's source changed")
    for name in sorted(set(old_code) | set(new_code)):
        if name not in ("dynval", "dynval_source") and old_code.get(name) != new_code.get(name):
            reasons.append(f"{name} {old_code.get(name)} -> {new_code.get(name)}")
    for what in ("methods", "references"):
        before, now = set(old.get(what) or ()), set(new[what])
        if now - before:
            reasons.append(f"{what} now installed: {', '.join(sorted(now - before))}")
        if before - now:
            reasons.append(f"{what} no longer installed: {', '.join(sorted(before - now))}")
    return "; ".join(reasons) or "another identity"


def canonical_json(doc: Any) -> str:
    """Sorted keys, no spaces, floats by repr: the text a case key or id hashes."""
    return json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)


def digest(doc: Any) -> str:
    """The first 16 hex digits of the sha256 of ``doc``'s canonical JSON."""
    return hashlib.sha256(canonical_json(doc).encode("utf-8")).hexdigest()[:16]


def _file_sha(path: str | os.PathLike[str], *, limit: int) -> str:
    """The sha256 of the regular file ``path`` of at most ``limit`` bytes, read with the guards of every document
    (documents.read_regular_file: a FIFO, a device or a larger file is a SettingsError, never read whole)."""
    return hashlib.sha256(read_regular_file(path, limit=limit, error=SettingsError)).hexdigest()


def closures_file(robot) -> str | None:
    """The closure file a loaded robot uses when none is given: the one found beside its URDF."""
    if not robot.closures or robot.path is None:
        return None
    found = _default_closures(Path(robot.path))
    return None if found is None else str(found)


# --- columns ------------------------------------------------------------------------------------------

def flatten(name: str, value: Any) -> dict[str, Any]:
    """``name``'s value as typed columns (module docstring)."""
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k in sorted(value, key=str):
            out.update(flatten(f"{name}.{k}", value[k]))
        return out
    if isinstance(value, (list, tuple)):
        if all(isinstance(v, str) for v in value):
            return {name: ",".join(value)}
        if len(value) == 3 and all(_is_number(v) for v in value):
            return {f"{name}.{a}": float(v) for a, v in zip("xyz", value)}
        out = {}
        for i, v in enumerate(value):
            out.update(flatten(f"{name}.{i}", v))
        return out
    if _is_number(value):
        return {name: float(value) if isinstance(value, float) else int(value)}
    return {name: value if value is None or isinstance(value, (bool, str)) else str(value)}


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _varied_columns(entry: TrajectoryEntry, point: Mapping[str, Any]) -> dict[str, Any]:
    """The columns of the entry's ``vary`` fields at one point of its grid."""
    out: dict[str, Any] = {}
    for key, _ in entry.vary:
        name = f"trajectory_{key}" if key in _RESERVED else key
        out.update(flatten(name, point[key]))
    return out


# --- robots ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _LoadedRobot:
    entry: RobotEntry
    sha256: str
    closures_sha256: str | None
    is_paper: bool
    joint_names: tuple[str, ...]
    joint_kinds: tuple[str, ...]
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
    return _LoadedRobot(entry=entry, sha256=robot.sha256,
                        closures_sha256=None if closures_path is None else _file_sha(closures_path,
                                                                                     limit=MAX_DOCUMENT_BYTES),
                        is_paper=robot.name in PAPER_ROBOTS, joint_names=tuple(jmap.names),
                        joint_kinds=tuple(j.kind for j in jmap.joints),
                        joint_limits=tuple((j.lower, j.upper) for j in jmap.joints),
                        links=massive_links(Path(robot.path).read_bytes()))


# --- trajectories --------------------------------------------------------------------------------------

def _trajectories_for(entry: TrajectoryEntry, robot: _LoadedRobot, *, allow_limits: bool
                      ) -> list[tuple[TrajectoryTask, dict[str, Any]]]:
    """(the trajectory to build, table parameters) for every trajectory of the entry on this robot."""
    out = []
    for point in grid_points(entry):
        kind = point.get("kind")
        varied = _varied_columns(entry, point)
        if kind == "random-fourier":
            for task, params in _random_fourier(point, robot, where=_where("trajectories", entry.index),
                                                base_dir=entry.base_dir, allow_limits=allow_limits):
                out.append((task, {**params, **varied}))
            continue
        spec = dict(point)
        fv = None
        if kind in PAPER_KINDS:  # the paper's FV unless the entry gives one (recorded either way)
            fv = float(spec.pop("fv")) if "fv" in spec else float(PAPER.fv)
        params = {"trajectory": str(spec.get("name", kind)), "trajectory_kind": str(kind),
                  "fv": fv, "duration": _maybe_float(spec.get("duration")),
                  "samples": spec.get("samples") if isinstance(spec.get("samples"), int) else None,
                  "base_frequency": _maybe_float(spec.get("base_frequency")),
                  "trajectory_seed": None, "trajectory_draw": None, **varied}
        out.append((TrajectoryTask(spec=spec, fv=fv, base_dir=entry.base_dir), params))
    return out


def _maybe_float(x: Any) -> float | None:
    return float(x) if _is_number(x) else None


def _random_fourier(point: Mapping[str, Any], robot: _LoadedRobot, *, where: str, base_dir: str | None,
                    allow_limits: bool) -> list[tuple[TrajectoryTask, dict[str, Any]]]:
    """``count`` draws of a finite Fourier series (docs/sweep-spec.md, "random-fourier").

    Joint j of amplitude A_j (rad or m) and H harmonics, base angular frequency w = 2*pi*base_frequency:
    for draw d, ``numpy.random.default_rng([seed, d])`` gives, joint by joint in Pinocchio's order (the
    excluded joints skipped) and harmonic by harmonic, the position coefficients alpha_jl then beta_jl
    uniform in [-A_j/(sqrt(2) H), A_j/(sqrt(2) H)]; the spec's velocity coefficients are a_jl = alpha_jl*w*l,
    b_jl = beta_jl*w*l, so |q_j(t) - offset_j| <= sum_l |(alpha_jl, beta_jl)| <= A_j at every t.
    """
    f = _random_fourier_fields(point, where=where)
    names = robot.joint_names
    label = robot.entry.label
    for x in f["exclude"]:
        if x not in names:
            raise SettingsError(f"{where}.exclude: {label} has no joint {x!r} (joints: {', '.join(names)})",
                                field="trajectories")
    amp = f["amplitude"]
    unknown = sorted(set(amp.joints) - set(names))
    if unknown:
        raise SettingsError(f"{where}.amplitude.joints: {label} has no joint {unknown[0]!r}", field="trajectories")
    offset_doc = point.get("offset") or {}
    unknown = sorted(set(offset_doc) - set(names))
    if unknown:
        raise SettingsError(f"{where}.offset: {label} has no joint {unknown[0]!r}", field="trajectories")
    offset: dict[str, float] = {}
    amplitude: dict[str, float] = {}
    for name, kind, (lo, hi) in zip(names, robot.joint_kinds, robot.joint_limits):
        if name in offset_doc:
            offset[name] = _number(offset_doc[name], where=f"{where}.offset.{name}")
        else:
            offset[name] = 0.5 * (lo + hi) if lo is not None and hi is not None else 0.0
        if name in f["exclude"]:
            continue
        a = amp.of(name, kind)
        unit = "m" if kind == "prismatic" else "rad"
        if a is None:
            raise SettingsError(f"{where}.amplitude: {label}'s joint {name!r} is {kind} ({unit}) and has no "
                                f"amplitude: give amplitude: {{{'prismatic' if kind == 'prismatic' else 'revolute'}: "
                                f"...}} ({unit}), a per-joint value (amplitude.joints), or exclude it",
                                field="trajectories")
        if lo is not None and hi is not None and not allow_limits and (offset[name] - a < lo - 1e-12
                                                                       or offset[name] + a > hi + 1e-12):
            raise SettingsError(f"{where}: {label}'s joint {name!r} may leave its URDF limits [{lo:.6g}, {hi:.6g}] "
                                f"{unit}: offset {offset[name]:.6g} +- amplitude {a:.6g} {unit}; give a smaller "
                                "amplitude (amplitude.joints), exclude the joint, or set allow_limits: true in the "
                                "sweep spec", field="trajectories")
        amplitude[name] = a
    h = f["harmonics"]
    w = 2.0 * math.pi * f["base_frequency"]
    scale = w * np.arange(1, h + 1)
    out = []
    for d in range(f["count"]):
        rng = np.random.default_rng([f["seed"], d])
        a_doc: dict[str, list[float]] = {}
        b_doc: dict[str, list[float]] = {}
        for name in names:
            if name not in amplitude:
                continue
            bound = amplitude[name] / (math.sqrt(2.0) * h)
            draws = rng.uniform(-bound, bound, size=(h, 2))
            a_doc[name] = [float(x) for x in draws[:, 0] * scale]
            b_doc[name] = [float(x) for x in draws[:, 1] * scale]
        spec = {"kind": "fourier", "name": str(point.get("name", "random-fourier")), "duration": f["duration"],
                "samples": f["samples"], "base_frequency": f["base_frequency"], "offset": offset,
                "a": a_doc, "b": b_doc}
        for key in ("samplings", "load"):
            if key in point:
                spec[key] = point[key]
        params = {"trajectory": spec["name"], "trajectory_kind": "random-fourier", "fv": None,
                  "duration": f["duration"], "samples": f["samples"], "base_frequency": f["base_frequency"],
                  "trajectory_seed": f["seed"], "trajectory_draw": d}
        out.append((TrajectoryTask(spec=spec, fv=None, base_dir=base_dir), params))
    return out


def _trajectory_identity(traj: TrajectoryTask) -> dict[str, Any]:
    """The trajectory part of a case key: the spec and, for a CSV, the data file's sha256 (not its path)."""
    spec = dict(traj.spec)
    out: dict[str, Any] = {"spec": spec, "fv": traj.fv}
    if spec.get("kind") == "csv" and isinstance(spec.get("path"), str) and traj.base_dir is not None:
        path = Path(traj.base_dir) / spec["path"]
        out["csv_sha256"] = _file_sha(path, limit=CSV_MAX_BYTES) if path.is_file() else None
    return out


# --- perturbations --------------------------------------------------------------------------------------

def _perturbations_for(p: PerturbationEntry, robot: _LoadedRobot, *, index: int
                       ) -> list[tuple[Factors | None, dict[str, Any]]]:
    """(the links' changes or None, table parameters) per case."""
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
    if p.kind == "scale":
        return _scale_cases(p, links, base)
    return _random_cases(p, links, base, where=where)


def _scale_cases(p: PerturbationEntry, links: Sequence[str], base: Mapping[str, Any]
                 ) -> list[tuple[Factors, dict[str, Any]]]:
    """The grid of a ``scale`` entry: mass x inertia (a factor, ``mass``, or per-axis factors) x com shift."""
    if p.inertia == "mass":
        inertias: list[Any] = [None]
    elif isinstance(p.inertia, Mapping):
        inertias = [dict(zip(AXES, combo)) for combo in itertools.product(*(p.inertia[a] for a in AXES))]
    else:
        inertias = list(p.inertia)
    shifts: list[Any] = [None] if p.com is None else list(p.com)
    out = []
    for fm, fi, shift in itertools.product(p.mass, inertias, shifts):
        axes = fi if isinstance(fi, Mapping) else None
        gi = fm if fi is None else (1.0 if axes is not None else fi)
        factors = Factors(mass={x: fm for x in links}, inertia={x: gi for x in links},
                          inertia_axes={} if axes is None else {x: tuple(axes[a] for a in AXES) for x in links},
                          com={} if shift is None else {x: tuple(shift) for x in links})
        params = {**base, "mass_scale": fm, "inertia_scale": gi, **_link_columns(factors)}
        if axes is not None:
            params.update(flatten("inertia_axes", axes))
        if shift is not None:
            params.update(flatten("com_shift", list(shift)))
        out.append((factors, params))
    return out


def _random_cases(p: PerturbationEntry, links: Sequence[str], base: Mapping[str, Any], *, where: str
                  ) -> list[tuple[Factors, dict[str, Any]]]:
    rng = np.random.default_rng(p.seed)
    out = []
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
    out: dict[str, float] = {}
    for what, table in (("mass", factors.mass), ("inertia", factors.inertia)):
        for link, f in table.items():
            out[f"{what}_scale.{link}"] = f
    return out


# --- settings ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Setting:
    """One point of the settings grid for one robot."""

    cg: int
    rt: float | None
    gravity: tuple[float, float, float] | None  # given (cg applied), else None
    g: float | None  # the magnitude, when the spec gives ``g``
    servo: Servo | None
    derivatives: str | None


def _settings_for(spec: SweepSpec, robot: _LoadedRobot, traj: TrajectoryTask) -> list[_Setting]:
    """The settings grid of one robot and trajectory: cg x rt (paper arms) x gravity or g x servo x
    derivatives (CSV trajectories only: the others have exact derivatives)."""
    rts = tuple(float(PAPER.rt) if v is None else float(v) for v in spec.rt) if robot.is_paper else (None,)
    down = (0.0, -1.0, 0.0) if robot.is_paper else (0.0, 0.0, -1.0)  # the robot's own gravity direction
    if spec.gravity is not None:
        gravities: list[tuple[Any, float | None]] = [(vec, None) for vec in spec.gravity]
    elif spec.g is not None:
        gravities = [(tuple(x * g for x in down), g) for g in spec.g]
    else:
        gravities = [(None, None)]
    servos: Sequence[Servo | None] = spec.servo if spec.servo is not None else (None,)
    derivs = spec.derivatives if traj.spec.get("kind") == "csv" else (None,)
    out = []
    for cg, rt, (vec, g), servo, der in itertools.product(spec.cg, rts, gravities, servos, derivs):
        gravity = None if vec is None else tuple(float(x) if cg else 0.0 for x in vec)
        out.append(_Setting(cg=cg, rt=rt, gravity=gravity, g=g, servo=servo, derivatives=der))
    return out


def _effective_gravity(s: _Setting, robot: _LoadedRobot) -> tuple[float, float, float]:
    if s.gravity is not None:
        return s.gravity
    if robot.is_paper:
        return (0.0, -PAPER.g * s.cg, 0.0)
    return (0.0, 0.0, -9.81 * s.cg)


def _setting_columns(s: _Setting, robot: _LoadedRobot) -> dict[str, Any]:
    servo = s.servo if s.servo is not None else Servo()
    gravity = _effective_gravity(s, robot)
    return {"cg": s.cg, "rt": s.rt, "g": s.g, **flatten("gravity", list(gravity)),
            "servo.omega_n": float(servo.omega_n), "servo.zeta": float(servo.zeta),
            "servo.feedforward": bool(servo.feedforward), "derivatives": s.derivatives}


# --- expansion ------------------------------------------------------------------------------------------

def expand(spec: SweepSpec) -> list[Case]:
    """Every case of the sweep, in a fixed order (module docstring).

    Loads each robot once (to know its joints and links; a bad robot is a SettingsError).

    Raises:
        SettingsError: a robot that does not load, a perturbation that names no link of a robot, a
            random factor <= 0, a random-fourier amplitude missing or beyond a joint's limits, two cases
            that are the same.
    """
    versions = code_versions()
    robots = [_load(r) for r in spec.robots]
    cases: list[Case] = []
    seen: dict[str, int] = {}
    for robot in robots:
        asked_m = robot.entry.methods if robot.entry.methods is not None else spec.methods
        asked_r = robot.entry.references if robot.entry.references is not None else spec.references
        methods, references = runnable(asked_m, asked_r)
        ref = RobotRef(label=robot.entry.label, arg=robot.entry.arg, model=robot.entry.model,
                       closures=robot.entry.closures, sha256=robot.sha256)
        for entry in spec.trajectories:
            if entry.robots is not None and robot.entry.label not in entry.robots:
                continue
            trajs = _trajectories_for(entry, robot, allow_limits=spec.allow_limits)
            for pi, p in enumerate(spec.perturbations):
                perts = _perturbations_for(p, robot, index=pi)
                for (traj, tparams), (factors, pparams) in itertools.product(trajs, perts):
                    for s in _settings_for(spec, robot, traj):
                        what = {
                            "schema": CASE_KEY_SCHEMA,
                            "robot": {"label": robot.entry.label, "model": robot.entry.model,
                                      "sha256": robot.sha256, "closures_sha256": robot.closures_sha256},
                            "trajectory": _trajectory_identity(traj),
                            "perturbation": None if factors is None else factors.to_dict(),
                            "settings": {"cg": s.cg, "rt": s.rt, "gravity": None if s.gravity is None
                                         else list(s.gravity),
                                         "servo": None if s.servo is None else dataclasses.asdict(s.servo)},
                            "methods": None if asked_m is None else list(asked_m),
                            "references": None if asked_r is None else list(asked_r),
                            "derivatives": s.derivatives, "allow_limits": spec.allow_limits,
                        }
                        key = digest(what)
                        if key in seen:
                            raise SettingsError(f"sweep spec: cases {seen[key]} and {len(cases)} are the same "
                                                "case (a value listed twice?)", field="trajectories")
                        seen[key] = len(cases)
                        cid = digest({"key": key, "code": versions, "methods": list(methods),
                                      "references": list(references)})
                        params = {"robot": robot.entry.label, "model": robot.entry.model if robot.is_paper else "",
                                  **tparams, **pparams, **_setting_columns(s, robot)}
                        cases.append(Case(index=len(cases), id=cid, key=key, params=params, robot=ref,
                                          trajectory=traj, perturbation=factors, cg=s.cg, rt=s.rt,
                                          gravity=s.gravity, servo=s.servo, methods=methods, references=references,
                                          derivatives=s.derivatives, allow_limits=spec.allow_limits,
                                          versions=versions,
                                          command=("sweep", spec.source or "SPEC", "--case", key)))
    if not cases:
        raise SettingsError("sweep spec: no case (every trajectory is restricted to other robots)", field="robots")
    return cases


#: The parameter columns every table has, in this order (then the others, sorted).
PARAM_ORDER = ("robot", "model", "trajectory", "trajectory_kind", "fv", "duration", "samples", "base_frequency",
               "trajectory_seed", "trajectory_draw", "perturbation", "perturbation_kind", "perturbation_seed",
               "perturbation_draw", "mass_scale", "inertia_scale", "cg", "rt", "g", "gravity.x", "gravity.y",
               "gravity.z", "servo.omega_n", "servo.zeta", "servo.feedforward", "derivatives")


def param_columns(cases: Sequence[Case]) -> list[str]:
    """The parameter names of the cases: :data:`PARAM_ORDER`, then every other one (sorted)."""
    extra = sorted({k for c in cases for k in c.params if k not in PARAM_ORDER})
    return list(PARAM_ORDER) + extra
