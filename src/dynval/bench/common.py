"""What every part of the benchmark shares: its sizes, robots, the time step of the synthetic samples, the
bare baseline's id, the time and memory budgets (:class:`Budget`)."""

from __future__ import annotations

from dataclasses import dataclass

SCHEMA = "dynval.bench/1"
#: Sample counts of a full run and of ``--quick``.
SIZES = (100, 1_000, 10_000, 100_000, 1_000_000)
QUICK_SIZES = (10, 100, 1_000, 10_000)
#: ``name[:model]`` of every robot benchmarked (a robot that does not load is reported and skipped).
ROBOTS = ("paper-2r:literal", "paper-2r:uniform", "paper-6r2t:literal", "ur5", "panda")
#: Sample spacing of the synthetic trajectory (s): the paper's 1/FV.
DT = 0.02
#: Base frequency (Hz) and number of harmonics of the synthetic Fourier series; its RNG seed.
BASE_FREQUENCY = 0.5
HARMONICS = 3
SEED = 0
#: The baseline every ratio is taken against.
BARE = "pin.rneaInParallel"
#: The item whose cost is the reference-pipeline target.
PIPELINE = "pipeline"
MEMORY_METHOD = ("tracemalloc: the peak of the Python and numpy allocations made during one call, inputs "
                 "excluded (Pinocchio's internal C++ workspaces are not traced; arrays it returns are)")
TIMER = "time.perf_counter, garbage collector off during each call"
#: What ratios and targets use: the CPU time of this process per sample (``time.process_time``), median of the
#: repeats. On a shared machine the wall time of a call longer than a scheduler slice (a few ms) grows with the
#: other processes' load (on a loaded 2-core machine 4x at 10^4 samples); the CPU time does not. For the
#: multi-threaded ``xP`` items the CPU time is the sum over threads (their speed-up shows in the wall time).
#: Wall times (median, quartiles, min, max) are reported beside it.
COST = "cpu_per_sample_s"
STAT = "median"


@dataclass(frozen=True)
class Budget:
    """How much time a measurement may take.

    Attributes:
        run_s: the longest predicted time (s) of ONE call at a size; beyond it the item is capped.
        total_s: the time (s) the repeats at one size should take (repeats = total_s / one call, clamped).
        min_repeats, max_repeats: bounds of the repeats (the median of at least ``min_repeats``).
        max_bytes: the largest predicted peak allocation of one call; beyond it the item is capped.
    """

    run_s: float
    total_s: float
    min_repeats: int = 3
    max_repeats: int = 7
    max_bytes: float = 2e9


FULL = Budget(run_s=1.5, total_s=2.0, min_repeats=3, max_repeats=5)
QUICK = Budget(run_s=0.2, total_s=0.25, min_repeats=3, max_repeats=5, max_bytes=5e8)
