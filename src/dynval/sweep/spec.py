"""Sweep specs: many robots x trajectories x parameter perturbations x settings -> cases.

A sweep spec is a YAML or JSON file (or a dict from Python): robots, trajectories, perturbations
and settings whose grid gives the cases. Its fields, their units and its rules (random draws, the
perturbed URDF) are documented in the repository's ``docs/sweep-spec.md``; :func:`parse_sweep` turns
it into a typed :class:`SweepSpec` and every bad field is a :class:`~dynval.errors.SettingsError`
naming it. :mod:`dynval.sweep.case` expands a spec into its cases.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..documents import check_name_length, read_document
from ..errors import DynvalError, SettingsError
from ..limits import (HARMONICS, MAX_FORCE, MAX_GRAVITY, MAX_TIME, SAMPLES, SWEEP_CASES, beyond, check_magnitude,
                      grid_size)
from ..methods import METHODS
from ..paper.case import PAPER
from ..references import REFERENCES
from ..robots import EXAMPLE_ROBOTS, PAPER_ROBOTS
from ..settings import Servo
from ..trajectories.spec import NAMED as PAPER_TRAJECTORIES
from ..trajectories.joints import shown_value
from ..trajectories.spec import SPEC_SUFFIXES, parse_spec

SCHEMA = "dynval.sweep/2"
TOP_FIELDS = ("name", "robots", "trajectories", "perturbations", "settings", "methods", "references",
              "derivatives", "allow_limits", "reports")
SETTINGS_FIELDS = ("cg", "rt", "gravity", "g", "servo")
DERIVATIVES = ("central", "spline", "paper-fd")
AXES = ("xx", "yy", "zz")
PAPER_KINDS = ("paper-path", "paper-speed-law")
RANDOM_FOURIER_FIELDS = ("kind", "name", "seed", "count", "harmonics", "amplitude", "base_frequency", "duration",
                         "samples", "offset", "exclude", "samplings", "load")
AMPLITUDE_FIELDS = ("revolute", "prismatic", "joints")
#: Largest velocity factor FV of the paper's path (1/s): samples at least a microsecond apart.
MAX_FV = 1e6
#: Largest scale factor of a perturbation (and parameter of its distributions, sigma of a lognormal aside).
MAX_FACTOR = 1e6
#: Largest sigma of a lognormal perturbation: its draws reach e^(6 sigma) ~ 1e26; e^(6 * 1e3) overflowed.
MAX_LOG_SIGMA = 10.0
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "lognormal": ("median", "sigma")}


# --- small typed checks -----------------------------------------------------------------------------

def _where(*parts: Any) -> str:
    return "sweep spec: " + "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else str(p))
                                    for i, p in enumerate(parts))


def _number(value: Any, *, where: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SettingsError(f"{where} must be a number, got {shown_value(value)}", field=where)
    try:
        x = float(value)
    except OverflowError:  # a whole number beyond float64 (JSON/YAML read 1 and 400 zeros as a Python int)
        raise SettingsError(f"{where} must be a finite number, got {shown_value(value)}", field=where) from None
    if not math.isfinite(x):
        raise SettingsError(f"{where} must be a finite number, got {shown_value(value)}", field=where)
    if positive and x <= 0:
        raise SettingsError(f"{where} must be positive, got {shown_value(value)}", field=where)
    return x


def _count(value: Any, *, where: str, least: int = 1, field: str | None = None) -> int:
    """A whole number >= ``least`` (booleans are not numbers); the error's ``field`` defaults to ``where``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise SettingsError(f"{where} must be a whole number >= {least}, got {value!r}",
                            field=where if field is None else field)
    return int(value)


def _flag(value: Any, *, where: str, field: str) -> bool:
    if not isinstance(value, bool):
        raise SettingsError(f"{where} must be true or false, got {value!r}", field=field)
    return value


def _mapping(value: Any, *, where: str, allowed: Sequence[str]) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise SettingsError(f"{where} must be a mapping, got {type(value).__name__}", field=where)
    for key in value:
        if key not in allowed:
            raise SettingsError(f"{where}: unknown field {key!r} (allowed: {', '.join(allowed)})", field=where)
    return value


def _list(value: Any, *, where: str, allow_scalar: bool = False) -> list[Any]:
    if isinstance(value, (list, tuple)):
        if not value:
            raise SettingsError(f"{where} must not be empty", field=where)
        return list(value)
    if allow_scalar:
        return [value]
    raise SettingsError(f"{where} must be a list, got {type(value).__name__}", field=where)


