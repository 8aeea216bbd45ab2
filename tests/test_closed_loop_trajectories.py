"""Trajectories of a closed-loop arm: a spec of the actuated joints, closed through the loops.

Independent values: the 6R2T arm's closed-form geometry (tests/closed_form_6r2t.py: |GD| and |EF| as
functions of the absolute link angles, and their derivatives), the spec's own quintic written here, and
the study's constraint-vs-lagrange rows (two derivations of the closed loop's dynamics).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from closed_form_6r2t import closed_form, rates

SPEC = {"kind": "quintic", "name": "boom-lift", "duration": 2.0, "samples": 41,
        "start": {"joint_L3": 2.0, "joint_L4": 2.8}, "goal": {"joint_L3": 2.6, "joint_L4": 2.4}}


@pytest.fixture(scope="module")
def robot():
    from dynval.robots import load_robot

    return load_robot("paper-6r2t")


@pytest.fixture(scope="module")
def samplings(robot):
    from dynval.trajectories.spec import build_trajectory

    return build_trajectory(robot, SPEC)


def _quintic(t, q0, q1, T):
    s = t / T
    return (q0 + (q1 - q0) * (10 * s**3 - 15 * s**4 + 6 * s**5), (q1 - q0) * (30 * s**2 - 60 * s**3 + 30 * s**4) / T,
            (q1 - q0) * (60 * s - 180 * s**2 + 120 * s**3) / T**2)


def _column(robot, samples, joint, what="q"):
    m = robot.model
    j = m.joints[m.getJointId(joint)]
    return getattr(samples, what)[:, j.idx_q if what == "q" else j.idx_v]


def test_actuated_joints_follow_the_spec_and_the_loops_close(robot, samplings):
    geometry = closed_form("literal")
    s = samplings["exact"]
    assert set(s.independent) == {"joint_L3", "joint_L4"}
    for joint in ("joint_L3", "joint_L4"):
        want = _quintic(s.t, SPEC["start"][joint], SPEC["goal"][joint], SPEC["duration"])
        for what, value in zip(("q", "v", "a"), want):
            np.testing.assert_allclose(_column(robot, s, joint, what), value, atol=1e-12)
    # the closed form: |GD| and |EF| from the absolute link angles phi1 = A, phi2 = A + B, and their rates
    phi = np.stack([_column(robot, s, "joint_A"), _column(robot, s, "joint_A") + _column(robot, s, "joint_B")], axis=1)
    omega = np.stack([_column(robot, s, "joint_A", "v"), _column(robot, s, "joint_A", "v")
                      + _column(robot, s, "joint_B", "v")], axis=1)
    eps = np.stack([_column(robot, s, "joint_A", "a"), _column(robot, s, "joint_A", "a")
                    + _column(robot, s, "joint_B", "a")], axis=1)
    for joint, expr in (("joint_L3", "L3"), ("joint_L4", "L4")):
        length, vel, acc, _ = rates(geometry[expr], phi, omega, eps)
        np.testing.assert_allclose(length[:, 0], _column(robot, s, joint), atol=1e-10)
        np.testing.assert_allclose(vel[:, 0], _column(robot, s, joint, "v"), atol=1e-10)
        np.testing.assert_allclose(acc[:, 0], _column(robot, s, joint, "a"), atol=1e-9)
    # the paper's four elements (what its Method 1 on the 6R2T arm reads): absolute angles and rates
    np.testing.assert_allclose(s.phi[:, :2], phi, atol=1e-12)
    np.testing.assert_allclose(s.omega[:, :2], omega, atol=1e-12)
    for col, expr in ((2, "theta3"), (3, "theta4")):
        angle, vel, acc, _ = rates(geometry[expr], phi, omega, eps)
        np.testing.assert_allclose(np.cos(s.phi[:, col]), np.cos(angle[:, 0]), atol=1e-10)
        np.testing.assert_allclose(s.omega[:, col], vel[:, 0], atol=1e-10)
        np.testing.assert_allclose(s.eps[:, col], acc[:, 0], atol=1e-9)
    # one assembly mode all along: the passive joints move smoothly (no branch jump between samples)
    assert np.max(np.abs(np.diff(s.q, axis=0))) < 0.1
    # the paper-fd sampling has the same poses
    np.testing.assert_allclose(samplings["paper-fd"].q, s.q, atol=1e-12)


def test_the_shipped_hints_keep_the_paper_branch_and_without_them_the_mode_taken_is_said(robot, samplings):
    """The closure file's `near` poses put a motion of the actuators on the paper path's branch (the
    elbow-up arm of docs/paper-6r2t.md: the signs of joint_B and joint_E along the paper's own path, read
    here from its samples); without the hints the loops close in two modes at k = 0 and the warning says
    which one was followed."""
    import dataclasses

    from dynval.closures import parse_closures
    from dynval.paper.sixr2t import sixr2t_samples
    from dynval.robots import URDF_DIR
    from dynval.trajectories.spec import build_trajectory
    import yaml

    paper = sixr2t_samples(robot, sampling="exact")
    s = samplings["exact"]
    for joint in ("joint_B", "joint_E"):
        assert np.all(np.sign(_column(robot, s, joint)) == np.sign(np.median(_column(robot, paper, joint)))), joint
    assert not any("assembly modes" in w for w in s.warnings)
    doc = yaml.safe_load((URDF_DIR / "paper_6r2t_literal.closures.yaml").read_text())
    for c in doc["closures"]:
        c.pop("near")
    bare = dataclasses.replace(robot, closures=tuple(parse_closures(doc, robot.model)))
    warnings = " ".join(build_trajectory(bare, SPEC)["exact"].warnings)
    assert "close in 2 assembly modes at k = 0" in warnings and "joint_B = " in warnings


def test_the_exact_motion_between_samples_is_closed(robot, samplings):
    from dynval.loop_dynamics import ClosedLoop

    s = samplings["exact"]
    motion = s.motion
    q, v, a = motion.state(s.t[[3, 17, 30]])
    np.testing.assert_allclose(q, s.q[[3, 17, 30]], atol=1e-10)
    np.testing.assert_allclose(v, s.v[[3, 17, 30]], atol=1e-10)
    np.testing.assert_allclose(a, s.a[[3, 17, 30]], atol=1e-9)
    loop = ClosedLoop(robot.model, robot.closures)
    q_mid, _, _ = motion.state(0.5 * (s.t[3] + s.t[4]))
    assert np.max(np.abs(loop.residual(q_mid))) < 1e-10


def test_validate_on_the_closed_loop_agrees_between_two_derivations(tmp_path):
    from dynval import cli

    spec = tmp_path / "lift.json"
    spec.write_text(json.dumps(SPEC))
    out = tmp_path / "report"
    assert cli.main(["validate", "paper-6r2t", "--trajectory", str(spec), "--out", str(out), "--no-figures"]) == 0
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    second = [r for r in rows if r["source"] == "constraint" and r["reference"] == "lagrange"]
    assert {(r["quantity"], r["sampling"]) for r in second} == {(q, s) for q in ("F3", "F4") for s in ("exact", "paper-fd")}
    assert all(r["verdict"] == "pass" for r in second)
    replay = [r for r in rows if r["source"] == "plan" and r["reference"] == "constraint"]
    assert {r["quantity"] for r in replay} == {"xC", "yC"} and all(r["verdict"] == "pass" for r in replay)
    # the paper's Method 1 on the 6R2T arm runs on this motion: six bodies carry the exact 2T (on its own samples)
    six = [r for r in rows if r["source"] == "method1-6" and r["reference"] in ("crba", "lagrange")
           and r["quantity"] == "T" and r["sampling"] == "paper-fd"]
    assert six and all(r["verdict"] == "pass" for r in six)
    four = [r for r in rows if r["source"] == "method1-4" and r["reference"] == "crba" and r["quantity"] == "T"
            and r["sampling"] == "paper-fd"]
    assert four and all(r["verdict"] == "fail" for r in four)  # it drops the actuators' sliding energy


@pytest.mark.parametrize("change, words", [
    ({"start": {"joint_A": 0.8, "joint_B": -0.9}, "goal": {"joint_A": 1.0, "joint_B": -0.6}},
     "unknown joint 'joint_A'.*actuated joints"),
    ({"goal": {"joint_L3": 2.6, "joint_L4": 3.55}}, "cannot be met at k = "),  # |EF| <= |EB| + |BF| = 3.5 m
])
def test_bad_closed_loop_trajectories_are_one_line_errors(tmp_path, capsys, change, words):
    import re

    from dynval import cli

    spec = tmp_path / "bad.json"
    spec.write_text(json.dumps({**SPEC, **change}))
    out = tmp_path / "report"
    assert cli.main(["validate", "paper-6r2t", "--trajectory", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err and re.search(words, err), err
    assert not out.exists()


def test_check_urdf_says_what_a_closed_loop_trajectory_gives(capsys):
    """The closure file's own actuated joints (read here with yaml) and the mobility 6 joints - 4 rows."""
    import yaml

    from dynval import cli
    from dynval.robots import URDF_DIR

    doc = yaml.safe_load((URDF_DIR / "paper_6r2t_literal.closures.yaml").read_text())
    actuated = {j for c in doc["closures"] for j in c["actuated"]}
    assert cli.main(["check-urdf", str(URDF_DIR / "paper_6r2t_literal.urdf")]) == 0
    out = capsys.readouterr().out
    assert "4 constraint rows: 2 degrees of freedom" in out
    line = next(x for x in out.splitlines() if x.startswith("a trajectory gives the actuated joints: "))
    assert set(line.split(": ", 1)[1].split(", ")) == actuated


