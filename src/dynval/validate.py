"""The Python API of ``dynval validate`` and ``dynval compare``: keyword options -> a
:class:`~dynval.study.StudyRequest` -> :func:`~dynval.study.run_study`.

Settings. For a robot with a registered profile (the paper's arms) its settings (gravity -9.81*cg along y,
RT = 500 N pointing -y at C) unless ``gravity``/``load`` are given; for other arms gravity (0, 0, -9.81)
m/s^2 (URDF arms stand on the x-y plane, z up) and no load unless given. A load is a force (N, world axes)
at the origin of a named frame (``--load FRAME:FX,FY,FZ`` or the trajectory spec's ``load`` field).
"""

from __future__ import annotations

import os
from typing import Any, Sequence

from .errors import NotApplicableError
from .methods import Method
from .methods.user import as_method
from .metrics import Tolerance
from .robots import LoadOptions, Robot
from .settings import Load, Settings
from .study import COMPARE_REFERENCES, Study, StudyRequest, run_study


def validate(robot: str | os.PathLike[str] | Robot, trajectory: Any, *, model: str | None = None,
             closures: str | os.PathLike[str] | None = None, methods: Sequence[str | Method] | None = None,
             references: Sequence[str] | None = None, samplings: Sequence[str] | None = None,
             derivatives: str | None = None, allow_limits: bool = False,
             gravity: Sequence[float] | str | None = None, load: Load | str | None = None,
             settings: Settings | None = None, tolerance: Tolerance | None = None,
             load_options: LoadOptions | None = None) -> Study:
    """Validate the methods on a robot along a trajectory against the references (``dynval validate``).

    Args:
        robot: a paper name (``paper-2r``), an example-robot-data name (``ur5``), a URDF path, or a
            loaded :class:`Robot`.
        trajectory: a name (``paper-path``), a CSV/JSON/YAML file, a spec dict or a spec object
            (see :mod:`dynval.trajectories.spec`).
        model: ``literal``/``uniform`` for the paper's arms (default ``literal``).
        closures: a loop-closure file for a closed-loop arm.
        methods: method ids, :class:`~dynval.methods.Method` objects, or plain functions: a user's own model
            (:mod:`dynval.methods.user`: called with keyword arrays q, v, a, t (and tau), returning any of tau,
            M, h, ddq, T); default: every registered method. One that does not apply to the robot becomes a
            ``not applicable`` note of the study; a function that fails, an ``error`` note.
        references: reference ids (default: every reference that runs by default).
        samplings: the samplings to run on (default: every one the trajectory has).
        derivatives: the scheme for CSV velocity/acceleration columns (``central``, ``spline``, ``paper-fd``).
        allow_limits: a URDF joint-limit violation is a warning instead of an error.
        gravity: m/s^2, world axes (default: the paper's for its arms, else (0, 0, -9.81)).
        load: a :class:`Load` or ``FRAME:FX,FY,FZ`` (N); default: the trajectory spec's ``load``, or the
            paper's RT for its arms.
        settings: complete study settings (overrides gravity and load).
        tolerance: verdict tolerances (:class:`~dynval.metrics.Tolerance`); they reach every reference.
        load_options: how the robot's description is read (:class:`~dynval.robots.LoadOptions`: strict,
            rotor inertia, xacro packages and arguments, joint limit).

    Raises:
        DynvalError: bad robot, trajectory, option (one line naming the problem).
    """
    return run_study(_request("validate", robot, trajectory, model=model, closures=closures, methods=methods,
                              references=references, samplings=samplings, derivatives=derivatives,
                              allow_limits=allow_limits, gravity=gravity, load=load, settings=settings,
                              tolerance=tolerance, load_options=load_options))


def compare_engines(robot: str | os.PathLike[str] | Robot, trajectory: Any, *, model: str | None = None,
                    closures: str | os.PathLike[str] | None = None, sampling: str | None = None,
                    derivatives: str | None = None, allow_limits: bool = False,
                    gravity: Sequence[float] | str | None = None, load: Load | str | None = None,
                    settings: Settings | None = None, tolerance: Tolerance | None = None,
                    mujoco: bool | None = None, load_options: LoadOptions | None = None) -> Study:
    """``dynval compare``: Pinocchio (rnea or, on a closed loop, constraint; crba; nle) and MuJoCo against the
    independent Lagrangian, on every sample of ONE sampling of the trajectory (``sampling``; default
    ``exact`` when it has one, else its only one): torques, mass-matrix entries ``M_i_j``, bias forces
    ``h_i``, kinetic energy ``T`` (rows of kind ``engine``).

    ``mujoco``: None compares MuJoCo when the optional extra is installed (else a note says why not);
    True requires it; False leaves it out.

    Raises:
        DynvalError: bad robot, trajectory or option.
        NotApplicableError: ``mujoco=True`` and MuJoCo cannot be used here (not installed, a closed loop, a
            URDF it refuses).
    """

    references = tuple(r for r in COMPARE_REFERENCES if r != "mujoco")
    study = run_study(_request("compare", robot, trajectory, model=model, closures=closures, methods=(),
                               references=references if mujoco is False else None,
                               samplings=None if sampling is None else (sampling,), derivatives=derivatives,
                               allow_limits=allow_limits, gravity=gravity, load=load, settings=settings,
                               tolerance=tolerance, load_options=load_options))
    if mujoco and "mujoco" in study.notes:
        raise NotApplicableError(f"mujoco: {study.notes['mujoco']}")
    return study


def _request(command, robot, trajectory, *, tolerance: Tolerance | None, methods, references, samplings,
             gravity, **options) -> StudyRequest:
    return StudyRequest(robot=robot, trajectory=trajectory, command=command,
                        methods=None if methods is None else tuple(as_method(m) for m in methods),
                        references=None if references is None else tuple(references),
                        samplings=None if samplings is None else tuple(samplings),
                        gravity=None if gravity is None else gravity,
                        tolerance=tolerance or Tolerance(), **options)
