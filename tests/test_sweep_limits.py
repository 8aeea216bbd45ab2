"""The sweep's case limit (``SWEEP_CASES``, ``--max-cases``) counts what the expansion builds, and refuses
a sweep before any work; a number too large for a float is a named error (issue 17, classes 3 and 4).

The independent count is the expansion itself (``len(expand(spec))``), and the grids written by hand below.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dynval import limits
from dynval.errors import SettingsError
from dynval.robots import URDF_DIR
from dynval.sweep import expand, parse_sweep
from dynval.sweep import spec as sweep_spec
from dynval.sweep.spec import case_count

LIMIT_WORDS = ("cases is more than the limit of", "--max-cases N", "$DYNVAL_MAX_CASES")
FACTORS_2 = {"from": 1.1, "to": 1.2, "num": 2}

#: Every perturbation form (cases each: 1, 2, 3, 2*1*3, 1, 2*(2*2*3)*3, 3, 2 = 90) on the paper's 2R arm;
#: 2 speeds, 2 g, 2 servo drives, 2 RT: 2 * 90 * 2 * 2 * 2 = 1,440 cases.
PERTURBATION_FORMS = {
    "robots": ["paper-2r"],
    "trajectories": [{"kind": "paper-path", "vary": {"fv": [40.0, 80.0]}}],
    "perturbations": [
        {"kind": "none"},
        {"kind": "scale", "name": "body", "mass": [0.9, 1.1], "inertia": "mass"},
        {"kind": "scale", "name": "inertia", "inertia": [0.8, 1.2, 1.5]},
        {"kind": "scale", "name": "axes", "inertia": {"xx": [1.2, 1.5], "zz": [0.7, 0.8, 0.9]}},
        {"kind": "scale", "name": "one-shift", "com": [0.0, 0.0, 0.01]},
        {"kind": "scale", "name": "all", "mass": [0.9, 1.1], "inertia": {"xx": [1.2, 1.5], "yy": FACTORS_2,
                                                                        "zz": [0.7, 0.8, 0.9]},
         "com": [[0.0, 0.0, 0.01], [0.0, 0.0, -0.01], [0.01, 0.0, 0.0]]},
        {"kind": "random", "name": "drawn", "seed": 1, "count": 3, "inertia": "mass",
         "mass": {"distribution": "uniform", "low": 0.9, "high": 1.1}},
        {"kind": "random", "name": "drawn-inertia", "seed": 2, "count": 2,
         "inertia": {"distribution": "normal", "mean": 1.0, "std": 0.05}},
    ],
    "settings": {"g": [9.81, 5.0], "servo": {"omega_n": [10.0, 20.0]}, "rt": [300.0, 500.0]},
    "methods": ["kinetostatics"], "references": ["rnea"],
}


def _trajectory_forms(tmp: Path) -> dict:
    """Every trajectory form, robots restricted per entry, and a paper arm given as a file (known to be one
    only once loaded). double_pendulum: (3 + 2 * 3 + 1 * 2) * 3 = 33; paper-2r by name and by file:
    2 * 3 * 2 RT each: 57 cases."""
    t = np.linspace(0.0, 1.0, 11)
    (tmp / "swing.csv").write_text("t,joint1,joint2\n" + "".join(f"{x!r},{0.3 * x * x!r},{-0.2 * x!r}\n" for x in t))
    shutil.copy(URDF_DIR / "paper_2r_literal.urdf", tmp / "my-arm.urdf")
    return {
        "robots": ["double_pendulum", "paper-2r", "my-arm.urdf"],
        "trajectories": [
            {"kind": "quintic", "name": "reach", "samples": 11, "robots": ["double_pendulum"],
             "start": {"joint1": 0.0, "joint2": 0.0}, "goal": {"joint1": 1.0, "joint2": -0.5},
             "vary": {"duration": [1.0, 2.0, 3.0]}},
            {"kind": "random-fourier", "name": "excite", "seed": 5, "amplitude": 0.4, "base_frequency": 0.5,
             "duration": 2.0, "samples": 21, "robots": ["double_pendulum"],
             "count": 3, "vary": {"harmonics": [2, 3]}},
            {"kind": "csv", "name": "swing", "path": "swing.csv", "robots": ["double_pendulum"]},
            {"kind": "paper-path", "robots": ["paper-2r", "my-arm.urdf"], "vary": {"fv": [40.0, 80.0]}},
        ],
        "perturbations": [{"kind": "none"}, {"kind": "scale", "mass": [0.9, 1.1]}],
        "derivatives": ["central", "spline"],
        "settings": {"rt": [300.0, 500.0]},
        "methods": ["kinetostatics"], "references": ["rnea"],
    }


def test_case_count_is_what_the_expansion_builds_for_every_perturbation_form():
    spec = parse_sweep(PERTURBATION_FORMS)
    cases = expand(spec)
    assert len(cases) == 1440  # the grids as written (PERTURBATION_FORMS)
    assert case_count(spec) == len(cases)
    per_entry = {}
    for c in cases:
        per_entry[c.params["perturbation"]] = per_entry.get(c.params["perturbation"], 0) + 1
    assert {k: v // 16 for k, v in per_entry.items()} == {  # 16 = 2 speeds x 2 g x 2 servo x 2 RT
        "nominal": 1, "body": 2, "inertia": 3, "axes": 6, "one-shift": 1, "all": 72, "drawn": 3, "drawn-inertia": 2}


def test_case_count_is_what_the_expansion_builds_for_every_trajectory_form(tmp_path):
    doc = _trajectory_forms(tmp_path)
    spec = parse_sweep(doc, base_dir=tmp_path)
    cases = expand(spec)
    assert len(cases) == 57  # the grids as written (_trajectory_forms)
    assert case_count(spec) == len(cases)


def test_case_count_of_a_robot_file_with_several_rt_is_an_upper_bound(tmp_path):
    """A URDF file that is not one of the paper's arms ignores rt; counted before it is loaded, it counts them."""
    text = (URDF_DIR / "paper_2r_literal.urdf").read_text()
    assert '<robot name="paper-2r">' in text
    (tmp_path / "other.urdf").write_text(text.replace('<robot name="paper-2r">', '<robot name="other-2r">'))
    doc = {"robots": ["other.urdf"], "methods": ["kinetostatics"], "references": ["rnea"],
           "trajectories": [{"kind": "quintic", "name": "reach", "duration": 1.0, "samples": 11,
                             "start": {"joint1": 0.0, "joint2": 0.0}, "goal": {"joint1": 1.0, "joint2": -0.5}}],
           "perturbations": [{"kind": "none"}, {"kind": "scale", "mass": [0.9, 1.1]}],
           "settings": {"rt": [300.0, 500.0]}}
    spec = parse_sweep(doc, base_dir=tmp_path)
    assert len(expand(spec)) == 3 and case_count(spec) == 3 * 2  # rt ignored by an arm not the paper's


