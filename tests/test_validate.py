"""`dynval validate` on arms other than the paper's: UR5, Panda and a URDF written for the tests.

The reports must say that the exact references agree with each other (RNEA and CRBA against the
independent Lagrangian) and say honestly how far Method 1 is from the exact reduced inertia: the gap a row
reports is recomputed here from Pinocchio's own kinetic energy and the model's inertias, with the paper's
Appendix formula written out in the test.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dynval.cli import main
from inputs import PANDA_GOAL, PANDA_START
from dynval.robots import EXAMPLE_ROBOTS, example_robot_data_dir, load_robot

DATA = Path(__file__).parent / "data"
README = Path(__file__).resolve().parents[1] / "README.md"

UR5_START = {"shoulder_pan_joint": 0.0, "shoulder_lift_joint": -1.2, "elbow_joint": 1.0, "wrist_1_joint": -0.5,
             "wrist_2_joint": 0.3, "wrist_3_joint": 0.0}
UR5_GOAL = {"shoulder_pan_joint": 1.4, "shoulder_lift_joint": -0.4, "elbow_joint": 2.0, "wrist_1_joint": -1.5,
            "wrist_2_joint": 1.1, "wrist_3_joint": 0.8}
BRANCH_START = {"j_yaw": 0.0, "j_pitch": 0.2, "j_roll": -0.5, "j_side": 0.3}
BRANCH_GOAL = {"j_yaw": 1.0, "j_pitch": -0.6, "j_roll": 1.5, "j_side": -0.4}

CASES = {
    "ur5": ("ur5", UR5_START, UR5_GOAL),
    "panda": ("panda", PANDA_START, PANDA_GOAL),
    "branch": (str(DATA / "branch_arm.urdf"), BRANCH_START, BRANCH_GOAL),
}


def quintic_file(folder: Path, name: str, start, goal, samples=41) -> Path:
    path = folder / f"{name}.json"
    path.write_text(json.dumps({"kind": "quintic", "name": f"{name}-reach", "duration": 2.0, "samples": samples,
                                "start": start, "goal": goal}))
    return path


@pytest.fixture(scope="module", params=sorted(CASES))
def report(request, tmp_path_factory):
    """`dynval validate ROBOT --trajectory <quintic spec> --out r`, run once per robot."""
    robot, start, goal = CASES[request.param]
    folder = tmp_path_factory.mktemp(request.param)
    spec = quintic_file(folder, request.param, start, goal)
    code = main(["validate", robot, "--trajectory", str(spec), "--no-figures", "--out", str(folder / "r")])
    assert code == 0
    doc = json.loads((folder / "r" / "metrics.json").read_text())
    return {"robot": load_robot(robot), "doc": doc, "folder": folder / "r", "spec": spec,
            "text": (folder / "r" / "report.md").read_text()}


def rows(doc, **match):
    return [r for r in doc["rows"] if all(r.get(k) == v for k, v in match.items())]


def test_exact_references_agree_with_the_lagrangian(report):
    doc, robot = report["doc"], report["robot"]
    for sampling in ("exact", "paper-fd"):
        tau = rows(doc, source="rnea", reference="lagrange", sampling=sampling)
        assert sorted(r["quantity"] for r in tau) == sorted(f"tau{i + 1}" for i in range(robot.nv))
        assert all(r["verdict"] == "pass" for r in tau), tau
        energy = rows(doc, source="crba", reference="lagrange", sampling=sampling, quantity="T")
        assert energy and all(r["verdict"] == "pass" for r in energy)


def test_aba_replay_gives_the_plan_back(report):
    """The RNEA torques of the exact quintic, replayed open loop through ABA, must give the plan back
    (a check of the pipeline and the integrator); the branch arm's continuous joint (nq != nv) is integrated
    on its manifold (cos, sin), as every other."""
    doc, robot = report["doc"], report["robot"]
    replay = rows(doc, source="plan", reference="aba-replay", sampling="exact")
    names = {r["quantity"] for r in replay}
    model = robot.model
    revolute = {f"omega{model.joints[j].idx_v + 1}" for j in range(1, model.njoints)
                if model.joints[j].shortname().startswith("JointModelR")}
    assert revolute and revolute <= names and "T" in names
    # open loop, integration errors grow (Panda: ~1e-5 relative in eps after 2 s): a relative bound, not
    # the round-off tolerance of the verdicts
    assert all(r["max_rel_error"] < 1e-3 for r in replay), [(r["quantity"], r["max_rel_error"]) for r in replay]


def test_method1_energy_and_exact_reading_pass_on_their_own_samples(report):
    doc = report["doc"]
    energy = rows(doc, source="method1", reference="crba", quantity="T", sampling="paper-fd")
    assert len(energy) == 12 and all(r["verdict"] == "pass" for r in energy)
    # DEN = inst: J*_i = 2T/omega_i^2 exactly (undefined only where a joint stands still)
    inst = [r for r in rows(doc, source="method1", reference="crba", sampling="paper-fd")
            if r["variant"].startswith("inst-") and r["quantity"].startswith("Jred")]
    assert inst and all((r.get("verdict_where_defined") or r["verdict"]) == "pass" for r in inst)


def method1_gap(robot, samples) -> dict[str, float]:
    """max |J*_i - 2T/omega_i^2| for the Appendix reading med-midrange-inst, written out from eq. 1 /
    Appendix step 7: J*_i = JS_i + (2T - JS_i*omega_i^2)/med(omega_i)^2, med = (max + min)/2, with 2T from
    Pinocchio's CRBA and JS_i = a^T I_S a of joint i's body (a its axis)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    # 2T = v^T M v with CRBA's M (pin.computeKineticEnergy does not take the Panda's mimic finger)
    two_t = np.array([samples.v[k] @ pin.crba(model, data, samples.q[k]) @ samples.v[k] for k in range(samples.n)])
    axes = {"X": np.array([1.0, 0, 0]), "Y": np.array([0, 1.0, 0]), "Z": np.array([0, 0, 1.0])}
    out = {}
    for j in range(1, model.njoints):
        short = model.joints[j].shortname()
        m = re.fullmatch(r"JointModelR(?:UB)?([XYZ])", short)
        if not m:
            continue  # prismatic joints are not Method 1 elements
        a = axes[m.group(1)]
        js = float(a @ model.inertias[j].inertia @ a)
        i = model.joints[j].idx_v
        w = samples.v[:, i]
        moving = np.abs(w) > 1e-12 * np.max(np.abs(w))
        med = 0.5 * (w.max() + w.min())
        j_star = js + (two_t - js * w**2) / med**2
        exact = two_t[moving] / w[moving] ** 2
        out[f"Jred{i + 1}"] = float(np.max(np.abs(j_star[moving] - exact)))
    return out


