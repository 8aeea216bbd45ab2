"""The 6R2T arm (paper section 4): URDF + closures, loop-closure kinematics, constrained dynamics, Method 1.

Every check is against something written here from docs/paper-6r2t.md and physics, not against the
code under test: the spec's table, the arm's closed-form geometry (sympy, from the points A, B, C, D,
E, F, G), the principle of virtual work for the actuator forces, Koenig's theorem for the four-element
model's missing energy.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
import yourdfpy

from dynval.closures import ClosureError, DeadPointError, UnknownFrameError, parse_closures
from dynval.loop_dynamics import ClosedLoop
from dynval.coordinates import absolute_to_relative
from dynval.errors import ModelError, TrajectoryError
from dynval.paper.case import PAPER
from dynval.paper.path import paper_path
from dynval.robots import URDF_DIR, load_robot
from dynval.trajectories import Samples

from closed_form_6r2t import AB, AD, AE, BC, BF, BODIES, G, closed_form, evaluate, rates, virtual_work_forces

MODELS = ("literal", "uniform")


@pytest.fixture(scope="module")
def study():
    """The paper's 6R2T study (literal model), computed once: its robot, samples and replay are shared."""
    from dynval.paper.study import paper_study

    return paper_study(robot="paper-6r2t")


@pytest.fixture(scope="module")
def literal(study):
    return study.robot


@pytest.fixture(scope="module")
def samples_literal(study):
    return dict(study.samples)


@pytest.fixture(scope="module")
def geometry():
    return closed_form("literal")


# --- URDF and closure file vs the spec ---------------------------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
def test_urdf_matches_spec_table_yourdfpy(model):
    urdf = yourdfpy.URDF.load(str(URDF_DIR / f"paper_6r2t_{model}.urdf"), build_scene_graph=False,
                              load_meshes=False)
    joints = {j.name: j for j in urdf.robot.joints}
    links = {lk.name: lk for lk in urdf.robot.links}
    expect = {  # joint: (type, parent, child, origin xyz, axis)
        "joint_A": ("revolute", "base", "link1", (0, 0, 0), (0, 0, 1)),
        "joint_B": ("revolute", "link1", "link2", (AB, 0, 0), (0, 0, 1)),
        "joint_G": ("revolute", "base", "cylinder3", (G[0], G[1], 0), (0, 0, 1)),
        "joint_L3": ("prismatic", "cylinder3", "rod3", (0, 0, 0), (1, 0, 0)),
        "joint_E": ("revolute", "link1", "cylinder4", (AE, 0, 0), (0, 0, 1)),
        "joint_L4": ("prismatic", "cylinder4", "rod4", (0, 0, 0), (1, 0, 0)),
    }
    for name, (kind, parent, child, xyz, axis) in expect.items():
        j = joints[name]
        assert (j.type, j.parent, j.child) == (kind, parent, child), name
        np.testing.assert_allclose(j.origin[:3, 3], xyz, atol=0)
        np.testing.assert_allclose(j.axis, axis, atol=0)
        assert j.limit is not None and j.limit.lower < j.limit.upper
    fixed = {"joint_D": ("link1", "D", (AD, 0, 0)), "joint_F": ("link2", "F", (BF, 0, 0)),
             "joint_C": ("link2", "C", (BC, 0, 0)), "joint_rod3_tip": ("rod3", "rod3_tip", (0, 0, 0)),
             "joint_rod4_tip": ("rod4", "rod4_tip", (0, 0, 0))}
    for name, (parent, child, xyz) in fixed.items():
        j = joints[name]
        assert (j.type, j.parent, j.child) == ("fixed", parent, child), name
        np.testing.assert_allclose(j.origin[:3, 3], xyz, atol=0)
        assert links[child].inertial is None or links[child].inertial.mass == 0  # massless closure frames
    for name, (mass, com, izz) in BODIES.items():
        inertial = links[name].inertial
        assert inertial.mass == mass
        np.testing.assert_allclose(inertial.origin[:3, 3], [com, 0, 0], atol=0)
        assert inertial.inertia[2, 2] == izz[model]


