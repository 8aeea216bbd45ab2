"""The Lagrangian of the closed-loop 6R2T arm (the ``lagrange`` reference with closure multipliers).

Independent values: the arm's closed form and the principle of virtual work (tests/closed_form_6r2t.py,
no Pinocchio, no dynval code); Pinocchio's constrained dynamics (the ``constraint`` reference: a KKT
system from crba, nonLinearEffects and Pinocchio's closure Jacobians) and its closure forces; the
power balance of the tree from Pinocchio's RNEA (the closure forces do no work on an admissible
motion). A perturbed inertia given to the Lagrangian alone must fail the comparison.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from closed_form_6r2t import closed_form, rates, virtual_work_forces
from inputs import random_2r_base
from urdf_edits import perturbed
from dynval.paper.case import PAPER
from dynval.robots import load_robot

@pytest.fixture
def robot(sixr2t_robot):
    return sixr2t_robot


@pytest.fixture(scope="module")
def geometry():
    return closed_form("literal")


def _samples(robot, sampling):
    from dynval.paper.sixr2t import sixr2t_samples

    return sixr2t_samples(robot, sampling=sampling)


def _solve(robot, samples, settings):
    from dynval.references.lagrange.loops import loop_lagrangian

    return loop_lagrangian(robot, samples).solve(samples, settings=settings)


@pytest.mark.parametrize("sampling", ["paper-fd", "exact"])
@pytest.mark.parametrize("cg", [1, 0])
def test_actuator_forces_equal_virtual_work(robot, geometry, sampling, cg):
    s = _samples(robot, sampling)
    sol = _solve(robot, s, PAPER.settings(cg=cg))
    vw = virtual_work_forces(robot.model_label, geometry, s.phi[:, :2], s.omega[:, :2], s.eps[:, :2],
                             gy=-PAPER.g * cg, rt=PAPER.rt)
    ok = sol["defined"]
    assert ok.sum() >= 100 and (sampling == "paper-fd") == ok.all()  # exact: the corner impulse is undefined
    scale = np.max(np.abs(vw[ok]))
    assert np.max(np.abs(sol["F"][ok] - vw[ok])) <= 1e-9 * scale
    # its own velocity and acceleration completion against the closed form's actuator rates
    names = robot.joint_names
    for joint, expr in (("joint_L3", "L3"), ("joint_L4", "L4")):
        iv = names.index(joint)
        _, vel, acc, _ = rates(geometry[expr], s.phi[:, :2], s.omega[:, :2], s.eps[:, :2])
        np.testing.assert_allclose(sol["v"][:, iv], vel[:, 0], atol=1e-12)
        np.testing.assert_allclose(sol["a"][ok, iv], acc[ok, 0], atol=1e-9)


def test_agrees_with_pinocchio_constraint_dynamics_on_random_states(robot):
    """F to round-off, and the closure forces: Pinocchio's lambda (frame1's axes) turned into the world."""
    import pinocchio as pin

    from dynval.paper.sixr2t import sixr2t_samples
    from dynval.references.constraint import inverse_dynamics

    s = sixr2t_samples(robot, base=random_2r_base(40, seed=3))
    settings = PAPER.settings(cg=1)
    sol = _solve(robot, s, settings)
    ref = inverse_dynamics(robot, s, settings=settings)
    scale = np.max(np.abs(ref["F"]))
    assert scale > 100.0
    assert np.max(np.abs(sol["F"] - ref["F"])) <= 1e-9 * scale
    model, data = robot.model, robot.model.createData()
    world = np.zeros((s.n, len(robot.closures), 3))
    for i, q in enumerate(s.q):
        pin.framesForwardKinematics(model, data, q)
        row = 0
        for j, c in enumerate(robot.closures):
            rot = data.oMf[model.getFrameId(c.frame1)].rotation
            world[i, j] = rot @ (c.rows.T @ ref["lam"][i, row:row + c.size])
            row += c.size
    np.testing.assert_allclose(sol["pin_force"], world, atol=1e-9 * np.max(np.abs(world)))
    assert np.max(np.abs(world)) > 100.0  # the pins carry real loads


def test_closure_forces_do_no_work(robot):
    """Power balance with Pinocchio's RNEA of the tree: F3*dL3 + F4*dL4 = tau_tree . v - f_load . v_C."""
    import pinocchio as pin

    from dynval.robots import with_gravity

    s = _samples(robot, "exact")
    settings = PAPER.settings(cg=1)
    sol = _solve(robot, s, settings)
    model = with_gravity(robot.model, settings.gravity_vector)
    data = model.createData()
    frame = model.getFrameId(settings.load.frame)
    ok = sol["defined"]
    lhs, rhs = [], []
    act = [robot.joint_names.index(j) for j in ("joint_L3", "joint_L4")]
    for i in np.flatnonzero(ok):
        q, v, a = s.q[i], s.v[i], s.a[i]
        tau = pin.rnea(model, data, q, v, a)
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        v_c = pin.getFrameVelocity(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
        lhs.append(sol["F"][i] @ sol["v"][i, act])
        rhs.append(tau @ v - np.asarray(settings.load_force) @ v_c)
    lhs, rhs = np.array(lhs), np.array(rhs)
    assert np.max(np.abs(rhs)) > 1000.0  # watts: the actuators do real work
    np.testing.assert_allclose(lhs, rhs, atol=1e-9 * np.max(np.abs(rhs)))


def test_newton_closes_a_displaced_pose_by_itself(robot):
    """The dependent coordinates are its own: moved off the closure, they come back."""
    s = _samples(robot, "exact")
    settings = PAPER.settings(cg=1)
    good = _solve(robot, s, settings)
    q = s.q.copy()
    for joint in ("joint_G", "joint_L3", "joint_E", "joint_L4"):
        q[:, robot.model.joints[robot.model.getJointId(joint)].idx_q] += 2e-3
    moved = _solve(robot, dataclasses.replace(s, q=q), settings)
    np.testing.assert_allclose(moved["q"], s.q, atol=1e-10)
    ok = good["defined"]
    np.testing.assert_allclose(moved["F"][ok], good["F"][ok], atol=1e-7)


def test_dead_points_and_unclosable_loops_are_undefined_at_their_samples(robot):
    """A singular system is undefined at its samples (with the reason and the k), the others unaffected."""
    from dynval.closures import parse_closures
    from dynval.paper.sixr2t import INDEPENDENT, SixR2T
    from dynval.references.lagrange import loops as lagrange_loops

    arm = SixR2T.from_robot(robot)
    m = robot.model
    good = _samples(robot, "exact")
    q = good.q.copy()
    dead = np.array(m.lowerPositionLimit + m.upperPositionLimit) / 2
    dead[m.joints[m.getJointId("joint_A")].idx_q] = 0.5
    dead[m.joints[m.getJointId("joint_B")].idx_q] = 0.0  # elbow straight: actuator 4 lined up with link 2
    q[7] = arm.loop.solve_positions(dead, INDEPENDENT)
    s = dataclasses.replace(good, q=q)
    sol = _solve(robot, s, PAPER.settings())
    assert not sol["defined"][7] and "dead point" in sol["why"] and "(k = 7)" in sol["why"]
    assert sol["defined_T"][7]  # the velocities still exist there
    ref = _solve(robot, good, PAPER.settings())
    others = good.a_defined.copy()
    others[7] = False
    assert np.array_equal(sol["defined"], others)
    np.testing.assert_allclose(sol["F"][others], ref["F"][others], rtol=1e-12)
    series = lagrange_loops.run(robot, s, settings=PAPER.settings())
    f4 = next(x for x in series if x.quantity == "F4")
    assert not f4.defined[7] and "dead point" in f4.why_undefined and "impulse" in f4.why_undefined
    # a pin between link 1 and link 2 only: no dependent coordinate can close it (at no sample)
    doc = {"closures": [{"name": "pin_D", "type": "planar-pin", "frame1": "D", "frame2": "rod3_tip",
                         "actuated": ["joint_L3"]},
                        {"name": "impossible", "type": "planar-pin", "frame1": "D", "frame2": "F",
                         "actuated": ["joint_L4"]}]}
    odd = dataclasses.replace(robot, closures=tuple(parse_closures(doc, m)))
    sol = _solve(odd, good, PAPER.settings())
    assert not sol["defined"].any() and not sol["defined_T"].any()
    assert "the loop does not close there" in sol["why_T"] and "k = 0, 1, 2" in sol["why_T"]
    assert np.all(sol["residual"] > 1.0)  # |DF| is metres, not round-off


def test_a_wrong_parameter_on_one_side_fails_loudly(tmp_path):
    """Rod 3's mass 1 % larger in the Lagrangian's URDF only: F3 and T fail. F4 does not: link 2 with
    actuator 4 balances about B without rod 3 (moments about B of link 2's loads and RT only)."""
    from dynval.validate import compare_engines as crosscheck

    robot = load_robot("paper-6r2t")
    text = Path(robot.path).read_text(encoding="utf-8")
    start = text.index('<link name="rod3">')
    old = text[start:text.index("</link>", start)]
    assert old.count('<mass value="2"/>') == 1
    wrong = perturbed(robot, tmp_path, old, old.replace('<mass value="2"/>', '<mass value="2.02"/>'))
    study = crosscheck(wrong, "paper-path")
    failing = {(r.quantity, r.source) for r in study.rows if (r.verdict_where_defined or r.verdict) == "fail"}
    assert {("F3", "constraint"), ("T", "crba")} <= failing and ("F4", "constraint") not in failing
    forces = next(a for a in study.meta.agreement if a["quantities"] == "F")
    assert forces["max_rel_error"] > 1e-5  # 0.02 kg on a 5 kN scale; round-off is 1e-15


def test_compare_command_on_the_closed_loop(tmp_path, capsys):
    from dynval import cli

    out = tmp_path / "report"
    assert cli.main(["compare", "paper-6r2t", "--trajectory", "paper-path", "--out", str(out), "--no-figures"]) == 0
    printed = capsys.readouterr().out
    assert "constraint vs lagrange (F)" in printed
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    pairs = {(r["source"], r["reference"]) for r in rows}
    assert pairs == {("constraint", "lagrange"), ("crba", "lagrange"), ("nle", "lagrange")}
    forces = [r for r in rows if r["quantity"] in ("F3", "F4")]
    assert len(forces) == 2 and all(r["unit"] == "N" and r["coordinates"] == "joint" for r in forces)
    # the corner of the exact sampling: an impulse, reported as undefined with the sample
    assert all(r["verdict"] == "undefined" and r["verdict_where_defined"] == "pass" for r in forces)
    assert all(r["undefined_at"] == [PAPER.k_corner] for r in forces)
    assert all(r["note"].count("impulse") == 1 for r in forces)  # both sides' same reason, said once
    nv = load_robot("paper-6r2t").nv
    assert sum(r["quantity"].startswith("M_") for r in rows) == nv * (nv + 1) // 2


# --- any closed loop: a spatial 4-joint chain whose tip is pinned (a ball joint) to the ground ------------

CHAIN = (Path(__file__).parent / "data" / "pinned_chain.urdf.in").read_text(encoding="utf-8")
CLOSURES = """schema: dynval.closures/1
closures:
  - name: ball
    type: point
    frame1: {frame1}
    frame2: tip
    actuated: [j1]
"""


@pytest.fixture(scope="module", params=["anchor-revolute", "universe-continuous"])
def pinned_chain(request, tmp_path_factory):
    """The chain written so that the loop assembles at q0: its tip pinned to an anchor link placed where the
    tip is at q0, or (second case, j4 continuous) the whole chain shifted so that the tip is at q0 at the
    world origin, pinned to Pinocchio's ``universe`` frame."""
    import pinocchio as pin

    from dynval.robots import load_robot

    folder = tmp_path_factory.mktemp("pinned")
    tree = folder / "tree.urdf"
    tree.write_text(CHAIN.format(anchor="0 0 0", base="0 0 0.1", j4="revolute"))
    model = pin.buildModelFromUrdf(str(tree))
    data = model.createData()
    q0 = np.array([0.3, 1.5, 0.0, -1.2])  # j1 in 0.3..0.6 stays away from the loop's singular poses
    pin.framesForwardKinematics(model, data, q0)
    tip = np.array(data.oMf[model.getFrameId("tip")].translation)

    def xyz(v):
        return " ".join(repr(float(x)) for x in v)

    urdf = folder / "pinned_chain.urdf"
    if request.param == "anchor-revolute":
        urdf.write_text(CHAIN.format(anchor=xyz(tip), base="0 0 0.1", j4="revolute"))
        (folder / "pinned_chain.closures.yaml").write_text(CLOSURES.format(frame1="anchor"))
    else:
        urdf.write_text(CHAIN.format(anchor="0 0 0", base=xyz(np.array([0.0, 0.0, 0.1]) - tip), j4="continuous"))
        (folder / "pinned_chain.closures.yaml").write_text(CLOSURES.format(frame1="universe"))
    spec = folder / "swing.json"
    spec.write_text(json.dumps({"kind": "quintic", "name": "swing", "duration": 1.0, "samples": 21,
                                "start": {"j1": 0.3}, "goal": {"j1": 0.5}}))
    return load_robot(urdf), spec


def test_any_closed_loop_ball_joint_agrees_with_pinocchio_and_the_power_balance(pinned_chain):
    """A spatial loop with a point closure and a revolute drive: lagrange = constraint, and F*dq1 = tau_tree.v."""
    import pinocchio as pin

    from dynval.references import constraint
    from dynval.references.lagrange import loops as lagrange_loops
    from dynval.robots import with_gravity
    from dynval.settings import Settings
    from dynval.trajectories.spec import build_trajectory

    robot, spec = pinned_chain
    assert len(robot.closures) == 1 and robot.closures[0].size == 3
    settings = Settings(gravity=(0.0, 0.0, -9.81))
    for label, s in build_trajectory(robot, str(spec)).items():
        series = lagrange_loops.run(robot, s, settings=settings)
        assert [x.quantity for x in series] == ["tau1", "T"] and series[0].unit == "N*m"
        ref = constraint.inverse_dynamics(robot, s, settings=settings)
        sol = lagrange_loops.loop_lagrangian(robot, s).solve(s, settings=settings)
        scale = np.max(np.abs(ref["F"]))
        assert scale > 1.0 and sol["defined"].all()
        np.testing.assert_allclose(sol["F"], ref["F"], atol=1e-9 * scale)
        np.testing.assert_allclose(sol["v"], s.v, atol=1e-12)
        model = with_gravity(robot.model, settings.gravity_vector)
        data = model.createData()
        power = np.array([pin.rnea(model, data, q, v, a) @ v for q, v, a in zip(s.q, s.v, sol["a"])])
        np.testing.assert_allclose(sol["F"][:, 0] * s.v[:, 0], power, atol=1e-9 * scale)