def values_field(value: Any, *, where: str) -> tuple[Any, ...]:
    """A ``vary`` value: a list, a single value, or ``{from, to, num}`` (num evenly spaced values)."""
    if isinstance(value, Mapping):
        _mapping(value, where=where, allowed=("from", "to", "num"))
        for key in ("from", "to", "num"):
            if key not in value:
                raise SettingsError(f"{where}: a range needs from, to and num (missing {key!r})", field=where)
        lo = _number(value["from"], where=f"{where}.from")
        hi = _number(value["to"], where=f"{where}.to")
        num = SWEEP_CASES.check(_count(value["num"], where=f"{where}.num"), what=f"{where}.num", field=where)
        if num == 1:
            return (lo,)
        if math.isfinite(hi - lo):
            return tuple(lo + (hi - lo) * i / (num - 1) for i in range(num))
        # from and to more than the largest float apart: the same points, without the overflowing difference
        return tuple(lo * (1 - i / (num - 1)) + hi * (i / (num - 1)) for i in range(num))
    out = _list(value, where=where, allow_scalar=True)
    if len({json.dumps(v, sort_keys=True) for v in out}) != len(out):
        raise SettingsError(f"{where} lists a value twice", field=where)
    return tuple(out)


# --- the typed spec ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RobotEntry:
    """A robot of the sweep: ``label`` as written in the spec, ``arg`` what :func:`load_robot` gets
    (a name, or the file's absolute path on this machine), ``model`` (paper arms), ``closures``."""

    label: str
    arg: str
    model: str = "literal"
    closures: str | None = None
    methods: tuple[str, ...] | None = None  # this robot's own lists (None: the spec's)
    references: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Distribution:
    """A distribution of scale factors (dimensionless, > 0)."""

    kind: str
    a: float
    b: float

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, size=n)
        if self.kind == "normal":
            return rng.normal(self.a, self.b, size=n)
        return float(self.a) * np.exp(rng.normal(0.0, self.b, size=n))  # lognormal: median a, sigma b

    def describe(self) -> dict[str, Any]:
        names = DISTRIBUTIONS[self.kind]
        return {"distribution": self.kind, names[0]: self.a, names[1]: self.b}


@dataclass(frozen=True)
class PerturbationEntry:
    """One entry of ``perturbations`` (module docstring).

    ``mass``/``inertia``: for ``scale`` a tuple of factors; for ``random`` a :class:`Distribution`;
    ``inertia`` may be the string ``"mass"`` (the mass factor) or, for ``scale``, per-axis factors
    ``{"xx": (...), "yy": (...), "zz": (...)}`` of ixx, iyy, izz. ``com``: shifts of the centre of
    mass (m, the link's inertial frame; ``scale`` only). ``links``: restrict to these links.
    """

    kind: str
    name: str
    mass: Any = (1.0,)
    inertia: Any = (1.0,)
    seed: int | None = None
    count: int = 1
    links: tuple[str, ...] | None = None
    com: tuple[tuple[float, float, float], ...] | None = None


