"""The front door: a typed :class:`StudyRequest` -> :func:`run_study` -> :class:`Study` (series and rows).

Every study goes through here: ``dynval paper`` (the paper's presets build a request), ``dynval validate``
(any arm, any trajectory), ``dynval compare`` (the engines against each other: a request with no methods
and the engine quantity families), a sweep case, and the Python API.

The flow is one way: robot -> samples -> (method series, reference series) -> rows. Methods run on their
own input sampling (the paper's methods on ``paper-fd``); every reference runs on every sampling of the
study, so a row with ``sampling: paper-fd`` measures the formula alone and a row with ``sampling: exact``
the formula plus the finite differences. A method or reference that does not apply to the robot
(``NotApplicableError``) gives a ``not applicable`` note instead of rows; it never ends the study.

Rows come in three kinds (``Row.kind``): ``method`` (a method's series against a reference's),
``engine`` (two references against each other: the pairs of :data:`ENGINE_PAIRS` whose two references
both ran) and ``target`` (a simulation against what it was asked to follow: a reference may return
*target* series whose ``source`` is :data:`~dynval.metrics.TARGET_SOURCE`, ``plan``, compared with its own
series of the same quantity, coordinates and sampling only; written to series.csv once per key).

The ``source`` of every series is stamped from the registry id of the method or reference that made it.
"""

from __future__ import annotations

import dataclasses
import os
import shlex
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from .errors import MethodError, MethodWarning, NotApplicableError, SettingsError
from .methods import METHODS, Method, resolve_method
from .metrics import (ENGINE_FAMILIES, PLAN_PATH, TARGET_SOURCE, Row, Series, Tolerance, agreement, compare_all,
                      ScaleOf, cross_rows, family)
from .profiles import profile_of
from .quantities import joint_force_units
from .references import REFERENCES, default_references, on_request
from .references.mujoco import CONVENTIONS as MUJOCO_CONVENTIONS
from .robots import LoadOptions, Robot, description_settings, load_robot
from .scales import family_scales, gravity_torque_scale
from .settings import Load, Servo, Settings, load_from_spec, parse_gravity, parse_load  # noqa: F401
from .trajectories import Samples
from .trajectories.spec import build_trajectory, resolve_trajectory

#: Gravity of a URDF arm (m/s^2, world frame, z up) when the request and the robot's profile give none.
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
#: Engine rows (reference-vs-reference), run when both references run: Pinocchio's RNEA, CRBA,
#: nonLinearEffects, constrained dynamics (closed loops) and ABA's forward dynamics (family ddq, on request),
#: and MuJoCo, against the Lagrangian derived independently of Pinocchio.
ENGINE_PAIRS = (("rnea", "lagrange"), ("crba", "lagrange"), ("nle", "lagrange"), ("constraint", "lagrange"),
                ("mujoco", "lagrange"), ("aba", "lagrange"))
#: Engine rows when the Lagrangian did not run (an arm beyond its joint limit, a Valkyrie of 58 joints: it is not
#: applicable there): Pinocchio's engines against MuJoCo, the other engine independent of Pinocchio.
FALLBACK_ENGINE_PAIRS = (("rnea", "mujoco"), ("crba", "mujoco"), ("nle", "mujoco"), ("aba", "mujoco"))
#: The quantity families references give when a study asks for none in particular (M and h only on request).
DEFAULT_FAMILIES = frozenset({"tau", "F", "T", "other"})
#: The references of ``dynval compare``: the engines (``rnea`` or, on a closed loop, ``constraint``).
COMPARE_REFERENCES = ("rnea", "constraint", "crba", "nle", "lagrange", "mujoco")

Command = Literal["validate", "compare", "paper"]

