"""End-to-end: each dynval command as a whole process (start-up, imports, work, report files) against a bare
Pinocchio script doing the same dynamics on the same samples, timed alternately in the same run.

Run: ``python benchmarks/end_to_end.py [--repeat 5] [--cases paper,validate-ur5,...] [--no-figures-only]``
(``python benchmarks/run.py --end-to-end`` does the same). Writes ``benchmarks/results/end-to-end.json`` and
prints a markdown table. A measurement, not a test: nothing is asserted.

Cases (:data:`CASES`): ``dynval paper`` (the paper's 2R arm on both of its trajectories), ``dynval validate`` on
ur5, panda and the 7-axis xarm7 (a 101-sample rest-to-rest quintic over 2 s, the user's first try), and
``dynval compare`` on ur5, each with ``--no-figures`` and with its default figures. The bare script
(:data:`BARE`) is what a user would write instead: import pinocchio and numpy, load the same URDF, read the
same samples (q, v, a; written by this script beforehand, untimed; for an arm with ``<mimic>`` joints, the
Panda, Pinocchio's default model of the URDF has every follower a coordinate of its own and gets the samples in
those coordinates), and run ``pin.rnea``, ``pin.crba`` and ``pin.aba`` on every sample (the three dynamics a validate compares against). The paper's case feeds it both
trajectories' samples; the compare case the same as validate's.

Timing: wall time of each process (``time.perf_counter`` around ``subprocess.run``) and its CPU time
(``resource.getrusage(RUSAGE_CHILDREN)`` before and after, user + system, children of the child included:
the figure workers). A dynval run and a bare run alternate, ``--repeat`` times (median of each; the ratio
is of the medians), so that the ratio is taken under the same machine load; the load average is recorded
at the start and at the end. Before the timed runs each dynval case is run once untimed (the Lagrangian's
disk cache is then warm, as for a user's second run).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"

#: A rest-to-rest reach per general arm (rad, m for fingers), within the joints' limits.
REACH = {
    "ur5": ({"shoulder_pan_joint": 0.0, "shoulder_lift_joint": -1.2, "elbow_joint": 1.0, "wrist_1_joint": -0.5,
             "wrist_2_joint": 0.3, "wrist_3_joint": 0.0},
            {"shoulder_pan_joint": 1.1, "shoulder_lift_joint": -0.6, "elbow_joint": 1.6, "wrist_1_joint": 0.2,
             "wrist_2_joint": -0.4, "wrist_3_joint": 0.8}),
    "panda": ({"panda_joint1": 0.0, "panda_joint2": -0.5, "panda_joint3": 0.0, "panda_joint4": -2.0,
               "panda_joint5": 0.0, "panda_joint6": 1.5, "panda_joint7": 0.7, "panda_finger_joint1": 0.02,
               "panda_finger_joint2": 0.02},
              {"panda_joint1": 1.0, "panda_joint2": 0.3, "panda_joint3": 0.5, "panda_joint4": -1.2,
               "panda_joint5": 0.6, "panda_joint6": 2.2, "panda_joint7": -0.3, "panda_finger_joint1": 0.035,
               "panda_finger_joint2": 0.035}),
    "xarm7": ({f"joint{i}": 0.0 for i in range(1, 8)},
              {"joint1": 1.0, "joint2": 0.4, "joint3": -0.5, "joint4": 0.9, "joint5": 0.3, "joint6": 0.6,
               "joint7": -0.8}),
}
SAMPLES = 101
DURATION = 2.0

#: case id -> (dynval arguments before --out; robot for the bare script or "paper")
CASES = {
    "paper": (["paper"], "paper"),
    "validate-ur5": (["validate", "ur5"], "ur5"),
    "validate-panda": (["validate", "panda"], "panda"),
    "validate-xarm7": (["validate", "xarm7"], "xarm7"),
    "compare-ur5": (["compare", "ur5"], "ur5"),
}

#: The bare Pinocchio script: argv = URDF path, samples .npz (q, v, a stacked over all trajectories).
BARE = r"""
import sys
import numpy as np
import pinocchio as pin
model = pin.buildModelFromUrdf(sys.argv[1])
data = model.createData()
s = np.load(sys.argv[2])
q, v, a = s["q"], s["v"], s["a"]
for i in range(len(q)):
    tau = pin.rnea(model, data, q[i], v[i], a[i])
    pin.crba(model, data, q[i])
    pin.aba(model, data, q[i], v[i], tau)
