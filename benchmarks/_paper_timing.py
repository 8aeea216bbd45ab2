"""What the per-topic timing scripts share (``aba_time.py``, ``method2_time.py``): the best of warm
repeats, and the paper's 2R arm with its trajectories. A helper, not a benchmark of its own.

The scripts run as ``python benchmarks/<name>.py``, so this folder is on ``sys.path`` and they import
it as ``_paper_timing``.
"""

from __future__ import annotations

import time
from typing import Any, Callable


def best_of(fn: Callable[[], Any], repeat: int) -> tuple[float, float]:
    """(wall, CPU) seconds: the least of each over ``repeat`` calls of ``fn``, after one warm call
    (imports, caches). CPU is this process's time (the fairer number on a loaded machine)."""
    fn()  # warm
    wall, cpu = float("inf"), float("inf")
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = min(wall, time.perf_counter() - w0), min(cpu, time.process_time() - c0)
    return wall, cpu


def paper_2r() -> tuple[Any, Any, dict[str, dict[str, Any]]]:
    """(robot, settings, trajectories) of the paper's case: the literal ``paper-2r`` model, the paper's
    settings, and trajectory name -> sampling -> Samples for ``paper-path`` (``paper-fd`` and ``exact``)
    and ``paper-speed-law``."""
    from dynval.paper.case import PAPER
    from dynval.paper.path import paper_path, speed_law_samplings
    from dynval.robots import load_robot

    robot = load_robot("paper-2r", model="literal")
    settings = PAPER.settings()
    trajectories = {"paper-path": {s: paper_path(sampling=s) for s in ("paper-fd", "exact")},
                    "paper-speed-law": speed_law_samplings()}
    return robot, settings, trajectories