def test_an_open_loop_replay_near_the_reach_limit_says_it_cannot_be_checked(tmp_path):
    """Actuator 4 near its longest reach (|EF| -> |EB| + |BF| = 3.5 m, link 2 in line with link 1), in the
    elbow-down assembly mode (a closure file without the shipped `near` hints): the replay leaves the path,
    and a second, tighter run shows that the integration itself is what cannot follow (the rows fail with
    that note and are informational, not a verdict on the pipeline: exit 0). (On the shipped elbow-up branch the same motion replays
    within 3e-10 m.)"""
    import yaml

    from dynval import cli
    from dynval.robots import URDF_DIR

    doc = yaml.safe_load((URDF_DIR / "paper_6r2t_literal.closures.yaml").read_text())
    for c in doc["closures"]:
        c.pop("near")
    closures = tmp_path / "elbow-down.closures.yaml"
    closures.write_text(yaml.safe_dump(doc))
    near = {**SPEC, "duration": 1.5, "samples": 21, "start": {"joint_L3": 2.2236, "joint_L4": 3.4811},
            "goal": {"joint_L3": 1.4883, "joint_L4": 3.4768}}
    spec = tmp_path / "near.json"
    spec.write_text(json.dumps(near))
    out = tmp_path / "report"
    assert cli.main(["validate", "paper-6r2t", "--closures", str(closures), "--trajectory", str(spec), "--out",
                     str(out), "--no-figures", "--references", "constraint,lagrange", "--methods", "method1-6"]) == 0
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    replay = [r for r in rows if r["source"] == "plan" and r["reference"] == "constraint"]
    assert len(replay) == 2 and all(r["verdict"] == "fail" and r["max_abs_error"] > 0.01 for r in replay)
    assert all("cannot be integrated closely enough" in r["note"] for r in replay)
    # a replay that cannot be checked informs; it is no verdict on the engine (exit 0, not 3)
    assert all(r["informational"].startswith("the integration cannot follow") for r in replay)
    # the inverse dynamics stays exact there: the two derivations agree
    second = [r for r in rows if r["source"] == "constraint" and r["reference"] == "lagrange"]
    assert second and all(r["verdict"] == "pass" for r in second)