COMPARE_CONVENTIONS = (
    "`compare`: Pinocchio (rnea, crba, nle = nonLinearEffects) against the Lagrangian derived independently "
    "from the URDF (parsed with yourdfpy; energies, Euler-Lagrange equations, exact symbolic derivatives): every "
    "row's reference is `lagrange`.",
    "`M_i_j`: entry (i, j) of the mass matrix M(q), upper triangle, 1-based indices in Pinocchio's joint order "
    "(kg*m^2 between rotational coordinates, kg*m rotational-prismatic, kg prismatic-prismatic).",
    "`h_i`: the bias force h = C(q, qd) qd + g(q) (gravity included, no load); `T` = 1/2 qd^T M qd (J).",
    "Torques include gravity and the load (a world force at a frame's origin, -J^T F on the Lagrangian side).",
)
COMPARE_CLOSED_LOOP_CONVENTIONS = (
    "Closed loop: `constraint` (Pinocchio: KKT system from crba, nonLinearEffects and the closure Jacobians) against "
    "`lagrange` (the spanning tree's Euler-Lagrange equations with the closures as Lagrange multipliers, the dependent "
    "coordinates' positions, velocities and accelerations completed from its own closure kinematics) on the actuator "
    "forces (N, conjugate to the actuator lengths; the independent coordinates' motion is imposed on both); `M_i_j` "
    "and `h_i` are the spanning tree's (every URDF joint, Pinocchio's joint order) at the samples' closed states.",
)

@dataclass(frozen=True)
class ReportMeta:
    """What the report says besides rows and series (metrics.json's ``meta`` block, in this order).

    Attributes:
        title: the report's title.
        conventions: sentences on coordinates, units and samplings, shown under "Conventions".
        warnings: what the inputs triggered and the study tolerated (e.g. a joint limit left).
        figure_set: a registered figure set (:data:`dynval.report.figures.FIGURE_SETS`) drawn before the
            generic error plots, or None.
        marks: samples marked on every plot, ``{"k": int, "label": str}`` each.
        findings: a case's own findings, short sentences with their numbers (the summary's first list).
        agreement: per engine pair and quantity family, the largest difference and its size relative to the
            family's largest value (:func:`dynval.metrics.agreement`).
        blocks: a case's own numbers, written under their names (the paper's ``speed_law``, ``sixr2t``).
    """

    title: str = ""
    conventions: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    figure_set: str | None = None
    marks: tuple[Mapping[str, Any], ...] = ()
    findings: tuple[str, ...] = ()
    agreement: tuple[Mapping[str, Any], ...] = ()
    blocks: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"title": self.title, "conventions": list(self.conventions)}
        if self.warnings:
            out["warnings"] = list(self.warnings)
        if self.figure_set:
            out["figure_set"] = self.figure_set
        if self.marks:
            out["marks"] = [dict(m) for m in self.marks]
        if self.findings:
            out["findings"] = list(self.findings)
        if self.agreement:
            out["agreement"] = [dict(a) for a in self.agreement]
        out.update(self.blocks)
        return out


@dataclass(frozen=True, eq=False)
class Study:
    """What a study produced.

    Attributes:
        robot: the robot. trajectory: the trajectory's name.
        samples: sampling label -> Samples.
        settings: the study settings. tolerance: the tolerances of the verdicts.
        series: every method and reference series (sorted by the series.csv key).
        rows: every comparison row (sorted by the metrics.json key).
        notes: method/reference ids -> why they did not run (not applicable...).
        command: the canonical command line that reproduces the study.
        meta: what the report says besides rows (:class:`ReportMeta`).
        methods: the methods the study was asked to run (those that did not apply too: ``notes`` says why).
    """

    robot: Robot
    trajectory: str
    samples: Mapping[str, Samples]
    settings: Settings
    tolerance: Tolerance
    series: tuple[Series, ...]
    rows: tuple[Row, ...]
    notes: Mapping[str, str] = field(default_factory=dict)
    command: str = ""
    meta: ReportMeta = field(default_factory=ReportMeta)
    methods: tuple[Method, ...] = ()

    def dataframe(self):  # pragma: no cover - needs pandas, an optional dependency
        """The rows as a pandas DataFrame (pandas is imported only here)."""
        import pandas as pd

        return pd.DataFrame([r.to_dict() for r in self.rows])


