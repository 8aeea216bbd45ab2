"""The golden cases: the commands whose metrics.json and series.csv must keep their bytes.

Run as a script to (re)generate the golden copies, only when a number is meant to change (say which
and why in the commit): ``python tests/golden/cases.py``. The commands run with MuJoCo hidden (CI
installs only ``.[test]``), without figures, and the ``versions`` block is not compared.
"""

from __future__ import annotations

import functools
import gzip
import json
import os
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


@functools.lru_cache(maxsize=1)
def _kernel_variables() -> tuple[tuple[str, str], ...]:
    import platform

    if platform.machine().lower() not in ("x86_64", "amd64"):
        return ()
    check = [sys.executable, "-c", "from numpy._core._multiarray_umath import __cpu_features__ as f; "
             "print(int(bool(f.get('X86_V4'))))"]
    avx512 = subprocess.run(check, capture_output=True, text=True).stdout.strip() == "1"
    return (("OPENBLAS_CORETYPE", "Haswell"),) + ((("NPY_DISABLE_CPU_FEATURES", "X86_V4"),) if avx512 else ())


def kernel_environment() -> dict[str, str]:
    """The environment that makes the cases' last digits the same on every x86-64 machine with AVX2.

    numpy and OpenBLAS pick their SIMD kernels at run time by CPU: on a machine with AVX-512, numpy's sin,
    cos, exp (its X86_V4 kernels) and OpenBLAS's SkylakeX dot products round some results one unit in
    the last place differently from the AVX2 ones, and an integrator turns that into differences in the
    7th significant digit of a drift. The golden copies were made with the AVX2 kernels, so the cases
    run with the AVX-512 ones disabled (NPY_DISABLE_CPU_FEATURES, where this numpy has them; and
    OPENBLAS_CORETYPE=Haswell, OpenBLAS's AVX2 kernels). A user's report is deterministic on one machine;
    across CPUs its last digits may differ unless the same two variables are set.
    """
    return {**os.environ, **dict(_kernel_variables())}


def run_case(name: str, out: Path, *, env: dict[str, str] | None = None) -> tuple[int, str]:
    """Run one case into ``out`` (a new folder); the process's exit code and the end of its stderr.

    ``env``: the process's environment (default :func:`kernel_environment`)."""
    argv = CASES[name] + ["--out", str(out), "--no-figures"]
    done = subprocess.run([sys.executable, "-c", _RUNNER, *argv], cwd=HERE, capture_output=True, text=True,
                          env=kernel_environment() if env is None else env)
    return done.returncode, done.stderr[-2000:]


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


def audit(name: str, folder: Path) -> list[str]:
    """What changed against the golden copy, in words (for a commit that regenerates it): rows and series
    added or removed, fields added, and every value that changed (none may change unless meant to)."""
    import csv
    import io

    said: list[str] = []
    old = json.loads(read_golden(name, "metrics.json"))
    new = json.loads(comparable(folder)["metrics.json"])
    key = ("quantity", "source", "variant", "reference", "sampling", "coordinates")
    orows = {tuple(r[k] for k in key): r for r in old["rows"]}
    nrows = {tuple(r[k] for k in key): r for r in new["rows"]}
    if set(orows) - set(nrows):
        said.append(f"rows removed: {sorted(set(orows) - set(nrows))[:5]} ({len(set(orows) - set(nrows))})")
    if set(nrows) - set(orows):
        said.append(f"rows added: {sorted(set(nrows) - set(orows))[:5]} ({len(set(nrows) - set(orows))})")
    added, changed = set(), []
    for k in set(orows) & set(nrows):
        a, b = orows[k], nrows[k]
        added |= set(b) - set(a)
        changed += [(k, f, a[f], b.get(f)) for f in a if a[f] != b.get(f)]
    if added:
        said.append(f"row fields added: {sorted(added)}")
    fields = sorted({f for _, f, _, _ in changed})
    if fields:
        said.append(f"row fields whose values changed: {fields}")
    for k, f, a, b in sorted(changed, key=str)[:10]:
        said.append(f"row {k} {f}: {a!r} -> {b!r}")
    if len(changed) > 10:
        said.append(f"... {len(changed)} row values changed")
    for top in sorted(set(old) | set(new)):
        if top != "rows" and old.get(top) != new.get(top):
            said.append(f"{top}: {json.dumps(old.get(top))[:300]} -> {json.dumps(new.get(top))[:300]}")

    def table(data: bytes) -> dict[tuple, tuple]:
        rows = csv.reader(io.StringIO(data.decode()))
        next(rows)
        return {(r[2], r[4], r[5], r[6], r[7], r[0]): (r[1], r[3], r[8]) for r in rows}

    ot, nt = table(read_golden(name, "series.csv")), table(comparable(folder)["series.csv"])
    gone, new_keys = set(ot) - set(nt), set(nt) - set(ot)
    if gone:
        said.append(f"series samples removed: {len(gone)}, e.g. {sorted(gone)[:3]}")
    if new_keys:
        said.append(f"series samples added: {len(new_keys)}, e.g. {sorted(new_keys)[:3]}")
    diff = [k for k in set(ot) & set(nt) if ot[k] != nt[k]]
    if diff:
        said.append(f"series values changed: {len(diff)}, e.g. " + "; ".join(f"{k}: {ot[k]} -> {nt[k]}"
                                                                          for k in sorted(diff)[:3]))
    return said


def _main(argv: list[str]) -> None:
    """``cases.py [--audit] [NAME ...]``: regenerate the golden copies (all, or the named ones); with
    ``--audit`` only say what changed, and write nothing."""
    import tempfile

    only_audit = "--audit" in argv
    names = [a for a in argv if a != "--audit"] or list(CASES)
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            out = Path(tmp) / name
            code, err = run_case(name, out)
            if code not in (0, 3):
                raise SystemExit(f"{name}: dynval exited {code}: {err}")
            said = audit(name, out) if golden_path(name, "metrics.json").exists() else ["new golden case"]
            print(f"{name}: exit {code}" + "".join(f"\n  {line}" for line in said))
            if not only_audit:
                write_golden(name, comparable(out))


if __name__ == "__main__":
    _main(sys.argv[1:])
