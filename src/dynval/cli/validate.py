"""``dynval validate ROBOT --trajectory SPEC --out DIR [--methods ...] [--references ...] [--model ...]
[--closures FILE] [--derivatives central|spline|paper-fd] [--allow-limits] [--gravity GX,GY,GZ]
[--load FRAME:FX,FY,FZ]``: the same report folder as ``dynval paper``, for any arm."""

from __future__ import annotations

import argparse

from ..report.terminal import print_summary
from ..validate import validate
from .options import add_output_options, add_selection_options, add_trajectory_options, study_and_report, \
    trajectory_options


def add_subcommand(sub) -> None:
    v = sub.add_parser("validate", help="any fixed-base URDF arm on a trajectory: every method against every reference")
    v.add_argument("robot", help="a URDF file, an example-robot-data name (ur5, panda, ...) or paper-2r")
    add_trajectory_options(v)
    add_output_options(v)
    add_selection_options(v)
    v.add_argument("--closures", default=None, help="a loop-closure file (YAML/JSON) for a closed-loop arm")


def cmd_validate(args: argparse.Namespace) -> int:
    options = trajectory_options(args)
    study, path = study_and_report(args, lambda: validate(
        args.robot, args.trajectory, closures=args.closures, methods=args.methods, references=args.references,
        **options))
    print_summary(study, path)
    return 0


COMMANDS = {"validate": cmd_validate}
