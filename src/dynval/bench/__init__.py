"""Benchmarks: the time per trajectory sample of every method and reference, against bare Pinocchio.

``dynval bench`` and ``python benchmarks/run.py`` both call :func:`main` here.

What is measured, for each robot (:data:`ROBOTS`) and each N in :data:`SIZES`:

* every registered method (all its variants in one call, as a study runs them) and every registered
  reference (:data:`dynval.methods.METHODS`, :data:`dynval.references.REFERENCES`); one that does not
  apply to the arm (``NotApplicableError``) is skipped with its reason;
* the reference *pipeline* ``pipeline`` (the generalized forces with gravity and the load, and the
  kinetic energy: what the ``rnea`` and ``crba`` references compute, without their series);
* bare Pinocchio baselines, measured in the same run on the same samples: a Python loop of
  ``pin.rnea``, ``pin.rneaInParallel`` on column-stacked arrays (one thread: the *bare* baseline every
  ratio is taken against; and with the pipeline's threads), ``pin.abaInParallel``, Python loops of
  ``pin.crba`` and ``pin.aba``, and for closed-loop arms a loop of ``pin.constraintDynamics``.

The samples are a synthetic smooth trajectory (:func:`synthetic_samples`): a seeded finite Fourier series
with exact derivatives, sampled every :data:`DT` s (the paper's 1/FV), so that each sample is one paper-like
sample and an integrator's work grows with N as every other cost does. For the paper's arms it is a Fourier
series in the paper's absolute angles phi, with q, v, a mapped to Pinocchio's relative coordinates
(:mod:`dynval.coordinates`); for a closed-loop arm one period is closed by Newton and tiled (the series is
periodic, so the tiled samples are the same trajectory).

Timing: a first call at the first size (imports, caches, code generation; reported as ``first_call_s``),
then at each size ``repeats`` calls with the garbage collector off during each (as :mod:`timeit`); the
median per-sample time and its spread (quartiles, min, max) are reported. Memory: one more call under
:mod:`tracemalloc` (see :data:`MEMORY_METHOD`). A size whose one call is predicted (from the previous
size, linearly) to take longer than the budget's ``run_s``, or to allocate more than ``max_bytes``, is not
run: the item is *capped* there and the output says so.

Figures of merit are ratios taken in the same run: each item's per-sample time divided by the bare
``pin.rneaInParallel`` (one thread) per-sample time at the same N. Targets are checked in
:func:`evaluate_targets`. Absolute times on a shared machine are noisy; the machine's load average at the
start of each robot is recorded with the results.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Sequence

from ..arguments import Parser as _Parser
from ..arguments import whole_number_option
from ..errors import DynvalError, SettingsError
from ..references.batched import default_threads as batched_threads
from .common import BARE, DT, FULL, MEMORY_METHOD, PIPELINE, QUICK, QUICK_SIZES, ROBOTS, SCHEMA, SIZES, TIMER, Budget
from .measure import _error_text, _git, _robot_label, bench_robot, machine_info, versions
from .output import markdown_summary, plot, print_tables, write_json
from .paper_study import bench_paper_study
from .samples import PAPER_AMPLITUDES, head, period_samples, synthetic_samples
from .targets import evaluate_targets

# --- entry points ----------------------------------------------------------------------------------

def default_threads() -> int:

    return batched_threads()


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help=f"N = {', '.join(str(n) for n in QUICK_SIZES)} and a small time budget (about a minute)")
    p.add_argument("--robots", default=None,
                   help=f"comma-separated name[:model] (default: {','.join(ROBOTS)})")
    p.add_argument("--sizes", default=None, help="comma-separated sample counts (default: 1e2..1e6; --quick: 1e1..1e4)")
    p.add_argument("--items", default=None,
                   help="comma-separated item ids or kinds (method, reference, pipeline, baseline) to time")
    p.add_argument("--out", default="benchmarks/results", help="folder for <robot>.json and <robot>.png")
    p.add_argument("--budget", default=None,
                   help=f"the longest one call may take, s (default {FULL.run_s:g}; --quick {QUICK.run_s:g}); "
                        "an item whose next size would take longer is capped")
    p.add_argument("--threads", default=None,
                   help="threads of the references' batched Pinocchio calls (default: $DYNVAL_THREADS, else 1)")
    p.add_argument("--no-memory", dest="memory", action="store_false", help="skip the tracemalloc runs")
    p.add_argument("--no-plot", dest="plot", action="store_false", help="write no PNG")
    p.add_argument("--no-paper-study", dest="paper_study", action="store_false",
                   help="skip the timing of the full paper study")
    p.add_argument("--no-figures", dest="figures", action="store_false",
                   help="time the paper study without write_report's figures (always so with --quick)")
    p.add_argument("--verbose", action="store_true", help="log each measurement on stderr")


def _int_list(text: str, what: str) -> list[int]:

    try:
        out = [int(float(x)) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SettingsError(f"--{what}: expected comma-separated numbers, got {text!r}") from None
    if not out or any(n < 3 for n in out):
        raise SettingsError(f"--{what}: every sample count must be at least 3, got {text!r}")
    return sorted(set(out))


def run(args: argparse.Namespace) -> int:
    """Run the benchmark as parsed by :func:`add_arguments`; 0 on success."""

    # OpenMP threads that spin after a parallel call would steal the core of the next measurement
    # (effective only if Pinocchio's OpenMP runtime is not loaded yet; recorded in machine.environment)
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    sizes = _int_list(args.sizes, "sizes") if args.sizes else list(QUICK_SIZES if args.quick else SIZES)
    budget = QUICK if args.quick else FULL
    if args.budget is not None:
        try:
            run_s = float(args.budget)
        except ValueError:
            raise SettingsError(f"--budget must be a number of seconds, got {args.budget!r}") from None
        if not run_s > 0:
            raise SettingsError(f"--budget must be positive, got {args.budget!r}")
        budget = Budget(run_s=run_s, total_s=2 * run_s, max_repeats=budget.max_repeats, max_bytes=budget.max_bytes)
    if args.threads is not None:

        os.environ["DYNVAL_THREADS"] = str(whole_number_option(args.threads, "threads"))
    threads = default_threads()
    robots = [r.strip() for r in args.robots.split(",") if r.strip()] if args.robots else list(ROBOTS)
    if args.robots:  # robots asked for by name must exist (the default list reports one that does not load)
        from ..robots import resolve_robot

        for spec in robots:
            name, model, _ = _robot_label(spec)
            resolve_robot(name, model=model or "literal")
    only = [x.strip() for x in args.items.split(",") if x.strip()] if args.items else None
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def log(text: str) -> None:
        if args.verbose:
            print(text, file=sys.stderr, flush=True)

    common = {"versions": versions(), "machine": machine_info(threads), "git": _git(),
              "run": {"quick": bool(args.quick), "sizes": sizes, "budget": vars(budget), "memory": MEMORY_METHOD,
                      "timer": TIMER, "baseline": f"{BARE}, 1 thread"}}
    docs = []
    t_all = time.perf_counter()
    for spec in robots:
        t0 = time.perf_counter()
        doc = bench_robot(spec, sizes, budget, threads=threads, memory=args.memory, only=only, log=log)
        doc.update(common)
        doc["wall_s"] = time.perf_counter() - t0
        docs.append(doc)
        log(f"{doc['robot']['file']}: {doc['wall_s']:.1f} s")
    paper = None
    if args.paper_study:
        try:
            # --quick times the study without figures (drawing them takes longer than the rest of --quick)
            paper = bench_paper_study(repeats=1 if args.quick else 3, figures=args.figures and not args.quick)
        except Exception as exc:
            paper = {"error": _error_text(exc)}
        paper.update({"schema": SCHEMA, **common})
    targets = evaluate_targets(docs, paper)
    for doc in docs:
        stem = doc["robot"]["file"]
        doc["targets"] = [t for t in targets if t["robot"] == stem]
        write_json(doc, out / f"{stem}.json")
        if args.plot and doc.get("status") == "ok":
            plot(doc, out / f"{stem}.png")
    if paper is not None:
        paper["targets"] = [t for t in targets if t["id"].startswith("paper-study")]
        write_json(paper, out / "paper-study.json")
    (out / "summary.md").write_text(markdown_summary(docs, targets, paper), encoding="utf-8")
    print_tables(docs, targets, sizes, paper)
    print(f"results: {out}/ ({time.perf_counter() - t_all:.0f} s)")
    return 0


def add_subcommand(sub) -> None:
    """Add ``bench`` to the ``dynval`` subparsers (``dynval bench --quick`` ...)."""
    b = sub.add_parser("bench", help="time every method and reference per sample against bare Pinocchio "
                                     "(writes benchmarks/results/<robot>.json and .png)")
    add_arguments(b)


def main(argv: Sequence[str] | None = None) -> int:
    """``python benchmarks/run.py [options]`` (the same options as ``dynval bench``)."""

    parser = _Parser(prog="benchmarks/run.py", description=__doc__.splitlines()[0])
    add_arguments(parser)
    try:
        return run(parser.parse_args(argv))
    except DynvalError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return 2


__all__ = ["BARE", "DT", "PAPER_AMPLITUDES", "PIPELINE", "QUICK_SIZES", "ROBOTS", "SCHEMA", "SIZES", "add_arguments",
           "add_subcommand", "bench_paper_study", "bench_robot", "evaluate_targets", "head", "main", "period_samples",
           "run", "synthetic_samples"]