def test_method1_rows_say_how_far_the_appendix_reading_is(report):
    from dynval.trajectories.spec import build_trajectory

    robot, doc = report["robot"], report["doc"]
    samples = build_trajectory(robot, report["spec"])["paper-fd"]
    gaps = method1_gap(robot, samples)
    assert gaps
    for quantity, gap in gaps.items():
        (row,) = rows(doc, source="method1", variant="med-midrange-inst", reference="crba", sampling="paper-fd",
                      quantity=quantity)
        assert row["max_abs_error"] == pytest.approx(gap, rel=1e-9)
        assert row["verdict_where_defined"] == "fail" and row["max_rel_error"] > 0.05
    (sentence,) = [line for line in report["text"].splitlines()
                   if line.startswith("- `method1` `med-midrange-inst` disagrees with `crba` on the same samples")]
    assert any(f"max |error| {gap:.3g} kg*m^2" in sentence for gap in gaps.values()), sentence


def test_not_applicable_methods_are_visible(report):
    doc, text = report["doc"], report["text"]
    assert doc["notes"]["method2"].startswith("not applicable:")
    assert "planar 2R" in doc["notes"]["method2"]
    summary = text.split("## Summary", 1)[1].split("\n## ", 1)[0]
    # the verdict block names each method that does not apply, in one line (issue 20)
    assert "- **`method2`**: does not apply here: " + doc["notes"]["method2"].removeprefix("not applicable: ") in summary
    assert "- **`kinetostatics`**: does not apply here: " in summary


def test_report_names_the_joint_order(report):
    robot = report["robot"]
    expected = ", ".join(f"{i + 1} = `{n}`" for i, n in enumerate(robot.joint_names))
    assert expected in report["text"]
    assert report["doc"]["robot"]["name"] == robot.name
    assert report["doc"]["trajectory"]["samplings"] == ["exact", "paper-fd"]


