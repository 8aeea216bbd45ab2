"""Wall time of the full paper study: every registered method x variant x reference, every paper
trajectory (``dynval.paper.study.TRAJECTORIES``), both samplings, no report files or figures.

Run: ``python benchmarks/paper_study_time.py [--repeat 20] [--model literal]``. Prints the import time,
the first (cold) study, then min / median / max of the warm repeats, per trajectory and in total.
A measurement, not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--model", default="literal", choices=("literal", "uniform"))
    args = parser.parse_args(argv)

    t0 = time.perf_counter()
    from dynval.methods import METHODS
    from dynval.paper.study import TRAJECTORIES, paper_study
    from dynval.references import REFERENCES

    t_import = time.perf_counter() - t0
    print(f"import dynval + pinocchio: {t_import * 1e3:.1f} ms")
    print(f"methods: {', '.join(f'{m} ({len(s.variants)})' for m, s in METHODS.items())}; "
          f"references: {', '.join(REFERENCES)}; trajectories: {', '.join(TRAJECTORIES)}")
    total_warm, total_cpu, total_cold_cpu = [], [], 0.0
    for trajectory in TRAJECTORIES:
        t0, c0 = time.perf_counter(), time.process_time()
        study = paper_study(model=args.model, trajectory=trajectory)
        cold, cold_cpu = time.perf_counter() - t0, time.process_time() - c0
        total_cold_cpu += cold_cpu
        times, cpus = [], []
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            paper_study(model=args.model, trajectory=trajectory)
            times.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        total_warm.append(statistics.median(times))
        total_cpu.append(statistics.median(cpus))
        print(f"{trajectory}: {len(study.rows)} rows, {len(study.series)} series; cold {cold * 1e3:.1f} ms "
              f"({cold_cpu * 1e3:.1f} ms CPU); warm min {min(times) * 1e3:.1f} / median "
              f"{statistics.median(times) * 1e3:.1f} / max {max(times) * 1e3:.1f} ms, CPU median "
              f"{statistics.median(cpus) * 1e3:.1f} ms ({args.repeat} runs)")
    print(f"all trajectories, warm median sum: {sum(total_warm) * 1e3:.1f} ms wall, {sum(total_cpu) * 1e3:.1f} ms CPU; "
          f"first (cold) studies: {total_cold_cpu * 1e3:.1f} ms CPU; load average {os.getloadavg()[0]:.2f}")

    # where the warm time goes, on the paper path: each method (all its variants) and each reference
    from dynval.paper.case import PAPER
    from dynval.paper.path import SAMPLINGS, paper_path
    from dynval.robots import load_robot

    robot = load_robot("paper-2r", model=args.model)
    settings = PAPER.settings()
    samples = {s: paper_path(sampling=s) for s in SAMPLINGS}

    def best(fn) -> float:
        runs = []
        for _ in range(max(3, args.repeat // 4)):
            t0 = time.perf_counter()
            fn()
            runs.append(time.perf_counter() - t0)
        return min(runs) * 1e3

    from dynval.errors import NotApplicableError

    def timed(label: str, fn) -> None:
        try:
            print(f"  {label}: {best(fn):.2f} ms")
        except NotApplicableError as exc:  # e.g. the 6R2T methods on the 2R arm
            print(f"  {label}: not applicable ({exc})")

    for mid, spec in METHODS.items():
        inp = samples.get(spec.sampling, samples["paper-fd"])
        timed(f"method {mid} ({len(spec.variants)} variants)",
              lambda: [spec.run(robot, inp, variant=v, settings=settings) for v in spec.variants])
    for rid, spec in REFERENCES.items():
        timed(f"reference {rid} ({len(samples)} samplings)",
              lambda: [spec.run(robot, s, settings=settings) for s in samples.values()])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
