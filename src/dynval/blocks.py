"""Per-sample computations evaluated block by block, so that numpy's temporaries stay in the CPU cache.

A vectorized formula over N samples makes one temporary array per operation; for N = 10^6 each is 8 MB,
far larger than the CPU caches, and every operation then waits for main memory (measured in
``benchmarks/``: the paper's kinetostatics at 10^6 samples costs 3-4x more per sample than the same code on
blocks of :data:`BLOCK` samples). Code that is per-sample (sample k needs only row k of its inputs) can
loop over :func:`blocks` and write each block's result into full-length arrays: the formulas are unchanged
and a Python loop runs once per block, not per sample. Results are deterministic for a given BLOCK.
"""

from __future__ import annotations

from typing import Iterator

#: Samples per block: 8192 float64 are 64 kB per temporary (the fastest of 2048..65536 in the benchmark).
BLOCK = 8192


def blocks(n: int, block: int = BLOCK) -> Iterator[slice]:
    """Consecutive slices covering range(n), each at most ``block`` long (one empty slice when n = 0)."""
    if block < 1:
        raise ValueError(f"block must be positive, got {block}")
    if n <= 0:
        yield slice(0, 0)
        return
    for start in range(0, n, block):
        yield slice(start, min(start + block, n))
