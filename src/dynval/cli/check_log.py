"""``dynval check-log ROBOT LOG.csv --out DIR [--tolerance N*m] [--friction viscous,coulomb] [--derivatives
spline|central] [--columns MAP] [--time-scale S] [--references ...] [--gravity ...] [--load ...]``: a recorded
torque log (measured, or another simulator's) against the exact inverse dynamics on its own states
(:mod:`dynval.checks.log`). Exit 0: every joint's residual within its tolerance; 3: some joint's is not (the
report's findings say which, by how much, where); 2: bad input."""

from __future__ import annotations

import argparse

from .. import limits
from ..checks.log import FRICTION_TERMS, LOG_SCHEMES, ColumnMap, check_log
from ..report.terminal import print_failures, print_summary
from ..settings import parse_gravity, parse_load
from .options import (add_gravity_load_options, add_output_options, add_robot_options, csv_list, load_options,
                      number, study_and_report)

#: The exit code of a log that disagrees with the model.
DISAGREE = 3


def add_subcommand(sub) -> None:
    p = sub.add_parser("check-log", help="a recorded torque log against the exact inverse dynamics on its own states")
    p.add_argument("robot", help="a URDF file, an example-robot-data name (ur5, panda, ...) or paper-2r")
    p.add_argument("log", help="CSV: t, a position column per joint, tau:<joint> (optional qd:<joint>, qdd:<joint>)")
    add_output_options(p)
    p.add_argument("--tolerance", default=None,
                   help="the residual a joint may have, N*m (N for a prismatic joint), the whole criterion; "
                        "default: the study's tolerances, 1e-6 N*m and 1e-6 of the joint's torque scale, both to "
                        "be met (a measured log needs its noise level)")
    p.add_argument("--friction", type=csv_list, default=(), help=f"fit friction terms to the residual: "
                   f"{','.join(FRICTION_TERMS)} (least squares per joint, with standard errors)")
    p.add_argument("--derivatives", default=None, choices=LOG_SCHEMES,
                   help="how missing qd:/qdd: columns are estimated (default spline)")
    p.add_argument("--columns", default=None, metavar="MAP",
                   help="another tool's column names: t=COL,q=PATTERN,qd=PATTERN,qdd=PATTERN,tau=PATTERN with "
                        "{joint} (the joint's name) or {i} (its 0-based index in the robot's joint order; with "
                        "name=PATTERN, in the order the file's name columns give), e.g. a ROS export: "
                        "'t=%%time,name=field.name{i},q=field.position{i},qd=field.velocity{i},tau=field.effort{i}'")
    p.add_argument("--time-scale", default=None, help="seconds per unit of the time column (1e-9 for ns)")
    p.add_argument("--references", type=csv_list, default=None, help="comma-separated reference ids (default "
                   "rnea,lagrange)")
    p.add_argument("--allow-limits", action="store_true", help="warn instead of refusing a log beyond the joint limits")
    add_gravity_load_options(p)
    add_robot_options(p)
    limits.add_options(p, limits.SAMPLES)


def cmd_check_log(args: argparse.Namespace) -> int:
    columns = ColumnMap.parse(args.columns, time_scale=number(args.time_scale, "time-scale"))
    tolerance = number(args.tolerance, "tolerance")
    holder = {}

    def compute():
        holder["check"] = check_log(
            args.robot, args.log, columns=columns, derivatives=args.derivatives, tolerance=tolerance,
            friction=args.friction, references=args.references,
            gravity=None if args.gravity is None else parse_gravity(args.gravity),
            load=None if args.load is None else parse_load(args.load), allow_limits=args.allow_limits,
            load_options=load_options(args), argv=_words(args))
        return holder["check"].study

    study, path = study_and_report(args, compute, what="the log check")
    print_summary(study, path)
    check = holder["check"]
    for line in study.meta.findings:
        print(line)
    # 3 when the log disagrees with the model, and also when the references disagree among themselves (the
    # check cannot be trusted then: the engines' rows are named on stderr, as validate names them)
    engines = print_failures(study)
    return 0 if check.passed and engines == 0 else DISAGREE


def _words(args: argparse.Namespace) -> list[str]:
    """The words that reproduce the check (without --out and --force)."""
    words = ["check-log", args.robot, args.log]
    for flag, value in (("--tolerance", args.tolerance), ("--derivatives", args.derivatives),
                        ("--columns", args.columns), ("--time-scale", args.time_scale),
                        ("--gravity", args.gravity), ("--load", args.load)):
        if value is not None:
            words += [flag, str(value)]
    if args.friction:
        words += ["--friction", ",".join(args.friction)]
    if args.references:
        words += ["--references", ",".join(args.references)]
    if args.allow_limits:
        words.append("--allow-limits")
    return words + load_options(args).argv()


COMMANDS = {"check-log": cmd_check_log}
