"""The shooting replay (`aba-shooting`): every sample interval integrated from the exact motion, all shots
stepping together.

Independent values here: the closed form of a harmonic oscillator (the Runge-Kutta scheme's accuracy and
its 5th order), scipy's DOP853 at tight tolerances run shot by shot on bare Pinocchio calls (a second
integrator), and an open-loop unstable arm (the double pendulum swinging up near its upright position)
on which the open-loop replay diverges while every shot stays on the motion.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from dynval.metrics import Tolerance, compare_all
from dynval.references import aba
from dynval.robots import load_robot, with_gravity
from dynval.settings import Settings
from dynval.trajectories.spec import build_trajectory

SETTINGS = Settings()  # gravity (0, 0, -9.81), no load
#: A reach of the UR5 (example-robot-data), rad.
UR5_START = {"shoulder_pan_joint": 0.0, "shoulder_lift_joint": -1.2, "elbow_joint": 1.0, "wrist_1_joint": -0.5,
             "wrist_2_joint": 0.3, "wrist_3_joint": 0.0}
UR5_GOAL = {"shoulder_pan_joint": 1.1, "shoulder_lift_joint": -0.6, "elbow_joint": 1.6, "wrist_1_joint": 0.2,
            "wrist_2_joint": -0.4, "wrist_3_joint": 0.8}


def test_shoot_is_fifth_order_on_a_harmonic_oscillator():
    """q'' = -w^2 q: q(t) = q0 cos(wt) + v0/w sin(wt); 3 shots of different lengths and starts at once."""
    w = np.array([[2.0, 5.0]])
    t0 = np.array([0.0, 0.3, 1.0])
    h = np.array([0.04, 0.02, 0.01])
    q0 = np.array([[1.0, -0.5], [0.2, 0.3], [-1.0, 2.0]])
    v0 = np.array([[0.0, 1.0], [-2.0, 0.5], [0.7, -0.1]])
    exact_q = q0 * np.cos(w * h[:, None]) + v0 / w * np.sin(w * h[:, None])
    exact_v = -q0 * w * np.sin(w * h[:, None]) + v0 * np.cos(w * h[:, None])
    errors = []
    for steps in (1, 2, 4):
        q, v = aba.shoot(lambda t, q, v: -(w**2) * q, t0, h, q0, v0, steps)
        errors.append(max(np.max(np.abs(q - exact_q)), np.max(np.abs(v - exact_v))))
    assert errors[0] < 1e-7
    # a 5th-order formula: one step's error ~ h^6, n steps' ~ n h^6: halving the step divides it by up to
    # 32 (19 and 27 here, on the way to 32), a 4th-order one by 16 at most
    for coarse, fine in zip(errors, errors[1:]):
        assert 17 < coarse / fine < 40


def test_shoot_uses_each_shots_own_time():
    """q'' = t (a time-dependent force): q(t0 + h) = q0 + v0 h + (t0 h^2 / 2 + h^3 / 6), exact for RK5."""
    t0 = np.array([0.0, 2.0, -1.0])
    h = np.array([0.5, 0.25, 1.0])
    q0 = np.zeros((3, 1))
    v0 = np.ones((3, 1))
    q, v = aba.shoot(lambda t, q, v: t[:, None] * np.ones_like(q), t0, h, q0, v0, 1)
    np.testing.assert_allclose(q[:, 0], h + t0 * h**2 / 2 + h**3 / 6, rtol=0, atol=1e-14)
    np.testing.assert_allclose(v[:, 0], 1 + t0 * h + h**2 / 2, rtol=0, atol=1e-14)


@pytest.fixture(scope="module")
def ur5_shots():
    robot = load_robot("ur5")
    spec = {"kind": "quintic", "name": "ur5-reach", "duration": 1.5, "samples": 16, "start": UR5_START,
            "goal": UR5_GOAL}
    samples = build_trajectory(robot, spec)["exact"]
    return robot, samples, aba.shooting(robot, samples, settings=SETTINGS)


def test_shots_agree_with_dop853_shot_by_shot(ur5_shots):
    """Each shot redone with scipy's DOP853 (rtol 1e-13) on bare pin.rnea / pin.aba of the quintic."""
    robot, samples, (own, again, steps) = ur5_shots
    model = with_gravity(robot.model, np.array([0.0, 0.0, -9.81]))
    data = model.createData()
    motion = samples.motion
    nv = model.nv

    def rhs(t, y):
        qr, vr, ar = motion.state(t, 0)
        tau = pin.rnea(model, data, qr, vr, ar)
        return np.concatenate([y[nv:], pin.aba(model, data, y[:nv], y[nv:], tau)])

    t = samples.t
    for k in (1, 7, 15):
        q0, v0, _ = motion.state(t[k - 1], 0)
        sol = solve_ivp(rhs, (t[k - 1], t[k]), np.concatenate([q0, v0]), method="DOP853", rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(own.q[k], sol.y[:nv, -1], rtol=0, atol=1e-11)
        np.testing.assert_allclose(own.v[k], sol.y[nv:, -1], rtol=0, atol=1e-10)
        # eps_k: ABA at the shot's end state under the motion's torque at t_k
        qr, vr, ar = motion.state(t[k], 0)
        want_a = pin.aba(model, data, own.q[k], own.v[k], pin.rnea(model, data, qr, vr, ar))
        np.testing.assert_allclose(own.a[k], want_a, rtol=0, atol=1e-9)
    assert own.defined.all() and again.defined.all()
    np.testing.assert_array_equal(own.q[0], samples.q[0])  # the first sample is the exact start state
    # the doubling loop (1, 2, 4, ... steps per shot) stopped before its cap
    assert steps in {2 ** i for i in range(7)} and steps <= aba.SHOOTING_MAX_STEPS


def test_rows_pass_with_the_estimated_bar(ur5_shots):
    robot, samples, _ = ur5_shots
    out = aba.run(robot, samples, settings=SETTINGS, scenario="shooting")
    own = [s for s in out if s.source == "aba-shooting"]
    targets = [s for s in out if s.source == "plan"]
    assert {s.quantity for s in own} == {s.quantity for s in targets}
    rows = compare_all(targets, own, Tolerance())
    assert rows and all(r.verdict == "pass" for r in rows), [(r.quantity, r.verdict) for r in rows]
    assert all("Dormand-Prince" in s.row_note for s in targets)


def test_unstable_arm_shots_hold_while_the_open_loop_replay_diverges():
    """example-robot-data's double pendulum, whose centres of mass sit above its joints at q = 0 (an
    inverted pendulum), leaning over 3 s from upright to q = (0.3, -0.2) rad: open loop it falls away
    from the motion (tens of rad/s); every one-interval shot stays on it."""
    robot = load_robot("double_pendulum")
    names = robot.joint_names
    spec = {"kind": "quintic", "name": "lean", "duration": 3.0, "samples": 31,
            "start": dict(zip(names, (0.0, 0.0))), "goal": dict(zip(names, (0.3, -0.2)))}
    samples = build_trajectory(robot, spec)["exact"]
    shots = aba.run(robot, samples, settings=SETTINGS, scenario="shooting")
    rows = compare_all([s for s in shots if s.source == "plan"], [s for s in shots if s.source == "aba-shooting"],
                       Tolerance())
    assert rows and all(r.verdict == "pass" for r in rows)
    replay = aba.simulate(robot, samples, settings=SETTINGS, scenario="replay")
    drift = np.max(np.abs(replay.v[replay.defined] - samples.v[replay.defined]))
    assert drift > 1.0