@dataclass(frozen=True)
class StudyRequest:
    """Everything a study is asked to do; :func:`run_study` carries it out.

    Attributes:
        robot: a registered name (``paper-2r``, ``ur5``, ...), a URDF path, or a loaded :class:`Robot`.
        trajectory: a name (``paper-path``), a CSV/JSON/YAML file, a spec dict or a spec object.
        command: which command the request is (``validate``, ``compare``, ``paper``): what the recorded
            command line starts with, and the defaults of methods, references and samplings.
        model: ``literal``/``uniform`` for the paper's arms (default ``literal``).
        closures: a loop-closure file for a closed-loop arm (default: the file beside the URDF).
        methods: method ids or :class:`~dynval.methods.Method` objects (a user's own model); None: every
            registered method (``compare``: none).
        references: reference ids; None: every reference that runs by default (``compare``: the engines).
        samplings: the samplings of the trajectory to run on (None: all it has; ``compare``: ``exact`` when
            the trajectory has it, else its first).
        derivatives: the scheme for a CSV's missing velocity/acceleration columns.
        allow_limits: a URDF joint-limit violation is a warning instead of an error.
        gravity: m/s^2, world axes (default: the robot profile's, else (0, 0, -9.81)).
        load: a :class:`Load` or ``FRAME:FX,FY,FZ`` (N, world axes); default: the trajectory spec's, or the
            robot profile's.
        cg, rt: the paper's gravity switch and load at C (N), for robots whose profile takes them.
        servo: the PD drives of ``aba-servo`` (default :class:`Servo`'s).
        settings: complete settings (a preset's): then gravity, load, cg, rt and servo are not read.
        tolerance: the verdict tolerances; they reach every reference (``Settings.tolerance``).
        argv: the command's own words for the recorded command line (a preset's), e.g.
            ``("paper", "--model", "literal", ...)``; None: made from the fields above.
        meta: what a preset adds to the report (title, conventions, figure set, marks, findings, blocks).
        case: a registered case's own data for its trajectories (the paper's :class:`PaperCase`).
        load_options: how the robot's description is read (:class:`~dynval.robots.LoadOptions`: strict,
            rotor inertia, xacro packages and arguments, joint limit).
    """

    robot: str | os.PathLike[str] | Robot
    trajectory: Any
    command: Command = "validate"
    model: str | None = None
    closures: str | os.PathLike[str] | None = None
    methods: tuple[str | Method, ...] | None = None
    references: tuple[str, ...] | None = None
    samplings: tuple[str, ...] | None = None
    derivatives: str | None = None
    allow_limits: bool = False
    gravity: tuple[float, float, float] | None = None
    load: Load | str | None = None
    cg: int = 1
    rt: float | None = None
    servo: Servo | None = None
    settings: Settings | None = None
    tolerance: Tolerance = field(default_factory=Tolerance)
    argv: tuple[str, ...] | None = None
    meta: ReportMeta | None = None
    case: Any = None
    load_options: LoadOptions = field(default_factory=LoadOptions)

    def __post_init__(self) -> None:
        for name in ("methods", "references", "samplings"):
            value = getattr(self, name)
            if value is not None:
                if isinstance(value, (str, bytes)):
                    value = (value,)
                object.__setattr__(self, name, tuple(value))
        if self.gravity is not None:
            object.__setattr__(self, "gravity", parse_gravity(self.gravity))
        if isinstance(self.load, str):
            object.__setattr__(self, "load", parse_load(self.load))
        if self.load_options is None:
            object.__setattr__(self, "load_options", LoadOptions())


# --------------------------------------------------------------------------------------------------
# Options as the command line and the spec files give them
# --------------------------------------------------------------------------------------------------

def _report_block(gravity: Sequence[float], load: Load | None) -> dict[str, Any]:
    out: dict[str, Any] = {"gravity": [float(x) for x in gravity]}
    out["load"] = None if load is None else {"frame": load.frame, "force": [float(x) for x in load.force]}
    return out


def study_settings(robot: Robot, request: StudyRequest, *, spec_load: Load | None = None) -> Settings:
    """The settings of a request on a robot: the request's own, else the robot profile's defaults
    (the paper's arms: gravity -9.81*cg along y, RT at C) with the request's gravity/load over them, else
    gravity (0, 0, -9.81) m/s^2 and no load; the request's tolerance and servo in every case."""
    load = request.load if request.load is not None else spec_load
    if request.settings is not None:
        base = request.settings
    else:
        prof = profile_of(robot)
        if prof is not None and prof.settings is not None:
            base = prof.settings(cg=request.cg, rt=request.rt)
            if request.gravity is not None or load is not None:
                g = request.gravity if request.gravity is not None else base.gravity
                ld = load if load is not None else base.load
                base = Settings(gravity=g, load=ld, report=_report_block(g, ld))
        else:
            g = request.gravity if request.gravity is not None else DEFAULT_GRAVITY
            base = Settings(gravity=g, load=load, report={**_report_block(g, load), **description_settings(robot)})
        if request.servo is not None:
            base = dataclasses.replace(base, servo=request.servo,
                                       report={**base.report, **request.servo.describe()})
    return dataclasses.replace(base, tolerance=request.tolerance)