@dataclass(frozen=True)
class TrajectoryEntry:
    """One entry of ``trajectories``: a spec template (a dict as in docs/trajectory-spec.md, or a
    ``random-fourier`` generator), the folder relative paths in it are relative to, and its grid."""

    index: int
    template: Mapping[str, Any]
    base_dir: str | None
    vary: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    robots: tuple[str, ...] | None = None
    label: str = ""


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep spec (module docstring)."""

    name: str
    robots: tuple[RobotEntry, ...]
    trajectories: tuple[TrajectoryEntry, ...]
    perturbations: tuple[PerturbationEntry, ...]
    cg: tuple[int, ...] = (1,)
    rt: tuple[float | None, ...] = (None,)
    gravity: tuple[tuple[float, float, float], ...] | None = None  # vectors (m/s^2, world axes)
    g: tuple[float, ...] | None = None  # magnitudes (m/s^2) along the robot's own gravity direction
    servo: tuple[Servo, ...] | None = None
    methods: tuple[str, ...] | None = None
    references: tuple[str, ...] | None = None
    derivatives: tuple[str | None, ...] = (None,)
    allow_limits: bool = False
    worst: int = 3
    figures: bool = False
    max_figures: int = 16
    base_dir: str | None = None
    document: Mapping[str, Any] = field(default_factory=dict)
    source: str | None = None  # the spec file, relative to the working directory (else its name)


# --- parsing -----------------------------------------------------------------------------------------

def load_sweep(path: str | os.PathLike[str]) -> SweepSpec:
    """Read a sweep spec file (``.yaml``, ``.yml``, ``.json``).

    Raises:
        SettingsError: unreadable, not JSON/YAML, or any bad field (named).
    """
    path = Path(path)
    doc = read_document(path, error=SettingsError, what="a sweep spec")
    spec = parse_sweep(doc, base_dir=path.resolve().parent, default_name=path.stem)
    try:
        source = path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        source = path.name
    return dataclasses.replace(spec, source=source)


def parse_sweep(doc: Any, *, base_dir: str | os.PathLike[str] | None = None, default_name: str = "sweep") -> SweepSpec:
    """A sweep spec document (a dict as read from YAML/JSON) -> :class:`SweepSpec`.

    Relative file names in it are relative to ``base_dir`` (default: the working directory).

    Raises:
        SettingsError: naming the bad field.
    """
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    doc = _mapping(doc, where="sweep spec", allowed=TOP_FIELDS)
    for key in ("robots", "trajectories"):
        if key not in doc:
            raise SettingsError(f"sweep spec: field {key!r} is missing", field=key)
    name = doc.get("name", default_name)
    if not isinstance(name, str) or not name.strip() or any(c in name for c in "\n\r"):
        raise SettingsError(f"sweep spec: name must be a one-line string, got {name!r}", field="name")
    robots = tuple(_robot_entry(v, i, base) for i, v in enumerate(_list(doc["robots"], where=_where("robots"))))
    labels = [r.label for r in robots]
    if len(set((r.label, r.model) for r in robots)) != len(robots):
        raise SettingsError("sweep spec: robots lists the same robot twice", field="robots")
    trajectories = tuple(_trajectory_entry(v, i, base, labels)
                         for i, v in enumerate(_list(doc["trajectories"], where=_where("trajectories"))))
    perts = doc.get("perturbations", [{"kind": "none"}])
    perturbations = tuple(_perturbation_entry(v, i) for i, v in enumerate(_list(perts, where=_where("perturbations"))))
    if len({p.name for p in perturbations}) != len(perturbations):
        raise SettingsError("sweep spec: two perturbations have the same name (give each a 'name')",
                            field="perturbations")
    settings = _mapping(doc.get("settings", {}), where=_where("settings"), allowed=SETTINGS_FIELDS)
    cg = tuple(_cg(v, i) for i, v in enumerate(values_field(settings.get("cg", [1]), where=_where("settings", "cg"))))
    rt_values = settings.get("rt")
    rt: tuple[float | None, ...] = (None,) if rt_values is None else tuple(
        _number(v, where=_where("settings", "rt", i)) for i, v in
        enumerate(values_field(rt_values, where=_where("settings", "rt"))))
    for i, value in enumerate(rt):
        if value is not None:
            check_magnitude([value], limit=MAX_FORCE, what=_where("settings", "rt", i), unit="N", field="settings.rt")
    gravity, g = _gravity(settings)
    servo = _servo(settings.get("servo"))
    methods = _ids(doc.get("methods"), "methods")
    references = _ids(doc.get("references"), "references")
    derivatives = (None,) if doc.get("derivatives") is None else values_field(doc["derivatives"],
                                                                             where=_where("derivatives"))
    for d in derivatives:
        if d is not None and d not in DERIVATIVES:
            raise SettingsError(f"sweep spec: derivatives must be {', '.join(DERIVATIVES)} (or a list of them), "
                                f"got {d!r}", field="derivatives")
    allow_limits = _flag(doc.get("allow_limits", False), where=_where("allow_limits"), field="allow_limits")
    reports = _mapping(doc.get("reports", {}), where=_where("reports"), allowed=("worst", "figures", "max_figures"))
    worst = _count(reports.get("worst", 3), where=_where("reports", "worst"), least=0, field="reports.worst")
    figures = _flag(reports.get("figures", False), where=_where("reports", "figures"), field="reports.figures")
    max_figures = _count(reports.get("max_figures", 16), where=_where("reports", "max_figures"), least=0,
                         field="reports.max_figures")
    spec = SweepSpec(name=name.strip(), robots=robots, trajectories=trajectories, perturbations=perturbations,
                     cg=cg, rt=rt, gravity=gravity, g=g, servo=servo, methods=methods, references=references,
                     derivatives=tuple(derivatives),
                     allow_limits=allow_limits, worst=int(worst), figures=figures, max_figures=int(max_figures),
                     base_dir=str(base),
                     document=json.loads(json.dumps(doc, default=str)))
    SWEEP_CASES.check(case_count(spec), what="sweep spec", field="trajectories")
    for entry in trajectories:  # once the count is known to be within the limit: ~50 us per grid point
        _check_points(entry)
    return spec


def _vector3(value: Any, *, where: str, field: str) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise SettingsError(f"{where} must be three numbers [x, y, z], got {value!r}", field=field)
    x, y, z = (_number(v, where=where) for v in value)
    return (x, y, z)


def _vectors(value: Any, *, where: str, field: str) -> tuple[tuple[float, float, float], ...]:
    """One vector ``[x, y, z]`` or a list of them -> a tuple of 3-tuples (each listed once)."""
    if isinstance(value, (list, tuple)) and value and not isinstance(value[0], (list, tuple)):
        value = [value]
    out = tuple(_vector3(v, where=f"{where}[{i}]", field=field) for i, v in enumerate(_list(value, where=where)))
    if len(set(out)) != len(out):
        raise SettingsError(f"{where} lists a vector twice", field=field)
    return out


def _gravity(settings: Mapping[str, Any]) -> tuple[tuple[tuple[float, float, float], ...] | None,
                                                    tuple[float, ...] | None]:
    """``settings.gravity`` (vectors, m/s^2) or ``settings.g`` (magnitudes, m/s^2 >= 0), not both."""
    if "gravity" in settings and "g" in settings:
        raise SettingsError("sweep spec: settings give both gravity (vectors) and g (magnitudes): choose one",
                            field="settings.gravity")
    if "gravity" in settings:
        vectors = _vectors(settings["gravity"], where=_where("settings", "gravity"), field="settings.gravity")
        for i, vector in enumerate(vectors):  # as every study checks it, but before any case runs
            check_magnitude(vector, limit=MAX_GRAVITY, what=_where("settings", "gravity", i), unit="m/s^2",
                            field="settings.gravity")
        return vectors, None
    if "g" in settings:
        out = []
        for i, v in enumerate(values_field(settings["g"], where=_where("settings", "g"))):
            x = _number(v, where=_where("settings", "g", i))
            if x < 0:
                raise SettingsError(f"{_where('settings', 'g', i)} is a magnitude (m/s^2 >= 0), got {v!r}",
                                    field="settings.g")
            check_magnitude([x], limit=MAX_GRAVITY, what=_where("settings", "g", i), unit="m/s^2", field="settings.g")
            out.append(x)
        return None, tuple(out)
    return None, None


def _servo(value: Any) -> tuple[Servo, ...] | None:
    """``settings.servo``: ``{omega_n, zeta, feedforward}``, each a value or a list -> their grid of drives."""
    if value is None:
        return None
    where = _where("settings", "servo")
    value = _mapping(value, where=where, allowed=("omega_n", "zeta", "feedforward"))
    base = Servo()
    omega = values_field(value.get("omega_n", base.omega_n), where=f"{where}.omega_n")
    zeta = values_field(value.get("zeta", base.zeta), where=f"{where}.zeta")
    ff = values_field(value.get("feedforward", base.feedforward), where=f"{where}.feedforward")
    SWEEP_CASES.check(grid_size((len(omega), len(zeta), len(ff))), what=f"{where}: its grid", field="settings.servo")
    out = []
    for w, z, f in itertools.product(omega, zeta, ff):
        _flag(f, where=f"{where}.feedforward", field="settings.servo")
        try:
            out.append(Servo(omega_n=_number(w, where=f"{where}.omega_n"), zeta=_number(z, where=f"{where}.zeta"),
                             feedforward=f))
        except SettingsError as exc:
            raise SettingsError(f"{where}: {exc}", field="settings.servo") from None
    return tuple(out)


def case_count(spec: SweepSpec) -> int:
    """How many cases :func:`dynval.sweep.case.expand` builds from ``spec``, counted from its parts without
    building any (before any work): per robot, its trajectories (grid points times random draws, times the
    derivative schemes for a CSV) x perturbations (scale grids, random draws) x the settings grid (cg x gravity
    or g x servo) x rt (the paper's arms only). Exact, but for a robot given as a file with more than one rt:
    whether it is one of the paper's arms (its URDF's robot name) is known only once it is loaded, so its rt
    values are counted as a paper arm's (an upper bound)."""
    settings = len(spec.cg) * len(spec.gravity or spec.g or (None,)) * len(spec.servo or (None,))
    per_robot = sum(perturbation_cases(p) for p in spec.perturbations) * settings
    total = 0
    for robot in spec.robots:
        n = sum(trajectory_cases(e, derivatives=len(spec.derivatives)) for e in spec.trajectories
                if e.robots is None or robot.label in e.robots)
        paper = robot.label in PAPER_ROBOTS or robot.label not in EXAMPLE_ROBOTS  # a name, or a file (maybe)
        total += n * per_robot * (len(spec.rt) if paper else 1)
    return total


