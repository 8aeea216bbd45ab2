"""Sweep throughput on Dask: cases per second against the number of workers, and where the time goes.

Run: ``python benchmarks/sweep_scaling.py [--workers 1,2] [--fv 16] [--repeat 3] [--heavy] [--json out.json]``,
or ``python benchmarks/sweep_scaling.py --held-out [--repeat 2] [--json out.json]`` (below).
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

``--held-out``: the kind of sweep issue 19 measured (not the one the code was tuned on): the paper's 2R
arm (both models, RT 0 and 500 N) on its path, the UR5 and the Panda on a quintic reach and a random
Fourier draw, masses +-5 %, every method and reference that applies (full cases), the worst-case reports
and the summary with figures: ``run_sweep`` whole, on a warm LocalCluster of 1 and of 2 workers (warm:
dynval imported and the Lagrangian disk cache filled), repeats interleaved. For each it prints the wall
time, the cases' median wall and CPU time (``runs.csv``), and the load average; and, once, what the
worst-case reports cost when they are computed again (the old way) instead of written from the studies
kept on the workers.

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

``--held-out`` (16 full cases: 0.95-1.24 s of CPU each, 858-1207 rows; 10 worst-case reports; 8 summary
figures; repeats in ABBA order), measured 2026-12-17 09:18-09:23 UTC on a quiet machine (load average 1.3-1.9;
``benchmarks/results/sweep-held-out.json``): 1 worker 34.2, 35.2, 34.9, 35.6 s, 2 workers 21.3, 20.3, 19.9,
20.8 s - 1.70x on the medians, 1.60-1.75x per repeat (the goal of issue 19: >= 1.7x). A case's CPU time is
1.07-1.11 s alone and 1.23-1.31 s with two workers running, one BLAS/OpenMP/Pinocchio thread per worker. The
worst-case reports written from the studies kept on the workers instead of computing their cases again (the old
way: 23.5 s). The machine's speed drifts (the same run took 34 s and 64 s within an hour): compare repeats whose
cases' CPU sums agree.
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


UR5_START = {"shoulder_pan_joint": 0.0, "shoulder_lift_joint": -1.2, "elbow_joint": 1.0, "wrist_1_joint": -0.8,
             "wrist_2_joint": 0.5, "wrist_3_joint": 0.0}
UR5_GOAL = {"shoulder_pan_joint": 1.0, "shoulder_lift_joint": -0.6, "elbow_joint": 1.8, "wrist_1_joint": -1.5,
            "wrist_2_joint": 1.0, "wrist_3_joint": 0.6}
PANDA_START = {"panda_joint1": 0.0, "panda_joint2": -0.5, "panda_joint3": 0.0, "panda_joint4": -2.0,
               "panda_joint5": 0.0, "panda_joint6": 1.5, "panda_joint7": 0.7, "panda_finger_joint1": 0.02,
               "panda_finger_joint2": 0.02}
PANDA_GOAL = {"panda_joint1": 1.0, "panda_joint2": 0.3, "panda_joint3": 0.5, "panda_joint4": -1.2,
              "panda_joint5": 0.6, "panda_joint6": 2.2, "panda_joint7": -0.3, "panda_finger_joint1": 0.035,
              "panda_finger_joint2": 0.035}


def held_out_doc(samples: int = 41) -> dict:
    """The held-out sweep (module docstring): 16 full cases."""
    arms = {"methods": ["method1"]}  # the paper's methods do not apply to them
    reach = {"kind": "quintic", "name": "reach", "duration": 2.0, "samples": samples}
    return {"name": "held-out",
            "robots": ["paper-2r", {"robot": "paper-2r", "model": "uniform"}, {"robot": "ur5", **arms},
                       {"robot": "panda", **arms}],
            "trajectories": [
                {"kind": "paper-path", "robots": ["paper-2r"]},
                {**reach, "robots": ["ur5"], "start": UR5_START, "goal": UR5_GOAL},
                {**reach, "robots": ["panda"], "start": PANDA_START, "goal": PANDA_GOAL},
                {"kind": "random-fourier", "name": "excite", "robots": ["ur5", "panda"], "seed": 19, "count": 1,
                 "harmonics": 2, "amplitude": {"revolute": 0.3, "prismatic": 0.01}, "base_frequency": 0.5,
                 "duration": 2.0, "samples": samples}],
            "perturbations": [{"kind": "scale", "name": "mass", "mass": [0.95, 1.05], "inertia": "mass"}],
            "settings": {"rt": [0.0, 500.0]}, "reports": {"worst": 2, "max_figures": 8}}


def _warm_worker() -> float:
    """Imports and one robot load per arm in a worker (the first use of each costs seconds)."""
    t0 = time.perf_counter()
    import dynval.sweep.task  # noqa: F401
    from dynval.robots import load_robot

    for name in ("paper-2r", "ur5", "panda"):
        load_robot(name)
    return time.perf_counter() - t0


def _median(xs):
    return statistics.median(xs) if xs else float("nan")


def measure_held_out(n: int, doc: dict, tmp: Path) -> dict:
    """``run_sweep`` whole (cases, worst-case reports, tables, summary with figures) on a warm cluster of n."""
    import csv
    import logging

    import dask
    from distributed import Client, LocalCluster

    from dynval.sweep import parse_sweep, run_sweep
    from dynval.sweep.run import _ignore_sigint_plugin, local_cluster_config

    with dask.config.set(local_cluster_config()):  # as dynval sweep does
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.CRITICAL + 1)
    client = Client(cluster)
    client.register_plugin(_ignore_sigint_plugin())
    try:
        client.wait_for_workers(n)
        warm = list(client.run(_warm_worker).values())
        threads = list(client.run(lambda: {k: os.environ.get(k) for k in ("OMP_NUM_THREADS",
                                                                          "OPENBLAS_NUM_THREADS")}).values())
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        outcome = run_sweep(parse_sweep(doc), tmp / f"held-{n}", scheduler=client, progress=False, on_event=None)
        wall = time.perf_counter() - t0
        load1 = os.getloadavg()[0]
    finally:
        client.close()
        cluster.close()
    with open(tmp / f"held-{n}" / "runs.csv") as fh:
        runs = list(csv.DictReader(fh))
    return {"workers": n, "cases": len(outcome.cases), "errors": len(outcome.errors), "reports": len(outcome.reports),
            "wall_s": wall, "case_wall_median_s": _median([float(r["seconds"]) for r in runs]),
            "case_cpu_median_s": _median([float(r["cpu_seconds"]) for r in runs]),
            "case_cpu_sum_s": sum(float(r["cpu_seconds"]) for r in runs), "warm_s": warm, "threads": threads,
            "load": [load0, load1]}


def measure_recomputed_reports(doc: dict, out: Path, n: int = 1) -> float:
    """The worst-case reports computed again (the old way) in the folder of a finished sweep: seconds."""
    import shutil

    from dynval.sweep import parse_sweep, run_sweep

    for report in out.glob("cases/*/report"):
        shutil.rmtree(report)
    t0 = time.perf_counter()
    run_sweep(parse_sweep(doc), out, workers=n, progress=False, on_event=None, figures=False)
    return time.perf_counter() - t0


def held_out_main(args) -> int:
    doc = held_out_doc()
    counts = [int(x) for x in args.workers.split(",")]
    os.environ.setdefault("DYNVAL_CACHE", tempfile.mkdtemp(prefix="dynval-bench-cache-"))
    from dynval.sweep import expand, parse_sweep
    from dynval.sweep.run import _urdf_of
    from dynval.sweep.task import prepare_case

    seen = set()
    t0 = time.perf_counter()
    for c in expand(parse_sweep(doc)):  # fill the Lagrangian disk cache: one derivation per (perturbed) URDF
        if _urdf_of(c) not in seen:
            seen.add(_urdf_of(c))
            prepare_case(c)
    print(f"Lagrangians of the {len(seen)} URDFs derived or read in {time.perf_counter() - t0:.1f} s", flush=True)
    trials = []
    with tempfile.TemporaryDirectory(prefix="dynval-sweep-bench-") as tmpdir:
        tmp = Path(tmpdir)
        for rep in range(args.repeat):  # ABBA: the order alternates, so that a drift of the machine's speed
            for n in (counts if rep % 2 == 0 else counts[::-1]):  # favours neither count
                trials.append(measure_held_out(n, doc, tmp / f"r{rep}"))
                print(json.dumps(trials[-1]), flush=True)
        recompute = measure_recomputed_reports(doc, tmp / "r0" / f"held-{counts[0]}", counts[0])
    print(f"held-out sweep: {trials[0]['cases']} full cases, {os.cpu_count()} CPUs")
    print(f"{'workers':>7} {'wall s':>8} {'speed-up':>8} {'case wall s':>11} {'case CPU s':>10} {'CPU sum s':>9} "
          f"{'load before/after':>17}")
    for t in trials:
        base = _median([x["wall_s"] for x in trials if x["workers"] == counts[0]])
        print(f"{t['workers']:>7} {t['wall_s']:>8.1f} {base / t['wall_s']:>8.2f} {t['case_wall_median_s']:>11.2f} "
              f"{t['case_cpu_median_s']:>10.2f} {t['case_cpu_sum_s']:>9.1f} {t['load'][0]:>8.2f}/{t['load'][1]:<8.2f}")
    for n in counts:
        walls = [t["wall_s"] for t in trials if t["workers"] == n]
        print(f"{n} worker(s): median wall {_median(walls):.1f} s over {len(walls)} run(s)")
    if len(counts) > 1:
        print(f"speed-up {counts[-1]} vs {counts[0]} workers (medians): "
              f"{_median([t['wall_s'] for t in trials if t['workers'] == counts[0]]) / _median([t['wall_s'] for t in trials if t['workers'] == counts[-1]]):.2f}x")
        pairs = [trials[i:i + len(counts)] for i in range(0, len(trials), len(counts))]
        ratios = [next(t["wall_s"] for t in p if t["workers"] == counts[0]) /
                  next(t["wall_s"] for t in p if t["workers"] == counts[-1]) for p in pairs]
        print(f"speed-up of each repeat (run back to back): {', '.join(f'{r:.2f}x' for r in ratios)}; "
              f"median {_median(ratios):.2f}x")
    print(f"worst-case reports computed again, as before (a rerun into the finished folder of {counts[0]} worker(s), "
          f"cluster start included): {recompute:.1f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"held_out": trials, "recomputed_reports_s": recompute}, indent=1))
    return 0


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
    from dynval.sweep.run import local_cluster_config

    with dask.config.set({**local_cluster_config(), "distributed.scheduler.worker-saturation": saturation}):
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
    parser.add_argument("--held-out", action="store_true",
                        help="the held-out sweep (full cases, reports and summary) instead of the speeds x masses one")
    args = parser.parse_args(argv)
    if args.held_out:
        return held_out_main(args)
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
