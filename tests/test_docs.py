"""docs/: every example file is loaded and run, every field of real reports is in docs/report-schema.md (and every
field it names exists), the README links every doc, and nothing in the repository points outside it.

What the examples must do is checked against something written here: the quintic's and the Fourier series'
closed forms, the cubic polynomials the example CSV was written from, Pinocchio's forward kinematics (the four-bar's
loop closes) and the power balance of the closed loop (the crank's torque times its speed is the rate of change of
the linkage's energy, T + V from Pinocchio's CRBA and potential energy, differentiated along the closed motion).
The schema's field list is derived from the reports' JSON, never written out here.
"""

from __future__ import annotations

import csv
import gzip
import io
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from dynval.checks.diff import diff_urdfs
from dynval.checks.log import ColumnMap, check_log
from dynval.cli import main
from dynval.report.files import CSV_COLUMNS, metrics_document
from dynval.robots import load_robot
from dynval.study import StudyRequest, run_study
from dynval.trajectories.common import JointLimitWarning
from dynval.trajectories.spec import build_trajectory
from dynval.validate import compare_engines

sys.path.insert(0, str(Path(__file__).parent))
from test_robot_block import URDF as JOINT_TABLE_URDF  # noqa: E402  (continuous, prismatic, mimic, both rotor kinds)

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXAMPLES = DOCS / "examples"
SCHEMA = DOCS / "report-schema.md"
GOLDEN = Path(__file__).parent / "golden" / "files"
UR5_CSV = {  # the cubics ur5-measured.csv was written from (its header comment says so): c0, c1, c2, c3
    "shoulder_pan_joint": (0.0, 0.3, 0.2, -0.08), "shoulder_lift_joint": (-1.2, 0.0, 0.25, -0.1),
    "elbow_joint": (1.0, 0.1, 0.1, -0.05), "wrist_1_joint": (-0.5, 0.2, 0.0, 0.02),
    "wrist_2_joint": (0.3, -0.2, 0.05, 0.0), "wrist_3_joint": (0.0, 0.4, -0.1, 0.01)}


def golden(name: str, file: str) -> bytes:
    return gzip.decompress((GOLDEN / name / f"{file}.gz").read_bytes())


# --- the examples ---------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def four_bar(tmp_path_factory):
    """`dynval validate` on the four-bar example, as a user runs it: the exit code and the report's two files."""
    out = tmp_path_factory.mktemp("four_bar") / "report"
    code = main(["validate", str(EXAMPLES / "four-bar.urdf"), "--trajectory", str(EXAMPLES / "four-bar-quintic.yaml"),
                 "--out", str(out), "--figures", "none"])
    series: dict[tuple, dict[int, str]] = {}
    with open(out / "series.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        series.setdefault((r["quantity"], r["source"], r["variant"], r["sampling"], r["coordinates"]), {})[
            int(r["k"])] = r["value"]
    return {"code": code, "doc": json.loads((out / "metrics.json").read_text()), "series": series,
            "header": (out / "series.csv").read_text().splitlines()[0]}


