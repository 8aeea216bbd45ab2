"""Sweep throughput on Dask: cases per second against the number of workers, and where the time goes.

Run: ``python benchmarks/sweep_scaling.py [--workers 1,2] [--fv 16] [--repeat 3] [--heavy] [--json out.json]``.
The sweep is the paper's 2R arm on its path at ``--fv`` speeds x 3 mass factors (0.9, 1.0, 1.1);
methods kinetostatics + method1 against rnea + crba (``--heavy``: every method and reference, the
real-world load of one case). For each worker count it measures, on a fresh LocalCluster:

* cluster start (scheduler + worker processes until the client sees them all);
* imports in the workers (the first use of dynval, Pinocchio, SciPy in a fresh worker process,
  timed inside the worker);
* the sweep proper on warm workers (``run_sweep(summary=False)``: submit, run, gather, write each
  result atomically) -> cases per second;
* scheduler round trip: no-op tasks through the same client (submit + as_completed), per task;

and once, in this process: the case itself (every case once through ``run_case``, one after the other,
no Dask, after a warm-up case; split into robot load + URDF perturbation and the study), pickling of a payload and a result document (what Dask moves), and
the client's write of one result (JSON + rename), and the tables + summary (with figures, drawn here
and on each cluster's workers).
``--saturation inf,1.1`` compares dynval's scheduler setting (every task sent to a worker at once)
with Dask's default queuing.
A measurement, not a test: nothing is asserted. The machine's load average is printed with it.

Measured on the 2-core development machine (shared with other users' test runs; medians of 2-3 runs):

* light cases (kinetostatics + method1 vs rnea + crba, 34 ms each), 72 cases, load average 1.2-3.4:
  one by one in-process 29.7 cases/s; 1 worker 23.0; 2 workers 23.1 (no gain). Per case the client
  receives and writes a 16 kB result (1.5 ms), the scheduler round trip of a no-op task is 2-3 ms,
  and the client + scheduler process competes with the two workers for the two cores: for cases this
  small the client side is the bottleneck, not the workers.
* full cases (every method and reference, 0.39 s each, 858 rows, 110 kB results), 18 cases, load
  average ~3: one by one 2.54 cases/s; 1 worker 2.13; 2 workers 3.02 (1.42x one worker).
* cluster start 0.5-0.9 s (1-2 workers); dynval's imports in a fresh worker 0.1-0.3 s (more under load);
  the summary's box plots 6-8 s for 16 twelve-panel figures (drawn on the workers when the cluster is up).
* worker-saturation inf against Dask's 1.1: no difference at low load; under a load average of 5-10
  inf gave 18-21 cases/s against 14-16 (noisy: the runs' spread is printed).
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import statistics
import tempfile
import time
from pathlib import Path


def spec_doc(n_fv: int, heavy: bool) -> dict:
    fvs = [round(20.0 + 5.0 * i, 6) for i in range(n_fv)]
    doc = {"name": "bench", "robots": ["paper-2r"], "trajectories": [{"kind": "paper-path", "vary": {"fv": fvs}}],
           "perturbations": [{"kind": "scale", "name": "mass", "mass": [0.9, 1.0, 1.1]}],
           "reports": {"worst": 0}}
    if not heavy:
        doc.update(methods=["kinetostatics", "method1"], references=["rnea", "crba"])
    return doc


def _timed_import() -> float:
    t0 = time.perf_counter()
    import dynval.sweep.task  # noqa: F401
    from dynval import methods, references  # noqa: F401
    from dynval.paper import study  # noqa: F401

    return time.perf_counter() - t0


def _noop(x):
    return x


def measure_cluster(n: int, doc: dict, tmp: Path, saturation: float = float("inf")) -> dict:
    import logging

    from distributed import Client, LocalCluster, as_completed

    from dynval.sweep import parse_sweep, run_sweep

    import dask

    t0 = time.perf_counter()
    with dask.config.set({"distributed.scheduler.worker-saturation": saturation}):  # as dynval sweep does
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
    client = Client(cluster)
    client.wait_for_workers(n)
    t_start = time.perf_counter() - t0
    try:
        imports = list(client.run(_timed_import).values())
        # the first case on each worker still pays lazy first-use costs: warm every worker with one sweep
        warm_spec = parse_sweep({**doc, "name": "warm",
                                 "trajectories": [{"kind": "paper-path", "vary": {"fv": [33.0 + i for i in range(n)]}}]})
        run_sweep(warm_spec, tmp / f"warm-{n}", scheduler=client, progress=False, summary=False)
        spec = parse_sweep(doc)
        t0 = time.perf_counter()
        outcome = run_sweep(spec, tmp / f"sweep-{n}", scheduler=client, progress=False, summary=False)
        t_sweep = time.perf_counter() - t0
        from dynval.sweep.report import write_outputs

        t0 = time.perf_counter()
        write_outputs(outcome, figures=True, client=client)  # the box plots drawn on the workers
        t_summary = time.perf_counter() - t0
        m = 200
        t0 = time.perf_counter()
        futs = [client.submit(_noop, i, pure=False) for i in range(m)]
        for _ in as_completed(futs):
            pass
        t_noop = (time.perf_counter() - t0) / m
    finally:
        client.close()
        cluster.close()
    ncases = len(outcome.cases)
    return {"workers": n, "saturation": saturation, "cases": ncases, "cluster_start_s": t_start, "worker_import_s": imports,
            "sweep_s": t_sweep, "cases_per_s": ncases / t_sweep, "noop_task_ms": 1e3 * t_noop, "summary_s": t_summary,
            "errors": len(outcome.errors)}


def measure_in_process(doc: dict, tmp: Path) -> dict:
    """Every case of the sweep once, one after the other in this process (no Dask), after one warm-up case."""
    from dynval.sweep import expand, parse_sweep
    from dynval.sweep.folder import store_result
    from dynval.sweep.task import build_study, case_robot, run_case

    cases = expand(parse_sweep(doc))
    run_case(cases[0])  # warm: imports, lazy caches
    total = []
    for c in cases:
        t0 = time.perf_counter()
        doc_ = run_case(c)
        total.append(time.perf_counter() - t0)
    robot_t, study_t = [], []
    for c in cases[: min(len(cases), 12)]:
        t0 = time.perf_counter()
        with case_robot(c) as (robot, _):
            t1 = time.perf_counter()
            build_study(c, robot)
            t2 = time.perf_counter()
        robot_t.append(t1 - t0)
        study_t.append(t2 - t1)
    payload_bytes = pickle.dumps(cases[0], protocol=5)
    t0 = time.perf_counter()
    for _ in range(200):
        pickle.loads(pickle.dumps(doc_, protocol=5))
    t_pickle = (time.perf_counter() - t0) / 200
    t0 = time.perf_counter()
    for i in range(20):
        store_result(tmp / "store", cases[i % len(cases)], doc_)
    t_store = (time.perf_counter() - t0) / 20
    return {"case_s": sum(total) / len(total), "case_median_s": statistics.median(total), "serial_s": sum(total),
            "robot_and_perturbation_s": statistics.median(robot_t), "study_s": statistics.median(study_t),
            "payload_bytes": len(payload_bytes), "result_bytes": len(pickle.dumps(doc_, protocol=5)),
            "result_rows": len(doc_["rows"]), "pickle_roundtrip_ms": 1e3 * t_pickle, "store_result_ms": 1e3 * t_store}


def _medians(trials: list[dict], saturations, counts) -> list[dict]:
    """One row per (saturation, workers): the median of every timing over the repeats (and their spread)."""
    out = []
    for sat in saturations:
        for n in counts:
            rs = [t for t in trials if t["saturation"] == sat and t["workers"] == n]
            row = dict(rs[0])
            for key in ("cluster_start_s", "sweep_s", "noop_task_ms", "summary_s"):
                row[key] = statistics.median(t[key] for t in rs)
            row["worker_import_s"] = [statistics.median(t["worker_import_s"][i] for t in rs) for i in range(n)]
            row["cases_per_s"] = row["cases"] / row["sweep_s"]
            row["cases_per_s_all"] = [t["cases_per_s"] for t in rs]
            out.append(row)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--fv", type=int, default=16, help="number of speeds FV (cases = 3 x this)")
    parser.add_argument("--heavy", action="store_true", help="every method and reference in each case")
    parser.add_argument("--saturation", default="inf",
                        help="Dask worker-saturation values to compare (dynval sweep uses inf; Dask's default 1.1)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="run every configuration this many times (interleaved); the table shows medians")
    parser.add_argument("--json", default=None, help="also write the numbers to this file")
    args = parser.parse_args(argv)
    doc = spec_doc(args.fv, args.heavy)
    counts = [int(x) for x in args.workers.split(",")]
    os.environ.setdefault("DYNVAL_CACHE", tempfile.mkdtemp(prefix="dynval-bench-cache-"))
    with tempfile.TemporaryDirectory(prefix="dynval-sweep-bench-") as tmpdir:
        tmp = Path(tmpdir)
        load0 = os.getloadavg()
        local = measure_in_process(doc, tmp)
        saturations = [float(x) for x in args.saturation.split(",")]
        trials = [measure_cluster(n, doc, tmp / f"r{rep}-s{sat}", sat) for rep in range(args.repeat)
                  for sat in saturations for n in counts]
        runs = _medians(trials, saturations, counts)
        from dynval.sweep import SweepOutcome, expand, parse_sweep
        from dynval.sweep.folder import read_result
        from dynval.sweep.report import write_outputs

        spec = parse_sweep(doc)
        cases = expand(spec)
        out = tmp / f"r0-s{saturations[0]}" / f"sweep-{counts[0]}"
        results = {c.id: read_result(out, c) for c in cases}
        outcome = SweepOutcome(out=out, spec=spec, cases=cases, results=results)
        t0 = time.perf_counter()
        write_outputs(outcome, figures=True)
        t_summary = time.perf_counter() - t0
        load1 = os.getloadavg()
    print(f"load average before/after: {load0[0]:.2f} / {load1[0]:.2f} (cores: {os.cpu_count()})")
    print(f"the cases one by one in this process, no Dask: {local['serial_s']:.2f} s, "
          f"{1 / local['case_s']:.2f} cases/s; a case {local['case_s'] * 1e3:.1f} ms on average (median "
          f"{local['case_median_s'] * 1e3:.1f} ms: robot load + URDF perturbation "
          f"{local['robot_and_perturbation_s'] * 1e3:.1f} ms, study {local['study_s'] * 1e3:.1f} ms); "
          f"{local['result_rows']} rows")
    print(f"serialization: payload {local['payload_bytes']} B, result {local['result_bytes']} B, "
          f"pickle round trip of a result {local['pickle_roundtrip_ms']:.2f} ms; client writes a result "
          f"(JSON + rename) in {local['store_result_ms']:.2f} ms")
    print(f"tables + summary with figures: {t_summary:.2f} s drawn in this process; on the cluster's workers: "
          + ", ".join(f"{r['summary_s']:.2f} s ({r['workers']} worker(s), saturation {r['saturation']})" for r in runs))
    print()
    print(f"{'workers':>7} {'satur.':>6} {'cases':>5} {'start s':>8} {'imports s (per worker)':>24} {'sweep s':>8} "
          f"{'cases/s':>8} {'speed-up':>8} {'no-op task ms':>13}")
    for r in runs:
        base = next(x for x in runs if x["saturation"] == r["saturation"])["cases_per_s"]
        imports = ", ".join(f"{x:.2f}" for x in r["worker_import_s"])
        spread = ", ".join(f"{x:.1f}" for x in r["cases_per_s_all"])
        print(f"{r['workers']:>7} {r['saturation']:>6} {r['cases']:>5} {r['cluster_start_s']:>8.2f} {imports:>24} "
              f"{r['sweep_s']:>8.2f} {r['cases_per_s']:>8.2f} {r['cases_per_s'] / base:>8.2f} {r['noop_task_ms']:>13.2f}"
              f"   (cases/s of each run: {spread})")
    for r in runs:
        per_case = r["workers"] / r["cases_per_s"]
        overhead = per_case - local["case_s"]
        print(f"{r['workers']} worker(s), saturation {r['saturation']}: {per_case * 1e3:.1f} ms of worker time per "
              f"case, of which the case itself {local['case_s'] * 1e3:.1f} ms and the rest (scheduling, transfer, "
              f"result write, CPU shared with the client and scheduler) {overhead * 1e3:.1f} ms")
    if args.json:
        Path(args.json).write_text(json.dumps({"in_process": local, "clusters": runs, "summary_s": t_summary,
                                               "load": [load0, load1]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