def trajectory_cases(entry: TrajectoryEntry, *, derivatives: int) -> int:
    """The trajectories one entry gives one robot: its grid points, each times its random-fourier ``count``
    (which cannot vary: :func:`_trajectory_entry`) or, for a CSV, times the ``derivatives`` schemes."""
    kind = entry.template.get("kind")
    points = grid_size(len(v) for _, v in entry.vary)
    if kind == "csv":
        return points * derivatives
    if kind != "random-fourier":
        return points
    count = entry.template.get("count", 1)
    # a count that is no whole number >= 1 is refused by check_template; here it counts as 1
    return points * (count if isinstance(count, int) and not isinstance(count, bool) and count >= 1 else 1)


def perturbation_cases(p: PerturbationEntry) -> int:
    """The cases one perturbation entry gives one robot: a ``scale`` entry's grid of mass x inertia (one factor,
    ``mass``, or the per-axis grid xx x yy x zz) x com shifts, as :func:`dynval.sweep.case._scale_cases`
    builds it; a ``random`` entry's ``count`` draws; 1 for ``none``."""
    if p.kind == "scale":
        if p.inertia == "mass":
            inertias = 1
        elif isinstance(p.inertia, Mapping):
            inertias = grid_size(len(p.inertia[a]) for a in AXES)
        else:
            inertias = len(p.inertia)
        return grid_size((len(p.mass), inertias, 1 if p.com is None else len(p.com)))
    return p.count if p.kind == "random" else 1


