"""Start-up: a command imports only the heavy packages its work uses (issue 16).

A ``dynval validate`` of a 7-axis arm (xarm7, example-robot-data) without figures is run twice in fresh
processes sharing one private cache folder; each process reports the modules it imported (``sys.modules`` after
the command returned). The first run reads the URDF with yourdfpy and derives the Lagrangian with sympy (so the
probe sees those packages when they are imported); the second finds both on disk and imports no mesh library
(yourdfpy, trimesh and its networkx), no plotting (matplotlib, no figures asked for), no symbolic algebra (sympy:
no code generated) and no cluster (dask, distributed: no sweep). Both runs' reports are the same bytes: what was
kept on disk is what yourdfpy and sympy gave. Not a timing test: which modules, never how long.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from dynval.robots import example_robot_data_dir

#: Packages (with their submodules) a warm validate without figures does not use. (scipy.spatial, which
#: trimesh imports, is imported by scipy.integrate itself: scipy.optimize._shgo; the integrators use solve_ivp.)
HEAVY = ("yourdfpy", "trimesh", "networkx", "matplotlib", "sympy", "dask", "distributed")

PROBE = r"""
import contextlib, io, json, sys
from dynval.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    code = main(sys.argv[2:])
heavy = json.loads(sys.argv[1])
found = sorted(m for m in sys.modules if any(m == h or m.startswith(h + ".") for h in heavy))
print(json.dumps({"code": code, "heavy": found, "lagrange": "dynval.references.lagrange" in sys.modules}))
"""


def _run(args: list[str], env: dict[str, str], cwd) -> dict:
    done = subprocess.run([sys.executable, "-c", PROBE, json.dumps(HEAVY), *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def _roots(names: list[str]) -> set[str]:
    return {next(h for h in HEAVY if n == h or n.startswith(h + ".")) for n in names}


@pytest.mark.skipif(example_robot_data_dir() is None, reason="example-robot-data is not installed")
def test_a_warm_validate_of_a_7_axis_arm_imports_no_mesh_plot_symbolic_or_cluster_package(tmp_path):
    env = dict(os.environ, DYNVAL_CACHE=str(tmp_path / "cache"), XDG_CONFIG_HOME=str(tmp_path / "config"))
    env.pop("MPLBACKEND", None)
    spec = tmp_path / "reach.json"
    spec.write_text(json.dumps({"kind": "quintic", "name": "reach", "duration": 1.0, "samples": 6,
                                "start": {f"joint{i}": 0.0 for i in range(1, 8)},
                                "goal": {f"joint{i}": 0.1 * i for i in range(1, 8)}}))
    reports = []
    runs = []
    for name in ("cold", "warm"):
        out = tmp_path / name
        runs.append(_run(["validate", "xarm7", "--trajectory", str(spec), "--out", str(out), "--no-figures"],
                         env, tmp_path))
        reports.append((out / "metrics.json").read_bytes())
    cold, warm = runs
    assert cold["code"] in (0, 3) and warm["code"] == cold["code"]
    assert cold["lagrange"] and warm["lagrange"]
    assert {"yourdfpy", "trimesh", "sympy"} <= _roots(cold["heavy"])  # what the probe sees when it is there
    assert warm["heavy"] == []
    assert reports[0] == reports[1]
    assert b'"reference": "lagrange"' in reports[1]
