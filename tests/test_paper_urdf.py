"""The shipped paper 2R URDFs against the paper's table, read with yourdfpy and with Pinocchio."""

import numpy as np
import pytest
import yourdfpy

from closed_form_2r import paper_parameters
from dynval.robots import URDF_DIR, load_robot


@pytest.mark.parametrize("model", ["literal", "uniform"])
def test_urdf_matches_paper_table_yourdfpy(model):
    p = paper_parameters(model)
    urdf = yourdfpy.URDF.load(str(URDF_DIR / f"paper_2r_{model}.urdf"), build_scene_graph=False, load_meshes=False)
    joints = urdf.robot.joints
    by_name = {j.name: j for j in joints}
    assert by_name["joint_A"].type == "revolute" and by_name["joint_B"].type == "revolute"
    np.testing.assert_allclose(by_name["joint_A"].axis, [0, 0, 1])
    np.testing.assert_allclose(by_name["joint_B"].axis, [0, 0, 1])
    np.testing.assert_allclose(by_name["joint_A"].origin[:3, 3], [0, 0, 0])
    np.testing.assert_allclose(by_name["joint_B"].origin[:3, 3], [p["l1"], 0, 0])  # AB
    np.testing.assert_allclose(by_name["joint_C"].origin[:3, 3], [p["l2"], 0, 0])  # BC, frame at C
    links = {lk.name: lk for lk in urdf.robot.links}
    for name, m, a, izz in (("link1", p["m1"], p["a1"], p["I1"]), ("link2", p["m2"], p["a2"], p["I2"])):
        inertial = links[name].inertial
        assert inertial.mass == pytest.approx(m, abs=0)
        np.testing.assert_allclose(inertial.origin[:3, 3], [a, 0, 0])  # centre of mass at mid-link
        assert inertial.inertia[2, 2] == pytest.approx(izz, abs=0)


@pytest.mark.parametrize("model", ["literal", "uniform"])
def test_urdf_matches_paper_table_pinocchio(model):
    p = paper_parameters(model)
    robot = load_robot("paper-2r", model=model)
    m = robot.model
    assert robot.joint_names == ("joint_A", "joint_B")
    assert robot.model_label == model and robot.name == "paper-2r"
    np.testing.assert_allclose(m.jointPlacements[2].translation, [p["l1"], 0, 0])
    frame = m.frames[m.getFrameId("C")]
    assert frame.parentJoint == 2
    np.testing.assert_allclose(frame.placement.translation, [p["l2"], 0, 0])
    for j, (mass, a, izz) in ((1, (p["m1"], p["a1"], p["I1"])), (2, (p["m2"], p["a2"], p["I2"]))):
        assert m.inertias[j].mass == pytest.approx(mass)
        np.testing.assert_allclose(m.inertias[j].lever, [a, 0, 0])
        assert m.inertias[j].inertia[2, 2] == pytest.approx(izz)
    assert len(robot.sha256) == 64


def test_literal_inertia_is_the_printed_number():
    # The Appendix prints JS1 = m1*AB/12 and JS2 = m2*BC/12: 9 and 6.25 kg*m^2.
    robot = load_robot("paper-2r", model="literal")
    assert robot.model.inertias[1].inertia[2, 2] == 9.0
    assert robot.model.inertias[2].inertia[2, 2] == 6.25
