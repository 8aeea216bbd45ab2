"""Real robot descriptions as their authors write them: one small URDF per quirk (tests/data/quirks/), each
checked against a value obtained without dynval's code: a closed form, a body merged by hand (numbers in the
file's comment), another engine (MuJoCo) that loads the file as it is."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dynval.errors import InertialError, KinematicTreeError
from dynval.robots import load_robot, with_gravity

QUIRKS = Path(__file__).parent / "data" / "quirks"
GRAVITY_Y = np.array([0.0, -9.81, 0.0])


def pin_terms(robot, q, v, a, gravity=GRAVITY_Y):
    """RNEA torques and CRBA mass matrices (Pinocchio) at each row of q, v, a."""
    import pinocchio as pin

    model = with_gravity(robot.model, gravity)
    data = model.createData()
    tau = np.array([pin.rnea(model, data, qi, vi, ai) for qi, vi, ai in zip(q, v, a)])
    mass = np.array([pin.crba(model, data, qi) for qi in q])
    return tau, mass


def mujoco_mass(robot, q):
    """MuJoCo's mass matrix of the robot's file (loaded as it is: dynval's MuJoCo engine) at each q."""
    pytest.importorskip("mujoco")
    from dynval.references import mujoco as mj
    from dynval.settings import Settings

    zeros = np.zeros((len(q), robot.nv))
    return mj.evaluate(robot, q, zeros, zeros, settings=Settings(gravity=(0.0, 0.0, 0.0)))["M"]


def lagrange_terms(robot, q, v, a, gravity=GRAVITY_Y):
    from dynval.references import lagrange
    from dynval.settings import Settings

    tau, terms = lagrange.inverse_dynamics(robot, q, v, a, settings=Settings(gravity=tuple(gravity)))
    return tau, terms["M"]


def states(n=7, nv=1, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-2.5, 2.5, (n, nv)), rng.normal(size=(n, nv)), rng.normal(size=(n, nv))


# -- 1. a world link the file names but does not declare ---------------------------------------------------

def test_an_undeclared_world_is_the_fixed_base():
    robot = load_robot(QUIRKS / "world_undeclared.urdf")
    assert robot.summary.world and robot.joint_names == ("shoulder",)
    assert b'<link name="world"' in robot.urdf and b'<link name="world"' not in (QUIRKS / "world_undeclared.urdf").read_bytes()
    q, v, a = states()
    # the pendulum in closed form: tau = (Izz + m l^2) qdd + m g l cos(q), l = 0.5 m, m = 2 kg, Izz = 0.2 kg*m^2
    want = (0.2 + 2 * 0.5 ** 2) * a[:, 0] + 2 * 9.81 * 0.5 * np.cos(q[:, 0])
    tau, _ = pin_terms(robot, q, v, a)
    assert tau[:, 0] == pytest.approx(want, rel=1e-12, abs=1e-12)
    assert lagrange_terms(robot, q, v, a)[0][:, 0] == pytest.approx(want, rel=1e-12, abs=1e-12)
    assert mujoco_mass(robot, q)[:, 0, 0] == pytest.approx(np.full(len(q), 0.7), rel=1e-12)
    assert any("base: the link `world`" in n for n in robot.description_notes())


def test_strict_refuses_an_undeclared_world_as_before():
    with pytest.raises(KinematicTreeError, match="parent link 'world' is not declared"):
        load_robot(QUIRKS / "world_undeclared.urdf", strict=True)


def test_only_a_parent_named_world_may_be_undeclared(tmp_path):
    text = (QUIRKS / "world_undeclared.urdf").read_text().replace('"world"', '"ground"')
    (tmp_path / "g.urdf").write_text(text)
    with pytest.raises(KinematicTreeError, match="parent link 'ground' is not declared"):
        load_robot(tmp_path / "g.urdf")


# -- 2. a massless frame that carries inertia: kept in its parent's body -----------------------------------

def test_a_massless_frame_with_inertia_is_merged_into_its_body():
    robot = load_robot(QUIRKS / "massless_frame.urdf")
    body = robot.model.inertias[1]
    # by hand (the file's comment): mass 2, com (0.5, 0, 0), inertia diag(0.01, 0.2, 0.2) + Rz(90) diag(0.1, 0.2, 0.3) Rz^T
    assert body.mass == pytest.approx(2.0)
    assert np.asarray(body.lever) == pytest.approx([0.5, 0.0, 0.0], abs=1e-15)
    assert np.asarray(body.inertia) == pytest.approx(np.diag([0.21, 0.3, 0.5]), abs=1e-15)
    merged = next(b for b in robot.summary.bodies if b.top == "link1")
    assert merged.links == ("link1", "tool") and merged.inertia == pytest.approx(np.diag([0.21, 0.3, 0.5]), abs=1e-15)
    assert robot.warnings == ("tool: mass 0 with inertia (principal moments 0.1, 0.2, 0.3 kg*m^2): kept as part of "
                              "link1's body",)


def test_zeroing_a_massless_frames_inertia_is_not_neutral(tmp_path):
    """The joint's inertia is Izz about the axis: 0.5 (merged, about the com) + m l^2 = 0.5 + 2 * 0.25 = 1.0
    kg*m^2; MuJoCo, loading the file as it is, agrees; with the tool's inertia zeroed it would be 0.7."""
    robot = load_robot(QUIRKS / "massless_frame.urdf")
    q, v, a = states()
    _, mass = pin_terms(robot, q, v, a)
    assert mass[:, 0, 0] == pytest.approx(np.full(len(q), 1.0), rel=1e-14)
    assert mujoco_mass(robot, q)[:, 0, 0] == pytest.approx(mass[:, 0, 0], rel=1e-12)
    assert lagrange_terms(robot, q, v, a)[1][:, 0, 0] == pytest.approx(mass[:, 0, 0], rel=1e-12)
    zeroed = (QUIRKS / "massless_frame.urdf").read_text().replace('ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"',
                                                                  'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"')
    (tmp_path / "zeroed.urdf").write_text(zeroed)
    _, bare = pin_terms(load_robot(tmp_path / "zeroed.urdf"), q, v, a)
    assert bare[:, 0, 0] == pytest.approx(np.full(len(q), 0.7), rel=1e-14)


def test_strict_refuses_a_massless_frame_with_inertia_as_before():
    with pytest.raises(InertialError, match="link 'tool': mass must be > 0 kg, got 0 with a non-zero inertia"):
        load_robot(QUIRKS / "massless_frame.urdf", strict=True)


# -- 3. a point-mass tool (and a 1e-9 kg calibration frame) ------------------------------------------------

def test_a_point_mass_tool_is_merged_by_parallel_axes():
    robot = load_robot(QUIRKS / "point_mass_tool.urdf")
    body = robot.model.inertias[1]
    assert body.mass == pytest.approx(3.0 + 1e-9, rel=1e-15)
    assert np.asarray(body.lever) == pytest.approx([0.5, 0.0, 0.1], rel=1e-8, abs=1e-9)
    assert np.asarray(body.inertia) == pytest.approx(np.diag([0.07, 0.26, 0.2]), rel=1e-8, abs=1e-9)
    assert robot.warnings == (
        "tool: mass 1 kg with inertia 0 (a point mass): kept as part of link1's body",
        "calibration_frame: mass 1e-09 kg with inertia 0 (a point mass): kept as part of link1's body")
    q, v, a = states(seed=1)
    # Izz about the axis: 0.2 + 3 kg * (0.5 m)^2 (the com is 0.5 m from the z axis) = 0.95 kg*m^2
    want = np.full(len(q), 0.95)
    assert pin_terms(robot, q, v, a)[1][:, 0, 0] == pytest.approx(want, rel=1e-8)
    assert lagrange_terms(robot, q, v, a)[1][:, 0, 0] == pytest.approx(want, rel=1e-8)
    assert mujoco_mass(robot, q)[:, 0, 0] == pytest.approx(want, rel=1e-8)


def test_strict_refuses_a_point_mass_as_before():
    with pytest.raises(InertialError, match="link 'tool': inertia is not positive definite"):
        load_robot(QUIRKS / "point_mass_tool.urdf", strict=True)


def test_a_moving_body_is_still_judged_after_merging(tmp_path):
    """A point mass alone on a joint: its merged body is itself, whose inertia is not positive definite."""
    text = (QUIRKS / "point_mass_tool.urdf").read_text()
    (tmp_path / "p.urdf").write_text(text.replace('type="fixed">\n    <parent link="link1"/>',
                                                  'type="revolute">\n    <parent link="link1"/><axis xyz="0 0 1"/>'
                                                  '<limit lower="-1" upper="1" effort="1" velocity="1"/>'))
    with pytest.raises(InertialError, match="link 'tool': its body .*'calibration_frame'.* not positive definite"):
        load_robot(tmp_path / "p.urdf")


# -- 6. a kinematics-only description ----------------------------------------------------------------------

def test_a_kinematics_only_file_is_refused_with_what_dynamics_needs():
    with pytest.raises(InertialError) as info:
        load_robot(QUIRKS / "kinematics_only.urdf")
    text = str(info.value)
    assert "link 'link_1'" in text and "no <inertial>" in text and "joint 'joint_1'" in text
    assert "the manufacturer's, a CAD export or an identification" in text


# -- the command line ---------------------------------------------------------------------------------------

def test_check_urdf_says_what_it_tolerated(capsys):
    from dynval.cli import main

    assert main(["check-urdf", str(QUIRKS / "world_undeclared.urdf")]) == 0
    out = capsys.readouterr().out
    assert "base: 'world' (named by the file without being declared: the fixed base)" in out
    assert main(["check-urdf", str(QUIRKS / "massless_frame.urdf")]) == 0
    assert "warning: tool: mass 0 with inertia" in capsys.readouterr().out
    assert main(["check-urdf", str(QUIRKS / "massless_frame.urdf"), "--strict"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("dynval: error: massless_frame.urdf: link 'tool': mass must be > 0")


# -- sizes: Pinocchio's recursive parser runs on a stack sized for the file ---------------------------------

def chain_urdf(n: int) -> str:
    """A serial chain of n revolute joints (1 kg links)."""
    link = '<link name="l{i}"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
    joint = ('<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/><origin xyz="0 0 0.1"/>'
             '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    parts = ['<robot name="chain">', link.format(i=0)]
    for i in range(1, n + 1):
        parts += [joint.format(i=i, p=i - 1), link.format(i=i)]
    return "\n".join(parts + ["</robot>"])


def test_a_long_chain_loads_where_pinocchio_alone_overflows_its_stack(tmp_path):
    """With a 512 KiB stack (as a thread or a tight ulimit may have), Pinocchio's parser called directly dies
    of SIGSEGV on 400 joints; dynval runs it on a stack sized for the file and loads it."""
    import resource
    import subprocess
    import sys

    (tmp_path / "chain.urdf").write_text(chain_urdf(400))

    def small_stack():
        resource.setrlimit(resource.RLIMIT_STACK, (512 << 10, 512 << 10))

    direct = "import pinocchio, sys; pinocchio.buildModelFromXML(open(sys.argv[1]).read())"
    plain = subprocess.run([sys.executable, "-c", direct, "chain.urdf"], cwd=tmp_path, preexec_fn=small_stack,
                           capture_output=True)
    assert plain.returncode == -11  # SIGSEGV: the hazard is real
    proc = subprocess.run([sys.executable, "-m", "dynval", "check-urdf", "chain.urdf", "--max-joints", "400"],
                          cwd=tmp_path,
                          preexec_fn=small_stack, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "400 joints, nq = 400, nv = 400" in proc.stdout


def test_more_joints_than_the_limit_are_refused_before_any_parser(tmp_path):
    from dynval.errors import URDFSizeError
    from dynval.urdf_checks import MAX_JOINTS

    (tmp_path / "chain.urdf").write_text(chain_urdf(12))
    with pytest.raises(URDFSizeError, match=r"12 joints, more than the 11 dynval reads \(--max-joints N"):
        load_robot(tmp_path / "chain.urdf", max_joints=11)
    assert load_robot(tmp_path / "chain.urdf").nv == 12 and MAX_JOINTS >= 200


def test_the_symbolic_lagrangian_states_its_joint_limit(tmp_path, monkeypatch):
    from dynval.errors import NotApplicableError
    from dynval.references import lagrange

    (tmp_path / "chain.urdf").write_text(chain_urdf(3))
    robot = load_robot(tmp_path / "chain.urdf")
    monkeypatch.setenv("DYNVAL_LAGRANGE_MAX_JOINTS", "2")
    lagrange.clear_memory_cache()
    with pytest.raises(NotApplicableError, match="3 moving joints, more than the 2 .* DYNVAL_LAGRANGE_MAX_JOINTS=N"):
        lagrange.bind(robot)


# -- 3. mimic joints: one coordinate, the coupling applied by every engine ---------------------------------

K, C0 = -0.5, 0.2  # mimic_pair.urdf: elbow = K * shoulder + C0


def coupled_2r_torque(q1, qd1, qdd1):
    """The closed-form planar 2R arm (no gravity in its plane) on the coupled motion q2 = K q1 + C0, and the
    torque of the one coordinate by virtual work, tau = tau1 + K tau2 (tau1, tau2 the 2R torques)."""
    m1, lc1, i1, l1, m2, lc2, i2 = 2.0, 0.5, 0.2, 1.0, 1.0, 0.4, 0.05
    q2, qd2, qdd2 = K * q1 + C0, K * qd1, K * qdd1
    c2, s2 = np.cos(q2), np.sin(q2)
    m11 = i1 + i2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
    m12 = i2 + m2 * (lc2**2 + l1 * lc2 * c2)
    m22 = i2 + m2 * lc2**2
    h = m2 * l1 * lc2 * s2
    tau1 = m11 * qdd1 + m12 * qdd2 - h * (2 * qd1 * qd2 + qd2**2)
    tau2 = m12 * qdd1 + m22 * qdd2 + h * qd1**2
    return tau1 + K * tau2, m11 + 2 * K * m12 + K * K * m22


def test_a_mimic_joint_is_no_coordinate_and_every_engine_couples_it():
    robot = load_robot(QUIRKS / "mimic_pair.urdf")
    assert robot.joint_names == ("shoulder",) and robot.nv == 1
    assert [(m.follower, m.leader, m.multiplier, m.offset) for m in robot.mimics] == [("elbow", "shoulder", K, C0)]
    q, v, a = states(seed=3)
    tau_want, m_want = coupled_2r_torque(q[:, 0], v[:, 0], a[:, 0])
    gravity = np.array([0.0, 0.0, -9.81])  # along the joint axes: no torque
    tau, mass = pin_terms(robot, q, v, a, gravity)
    assert tau[:, 0] == pytest.approx(tau_want, rel=1e-12, abs=1e-12)
    assert mass[:, 0, 0] == pytest.approx(m_want, rel=1e-12)
    tau_l, mass_l = lagrange_terms(robot, q, v, a, gravity)
    assert tau_l[:, 0] == pytest.approx(tau_want, rel=1e-12, abs=1e-12) and mass_l[:, 0, 0] == pytest.approx(m_want)
    pytest.importorskip("mujoco")
    from dynval.references import mujoco as mj
    from dynval.settings import Settings

    out = mj.evaluate(robot, q, v, a, settings=Settings(gravity=tuple(gravity)))
    assert out["tau"][:, 0] == pytest.approx(tau_want, rel=1e-12, abs=1e-12)
    assert out["M"][:, 0, 0] == pytest.approx(m_want, rel=1e-12)


def test_a_trajectory_gives_the_leader_and_a_follower_given_must_match(tmp_path):
    from dynval.errors import TrajectoryError
    from dynval.trajectories.spec import build_trajectory, resolve_trajectory

    robot = load_robot(QUIRKS / "mimic_pair.urdf")
    spec = {"kind": "quintic", "name": "m", "duration": 1.0, "samples": 5, "start": {"shoulder": 0.0},
            "goal": {"shoulder": 1.0}}
    assert build_trajectory(robot, resolve_trajectory(spec))["exact"].v.shape == (5, 1)
    both = dict(spec, start={"shoulder": 0.0, "elbow": C0}, goal={"shoulder": 1.0, "elbow": K + C0})
    assert build_trajectory(robot, resolve_trajectory(both))["exact"].q.shape == (5, 1)
    wrong = dict(spec, start={"shoulder": 0.0, "elbow": 0.0})
    with pytest.raises(TrajectoryError, match="joint 'elbow' is a mimic joint of 'shoulder'.*leave it out") as info:
        build_trajectory(robot, resolve_trajectory(wrong))
    assert info.value.leader == "shoulder"
    t = [float(x) for x in np.linspace(0, 1, 6)]
    rows = ["t,shoulder,elbow"] + [f"{ti!r},{0.3 * ti!r},{K * 0.3 * ti + C0 + (1e-3 if i == 4 else 0)!r}"
                                   for i, ti in enumerate(t)]
    (tmp_path / "m.csv").write_text("\n".join(rows) + "\n")
    with pytest.raises(TrajectoryError, match="'elbow' is a mimic joint of 'shoulder'.* at k = 4") as info:
        build_trajectory(robot, resolve_trajectory(str(tmp_path / "m.csv")))
    assert info.value.k == 4


def test_a_forward_dynamics_replay_follows_a_mimic_arm():
    """Pinocchio's ABA does not take mimic joints: the replay solves M a = tau - h; it must follow the plan."""
    from dynval.references import aba
    from dynval.settings import Settings
    from dynval.trajectories.spec import build_trajectory, resolve_trajectory

    robot = load_robot(QUIRKS / "mimic_pair.urdf")
    spec = {"kind": "quintic", "name": "m", "duration": 1.0, "samples": 11, "start": {"shoulder": -0.5},
            "goal": {"shoulder": 1.0}}
    samples = build_trajectory(robot, resolve_trajectory(spec))["exact"]
    sim = aba.simulate(robot, samples, settings=Settings(), scenario="replay")
    assert sim.defined.all()
    assert sim.q == pytest.approx(samples.q, abs=1e-7) and sim.v == pytest.approx(samples.v, abs=1e-6)  # DOP853 at rtol 1e-10


def test_compare_on_a_seven_axis_arm_with_mimic_fingers_passes_its_engine_rows():
    """example-robot-data's Panda: 7 joints and a gripper whose second finger is a mimic of the first."""
    from dynval.validate import compare_engines as crosscheck

    robot = load_robot("panda")
    assert robot.nv == 8 and [m.follower for m in robot.mimics] == ["panda_finger_joint2"]
    start = dict(zip(robot.joint_names, (0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.7, 0.01)))
    goal = dict(zip(robot.joint_names, (0.8, 0.2, 0.4, -1.3, 0.5, 2.0, -0.2, 0.03)))
    study = crosscheck(robot, {"kind": "quintic", "name": "reach", "duration": 1.0, "samples": 9, "start": start,
                               "goal": goal})
    engines = [r for r in study.rows if r.reference == "lagrange"]
    assert {r.source for r in engines} >= {"rnea", "crba", "nle"} and all(r.verdict == "pass" for r in engines)
    assert not any(r.quantity == "tau9" for r in study.rows)


# -- 4. continuous joints: integrated on the configuration manifold -----------------------------------------

SWING = {"kind": "quintic", "name": "swing", "duration": 1.5, "samples": 16,
         "start": {"shoulder": -0.5, "elbow": 0.3}, "goal": {"shoulder": 4.0, "elbow": -3.5}}  # past +-pi


@pytest.fixture(scope="module")
def continuous_and_twin(tmp_path_factory):
    """The continuous 2R arm and its revolute twin (the same file, revolute joints with +-10 rad limits)."""
    text = (QUIRKS / "continuous_2r.urdf").read_text()
    twin = text.replace('type="continuous">', 'type="revolute">').replace(
        '<axis xyz="0 0 1"/>\n  </joint>', '<axis xyz="0 0 1"/>\n    <limit lower="-10" upper="10" effort="100" '
        'velocity="20"/>\n  </joint>')
    path = tmp_path_factory.mktemp("twin") / "twin.urdf"
    path.write_text(twin)
    return load_robot(QUIRKS / "continuous_2r.urdf"), load_robot(path)


@pytest.mark.parametrize("scenario", ["replay", "servo", "free-coast"])
def test_continuous_joints_simulate_as_their_revolute_twin(continuous_and_twin, scenario):
    """The same arm, its joints stored as (cos, sin) or as angles: every forward-dynamics scenario gives the
    same motion (to the integrators' error), and the (cos, sin) pairs stay on the unit circle."""
    from dynval.references import aba
    from dynval.settings import Settings
    from dynval.trajectories.spec import build_trajectory, resolve_trajectory

    cont, twin = continuous_and_twin
    assert (cont.nq, cont.nv, twin.nq) == (4, 2, 2)
    settings = Settings(gravity=(0.0, -9.81, 0.0))
    sims = [aba.simulate(r, build_trajectory(r, resolve_trajectory(SWING))["exact"], settings=settings,
                         scenario=scenario) for r in (cont, twin)]
    assert sims[0].defined.all() and sims[1].defined.all()
    angles = np.arctan2(sims[0].q[:, 1::2], sims[0].q[:, ::2])
    assert np.abs(np.angle(np.exp(1j * (angles - sims[1].q)))).max() < 1e-7  # compared as angles
    assert np.abs(sims[0].q[:, ::2] ** 2 + sims[0].q[:, 1::2] ** 2 - 1).max() < 1e-14
    assert sims[0].v == pytest.approx(sims[1].v, abs=1e-6) and sims[0].a == pytest.approx(sims[1].a, abs=1e-5)


def test_the_shooting_replay_steps_on_the_manifold(continuous_and_twin):
    from dynval.references import aba
    from dynval.settings import Settings
    from dynval.trajectories.spec import build_trajectory, resolve_trajectory

    runs = [aba.shooting(r, build_trajectory(r, resolve_trajectory(SWING))["exact"],
                         settings=Settings(gravity=(0.0, -9.81, 0.0))) for r in continuous_and_twin]
    assert runs[0][0].v == pytest.approx(runs[1][0].v, abs=1e-12) and runs[0][2] == runs[1][2]


def test_validate_on_continuous_joints_runs_every_reference(continuous_and_twin):
    from dynval.validate import validate

    cont, _ = continuous_and_twin
    study = validate(cont, SWING, gravity=(0.0, -9.81, 0.0), methods=[],
                     references=["rnea", "crba", "lagrange", "aba-replay", "aba-free-coast", "aba-servo"])
    assert not any(k.startswith("aba") for k in study.notes), study.notes
    engines = [r for r in study.rows if r.reference == "lagrange"]
    assert engines and all(r.verdict == "pass" for r in engines)
    for scenario in ("aba-replay", "aba-free-coast"):  # the plan against what the simulation did
        rows = [r for r in study.rows if r.source == "plan" and r.reference == scenario]
        assert rows and all(r.verdict == "pass" for r in rows), scenario


def test_continuous_joints_print_as_continuous_and_the_paper_formulas_say_why_not(continuous_and_twin, capsys):
    from dynval.cli import main
    from dynval.errors import NotApplicableError
    from dynval.methods.planar2r import Planar2R

    assert main(["check-urdf", str(QUIRKS / "continuous_2r.urdf")]) == 0
    out = capsys.readouterr().out
    assert "shoulder: JointModelRUBZ, continuous, body mass 2 kg" in out and "1.01" not in out
    with pytest.raises(NotApplicableError, match="a 2-degree-of-freedom arm whose joints shoulder and elbow are "
                                                 "continuous"):
        Planar2R.from_robot(continuous_and_twin[0])


# -- 5. xacro: expanded with the optional extra, packages found by $(find) ----------------------------------

XACRO = QUIRKS / "xacro" / "my_arm_description" / "urdf" / "arm.urdf.xacro"
TOOLS = QUIRKS / "xacro" / "elsewhere" / "my_tools"


def test_a_xacro_file_is_expanded_with_its_includes():
    """The rod macro by hand: link1 3 kg, 1.2 m, r 0.05 m: com 0.6 m, Ixx = m r^2/2 = 0.00375, Iyy = Izz =
    m L^2/12 = 0.36 kg*m^2; link2 1.5 kg, 0.8 m: com 0.4 m, 0.001875 and 0.08 kg*m^2; the elbow 1.2 m out."""
    pytest.importorskip("xacro")
    robot = load_robot(XACRO, package_dirs={"my_tools": TOOLS})
    assert robot.name == "xacro-arm" and robot.joint_names == ("shoulder", "elbow")
    for j, (m, c, ixx, izz) in enumerate([(3.0, 0.6, 0.00375, 0.36), (1.5, 0.4, 0.001875, 0.08)], start=1):
        body = robot.model.inertias[j]
        assert body.mass == pytest.approx(m) and np.asarray(body.lever) == pytest.approx([c, 0, 0], abs=1e-15)
        assert np.asarray(body.inertia) == pytest.approx(np.diag([ixx, izz, izz]), rel=1e-12)
    assert np.asarray(robot.model.jointPlacements[2].translation) == pytest.approx([1.2, 0, 0])
    tool = robot.model.frames[robot.model.getFrameId("tool")]
    assert np.asarray(tool.placement.translation) == pytest.approx([0.8, 0, 0])
    assert b"xacro:" not in robot.urdf and b"${" not in robot.urdf  # the engines read the expansion


def test_xacro_packages_come_from_ros_package_path_too_and_arguments_apply(monkeypatch):
    pytest.importorskip("xacro")
    given = load_robot(XACRO, package_dirs={"my_tools": TOOLS})
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(TOOLS.parent))
    assert load_robot(XACRO).sha256 == given.sha256  # the robot's hash is its expansion's
    shorter = load_robot(XACRO, xacro_args={"upper_length": "1.0"})
    assert np.asarray(shorter.model.jointPlacements[2].translation) == pytest.approx([1.0, 0, 0])
    assert np.asarray(shorter.model.inertias[1].inertia)[2, 2] == pytest.approx(3.0 / 12)


def test_xacro_failures_are_one_named_line(monkeypatch):
    import sys

    from dynval.errors import XacroError

    pytest.importorskip("xacro")
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    with pytest.raises(XacroError, match=r"package 'my_tools' \(\$\(find my_tools\)\) not found: give --package-dir"):
        load_robot(XACRO)
    monkeypatch.setitem(sys.modules, "xacro", None)  # the optional extra not installed
    with pytest.raises(XacroError, match=r"arm.urdf.xacro is a xacro file: expanding it needs the optional extra "
                                         r"xacro \(pip install -e \"\.\[xacro\]\""):
        load_robot(XACRO)


def test_a_urdf_that_only_declares_the_xacro_namespace_is_read_as_it_is(tmp_path):
    from dynval.xacro_files import is_xacro

    text = (QUIRKS / "mimic_pair.urdf").read_text().replace('<robot name="mimic-pair">',
                                                             '<robot name="mimic-pair" xmlns:xacro="http://www.ros.org/wiki/xacro">')
    (tmp_path / "m.urdf").write_text(text)
    assert not is_xacro(text.encode()) and is_xacro(XACRO.read_bytes())
    assert load_robot(tmp_path / "m.urdf").urdf == text.encode()


def test_validate_records_the_xacro_options_in_its_command(tmp_path):
    pytest.importorskip("xacro")
    from dynval.robots import LoadOptions
    from dynval.validate import validate

    options = LoadOptions(package_dirs=(("my_tools", str(TOOLS)),), xacro_args=(("upper_length", "1.0"),))
    spec = {"kind": "quintic", "name": "x", "duration": 1.0, "samples": 5, "start": {"shoulder": 0.0, "elbow": 0.0},
            "goal": {"shoulder": 0.5, "elbow": 0.5}}
    study = validate(XACRO, spec, methods=[], references=["rnea", "lagrange"], load_options=options)
    assert "--package-dir my_tools=" in study.command and "--xacro-arg upper_length:=1.0" in study.command
    assert all(r.verdict == "pass" for r in study.rows if r.reference == "lagrange")


# -- 7. rotor (reflected) inertia --------------------------------------------------------------------------

def planar_2r(q, qd, qdd):
    """The closed-form planar 2R arm of rotor_inertia.urdf (no gravity in its plane): tau (N, 2), M (N, 2, 2)."""
    m1, lc1, i1, l1, m2, lc2, i2 = 2.0, 0.5, 0.2, 1.0, 1.0, 0.4, 0.05
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    m11 = i1 + i2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
    m12 = i2 + m2 * (lc2**2 + l1 * lc2 * c2)
    m22 = np.full_like(c2, i2 + m2 * lc2**2)
    mass = np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)
    h = m2 * l1 * lc2 * s2
    bias = np.stack([-h * (2 * qd[:, 0] * qd[:, 1] + qd[:, 1]**2), h * qd[:, 0]**2], -1)
    return np.einsum("nij,nj->ni", mass, qdd) + bias, mass


def test_rotor_inertia_adds_rotor_times_gear_squared_to_the_diagonal():
    robot = load_robot(QUIRKS / "rotor_inertia.urdf")
    assert [(r.joint, r.reflected) for r in robot.rotors] == [("shoulder", pytest.approx(2.0)),
                                                              ("elbow", pytest.approx(0.32))]
    q, v, a = states(n=6, nv=2, seed=4)
    bare_tau, bare_mass = planar_2r(q, v, a)
    rotor = np.diag([2.0, 0.32])
    want_tau = bare_tau + a @ rotor  # tau = (M + diag(rotor * gear^2)) qdd + h
    gravity = np.array([0.0, 0.0, -9.81])
    tau, mass = pin_terms(robot, q, v, a, gravity)
    assert tau == pytest.approx(want_tau, rel=1e-12, abs=1e-12) and mass == pytest.approx(bare_mass + rotor, rel=1e-12)
    tau_l, mass_l = lagrange_terms(robot, q, v, a, gravity)
    assert tau_l == pytest.approx(want_tau, rel=1e-12, abs=1e-12) and mass_l == pytest.approx(bare_mass + rotor)
    pytest.importorskip("mujoco")
    from dynval.references import mujoco as mj
    from dynval.settings import Settings

    out = mj.evaluate(robot, q, v, a, settings=Settings(gravity=tuple(gravity)))
    assert out["tau"] == pytest.approx(want_tau, rel=1e-12, abs=1e-12)
    bare = load_robot(QUIRKS / "rotor_inertia.urdf", rotor_inertia=False)  # --no-rotor-inertia
    assert bare.rotors == () and pin_terms(bare, q, v, a, gravity)[0] == pytest.approx(bare_tau, rel=1e-12, abs=1e-12)
    assert any("rotor: shoulder carries a reflected inertia of 2" in n for n in robot.description_notes())
    assert any("left out (--no-rotor-inertia)" in n for n in bare.description_notes())


def test_the_robots_list_says_why_a_name_does_not_load(monkeypatch, tmp_path):
    from dynval import robots

    (tmp_path / "arm.urdf").write_text((QUIRKS / "kinematics_only.urdf").read_text())
    monkeypatch.setitem(robots.EXAMPLE_ROBOTS, "kinematics_only", str(tmp_path / "arm.urdf"))
    monkeypatch.setattr(robots, "example_robot_data_dir", lambda: Path("/"))
    assert robots.load_status("kinematics_only").startswith("refused: arm.urdf: link 'link_1': moves with joint")
    assert robots.load_status("paper-2r") == "loads (2 joints)"


def _edited_two_link(tmp_path, old: str, new: str, count: int = 1) -> Path:
    text = (Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf").read_text(encoding="utf-8")
    assert text.count(old) == count, old
    path = tmp_path / "edited.urdf"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


def test_negative_effort_and_velocity_limits_read_as_none(tmp_path):
    """Halodi's Eve (a public URDF) writes effort="-1.0" velocity="-1.0" on every joint for "no limit": dynval
    refused the file and Pinocchio cannot build it ("min_effort greater than max_effort"). It now loads with one
    warning, no velocity check, and the same dynamics as the file with the limits left out of the picture."""
    import re

    from dynval.trajectories.spec import build_trajectory

    text = (Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf").read_text(encoding="utf-8")
    limits = re.findall(r'effort="[^"]*" velocity="[^"]*"', text)
    assert len(limits) == 2, limits
    path = tmp_path / "eve_like.urdf"
    path.write_text(re.sub(r'effort="[^"]*" velocity="[^"]*"', 'effort="-1.0" velocity="-1.0"', text),
                    encoding="utf-8")
    robot = load_robot(str(path))
    (warning,) = [w for w in robot.summary.warnings if "negative limit" in w]
    assert warning.startswith("2 joint(s) with a negative limit, read as no limit") and "(effort -1, velocity -1)" in warning
    plain = load_robot(str(Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf"))
    rng = np.random.default_rng(2)
    q, v, a = (rng.uniform(-1, 1, (5, 2)) for _ in range(3))
    for x, y in zip(pin_terms(robot, q, v, a), pin_terms(plain, q, v, a)):
        np.testing.assert_array_equal(x, y)
    fast = {"kind": "quintic", "duration": 0.2, "samples": 11, "start": {"shoulder": 0.0, "elbow": 0.0},
            "goal": {"shoulder": 3.0, "elbow": 0.0}}  # 28 rad/s at its peak: no velocity limit to exceed now
    assert build_trajectory(robot, fast)["exact"].n == 11


def test_a_link_denser_than_any_material_is_warned_about(tmp_path):
    """The Barrett hand of a public asset collection has finger links of 19-56 t in the inertia of a 10 cm body
    (a CAD export's density or unit error: 7e8 kg/m^3 where real arms' links give 1-7e3). Accepted, as the
    dynamics are what the file says, with a warning naming the link and the density of the uniform ellipsoid of
    that mass and those principal moments (computed here by hand for a sphere: I = 2/5 m r^2)."""
    m, r = 2000.0, 0.05  # kg, m: a sphere of radius 5 cm weighing 2 t: 3.8e6 kg/m^3
    inertia = 0.4 * m * r * r
    path = _edited_two_link(tmp_path, '<mass value="1.5"/>\n      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>',
                            f'<mass value="{m}"/>\n      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>')
    robot = load_robot(str(path))
    (warning,) = [w for w in robot.summary.warnings if "density" in w]
    density = m / (4.0 / 3.0 * np.pi * r ** 3)
    assert warning.startswith(f"forearm: mass 2000 kg in an inertia of a uniform body {2 * r:.3g} m across: a density "
                              f"of {density:.3g} kg/m^3, beyond 1e+06")
    assert not [w for w in load_robot("ur5").summary.warnings if "density" in w]


def test_an_undeclared_xml_prefix_in_a_gazebo_block_is_read_as_declared(tmp_path):
    """Fetch's public URDF has <sensor:camera> in a <gazebo> block without xmlns:sensor: ROS's urdfdom (no
    namespaces) reads it, dynval refused it as not well-formed XML ("unbound prefix"). It now loads with a
    warning, as the same robot: the same RNEA and CRBA as the file without the block, and the cross-check with
    yourdfpy (which parses the file too) passes."""
    block = ('<!-- NOTE:reflect==-1 for the right side (PR2\'s URDF: a comment names no prefix) -->\n'
             '<gazebo reference="forearm">\n    <sensor:camera name="rgb"><sensor:imageSize>192 128</sensor:imageSize>'
             '</sensor:camera>\n  </gazebo>\n</robot>')
    path = _edited_two_link(tmp_path, "</robot>", block)
    robot = load_robot(str(path), check=True)
    (warning,) = [w for w in robot.summary.warnings if "prefix" in w]
    assert "uses the XML prefix sensor: without declaring it" in warning and "NOTE" not in warning
    plain = load_robot(str(Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf"))
    rng = np.random.default_rng(4)
    q, v, a = (rng.uniform(-1, 1, (5, 2)) for _ in range(3))
    for x, y in zip(pin_terms(robot, q, v, a), pin_terms(plain, q, v, a)):
        np.testing.assert_array_equal(x, y)