def test_urdf_matches_spec_table_pinocchio(sixr2t_robot):
    robot = sixr2t_robot
    m = robot.model
    by_joint = {"link1": "joint_A", "link2": "joint_B", "cylinder3": "joint_G", "rod3": "joint_L3",
                "cylinder4": "joint_E", "rod4": "joint_L4"}
    for body, (mass, com, izz) in BODIES.items():
        inertia = m.inertias[m.getJointId(by_joint[body])]
        assert inertia.mass == pytest.approx(mass, abs=1e-12)
        np.testing.assert_allclose(inertia.lever, [com, 0, 0], atol=1e-12)
        assert inertia.inertia[2, 2] == pytest.approx(izz[robot.model_label], abs=1e-12)
    np.testing.assert_allclose(m.jointPlacements[m.getJointId("joint_G")].translation, [G[0], G[1], 0])
    np.testing.assert_allclose(m.jointPlacements[m.getJointId("joint_E")].translation, [AE, 0, 0])
    for frame, joint, xyz in (("D", "joint_A", AD), ("F", "joint_B", BF), ("C", "joint_B", BC)):
        f = m.frames[m.getFrameId(frame)]
        assert f.parentJoint == m.getJointId(joint)
        np.testing.assert_allclose(f.placement.translation, [xyz, 0, 0])
    kinds = {n: m.joints[m.getJointId(n)].shortname() for n in robot.joint_names}
    assert kinds == {"joint_A": "JointModelRZ", "joint_B": "JointModelRZ", "joint_E": "JointModelRZ",
                     "joint_G": "JointModelRZ", "joint_L3": "JointModelPX", "joint_L4": "JointModelPX"}


def test_closure_file_declares_the_two_pins():
    for model in MODELS:
        doc = yaml.safe_load((URDF_DIR / f"paper_6r2t_{model}.closures.yaml").read_text())
        pairs = {frozenset((c["frame1"], c["frame2"])): c for c in doc["closures"]}
        assert set(pairs) == {frozenset(("D", "rod3_tip")), frozenset(("F", "rod4_tip"))}
        assert all(c["type"] == "planar-pin" for c in doc["closures"])
        assert pairs[frozenset(("D", "rod3_tip"))]["actuated"] == ["joint_L3"]
        assert pairs[frozenset(("F", "rod4_tip"))]["actuated"] == ["joint_L4"]
    robot = load_robot("paper-6r2t")
    assert len(robot.closures) == 2 and {c.size for c in robot.closures} == {2}  # z rows dropped


def test_prismatic_travel_contains_the_path(literal, geometry):
    phi = paper_path(sampling="exact").phi
    m = literal.model
    for name in ("L3", "L4"):
        values = evaluate(geometry[name], phi)[0][:, 0]
        iq = m.joints[m.getJointId(f"joint_{name}")].idx_q
        assert m.lowerPositionLimit[iq] < values.min() and values.max() < m.upperPositionLimit[iq]