def test_the_four_bar_example_closes_its_loop_and_its_engines_agree(four_bar):
    doc = four_bar["doc"]
    assert four_bar["code"] == 0
    assert doc["verdicts"]["engines"]["verdict"] == "agree"
    engine = [r for r in doc["rows"] if r["kind"] == "engine"]
    assert {r["source"] for r in engine} == {"constraint", "crba"} and all(r["verdict"] == "pass" for r in engine)
    # the report's closures are the closure file's, as written there
    written = yaml.safe_load((EXAMPLES / "four-bar.closures.yaml").read_text())["closures"]
    assert [{k: c[k] for k in ("name", "type", "frame1", "frame2", "actuated", "near")} for c in written] == \
        [{k: c[k] for k in ("name", "type", "frame1", "frame2", "actuated", "near")} for c in doc["robot"]["closures"]]
    robot = load_robot(EXAMPLES / "four-bar.urdf")
    samples = build_trajectory(robot, EXAMPLES / "four-bar-quintic.yaml")["exact"]
    model, data = robot.model, robot.model.createData()
    tip1, tip2 = model.getFrameId("coupler_tip"), model.getFrameId("rocker_tip")
    spec = yaml.safe_load((EXAMPLES / "four-bar-quintic.yaml").read_text())
    s = samples.t / spec["duration"]
    crank = spec["start"]["joint_crank"] + (spec["goal"]["joint_crank"] - spec["start"]["joint_crank"]) * (
        10 * s**3 - 15 * s**4 + 6 * s**5)
    assert np.allclose(samples.theta[:, 0], crank, rtol=0, atol=1e-12)  # the crank follows the spec
    for q in samples.q:  # the loop closes at every sample, in the mode the closure file's `near` asks: C above A-D
        pin.framesForwardKinematics(model, data, q)
        c1, c2 = data.oMf[tip1].translation, data.oMf[tip2].translation
        assert np.linalg.norm(c1 - c2) < 1e-12 and c1[2] > 0.1
    # power balance: tau_crank * omega_crank = d(T + V)/dt along the closed motion (central difference, h = 1e-5 s)
    tau = four_bar["series"][("tau1", "constraint", "", "exact", "joint")]

    def energy(q, v):
        return 0.5 * v @ pin.crba(model, data, q) @ v + pin.computePotentialEnergy(model, data, q)

    h = 1e-5
    power, rate = [], []
    for k in range(1, len(samples.t) - 1):
        qp, vp, _ = samples.motion.state(samples.t[k] + h)
        qm, vm, _ = samples.motion.state(samples.t[k] - h)
        rate.append((energy(qp, vp) - energy(qm, vm)) / (2 * h))
        power.append(float(tau[k]) * samples.v[k, 0])
    assert np.max(np.abs(np.subtract(power, rate))) < 1e-7 * np.max(np.abs(power))


def quintic(spec, t):
    s = t / spec["duration"]
    start = np.array([spec["start"][j] for j in UR5_CSV])
    d = np.array([spec["goal"][j] for j in UR5_CSV]) - start
    return (start + d * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None],
            d * ((30 * s**2 - 60 * s**3 + 30 * s**4) / spec["duration"])[:, None])


def fourier(spec, t):
    wf = 2 * np.pi * spec["base_frequency"]
    q, v, a = (np.zeros((len(t), 6)) for _ in range(3))
    for i, j in enumerate(UR5_CSV):
        q[:, i] = spec["offset"][j]
        for key, sign in (("a", 1.0), ("b", -1.0)):
            c = spec.get(key, {}).get(j, [])
            for l, x in enumerate([c] if isinstance(c, (int, float)) else c, start=1):
                w = wf * l
                if key == "a":
                    q[:, i] += x / w * np.sin(w * t)
                    v[:, i] += x * np.cos(w * t)
                    a[:, i] -= x * w * np.sin(w * t)
                else:
                    q[:, i] -= x / w * np.cos(w * t)
                    v[:, i] += x * np.sin(w * t)
                    a[:, i] += x * w * np.cos(w * t)
    return q, v, a


def cubic(t, order=0):
    c = np.array([UR5_CSV[j] for j in UR5_CSV])  # (6, 4)
    powers = [np.polynomial.polynomial.polyder(row, order) if order else row for row in c]
    return np.stack([np.polynomial.polynomial.polyval(t, p) for p in powers], axis=1)