@pytest.mark.parametrize("perturbation", [
    {"kind": "scale", "com": [[0.0, 0.0, 0.001 * i] for i in range(20)]},
    {"kind": "scale", "inertia": {"xx": [1.1, 1.2, 1.3, 1.4], "yy": [1.1, 1.2, 1.3, 1.4], "zz": [1.1, 1.2, 1.3]}},
])
def test_the_limit_counts_com_shifts_and_per_axis_grids(perturbation, monkeypatch):
    """The reviewer's reproduction (DYNVAL_MAX_CASES=10): 20 shifts, and 4 x 4 x 3 factors, are refused."""
    doc = {"robots": ["paper-2r"], "trajectories": ["paper-path"], "perturbations": [perturbation]}
    assert len(expand(parse_sweep(doc))) > 10  # 20, 48
    monkeypatch.setenv(limits.SWEEP_CASES.env, "10")
    with pytest.raises(SettingsError) as info:
        parse_sweep(doc)
    assert all(w in str(info.value) for w in LIMIT_WORDS) and "\n" not in str(info.value)


def test_a_billion_case_perturbation_grid_is_refused_at_parse(monkeypatch):
    """1,000 x 1,000 x 1,000 per-axis factors and 5,000 centre-of-mass shifts in two entries: 1,000,005,000
    cases (the old count said 4), refused before any is built (the expansion would take hours)."""
    axis = {"from": 1.0, "to": 2.0, "num": 1000}
    doc = {"robots": ["paper-2r"], "trajectories": ["paper-path"],
           "perturbations": [{"kind": "scale", "name": "axes", "inertia": {"xx": axis, "yy": axis, "zz": axis}},
                             {"kind": "scale", "name": "shifts",
                              "com": [[0.0, 0.0, 1e-6 * i] for i in range(5000)]}]}
    with pytest.raises(SettingsError) as info:
        parse_sweep(doc)
    message = str(info.value)
    assert message.startswith("sweep spec: perturbations[0]: its grid: 1,000,000,000 cases is more than the limit")
    assert all(w in message for w in LIMIT_WORDS) and "\n" not in message
    # two entries below the limit each, together above it: the whole spec's count says so
    doc["perturbations"][0]["inertia"] = {"xx": {**axis, "num": 10}, "yy": {**axis, "num": 10}, "zz": 1.0}
    monkeypatch.setenv(limits.SWEEP_CASES.env, "5000")
    with pytest.raises(SettingsError, match=re.escape("sweep spec: 5,100 cases is more than the limit of 5,000")):
        parse_sweep(doc)


