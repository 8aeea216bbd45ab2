"""The paper's study as a preset: its robot, path, samplings and settings."""

from __future__ import annotations

import dataclasses
from typing import Sequence

from ..errors import SettingsError
from ..methods.method2 import REPORT_NOTES as METHOD2_NOTES
from ..references.aba import REPORT_NOTES as ABA_NOTES
from ..references.premise_method2 import REPORT_NOTES as PREMISE2_NOTES
from ..robots import load_robot
from ..settings import Servo
from ..study import ReportMeta, Study, StudyRequest, run_study
from .case import PAPER, PaperCase
from .path import speed_law_notes, speed_law_summary
from .study_6r2t import sixr2t_study

MODELS = ("literal", "uniform")
#: Reference-vs-reference rows of the paper's report: Pinocchio (and MuJoCo, when installed) against the
#: independent Lagrangian.
CROSS = (("rnea", "lagrange"), ("crba", "lagrange"), ("mujoco", "lagrange"))
TRAJECTORIES = ("paper-path", "paper-speed-law")

CONVENTIONS = (
    "Plane x-y, A = (0, 0), gravity -g*cg along y, RT pointing -y at C; joint axes along z.",
    "The paper's M1 and M2 are the generalized forces of the absolute angles phi1, phi2 (M1 balances link 1 "
    "alone about A); Pinocchio's joint torques are tau1 = M1 + M2, tau2 = M2 (virtual work).",
    "`paper-fd`: eq. 17 backward differences, omega_0 = eps_0 = 0 (so eps at k = 1 is FV*omega_1, a "
    "start-up spike the exact motion does not have).",
    "`exact`: analytic derivatives of the path; the motion is taken to be under way at k = 0; at the corner "
    "k = 50 the velocity is the left-hand limit and the acceleration is an impulse (C's velocity jumps from "
    "(-2.5, 0) to (0, 2.5) m/s), so torques there are undefined, not numbers.",
    "Inverse kinematics on the elbow-up branch (closed form; scipy from B = (1, 1) agrees to round-off).",
) + METHOD2_NOTES + PREMISE2_NOTES


def command_words(*, model: str, cg: int, rt: float, trajectory: str, urdf: str | None = None,
                  servo: Servo | None = None) -> tuple[str, ...]:
    """The words of the ``dynval paper`` command that reproduces a study (without --out: where a report is
    written is not its content)."""
    words = ["paper", "--model", model, "--cg", str(cg), "--rt", repr(rt), "--trajectory", trajectory]
    if urdf is not None:
        words += ["--urdf", urdf]
    if servo is not None and servo != Servo():
        words += ["--servo-omega-n", repr(servo.omega_n), "--servo-zeta", repr(servo.zeta),
                  "--servo-feedforward", "on" if servo.feedforward else "off"]
    return tuple(words)


def paper_study(*, model: str = "literal", cg: int = 1, rt: float | None = None, trajectory: str = "paper-path",
                methods: Sequence[str] | None = None, references: Sequence[str] | None = None,
                case: PaperCase = PAPER, urdf: str | None = None, servo: Servo | None = None,
                robot: str = "paper-2r") -> Study:
    """The paper's 2R study: both samplings of the paper's path, every method and reference.

    ``robot``: ``2r`` (default) or ``6r2t``, the paper's section-4 arm driven by two linear actuators
    (:func:`dynval.paper.study_6r2t.sixr2t_study`; ``urdf`` and ``servo`` do not apply to it).

    ``urdf`` replaces the shipped model file by a user's URDF of the same planar 2R arm (e.g. with
    changed inertias); the report then names that file. ``servo``: the PD drives of ``aba-servo``
    (default :class:`~dynval.settings.Servo`); they are recorded in the settings block.
    ``trajectory``: ``paper-path`` (eq. 17 kinematics) or ``paper-speed-law`` (eq. 16).

    Raises:
        SettingsError: unknown model, cg not 0/1, unknown trajectory.
        ModelError: the URDF does not exist, is unsafe or does not parse.
    """
    if robot == "paper-6r2t":
        if urdf is not None:
            raise SettingsError("--urdf replaces the 2R arm's file; it does not apply to --robot 6r2t", urdf=urdf)
        return sixr2t_study(model=model, cg=cg, rt=rt, trajectory=trajectory, methods=methods,
                            references=references, case=case)
    return run_study(paper_request(model=model, cg=cg, rt=rt, trajectory=trajectory, methods=methods,
                                   references=references, case=case, urdf=urdf, servo=servo, robot=robot))


def paper_request(*, model: str = "literal", cg: int = 1, rt: float | None = None, trajectory: str = "paper-path",
                  methods: Sequence[str] | None = None, references: Sequence[str] | None = None,
                  case: PaperCase = PAPER, urdf: str | None = None, servo: Servo | None = None,
                  robot: str = "paper-2r") -> StudyRequest:
    """The :class:`~dynval.study.StudyRequest` of :func:`paper_study` on the 2R arm (the same arguments), for a
    caller that adjusts it before :func:`~dynval.study.run_study` (a sweep case: its gravity, its command).

    Raises:
        SettingsError, ModelError: as :func:`paper_study`.
    """
    if robot != "paper-2r":
        raise SettingsError(f"unknown paper robot {robot!r}: choose paper-2r or paper-6r2t", robot=robot)
    if model not in MODELS:
        raise SettingsError(f"unknown model {model!r}: choose literal or uniform", model=model)
    if cg not in (0, 1):
        raise SettingsError(f"cg must be 0 or 1, got {cg!r}", cg=cg)
    if trajectory not in TRAJECTORIES:
        raise SettingsError(f"unknown trajectory {trajectory!r}: choose {', '.join(TRAJECTORIES)}",
                            trajectory=trajectory)
    robot = load_robot("paper-2r" if urdf is None else urdf, model=model)
    servo = Servo() if servo is None else servo
    settings = case.settings(cg=cg, rt=rt)
    settings = dataclasses.replace(settings, servo=servo, report={**settings.report, **servo.describe()})
    conventions = list(CONVENTIONS) + list(ABA_NOTES)
    blocks: dict = {}
    if trajectory == "paper-speed-law":
        conventions += list(speed_law_notes(case))
        blocks["speed_law"] = speed_law_summary(case)
    words = command_words(model=model, cg=cg, rt=settings.report["rt"], trajectory=trajectory,
                          urdf=None if urdf is None else robot.source, servo=servo)
    meta = ReportMeta(title=f"dynval: the paper's 2R arm ({model}) on {trajectory}", conventions=tuple(conventions),
                      # the report's figures: the paper's set, and the sample marked on every plot
                      figure_set="paper", marks=({"k": case.k_corner, "label": f"corner k = {case.k_corner}"},),
                      blocks=blocks)
    return StudyRequest(robot=robot, trajectory=trajectory, command="paper", settings=settings,
                        methods=None if methods is None else tuple(methods),
                        references=None if references is None else tuple(references),
                        argv=words, meta=meta, case=case)