def test_same_inputs_same_bytes(tmp_path):
    spec = quintic_file(tmp_path, "ur5", UR5_START, UR5_GOAL, samples=21)
    args = ["validate", "ur5", "--trajectory", str(spec), "--methods", "method1", "--references", "rnea,crba",
            "--no-figures"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    for name in ("metrics.json", "series.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    doc = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert doc["robot"]["source"] == "example-robot-data/ur_description/urdf/ur5_robot.urdf"
    assert "/" + str(tmp_path).strip("/") not in (tmp_path / "a" / "metrics.json").read_text()


def test_load_at_a_frame_is_minus_j_transpose_f(tmp_path):
    """RNEA with a force F at a frame's origin equals RNEA without it minus J^T F (virtual work), J the
    frame's translational Jacobian in world axes (computed here with Pinocchio's frame Jacobian)."""
    import pinocchio as pin

    from dynval import validate

    spec = {"kind": "quintic", "name": "r", "duration": 1.0, "samples": 11, "start": UR5_START, "goal": UR5_GOAL}
    force = np.array([5.0, -3.0, -20.0])
    plain = validate("ur5", spec, methods=[], references=["rnea"])
    loaded = validate("ur5", spec, methods=[], references=["rnea"], load="tool0:5,-3,-20")
    assert loaded.settings.report["load"] == {"frame": "tool0", "force": [5.0, -3.0, -20.0]}
    robot = plain.robot
    model = robot.model
    data = model.createData()
    fid = model.getFrameId("tool0")
    s = plain.samples["exact"]

    def tau(study):
        return np.stack([next(x for x in study.series if x.quantity == f"tau{i + 1}" and x.sampling == "exact").values
                         for i in range(model.nv)], axis=1)

    expected = tau(plain).copy()
    for k in range(s.n):
        jac = pin.computeFrameJacobian(model, data, s.q[k], fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        expected[k] -= jac.T @ force
    np.testing.assert_allclose(tau(loaded), expected, atol=1e-9)
    assert np.max(np.abs(tau(loaded) - tau(plain))) > 1.0
    # the same load as a field of the trajectory spec
    from_spec = validate("ur5", {**spec, "load": {"frame": "tool0", "force": [5, -3, -20]}}, methods=[],
                         references=["rnea"])
    np.testing.assert_array_equal(tau(from_spec), tau(loaded))


def test_csv_trajectory_with_spline_derivatives(tmp_path):
    t = np.linspace(0.0, 1.5, 31)
    cols = {"j_side": 0.2 * np.sin(t), "j_yaw": 0.5 * t**2, "j_roll": 2.0 * t, "j_pitch": -0.3 * t**3}
    lines = ["t," + ",".join(cols)] + [",".join([repr(float(t[k]))] + [repr(float(cols[c][k])) for c in cols])
                                       for k in range(len(t))]
    (tmp_path / "run.csv").write_text("\n".join(lines) + "\n")
    code = main(["validate", str(DATA / "branch_arm.urdf"), "--trajectory", str(tmp_path / "run.csv"),
                 "--derivatives", "spline", "--references", "rnea,crba,lagrange", "--no-figures",
                 "--out", str(tmp_path / "r")])
    assert code == 0
    doc = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert doc["trajectory"]["samplings"] == ["spline"]
    tau = rows(doc, source="rnea", reference="lagrange")
    assert len(tau) == 4 and all(r["verdict"] == "pass" for r in tau)
    assert "--derivatives spline" in doc["command"]
    text = (tmp_path / "r" / "report.md").read_text()
    assert "`method1` `med-midrange-inst` disagrees with `crba`" in text  # the summary uses the CSV's sampling


def test_limits_refused_or_warned(tmp_path, capsys):
    goal = dict(UR5_GOAL, elbow_joint=3.5)  # the UR5's elbow stops at +-pi
    spec = quintic_file(tmp_path, "far", UR5_START, goal, samples=11)
    args = ["validate", "ur5", "--trajectory", str(spec), "--methods", "method1", "--references", "crba",
            "--no-figures"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "elbow_joint" in err and "k = " in err and "--allow-limits" in err
    assert not (tmp_path / "a").exists()
    assert main([*args, "--allow-limits", "--out", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "elbow_joint" in err
    assert "**Warning**" in (tmp_path / "b" / "report.md").read_text()


def test_floating_base_is_refused_by_name(tmp_path, capsys):
    (tmp_path / "floater.urdf").write_text("""<?xml version="1.0"?>
<robot name="floater">
  <link name="world"/>
  <link name="body"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
  </inertial></link>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
  </inertial></link>
  <joint name="free" type="floating"><parent link="world"/><child link="body"/></joint>
  <joint name="j1" type="revolute"><parent link="body"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
""")
    spec = quintic_file(tmp_path, "s", {"j1": 0.0}, {"j1": 0.5})
    assert main(["validate", str(tmp_path / "floater.urdf"), "--trajectory", str(spec), "--no-figures",
                 "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "floating" in err and "'free'" in err


def test_paper_study_is_a_preset_of_validate():
    from dynval import validate
    from dynval.paper.study import paper_study

    pick = dict(methods=["kinetostatics", "method1"], references=["rnea", "crba", "lagrange"])
    paper = paper_study(**pick)
    general = validate("paper-2r", "paper-path", **pick)
    assert [r.to_dict() for r in general.rows] == [r.to_dict() for r in paper.rows]
    assert any(r.source == "rnea" and r.reference == "lagrange" for r in general.rows)
    assert general.settings.gravity == paper.settings.gravity and general.settings.load == paper.settings.load
    assert sorted(general.samples) == sorted(paper.samples) == ["exact", "paper-fd"]


def test_example_robot_table_entries_exist_and_are_fixed_base_arms():
    base = example_robot_data_dir()
    assert base is not None
    for name, rel in EXAMPLE_ROBOTS.items():
        assert (base / rel).is_file(), name
        robot = load_robot(name)
        model = robot.model
        assert all(model.joints[j].nv == 1 or model.joints[j].shortname() == "JointModelMimic"
                   for j in range(1, model.njoints)), name  # no free/planar joint (a mimic joint has nv = 0)
        assert model.nv >= 2, name


def test_robots_command_lists_names_and_availability():
    proc = subprocess.run([sys.executable, "-m", "dynval", "robots"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = {line.split()[0]: line for line in proc.stdout.splitlines()}
    for name in ("paper-2r", "ur5", "panda", *EXAMPLE_ROBOTS):  # each is loaded: it says whether it loads
        assert name in lines and "loads (" in lines[name], lines.get(name)
    assert "loads (8 joints, 1 mimic)" in lines["panda"]


def test_dataframes(tmp_path):
    pd = pytest.importorskip("pandas")
    from dynval import to_dataframe, validate

    spec = {"kind": "quintic", "name": "r", "duration": 1.0, "samples": 11, "start": UR5_START, "goal": UR5_GOAL}
    study = validate("ur5", spec, methods=["method1"], references=["crba"])
    rows_df = to_dataframe(study)
    assert len(rows_df) == len(study.rows)
    assert set(rows_df["verdict"]) <= {"pass", "fail", "undefined"}
    series_df = to_dataframe(study, "series")
    assert len(series_df) == sum(len(s.k) for s in study.series)
    assert (series_df["value"].isna() == ~series_df["defined"]).all()
    assert isinstance(series_df, pd.DataFrame)


def test_readme_python_api_example_runs(tmp_path, monkeypatch):
    text = README.read_text()
    section = text.split("\n## Python API", 1)[1].split("\n## ", 1)[0]  # this section only
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "the README's Python API section has no python code block"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile("\n".join(blocks), str(README), "exec"), namespace)  # noqa: S102 - our own README
    assert (tmp_path / "ur5-report" / "metrics.json").is_file()
    assert namespace["study"].rows


def test_method1_on_nonuniform_samples_is_a_visible_note(tmp_path):
    from dynval import validate

    t = np.array([0.0, 0.1, 0.25, 0.3, 0.5, 0.62, 0.8])
    cols = {"j_yaw": t**2, "j_pitch": 0.1 * t, "j_roll": t, "j_side": -t**2}
    lines = ["t," + ",".join(cols)] + [",".join([repr(float(t[k]))] + [repr(float(cols[c][k])) for c in cols])
                                       for k in range(len(t))]
    (tmp_path / "nu.csv").write_text("\n".join(lines) + "\n")
    study = validate(DATA / "branch_arm.urdf", tmp_path / "nu.csv", references=["rnea", "lagrange"])
    assert "not uniformly spaced" in study.notes["method1"]
    assert not [r for r in study.rows if r.source == "method1"]
    tau = [r for r in study.rows if r.source == "rnea" and r.reference == "lagrange"]
    assert len(tau) == 4 and all(r.verdict == "pass" for r in tau)
