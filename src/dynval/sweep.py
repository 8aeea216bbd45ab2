"""Sweep specs: many robots x trajectories x parameter perturbations x settings -> cases.

A sweep spec is a YAML or JSON file (or a dict from Python) with these fields (only ``robots`` and
``trajectories`` are required)::

    name: paper-speeds                 # default: the file's stem
    robots:                            # names (paper-2r, ur5, ...) or URDF files relative to the spec
      - paper-2r
      - {robot: paper-2r, model: uniform}
      - {robot: arms/arm.urdf, closures: arms/arm.closures.yaml}
    trajectories:
      - paper-path                                      # a name, or a .json/.yaml/.csv file (relative)
      - {kind: quintic, name: reach, duration: 2, samples: 101, start: {...}, goal: {...}}   # inline
      - {kind: paper-path, vary: {fv: [25, 50, 100]}}   # the paper's path at several speeds FV (1/s)
      - {kind: quintic, ..., vary: {duration: {from: 1.0, to: 3.0, num: 5}}}   # a grid of spec fields
      - {kind: random-fourier, name: excite, seed: 7, count: 3, harmonics: 2, amplitude: 0.5,
         base_frequency: 0.2, duration: 5, samples: 201}                       # random excitations
    perturbations:                     # default: [{kind: none}]
      - {kind: none}                                    # the robot as loaded
      - {kind: scale, mass: [0.9, 1.0, 1.1], inertia: mass}   # every link by one factor per case
      - {kind: random, seed: 3, count: 4,                # one factor per link and case, drawn
         mass: {distribution: uniform, low: 0.9, high: 1.1},
         inertia: {distribution: normal, mean: 1.0, std: 0.05}}
    settings: {cg: [0, 1], rt: [0.0, 500.0]}           # a grid; rt (N) applies to the paper's arms only
    methods: [kinetostatics, method1]                  # default: every registered method
    references: [rnea, crba]                           # default: every registered reference
    derivatives: central                               # CSV trajectories only
    allow_limits: false
    reports: {worst: 3, figures: false, max_figures: 16}   # worst cases' report folders (figures in them
                                                           # or not); box plots in the summary at most

Trajectory entries. ``vary`` maps fields of the entry to a list of values or ``{from, to, num}``
(``num`` evenly spaced values, both ends included); the entry gives one trajectory per point of the
grid of its ``vary`` fields. The paper's trajectories (``paper-path``, ``paper-speed-law``) take
``fv`` (the paper's velocity factor FV, samples 1/FV s apart; default the paper's 50) as a field or in
``vary``. ``random-fourier`` draws ``count`` finite Fourier series (TRAJECTORY-SPEC.md): for draw d,
``numpy.random.default_rng([seed, d])`` gives, joint by joint in Pinocchio's order (a closed loop: its
actuated joints, the ones its trajectories give) and harmonic by harmonic, ``a_jl`` then ``b_jl`` uniform in [-amplitude, amplitude] (rad/s); ``offset`` (rad) defaults
to the middle of each joint's URDF limits (0 without limits). An entry may name the robots it applies
to with ``robots: [label, ...]`` (labels as written under ``robots``).

Perturbations scale, link by link, the ``<mass>`` and the ``<inertia>`` (all six entries, about the
centre of mass: a positive factor keeps it positive definite and within the triangle inequality) of
every URDF link that has mass (or those named in ``links``). ``inertia: mass`` uses the mass factor
(a body scaled as a whole). ``scale``: ``mass``/``inertia`` are a number or a list (one case per
value; two lists give their grid). ``random``: ``count`` draws; for robot R and draw d the factors
come from ``numpy.random.default_rng(seed)`` fresh for every robot, drawn draw by draw, masses of the
links in URDF order, then inertias. Distributions: ``uniform`` (``low``, ``high``), ``normal``
(``mean`` = 1, ``std``), ``lognormal`` (``median`` = 1, ``sigma``); a factor <= 0 is refused. The
perturbed robot is a rewritten URDF (see :mod:`dynval.sweep_case`), so the Pinocchio model and the
``lagrange`` reference (which reads the URDF again) see the same machine.

Cases. :func:`expand` gives the cases in a fixed order (robots, then trajectories, perturbations,
settings, as written); each case has a stable id: the first 16 hex digits of the sha256 of its
canonical JSON (the robot's file hash, the trajectory spec after generation, the perturbation's
factors, cg, rt, methods, references, and the versions of dynval, Pinocchio, NumPy and SciPy). The
same case in another spec (a sweep extended) has the same id, so a rerun reuses it. Every bad field
is a :class:`~dynval.errors.SettingsError` naming it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from .documents import read_document
from .errors import DynvalError, SettingsError

SCHEMA = "dynval.sweep/1"
TOP_FIELDS = ("name", "robots", "trajectories", "perturbations", "settings", "methods", "references",
              "derivatives", "allow_limits", "reports")
PAPER_KINDS = ("paper-path", "paper-speed-law")
RANDOM_FOURIER_FIELDS = ("kind", "name", "seed", "count", "harmonics", "amplitude", "base_frequency", "duration",
                         "samples", "offset", "samplings", "load")
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "lognormal": ("median", "sigma")}


# --- small typed checks -----------------------------------------------------------------------------

def _where(*parts: Any) -> str:
    return "sweep spec: " + "".join(f"[{p}]" if isinstance(p, int) else (f".{p}" if i else str(p))
                                    for i, p in enumerate(parts))


def _number(value: Any, *, where: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SettingsError(f"{where} must be a number, got {value!r}", field=where)
    x = float(value)
    if not math.isfinite(x):
        raise SettingsError(f"{where} must be finite, got {value!r}", field=where)
    if positive and x <= 0:
        raise SettingsError(f"{where} must be positive, got {value!r}", field=where)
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
        num = _count(value["num"], where=f"{where}.num")
        if num == 1:
            return (lo,)
        return tuple(lo + (hi - lo) * i / (num - 1) for i in range(num))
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


@dataclass(frozen=True)
class Distribution:
    """A distribution of scale factors (dimensionless, > 0)."""

    kind: str
    a: float
    b: float

    def draw(self, rng, n: int):
        import numpy as np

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
    ``inertia`` may be the string ``"mass"`` (the mass factor). ``links``: restrict to these links.
    """

    kind: str
    name: str
    mass: Any = (1.0,)
    inertia: Any = (1.0,)
    seed: int | None = None
    count: int = 1
    links: tuple[str, ...] | None = None