def check_load_frame(robot: Robot, load: Load | None) -> None:
    """Refuse a load at a frame the robot does not have (before anything is computed)."""
    if load is not None and not robot.model.existFrame(load.frame):
        frames = sorted({str(f.name) for f in robot.model.frames})
        raise SettingsError(f"{robot.name}: no frame {load.frame!r} for the load (frames: {', '.join(frames)})",
                            frame=load.frame)


# --------------------------------------------------------------------------------------------------
# The canonical command
# --------------------------------------------------------------------------------------------------

def _label(value: Any) -> str:
    """A robot/trajectory argument for the recorded command: names as given, files relative to the cwd
    (or their name), never an absolute path of this machine."""
    if isinstance(value, Robot):
        return value.source
    if isinstance(value, Mapping) or not isinstance(value, (str, os.PathLike)):
        return "<spec>"
    text = os.fspath(value)
    path = Path(text)
    if not path.exists():
        return text
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return path.name


def command_words(request: StudyRequest, *, sampling: str | None = None) -> list[str]:
    """The words after ``dynval`` that reproduce the request (without ``--out``: where a report is written
    is not its content). A preset's own words (``request.argv``) are taken as they are."""
    if request.argv is not None:
        return list(request.argv)
    words = [request.command, _label(request.robot), "--trajectory", _label(request.trajectory)]
    if request.command == "compare" and sampling is not None:
        words += ["--sampling", sampling]
    if request.model:
        words += ["--model", request.model]
    if request.command != "compare":
        if request.closures is not None:
            words += ["--closures", _label(request.closures)]
        if request.methods is not None:  # a user's model named by file, module or entry point: --method SPEC
            named = [m for m in request.methods if not isinstance(m, str) and getattr(m, "spec", "")]
            ids = [m if isinstance(m, str) else m.id for m in request.methods if not any(m is x for x in named)]
            if ids or not named:
                words += ["--methods", ",".join(ids)]
            for m in named:
                words += ["--method", m.spec]
        if request.references is not None:
            words += ["--references", ",".join(request.references)]
    if request.derivatives:
        words += ["--derivatives", request.derivatives]
    if request.allow_limits:
        words.append("--allow-limits")
    if request.gravity is not None:
        words += ["--gravity", ",".join(repr(float(x)) for x in request.gravity)]
    if isinstance(request.load, Load):
        words += ["--load", f"{request.load.frame}:" + ",".join(repr(float(x)) for x in request.load.force)]
    return words + request.load_options.argv()


def canonical_command(request: StudyRequest, *, sampling: str | None = None) -> str:
    """The command line that reproduces a request, quoted for a POSIX shell."""
    return " ".join(shlex.quote(w) for w in ["dynval", *command_words(request, sampling=sampling)])


# --------------------------------------------------------------------------------------------------
# Running a study
# --------------------------------------------------------------------------------------------------

def _conventions(robot: Robot, samples: Samples) -> tuple[str, ...]:
    """The conventions of a joint-space study (a robot without the paper's absolute angles)."""
    if samples.phi is not None:
        return ()
    names = samples.joint_names or robot.joint_names
    lines = ["Coordinates `joint`: Pinocchio's joint coordinates, in its depth-first order; quantity index i "
             "(tau_i, Jred_i, omega_i, eps_i) is joint " + ", ".join(f"{i + 1} = `{n}`" for i, n in enumerate(names))
             + "."]
    kinds = samples.kind
    if kinds in ("quintic", "fourier"):
        lines.append("`exact`: the trajectory's analytic derivatives; `paper-fd`: the paper's backward "
                     "differences (eq. 17) of the same positions, v_0 = a_0 = 0 - what the paper's methods are fed.")
    elif kinds == "csv":
        lines.append(f"Velocities and accelerations: `{samples.derivatives}` "
                     "(given columns are used as they are).")
    return tuple(lines)


def _choose_samplings(request: StudyRequest, samples: dict[str, Samples]) -> tuple[dict[str, Samples], str | None]:
    """The samplings the request runs on, and the one compare names in its command (or None)."""
    wanted = request.samplings
    if wanted is None and request.command == "compare":
        wanted = ("exact",) if "exact" in samples else (sorted(samples)[0],)
    if wanted is None:
        return samples, None
    name = next(iter(samples.values())).name
    for label in wanted:
        if label not in samples:
            raise SettingsError(f"trajectory {name!r} has no sampling {label!r} (it has {', '.join(sorted(samples))})",
                                sampling=label)
    chosen = {label: samples[label] for label in wanted}
    return chosen, (wanted[0] if request.command == "compare" else None)


