"""metrics.json's ``robot`` block names every joint in Pinocchio's order with its type, q/v indices, limits, coupling
and rotor inertia; checked against the URDF as written (parsed here with ElementTree) and Pinocchio's own index
tables."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from dynval.robots import load_robot

URDF = """<?xml version="1.0"?>
<robot name="joint-table" xmlns:drake="http://drake.mit.edu">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="a"><inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.1 0 0"/><mass value="0.8"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="c"><inertial><origin xyz="0 0.05 0"/><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="d"><inertial><origin xyz="0 0 0.02"/><mass value="0.2"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="2.0" velocity="3.0" effort="40"/></joint>
  <joint name="wrist" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit velocity="5.0" effort="10"/></joint>
  <joint name="slide" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.3" velocity="0.5" effort="200"/><dynamics damping="0" friction="0" armature="0.02"/></joint>
  <joint name="finger" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0 0.1 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/><mimic joint="shoulder" multiplier="0.5" offset="0.1"/></joint>
  <transmission name="t_shoulder"><type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="m_shoulder"><mechanicalReduction>50</mechanicalReduction></actuator>
    <drake:rotor_inertia value="0.0001"/><drake:gear_ratio value="50"/></transmission>
</robot>
"""


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    path = tmp_path_factory.mktemp("joints") / "joint_table.urdf"
    path.write_text(URDF)
    return load_robot(path)


def test_every_joint_in_pinocchios_order_with_indices_types_and_limits(robot):
    block = robot.describe()
    model = robot.model
    joints = block["joints"]
    assert [j["name"] for j in joints] == [str(model.names[i]) for i in range(1, model.njoints)]
    for j in joints:  # the indices are Pinocchio's own
        jm = model.joints[model.getJointId(j["name"])]
        assert (j["q_index"], j["nq"], j["v_index"], j["nv"]) == (jm.idx_q, jm.nq, jm.idx_v, jm.nv)
    by = {j["name"]: j for j in joints}
    assert by["wrist"]["nq"] == 2 and by["wrist"]["nv"] == 1  # continuous: (cos, sin)
    written = {e.get("name"): e for e in ET.fromstring(URDF).iter("joint") if e.get("type")}
    for name in ("shoulder", "wrist", "slide"):
        assert by[name]["type"] == written[name].get("type")
        limit = written[name].find("limit")
        for key in ("velocity", "effort"):
            assert by[name]["limits"][key] == float(limit.get(key))
        if written[name].get("type") == "continuous":
            assert by[name]["limits"]["lower"] is None and by[name]["limits"]["upper"] is None
        else:
            assert (by[name]["limits"]["lower"], by[name]["limits"]["upper"]) == (float(limit.get("lower")),
                                                                                   float(limit.get("upper")))


def test_couplings_and_rotor_inertias_are_in_the_block(robot):
    by = {j["name"]: j for j in robot.describe()["joints"]}
    mimic = ET.fromstring(URDF).find("joint[@name='finger']/mimic")
    got = by["finger"]["mimic"]
    assert {k: got[k] for k in ("leader", "multiplier", "offset")} == {"leader": mimic.get("joint"), "multiplier": 0.5,
                                                                       "offset": 0.1}
    # whether the model couples it: Pinocchio's joint is then a JointModelMimic (here it is a joint of its own)
    model = robot.model
    assert got["coupled"] == (model.joints[model.getJointId("finger")].shortname() == "JointModelMimic")
    # reflected inertia: the rotor's times the gear ratio squared (1e-4 * 50^2), an armature as given
    assert by["shoulder"]["rotor"]["reflected_inertia"] == pytest.approx(1e-4 * 50 ** 2, rel=1e-12)
    assert by["shoulder"]["rotor"]["source"] == "drake"
    assert by["slide"]["rotor"] == {"reflected_inertia": 0.02, "rotor_inertia": 0.02, "gear_ratio": 1.0,
                                    "source": "armature"}
    assert "mimic" not in by["shoulder"] and "rotor" not in by["wrist"]


def test_a_closed_loop_lists_its_closures_as_its_file_gives_them():
    import yaml

    robot = load_robot("paper-6r2t")
    block = robot.describe()
    doc = yaml.safe_load(Path(robot.path).with_name(Path(robot.path).stem + ".closures.yaml").read_text())
    assert [c["name"] for c in block["closures"]] == [c["name"] for c in doc["closures"]]
    for got, want in zip(block["closures"], doc["closures"]):
        assert got["actuated"] == want["actuated"] and got["frame1"] == want["frame1"]
