"""``dynval compare ROBOT --trajectory SPEC --out DIR [--sampling LABEL] [--mujoco auto|on|off] ...``: the
engines against the independent Lagrangian (:func:`dynval.validate.compare_engines`).

Exit code 3 when the report was written but the engines disagree (:mod:`dynval.report.verdicts`): two exact
engines fed the same samples differ, which means the URDF is read differently by them or one of them is
wrong (the failing rows are printed on stderr).
"""

from __future__ import annotations

import argparse

from ..report.terminal import note_lines, print_failures, verdict_block
from ..validate import compare_engines
from .options import add_output_options, add_trajectory_options, study_and_report, trajectory_options


def add_subcommand(sub) -> None:
    c = sub.add_parser("compare", help="Pinocchio (RNEA, CRBA, nonLinearEffects) against the independent Lagrangian")
    c.add_argument("robot", help="paper-2r, an example-robot-data name (ur5, panda, ...) or a URDF file")
    add_trajectory_options(c)
    add_output_options(c)
    c.add_argument("--sampling", default=None,
                   help="which sampling of the trajectory both engines are fed (default: exact when it has one)")
    c.add_argument("--mujoco", default="auto", choices=("auto", "on", "off"),
                   help="also compare MuJoCo (auto: when the optional extra is installed)")


def cmd_compare(args: argparse.Namespace) -> int:
    options = trajectory_options(args)
    mujoco = {"auto": None, "on": True, "off": False}[args.mujoco]
    study, path = study_and_report(args, lambda: compare_engines(
        args.robot, args.trajectory, sampling=args.sampling, mujoco=mujoco, **options), what="the comparison")
    for line in verdict_block(study):
        print(line)
    counts = {v: sum(r.verdict == v for r in study.rows) for v in ("pass", "fail", "undefined")}
    print(f"{len(study.rows)} rows: {counts['pass']} pass, {counts['fail']} fail, {counts['undefined']} undefined")
    for a in study.meta.agreement:
        rel = "-" if a["max_rel_error"] is None else f"{a['max_rel_error']:.3g}"
        print(f"{a['source']} vs {a['reference']} ({a['quantities']}): max |difference| {a['max_abs_error']:.3g}, "
              f"relative to the largest value {rel}")
    for line in note_lines(study.notes):
        print(line)
    print(f"report: {path / 'report.md'}")
    return print_failures(study)  # 3 when the engines disagree


COMMANDS = {"compare": cmd_compare}