def _fed(request: StudyRequest, samples: Mapping[str, Samples]) -> tuple[str, ...]:
    """A line per method that is not fed the paper's backward differences (a user's model): what it was fed."""
    lines = []
    for m in [resolve_method(x) for x in request.methods or ()]:
        if m.sampling == "paper-fd":
            continue
        fed = m.sampling if m.sampling in samples else next(iter(samples))
        why = (" (the trajectory's analytic derivatives: every difference in its rows is its own, none a finite "
               "difference's)" if fed == "exact" else "")
        lines.append(f"`{m.id}` ({m.title}) is fed the `{fed}` samples{why}; its rows compare it with the references "
                     "fed the same samples.")
    return tuple(lines)


def _own_samplings(request: StudyRequest, samples: dict[str, Samples]) -> dict[str, Samples]:
    """A request whose methods all take a sampling other than the paper's backward differences (a user's model
    takes ``exact``) runs on those samplings only, when the trajectory has them and the request names none:
    the other samplings exist to tell a ``paper-fd`` method's formula error from its differencing error."""
    if request.samplings is not None or not request.methods or request.command != "validate":
        return samples
    own = {resolve_method(m).sampling for m in request.methods}
    if "paper-fd" in own or not own <= set(samples):
        return samples
    return {label: s for label, s in samples.items() if label in own}


def run_study(request: StudyRequest) -> Study:
    """Carry out a request: load the robot, sample the trajectory, run methods and references, compare.

    Raises:
        DynvalError: a bad robot, trajectory or option (one line naming the problem).
    """
    robot = request.robot if isinstance(request.robot, Robot) else \
        load_robot(request.robot, model=request.model or "literal", closures=request.closures,
                   **request.load_options.kwargs())
    spec = resolve_trajectory(request.trajectory)
    spec_load = getattr(spec, "load", None)
    settings = study_settings(robot, request, spec_load=spec_load)
    check_load_frame(robot, settings.load)
    samples = build_trajectory(robot, spec, derivatives=request.derivatives, allow_limits=request.allow_limits,
                               case=request.case)
    samples, compare_sampling = _choose_samplings(request, samples)
    samples = _own_samplings(request, samples)
    compare = request.command == "compare"
    if compare:
        settings = dataclasses.replace(settings, quantities=ENGINE_FAMILIES)
    methods = request.methods if request.methods is not None else (() if compare else None)
    references = request.references
    if compare:  # the engines of this arm: RNEA's torques on a tree, the constrained dynamics' on a closed loop
        skip = "rnea" if robot.closures else "constraint"
        references = tuple(r for r in (COMPARE_REFERENCES if references is None else references)
                           if r in REFERENCES and r != skip)
    study = study_from_samples(robot, samples, settings=settings, methods=methods, references=references,
                               tolerance=request.tolerance,
                               command=canonical_command(request, sampling=compare_sampling))
    first = next(iter(samples.values()))
    extra = request.meta or ReportMeta()
    warnings = tuple(sorted({w for s in samples.values() for w in s.warnings} | set(robot.warnings)))
    if compare:
        ran_mujoco = "mujoco" not in study.notes and any(s.source == "mujoco" for s in study.series)
        conventions = COMPARE_CONVENTIONS + (COMPARE_CLOSED_LOOP_CONVENTIONS if robot.closures else ())
        if ran_mujoco:

            conventions += tuple(MUJOCO_CONVENTIONS)
        title = (f"dynval compare: {robot.name} on {first.name}: Pinocchio" + (" and MuJoCo" if ran_mujoco else "")
                 + " against the Lagrangian")
        pairs = [p for p in ENGINE_PAIRS if p[0] in {s.source for s in study.series}]
        meta = dataclasses.replace(extra, title=extra.title or title,
                                   conventions=tuple(extra.conventions) + conventions, warnings=warnings,
                                   agreement=tuple(agreement(study.series, pairs)))
    else:
        conventions = _conventions(robot, first)
        if conventions:  # what a method written for other arms computes on this one
            conventions += tuple(dict.fromkeys(
                m.generalization.computes for m in study.methods
                if getattr(m, "generalization", None) is not None and m.generalization.applies(robot)
                and m.id not in study.notes))
        conventions += _fed(request, samples)
        meta = dataclasses.replace(extra, title=extra.title or f"dynval: {robot.name} on {first.name}",
                                   conventions=tuple(extra.conventions) + conventions, warnings=warnings)
    return dataclasses.replace(study, meta=meta)


