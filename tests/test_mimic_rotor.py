"""A rotor (reflected) inertia on a ``<mimic>`` follower (tests/data/quirks/mimic_rotor.urdf): the follower's
rotor turns ``multiplier`` times as fast as its leader, so by virtual work it adds multiplier^2 times its
reflected inertia to the leader's entry of M, on top of the leader's own rotor (it once overwrote it).

The expected values are the planar 2R arm's closed form written out here (the numbers in the file's comment),
coupled by hand: q2 = K q1 + C0, qd2 = K qd1; kinetic energy T = 1/2 qd^T M_2R qd + 1/2 I1 qd1^2 + 1/2 I2 qd2^2,
the one coordinate's M = d^2 T / d qd1^2 and tau by virtual work, tau = tau1 + K tau2 (tau_i of the 2R arm
with its rotors). MuJoCo, which loads the file as it is (armature on each of its own joints, the mimic an
equality), is a second engine where it is installed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dynval.cli import main
from dynval.references import lagrange
from dynval.robots import load_robot, rotor_armature, with_gravity
from dynval.settings import Settings

FILE = Path(__file__).parent / "data" / "quirks" / "mimic_rotor.urdf"
K, C0 = -0.5, 0.2  # elbow = K * shoulder + C0
ROTOR_SHOULDER, ROTOR_ELBOW = 2e-4 * 100.0**2, 5e-5 * 80.0**2  # rotor_inertia * gear_ratio^2, kg*m^2
NO_GRAVITY = (0.0, 0.0, -9.81)  # along the joint axes: no torque


def by_hand(q1: np.ndarray, qd1: np.ndarray, qdd1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """tau (N,) N*m, M (N,) kg*m^2 and T (N,) J of the one coordinate, from the 2R arm with both rotors."""
    m1, lc1, i1, l1, m2, lc2, i2 = 2.0, 0.5, 0.2, 1.0, 1.0, 0.4, 0.05
    q2, qd2, qdd2 = K * q1 + C0, K * qd1, K * qdd1
    c2, s2 = np.cos(q2), np.sin(q2)
    m11 = i1 + i2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + ROTOR_SHOULDER
    m12 = i2 + m2 * (lc2**2 + l1 * lc2 * c2)
    m22 = i2 + m2 * lc2**2 + ROTOR_ELBOW
    h = m2 * l1 * lc2 * s2
    tau1 = m11 * qdd1 + m12 * qdd2 - h * (2 * qd1 * qd2 + qd2**2)
    tau2 = m12 * qdd1 + m22 * qdd2 + h * qd1**2
    energy = 0.5 * (m11 * qd1**2 + 2 * m12 * qd1 * qd2 + m22 * qd2**2)
    return tau1 + K * tau2, m11 + 2 * K * m12 + K * K * m22, energy


@pytest.fixture(scope="module")
def robot():
    return load_robot(FILE)


@pytest.fixture(scope="module")
def motion():
    rng = np.random.default_rng(11)
    return rng.uniform(-2.5, 2.5, (6, 1)), rng.normal(size=(6, 1)), rng.normal(size=(6, 1))


def test_a_followers_rotor_adds_multiplier_squared_to_its_leader(robot, motion):
    import pinocchio as pin  # start-up time, as in dynval.robots

    assert robot.nv == 1 and [m.follower for m in robot.mimics] == ["elbow"]
    assert [(r.joint, r.reflected) for r in robot.rotors] == [("shoulder", pytest.approx(ROTOR_SHOULDER)),
                                                              ("elbow", pytest.approx(ROTOR_ELBOW))]
    assert robot.model.armature == pytest.approx([ROTOR_SHOULDER + K * K * ROTOR_ELBOW], rel=1e-15)  # 2.08, not 0.32
    q, v, a = motion
    tau_want, m_want, t_want = by_hand(q[:, 0], v[:, 0], a[:, 0])
    model = with_gravity(robot.model, np.array(NO_GRAVITY))
    data = model.createData()
    tau = np.array([pin.rnea(model, data, qi, vi, ai)[0] for qi, vi, ai in zip(q, v, a)])
    mass = np.array([pin.crba(model, data, qi)[0, 0] for qi in q])
    assert tau == pytest.approx(tau_want, rel=1e-12, abs=1e-12) and mass == pytest.approx(m_want, rel=1e-12)
    tau_l, terms = lagrange.inverse_dynamics(robot, q, v, a, settings=Settings(gravity=NO_GRAVITY))
    assert tau_l[:, 0] == pytest.approx(tau_want, rel=1e-12, abs=1e-12)
    assert terms["M"][:, 0, 0] == pytest.approx(m_want, rel=1e-12)
    assert terms["T"] == pytest.approx(t_want, rel=1e-12, abs=1e-12)
    note = [n for n in robot.description_notes() if n.startswith("rotor: elbow")]
    assert note and "adds -0.5^2 x 0.32 = 0.08 to shoulder's diagonal entry of M" in note[0]


def test_mujoco_gives_the_same_mass_matrix_and_torque(robot, motion):
    pytest.importorskip("mujoco")
    from dynval.references import mujoco as mj  # optional extra

    q, v, a = motion
    tau_want, m_want, _ = by_hand(q[:, 0], v[:, 0], a[:, 0])
    out = mj.evaluate(robot, q, v, a, settings=Settings(gravity=NO_GRAVITY))
    assert out["M"][:, 0, 0] == pytest.approx(m_want, rel=1e-12)
    assert out["tau"][:, 0] == pytest.approx(tau_want, rel=1e-12, abs=1e-12)


def test_rotors_on_joints_of_their_own_stay_on_their_own_entries(robot):
    """Without the coupling (the elbow a coordinate of its own) each rotor is its joint's diagonal entry."""
    from dynval.robots import tree_model

    tree = tree_model(robot)  # mimic=False: the elbow a joint of its own
    assert tree.nv == 2
    assert rotor_armature(tree, robot.rotors, robot.summary.mimics) == pytest.approx([ROTOR_SHOULDER, ROTOR_ELBOW])
    assert rotor_armature(robot.model, robot.rotors[1:], robot.mimics) == pytest.approx([K * K * ROTOR_ELBOW])


def test_compare_finds_every_engine_agreeing(tmp_path, capsys):
    spec = tmp_path / "m.json"
    spec.write_text('{"kind": "quintic", "name": "m", "duration": 1.0, "samples": 9, '
                    '"start": {"shoulder": -0.5}, "goal": {"shoulder": 1.0}}')
    code = main(["compare", str(FILE), "--trajectory", str(spec), "--out", str(tmp_path / "out"), "--no-figures",
                 "--gravity", "0,-9.81,0"])
    assert code == 0, capsys.readouterr().out
    assert "Engines agree" in capsys.readouterr().out


def test_check_urdf_says_where_a_followers_rotor_goes():
    """check-urdf listed the leader's own rotor only (2) and no rotor on the follower, while M's diagonal entry
    holds 2 + (-0.5)^2 x 0.32 = 2.08: both are said now."""
    from dynval.robots import load_robot
    from dynval.urdf_checks import summary_lines

    lines = summary_lines(load_robot(str(Path(__file__).parent / "data" / "quirks" / "mimic_rotor.urdf")))
    (shoulder,) = [line for line in lines if line.strip().startswith("shoulder:")]
    (elbow,) = [line for line in lines if line.strip().startswith("elbow:")]
    assert "rotor inertia 2 (2.08 on its diagonal entry of M" in shoulder
    assert "rotor inertia 0.32 (on shoulder's diagonal entry of M as -0.5^2 x 0.32)" in elbow
