"""Time every method and reference per trajectory sample against bare Pinocchio, as N grows.

Run: ``python benchmarks/run.py [--quick] [--robots paper-2r:literal,ur5] [--sizes 100,1000] [--verbose]``
(the same as ``dynval bench``; see :mod:`dynval.bench`). Writes ``benchmarks/results/<robot>.json``,
``<robot>.png`` and ``paper-study.json`` and prints the tables. A measurement, not a test.

``python benchmarks/run.py --end-to-end [--repeat 5] [--cases ...]``: the end-to-end table instead, each
command as a whole process against a bare Pinocchio script on the same samples (``benchmarks/end_to_end.py``;
writes ``benchmarks/results/end-to-end.json``).
"""

from __future__ import annotations

import sys
from pathlib import Path

if __name__ == "__main__":
    argv = sys.argv[1:]
    if "--end-to-end" in argv:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from end_to_end import main as end_to_end

        raise SystemExit(end_to_end([a for a in argv if a != "--end-to-end"]))
    from dynval.bench import main

    if not any(a == "--out" or a.startswith("--out=") for a in argv):
        argv = ["--out", str(Path(__file__).resolve().parent / "results"), *argv]
    raise SystemExit(main(argv))
