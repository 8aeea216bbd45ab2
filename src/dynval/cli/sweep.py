"""``dynval sweep SPEC --out DIR [--scheduler URL] [--workers N] [--retry-errors] [--no-figures] [--verbose]``
and ``dynval sweep SPEC --case KEY --out DIR`` (one case alone) (thin).

Runs every case of a sweep spec (:mod:`dynval.sweep.spec`, docs/sweep-spec.md) as one Dask task
(:mod:`dynval.sweep.run`) and writes the sweep folder. Exit codes:

* 0: every case ran;
* 4: the tables and the summary are written, but some cases failed (their named errors are in
  ``cases.csv`` and the summary) or were lost with their workers (a rerun runs them);
* 5: the cluster was lost (the scheduler went away, or no worker was left): the finished cases are
  kept, the tables and the summary are written for them, the missing ones listed; a rerun finishes;
* 130: interrupted (Ctrl-C, SIGTERM): the same, then stop;
* 2: a bad spec or option (one line), as every command.

With ``--case KEY`` (a key or id of ``sweep.json``) the one case runs alone, in this process without
Dask, and its full report folder is written to ``--out`` (0, or 4 when the case fails).
"""

from __future__ import annotations

import argparse
import sys

from .. import limits
from ..errors import ClusterLostError, SettingsError, SweepInterrupted
from .options import whole_number_option

#: Exit code of a sweep whose tables were written but in which some cases failed or were lost.
EXIT_CASES_FAILED = 4
#: Exit code of a sweep that lost its cluster (partial tables and summary written).
EXIT_CLUSTER_LOST = 5
#: Exit code of an interrupted sweep (partial tables and summary written).
EXIT_INTERRUPTED = 130


def add_subcommand(sub) -> None:
    s = sub.add_parser("sweep", help="many robots x trajectories x parameters on Dask, one table and one summary")
    s.add_argument("spec", help="a sweep spec (.yaml or .json): robots, trajectories, perturbations, settings")
    s.add_argument("--out", required=True, help="the sweep folder (a rerun skips the cases already in it); "
                                                "with --case, the case's report folder")
    s.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler (tcp://host:8786); default: a local cluster")
    s.add_argument("--workers", default=None, help="worker processes of the local cluster (default: the CPUs)")
    s.add_argument("--retry-errors", action="store_true", help="run the cases that failed before again")
    s.add_argument("--no-figures", dest="figures", action="store_false",
                   help="write the tables and the summary pages without figures (faster)")
    s.add_argument("--case", default=None, help="run this one case (its key in sweep.json) alone, without Dask")
    s.add_argument("--force", action="store_true", help="with --case: replace an existing report in --out")
    s.add_argument("--verbose", action="store_true", help="let Dask's logs and tracebacks through")
    limits.add_options(s, limits.SWEEP_CASES, limits.SAMPLES, limits.HARMONICS, limits.EVALUATIONS)


def cmd_sweep(args: argparse.Namespace) -> int:
    from ..sweep import main_summary, run_sweep  # start-up time: Dask, Pinocchio... only when a sweep runs
    from ..sweep.run import quiet_dask, run_one  # the same

    if args.case is not None:
        case, doc, folder = run_one(args.spec, args.case, args.out, figures=args.figures, force=args.force)
        if folder is None:
            print(f"case {case.key}: {doc['error']['type']}: {doc['error']['message']}", file=sys.stderr)
            return EXIT_CASES_FAILED
        print(f"case {case.key} ({case.id}): {len(doc['rows'])} rows; report: {folder}")
        return 0
    quiet_dask(args.verbose)  # for the whole command: a lost scheduler's client logs on after the sweep
    workers = None
    if args.workers is not None:
        workers = whole_number_option(args.workers, "workers")
        if args.scheduler is not None:
            raise SettingsError("--workers is for the local cluster; with --scheduler the cluster has its own")
    try:
        outcome = run_sweep(args.spec, args.out, scheduler=args.scheduler, workers=workers,
                            retry_errors=args.retry_errors, figures=args.figures, verbose=args.verbose)
    except ClusterLostError as exc:
        if args.verbose:
            import traceback

            traceback.print_exc()
        print(f"dynval: error: {exc}", file=sys.stderr)
        return EXIT_CLUSTER_LOST
    except SweepInterrupted as exc:
        o = exc.outcome
        print(f"dynval: interrupted: {len(o.results)} of {len(o.cases)} cases finished and kept, "
              f"{len(o.missing)} missing; partial tables and summary in {o.out} (rerun the same command to go on)",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    main_summary(outcome)
    return EXIT_CASES_FAILED if outcome.errors or outcome.missing else 0


COMMANDS = {"sweep": cmd_sweep}
