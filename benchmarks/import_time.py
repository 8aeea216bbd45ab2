"""Start-up imports per command: ``python -X importtime`` of each dynval command as a user runs it, and the
heavy packages it imported that its work may not need.

Run: ``python benchmarks/import_time.py [--cases validate-ur5,paper,...]``. Writes
``benchmarks/results/import-time.json`` and prints, per command, the cumulative import time of dynval's own
top-level import, of each heavy package (:data:`HEAVY`; absent = not imported) and of everything. The
commands are those of ``benchmarks/end_to_end.py`` (its samples and specs), without figures unless the case
says ``+figures``. A measurement, not a test: nothing is asserted. Import times are wall times of one run
each and move with the machine's load (the load average is recorded).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from end_to_end import CASES, RESULTS, spec_file  # noqa: E402

#: Packages a dynamics check should import only when its command needs them (issue 16): meshes (yourdfpy,
#: trimesh, scipy.spatial) only to read meshes, matplotlib only to draw, sympy only to derive a Lagrangian,
#: dask only for sweeps.
HEAVY = ("yourdfpy", "trimesh", "scipy.spatial", "matplotlib", "sympy", "dask", "distributed", "mujoco",
         "scipy.integrate", "pinocchio", "numpy")
LINE = re.compile(r"import time:\s+(\d+) \|\s+(\d+) \|(\s*)(\S+)")


def import_times(argv: list[str]) -> tuple[dict[str, float], float]:
    """Cumulative import time (s) of each module a process imported (-X importtime; a module's first
    import), and the total: the sum over the outermost imports (no import counted twice)."""
    done = subprocess.run([sys.executable, "-X", "importtime", *argv], capture_output=True, text=True)
    out: dict[str, float] = {}
    outer: list[tuple[int, float]] = []
    for line in done.stderr.splitlines():
        m = LINE.match(line)
        if m:
            out.setdefault(m.group(4), int(m.group(2)) * 1e-6)
            outer.append((len(m.group(3)), int(m.group(2)) * 1e-6))
    top = min((depth for depth, _ in outer), default=0)
    return out, sum(t for depth, t in outer if depth == top)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=",".join(list(CASES) + ["validate-panda+figures"]))
    parser.add_argument("--out", default=str(RESULTS / "import-time.json"))
    args = parser.parse_args(argv)
    doc = {"schema": "dynval.bench.import-time/1", "load_start": os.getloadavg()[0], "results": []}
    with tempfile.TemporaryDirectory(prefix="dynval-imports-") as tmp:
        for case in args.cases.split(","):
            name, _, extra = case.partition("+")
            command, robot = CASES[name]
            spec = spec_file(Path(tmp), robot) if robot != "paper" else None
            argv_ = ["-m", "dynval", *command, *(["--trajectory", str(spec)] if spec else []),
                     "--out", str(Path(tmp) / name), "--force", *([] if extra == "figures" else ["--no-figures"])]
            times, total = import_times(argv_)
            entry = {"case": case, "dynval": times.get("dynval"), "total": total,
                     "heavy": {k: times[k] for k in HEAVY if k in times}}
            doc["results"].append(entry)
            heavy = ", ".join(f"{k} {v:.2f} s" for k, v in entry["heavy"].items())
            print(f"{case}: dynval {entry['dynval'] or 0:.2f} s, all imports {entry['total']:.2f} s; {heavy}",
                  flush=True)
    doc["load_end"] = os.getloadavg()[0]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