@pytest.mark.parametrize("example", ["ur5-quintic.yaml", "ur5-fourier.json", "ur5-csv.yaml", "ur5-measured.csv"])
def test_each_ur5_example_is_the_motion_it_says_and_the_engines_agree_on_it(example):
    study = compare_engines("ur5", EXAMPLES / example)
    assert [r for r in study.rows if r.kind == "engine"] and all(r.verdict == "pass" for r in study.rows)
    (sampling,) = study.samples
    s = study.samples[sampling]
    names = list(study.robot.joint_names)
    assert names == list(UR5_CSV)
    if example.endswith("quintic.yaml"):
        spec = yaml.safe_load((EXAMPLES / example).read_text())
        q, v = quintic(spec, s.t)
        assert sampling == "exact" and np.allclose(s.theta, q, atol=1e-12) and np.allclose(s.v, v, atol=1e-12)
        assert np.allclose(s.v[[0, -1]], 0.0, atol=1e-15)  # rest to rest
    elif example.endswith(".json"):
        spec = json.loads((EXAMPLES / example).read_text())
        q, v, a = fourier(spec, s.t)
        assert sampling == "exact" and all(np.allclose(x, y, atol=1e-12) for x, y in ((s.theta, q), (s.v, v), (s.a, a)))
    else:  # the CSV's positions are the cubics; spline derivatives are exact for cubics, central ones are not
        assert np.allclose(s.theta, cubic(s.t), atol=1e-12)
        if example.endswith(".yaml"):
            assert sampling == "spline" and study.trajectory == "ur5-measured"
            assert np.allclose(s.v, cubic(s.t, 1), atol=1e-9) and np.allclose(s.a, cubic(s.t, 2), atol=1e-8)
            assert study.settings.report["load"] == {"frame": "tool0", "force": [0.0, 0.0, -20.0]}
        else:
            assert sampling == "central" and study.trajectory == "ur5-measured" and study.settings.load is None


#: every file of docs/examples and the test that loads it
EXERCISED = {
    "four-bar.urdf": test_the_four_bar_example_closes_its_loop_and_its_engines_agree,
    "four-bar.closures.yaml": test_the_four_bar_example_closes_its_loop_and_its_engines_agree,
    "four-bar-quintic.yaml": test_the_four_bar_example_closes_its_loop_and_its_engines_agree,
    "ur5-quintic.yaml": test_each_ur5_example_is_the_motion_it_says_and_the_engines_agree_on_it,
    "ur5-fourier.json": test_each_ur5_example_is_the_motion_it_says_and_the_engines_agree_on_it,
    "ur5-csv.yaml": test_each_ur5_example_is_the_motion_it_says_and_the_engines_agree_on_it,
    "ur5-measured.csv": test_each_ur5_example_is_the_motion_it_says_and_the_engines_agree_on_it,
}


def test_every_example_is_exercised_and_every_link_of_the_docs_resolves():
    assert {p.name for p in EXAMPLES.iterdir()} == set(EXERCISED)
    linked = set()
    for page in [ROOT / "README.md", *DOCS.glob("*.md")]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" in target:
                continue
            path = (page.parent / target).resolve()
            assert path.exists(), (page.name, target)
            linked.add(path)
    # every example is linked from a doc, every doc from the README
    assert {EXAMPLES / name for name in EXERCISED} <= linked
    readme = (ROOT / "README.md").read_text()
    for page in DOCS.glob("*.md"):
        assert f"](docs/{page.name})" in readme, page.name


def test_nothing_in_the_repository_points_outside_it():
    """No tracked text file names the team's brief (its folder, its file names) or a path of this machine."""
    outside = re.compile(r"\.\./shared|\bshared/(spec|paper)\b|/work/|\b(REPORT-SCHEMA|TRAJECTORY-SPEC)\b|"
                         r"\b(VALIDATION|PINOCCHIO-NOTES|ARCHITECTURE)\.md\b")
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    found = []
    for name in files:
        path = ROOT / name
        if path == Path(__file__).resolve():  # this file names what it looks for
            continue
        if not path.is_file() or path.suffix in (".gz", ".png", ".stl", ".dae", ".parquet"):
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        found += [f"{name}: {m.group(0)}" for m in outside.finditer(text)]
    assert not found, found[:10]


# --- the report schema --------------------------------------------------------------------------------------

def schema_tables() -> dict[str, list[tuple[list[str], str]]]:
    """docs/report-schema.md's tables by the ``##`` section they are in and the heading of their first column
    (``metrics.json/field``, ``series.csv/column``): (the code spans of the first cell, the rest of the row) per row."""
    out: dict[str, list[tuple[list[str], str]]] = {}
    section = table = ""
    for line in SCHEMA.read_text().splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
        elif line.startswith("| `"):
            first, _, rest = line[1:].partition(" | ")
            out.setdefault(f"{section}/{table}", []).append((re.findall(r"`([^`]+)`", first), rest))
        elif line.startswith("| "):
            table = line[2:].partition(" |")[0].strip()
    return out


