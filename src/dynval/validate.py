"""``dynval validate``: any fixed-base arm, any trajectory -> one :class:`~dynval.study.Study`.

This is the one machinery every study goes through: robot (:func:`~dynval.robots.load_robot`) ->
samples (:func:`~dynval.trajectories.spec.build_trajectory`) -> methods and references
(:func:`~dynval.study.run_study`) -> report (:func:`~dynval.report.write_report`). The paper's study
(``dynval paper``) is a preset of it: :func:`dynval.paper.study.paper_study` calls :func:`validate`
with the paper's robot, path and settings.

Settings. For the paper's arms the paper's settings (gravity -9.81*cg along y, RT = 500 N pointing -y
at C) unless ``gravity``/``load`` are given; for other arms gravity (0, 0, -9.81) m/s^2 (URDF arms
stand on the x-y plane, z up) and no load unless given. A load is a force (N, world axes) at the origin
of a named frame (``--load FRAME:FX,FY,FZ`` or the trajectory spec's ``load`` field).
"""

from __future__ import annotations

import os
import shlex
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import SettingsError
from .robots import PAPER_ROBOTS, LoadOptions, Robot, description_settings, load_robot
from .settings import Load, Settings
from .study import Study, run_study

#: Gravity of a URDF arm (m/s^2, world frame, z up).
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
#: Reference-vs-reference rows of every study (when both references run): Pinocchio's RNEA, CRBA and
#: constrained dynamics (closed loops) against the Lagrangian derived independently of Pinocchio.
DEFAULT_CROSS = (("rnea", "lagrange"), ("crba", "lagrange"), ("constraint", "lagrange"))


def parse_load(text: str) -> Load:
    """``FRAME:FX,FY,FZ`` (N, world axes) -> :class:`Load`.

    Raises:
        SettingsError: not of that form or not finite numbers.
    """
    frame, sep, rest = str(text).rpartition(":")
    parts = [p.strip() for p in rest.split(",")]
    if not sep or not frame.strip() or len(parts) != 3:
        raise SettingsError(f"--load must be FRAME:FX,FY,FZ (N, world axes), got {text!r}", load=text)
    return Load(frame.strip(), _vector(parts, what="--load"))


def parse_gravity(text: str) -> tuple[float, float, float]:
    """``GX,GY,GZ`` (m/s^2, world axes) -> a 3-tuple."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 3:
        raise SettingsError(f"--gravity must be GX,GY,GZ (m/s^2), got {text!r}", gravity=text)
    return _vector(parts, what="--gravity")


def _vector(parts: Sequence[Any], *, what: str) -> tuple[float, float, float]:
    out = []
    for p in parts:
        try:
            if isinstance(p, bool):
                raise ValueError
            x = float(p)
        except (TypeError, ValueError):
            raise SettingsError(f"{what}: {p!r} is not a number") from None
        if not np.isfinite(x):
            raise SettingsError(f"{what}: {p!r} is not finite")
        out.append(x)
    return (out[0], out[1], out[2])


def load_from_spec(value: Any) -> Load:
    """A trajectory spec's ``load`` field, ``{"frame": NAME, "force": [FX, FY, FZ]}`` (N) -> Load."""
    if isinstance(value, str):
        return parse_load(value)
    if not isinstance(value, Mapping) or set(value) - {"frame", "force"} or "frame" not in value:
        raise SettingsError(f"a trajectory's load is {{'frame': NAME, 'force': [FX, FY, FZ]}}, got {value!r}")
    force = value.get("force", (0.0, 0.0, 0.0))
    if not isinstance(force, (list, tuple)) or len(force) != 3:
        raise SettingsError(f"load force must be three numbers (N), got {force!r}")
    return Load(str(value["frame"]), _vector(force, what="load force"))


def is_paper_robot(robot: Robot) -> bool:
    return robot.name in PAPER_ROBOTS


