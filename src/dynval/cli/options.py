"""The options several commands share, declared once, and the one way a command writes a report."""

from __future__ import annotations

import argparse
import sys
import warnings
from contextlib import nullcontext
from pathlib import Path
from typing import Callable

from .. import limits
from ..arguments import Parser, csv_list, number, whole_number_option  # noqa: F401  (the commands' parsers)
from ..errors import SettingsError
from ..report import write_report
from ..report.figures import FIGURE_CHOICES, figure_choice, start_drawing
from ..report.files import check_target
from ..report.terminal import progress
from ..robots import LoadOptions
from ..settings import Servo, parse_gravity, parse_load
from ..study import Study
from ..trajectories.common import JointLimitWarning


def add_output_options(p: argparse.ArgumentParser) -> None:
    """--out, --force, --figures/--no-figures: where and how a report folder is written."""
    p.add_argument("--out", required=True, help="report folder to write (created atomically)")
    p.add_argument("--force", action="store_true", help="replace an existing dynval report in --out")
    p.add_argument("--figures", choices=FIGURE_CHOICES, default="default",
                   help="default: the engines, simulations and the study's own figures; all: also every error plot; "
                        "none: no figures (fastest)")
    p.add_argument("--no-figures", dest="figures", action="store_const", const="none", help="the same as --figures none")


def add_selection_options(p: argparse.ArgumentParser) -> None:
    """--methods, --references."""
    p.add_argument("--methods", type=csv_list, default=None, help="comma-separated method ids (default: all)")
    p.add_argument("--references", type=csv_list, default=None,
                   help="comma-separated reference ids (default: all)")


def add_trajectory_options(p: argparse.ArgumentParser) -> None:
    """The options of a study on any arm (validate, compare): trajectory, model, derivatives, limits,
    gravity, load, and how the robot's description is read (:func:`add_robot_options`)."""
    p.add_argument("--trajectory", required=True,
                   help="paper-path, paper-speed-law, a .csv file or a .json/.yaml spec (quintic, fourier, csv)")
    p.add_argument("--model", default=None, help="literal or uniform (the paper's arms only)")
    p.add_argument("--derivatives", default=None, choices=("central", "spline", "paper-fd"),
                   help="how a CSV's missing qd:/qdd: columns are computed (default central)")
    p.add_argument("--allow-limits", action="store_true",
                   help="warn instead of refusing a trajectory that leaves the URDF joint limits")
    add_gravity_load_options(p)
    add_robot_options(p)
    limits.add_options(p, limits.SAMPLES, limits.HARMONICS, limits.EVALUATIONS)


def add_gravity_load_options(p: argparse.ArgumentParser) -> None:
    """--gravity, --load: the settings a study's references compute with."""
    p.add_argument("--gravity", default=None, help="GX,GY,GZ in m/s^2 (default 0,0,-9.81; the paper's arms: -y)")
    p.add_argument("--load", default=None, help="FRAME:FX,FY,FZ, a force in N (world axes) at a frame's origin")


def add_robot_options(p: argparse.ArgumentParser) -> None:
    """The options of how a robot description is read (:class:`~dynval.robots.LoadOptions`)."""
    p.add_argument("--strict", action="store_true",
                   help="refuse what is otherwise tolerated with a warning (an undeclared world link, a link that "
                        "is no rigid body on its own although its merged body is)")
    p.add_argument("--no-rotor-inertia", dest="rotor_inertia", action="store_false",
                   help="leave out the file's rotor inertias (drake:rotor_inertia x gear_ratio^2, armature): "
                        "the bare rigid bodies")
    p.add_argument("--package-dir", action="append", default=[], metavar="NAME=PATH",
                   help="a xacro file's $(find NAME) folder (repeatable; ROS_PACKAGE_PATH is searched too)")
    p.add_argument("--xacro-arg", action="append", default=[], metavar="NAME:=VALUE",
                   help="a xacro file's $(arg NAME) value (repeatable)")
    p.add_argument("--max-joints", default=None, metavar="N",
                   help="the most joints a URDF may have (default 200: a study's memory grows as the cube "
                        "of the joints)")


