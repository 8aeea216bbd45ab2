"""Time the human report of the full paper study: figures (per figure and in total), report.md, report.html.

Run: ``python benchmarks/report_figures_time.py [--workers N] [--robot 2r|6r2t] [--figures default|all]
[--repeat 3] [--per-figure]``.
Prints the study time (not part of the report), then per repeat the wall time and CPU time (this process
and its drawing workers) of the figures, the slowest figures (drawn serially once, with --per-figure,
each on a new Figure), the page rendering, the number of figures and their total size, and the load
average (the machine is shared: a loaded machine inflates every number). Writes the numbers (medians
over the repeats, with min and max) to ``benchmarks/results/report-figures-<robot>[-all].json`` (``--no-save``:
not). A measurement, not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import resource
import shutil
import tempfile
import time
from pathlib import Path


def cpu() -> float:
    a = resource.getrusage(resource.RUSAGE_SELF)
    b = resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None, help="drawing processes (default: dynval's choice)")
    parser.add_argument("--robot", default="2r", choices=("2r", "6r2t"))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--figures", default="default", choices=("default", "all"),
                        help="the report's figure choice (dynval ... --figures)")
    parser.add_argument("--per-figure", action="store_true", help="also time each figure serially")
    parser.add_argument("--no-save", action="store_true", help="do not write benchmarks/results/*.json")
    args = parser.parse_args(argv)
    import matplotlib

    from dynval.paper.study import paper_study
    from dynval.report import figures as F
    from dynval.report.markdown import render_markdown
    from dynval.report.pages import render_html

    t0 = time.perf_counter()
    study = paper_study(robot={"2r": "paper-2r", "6r2t": "paper-6r2t"}.get(args.robot, args.robot))
    print(f"study ({args.robot}): {time.perf_counter() - t0:.2f} s, {len(study.rows)} rows, {len(study.series)} series")
    t_study = time.perf_counter() - t0
    workers = F.default_workers() if args.workers is None else args.workers
    load_before = os.getloadavg()
    print(f"workers: {workers}; load average before: {', '.join(f'{x:.2f}' for x in load_before)}")
    tmp = Path(tempfile.mkdtemp(prefix="dynval-bench-"))
    runs: list[dict[str, float]] = []
    try:
        for i in range(args.repeat):
            out = tmp / f"r{i}"
            c0, t0 = cpu(), time.perf_counter()
            drawn = F.write_figures(study, out / "figures", workers=workers, which=args.figures)
            t_fig, c_fig = time.perf_counter() - t0, cpu() - c0
            t0 = time.perf_counter()
            render_markdown(study, drawn)
            html = render_html(study, drawn, folder=out)
            t_pages = time.perf_counter() - t0
            files = [f for f in drawn if isinstance(f, F.FigureFile)]
            size = sum((out / f.file).stat().st_size for f in files)
            print(f"repeat {i + 1}: figures {t_fig:.2f} s wall, {c_fig:.2f} s CPU ({len(files)} drawn, "
                  f"{len(drawn) - len(files)} skipped, {size / 1e6:.1f} MB PNG); pages {t_pages:.2f} s "
                  f"(report.html {len(html) / 1e6:.1f} MB); load {os.getloadavg()[0]:.2f}")
            runs.append({"figures_wall_s": t_fig, "figures_cpu_s": c_fig, "pages_wall_s": t_pages,
                         "figures": len(files), "skipped": len(drawn) - len(files), "png_bytes": size,
                         "html_bytes": len(html), "load_after": os.getloadavg()[0]})
        if args.per_figure:
            jobs = F.figure_jobs(study, which=args.figures)
            times = []
            with F.figure_style():
                for job in jobs:
                    t0 = time.perf_counter()
                    try:
                        fig, _ = job.make()
                    except F.SkipFigure:
                        continue
                    F.save_png(fig, tmp / "one.png")
                    times.append((time.perf_counter() - t0, job.name, len(fig.axes)))
            times.sort(reverse=True)
            print(f"serial: {sum(t for t, _, _ in times):.2f} s for {len(times)} figures; slowest:")
            for t, name, n_axes in times[:10]:
                print(f"  {name:<28} {t * 1e3:7.0f} ms  ({n_axes} axes)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if runs and not args.no_save:
        def spread(key: str) -> dict[str, float]:
            v = [r[key] for r in runs]
            return {"median": statistics.median(v), "min": min(v), "max": max(v)}

        doc = {"robot": args.robot, "workers": workers, "repeats": len(runs), "study_first_s": t_study,
               "figures_wall_s": spread("figures_wall_s"), "figures_cpu_s": spread("figures_cpu_s"),
               "pages_wall_s": spread("pages_wall_s"), "figures": runs[-1]["figures"],
               "skipped": runs[-1]["skipped"], "png_bytes": runs[-1]["png_bytes"],
               "html_bytes": runs[-1]["html_bytes"], "load_before": list(load_before),
               "cpus": os.cpu_count(), "python": platform.python_version(), "matplotlib": matplotlib.__version__,
               "machine": platform.machine()}
        suffix = "" if args.figures == "default" else f"-{args.figures}"
        out = Path(__file__).parent / "results" / f"report-figures-{args.robot}{suffix}.json"
        out.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
