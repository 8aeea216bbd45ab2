"""``dynval diff A.urdf B.urdf --trajectory SPEC --out DIR [--derivatives ...] [--allow-limits] [--gravity ...]
[--load ...] [robot options]``: two descriptions of one arm side by side (:mod:`dynval.checks.diff`): the torque and mass-matrix
differences along the trajectory, the links whose parameters differ, and which difference explains most of the
torque difference. Exit 0 (a difference is the answer, not an error); 2: bad input (e.g. the joints differ)."""

from __future__ import annotations

import argparse

from ..checks.diff import diff_urdfs
from ..report.terminal import print_summary
from .options import add_output_options, add_trajectory_options, study_and_report, trajectory_options

#: How many ranked parameter changes the terminal lists.
TOP = 5


def add_subcommand(sub) -> None:
    p = sub.add_parser("diff", help="two URDFs of one arm side by side: torque and mass-matrix differences, which "
                                    "link parameters differ and which explains most")
    p.add_argument("a", help="description A (the reference): a URDF file or a robot name")
    p.add_argument("b", help="description B (compared with A): same joints, names and order")
    add_trajectory_options(p)
    add_output_options(p)


def cmd_diff(args: argparse.Namespace) -> int:
    options = trajectory_options(args)
    words = ["diff", args.a, args.b, "--trajectory", args.trajectory]
    for flag, value in (("--model", args.model), ("--derivatives", args.derivatives), ("--gravity", args.gravity),
                        ("--load", args.load)):
        if value is not None:
            words += [flag, value]
    if args.allow_limits:
        words.append("--allow-limits")
    words += options["load_options"].argv()
    holder = {}

    def compute():
        holder["diff"] = diff_urdfs(args.a, args.b, args.trajectory, argv=words, **options)
        return holder["diff"].study

    study, path = study_and_report(args, compute, what="the comparison")
    print_summary(study, path)
    for line in study.meta.findings:
        print(line)
    return 0


COMMANDS = {"diff": cmd_diff}