def test_closure_file_errors(literal):
    good = {"closures": [{"name": "a", "type": "planar-pin", "frame1": "D", "frame2": "rod3_tip"}]}
    assert len(parse_closures(good, literal.model)) == 1
    bad_frame = {"closures": [{"type": "planar-pin", "frame1": "D", "frame2": "no_such_frame"}]}
    with pytest.raises(UnknownFrameError, match="no_such_frame"):
        parse_closures(bad_frame, literal.model)
    for doc, text in (({"closures": []}, "non-empty"),
                      ({"closures": [{"type": "hinge", "frame1": "D", "frame2": "rod3_tip"}]}, "type"),
                      ({"closures": [{"type": "point", "frame1": "D", "frame2": "E", "extra": 1}]}, "unknown keys"),
                      ({"closures": [{"type": "point", "frame1": "D", "frame2": "link1"}]}, "same body"),
                      ({"closures": [{"type": "point", "frame1": "D", "frame2": "rod3_tip",
                                      "actuated": ["joint_Z"]}]}, "joint_Z"),
                      ({"closures": [{"type": "point", "frame1": "D", "frame2": "rod3_tip",
                                      "near": {"joint_Z": 1.0}}]}, "near: 'joint_Z' is not a one-coordinate"),
                      ({"closures": [{"type": "point", "frame1": "D", "frame2": "rod3_tip",
                                      "near": {"joint_A": "up"}}]}, "near: joint_A must be a finite number"),
                      ({"closures": [{"type": "point", "frame1": "D", "frame2": "rod3_tip",
                                      "near": [0.9]}]}, "near must map joint names")):
        with pytest.raises(ModelError, match=text):
            parse_closures(doc, literal.model)


def test_closure_file_from_json(tmp_path):
    import json
    import shutil

    urdf = tmp_path / "arm.urdf"
    shutil.copy(URDF_DIR / "paper_6r2t_literal.urdf", urdf)
    doc = yaml.safe_load((URDF_DIR / "paper_6r2t_literal.closures.yaml").read_text())
    (tmp_path / "arm.closures.json").write_text(json.dumps(doc))
    robot = load_robot(urdf)
    assert [c.name for c in robot.closures] == ["pin_D", "pin_F"]
    (tmp_path / "arm.closures.json").write_text("{not json")
    with pytest.raises(ModelError, match="not valid JSON"):
        load_robot(urdf)


# --- kinematics along the path ----------------------------------------------------------------------------

@pytest.mark.parametrize("sampling", ["paper-fd", "exact"])
def test_closure_residual_along_the_path(literal, samples_literal, sampling):
    s = samples_literal[sampling]
    loop = ClosedLoop(literal.model, literal.closures)
    worst = max(np.max(np.abs(loop.residual(q))) for q in s.q)
    assert worst <= 1e-12
    worst_v = max(np.max(np.abs(loop.jacobian(q) @ v)) for q, v in zip(s.q, s.v))
    assert worst_v <= 1e-12


@pytest.mark.parametrize("sampling", ["paper-fd", "exact"])
def test_tree_coordinates_match_theclosed_form(literal, samples_literal, geometry, sampling):
    s = samples_literal[sampling]
    m = literal.model
    col = {n: m.joints[m.getJointId(n)].idx_v for n in literal.joint_names}
    phi, omega, eps = s.phi[:, :2], s.omega[:, :2], s.eps[:, :2]
    base = paper_path(sampling=sampling)
    np.testing.assert_allclose(phi, base.phi, atol=0)
    for name, joint in (("L3", "joint_L3"), ("L4", "joint_L4"), ("theta3", "joint_G")):
        val, vel, acc, _ = rates(geometry[name], phi, omega, eps)
        np.testing.assert_allclose(s.q[:, col[joint]], val[:, 0], atol=1e-12)
        np.testing.assert_allclose(s.v[:, col[joint]], vel[:, 0], atol=1e-11)
        np.testing.assert_allclose(s.a[:, col[joint]], acc[:, 0], atol=1e-9)
    val, vel, acc, _ = rates(geometry["theta4"], phi, omega, eps)  # joint_E is relative to link 1
    np.testing.assert_allclose(s.q[:, col["joint_E"]], val[:, 0] - phi[:, 0], atol=1e-12)
    np.testing.assert_allclose(s.v[:, col["joint_E"]], vel[:, 0] - omega[:, 0], atol=1e-11)
    np.testing.assert_allclose(s.a[:, col["joint_E"]], acc[:, 0] - eps[:, 0], atol=1e-9)
    # the four elements' absolute angles and the transmission angles
    np.testing.assert_allclose(s.phi[:, 3], val[:, 0], atol=1e-12)
    th3 = evaluate(geometry["theta3"], phi)[0][:, 0]
    np.testing.assert_allclose(s.case["mu"][:, 0], th3 - phi[:, 0], atol=1e-12)
    np.testing.assert_allclose(s.case["mu"][:, 1], val[:, 0] - phi[:, 1], atol=1e-12)


