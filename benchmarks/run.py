"""Time every method and reference per trajectory sample against bare Pinocchio, as N grows.

Run: ``python benchmarks/run.py [--quick] [--robots paper-2r:literal,ur5] [--sizes 100,1000] [--verbose]``
(the same as ``dynval bench``; see :mod:`dynval.bench`). Writes ``benchmarks/results/<robot>.json``,
``<robot>.png`` and ``paper-study.json`` and prints the tables. A measurement, not a test.
"""

from __future__ import annotations

import sys
from pathlib import Path

if __name__ == "__main__":
    from dynval.bench import main

    argv = sys.argv[1:]
    if not any(a == "--out" or a.startswith("--out=") for a in argv):
        argv = ["--out", str(Path(__file__).resolve().parent / "results"), *argv]
    raise SystemExit(main(argv))
