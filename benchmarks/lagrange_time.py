"""Time of the ``lagrange`` reference: deriving it (cold cache), loading it (warm disk cache, memory),
and evaluating it per sample, against Pinocchio's RNEA on the same states.

Run: ``python benchmarks/lagrange_time.py [--robots ur5,panda,paper-2r,paper-6r2t] [--repeat 5]``.
A closed-loop arm (``paper-6r2t``) is derived with its closures' pinned frames as points and evaluated
with the closure multipliers (:mod:`dynval.references.lagrange.loops`) against the ``constraint``
reference (Pinocchio's KKT inverse dynamics) on the paper's path, tiled to N samples.
Wall times depend on what else the machine runs; the CPU times (this process) less so.
Cold runs use a fresh temporary cache folder (``DYNVAL_CACHE``) in a fresh process each (so the sympy
import is counted once per cold run, as a user meets it); warm runs reload the written file. A
measurement, not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from dynval.references import lagrange
from dynval.robots import load_robot
robot = load_robot(sys.argv[1])
data = robot.path.read_bytes()
points = lagrange.closure_frames(robot)
import yourdfpy  # noqa: F401  (imports timed apart from the work)
t1 = time.perf_counter()
tree = lagrange.parse_urdf(data)
t2 = time.perf_counter()
import sympy  # noqa: F401
t3 = time.perf_counter()
c3 = time.process_time()
model = lagrange.load_model(data, points=points)
t4 = time.perf_counter()
c4 = time.process_time()
print(json.dumps({"import": t1 - t0, "parse": t2 - t1, "sympy_import": t3 - t2, "load_model": t4 - t3,
                  "load_model_cpu": c4 - c3, "derive": model.generation_s, "cache": model.cache,
                  "lines": len(lagrange.generate_source(tree, points=tuple(lagrange.link_of(tree, p) for p in points))
                               .splitlines()) if sys.argv[2] == "cold" else None}))
"""


def child(robot: str, mode: str, cache: str) -> dict:
    env = dict(os.environ, DYNVAL_CACHE=cache)
    out = subprocess.run([sys.executable, "-c", CHILD, robot, mode], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def stats(xs: list[float]) -> str:
    return f"min {min(xs):.3f} / median {statistics.median(xs):.3f} / max {max(xs):.3f} s"


def evaluation(robot_name: str, sizes: list[int], repeat: int) -> None:
    import numpy as np
    import pinocchio as pin

    from dynval.references import lagrange, rnea
    from dynval.robots import load_robot
    from dynval.settings import Settings

    robot = load_robot(robot_name)
    if robot.closures:
        return closed_loop_evaluation(robot, sizes, repeat)
    bound = lagrange.bind(robot)
    settings = Settings(gravity=(0.0, 0.0, -9.81))
    rng = np.random.default_rng(0)
    for n in sizes:
        q = np.array([pin.randomConfiguration(robot.model) for _ in range(n)])
        v = rng.normal(size=(n, robot.nv))
        a = rng.normal(size=(n, robot.nv))
        lag, pin_loop = [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            tau_l, _ = lagrange.inverse_dynamics(robot, q, v, a, settings=settings, bound=bound)
            lag.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            tau_p, _ = rnea.inverse_dynamics(robot, q, v, a, settings=settings)
            pin_loop.append(time.perf_counter() - t0)
        diff = float(np.max(np.abs(tau_l - tau_p)) / np.max(np.abs(tau_p)))
        print(f"  N = {n:>6}: lagrange (M, C qd, g, tau) {statistics.median(lag) * 1e6 / n:9.2f} us/sample "
              f"({statistics.median(lag) * 1e3:8.2f} ms); dynval rnea {statistics.median(pin_loop) * 1e6 / n:7.2f} "
              f"us/sample; max rel difference {diff:.1e}")


def closed_loop_evaluation(robot, sizes: list[int], repeat: int) -> None:
    """The closed loop's actuator forces: lagrange with closure multipliers vs the constraint reference."""
    import dataclasses

    import numpy as np

    from dynval.paper.case import PAPER
    from dynval.paper.sixr2t import sixr2t_samples
    from dynval.references import constraint
    from dynval.references.lagrange import loops as lagrange_loops

    path = sixr2t_samples(robot, sampling="paper-fd")
    settings = PAPER.settings(cg=1)
    for n in sizes:
        idx = np.arange(n) % path.n
        s = dataclasses.replace(path, k=np.arange(n), t=np.arange(n) * 0.02, q=path.q[idx], v=path.v[idx],
                                a=path.a[idx], a_defined=path.a_defined[idx], phi=path.phi[idx],
                                omega=path.omega[idx], eps=path.eps[idx])
        loop = lagrange_loops.loop_lagrangian(robot, s)
        lag, kkt = [], []
        for _ in range(repeat):
            t0 = time.perf_counter()
            sol = loop.solve(s, settings=settings)
            lag.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            ref = constraint.inverse_dynamics(robot, s, settings=settings)
            kkt.append(time.perf_counter() - t0)
        diff = float(np.max(np.abs(sol["F"] - ref["F"])) / np.max(np.abs(ref["F"])))
        print(f"  N = {n:>6}: lagrange with closure multipliers (completion + F, lambda) "
              f"{statistics.median(lag) * 1e6 / n:9.2f} us/sample ({statistics.median(lag) * 1e3:8.2f} ms); "
              f"constraint (KKT) {statistics.median(kkt) * 1e6 / n:7.2f} us/sample; max rel difference {diff:.1e}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="ur5,panda,paper-2r,paper-6r2t")
    parser.add_argument("--repeat", type=int, default=3, help="cold and warm runs per robot")
    parser.add_argument("--sizes", default="1,100,1000,10000", help="samples per evaluation call")
    args = parser.parse_args(argv)
    sizes = [int(x) for x in args.sizes.split(",")]
    for robot in args.robots.split(","):
        cold, warm = [], []
        info = {}
        for _ in range(args.repeat):
            with tempfile.TemporaryDirectory(prefix="dynval-bench-") as cache:
                c = child(robot, "cold", cache)
                w = child(robot, "warm", cache)
            assert c["cache"].startswith("generated") and w["cache"] == "disk", (c, w)
            cold.append(c)
            warm.append(w)
            info = c
        print(f"{robot}: generated code {info['lines']} lines")
        print(f"  cold (derive + compile + write): wall {stats([c['load_model'] for c in cold])}, CPU "
              f"{stats([c['load_model_cpu'] for c in cold])}; sympy import {stats([c['sympy_import'] for c in cold])}")
        print(f"  warm (read + check + compile the cached file): wall {stats([w['load_model'] for w in warm])}, CPU "
              f"{stats([w['load_model_cpu'] for w in warm])}")
        print(f"  parse with yourdfpy (imports excluded): {stats([c['parse'] for c in cold])}")
        evaluation(robot, sizes, repeat=max(3, args.repeat))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