"""


def spec_file(folder: Path, robot: str) -> Path:
    start, goal = REACH[robot]
    path = folder / f"{robot}-reach.json"
    path.write_text(json.dumps({"kind": "quintic", "name": f"{robot}-reach", "duration": DURATION,
                                "samples": SAMPLES, "start": start, "goal": goal}))
    return path


def bare_inputs(folder: Path, robot: str, spec: Path | None) -> tuple[str, Path, int]:
    """(URDF path, samples .npz, number of samples) of a case, from dynval's own loading and sampling
    (untimed; every sampling of every trajectory the command runs)."""
    import numpy as np

    from dynval.robots import load_robot, tree_coordinates, tree_model
    from dynval.trajectories.spec import build_trajectory

    if robot == "paper":
        from dynval.paper.study import TRAJECTORIES

        arm = load_robot("paper-2r")
        parts = [build_trajectory(arm, name) for name in TRAJECTORIES]
    else:
        arm = load_robot(robot)
        parts = [build_trajectory(arm, str(spec))]
    samples = [s for part in parts for s in part.values()]
    out = folder / f"{robot}-samples.npz"
    q, v = np.concatenate([s.q for s in samples]), np.concatenate([s.v for s in samples])
    a = np.concatenate([np.where(s.a_defined[:, None], s.a, 0.0) for s in samples])
    if arm.mimics:  # the bare script's model is the URDF as Pinocchio builds it by default: every joint free
        q, v, a, _ = tree_coordinates(arm, tree_model(arm), q, v, a)
    np.savez(out, q=q, v=v, a=a)
    return str(arm.path), out, sum(s.n for s in samples)


def machine() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            name = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        name = platform.machine()
    return f"{name}, {os.cpu_count()} CPUs"


#: The processes' environment: this one's, with Python's bytecode cache on as on a user's machine (a sandbox
#: or CI may set PYTHONDONTWRITEBYTECODE=1: every run of an editable install then compiles dynval's ~200
#: modules from source again, 0.25-0.5 s that no user's second run pays; the bare script's packages have
#: their .pyc from pip either way).
CHILD_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def timed(argv: list[str]) -> tuple[float, float]:
    """(wall, CPU) seconds of one process (CPU: user + system of it and its children)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=CHILD_ENV)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 3):
        raise RuntimeError(f"{' '.join(argv)} exited {done.returncode}: {done.stderr.strip()[-500:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def run_case(case: str, figures: bool, folder: Path, repeat: int) -> dict:
    args, robot = CASES[case]
    spec = spec_file(folder, robot) if robot != "paper" else None
    urdf, npz, n = bare_inputs(folder, robot, spec)
    out = folder / f"{case}-out"
    command = [sys.executable, "-m", "dynval", *args, *(["--trajectory", str(spec)] if spec else []),
               "--out", str(out), "--force", *([] if figures else ["--no-figures"])]
    bare = [sys.executable, "-c", BARE, urdf, str(npz)]
    timed(command)  # warm: the Lagrangian's disk cache, the OS's file cache
    dyn, ref = [], []
    for _ in range(repeat):
        dyn.append(timed(command))
        ref.append(timed(bare))
    med = {k: statistics.median(x[i] for x in runs) for k, runs, i in
           (("dynval_wall_s", dyn, 0), ("dynval_cpu_s", dyn, 1), ("bare_wall_s", ref, 0), ("bare_cpu_s", ref, 1))}
    return {"case": case, "figures": figures, "command": " ".join(["dynval", *args]) +
            (f" --trajectory {spec.name}" if spec else "") + ("" if figures else " --no-figures"),
            "samples": n, **med,
            "ratio_wall": med["dynval_wall_s"] / med["bare_wall_s"], "ratio_cpu": med["dynval_cpu_s"] / med["bare_cpu_s"],
            "dynval_runs": dyn, "bare_runs": ref}


def markdown(doc: dict) -> str:
    lines = [f"End-to-end ({doc['machine']}; load average {doc['load_start']:.1f} at the start, "
             f"{doc['load_end']:.1f} at the end; median of {doc['repeat']} alternate runs)", "",
             "| command | dynval wall | bare wall | ratio (wall) | dynval CPU | bare CPU | ratio (CPU) |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for r in doc["results"]:
        lines.append(f"| `{r['command']}` | {r['dynval_wall_s']:.2f} s | {r['bare_wall_s']:.2f} s | "
                     f"{r['ratio_wall']:.1f}x | {r['dynval_cpu_s']:.2f} s | {r['bare_cpu_s']:.2f} s | "
                     f"{r['ratio_cpu']:.1f}x |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cases", default=",".join(CASES))
    parser.add_argument("--no-figures-only", action="store_true", help="skip the runs with figures")
    parser.add_argument("--out", default=str(RESULTS / "end-to-end.json"))
    args = parser.parse_args(argv)
    doc = {"schema": "dynval.bench.end-to-end/1", "repeat": args.repeat, "samples": SAMPLES,
           "machine": machine(), "bytecode_cache": "on (PYTHONDONTWRITEBYTECODE removed from the processes' "
                                                     f"environment; it was {os.environ.get('PYTHONDONTWRITEBYTECODE')!r})",
           "load_start": os.getloadavg()[0], "python": sys.version.split()[0], "results": []}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="dynval-e2e-") as tmp:
        for case in args.cases.split(","):
            for figures in (False,) if args.no_figures_only else (False, True):
                result = run_case(case, figures, Path(tmp), args.repeat)
                doc["results"].append(result)
                doc["load_end"] = os.getloadavg()[0]
                Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")  # after every case: a partial run counts
                print(f"{result['command']}: {result['dynval_wall_s']:.2f} s vs bare {result['bare_wall_s']:.2f} s "
                      f"({result['ratio_wall']:.1f}x wall, {result['ratio_cpu']:.1f}x CPU)", flush=True)
    print(markdown(doc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
