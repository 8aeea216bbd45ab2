"""urdf_checks: the rules that decide which URDFs load (masses, inertias, tree, mesh paths), and that the
shipped arms and example-robot-data's UR5 and Panda still load."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from dynval.errors import (DynvalError, FloatingBaseError, InertialError, KinematicTreeError, ModelError,
                           UnsafeFileError)
from dynval.robots import PAPER_ROBOTS, URDF_DIR, example_robot_data_dir, load_robot
from dynval.urdf_checks import TRIANGLE_RTOL, check_urdf

INERTIAL = '<inertial><mass value="{m}"/><inertia ixx="{xx}" ixy="{xy}" ixz="{xz}" iyy="{yy}" iyz="{yz}" izz="{zz}"/></inertial>'
REVOLUTE = ('<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
FIXED = '<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/></joint>'


def inertial(m=1.0, tensor=np.diag([1.0, 1.0, 1.0])):
    t = np.asarray(tensor, float)
    c = {k: repr(float(v)) for k, v in dict(xx=t[0, 0], xy=t[0, 1], xz=t[0, 2], yy=t[1, 1], yz=t[1, 2],
                                                 zz=t[2, 2]).items()}
    return INERTIAL.format(m=repr(float(m)), **c)


def robot(*parts: str) -> bytes:
    return ('<robot name="r">' + "".join(parts) + "</robot>").encode()


def link(name: str, body: str = "") -> str:
    return f'<link name="{name}">{body}</link>'


def xml_joints(path: Path) -> list[ET.Element]:
    return ET.parse(path).getroot().findall("joint")


# -- the shipped arms and example-robot-data's arms load, with the joints and masses of their files ------

def shipped_and_example_files():
    files = [URDF_DIR / f for files in PAPER_ROBOTS.values() for f in files.values() if (URDF_DIR / f).is_file()]
    base = example_robot_data_dir()
    assert base is not None, "example-robot-data is a dependency"
    files += [base / "ur_description/urdf/ur5_robot.urdf", base / "panda_description/urdf/panda.urdf"]
    return files


@pytest.mark.parametrize("path", shipped_and_example_files(), ids=lambda p: p.name)
def test_real_arms_pass_the_checks_and_load(path):
    summary = check_urdf(path.read_bytes(), path)
    root = ET.parse(path).getroot()
    assert summary.name == root.get("name")
    movable = [j.get("name") for j in xml_joints(path) if j.get("type") in ("revolute", "continuous", "prismatic")
               and j.find("mimic") is None]  # a <mimic> joint follows its leader: no coordinate of its own
    # Pinocchio's total mass leaves out the fixed base: the root link and what is fixed to it
    children = {j.find("child").get("link"): j for j in xml_joints(path)}
    root_body = {summary.root}
    for j in xml_joints(path) * len(children):
        if j.get("type") == "fixed" and j.find("parent").get("link") in root_body:
            root_body.add(j.find("child").get("link"))
    masses = [float(el.find("inertial/mass").get("value")) for el in root.findall("link")
              if el.find("inertial") is not None and el.get("name") not in root_body]
    if path.name.startswith("paper_6r2t"):
        pytest.importorskip("dynval.closures")
    robot_ = load_robot(path)
    assert sorted(robot_.joint_names) == sorted(movable)
    import pinocchio as pin

    assert pin.computeTotalMass(robot_.model) == pytest.approx(sum(masses), rel=1e-12)


def test_example_robot_names_load():
    for name in ("ur5", "panda"):
        assert load_robot(name).nv >= 6


# -- the mass rule --------------------------------------------------------------------------------------

def test_massless_frames_are_fine_on_the_root_and_on_bodies_with_mass():
    data = robot(link("world"), link("base"), FIXED.format(name="w", parent="world", child="base"),
                 link("l1", inertial()), REVOLUTE.format(name="j1", parent="base", child="l1"),
                 link("tool", inertial(0, np.zeros((3, 3)))), FIXED.format(name="t", parent="l1", child="tool"),
                 link("tip"), FIXED.format(name="t2", parent="tool", child="tip"))
    summary = check_urdf(data, "r.urdf")
    assert summary.root == "world" and summary.frames == ("base", "tip", "tool", "world")


def test_a_massless_link_moved_by_a_joint_is_fine_when_a_link_fixed_to_it_has_mass():
    data = robot(link("base"), link("carrier"), REVOLUTE.format(name="j1", parent="base", child="carrier"),
                 link("shell", inertial(2.0)), FIXED.format(name="f", parent="carrier", child="shell"))
    assert check_urdf(data, "r.urdf").frames == ("base", "carrier")


@pytest.mark.parametrize("body", ["", inertial(0, np.zeros((3, 3)))], ids=["no-inertial", "all-zero"])
def test_a_moving_body_without_mass_is_refused(body):
    data = robot(link("base"), link("l1", inertial()), REVOLUTE.format(name="j1", parent="base", child="l1"),
                 link("l2", body), REVOLUTE.format(name="j2", parent="l1", child="l2"),
                 link("tip"), FIXED.format(name="f", parent="l2", child="tip"))
    with pytest.raises(InertialError) as info:
        check_urdf(data, "some/dir/r.urdf")
    err = info.value
    assert (err.element, err.tag, err.path) == ("l2", "link", "some/dir/r.urdf")
    assert "joint 'j2'" in str(err) and str(err).startswith("r.urdf: link 'l2': ")


def rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


@pytest.mark.parametrize("moments, ok", [
    ((1.0, 2.0, 2.5), True),
    ((1.0, 1.0, 2.0), True),                      # a flat plate: equality
    ((1.0, 1.0, 2.0 * (1 + 0.5 * TRIANGLE_RTOL)), True),   # inside the tolerance
    ((1.0, 1.0, 2.01), False),
    ((0.0, 9.0, 9.0), False),                     # a line: not positive definite
    ((-0.1, 5.0, 5.0), False),
])
def test_inertia_rules_do_not_depend_on_the_axes(moments, ok):
    """Principal moments decide; the same body turned by a random rotation gives the same verdict."""
    rng = np.random.default_rng(7)
    for tensor in (np.diag(moments), (R := rotation(rng)) @ np.diag(moments) @ R.T):
        data = robot(link("base"), link("l1", inertial(3.0, tensor)), REVOLUTE.format(name="j", parent="base",
                                                                                       child="l1"))
        if ok:
            check_urdf(data, "r.urdf")
        else:
            with pytest.raises(InertialError, match="link 'l1'"):
                check_urdf(data, "r.urdf")


# -- the tree -------------------------------------------------------------------------------------------

def test_a_cycle_names_its_joints_in_order():
    data = robot(link("base", inertial()), link("a", inertial()), link("b", inertial()), link("c", inertial()),
                 REVOLUTE.format(name="ja", parent="base", child="a"), REVOLUTE.format(name="jb", parent="a", child="b"),
                 REVOLUTE.format(name="jc", parent="b", child="c"), REVOLUTE.format(name="jx", parent="c", child="a"))
    with pytest.raises(KinematicTreeError, match=r"joints jb -> jc -> jx"):
        check_urdf(data, "r.urdf")


def test_a_cycle_without_any_root_is_found():
    data = robot(link("a", inertial()), link("b", inertial()),
                 REVOLUTE.format(name="j1", parent="a", child="b"), REVOLUTE.format(name="j2", parent="b", child="a"))
    with pytest.raises(KinematicTreeError, match="joint cycle"):
        check_urdf(data, "r.urdf")


def test_floating_joints_pass_when_a_floating_base_is_allowed():
    data = robot(link("world"), link("base", inertial()),
                 '<joint name="fb" type="floating"><parent link="world"/><child link="base"/></joint>')
    with pytest.raises(FloatingBaseError, match="6 degrees of freedom"):
        check_urdf(data, "r.urdf")
    assert check_urdf(data, "r.urdf", fixed_base=False).root == "world"


# -- mesh paths -----------------------------------------------------------------------------------------

def mesh_robot(filename: str) -> bytes:
    return robot(link("base"), link("l1", inertial() + f'<visual><geometry><mesh filename="{filename}"/></geometry>'
                                    "</visual>"), REVOLUTE.format(name="j", parent="base", child="l1"))


@pytest.mark.parametrize("filename", [
    "package://my_arm/meshes/l1.stl", "package://my_arm/meshes/../meshes/l1.stl", "../meshes/l1.stl",
    "meshes/l1.stl", "file://{pkg}/meshes/l1.stl", "{pkg}/meshes/l1.stl", "https://example.invalid/l1.stl",
    "file:{pkg}/meshes/l1.stl", "file:../meshes/l1.stl",
])
def test_mesh_paths_inside_the_package_are_accepted(tmp_path, filename):
    """ROS layout pkg/urdf/arm.urdf: the package folder is pkg (the parent of urdf/)."""
    (tmp_path / "pkg" / "urdf").mkdir(parents=True)
    urdf = tmp_path / "pkg" / "urdf" / "arm.urdf"
    check_urdf(mesh_robot(filename.format(pkg=(tmp_path / "pkg").as_posix())), urdf)


@pytest.mark.parametrize("filename", [
    "package://my_arm/../other/x.stl", "package://../x.stl", "package:///etc/passwd", "package://my_arm/%2e%2e/%2e%2e/x",
    "../../secret.stl", "file:///etc/passwd", "file://otherhost/pkg/x.stl", "/etc/passwd", "..\\..\\x.stl",
    "file:/etc/shadow", "file:../../x.stl", "FILE:/etc/shadow", "package:my_arm/x.stl",
])
def test_mesh_paths_that_leave_the_package_are_refused(tmp_path, filename):
    (tmp_path / "pkg" / "urdf").mkdir(parents=True)
    with pytest.raises(UnsafeFileError) as info:
        check_urdf(mesh_robot(filename), tmp_path / "pkg" / "urdf" / "arm.urdf")
    assert info.value.element == "l1" and "refused" in str(info.value)


def test_a_package_xml_marks_the_package_folder(tmp_path):
    """With pkg/package.xml, a URDF in pkg/description/urdf/ may reach pkg/meshes, not pkg/../x."""
    (tmp_path / "pkg" / "description" / "urdf").mkdir(parents=True)
    (tmp_path / "pkg" / "package.xml").write_text("<package/>")
    urdf = tmp_path / "pkg" / "description" / "urdf" / "arm.urdf"
    check_urdf(mesh_robot("../../meshes/l1.stl"), urdf)
    with pytest.raises(UnsafeFileError):
        check_urdf(mesh_robot("../../../x.stl"), urdf)


def test_meshes_are_never_opened(tmp_path):
    """A mesh inside the package that does not exist (or is a FIFO that would block a reader) is fine."""
    import os

    (tmp_path / "urdf").mkdir()
    os.mkfifo(tmp_path / "trap.stl")
    path = tmp_path / "urdf" / "arm.urdf"
    path.write_bytes(mesh_robot("../trap.stl"))
    assert load_robot(path).nv == 1


# -- errors carry the file and the element --------------------------------------------------------------

def test_every_urdf_error_is_a_model_error_with_path_and_element():
    data = robot(link("base"), link("l1", inertial(-1.0)), REVOLUTE.format(name="j", parent="base", child="l1"))
    with pytest.raises(DynvalError) as info:
        check_urdf(data, "arm.urdf")
    assert isinstance(info.value, ModelError)
    assert info.value.data == {"path": "arm.urdf", "tag": "link", "element": "l1"}


def test_urdfdom_diagnostics_do_not_reach_stderr(tmp_path, capfd):
    """A file that passes our checks but that urdfdom refuses: one error, urdfdom's text inside it."""
    data = robot(link("base"), link("l1", inertial()),
                 '<joint name="j" type="continuous"><parent link="base"/><child link="l1"/>'
                 '<calibration rising="x"/></joint>')
    path = tmp_path / "arm.urdf"
    path.write_bytes(data)
    with pytest.raises(ModelError) as info:
        load_robot(path, check=False)
    assert "\n" not in str(info.value) and "rising value (x) is not a valid float" in str(info.value)
    err = capfd.readouterr().err
    assert "Error:" not in err and "urdf_parser" not in err