def _cg(value: Any, i: int) -> int:
    if isinstance(value, bool) or value not in (0, 1):
        raise SettingsError(f"{_where('settings', 'cg', i)} must be 0 or 1, got {value!r}", field="settings.cg")
    return int(value)


def _ids(value: Any, what: str, *, where: str = "sweep spec") -> tuple[str, ...] | None:
    if value is None:
        return None
    place = f"{where}.{what}"
    ids = _list(value, where=place, allow_scalar=True)
    registry = METHODS if what == "methods" else REFERENCES
    for i, x in enumerate(ids):
        if x not in registry:
            raise SettingsError(f"{place}[{i}]: unknown id {x!r} (choose from {', '.join(registry)})", field=what)
    if len(set(ids)) != len(ids):
        raise SettingsError(f"{place} lists an id twice", field=what)
    return tuple(str(x) for x in ids)


def _robot_entry(value: Any, i: int, base: Path) -> RobotEntry:
    where = _where("robots", i)
    if isinstance(value, str):
        value = {"robot": value}
    value = _mapping(value, where=where, allowed=("robot", "model", "closures", "methods", "references"))
    label = value.get("robot")
    if not isinstance(label, str) or not label.strip():
        raise SettingsError(f"{where}: 'robot' must be a robot name or a URDF file", field="robots")
    model = value.get("model", "literal")
    if model not in ("literal", "uniform"):
        raise SettingsError(f"{where}: model must be literal or uniform, got {model!r}", field="robots")
    known = set(PAPER_ROBOTS) | set(EXAMPLE_ROBOTS)
    arg = label
    if label not in known:
        path = (base / label) if not Path(label).is_absolute() else Path(label)
        check_name_length(path, error=SettingsError, what=f"{where}: robot", field="robots")
        if not path.is_file():
            odd = _not_regular(path)
            raise SettingsError(f"{where}: robot {label!r} is neither a known name nor a file (relative to the spec)"
                                + (f"; it {odd}" if odd else ""), field="robots")
        arg = str(path.resolve())
    closures = value.get("closures")
    if closures is not None:
        if not isinstance(closures, str):
            raise SettingsError(f"{where}: closures must be a file name", field="robots")
        cpath = base / closures
        check_name_length(cpath, error=SettingsError, what=f"{where}: closures file", field="robots")
        if not cpath.is_file():
            raise SettingsError(f"{where}: closures file {closures!r} {_not_regular(cpath) or 'does not exist'}",
                                field="robots")
        closures = str(cpath.resolve())
    return RobotEntry(label=label, arg=arg, model=model, closures=closures,
                      methods=_ids(value.get("methods"), "methods", where=where),
                      references=_ids(value.get("references"), "references", where=where))