def test_joint_positions_are_the_spec_points(literal, samples_literal):
    from dynval.paper.sixr2t import joint_positions

    s = samples_literal["exact"]
    ks = [0, 50, 100]
    pts = joint_positions(literal, s, ks)
    p1, p2 = s.phi[ks, 0], s.phi[ks, 1]
    e1 = np.stack([np.cos(p1), np.sin(p1)], axis=1)
    e2 = np.stack([np.cos(p2), np.sin(p2)], axis=1)
    np.testing.assert_allclose(pts["A"], 0.0, atol=1e-15)
    np.testing.assert_allclose(pts["G"], np.tile(G, (3, 1)), atol=1e-15)
    np.testing.assert_allclose(pts["D"], AD * e1, atol=1e-12)
    np.testing.assert_allclose(pts["E"], AE * e1, atol=1e-12)
    np.testing.assert_allclose(pts["F"], AB * e1 + BF * e2, atol=1e-12)
    np.testing.assert_allclose(pts["C"], np.stack([s.case["xc"][ks], s.case["yc"][ks]], axis=1), atol=1e-12)
    np.testing.assert_allclose(pts["rod3_tip"], pts["D"], atol=1e-12)
    np.testing.assert_allclose(pts["rod4_tip"], pts["F"], atol=1e-12)


def _base(phi: np.ndarray) -> Samples:
    """A 2R trajectory (absolute angles, resting) for the error cases."""
    n = len(phi)
    zeros = np.zeros_like(phi)
    return Samples(name="test", sampling="exact", k=np.arange(n), t=np.arange(n) * 0.02, q=absolute_to_relative(phi),
                   v=zeros, a=zeros, a_defined=np.ones(n, bool), coordinates="relative", phi=phi, omega=zeros,
                   eps=zeros)


def test_an_actuator_passing_a_dead_point_is_a_named_error(literal):
    from dynval.paper.sixr2t import sixr2t_samples

    # elbow straight (phi2 = phi1): actuator 4 (E -> F, F on link 2) lines up with link 2
    through = np.stack([np.full(10, 0.5), 0.5 + np.linspace(-0.2, 0.2, 10)], axis=1)  # phi2 - phi1 never 0
    with pytest.raises(DeadPointError, match="actuator 4 passes a dead point between k = 4 and 5") as info:
        sixr2t_samples(literal, base=_base(through))
    assert info.value.k == 5
    on = np.stack([np.full(3, 0.5), np.array([0.4, 0.5, 0.6])], axis=1)
    with pytest.raises(DeadPointError, match="actuator 4 is at a dead point at k = 1"):
        sixr2t_samples(literal, base=_base(on))


def test_dead_point_makes_the_constrained_inverse_dynamics_singular(literal):
    from dynval.paper.sixr2t import INDEPENDENT, SixR2T

    arm = SixR2T.from_robot(literal)
    q = np.array(literal.model.lowerPositionLimit + literal.model.upperPositionLimit) / 2
    m = literal.model
    q[m.joints[m.getJointId("joint_A")].idx_q] = 0.5
    q[m.joints[m.getJointId("joint_B")].idx_q] = 0.0  # elbow straight: actuator 4 at its dead point
    q = arm.loop.solve_positions(q, INDEPENDENT)
    with pytest.raises(DeadPointError, match="dead point"):
        arm.loop.inverse_dynamics(q, np.zeros(m.nv), np.zeros(2), INDEPENDENT, k=7)


