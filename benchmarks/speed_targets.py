"""Issue 16's per-sample targets, measured at fixed N against bare Pinocchio in the same process, alternately.

Run: ``python benchmarks/speed_targets.py [--sizes 100,1000,10000,100000] [--repeat 5]``. Writes
``benchmarks/results/speed-targets.json`` and prints a markdown table. A measurement, not a test.

Items (CPU time per sample, ``time.process_time``, median of ``--repeat``; each item's call alternates with
its baseline's, so that both see the same machine load; the load average is recorded):

* ``method1`` on the Panda: the 12 readings, one call each on the same samples (as a study runs them),
  against bare ``pin.rneaInParallel`` (one thread, column-stacked arrays) on the same samples;
* ``lagrange`` on the Panda: the reference's series (M, C qd, g, tau with the load, T) from its warm model,
  against bare ``pin.rneaInParallel``;
* ``aba-shooting`` on the Panda: every sample interval shot from the motion (its series and targets), against
  bare ``pin.rneaInParallel``;
* ``constraint`` on the 6R2T arm: the constrained inverse dynamics (KKT, dead-point check), against a Python
  loop of ``pin.constraintDynamics`` on the same states (the issue's baseline).

The samples are :func:`dynval.bench.samples.synthetic_samples` (a seeded Fourier motion, 0.02 s apart) with the
benchmark's settings (gravity, and a 10 N load at the Panda's last frame). ``--skip-above ITEM=N`` leaves an
item out above N (default: aba-shooting above 1e4, where one call takes tens of seconds).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


def cpu(fn) -> float:
    t = time.process_time()
    fn()
    return time.process_time() - t


def items(sizes: list[int], skip: dict[str, int]):
    """(item id, robot, N, call, baseline id, baseline call) for every measured pair."""
    import pinocchio as pin

    try:  # dynval.bench is a package from d015409 on (the "before" commit has the module)
        from dynval.bench import items as bench_items
        from dynval.bench import samples as bench_samples
    except ImportError:
        from dynval import bench as bench_items
        bench_samples = bench_items
    from dynval.methods import METHODS
    from dynval.references import REFERENCES
    from dynval.robots import load_robot

    panda, sixr2t = load_robot("panda"), load_robot("paper-6r2t")
    for n in sizes:
        for item, robot in (("method1", panda), ("lagrange", panda), ("aba-shooting", panda), ("constraint", sixr2t)):
            if n > skip.get(item, n) or (item == "aba-shooting" and "aba-shooting" not in REFERENCES):
                continue
            settings = bench_samples.bench_settings(robot)
            samples = bench_samples.synthetic_samples(robot, n)
            ctx = bench_items.Context(robot, settings, 1)
            if item == "method1":
                spec = METHODS["method1"]

                def call(spec=spec, robot=robot, samples=samples, settings=settings):
                    from dynval.methods import method1

                    if hasattr(method1, "_LAST"):
                        method1._LAST = (None, None, None)  # every measured call computes its own 2T
                    return [spec.run(robot, samples, variant=v, settings=settings) for v in spec.variants]
            else:
                spec = REFERENCES[item]

                def call(spec=spec, robot=robot, samples=samples, settings=settings):
                    return spec.run(robot, samples, settings=settings)
            if item == "constraint":
                base_id, base = "pin.constraintDynamics loop", bench_items._constraint_dynamics_loop(ctx, samples)
            else:
                base_id = "pin.rneaInParallel"
                pool = pin.ModelPool(ctx.model, 1)
                q, v, a = samples.q.T, samples.v.T, samples.a.T
                out = np.empty((ctx.model.nv, n), order="F")

                def base(pool=pool, q=q, v=v, a=a, out=out):
                    pin.rneaInParallel(1, pool, q, v, a, out)
            call()  # warm: imports, the Lagrangian's model, caches
            yield item, robot.name, n, call, base_id, base


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="100,1000,10000,100000")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--skip-above", action="append", default=["aba-shooting=10000"])
    parser.add_argument("--out", default=str(RESULTS / "speed-targets.json"))
    args = parser.parse_args(argv)
    skip = {k: int(float(v)) for k, v in (s.split("=") for s in args.skip_above)}
    doc = {"schema": "dynval.bench.speed-targets/1", "repeat": args.repeat, "load_start": os.getloadavg()[0],
           "results": []}
    for item, robot, n, call, base_id, base in items([int(float(s)) for s in args.sizes.split(",")], skip):
        mine, theirs = [], []
        for _ in range(args.repeat):
            mine.append(cpu(call))
            theirs.append(cpu(base))
        m, b = statistics.median(mine) / n, statistics.median(theirs) / n
        doc["results"].append({"item": item, "robot": robot, "n": n, "cpu_per_sample_s": m, "baseline": base_id,
                               "baseline_cpu_per_sample_s": b, "ratio": m / b, "runs": mine, "baseline_runs": theirs})
        print(f"{item} ({robot}) N = {n}: {m * 1e6:.2f} us/sample, {base_id} {b * 1e6:.2f} us/sample, "
              f"ratio {m / b:.1f}", flush=True)
        doc["load_end"] = os.getloadavg()[0]
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")  # after every item: a partial run counts
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
