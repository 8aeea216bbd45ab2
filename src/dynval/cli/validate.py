"""``dynval validate ROBOT --trajectory SPEC --out DIR [--methods ...] [--method FILE.py:NAME ...] [--references ...]
[--model ...] [--closures FILE] [--derivatives central|spline|paper-fd] [--allow-limits] [--gravity GX,GY,GZ]
[--load FRAME:FX,FY,FZ]``: the same report folder as ``dynval paper``, for any arm.

``--method`` (repeatable) names a user's own model (:mod:`dynval.methods.user`): ``FILE.py:NAME`` runs that file's
code (the user asked for it by naming it), ``module:NAME`` imports a module, a bare ``NAME`` is an installed
package's entry point (group ``dynval.methods``). With ``--method`` and no ``--methods``, only the user's models
run (with ``--methods`` too, both)."""

from __future__ import annotations

import argparse

from ..methods.user import load_method
from ..report.terminal import print_failures, print_summary
from ..validate import validate
from .options import (add_output_options, add_selection_options, add_trajectory_options, study_and_report,
                      trajectory_options)


def add_subcommand(sub) -> None:
    v = sub.add_parser("validate", help="any fixed-base URDF arm on a trajectory: every method against every reference")
    v.add_argument("robot", help="a URDF file, an example-robot-data name (ur5, panda, ...) or paper-2r")
    add_trajectory_options(v)
    add_output_options(v)
    add_selection_options(v)
    v.add_argument("--closures", default=None, help="a loop-closure file (YAML/JSON) for a closed-loop arm")
    v.add_argument("--method", action="append", default=None, metavar="FILE.py:NAME",
                   help="a user's own model: FILE.py:NAME (runs that file), module:NAME, or an installed entry "
                        "point's NAME (group dynval.methods); repeatable; without --methods only these run")


def cmd_validate(args: argparse.Namespace) -> int:
    options = trajectory_options(args)
    methods = args.methods
    if args.method:  # the user's own models, loaded here because the user named them
        methods = list(methods or []) + [load_method(spec) for spec in args.method]
    study, path = study_and_report(args, lambda: validate(
        args.robot, args.trajectory, closures=args.closures, methods=methods, references=args.references,
        **options))
    print_summary(study, path)
    return print_failures(study)  # 3 when the engines disagree or a simulation drifts


COMMANDS = {"validate": cmd_validate}