@dataclass(frozen=True)
class TrajectoryEntry:
    """One entry of ``trajectories``: a spec template (a dict as in TRAJECTORY-SPEC.md, or a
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
    methods: tuple[str, ...] | None = None
    references: tuple[str, ...] | None = None
    derivatives: str | None = None
    allow_limits: bool = False
    worst: int = 3
    figures: bool = False
    max_figures: int = 16
    base_dir: str | None = None
    document: Mapping[str, Any] = field(default_factory=dict)


# --- parsing -----------------------------------------------------------------------------------------

def load_sweep(path: str | os.PathLike[str]) -> SweepSpec:
    """Read a sweep spec file (``.yaml``, ``.yml``, ``.json``).

    Raises:
        SettingsError: unreadable, not JSON/YAML, or any bad field (named).
    """
    path = Path(path)
    doc = read_document(path, error=SettingsError, what="a sweep spec")
    return parse_sweep(doc, base_dir=path.resolve().parent, default_name=path.stem)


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
    settings = _mapping(doc.get("settings", {}), where=_where("settings"), allowed=("cg", "rt"))
    cg = tuple(_cg(v, i) for i, v in enumerate(values_field(settings.get("cg", [1]), where=_where("settings", "cg"))))
    rt_values = settings.get("rt")
    rt: tuple[float | None, ...] = (None,) if rt_values is None else tuple(
        _number(v, where=_where("settings", "rt", i)) for i, v in
        enumerate(values_field(rt_values, where=_where("settings", "rt"))))
    methods = _ids(doc.get("methods"), "methods")
    references = _ids(doc.get("references"), "references")
    derivatives = doc.get("derivatives")
    if derivatives is not None and derivatives not in ("central", "spline", "paper-fd"):
        raise SettingsError(f"sweep spec: derivatives must be central, spline or paper-fd, got {derivatives!r}",
                            field="derivatives")
    allow_limits = _flag(doc.get("allow_limits", False), where=_where("allow_limits"), field="allow_limits")
    reports = _mapping(doc.get("reports", {}), where=_where("reports"), allowed=("worst", "figures", "max_figures"))
    worst = _count(reports.get("worst", 3), where=_where("reports", "worst"), least=0, field="reports.worst")
    figures = _flag(reports.get("figures", False), where=_where("reports", "figures"), field="reports.figures")
    max_figures = _count(reports.get("max_figures", 16), where=_where("reports", "max_figures"), least=0,
                         field="reports.max_figures")
    return SweepSpec(name=name.strip(), robots=robots, trajectories=trajectories, perturbations=perturbations,
                     cg=cg, rt=rt, methods=methods, references=references, derivatives=derivatives,
                     allow_limits=allow_limits, worst=int(worst), figures=figures, max_figures=int(max_figures),
                     base_dir=str(base),
                     document=json.loads(json.dumps(doc, default=str)))


def _cg(value: Any, i: int) -> int:
    if isinstance(value, bool) or value not in (0, 1):
        raise SettingsError(f"{_where('settings', 'cg', i)} must be 0 or 1, got {value!r}", field="settings.cg")
    return int(value)


def _ids(value: Any, what: str) -> tuple[str, ...] | None:
    if value is None:
        return None
    ids = _list(value, where=_where(what), allow_scalar=True)
    if what == "methods":
        from .methods import METHODS as registry
    else:
        from .references import REFERENCES as registry
    for i, x in enumerate(ids):
        if x not in registry:
            raise SettingsError(f"{_where(what, i)}: unknown id {x!r} (choose from {', '.join(registry)})",
                                field=what)
    if len(set(ids)) != len(ids):
        raise SettingsError(f"{_where(what)} lists an id twice", field=what)
    return tuple(str(x) for x in ids)


def _robot_entry(value: Any, i: int, base: Path) -> RobotEntry:
    where = _where("robots", i)
    if isinstance(value, str):
        value = {"robot": value}
    value = _mapping(value, where=where, allowed=("robot", "model", "closures"))
    label = value.get("robot")
    if not isinstance(label, str) or not label.strip():
        raise SettingsError(f"{where}: 'robot' must be a robot name or a URDF file", field="robots")
    model = value.get("model", "literal")
    if model not in ("literal", "uniform"):
        raise SettingsError(f"{where}: model must be literal or uniform, got {model!r}", field="robots")
    from .robots import EXAMPLE_ROBOTS, PAPER_ROBOTS

    known = set(PAPER_ROBOTS) | set(EXAMPLE_ROBOTS) | {"2r", "6r2t"}
    arg = label
    if label not in known:
        path = (base / label) if not Path(label).is_absolute() else Path(label)
        if not path.is_file():
            raise SettingsError(f"{where}: robot {label!r} is neither a known name nor a file (relative to the spec)",
                                field="robots")
        arg = str(path.resolve())
    closures = value.get("closures")
    if closures is not None:
        if not isinstance(closures, str):
            raise SettingsError(f"{where}: closures must be a file name", field="robots")
        cpath = base / closures
        if not cpath.is_file():
            raise SettingsError(f"{where}: closures file {closures!r} does not exist", field="robots")
        closures = str(cpath.resolve())
    return RobotEntry(label=label, arg=arg, model=model, closures=closures)


def _trajectory_entry(value: Any, i: int, base: Path, robot_labels: Sequence[str]) -> TrajectoryEntry:
    where = _where("trajectories", i)
    entry_base = base
    label = ""
    if isinstance(value, str):
        from .trajectories.spec import PAPER_TRAJECTORIES

        label = value
        if value in PAPER_TRAJECTORIES:
            value = {"kind": value}
        else:
            path = base / value
            if not path.is_file():
                raise SettingsError(f"{where}: {value!r} is neither a trajectory name nor a file (relative to the spec)",
                                    field="trajectories")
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
        vary.append((str(key), values_field(vary_doc[key], where=f"{where}.vary.{key}")))
    entry = TrajectoryEntry(index=i, template=template, base_dir=str(entry_base), vary=tuple(vary), robots=robots,
                            label=label or str(template.get("name", kind)))
    for point in grid_points(entry):  # every point of the grid must be a valid spec (robot-free checks)
        check_template(point, kind=kind, where=where, base_dir=entry_base)
    return entry


def _read_trajectory_file(path: Path, where: str) -> tuple[dict[str, Any], Path]:
    if path.suffix.lower() == ".csv":
        return {"kind": "csv", "name": path.stem, "path": path.name}, path.resolve().parent
    from .trajectories.spec import SPEC_SUFFIXES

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
    from .trajectories.spec import parse_spec

    spec = dict(point)
    if kind in PAPER_KINDS:
        if "fv" in spec:
            _number(spec.pop("fv"), where=f"{where}.fv", positive=True)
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
    out["count"] = _count(spec["count"], where=f"{where}.count")
    out["harmonics"] = _count(spec["harmonics"], where=f"{where}.harmonics")
    out["amplitude"] = _number(spec["amplitude"], where=f"{where}.amplitude", positive=True)
    for key in ("base_frequency", "duration"):
        out[key] = _number(spec[key], where=f"{where}.{key}", positive=True)
    out["samples"] = _count(spec["samples"], where=f"{where}.samples", least=3, field="trajectories")
    offset = spec.get("offset")
    if offset is not None and not isinstance(offset, Mapping):
        raise SettingsError(f"{where}.offset must map joint names to numbers (rad or m)", field="trajectories")
    return out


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
        _mapping(value, where=where, allowed=("kind", "name", "mass", "inertia", "links"))
        mass = _factors(value.get("mass", 1.0), where=f"{where}.mass")
        inertia_doc = value.get("inertia", 1.0)
        inertia = "mass" if inertia_doc == "mass" else _factors(inertia_doc, where=f"{where}.inertia")
        return PerturbationEntry(kind="scale", name=str(value.get("name", f"scale-{i}")), mass=mass,
                                 inertia=inertia, links=links)
    if kind == "random":
        _mapping(value, where=where, allowed=("kind", "name", "seed", "count", "mass", "inertia", "links"))
        seed = value.get("seed")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SettingsError(f"{where}.seed must be a whole number >= 0 (random draws need a seed), got {seed!r}",
                                field="perturbations")
        count = _count(value.get("count"), where=f"{where}.count")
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
    return out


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
    return Distribution(kind, a, b)


# --- cases -------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Case:
    """One task of a sweep.

    Attributes:
        index: its place in :func:`expand`'s order (0-based).
        id: the stable id (module docstring).
        params: the flat parameters the tables carry (column ``case_<key>``).
        payload: what :func:`dynval.sweep_case.run_case` needs (JSON-able; absolute file paths of
            this machine, not part of the id).
    """

    index: int
    id: str
    params: Mapping[str, Any]
    payload: Mapping[str, Any]


def code_versions() -> dict[str, str]:
    """The versions that decide a case's numbers (part of every case id)."""
    import numpy
    import pinocchio
    import scipy

    from . import __version__

    return {"dynval": __version__, "pinocchio": str(pinocchio.__version__), "numpy": numpy.__version__,
            "scipy": scipy.__version__}


