"""``dynval paper --out DIR [--robot 2r|6r2t] [--model literal|uniform] [--cg 0|1] [--rt N] ...``: the
paper's study (every method and reading against every reference), the paper's preset of the front door."""

from __future__ import annotations

import argparse

from .. import limits
from ..errors import SettingsError
from ..paper.study import paper_study
from ..report.terminal import print_failures, print_summary
from .options import add_output_options, add_selection_options, add_servo_options, number, servo, study_and_report


#: ``--robot``'s values -> the robots' ids (the CLI's short names; everywhere else a robot has one id)
ROBOTS = {"2r": "paper-2r", "6r2t": "paper-6r2t"}


def add_subcommand(sub) -> None:
    p = sub.add_parser("paper", help="the paper's 2R arm on the paper's path: every method against every reference")
    add_output_options(p)
    p.add_argument("--model", default="literal", help="literal (the paper's printed inertias) or uniform (m*L^2/12)")
    p.add_argument("--cg", default="1", help="gravity switch: 1 (vertical plane) or 0 (horizontal)")
    p.add_argument("--rt", default=None, help="technological resistance RT at C, N (default: the paper's 500)")
    p.add_argument("--trajectory", default="paper-path",
                   help="paper-path (eq. 17 kinematics) or paper-speed-law (eq. 16's constant-modulus speeds)")
    p.add_argument("--urdf", default=None, help="a URDF of the paper's 2R arm to use instead of the shipped one")
    p.add_argument("--robot", default="2r",
                   help="2r (the paper's arm with rotary motors) or 6r2t (section 4: driven by two linear actuators)")
    add_selection_options(p)
    add_servo_options(p)


def cmd_paper(args: argparse.Namespace) -> int:
    if args.cg not in ("0", "1"):
        raise SettingsError(f"--cg must be 0 or 1, got {args.cg!r}")
    rt = number(args.rt, "rt")
    if rt is not None:
        limits.check_magnitude([rt], limit=limits.MAX_FORCE, what="--rt (the resistance at C)", unit="N")
    drives = servo(args)
    study, path = study_and_report(args, lambda: paper_study(
        model=args.model, cg=int(args.cg), rt=rt, trajectory=args.trajectory, methods=args.methods,
        references=args.references, urdf=args.urdf, servo=drives, robot=ROBOTS.get(args.robot, args.robot)))
    print_summary(study, path)
    return print_failures(study)  # 3 when the engines disagree or a simulation drifts


COMMANDS = {"paper": cmd_paper}
