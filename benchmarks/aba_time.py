"""Time of the forward-dynamics references (``aba-*``) per scenario, paper trajectory and sampling,
with the integrator's work (right-hand-side evaluations, pieces). A measurement, not a test.

Run: ``python benchmarks/aba_time.py [--repeat 5]``. Prints the best of the warm repeats, wall clock and
process CPU time (CPU time is the fairer number on a loaded machine).
"""

from __future__ import annotations

import argparse

from _paper_timing import best_of, paper_2r


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)

    import scipy.integrate

    from dynval.references import aba

    robot, settings, trajectories = paper_2r()
    original = scipy.integrate.solve_ivp
    work = {"nfev": 0, "pieces": 0}

    def counting(*a, **k):
        sol = original(*a, **k)
        work["nfev"] += sol.nfev
        work["pieces"] += 1
        return sol

    total_wall = total_cpu = 0.0
    for name, samplings in trajectories.items():
        for scenario in aba.SCENARIOS:
            for label, smp in sorted(samplings.items()):
                run = lambda: aba.run(robot, smp, settings=settings, scenario=scenario)  # noqa: E731
                wall, cpu = best_of(run, args.repeat)
                work.update(nfev=0, pieces=0)
                scipy.integrate.solve_ivp = counting
                try:
                    out = run()
                finally:
                    scipy.integrate.solve_ivp = original
                total_wall += wall
                total_cpu += cpu
                what = f"{work['pieces']} pieces, {work['nfev']} RHS evaluations" if out else "no series (n/a)"
                print(f"{name:16s} aba-{scenario:14s} {label:9s} wall {wall * 1e3:7.2f} ms  cpu {cpu * 1e3:7.2f} ms  "
                      f"({what})")
    print(f"total: wall {total_wall * 1e3:.1f} ms, cpu {total_cpu * 1e3:.1f} ms "
          f"(integrators: {aba.INTEGRATORS}, servo omega_n {settings.servo.omega_n} rad/s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