def test_a_pose_out_of_the_travel_is_a_named_error(literal):
    from dynval.paper.sixr2t import sixr2t_samples

    phi = np.stack([np.array([0.6, 2.6]), np.array([0.0, 2.0])], axis=1)  # phi1 = 149 deg: L3 = 4.8 m > 3.2 m
    with pytest.raises(TrajectoryError, match="joint_L3 leaves its travel at k = 1"):
        sixr2t_samples(literal, base=_base(phi))


def test_a_closure_that_cannot_be_met_is_a_named_error(literal):
    # a second loop between link 1 and link 2 only: the dependent coordinates cannot close it
    doc = {"closures": [{"name": "pin_D", "type": "planar-pin", "frame1": "D", "frame2": "rod3_tip"},
                        {"name": "impossible", "type": "planar-pin", "frame1": "D", "frame2": "F"}]}
    loop = ClosedLoop(literal.model, parse_closures(doc, literal.model))
    q = np.array(literal.model.lowerPositionLimit + literal.model.upperPositionLimit) / 2
    with pytest.raises(ClosureError, match="impossible") as info:
        loop.solve_positions(q, ["joint_A", "joint_B"], k=3)
    assert info.value.k == 3


# --- constrained dynamics -------------------------------------------------------------------------------

@pytest.mark.parametrize("sampling", ["paper-fd", "exact"])
@pytest.mark.parametrize("cg", [1, 0])
def test_constraint_inverse_dynamics_equals_virtual_work(sixr2t_robot, geometry, sampling, cg):
    robot = sixr2t_robot
    from dynval.paper.sixr2t import sixr2t_samples
    from dynval.references.constraint import inverse_dynamics

    s = sixr2t_samples(robot, sampling=sampling)
    settings = PAPER.settings(cg=cg)
    out = inverse_dynamics(robot, s, settings=settings)
    vw = virtual_work_forces(robot.model_label, geometry, s.phi[:, :2], s.omega[:, :2], s.eps[:, :2],
                              gy=-PAPER.g * cg, rt=PAPER.rt)
    away = out["defined"] & (s.k != PAPER.k_corner)
    assert away.sum() >= 100
    assert np.max(np.abs(out["F"][away] - vw[away])) <= 1e-8
    # the accelerations the KKT system solves for are the closure's
    assert np.max(np.abs(out["qdd"][away] - s.a[away])) <= 1e-9
    if sampling == "exact":
        assert not out["defined"][PAPER.k_corner]  # the impulse: no force there


def test_paper_fd_corner_and_startup_spikes_are_the_inputs(literal, samples_literal, geometry):
    """On the backward differences the forces spike at k = 1 and k = 51 (not at 50): virtual work agrees there too."""
    from dynval.references.constraint import inverse_dynamics

    s = samples_literal["paper-fd"]
    f = inverse_dynamics(literal, s, settings=PAPER.settings())["F"]
    vw = virtual_work_forces("literal", geometry, s.phi[:, :2], s.omega[:, :2], s.eps[:, :2], gy=-PAPER.g, rt=PAPER.rt)
    for k in (1, PAPER.k_corner, PAPER.k_corner + 1):
        np.testing.assert_allclose(f[k], vw[k], atol=1e-8)
    smooth = np.median(np.abs(np.diff(f[2:50], axis=0)), axis=0)
    jump = np.abs(f[PAPER.k_corner + 1] - f[PAPER.k_corner])
    assert np.all(jump > 50 * smooth) and np.max(jump) > 1000.0  # thousands of newtons
    assert np.max(np.abs(f[1] - f[2])) > 1000.0


@pytest.fixture(scope="module")
def replay(literal, samples_literal):
    from dynval.references.constraint import replay_for

    return replay_for(literal, samples_literal["exact"], settings=PAPER.settings())  # the study's, cached