def default_settings(robot: Robot, *, gravity: Sequence[float] | None = None, load: Load | None = None,
                     cg: int = 1, rt: float | None = None) -> Settings:
    """The study settings (module docstring); ``cg``/``rt`` apply to the paper's arms only."""
    if is_paper_robot(robot):
        from .paper.case import PAPER

        base = PAPER.settings(cg=cg, rt=rt)
        if gravity is None and load is None:
            return base
        g = tuple(float(x) for x in (gravity if gravity is not None else base.gravity))
        ld = load if load is not None else base.load
        return Settings(gravity=g, load=ld, report=_report_block(g, ld))  # type: ignore[arg-type]
    g = tuple(float(x) for x in (gravity if gravity is not None else DEFAULT_GRAVITY))
    report = {**_report_block(g, load), **description_settings(robot)}
    return Settings(gravity=g, load=load, report=report)  # type: ignore[arg-type]


def _report_block(gravity: Sequence[float], load: Load | None) -> dict[str, Any]:
    out: dict[str, Any] = {"gravity": [float(x) for x in gravity]}
    out["load"] = None if load is None else {"frame": load.frame, "force": [float(x) for x in load.force]}
    return out


def check_load_frame(robot: Robot, load: Load | None) -> None:
    """Refuse a load at a frame the robot does not have (before anything is computed)."""
    if load is not None and not robot.model.existFrame(load.frame):
        frames = sorted({str(f.name) for f in robot.model.frames})
        raise SettingsError(f"{robot.name}: no frame {load.frame!r} for the load (frames: {', '.join(frames)})",
                            frame=load.frame)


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


def canonical_command(*, robot: Any, trajectory: Any, model: str | None, closures: Any, methods, references,
                      derivatives: str | None, allow_limits: bool, gravity, load: Load | None) -> str:
    """The ``dynval validate`` command that reproduces a study (without ``--out``)."""
    words = ["dynval", "validate", _label(robot), "--trajectory", _label(trajectory)]
    if model:
        words += ["--model", model]
    if closures is not None:
        words += ["--closures", _label(closures)]
    if methods is not None:
        words += ["--methods", ",".join(methods)]
    if references is not None:
        words += ["--references", ",".join(references)]
    words += _trajectory_options(derivatives=derivatives, allow_limits=allow_limits, gravity=gravity, load=load)
    return " ".join(shlex.quote(w) for w in words)


def _trajectory_options(*, derivatives, allow_limits, gravity, load) -> list[str]:
    """The command-line words for the options `validate` and `compare` share (canonical commands)."""
    words: list[str] = []
    if derivatives:
        words += ["--derivatives", derivatives]
    if allow_limits:
        words.append("--allow-limits")
    if gravity is not None:
        words += ["--gravity", ",".join(repr(float(x)) for x in gravity)]
    if load is not None:
        words += ["--load", f"{load.frame}:" + ",".join(repr(float(x)) for x in load.force)]
    return words


def _conventions(robot: Robot, samples) -> list[str]:
    if samples.phi is not None:
        return []
    names = samples.extra.get("joint_names") or robot.joint_names
    lines = ["Coordinates `joint`: Pinocchio's joint coordinates, in its depth-first order; quantity index i "
             "(tau_i, Jred_i, omega_i, eps_i) is joint " + ", ".join(f"{i + 1} = `{n}`" for i, n in enumerate(names))
             + "."]
    kinds = samples.extra.get("kind")
    if kinds in ("quintic", "fourier"):
        lines.append("`exact`: the trajectory's analytic derivatives; `paper-fd`: the paper's backward "
                     "differences (eq. 17) of the same positions, v_0 = a_0 = 0 - what the paper's methods are fed.")
    elif kinds == "csv":
        lines.append(f"Velocities and accelerations: `{samples.extra.get('derivatives')}` "
                     "(given columns are used as they are).")
    lines.append("Method 1 on a general arm: element i is joint i's own body, rotating at joint i's speed; "
                 "2T is summed body by body (m*|v_S|^2 + omega^T*I_S*omega) from Pinocchio's forward "
                 "velocities; JS_i is that body's inertia about the joint axis through its centre of mass. "
                 "Prismatic joints are not elements.")
    return lines


