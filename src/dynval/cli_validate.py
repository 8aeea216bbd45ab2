"""The ``dynval validate`` and ``dynval robots`` subcommands (thin: parse, call the library, print).

``dynval validate ROBOT --trajectory SPEC [--methods ...] [--references ...] [--model ...]
[--closures FILE] [--derivatives central|spline|paper-fd] [--allow-limits] [--gravity GX,GY,GZ]
[--load FRAME:FX,FY,FZ] --out DIR`` writes the same report folder as ``dynval paper``.
``dynval robots`` lists the robot names dynval knows and whether each is available here.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Callable

from .report.figures import FIGURE_CHOICES


def _csv_list(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def add_study_arguments(p) -> None:
    """The options `validate` and `compare` share: trajectory, output, model, derivatives, limits, gravity,
    load, --force, --figures/--no-figures."""
    p.add_argument("--trajectory", required=True,
                   help="paper-path, paper-speed-law, a .csv file or a .json/.yaml spec (quintic, fourier, csv)")
    p.add_argument("--out", required=True, help="report folder to write (created atomically)")
    p.add_argument("--model", default=None, help="literal or uniform (the paper's arms only)")
    p.add_argument("--derivatives", default=None, choices=("central", "spline", "paper-fd"),
                   help="how a CSV's missing qd:/qdd: columns are computed (default central)")
    p.add_argument("--allow-limits", action="store_true",
                   help="warn instead of refusing a trajectory that leaves the URDF joint limits")
    p.add_argument("--gravity", default=None, help="GX,GY,GZ in m/s^2 (default 0,0,-9.81; the paper's arms: -y)")
    p.add_argument("--load", default=None, help="FRAME:FX,FY,FZ, a force in N (world axes) at a frame's origin")
    p.add_argument("--force", action="store_true", help="replace an existing dynval report in --out")
    p.add_argument("--figures", choices=FIGURE_CHOICES, default="default",
                   help="default: the engines, simulations and the study's own figures; all: also every error plot; "
                        "none: no figures (fastest)")
    p.add_argument("--no-figures", dest="figures", action="store_const", const="none", help="the same as --figures none")
    add_robot_arguments(p)


def add_robot_arguments(p) -> None:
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
                   help="the most joints a URDF may have (default 1000)")


def load_options(args: argparse.Namespace):
    """The :class:`~dynval.robots.LoadOptions` of the options :func:`add_robot_arguments` added."""
    from .cli import whole_number_option
    from .errors import SettingsError
    from .robots import LoadOptions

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


def add_subcommands(sub) -> None:
    """Add ``validate`` and ``robots`` to the ``dynval`` subparsers."""
    v = sub.add_parser("validate", help="any fixed-base URDF arm on a trajectory: every method against every reference")
    v.add_argument("robot", help="a URDF file, an example-robot-data name (ur5, panda, ...) or paper-2r")
    add_study_arguments(v)
    v.add_argument("--methods", type=_csv_list, default=None, help="comma-separated method ids (default: all)")
    v.add_argument("--references", type=_csv_list, default=None,
                   help="comma-separated reference ids (default: all)")
    v.add_argument("--closures", default=None, help="a loop-closure file (YAML/JSON) for a closed-loop arm")

    sub.add_parser("robots", help="list the robot names dynval knows and whether each is available")


def cmd_validate(args: argparse.Namespace) -> int:
    from .report import write_report
    from .report.files import check_target
    from .trajectories.common import JointLimitWarning
    from .validate import parse_gravity, parse_load, validate

    out = Path(args.out)
    check_target(out, force=args.force)  # fail before computing anything
    gravity = parse_gravity(args.gravity) if args.gravity is not None else None
    load = parse_load(args.load) if args.load is not None else None
    from .report.terminal import print_summary, progress

    with progress() as (status, advance):  # on stderr, and only on a terminal
        status("computing the study")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", JointLimitWarning)
            study = validate(args.robot, args.trajectory, model=args.model, closures=args.closures,
                             methods=args.methods, references=args.references, derivatives=args.derivatives,
                             allow_limits=args.allow_limits, gravity=gravity, load=load,
                             load_options=load_options(args))
        print_robot_warnings(study.robot)
        for text in sorted({str(w.message) for w in caught if issubclass(w.category, JointLimitWarning)}):
            print(f"dynval: warning: {text}", file=sys.stderr)
        for w in caught:  # anything else goes on as it came
            if not issubclass(w.category, JointLimitWarning):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        status("writing the report")
        path = write_report(study, out, force=args.force, figures=args.figures, progress=advance)
    print_summary(study, path)
    return 0


def cmd_robots(args: argparse.Namespace) -> int:
    from .robots import known_robots

    rows = known_robots()
    width = max(len(r.name) for r in rows)
    for r in rows:
        state = "available" if r.available else "missing"
        print(f"{r.name:<{width}}  {r.kind:<20}  {state:<9}  {r.file}")
    return 0


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {"validate": cmd_validate, "robots": cmd_robots}
