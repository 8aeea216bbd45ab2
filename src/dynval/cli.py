"""The command line: ``dynval paper ...``. Thin: parse, call the library, print, map errors to exit codes.

Exit codes: 0 success; 2 bad input (a DynvalError or a bad option: one line on stderr, no traceback);
1 an unexpected error (a bug: a short message and a hint; the traceback only with ``--debug``);
130 interrupted; 3 ``dynval compare`` wrote its report but two exact engines disagree (failing rows);
4 ``dynval sweep`` wrote its tables but some cases failed or were lost; 5 ``dynval sweep`` lost its Dask
cluster (partial tables and summary written).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Sequence

from .errors import DynvalError, DynvalWarning, SettingsError
from .report.figures import FIGURE_CHOICES


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line (exit 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise SettingsError(f"{self.prog}: {message}")


def _csv_list(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="dynval", description="Check dynamics methods against exact rigid-body dynamics.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of unexpected errors")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    p = sub.add_parser("paper", help="the paper's 2R arm on the paper's path: every method against every reference")
    p.add_argument("--out", required=True, help="report folder to write (created atomically)")
    p.add_argument("--model", default="literal", help="literal (the paper's printed inertias) or uniform (m*L^2/12)")
    p.add_argument("--cg", default="1", help="gravity switch: 1 (vertical plane) or 0 (horizontal)")
    p.add_argument("--rt", default=None, help="technological resistance RT at C, N (default: the paper's 500)")
    p.add_argument("--trajectory", default="paper-path",
                   help="paper-path (eq. 17 kinematics) or paper-speed-law (eq. 16's constant-modulus speeds)")
    p.add_argument("--urdf", default=None, help="a URDF of the paper's 2R arm to use instead of the shipped one")
    p.add_argument("--robot", default="2r",
                   help="2r (the paper's arm with rotary motors) or 6r2t (section 4: driven by two linear actuators)")
    p.add_argument("--methods", type=_csv_list, default=None, help="comma-separated method ids (default: all)")
    p.add_argument("--references", type=_csv_list, default=None, help="comma-separated reference ids (default: all)")
    p.add_argument("--servo-omega-n", default=None,
                   help="aba-servo: natural frequency of the joint PD loops, rad/s (default 20)")
    p.add_argument("--servo-zeta", default=None, help="aba-servo: damping ratio of the joint PD loops (default 1)")
    p.add_argument("--servo-feedforward", choices=("on", "off"), default="on",
                   help="aba-servo: add the plan's RNEA torque to the PD torque (default on)")
    p.add_argument("--force", action="store_true", help="replace an existing dynval report in --out")
    p.add_argument("--figures", choices=FIGURE_CHOICES, default="default",
                   help="default: the engines, simulations and the study's own figures; all: also every error plot; "
                        "none: no figures (fastest)")
    p.add_argument("--no-figures", dest="figures", action="store_const", const="none", help="the same as --figures none")

    c = sub.add_parser("check-urdf", help="load a URDF (a file or a known name) with every check, and summarize it")
    c.add_argument("robot", help="a URDF file, or a known name (paper-2r, ur5, panda, ...)")
    c.add_argument("--model", default="literal", help="literal or uniform (the paper's arms only)")
    from .cli_validate import add_robot_arguments

    add_robot_arguments(c)

    from .bench import add_subcommand as add_bench  # bench

    add_bench(sub)
    from .cli_validate import add_subcommands  # validate, robots

    add_subcommands(sub)
    from .cli_compare import add_subcommand as add_compare  # compare

    add_compare(sub)
    from .cli_sweep import add_subcommand as add_sweep  # sweep

    add_sweep(sub)

    for subparser in sub.choices.values():  # --debug after the subcommand too; SUPPRESS keeps the top one
        try:
            subparser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        except argparse.ArgumentError:
            pass  # the subcommand has its own --debug
    return parser


def _number(text: str | None, name: str) -> float | None:
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        raise SettingsError(f"--{name} must be a number, got {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise SettingsError(f"--{name} must be finite, got {text!r}")
    return value


def whole_number_option(text: str, name: str) -> int:
    """The value of ``--name`` as a whole number >= 1, else a SettingsError (e.g. --threads, --workers)."""
    try:
        value = int(text)
    except ValueError:
        raise SettingsError(f"--{name} must be a whole number, got {text!r}") from None
    if value < 1:
        raise SettingsError(f"--{name} must be >= 1, got {value}")
    return value


def _servo(args: argparse.Namespace):
    """The aba-servo drives from --servo-* (defaults: :class:`~dynval.settings.Servo`'s)."""
    from .settings import Servo

    base = Servo()
    omega_n = _number(args.servo_omega_n, "servo-omega-n")
    zeta = _number(args.servo_zeta, "servo-zeta")
    return Servo(omega_n=base.omega_n if omega_n is None else omega_n, zeta=base.zeta if zeta is None else zeta,
                 feedforward=args.servo_feedforward == "on")


def _cmd_paper(args: argparse.Namespace) -> int:
    from .paper.study import paper_study
    from .report import write_report
    from .report.files import check_target
    from pathlib import Path

    if args.cg not in ("0", "1"):
        raise SettingsError(f"--cg must be 0 or 1, got {args.cg!r}")
    out = Path(args.out)
    check_target(out, force=args.force)  # fail before computing anything
    from .report.terminal import print_summary, progress

    with progress() as (status, advance):  # on stderr, and only on a terminal
        status("computing the study")
        study = paper_study(model=args.model, cg=int(args.cg), rt=_number(args.rt, "rt"),
                            trajectory=args.trajectory, methods=args.methods, references=args.references,
                            urdf=args.urdf, servo=_servo(args), robot=args.robot)
        status("writing the report")
        path = write_report(study, out, force=args.force, figures=args.figures, progress=advance)
    print_summary(study, path)
    return 0


def _cmd_check_urdf(args: argparse.Namespace) -> int:
    from .robots import load_robot
    from .urdf_checks import summary_lines

    from .cli_validate import load_options

    robot = load_robot(args.robot, model=args.model, **load_options(args).kwargs())
    print("\n".join(summary_lines(robot)))
    return 0


def _validate_commands() -> dict:
    from .cli_validate import COMMANDS

    return COMMANDS


def main(argv: Sequence[str] | None = None) -> int:
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        """A :class:`DynvalWarning` as one ``dynval: warning:`` line; any other warning as Python shows it."""
        if issubclass(category, DynvalWarning):
            print(f"dynval: warning: {' '.join(str(message).split())}", file=sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("always", DynvalWarning)  # said, never raised (also under -W error)
        warnings.showwarning = show
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        args = build_parser().parse_args(argv)
        debug = debug or bool(getattr(args, "debug", False))  # also an abbreviation such as --deb
        if args.command is None:
            build_parser().print_help()
            return 2
        if args.command == "bench":
            from .bench import run as run_bench

            return run_bench(args)
        from .cli_compare import COMMANDS as compare_commands
        from .cli_sweep import COMMANDS as sweep_commands

        return {"paper": _cmd_paper, "check-urdf": _cmd_check_urdf, **_validate_commands(),
                **compare_commands, **sweep_commands}[args.command](args)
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