def test_the_total_is_refused_before_any_grid_point_is_checked(monkeypatch):
    """Two quintic entries of 100,000 durations each: 200,000 cases, refused from the grids' sizes, before
    the per-point checks (which took 9.5 s, growing with the entries)."""
    monkeypatch.delenv(limits.SWEEP_CASES.env, raising=False)
    calls = []
    real = sweep_spec.check_template
    monkeypatch.setattr(sweep_spec, "check_template", lambda *a, **k: (calls.append(1), real(*a, **k))[1])
    quintic = {"kind": "quintic", "samples": 11, "start": {"joint1": 0.0, "joint2": 0.0},
               "goal": {"joint1": 0.5, "joint2": 0.2}, "vary": {"duration": {"from": 1, "to": 2, "num": 100000}}}
    doc = {"robots": ["double_pendulum"], "trajectories": [{**quintic, "name": "a"}, {**quintic, "name": "b"}]}
    with pytest.raises(SettingsError) as info:
        parse_sweep(doc)
    assert str(info.value).startswith("sweep spec: 200,000 cases is more than the limit of 100,000")
    assert all(w in str(info.value) for w in LIMIT_WORDS)
    assert len(calls) == 0  # of the 200,000 points
    # within the limit, every point is still checked (and a bad one named)
    doc["trajectories"] = [{**quintic, "name": "a", "vary": {"duration": [1.0, -2.0, 3.0]}}]
    with pytest.raises(SettingsError, match=re.escape("sweep spec: trajectories[0]")):
        parse_sweep(doc)
    assert len(calls) == 2  # the first point passed, the second is refused


@pytest.mark.parametrize("settings, where", [
    ({"g": [9.81, 10 ** 400]}, "settings.g[1]"),
    ({"rt": [-(10 ** 400)]}, "settings.rt[0]"),
    ({"rt": {"from": 1, "to": 10 ** 400, "num": 3}}, "settings.rt.to"),
])
def test_a_whole_number_beyond_float64_is_a_named_error(settings, where):
    """JSON and YAML read 1 followed by 400 zeros as a Python int, which float() cannot hold."""
    doc = {"robots": ["paper-2r"], "trajectories": ["paper-path"], "settings": settings}
    with pytest.raises(SettingsError) as info:
        parse_sweep(doc)
    message = str(info.value)
    assert message == f"sweep spec: {where} must be a finite number, got an integer of 401 digits"


def test_a_whole_number_beyond_float64_from_a_file_exits_2(tmp_path):
    """Through the command line, from JSON and YAML: one line, exit 2 (was an internal error, exit 1)."""
    big = "1" + "0" * 400
    (tmp_path / "s.json").write_text('{"robots": ["paper-2r"], "trajectories": ["paper-path"], '
                                     '"settings": {"g": [%s]}}' % big)
    (tmp_path / "s.yaml").write_text("robots: [paper-2r]\ntrajectories: [paper-path]\nsettings: {rt: [%s]}\n" % big)
    env = {k: v for k, v in os.environ.items() if not k.startswith("DYNVAL_")}
    for name, where in (("s.json", "settings.g[0]"), ("s.yaml", "settings.rt[0]")):
        run = subprocess.run([sys.executable, "-W", "error", "-m", "dynval", "sweep", name, "--out", "out"],
                             cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env)
        assert run.returncode == 2, run.stderr
        assert len(run.stderr.strip().splitlines()) == 1 and run.stdout == ""
        assert f"{where} must be a finite number" in run.stderr and not (tmp_path / "out").exists()


@pytest.mark.parametrize("where", ["robot", "trajectory", "closures"])
def test_a_sweep_naming_a_file_longer_than_the_file_system_allows_is_one_line(tmp_path, where):
    """A reviewer's finding: a robot, trajectory or closure file of a sweep spec named with over 255 bytes made
    Path.is_file() raise ENAMETOOLONG: an internal error. It is now the spec's SettingsError naming the entry."""
    from dynval.errors import SettingsError
    from dynval.sweep import parse_sweep

    long = "a" * 300
    doc = {"robots": ["paper-2r"], "trajectories": ["paper-path"]}
    if where == "robot":
        doc["robots"] = [f"{long}.urdf"]
    elif where == "trajectory":
        doc["trajectories"] = [f"{long}.yaml"]
    else:
        doc["robots"] = [{"robot": "paper-2r", "closures": f"{long}.yaml"}]
    with pytest.raises(SettingsError, match="longer than the file system allows") as info:
        parse_sweep(doc, base_dir=tmp_path)
    assert {"robot": "robots[0]: robot", "trajectory": "trajectories[0]: trajectory",
            "closures": "robots[0]: closures file"}[where] in str(info.value)


def test_a_varied_random_fourier_count_is_refused_at_parse():
    """A helper's finding: draw d of a random-fourier count uses rng([seed, d]) whatever the count, so varying
    the count repeats draws, and the sweep was refused only at expansion, as "cases 0 and 1 are the same case
    (a value listed twice?)". It is refused at parse, saying why."""
    from dynval.errors import SettingsError
    from dynval.sweep import parse_sweep

    doc = {"robots": ["ur5"], "trajectories": [{"kind": "random-fourier", "name": "excite", "seed": 3, "harmonics": 2,
                                                "amplitude": {"revolute": 0.2}, "base_frequency": 0.5,
                                                "duration": 1.0, "samples": 21, "vary": {"count": [1, 3]}}]}
    with pytest.raises(SettingsError, match=r"trajectories\[0\]\.vary: 'count' cannot vary: draw d of a "
                                            r"random-fourier count of 3 is draw d of a count of 1"):
        parse_sweep(doc)
