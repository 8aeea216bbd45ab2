"""``dynval diff A.urdf B.urdf`` (issue 15, point 3): two parameter sets of one arm side by side.

Independent checks: the two-link arm's torque difference for a heavier forearm written out by hand (the
textbook model, tests/two_link.py); each single change's predicted torque against Pinocchio's RNEA of a URDF
that carries that change alone (made by the sweep's URDF editor, loaded as any file); the regressor's prediction
of the whole difference against the two models' own RNEA.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dynval.checks.diff import diff_urdfs
from dynval.cli import main
from dynval.errors import DiffError
from dynval.references.rnea import joint_torques
from dynval.robots import load_robot, urdf_bytes
from dynval.settings import Settings
from dynval.sweep.perturb import Factors, perturb_urdf
from two_link import M2, inverse_dynamics

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
URDF = EXAMPLES / "two_link.urdf"
SPEC = EXAMPLES / "two_link_swing.yaml"


def test_one_mass_differs_ranks_that_mass_first_and_predicts_to_round_off(tmp_path):
    b = tmp_path / "heavier.urdf"
    b.write_text(URDF.read_text().replace('<mass value="1.5"/>', '<mass value="1.8"/>'))
    out = tmp_path / "r"
    assert main(["diff", str(URDF), str(b), "--trajectory", str(SPEC), "--no-figures", "--out", str(out)]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    block = doc["meta"]["diff"]
    assert [(x["link"], x["changed"]) for x in block["links"]] == [("forearm", ["mass"])]
    assert block["links"][0]["mass"]["difference"] == pytest.approx(0.3, abs=1e-15)
    first = block["ranking"][0]
    assert (first["link"], first["parameter"], first["body_of_joint"]) == ("forearm", "mass", "elbow")
    assert first["explains"] == pytest.approx(1.0, abs=1e-12) and len(block["ranking"]) == 1
    assert block["prediction"]["max_abs_measured_minus_predicted"] < 1e-12
    # the measured difference is the textbook one: tau(m2 = 1.8) - tau(m2 = 1.5)
    d = diff_urdfs(str(URDF), str(b), str(SPEC))
    s = d.study.samples["exact"]
    by_hand = inverse_dynamics(s.q, s.v, s.a, m2=1.8) - inverse_dynamics(s.q, s.v, s.a, m2=M2)
    assert np.abs(d.measured - by_hand).max() < 1e-12
    assert np.abs(d.ranking[0].torque - d.measured).max() < 1e-12  # that change alone is the whole difference
    rows = {r["quantity"]: r for r in doc["rows"]}
    assert rows["tau1"]["max_abs_error"] == pytest.approx(np.abs(by_hand[:, 0]).max(), rel=1e-12)
    assert rows["M_2_2"]["max_abs_error"] == pytest.approx(0.3 * 0.2**2, rel=1e-12)  # dm2 * lc2^2


@pytest.mark.filterwarnings("ignore::dynval.trajectories.common.JointLimitWarning")
@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_each_change_alone_is_its_own_rnea_difference(name, tmp_path):
    """Three changes at once (a mass, a centre of mass, an inertia): each ranked torque equals RNEA of a URDF
    with that change alone minus RNEA of A, and their sum plus the interaction is the whole difference."""
    robot = load_robot(name)
    data = urdf_bytes(robot)
    from dynval.sweep.perturb import massive_links

    links = massive_links(data)
    changes = {"mass": Factors(mass={links[3]: 1.1}), "com": Factors(com={links[4]: (0.01, -0.02, 0.005)}),
               "inertia": Factors(inertia={links[2]: 1.3})}
    a = tmp_path / "a.urdf"
    a.write_text(perturb_urdf(data, Factors()))
    b = tmp_path / "b.urdf"
    b.write_text(perturb_urdf(data, Factors(mass={links[3]: 1.1}, com={links[4]: (0.01, -0.02, 0.005)},
                                            inertia={links[2]: 1.3})))
    spec = {"kind": "fourier", "name": "wave", "duration": 1.0, "samples": 31, "base_frequency": 1.0,
            "offset": {j: 0.1 for j in robot.joint_names}, "a": {j: [0.2, -0.1] for j in robot.joint_names}}
    d = diff_urdfs(str(a), str(b), spec, allow_limits=True)
    assert d.study.meta.blocks["diff"]["by_link"] is True
    s = d.study.samples["exact"]
    base = joint_torques(load_robot(str(a)), s.q, s.v, s.a, settings=Settings())
    found = {(c.link, c.group): c for c in d.ranking}
    assert set(found) == {(links[3], "mass"), (links[4], "com"), (links[2], "inertia")}
    for group, factors in changes.items():
        one = tmp_path / f"{group}.urdf"
        one.write_text(perturb_urdf(data, factors))
        alone = joint_torques(load_robot(str(one)), s.q, s.v, s.a, settings=Settings()) - base
        link = next(iter(getattr(factors, group)))
        assert np.abs(found[(link, group)].torque - alone).max() < 1e-11, (name, group)
    assert np.abs(d.predicted - d.measured).max() < 1e-11
    rms = [c.rms for c in d.ranking]
    assert rms == sorted(rms, reverse=True)


@pytest.mark.filterwarnings("ignore::dynval.trajectories.common.JointLimitWarning")
def test_a_mimic_follower_body_is_explained_through_its_leader(tmp_path):
    """The Panda's right finger follows the left one (<mimic>): Pinocchio's regressor refuses mimic joints, so
    the follower's body enters through its leader's coordinate (virtual work). The prediction must equal the
    difference of Pinocchio's own RNEA of the two mimic models, a second algorithm."""
    data = urdf_bytes(load_robot("panda"))
    a, b = tmp_path / "a.urdf", tmp_path / "b.urdf"
    a.write_text(perturb_urdf(data, Factors()))
    b.write_text(perturb_urdf(data, Factors(mass={"panda_rightfinger": 1.5}, com={"panda_link5": (0.01, 0, 0)})))
    names = load_robot(str(a)).joint_names
    spec = {"kind": "fourier", "name": "wave", "duration": 1.0, "samples": 11, "base_frequency": 1.0,
            "offset": {j: 0.02 for j in names}, "a": {j: [0.01, -0.01] for j in names}}
    d = diff_urdfs(str(a), str(b), spec, allow_limits=True)
    assert np.abs(d.measured[:, 7]).max() > 1e-3  # the finger joint feels the heavier follower finger
    assert np.abs(d.predicted - d.measured).max() < 1e-11
    assert {(c.link, c.group, c.joint) for c in d.ranking} == {("panda_rightfinger", "mass", "panda_finger_joint2"),
                                                              ("panda_link5", "com", "panda_joint5")}


def test_joints_must_match_and_kinematics_are_said(tmp_path):
    renamed = tmp_path / "renamed.urdf"
    renamed.write_text(URDF.read_text().replace('name="elbow"', 'name="knee"'))
    with pytest.raises(DiffError, match="joints differ at index 1"):
        diff_urdfs(str(URDF), str(renamed), str(SPEC))
    assert main(["diff", str(URDF), str(renamed), "--trajectory", str(SPEC), "--no-figures",
                 "--out", str(tmp_path / "x")]) == 2
    longer = tmp_path / "longer.urdf"
    longer.write_text(URDF.read_text().replace('<origin xyz="0.5 0 0" rpy="0 0 0"/>',
                                               '<origin xyz="0.52 0 0" rpy="0 0 0"/>'))
    d = diff_urdfs(str(URDF), str(longer), str(SPEC))
    assert not d.ranking  # no inertial parameter differs
    assert np.abs(d.kinematics - d.measured).max() < 1e-12 and np.abs(d.measured).max() > 0.1
    assert any("the kinematics differ" in f for f in d.study.meta.findings)