def canonical_json(doc: Any) -> str:
    """Sorted keys, no spaces, floats by repr: the text a case id hashes."""
    return json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)


def case_id(identity: Mapping[str, Any]) -> str:
    return hashlib.sha256(canonical_json(identity).encode("utf-8")).hexdigest()[:16]


def _file_sha(path: str | os.PathLike[str]) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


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
    from .robots import PAPER_ROBOTS, load_robot
    from .sweep_case import massive_links
    from .trajectories.joints import JointMap

    try:
        robot = load_robot(entry.arg, model=entry.model, closures=entry.closures)
    except DynvalError as exc:
        raise SettingsError(f"sweep spec: robot {entry.label!r}: {exc}", field="robots") from None
    closures_path = entry.closures
    if closures_path is None and robot.closures and robot.path is not None:
        from .robots import _default_closures

        found = _default_closures(Path(robot.path))
        closures_path = None if found is None else str(found)
    if robot.closures:  # a closed loop's trajectories give its actuated joints (trajectories.closed_loop)
        from .trajectories.closed_loop import actuated_view

        view, _ = actuated_view(robot)
        jmap = JointMap.from_model(view.model, robot_name=robot.name)
    else:
        jmap = JointMap.from_model(robot.model, robot_name=robot.name)
    names = jmap.names
    limits = tuple((j.lower, j.upper) for j in jmap.joints)
    return _LoadedRobot(entry=entry, sha256=robot.sha256,
                        closures_sha256=None if closures_path is None else _file_sha(closures_path),
                        is_paper=robot.name in PAPER_ROBOTS, joint_names=tuple(names), joint_limits=limits,
                        links=massive_links(Path(robot.path).read_bytes()))