def test_forward_replay_follows_the_path(literal, samples_literal, replay, geometry):
    assert replay.success
    assert replay.max_closure_drift <= 1e-6
    s = samples_literal["exact"]
    c = evaluate(geometry["C"], s.phi[:, :2])[0]  # the path of C from the closed form
    np.testing.assert_allclose(c, np.stack([s.case["xc"], s.case["yc"]], axis=1), atol=1e-12)
    assert np.max(np.linalg.norm(replay.c - c, axis=1)) <= 1e-6
    assert replay.baumgarte.kp > 0 and replay.baumgarte.kd > 0


def test_forward_dynamics_without_drive_falls_as_gravity_says(literal):
    """One constraintDynamics call with no actuator force: the closed loop's power balance dT/dt = P(gravity)."""
    from dynval.paper.sixr2t import INDEPENDENT, SixR2T
    from dynval.robots import with_gravity

    model = with_gravity(literal.model, np.array([0.0, -9.81, 0.0]))
    loop = ClosedLoop(model, literal.closures)
    arm = SixR2T.from_robot(literal)
    q0 = np.array(model.lowerPositionLimit + model.upperPositionLimit) / 2
    q0[model.joints[model.getJointId("joint_A")].idx_q] = 0.7
    q0[model.joints[model.getJointId("joint_B")].idx_q] = -0.5
    q = arm.loop.solve_positions(q0, INDEPENDENT)
    v = loop.complete_velocities(q, np.array([0.3, -0.2, 0, 0, 0, 0]), INDEPENDENT)
    a = loop.forward_dynamics(q, v, np.zeros(model.nv))
    import pinocchio as pin

    data = model.createData()
    mass = pin.crba(model, data, q)
    # dT/dt = v^T (M a + 1/2 Mdot v) = v^T (M a + C v) (skew symmetry of Mdot - 2C); the closure forces do no
    # work (Jc v = 0), so dT/dt is the power of gravity, -v^T g(q)
    coriolis = pin.computeCoriolisMatrix(model, data, q, v)
    dtdt = v @ (mass @ a + coriolis @ v)
    gravity = pin.computeGeneralizedGravity(model, data, q)
    assert dtdt == pytest.approx(-v @ gravity, rel=1e-8, abs=1e-8)
    assert np.max(np.abs(loop.jacobian(q) @ a + loop.drift(q, v))) <= 1e-8


# --- Method 1 with four elements and with six bodies -------------------------------------------------------

def _two_t_closed_form(model_label: str, geometry_model, phi, omega):
    """2T of the six bodies and the actuators' sliding terms mu*dL^2 (J), from the closed form."""
    two_t = np.zeros(len(phi))
    for name, (mass, _, izz) in BODIES.items():
        _, vel, _, _ = rates(geometry_model[name + ":com"], phi, omega, omega * 0)
        _, rate, _, _ = rates(geometry_model[name + ":angle"], phi, omega, omega * 0)
        two_t += mass * np.sum(vel**2, axis=1) + izz[model_label] * rate[:, 0] ** 2
    mu3 = BODIES["cylinder3"][0] * BODIES["rod3"][0] / (BODIES["cylinder3"][0] + BODIES["rod3"][0])
    mu4 = BODIES["cylinder4"][0] * BODIES["rod4"][0] / (BODIES["cylinder4"][0] + BODIES["rod4"][0])
    dl3 = rates(geometry_model["L3"], phi, omega, omega * 0)[1][:, 0]
    dl4 = rates(geometry_model["L4"], phi, omega, omega * 0)[1][:, 0]
    return two_t, mu3 * dl3**2 + mu4 * dl4**2


@pytest.fixture(scope="module")
def method_series(literal, samples_literal):
    from dynval.paper.method1_6r2t import run_four, run_six

    s = samples_literal["paper-fd"]
    out = {}
    for variant in ("inst-midrange-inst", "med-midrange-inst"):
        for source, run in (("method1-4", run_four), ("method1-6", run_six)):
            out[(source, variant)] = {x.quantity: x for x in run(literal, s, variant=variant, settings=PAPER.settings())}
    return out


