"""``dynval robots`` (the names dynval knows, and whether each loads here) and ``dynval check-urdf FILE``
(load a URDF with every check, and summarize it)."""

from __future__ import annotations

import argparse

from ..robots import known_robots, load_robot, load_status
from ..urdf_checks import summary_lines
from .options import add_robot_options, load_options


def add_subcommand(sub) -> None:
    sub.add_parser("robots", help="list the robot names dynval knows and whether each loads here (and why not)")
    c = sub.add_parser("check-urdf", help="load a URDF (a file or a known name) with every check, and summarize it")
    c.add_argument("robot", help="a URDF file, or a known name (paper-2r, ur5, panda, ...)")
    c.add_argument("--model", default="literal", help="literal or uniform (the paper's arms only)")
    add_robot_options(c)


def cmd_robots(args: argparse.Namespace) -> int:
    rows = known_robots()
    width = max(len(r.name) for r in rows)
    for r in rows:
        state = load_status(r.name) if r.available else "missing (not installed here)"
        print(f"{r.name:<{width}}  {r.kind:<20}  {r.file}  {state}")
    return 0


def cmd_check_urdf(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot, model=args.model, **load_options(args).kwargs())
    print("\n".join(summary_lines(robot)))
    return 0


COMMANDS = {"robots": cmd_robots, "check-urdf": cmd_check_urdf}
