"""``dynval sweep SPEC --out DIR [--scheduler URL] [--workers N] [--retry-errors] [--no-figures]`` (thin).

Runs every case of a sweep spec (:mod:`dynval.sweep.spec`) as one Dask task (:mod:`dynval.sweep.run`) and
writes the sweep folder. Exit codes: 0 every case ran; 4 the tables and summary are written but some
cases failed (their named errors are in ``cases.csv`` and the summary) or were lost; the common
codes of :mod:`dynval.cli` otherwise (2 a bad spec or option, 130 interrupted: the cases finished so
far are kept and a rerun goes on from there).
"""

from __future__ import annotations

import argparse

#: Exit code of a sweep whose tables were written but in which some cases failed or were lost.
EXIT_CASES_FAILED = 4


def add_subcommand(sub) -> None:
    s = sub.add_parser("sweep", help="many robots x trajectories x parameters on Dask, one table and one summary")
    s.add_argument("spec", help="a sweep spec (.yaml or .json): robots, trajectories, perturbations, settings")
    s.add_argument("--out", required=True, help="the sweep folder (a rerun skips the cases already in it)")
    s.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler (tcp://host:8786); default: a local cluster")
    s.add_argument("--workers", default=None, help="worker processes of the local cluster (default: the CPUs)")
    s.add_argument("--retry-errors", action="store_true", help="run the cases that failed before again")
    s.add_argument("--no-figures", dest="figures", action="store_false",
                   help="write the tables and the summary pages without box plots (faster)")


def cmd_sweep(args: argparse.Namespace) -> int:
    from .cli import whole_number_option
    from .errors import SettingsError
    from .sweep import main_summary, run_sweep

    workers = None
    if args.workers is not None:
        workers = whole_number_option(args.workers, "workers")
        if args.scheduler is not None:
            raise SettingsError("--workers is for the local cluster; with --scheduler the cluster has its own")
    outcome = run_sweep(args.spec, args.out, scheduler=args.scheduler, workers=workers,
                        retry_errors=args.retry_errors, figures=args.figures)
    main_summary(outcome)
    return EXIT_CASES_FAILED if outcome.errors or outcome.missing else 0


COMMANDS = {"sweep": cmd_sweep}