def load_options(args: argparse.Namespace) -> LoadOptions:
    """The :class:`~dynval.robots.LoadOptions` of the options :func:`add_robot_options` added."""
    def pairs(values: list[str], sep: str, option: str) -> tuple[tuple[str, str], ...]:
        out = []
        for text in values:
            name, found, value = text.partition(sep)
            if not found or not name.strip() or not value.strip():
                raise SettingsError(f"--{option} must be NAME{sep}VALUE, got {text!r}", option=option)
            out.append((name.strip(), value.strip()))
        return tuple(out)

    limit = None if args.max_joints is None else whole_number_option(args.max_joints, "max-joints")
    return LoadOptions(strict=args.strict, rotor_inertia=args.rotor_inertia,
                       package_dirs=pairs(args.package_dir, "=", "package-dir"),
                       xacro_args=pairs(args.xacro_arg, ":=", "xacro-arg"), max_joints=limit)


def print_robot_warnings(robot) -> None:
    """What the URDF checks tolerated, one ``dynval: warning:`` line each on stderr."""
    for text in robot.warnings:
        print(f"dynval: warning: {text}", file=sys.stderr)


def add_servo_options(p: argparse.ArgumentParser) -> None:
    """--servo-*: the PD drives of the aba-servo reference."""
    p.add_argument("--servo-omega-n", default=None,
                   help="aba-servo: natural frequency of the joint PD loops, rad/s (default 20)")
    p.add_argument("--servo-zeta", default=None, help="aba-servo: damping ratio of the joint PD loops (default 1)")
    p.add_argument("--servo-feedforward", choices=("on", "off"), default="on",
                   help="aba-servo: add the plan's RNEA torque to the PD torque (default on)")


def servo(args: argparse.Namespace) -> Servo:
    """The aba-servo drives from --servo-* (defaults: :class:`~dynval.settings.Servo`'s)."""
    base = Servo()
    omega_n = number(args.servo_omega_n, "servo-omega-n")
    zeta = number(args.servo_zeta, "servo-zeta")
    return Servo(omega_n=base.omega_n if omega_n is None else omega_n, zeta=base.zeta if zeta is None else zeta,
                 feedforward=args.servo_feedforward == "on")


def trajectory_options(args: argparse.Namespace) -> dict:
    """The keyword options of :func:`dynval.validate.validate` from :func:`add_trajectory_options`' flags."""
    return dict(model=args.model, derivatives=args.derivatives, allow_limits=args.allow_limits,
                gravity=None if args.gravity is None else parse_gravity(args.gravity),
                load=None if args.load is None else parse_load(args.load), load_options=load_options(args))


def study_and_report(args: argparse.Namespace, compute: Callable[[], Study], *, what: str = "the study"
                     ) -> tuple[Study, Path]:
    """Check ``--out`` (before computing anything), compute the study, write the report folder.

    Warnings the study triggers that a user should read (a joint limit left with --allow-limits...) are
    printed once each as ``dynval: warning: ...`` on stderr.
    """

    out = Path(args.out)
    check_target(out, force=args.force)  # fail before computing anything
    # the figures' first drawing process imports matplotlib while the study is computed (on the other CPU)
    drawing = start_drawing() if figure_choice(args.figures) != "none" else None
    with drawing or nullcontext(), progress() as (status, advance):  # on stderr, and only on a terminal
        status(f"computing {what}")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", JointLimitWarning)
            study = compute()
        for text in sorted({str(w.message) for w in caught if issubclass(w.category, JointLimitWarning)}):
            print(f"dynval: warning: {text}", file=sys.stderr)
        for w in caught:  # anything else goes on as it came
            if not issubclass(w.category, JointLimitWarning):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        print_robot_warnings(study.robot)
        status("writing the report")
        path = write_report(study, out, force=args.force, figures=args.figures, progress=advance, drawing=drawing)
    return study, path