def documented() -> tuple[set[str], dict[str, str]]:
    """The field paths the schema documents (``a.b``, ``a[].b``, ``<name>`` for a key that is data) and the shapes
    used more than once (path -> shape name)."""
    fields, shapes = set(), {}
    for names, rest in schema_tables()["metrics.json/field"]:
        shape = re.fullmatch(r"`(\w+)` \|", rest.strip())
        if shape:
            shapes.update({n: shape.group(1) for n in names})
        else:
            fields.update(names)
    return fields, shapes


def json_paths(doc, shapes: dict[str, str], prefix: str = "") -> set[str]:
    """Every field path of a JSON document; a path inside a shape used more than once is written from the shape."""
    out: set[str] = set()
    if isinstance(doc, dict):
        for key, value in doc.items():
            path = f"{prefix}.{key}" if prefix else key
            out.add(path)
            out |= json_paths(value, shapes, shapes.get(path, path))
    elif isinstance(doc, list):
        for value in doc:
            out |= json_paths(value, shapes, prefix + "[]")
    return out


def ancestors(pattern: str) -> list[str]:
    """The containers a documented field is in: ``a.b[].c`` -> ``a``, ``a.b`` (a list's items are no field)."""
    parts = pattern.split(".")
    return [".".join(parts[:i]).removesuffix("[]") for i in range(1, len(parts))]


def pattern_regex(pattern: str) -> re.Pattern:
    """A documented path as a regex: ``<name>`` stands for any one key (data, not a field name)."""
    return re.compile("".join(r"[^.\[\]]+" if part.startswith("<") else re.escape(part)
                              for part in re.split(r"(<[^>]+>)", pattern)))


def covered_by(fields: set[str]):
    """A path is documented when a field of the schema is it, or is inside it (an object whose fields are listed)."""
    regexes = [pattern_regex(p) for p in sorted(fields | {a for f in fields for a in ancestors(f)})]
    return lambda path: any(r.fullmatch(path) for r in regexes)


@pytest.fixture(scope="module")
def reports(four_bar, tmp_path_factory):
    """Real metrics.json documents: every golden report (the paper presets, validate and compare on ur5 and
    panda), the four-bar's closed loop as written here, the joint-table arm (a continuous joint, a prismatic one,
    a mimic follower, both kinds of rotor inertia), a check-log with friction and a diff."""
    out = {p.parent.name: json.loads(golden(p.parent.name, "metrics.json"))
           for p in sorted(GOLDEN.glob("*/metrics.json.gz"))}
    out["four-bar"] = four_bar["doc"]
    tmp = tmp_path_factory.mktemp("schema")
    (tmp / "joint_table.urdf").write_text(JOINT_TABLE_URDF)
    arm = load_robot(tmp / "joint_table.urdf")
    spec = {"kind": "quintic", "name": "r", "duration": 1.0, "samples": 5, "samplings": ["exact"],
            "start": {"shoulder": 0.1, "wrist": 0.2, "slide": 0.1}, "goal": {"shoulder": 2.1, "wrist": -0.3, "slide": 0.2}}
    with pytest.warns(JointLimitWarning):  # the shoulder leaves its upper limit 2.0 rad: a warning in meta.warnings
        out["joint-table"] = metrics_document(run_study(StudyRequest(robot=arm, trajectory=spec, methods=(),
                                                                     references=("rnea", "crba"), allow_limits=True)))
    ur5 = load_robot("ur5")
    s = build_trajectory(ur5, EXAMPLES / "ur5-quintic.yaml")["exact"]
    model = ur5.model
    data = model.createData()
    tau = np.array([pin.rnea(model, data, q, v, a) for q, v, a in zip(s.q, s.v, s.a)])
    tau += 0.2 * s.v + 0.1 * np.sign(s.v)  # viscous and Coulomb friction for the fit to find
    # a ROS-style export: the joints named by text columns, in the file's own order (here reversed)
    order = list(reversed(range(len(ur5.joint_names))))  # the file's joint n is the robot's joint order[n]
    n = range(len(order))
    lines = [",".join(["t", *(f"name{i}" for i in n), *(f"pos{i}" for i in n), *(f"eff{i}" for i in n)])]
    lines += [",".join([repr(float(s.t[k])), *(ur5.joint_names[j] for j in order),
                        *(repr(float(s.theta[k, j])) for j in order), *(repr(float(tau[k, j])) for j in order)])
              for k in range(len(s.t))]
    (tmp / "log.csv").write_text("\n".join(lines) + "\n")
    out["check-log"] = metrics_document(check_log(ur5, tmp / "log.csv", friction=("viscous", "coulomb"),
                                                  columns=ColumnMap.parse("name=name{i},q=pos{i},tau=eff{i}"),
                                                  references=("rnea",)).study)
    assert out["check-log"]["meta"]["log"]["file_joint_order"] == [ur5.joint_names[i] for i in order]
    # B: the upper arm's ixx 1 % larger, a rotor inertia on the elbow, and no tool0 (a massless frame link: a link
    # one file lacks)
    text = Path(ur5.path).read_text().replace('ixx="0.22689067591"', 'ixx="0.2291595826691"')
    elbow = text.index('<joint name="elbow_joint"')
    dynamics = text.index('<dynamics damping="0.0" friction="0.0"/>', elbow)
    text = text[:dynamics] + '<dynamics damping="0.0" friction="0.0" armature="0.01"/>' + text[dynamics + 39:]
    text, links = re.subn(r'<link name="tool0">.*?</link>', "", text, flags=re.S)
    text, joints = re.subn(r'<joint name="wrist_3_link-tool0_fixed_joint".*?</joint>', "", text, flags=re.S)
    assert links == joints == 1
    (tmp / "ur5_b.urdf").write_text(text)
    out["diff"] = metrics_document(diff_urdfs(ur5, tmp / "ur5_b.urdf", EXAMPLES / "ur5-quintic.yaml").study)
    return out


