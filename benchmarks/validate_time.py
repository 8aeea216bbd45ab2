"""Time of ``dynval validate`` on general arms, piece by piece: sampling the trajectory, each method (all
its variants) and each reference (on every sampling), for a Fourier excitation of N samples.

Run: ``python benchmarks/validate_time.py [--robots ur5,panda] [--samples 1001] [--repeat 3]``.
CPU times of this process (``time.process_time``), the median over the repeats; the first, cold run of a
reference (e.g. the Lagrangian's derivation) is reported apart. A measurement, not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings


def fourier_spec(robot, samples: int) -> dict:
    names = list(robot.joint_names)
    return {"kind": "fourier", "name": "bench", "duration": 10.0, "samples": samples, "base_frequency": 0.1,
            "offset": {n: 0.0 for n in names}, "a": {n: [0.05, 0.02] for n in names},
            "b": {n: [0.02, -0.01] for n in names}}


def cpu(fn):
    t = time.process_time()
    out = fn()
    return time.process_time() - t, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robots", default="ur5,panda")
    parser.add_argument("--samples", type=int, default=1001)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    from dynval.errors import NotApplicableError
    from dynval.methods import METHODS
    from dynval.references import REFERENCES
    from dynval.robots import load_robot
    from dynval.trajectories.spec import build_trajectory
    from dynval.study import StudyRequest, study_settings

    results = {}
    for name in args.robots.split(","):
        robot = load_robot(name)
        settings = study_settings(robot, StudyRequest(robot=robot, trajectory=None))
        spec = fourier_spec(robot, args.samples)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            times, _ = zip(*(cpu(lambda: build_trajectory(robot, spec, allow_limits=True)) for _ in range(args.repeat)))
            samples = build_trajectory(robot, spec, allow_limits=True)
        entry = {"nv": robot.nv, "samples": args.samples, "trajectory_s": statistics.median(times)}
        for mid, mspec in METHODS.items():
            s = samples.get(mspec.sampling) or next(iter(samples.values()))

            def run_method():
                return [mspec.run(robot, s, variant=v, settings=settings) for v in mspec.variants]

            try:
                runs = [cpu(run_method)[0] for _ in range(args.repeat)]
            except NotApplicableError:
                continue
            entry[f"method:{mid}"] = statistics.median(runs)
        for rid, rspec in REFERENCES.items():
            def run_reference():
                return [rspec.run(robot, samples[label], settings=settings) for label in sorted(samples)]

            try:
                cold = cpu(run_reference)[0]
                runs = [cpu(run_reference)[0] for _ in range(args.repeat)]
            except NotApplicableError:
                continue
            entry[f"reference:{rid}"] = statistics.median(runs)
            entry[f"reference:{rid}:cold"] = cold
        results[name] = entry
    print(json.dumps(results, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