def study_from_samples(robot: Robot, samples: Mapping[str, Samples], *, settings: Settings,
                       methods: Sequence[str | Method] | None = None, references: Sequence[str] | None = None,
                       tolerance: Tolerance | None = None, command: str = "",
                       meta: ReportMeta | None = None, cross: Sequence[tuple[str, str]] | None = None) -> Study:
    """Run methods and references on given samples and compare them (what :func:`run_study` does once
    robot, samples and settings are known).

    Args:
        robot: the loaded robot.
        samples: sampling label -> Samples of one trajectory (e.g. ``paper-fd`` and ``exact``).
        settings: gravity, load, report settings (its ``tolerance`` is replaced by ``tolerance`` if given).
        methods: method ids or Method objects (default: all registered); their ids must differ from each
            other and from every reference's. A method that fails on some of what it gives
            (:class:`~dynval.errors.MethodError`: a user's model raised, or returned a wrong shape or NaN) gives
            a note ``error: ...`` and a :class:`~dynval.errors.MethodWarning` per problem; the rest runs.
        references: reference ids (default: those that run by default, and those that serve a quantity family
            the methods gave, e.g. ``nle`` for bias forces h, ``aba`` for forward dynamics ddq). The references
            are asked for the families the methods gave, within what each method says it may give
            (``Method.outputs``).
        tolerance: verdict tolerances (default: the settings').
        command: the canonical command, recorded in the report.
        cross: engine pairs (default: :data:`ENGINE_PAIRS` whose references both run).

    Raises:
        SettingsError: an unknown method or reference id, two methods of one id, a method with a reference's
            id, no samples, samples of several trajectories.
    """
    tolerance = tolerance or settings.tolerance
    settings = dataclasses.replace(settings, tolerance=tolerance)
    method_list = [resolve_method(m) for m in (list(METHODS) if methods is None else list(methods))]
    ids = [m.id for m in method_list]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise SettingsError(f"two methods share the id {twice[0]!r} (the source of their rows): rename one",
                            method=twice[0])
    clash = sorted(set(ids) & set(REFERENCES))
    if clash:
        raise SettingsError(f"method {clash[0]!r} has a reference's id: its rows could not be told from the "
                            "reference's; rename it", method=clash[0])
    reference_ids = None if references is None else list(references)
    for rid in reference_ids or ():
        if rid not in REFERENCES:
            raise SettingsError(f"unknown reference {rid!r}: choose from {', '.join(REFERENCES)}", reference=rid)
    if not samples:
        raise SettingsError("a study needs at least one sampling of the trajectory")
    names = {s.name for s in samples.values()}
    if len(names) != 1:
        raise SettingsError(f"a study runs one trajectory, got {sorted(names)}")
    gravity = _gravity_torque(robot, samples, settings)
    notes: dict[str, str] = {}
    method_series: list[Series] = []
    given: set[str] = set()  # the quantity families the methods gave (within what each says it may give)
    for method in method_list:
        input_samples = samples.get(method.sampling) or next(iter(samples.values()))
        out: list[Series] = []
        try:
            for variant in method.variants:
                out += _stamped(method.run(robot, input_samples, variant=variant, settings=settings), method.id)
        except NotApplicableError as exc:
            notes[method.id] = f"not applicable: {exc}"
        except MethodError as exc:  # a user's model failed on some or all quantities: say it, keep the rest
            out += _stamped(list(getattr(exc, "series", ()) or ()), method.id)
            problems = list(getattr(exc, "problems", ()) or [str(exc)])
            notes[method.id] = "error: " + "; ".join(problems)
            for line in problems:
                warnings.warn(line, MethodWarning, stacklevel=2)
        method_series += out
        given |= {family(s.quantity) for s in out} & set(method.outputs)
    if given - DEFAULT_FAMILIES and settings.quantities is None:
        # a method that gives M, h or ddq (a user's own model) asks the references for them too
        settings = dataclasses.replace(settings, quantities=frozenset(given | DEFAULT_FAMILIES))
    if reference_ids is None:  # the default references, and those that serve what the methods gave
        reference_ids = default_references() + [r for r in on_request(given) if r not in default_references()]
    reference_series: list[Series] = []
    targets: dict[tuple, Series] = {}
    target_rows: list[Row] = []
    simulated: set[str] = set()  # the references that simulate a motion (they return targets)
    for rid in reference_ids:
        spec = REFERENCES[rid]
        try:
            ran_methods = {s.source for s in method_series}
            for label in sorted(samples):
                out = spec.run(robot, samples[label], settings=settings)
                for part, why in getattr(out, "notes", {}).items():  # a Partial: what of it did not apply
                    if part in ran_methods:
                        notes.setdefault(f"{rid} ({part})", f"not applicable: {why}")
                own = _stamped([s for s in out if s.source != TARGET_SOURCE], rid)
                mine = [s for s in out if s.source == TARGET_SOURCE]
                reference_series += own
                planned = family_scales(mine, gravity=gravity)  # a simulation is measured against its plan
                target_rows += compare_all(mine, own, tolerance, kind="target",
                                           scale_of=lambda target, _, scales=planned: scales.get(target.key))
                for s in mine:
                    targets.setdefault(s.key, s)
                if mine:
                    simulated.add(rid)
        except NotApplicableError as exc:
            notes[rid] = f"not applicable: {exc}"
    if cross is None:
        ran = {s.source for s in reference_series}
        cross = [p for p in ENGINE_PAIRS if set(p) <= ran]
        if "lagrange" not in ran:  # no independent derivation: MuJoCo is the other engine, where it ran
            cross = [p for p in FALLBACK_ENGINE_PAIRS if set(p) <= ran]
    exact = family_scales(reference_series, gravity=gravity)
    # a simulated motion is measured on the trajectory's own (the samples' speeds, accelerations, C, T), never
    # on itself: a free coast from a standstill barely moves, and relative to its own accelerations any
    # comparison would look enormous
    motion = family_scales([s for s in targets.values() if s.variant == PLAN_PATH], gravity=gravity)

    def scale_of(_: Series, reference: Series) -> float | None:
        if reference.source in simulated:
            planned = motion.get((reference.quantity, TARGET_SOURCE, PLAN_PATH, reference.sampling,
                                  reference.coordinates))
            if planned is not None:
                return planned
        return exact.get(reference.key)

    rows = _method_rows(method_series, reference_series, tolerance, scale_of) + target_rows
    rows += cross_rows(reference_series, cross, tolerance, scale_of=scale_of)
    rows.sort(key=lambda r: r.sort_key)
    all_series = sorted(method_series + reference_series + list(targets.values()), key=lambda s: s.key)
    return Study(robot=robot, trajectory=next(iter(names)), samples=dict(samples), settings=settings,
                 tolerance=tolerance, series=tuple(all_series), rows=tuple(rows), notes=notes, command=command,
                 meta=meta or ReportMeta(), methods=tuple(method_list))