def test_every_field_of_real_reports_is_documented(reports):
    fields, shapes = documented()
    assert {"gap", "robot"} <= set(shapes.values())
    covered = covered_by(fields)
    for name, doc in reports.items():
        missing = sorted(p for p in json_paths(doc, shapes) if not covered(p))
        assert not missing, (name, missing)


def test_every_field_the_schema_names_exists(reports):
    fields, shapes = documented()
    seen = set().union(*(json_paths(doc, shapes) for doc in reports.values()))
    named = sorted(f for f in fields if not any(pattern_regex(f).fullmatch(p) for p in seen))
    assert not named, named
    # the top-level fields in the order metrics.json writes them
    top = [n for names, _ in schema_tables()["metrics.json/field"] for n in names if "." not in n and "[" not in n]
    assert [k for k in top if k in reports["four-bar"]] == list(reports["four-bar"])


def test_series_csv_is_as_documented_and_every_row_recomputes_from_it(four_bar):
    columns = [names[0] for names, _ in schema_tables()["series.csv/column"]]
    assert four_bar["header"] == ",".join(columns) == ",".join(CSV_COLUMNS)
    for name in ("validate-ur5", "paper-2r-literal-paper-path", "four-bar"):
        if name == "four-bar":
            doc, series = four_bar["doc"], four_bar["series"]
        else:
            doc, series = json.loads(golden(name, "metrics.json")), {}
            for r in csv.DictReader(io.StringIO(golden(name, "series.csv").decode())):
                series.setdefault((r["quantity"], r["source"], r["variant"], r["sampling"], r["coordinates"]), {})[
                    int(r["k"])] = r["value"]
        for row in doc["rows"]:  # the rule the schema states, row by row
            q, c = row["quantity"], row["coordinates"]
            own = (q, row["source"], row["variant"], row["sampling"], c)
            if own not in series:
                (own,) = [key for key in series if key[:3] == own[:3] and key[4] == c]
            ref = (q, row["reference"], row["source"], row["sampling"], c)
            ref = ref if row["reference"] == "premise" and ref in series else (q, row["reference"], "", row["sampling"], c)
            a, b = series[own], series[ref]
            both = [k for k in a if k in b and "undefined" not in (a[k], b[k])]
            assert len(both) == row["samples_compared"], (name, row)
            if both:
                err = {k: abs(float(a[k]) - float(b[k])) for k in both}
                assert max(err.values()) == row["max_abs_error"], (name, row)
                assert err[row["k_at_max"]] == row["max_abs_error"]