def _trajectories_for(entry: TrajectoryEntry, robot: _LoadedRobot) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(spec to build, table parameters) for every trajectory of the entry on this robot."""
    out = []
    for point in grid_points(entry):
        kind = point.get("kind")
        if kind == "random-fourier":
            out += _random_fourier(point, robot, where=_where("trajectories", entry.index))
            continue
        spec = dict(point)
        fv = None
        if kind in PAPER_KINDS:  # the paper's FV unless the entry gives one (recorded either way)
            from .paper.case import PAPER

            fv = float(spec.pop("fv")) if "fv" in spec else float(PAPER.fv)
        params = {"trajectory": str(spec.get("name", kind)), "trajectory_kind": str(kind),
                  "fv": fv, "duration": _maybe_float(spec.get("duration")),
                  "samples": spec.get("samples") if isinstance(spec.get("samples"), int) else None,
                  "base_frequency": _maybe_float(spec.get("base_frequency")),
                  "trajectory_seed": None, "trajectory_draw": None}
        out.append(({"spec": spec, "fv": fv}, params))
    return out


def _maybe_float(x: Any) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else None


def _random_fourier(point: Mapping[str, Any], robot: _LoadedRobot, *, where: str) -> list[tuple[dict, dict]]:
    import numpy as np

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
        out.append(({"spec": spec, "fv": None}, params))
    return out


def _perturbations_for(p: PerturbationEntry, robot: _LoadedRobot, *, index: int) -> list[tuple[dict | None, dict]]:
    """(factors {"mass": {link: f}, "inertia": {link: g}} or None, table parameters) per case."""
    import numpy as np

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
            factors = {"mass": {x: fm for x in links}, "inertia": {x: gi for x in links}}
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
        factors = {"mass": {x: float(v) for x, v in zip(links, fm)},
                   "inertia": {x: float(v) for x, v in zip(links, fi)}}
        common_m = float(fm[0]) if np.all(fm == fm[0]) else None
        common_i = float(fi[0]) if np.all(fi == fi[0]) else None
        out.append((factors, {**base, "perturbation_draw": d, "mass_scale": common_m, "inertia_scale": common_i,
                              **_link_columns(factors)}))
    return out


def _link_columns(factors: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    out = {}
    for what in ("mass", "inertia"):
        for link, f in factors[what].items():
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
                        "schema": "dynval.sweep-case/1",
                        "robot": {"label": robot.entry.label, "model": robot.entry.model, "sha256": robot.sha256,
                                  "closures_sha256": robot.closures_sha256},
                        "trajectory": _trajectory_identity(traj, entry),
                        "perturbation": factors,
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
                              **tparams, **pparams,
                              "cg": cg, "rt": rt}
                    payload = {"id": cid, "index": len(cases),
                               "robot": {"arg": robot.entry.arg, "model": robot.entry.model,
                                         "closures": robot.entry.closures, "sha256": robot.sha256,
                                         "label": robot.entry.label},
                               "trajectory": {**traj, "base_dir": entry.base_dir},
                               "perturbation": factors, "settings": {"cg": cg, "rt": rt},
                               "methods": identity["methods"], "references": identity["references"],
                               "derivatives": spec.derivatives, "allow_limits": spec.allow_limits,
                               "versions": versions, "params": params}
                    cases.append(Case(index=len(cases), id=cid, params=params, payload=payload))
    if not cases:
        raise SettingsError("sweep spec: no case (every trajectory is restricted to other robots)", field="robots")
    return cases


def _paper_rt(values: Sequence[float | None]) -> tuple[float, ...]:
    """RT values of a paper arm's cases (N): the paper's 500 where the spec gives none."""
    from .paper.case import PAPER

    return tuple(float(PAPER.rt) if v is None else float(v) for v in values)


def _trajectory_identity(traj: Mapping[str, Any], entry: TrajectoryEntry) -> dict[str, Any]:
    """The trajectory part of a case id: the spec and, for a CSV, the data file's sha256 (not its path)."""
    spec = dict(traj["spec"])
    out: dict[str, Any] = {"spec": spec, "fv": traj.get("fv")}
    if spec.get("kind") == "csv" and isinstance(spec.get("path"), str) and entry.base_dir is not None:
        path = Path(entry.base_dir) / spec["path"]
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