def validate(robot: str | os.PathLike[str] | Robot, trajectory: Any, *, model: str | None = None,
             closures: str | os.PathLike[str] | None = None, methods: Sequence[str] | None = None,
             references: Sequence[str] | None = None, derivatives: str | None = None, allow_limits: bool = False,
             gravity: Sequence[float] | None = None, load: Load | str | None = None,
             settings: Settings | None = None, tolerance=None, command: str | None = None,
             meta: Mapping[str, Any] | None = None, case=None,
             cross: Sequence[tuple[str, str]] | None = None, load_options: LoadOptions | None = None) -> Study:
    """Validate the methods on a robot along a trajectory against the references.

    Args:
        robot: a paper name (``paper-2r``), an example-robot-data name (``ur5``), a URDF path, or a
            loaded :class:`Robot`.
        trajectory: a name (``paper-path``), a CSV/JSON/YAML file, a spec dict or a spec object
            (see :mod:`dynval.trajectories.spec`).
        model: ``literal``/``uniform`` for the paper's arms (default ``literal``).
        closures: a loop-closure file for a closed-loop arm.
        methods, references: ids (default: all registered; a method that does not apply to the
            robot becomes a ``not applicable`` note of the study).
        derivatives: the scheme for CSV velocity/acceleration columns (``central``, ``spline``,
            ``paper-fd``).
        allow_limits: a URDF joint-limit violation is a warning instead of an error.
        gravity: m/s^2, world axes (default: the paper's for its arms, else (0, 0, -9.81)).
        load: a :class:`Load` or ``FRAME:FX,FY,FZ`` (N); default: the trajectory spec's ``load``, or the
            paper's RT for its arms.
        settings: complete study settings (overrides gravity and load).
        tolerance: verdict tolerances (:class:`~dynval.metrics.Tolerance`).
        command, meta: what the report records (default: the equivalent ``dynval validate`` command).
        case: the paper's case (paper trajectories only).
        cross: reference-vs-reference pairs, e.g. ``(("rnea", "lagrange"),)`` (see
            :func:`~dynval.study.cross_rows`); default :data:`DEFAULT_CROSS`, the pairs whose two
            references both run.
        load_options: how the robot's description is read (:class:`~dynval.robots.LoadOptions`: strict,
            rotor inertia, xacro packages and arguments, joint limit).

    Raises:
        DynvalError: bad robot, trajectory, option (one line naming the problem).
    """
    from .trajectories.spec import build_trajectory, resolve_trajectory

    if isinstance(load, str):
        load = parse_load(load)
    if isinstance(robot, Robot):
        rob = robot
    else:
        rob = load_robot(robot, model=model or "literal", closures=closures, **(load_options or LoadOptions()).kwargs())
    spec = resolve_trajectory(trajectory)
    spec_load = getattr(spec, "load", None)
    effective_load = load if load is not None else spec_load
    if settings is None:
        settings = default_settings(rob, gravity=gravity, load=effective_load)
    check_load_frame(rob, settings.load)
    samples = build_trajectory(rob, spec, derivatives=derivatives, allow_limits=allow_limits, case=case)
    first = next(iter(samples.values()))
    if command is None:
        command = canonical_command(robot=robot, trajectory=trajectory, model=model, closures=closures,
                                    methods=methods, references=references, derivatives=derivatives,
                                    allow_limits=allow_limits, gravity=gravity, load=load)
        command += "".join(" " + shlex.quote(w) for w in (load_options or LoadOptions()).argv())
    info: dict[str, Any] = {"title": f"dynval: {rob.name} on {first.name}",
                            "conventions": _conventions(rob, first)}
    warnings = sorted({w for s in samples.values() for w in s.extra.get("warnings", ())} | set(rob.warnings))
    if warnings:
        info["warnings"] = warnings
    if meta:
        extra = dict(meta)
        info["conventions"] = list(extra.pop("conventions", [])) + info["conventions"]
        info.update(extra)
    if cross is None:
        from .references import REFERENCES

        selected = set(REFERENCES) if references is None else set(references)
        cross = tuple(pair for pair in DEFAULT_CROSS if set(pair) <= selected)
    return run_study(rob, samples, settings=settings, methods=methods, references=references,
                     tolerance=tolerance, command=command, meta=info, cross=cross)