def _method_rows(method_series: Sequence[Series], reference_series: Sequence[Series], tolerance: Tolerance,
                 scale_of: ScaleOf | None = None) -> list[Row]:
    """Each method series against the reference series fed the same samples (the formula's error) and those
    fed the exact ones (formula plus differencing), never against a reference fed other approximate samples
    (a method on ``exact`` samples has nothing to learn from a reference on ``paper-fd`` ones)."""
    rows: list[Row] = []
    for sampling in sorted({s.sampling for s in method_series}):
        mine = [s for s in method_series if s.sampling == sampling]
        rows += compare_all(mine, [r for r in reference_series if r.sampling in (sampling, "exact")], tolerance,
                            scale_of=scale_of)
    return rows


def _gravity_torque(robot: Robot, samples: Mapping[str, Samples], settings: Settings) -> dict[str, float]:
    """The arm's gravity torque per unit over every sampling's configurations (:func:`~dynval.scales.
    gravity_torque_scale`; it floors the scales of generalized forces)."""
    q = [s.q for s in samples.values() if s.q.ndim == 2 and s.q.shape[1] == robot.model.nq]
    if not q:
        return {}
    return gravity_torque_scale(robot.model, np.concatenate(q), settings.gravity_vector,
                                joint_force_units(robot.model))


def _stamped(series: list[Series], source: str) -> list[Series]:
    """The series with ``source`` set to the registry id that made them (one name per concept)."""
    return [s if s.source == source else dataclasses.replace(s, source=source) for s in series]