def test_six_bodies_carry_the_exact_energy_and_four_elements_miss_the_sliding(samples_literal, geometry,
                                                                            method_series):
    s = samples_literal["paper-fd"]
    two_t, sliding = _two_t_closed_form("literal", geometry, s.phi[:, :2], s.omega[:, :2])
    six = method_series[("method1-6", "inst-midrange-inst")]
    four = method_series[("method1-4", "inst-midrange-inst")]
    np.testing.assert_allclose(2 * six["T"].values, two_t, rtol=1e-11, atol=1e-9)
    np.testing.assert_allclose(2 * four["T"].values, two_t - sliding, rtol=1e-11, atol=1e-9)
    assert np.max(sliding) > 0  # the four-element model really loses something
    # DEN = inst: J* = 2T/omega_i^2 with the element speeds (absolute, theta3 = G->D, theta4 = E->F)
    speeds = [s.omega[:, 0], s.omega[:, 1], rates(geometry["theta3"], s.phi[:, :2], s.omega[:, :2], s.omega[:, :2] * 0)[1][:, 0],
             rates(geometry["theta4"], s.phi[:, :2], s.omega[:, :2], s.omega[:, :2] * 0)[1][:, 0]]
    for i, w in enumerate(speeds):
        j6 = six[f"Jred{i + 1}"]
        ok = j6.defined
        assert not ok[0] and ok[1:].all()  # k = 0: every speed is zero on the backward differences
        np.testing.assert_allclose(j6.values[ok], two_t[ok] / w[ok] ** 2, rtol=1e-10)
        np.testing.assert_allclose(four[f"Jred{i + 1}"].values[ok], (two_t - sliding)[ok] / w[ok] ** 2, rtol=1e-10)


def test_appendix_reading_on_four_elements_uses_the_variable_own_inertia(samples_literal, method_series):
    """DEN = med: J*_i = JS_i + (2T - JS_i*omega_i^2)/med(omega_i)^2; at k = 0 (all speeds zero) J*_i = JS_i."""
    four = method_series[("method1-4", "med-midrange-inst")]
    six = method_series[("method1-6", "med-midrange-inst")]
    s = samples_literal["paper-fd"]
    length = s.case["L"][0]  # L3, L4 at k = 0
    for i, ln in ((2, length[0]), (3, length[1])):
        c_m, c_x, c_j = BODIES["cylinder3"]
        r_m, r_x, r_j = BODIES["rod3"]
        x_rod = ln + r_x  # the rod's centre, from the actuator's base
        com = (c_m * c_x + r_m * x_rod) / (c_m + r_m)
        js = c_j["literal"] + r_j["literal"] + c_m * (c_x - com) ** 2 + r_m * (x_rod - com) ** 2
        assert four[f"Jred{i + 1}"].values[0] == pytest.approx(js, rel=1e-12)
        assert six[f"Jred{i + 1}"].values[0] == pytest.approx(c_j["literal"] + r_j["literal"], rel=1e-12)


def test_premise_moves_with_constant_energy_on_the_6r2t_arm(literal, samples_literal, geometry):
    from dynval.paper.premise_6r2t import run

    s = samples_literal["exact"]
    series = {x.quantity: x for x in run(literal, s, settings=PAPER.settings())}
    assert series["T"].applies_to == ("method1-4", "method1-6")
    t_const = series["T"].values[0]
    omega = np.stack([series["omega1"].values, series["omega2"].values], axis=1)
    two_t, _ = _two_t_closed_form("literal", geometry, s.phi[:, :2], omega)
    np.testing.assert_allclose(0.5 * two_t, t_const, rtol=1e-10)
    th3 = rates(geometry["theta3"], s.phi[:, :2], omega, omega * 0)[1][:, 0]
    np.testing.assert_allclose(series["omega3"].values, th3, rtol=1e-10, atol=1e-12)
    # the traverse takes the plan's time: integral ds / sdot over the path of C equals t_N - t_0
    speed = np.linalg.norm(rates(geometry["C"], s.phi[:, :2], omega, omega * 0)[1], axis=1)  # |dC/dt|, m/s
    arc = 0.05  # each sample interval of the paper's path is 0.05 m long
    assert np.sum(arc / (0.5 * (speed[1:] + speed[:-1]))) == pytest.approx(2.0, rel=2e-3)


