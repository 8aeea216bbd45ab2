"""The ``dynval compare`` subcommand (thin: parse, call :func:`dynval.crosscheck.crosscheck`, print).

``dynval compare ROBOT --trajectory SPEC [--model ...] [--derivatives ...] [--allow-limits]
[--gravity GX,GY,GZ] [--load FRAME:FX,FY,FZ] [--sampling LABEL] [--mujoco auto|on|off] [--no-figures] --out DIR`` writes a report folder
(metrics.json, series.csv, report.md) whose rows compare Pinocchio (and MuJoCo) with the Lagrangian.

Exit code 3 when the report was written but some row fails: two exact engines disagree, which means
the URDF is read differently by them or one of them is wrong (the failing rows are printed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

#: Exit code of a written report with failing rows.
EXIT_DISAGREE = 3


def add_subcommand(sub) -> None:
    c = sub.add_parser("compare", help="Pinocchio (RNEA, CRBA, nonLinearEffects) against the independent Lagrangian")
    c.add_argument("robot", help="paper-2r, an example-robot-data name (ur5, panda, ...) or a URDF file")
    from .cli_validate import add_study_arguments

    add_study_arguments(c)
    c.add_argument("--sampling", default=None,
                   help="which sampling of the trajectory both engines are fed (default: exact when it has one)")
    c.add_argument("--mujoco", default="auto", choices=("auto", "on", "off"),
                   help="also compare MuJoCo (auto: when the optional extra is installed)")


def cmd_compare(args: argparse.Namespace) -> int:
    from .crosscheck import crosscheck
    from .report import write_report
    from .report.files import check_target
    from .validate import parse_gravity, parse_load

    out = Path(args.out)
    check_target(out, force=args.force)  # fail before computing anything
    gravity = parse_gravity(args.gravity) if args.gravity is not None else None
    load = parse_load(args.load) if args.load is not None else None
    mujoco = {"auto": None, "on": True, "off": False}[args.mujoco]
    from .report.terminal import progress

    with progress() as (status, advance):  # on stderr, and only on a terminal
        status("computing the comparison")
        from .cli_validate import load_options, print_robot_warnings

        study = crosscheck(args.robot, args.trajectory, model=args.model, derivatives=args.derivatives,
                           allow_limits=args.allow_limits, gravity=gravity, load=load, sampling=args.sampling,
                           mujoco=mujoco, load_options=load_options(args))
        print_robot_warnings(study.robot)
        status("writing the report")
        path = write_report(study, out, force=args.force, figures=args.figures, progress=advance)
    counts = {v: sum(r.verdict == v for r in study.rows) for v in ("pass", "fail", "undefined")}
    print(f"{len(study.rows)} rows: {counts['pass']} pass, {counts['fail']} fail, {counts['undefined']} undefined")
    for a in study.meta.get("agreement", ()):
        rel = "-" if a["max_rel_error"] is None else f"{a['max_rel_error']:.3g}"
        print(f"{a['source']} vs {a['reference']} ({a['quantities']}): max |difference| {a['max_abs_error']:.3g}, "
              f"relative to the largest value {rel}")
    for key in sorted(study.notes):
        print(f"{key}: {study.notes[key]}")
    print(f"report: {path / 'report.md'}")
    failing = [r for r in study.rows if (r.verdict_where_defined or r.verdict) == "fail"]
    if failing:
        for r in failing[:20]:
            print(f"dynval: FAIL: {r.quantity} ({r.coordinates}, {r.sampling}): {r.source} vs {r.reference} differ by "
                  f"{r.max_abs_error:.3g} {r.unit} at k = {r.k_at_max} (relative {r.max_rel_error or 0:.3g}, "
                  f"tolerance {r.tolerance:g})", file=sys.stderr)
        if len(failing) > 20:
            print(f"dynval: FAIL: ... and {len(failing) - 20} more rows", file=sys.stderr)
        return EXIT_DISAGREE
    return 0


COMMANDS = {"compare": cmd_compare}
