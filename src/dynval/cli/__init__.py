"""The command line, ``dynval COMMAND ...``: thin. Parse, build the request, call the library, print,
map errors to exit codes. One module per command; the options several commands share are declared once
(:mod:`dynval.cli.options`).

Exit codes: 0 success; 2 bad input (a DynvalError or a bad option: one line on stderr, no traceback);
1 an unexpected error (a bug: a short message and a hint; the traceback only with ``--debug``);
130 interrupted; 3 ``dynval compare`` wrote its report but two exact engines disagree (failing rows), or
``dynval check-log`` wrote its report but a joint's residual is beyond its tolerance;
4 ``dynval sweep`` wrote its tables but some cases failed or were lost; 5 ``dynval sweep`` lost its Dask
cluster (partial tables and summary written).
"""

from __future__ import annotations

import argparse
import re
import sys
import warnings
from typing import Sequence

from .. import limits
from ..errors import DynvalError, DynvalWarning
from . import bench, check_log, compare, diff, paper, robots, sweep, validate
from .options import Parser

#: The command modules, in the order ``dynval --help`` lists them.
MODULES = (paper, robots, bench, validate, compare, check_log, diff, sweep)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="dynval", description="Check dynamics methods against exact rigid-body dynamics.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of unexpected errors")
    sub = parser.add_subparsers(dest="command", parser_class=Parser)
    for module in MODULES:
        module.add_subcommand(sub)
    for subparser in sub.choices.values():  # --debug after the subcommand too; SUPPRESS keeps the top one
        try:
            subparser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        except argparse.ArgumentError:
            pass  # the subcommand has its own --debug
    return parser


COMMANDS = {name: fn for module in MODULES for name, fn in module.COMMANDS.items()}


def main(argv: Sequence[str] | None = None) -> int:
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        """A :class:`DynvalWarning` as one ``dynval: warning:`` line; any other warning as Python shows it."""
        if issubclass(category, DynvalWarning):
            print(f"dynval: warning: {' '.join(str(message).split())}", file=sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    saved = limits.snapshot()  # --max-samples etc. hold for this run only
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", DynvalWarning)  # said, never raised (also under -W error)
            warnings.showwarning = show
            return _main(argv)
    finally:
        limits.restore(saved)


#: An option's value that starts with a minus sign and a digit or point (``--rt -1e3``, ``--gravity -9.81,0,0``)
#: or is a negative non-finite number (``--rt -inf``, refused by the option's own check as not finite):
#: argparse takes only plain negative numbers (-500, -.5) for values and anything else for an option.
_NEGATIVE_VALUE = re.compile(r"-(\.?[0-9]|(inf|infinity|nan)(,|$))", re.IGNORECASE)


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--opt -1e3`` -> ``--opt=-1e3`` (no dynval option starts with a minus and a digit, so such a word is
    always a value; given to an option without a value, argparse still refuses it, in one line)."""
    out: list[str] = []
    for word in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE_VALUE.match(word):
            out[-1] = f"{out[-1]}={word}"
        else:
            out.append(word)
    return out


def _main(argv: Sequence[str] | None) -> int:
    argv = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    debug = "--debug" in argv
    try:
        args = build_parser().parse_args(argv)
        debug = debug or bool(getattr(args, "debug", False))  # also an abbreviation such as --deb
        limits.apply_options(args)
        if args.command is None:
            build_parser().print_help()
            return 2
        return COMMANDS[args.command](args)
    except DynvalError as exc:
        print(f"dynval: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("dynval: interrupted (a report folder is never left half-written)", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (`dynval ... | head`): stop quietly
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the final flush does not complain either
        return 141
    except Exception as exc:  # a bug: say so briefly
        if debug:
            import traceback

            traceback.print_exc()
        print(f"dynval: internal error: {type(exc).__name__}: {' '.join(str(exc).split())} "
              "(this is a bug in dynval; rerun with --debug and report it)", file=sys.stderr)
        return 1