# --- the report -------------------------------------------------------------------------------------------

def test_6r2t_study_rows_and_report_sentences(study):
    rows = study.rows
    sources = {r.source for r in rows}
    assert {"method1-4", "method1-6"} <= sources
    six_crba = [r for r in rows if r.source == "method1-6" and r.reference == "crba" and r.sampling == "paper-fd"
                and r.variant.startswith("inst-") and r.quantity.startswith("Jred")]
    assert six_crba and all(r.verdict_where_defined == "pass" for r in six_crba)
    four_crba = [r for r in rows if r.source == "method1-4" and r.reference == "crba" and r.sampling == "paper-fd"
                 and r.variant.startswith("inst-") and r.quantity.startswith("Jred")]
    assert four_crba and all(r.verdict_where_defined == "fail" for r in four_crba)
    drift = [r for r in rows if r.reference == "constraint" and r.quantity in ("xC", "yC")]
    assert len(drift) == 2 and all(r.max_abs_error <= 1e-6 for r in drift)
    assert any(r.reference == "premise" and r.source == "method1-4" for r in rows)
    # the second derivation: Pinocchio's KKT forces against the Lagrangian with closure multipliers, both samplings
    second = [r for r in rows if r.source == "constraint" and r.reference == "lagrange"]
    assert {(r.quantity, r.sampling) for r in second} == {(q, s) for q in ("F3", "F4") for s in ("paper-fd", "exact")}
    assert all((r.verdict_where_defined or r.verdict) == "pass" and r.max_abs_error <= 1e-6 for r in second)
    assert study.meta.blocks["sixr2t"]["lagrange"]["F_max_rel"] <= 1e-12
    text = " ".join(study.meta.conventions)
    assert "reconstruction" in text and "k = 51" in text and "impulse" in text
    numbers = study.meta.blocks["sixr2t"]
    assert numbers["replay"]["max_closure_drift_m"] <= 1e-6
    assert 0 < numbers["four_vs_six"]["two_t_deficit_max_rel"] < 0.05
    mu = numbers["transmission_deg"]
    assert 0 < mu["mu3"][0] < mu["mu3"][1] < 180 and 0 < mu["mu4"][0] < mu["mu4"][1] < 180
    f = {q: [x for x in study.series if x.quantity == q and x.source == "constraint" and x.sampling == "paper-fd"][0]
         for q in ("F3", "F4")}
    assert f["F3"].defined.all() and f["F4"].defined.all()  # the spikes are shown, not hidden


def test_the_second_derivation_finding_says_when_its_rows_fail(study):
    """The summary line follows the rows' verdicts: a constraint-vs-lagrange row made to fail turns it into
    a disagreement with that row's error."""
    import dataclasses

    from dynval.paper.study_6r2t import findings, summary_findings

    rows = list(study.rows)
    i = next(i for i, r in enumerate(rows) if r.source == "constraint" and r.reference == "lagrange")
    rows[i] = dataclasses.replace(rows[i], max_abs_error=5.0, verdict="fail", verdict_where_defined="fail")
    broken = dataclasses.replace(study, rows=tuple(rows))
    lines, numbers = findings(broken)
    assert numbers["lagrange"]["agree"] is False and numbers["lagrange"]["F_max_abs_N"] == 5.0
    line = next(x for x in summary_findings(broken, numbers) if x.startswith("Second derivation"))
    assert "DIFFER" in line and "5 N" in line
    good = next(x for x in summary_findings(study, study.meta.blocks["sixr2t"]) if x.startswith("Second derivation"))
    assert "within" in good and "DIFFER" not in good