def _not_regular(path: Path) -> str:
    """``"is a FIFO, not a regular file"`` (a folder, a device...) for a path that exists but is no regular file;
    else "" (missing, or a regular file)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return ""
    kind = "a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else \
        "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else "no file"
    return f"is {kind}, not a regular file"


def _trajectory_entry(value: Any, i: int, base: Path, robot_labels: Sequence[str]) -> TrajectoryEntry:
    """Entry ``i`` of ``trajectories`` (its grid's points are checked by :func:`_check_points`, once the
    sweep's case count is known to be within :data:`SWEEP_CASES`)."""
    where = _where("trajectories", i)
    entry_base = base
    label = ""
    if isinstance(value, str):
        label = value
        if value in PAPER_TRAJECTORIES:
            value = {"kind": value}
        else:
            path = base / value
            check_name_length(path, error=SettingsError, what=f"{where}: trajectory", field="trajectories")
            if not path.is_file():
                odd = _not_regular(path)
                raise SettingsError(f"{where}: {value!r} is neither a trajectory name nor a file (relative to the "
                                    "spec)" + (f"; it {odd}" if odd else ""), field="trajectories")
            value, entry_base = _read_trajectory_file(path, where)
    if not isinstance(value, Mapping):
        raise SettingsError(f"{where} must be a name, a file or a spec mapping", field="trajectories")
    template = dict(value)
    vary_doc = template.pop("vary", {})
    robots = template.pop("robots", None)
    if robots is not None:
        robots = tuple(str(r) for r in _list(robots, where=f"{where}.robots", allow_scalar=True))
        for r in robots:
            if r not in robot_labels:
                raise SettingsError(f"{where}.robots: {r!r} is not one of the sweep's robots", field="trajectories")
    kind = template.get("kind")
    if not isinstance(vary_doc, Mapping):
        raise SettingsError(f"{where}.vary must map fields to values", field="trajectories")
    vary = []
    for key in sorted(vary_doc):
        if key in ("kind", "vary", "robots"):
            raise SettingsError(f"{where}.vary: {key!r} cannot vary", field="trajectories")
        if key == "count" and kind == "random-fourier":  # the draws d = 0, 1, ... of a seed do not depend on it
            raise SettingsError(f"{where}.vary: 'count' cannot vary: draw d of a random-fourier count of 3 is draw d "
                                "of a count of 1 (rng([seed, d])), so every case would repeat; give the largest count",
                                field="trajectories")
        vary.append((str(key), values_field(vary_doc[key], where=f"{where}.vary.{key}")))
    entry = TrajectoryEntry(index=i, template=template, base_dir=str(entry_base), vary=tuple(vary), robots=robots,
                            label=label or str(template.get("name", kind)))
    SWEEP_CASES.check(grid_size(len(v) for _, v in entry.vary), what=f"{where}.vary: its grid", field="trajectories")
    count = template.get("count")
    if kind == "random-fourier" and isinstance(count, int) and not isinstance(count, bool):
        SWEEP_CASES.check(count, what=f"{where}.count", field="trajectories")  # named before the sweep's total
    return entry


def _check_points(entry: TrajectoryEntry) -> None:
    """Every point of the entry's grid must be a valid spec (robot-free checks) -> SettingsError naming it."""
    for point in grid_points(entry):
        check_template(point, kind=entry.template.get("kind"), where=_where("trajectories", entry.index),
                       base_dir=Path(entry.base_dir) if entry.base_dir is not None else Path.cwd())


def _read_trajectory_file(path: Path, where: str) -> tuple[dict[str, Any], Path]:
    if path.suffix.lower() == ".csv":
        return {"kind": "csv", "name": path.stem, "path": path.name}, path.resolve().parent
    if path.suffix.lower() not in SPEC_SUFFIXES:
        raise SettingsError(f"{where}: a trajectory file is .csv, .json, .yaml or .yml", field="trajectories")
    doc = read_document(path, error=SettingsError, what="a trajectory spec")
    if not isinstance(doc, Mapping):
        raise SettingsError(f"{where}: {path.name} is not a trajectory spec mapping", field="trajectories")
    return dict(doc), path.resolve().parent


def grid_points(entry: TrajectoryEntry) -> list[dict[str, Any]]:
    """The entry's template with each point of its ``vary`` grid filled in (sorted field names,
    values in the order written)."""
    if not entry.vary:
        return [dict(entry.template)]
    keys = [k for k, _ in entry.vary]
    return [{**entry.template, **dict(zip(keys, combo))} for combo in itertools.product(*(v for _, v in entry.vary))]


def check_template(point: Mapping[str, Any], *, kind: Any, where: str, base_dir: Path) -> None:
    """Check one trajectory spec (before any robot is known) -> SettingsError naming the entry."""
    spec = dict(point)
    if kind in PAPER_KINDS:
        if "fv" in spec:
            fv = _number(spec.pop("fv"), where=f"{where}.fv", positive=True)
            if fv > MAX_FV:
                raise SettingsError(f"{where}.fv: {beyond(fv, MAX_FV)} 1/s is beyond the {MAX_FV:g} 1/s dynval "
                                    "accepts (samples at least 1 microsecond apart)", field="trajectories")
            if PAPER.k_max / fv > MAX_TIME:  # the path's k_max intervals of 1/FV s each
                raise SettingsError(f"{where}.fv: {fv:g} 1/s makes the paper's path last "
                                    f"{beyond(PAPER.k_max / fv, MAX_TIME)} s, beyond the {MAX_TIME:g} s dynval "
                                    "accepts", field="trajectories")
    elif kind == "random-fourier":
        _random_fourier_fields(spec, where=where)
        return
    try:
        parse_spec(spec, base_dir=base_dir)
    except DynvalError as exc:
        raise SettingsError(f"{where}: {exc}", field="trajectories") from None


def _random_fourier_fields(spec: Mapping[str, Any], *, where: str) -> dict[str, Any]:
    _mapping(spec, where=where, allowed=RANDOM_FOURIER_FIELDS)
    out: dict[str, Any] = {}
    for key in ("seed", "count", "harmonics", "amplitude", "base_frequency", "duration", "samples"):
        if key not in spec:
            raise SettingsError(f"{where}: random-fourier needs {key!r}", field="trajectories")
    out["seed"] = _count(spec["seed"], where=f"{where}.seed", least=0, field="trajectories")
    out["count"] = SWEEP_CASES.check(_count(spec["count"], where=f"{where}.count"), what=f"{where}.count",
                                     field="trajectories")
    out["harmonics"] = HARMONICS.check(_count(spec["harmonics"], where=f"{where}.harmonics"),
                                       what=f"{where}.harmonics", field="trajectories")
    out["amplitude"] = _amplitude(spec["amplitude"], where=f"{where}.amplitude")
    exclude = spec.get("exclude", [])
    out["exclude"] = tuple(str(x) for x in (_list(exclude, where=f"{where}.exclude", allow_scalar=True)
                                           if exclude != [] else []))
    for key in ("base_frequency", "duration"):
        out[key] = _number(spec[key], where=f"{where}.{key}", positive=True)
    if out["duration"] > MAX_TIME:
        raise SettingsError(f"{where}.duration: {beyond(out['duration'], MAX_TIME)} s is beyond the {MAX_TIME:g} s "
                            "dynval accepts", field="trajectories")
    out["samples"] = SAMPLES.check(_count(spec["samples"], where=f"{where}.samples", least=3, field="trajectories"),
                                   what=f"{where}.samples", field="trajectories")
    offset = spec.get("offset")
    if offset is not None and not isinstance(offset, Mapping):
        raise SettingsError(f"{where}.offset must map joint names to numbers (rad or m)", field="trajectories")
    return out


@dataclass(frozen=True)
class Amplitude:
    """A random-fourier entry's amplitudes: the largest excursion of a joint from its offset, rad for
    revolute and continuous joints, m for prismatic ones (None: that kind of joint needs a per-joint value
    or must be excluded); ``joints`` per joint (rad or m by the joint's kind)."""

    revolute: float | None
    prismatic: float | None
    joints: Mapping[str, float] = field(default_factory=dict)

    def of(self, name: str, kind: str) -> float | None:
        """The amplitude of joint ``name`` of kind ``revolute``/``continuous``/``prismatic``."""
        if name in self.joints:
            return self.joints[name]
        return self.prismatic if kind == "prismatic" else self.revolute


def _amplitude(value: Any, *, where: str) -> Amplitude:
    """A number (revolute and continuous joints, rad) or ``{revolute: rad, prismatic: m, joints: {name: x}}``."""
    if not isinstance(value, Mapping):
        return Amplitude(revolute=_number(value, where=where, positive=True), prismatic=None)
    _mapping(value, where=where, allowed=AMPLITUDE_FIELDS)
    kinds = {k: None if value.get(k) is None else _number(value[k], where=f"{where}.{k}", positive=True)
             for k in ("revolute", "prismatic")}
    joints = value.get("joints", {})
    if not isinstance(joints, Mapping):
        raise SettingsError(f"{where}.joints must map joint names to amplitudes (rad or m)", field="trajectories")
    per = {str(k): _number(v, where=f"{where}.joints.{k}", positive=True) for k, v in joints.items()}
    return Amplitude(revolute=kinds["revolute"], prismatic=kinds["prismatic"], joints=per)


def _perturbation_entry(value: Any, i: int) -> PerturbationEntry:
    where = _where("perturbations", i)
    if not isinstance(value, Mapping):
        raise SettingsError(f"{where} must be a mapping with a 'kind' (none, scale, random)", field="perturbations")
    kind = value.get("kind")
    if kind == "none":
        _mapping(value, where=where, allowed=("kind", "name"))
        return PerturbationEntry(kind="none", name=str(value.get("name", "nominal")))
    links = value.get("links")
    if links is not None:
        links = tuple(str(x) for x in _list(links, where=f"{where}.links", allow_scalar=True))
    if kind == "scale":
        _mapping(value, where=where, allowed=("kind", "name", "mass", "inertia", "com", "links"))
        mass = _factors(value.get("mass", 1.0), where=f"{where}.mass")
        inertia_doc = value.get("inertia", 1.0)
        if inertia_doc == "mass":
            inertia: Any = "mass"
        elif isinstance(inertia_doc, Mapping):  # per axis: factors of ixx, iyy, izz
            _mapping(inertia_doc, where=f"{where}.inertia", allowed=AXES)
            inertia = {a: _factors(inertia_doc.get(a, 1.0), where=f"{where}.inertia.{a}") for a in AXES}
        else:
            inertia = _factors(inertia_doc, where=f"{where}.inertia")
        com = None if value.get("com") is None else _vectors(value["com"], where=f"{where}.com",
                                                              field="perturbations")
        entry = PerturbationEntry(kind="scale", name=str(value.get("name", f"scale-{i}")), mass=mass,
                                  inertia=inertia, links=links, com=com)
        SWEEP_CASES.check(perturbation_cases(entry), what=f"{where}: its grid", field="perturbations")
        return entry
    if kind == "random":
        _mapping(value, where=where, allowed=("kind", "name", "seed", "count", "mass", "inertia", "links"))
        seed = value.get("seed")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SettingsError(f"{where}.seed must be a whole number >= 0 (random draws need a seed), got {seed!r}",
                                field="perturbations")
        count = SWEEP_CASES.check(_count(value.get("count"), where=f"{where}.count"), what=f"{where}.count",
                                  field="perturbations")
        mass = _distribution(value.get("mass"), where=f"{where}.mass")
        inertia_doc = value.get("inertia")
        inertia = "mass" if inertia_doc == "mass" else _distribution(inertia_doc, where=f"{where}.inertia")
        if mass is None and inertia in (None, "mass"):
            raise SettingsError(f"{where}: a random perturbation needs a mass or an inertia distribution",
                                field="perturbations")
        return PerturbationEntry(kind="random", name=str(value.get("name", f"random-{i}")), mass=mass,
                                 inertia=inertia, seed=int(seed), count=count, links=links)
    raise SettingsError(f"{where}: unknown kind {kind!r} (choose none, scale, random)", field="perturbations")


def _factors(value: Any, *, where: str) -> tuple[float, ...]:
    out = tuple(_number(v, where=where, positive=True) for v in values_field(value, where=where))
    for x in out:
        _factor_in_range(x, where=where)
    return out


def _factor_in_range(x: float, *, where: str) -> None:
    if x > MAX_FACTOR:
        raise SettingsError(f"{where}: a scale factor of {beyond(x, MAX_FACTOR)} is beyond the {MAX_FACTOR:g} dynval "
                            "accepts (the perturbed URDF's numbers would leave their ranges or overflow)",
                            field="perturbations")


def _distribution(value: Any, *, where: str) -> Distribution | None:
    if value is None:
        return None
    if not isinstance(value, Mapping) or value.get("distribution") not in DISTRIBUTIONS:
        raise SettingsError(f"{where} must be {{distribution: {'|'.join(DISTRIBUTIONS)}, ...}}", field="perturbations")
    kind = value["distribution"]
    names = DISTRIBUTIONS[kind]
    _mapping(value, where=where, allowed=("distribution", *names))
    defaults = {"mean": 1.0, "median": 1.0}
    vals = []
    for n in names:
        if n not in value and n not in defaults:
            raise SettingsError(f"{where}: a {kind} distribution needs {n!r}", field="perturbations")
        vals.append(_number(value.get(n, defaults.get(n)), where=f"{where}.{n}"))
    a, b = vals
    if kind == "uniform" and not (0 < a < b):
        raise SettingsError(f"{where}: uniform needs 0 < low < high, got low = {a!r}, high = {b!r}",
                            field="perturbations")
    if kind == "normal" and not (b > 0 and a > 0):
        raise SettingsError(f"{where}: normal needs mean > 0 and std > 0", field="perturbations")
    if kind == "lognormal" and not (b > 0 and a > 0):
        raise SettingsError(f"{where}: lognormal needs median > 0 and sigma > 0", field="perturbations")
    for name, x in zip(names, (a, b)):
        if kind == "lognormal" and name == "sigma":
            if x > MAX_LOG_SIGMA:
                raise SettingsError(f"{where}.sigma: {beyond(x, MAX_LOG_SIGMA)} is beyond the {MAX_LOG_SIGMA:g} "
                                    "dynval accepts (factors spread over e^(+-6 sigma))", field="perturbations")
        else:
            _factor_in_range(x, where=f"{where}.{name}")
    return Distribution(kind, a, b)
