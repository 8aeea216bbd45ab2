"""The golden cases: the commands whose metrics.json and series.csv must keep their bytes.

Run as a script to (re)generate the golden copies, only when a number is meant to change (say which
and why in the commit): ``python tests/golden/cases.py``. The commands run with MuJoCo hidden (CI
installs only ``.[test]``), without figures, and the ``versions`` block is not compared.
"""

from __future__ import annotations

import gzip
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SPECS = HERE / "specs"

#: case name -> dynval argv (without --out/--no-figures/--force)
CASES: dict[str, list[str]] = {}
for robot in ("2r", "6r2t"):
    for model in ("literal", "uniform"):
        for trajectory in ("paper-path", "paper-speed-law") if robot == "2r" else ("paper-path",):
            CASES[f"paper-{robot}-{model}-{trajectory}"] = [
                "paper", "--robot", robot, "--model", model, "--trajectory", trajectory]
for robot in ("ur5", "panda"):
    for command in ("validate", "compare"):
        CASES[f"{command}-{robot}"] = [command, robot, "--trajectory", str(SPECS / f"{robot}-reach.yaml")]

#: hide the optional mujoco extra from the run (any import of it raises ImportError)
_RUNNER = "import sys; sys.modules['mujoco'] = None; from dynval.cli import main; sys.exit(main(sys.argv[1:]))"


def run_case(name: str, out: Path) -> int:
    """Run one case into ``out`` (a new folder); the process's exit code."""
    argv = CASES[name] + ["--out", str(out), "--no-figures"]
    return subprocess.run([sys.executable, "-c", _RUNNER, *argv], cwd=HERE, capture_output=True, text=True).returncode


def comparable(folder: Path) -> dict[str, bytes]:
    """The bytes a golden copy holds: metrics.json without its versions block, series.csv as written."""
    metrics = json.loads((folder / "metrics.json").read_text())
    metrics.pop("versions", None)
    return {"metrics.json": json.dumps(metrics, indent=1, sort_keys=False).encode() + b"\n",
            "series.csv": (folder / "series.csv").read_bytes()}


def golden_path(name: str, file: str) -> Path:
    return HERE / "files" / name / (file + ".gz")


def read_golden(name: str, file: str) -> bytes:
    return gzip.decompress(golden_path(name, file).read_bytes())


def write_golden(name: str, files: dict[str, bytes]) -> None:
    for file, data in files.items():
        path = golden_path(name, file)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(gzip.compress(data, mtime=0))


if __name__ == "__main__":
    import tempfile

    names = sys.argv[1:] or list(CASES)
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            out = Path(tmp) / name
            code = run_case(name, out)
            print(f"{name}: exit {code}")
            if code not in (0, 3):
                raise SystemExit(f"{name}: dynval exited {code}")
            write_golden(name, comparable(out))
