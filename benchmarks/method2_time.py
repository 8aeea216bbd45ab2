"""Wall time of Method 2 (all variants) and of its premise (eq. 3 integrated), per paper trajectory
and sampling. A measurement, not a test: nothing is asserted.

Run: ``python benchmarks/method2_time.py [--repeat 20]``. Prints the best of the warm repeats.
"""

from __future__ import annotations

import argparse

from _paper_timing import best_of, paper_2r


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args(argv)

    from dynval.methods import method2
    from dynval.references import premise_method2

    robot, settings, trajectories = paper_2r()
    total = 0.0
    for name, samplings in trajectories.items():
        fd = samplings["paper-fd"]
        t_method, _ = best_of(lambda: [method2.run(robot, fd, variant=v, settings=settings)
                                       for v in method2.VARIANTS], args.repeat)
        total += t_method
        print(f"{name}: method2, {len(method2.VARIANTS)} variants on paper-fd: {t_method * 1e3:.2f} ms")
        for label, smp in sorted(samplings.items()):
            t_premise, _ = best_of(lambda: premise_method2.run(robot, smp, settings=settings), args.repeat)
            total += t_premise
            print(f"{name}: method2's premise on {label}: {t_premise * 1e3:.2f} ms")
    print(f"total: {total * 1e3:.2f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
