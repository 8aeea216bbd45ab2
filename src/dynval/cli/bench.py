"""``dynval bench [--quick] ...``: time every method and reference per sample against bare Pinocchio
(the machinery is :mod:`dynval.bench`; ``benchmarks/run.py`` is the same command)."""

from __future__ import annotations

import argparse

from ..bench import run


def add_subcommand(sub) -> None:
    from ..bench import add_arguments  # the benchmark machinery, only for this command (start-up time)

    b = sub.add_parser("bench", help="time every method and reference per sample against bare Pinocchio "
                                     "(writes benchmarks/results/<robot>.json and .png)")
    add_arguments(b)


def cmd_bench(args: argparse.Namespace) -> int:

    return run(args)


COMMANDS = {"bench": cmd_bench}
