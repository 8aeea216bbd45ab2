"""Trajectory kinds against independent computations: a quintic's boundary conditions and its derivatives
(numpy's polynomial algebra, not the code's formulas), the Fourier series written out term by term here, a
CSV round trip against a known polynomial, the paper's names, joint mapping by name, continuous joints,
URDF limits and every named error of docs/trajectory-spec.md."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from dynval.errors import TrajectoryError
from dynval.robots import load_robot
from dynval.trajectories.common import JointLimitWarning
from dynval.trajectories.spec import build_trajectory, load_spec

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="module")
def branch():
    return load_robot(DATA / "branch_arm.urdf")


def q_of(robot, samples, name):
    """The column of q that Pinocchio uses for joint ``name`` (looked up in the model, not in dynval)."""
    model = robot.model
    return samples.q[:, model.joints[model.getJointId(name)].idx_q]


def v_index(robot, name):
    model = robot.model
    return model.joints[model.getJointId(name)].idx_v


# --- quintic -----------------------------------------------------------------------------------------

def quintic_spec(robot, *, duration=2.0, samples=41, start=None, goal=None, name="reach"):
    names = list(robot.joint_names)
    start = start or {n: 0.1 * i for i, n in enumerate(names)}
    goal = goal or {n: -0.3 + 0.25 * i for i, n in enumerate(names)}
    return {"kind": "quintic", "name": name, "duration": duration, "samples": samples, "start": start, "goal": goal}


def test_quintic_boundary_conditions_and_derivatives(ur5):
    spec = quintic_spec(ur5)
    out = build_trajectory(ur5, spec)
    assert sorted(out) == ["exact", "paper-fd"]
    ex = out["exact"]
    T = spec["duration"]
    # the unique quintic with q(0)=0, q(1)=1 and zero first and second derivatives at both ends,
    # found here by solving the 6 boundary conditions (not copied from the code)
    rows, rhs = [], []
    for s, d, value in ((0, 0, 0), (0, 1, 0), (0, 2, 0), (1, 0, 1), (1, 1, 0), (1, 2, 0)):
        rows.append([math.factorial(p) / math.factorial(p - d) * s ** (p - d) if p >= d else 0.0 for p in range(6)])
        rhs.append(value)
    shape = Polynomial(np.linalg.solve(np.array(rows, dtype=float), rhs))
    s = ex.t / T
    for name in ur5.joint_names:
        q0, q1 = spec["start"][name], spec["goal"][name]
        np.testing.assert_allclose(q_of(ur5, ex, name), q0 + (q1 - q0) * shape(s), atol=1e-12)
        i = v_index(ur5, name)
        np.testing.assert_allclose(ex.v[:, i], (q1 - q0) * shape.deriv(1)(s) / T, atol=1e-11)
        np.testing.assert_allclose(ex.a[:, i], (q1 - q0) * shape.deriv(2)(s) / T**2, atol=1e-10)
        assert q_of(ur5, ex, name)[0] == pytest.approx(q0, abs=1e-15)
        assert q_of(ur5, ex, name)[-1] == pytest.approx(q1, abs=1e-12)
    np.testing.assert_allclose(ex.v[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(ex.a[[0, -1]], 0.0, atol=1e-12)
    assert ex.t[0] == 0.0 and ex.t[-1] == pytest.approx(T) and ex.n == spec["samples"]
    assert ex.dt == pytest.approx(T / (spec["samples"] - 1))
    assert ex.coordinates == "joint" and ex.phi is None


def test_exact_sampling_carries_its_continuous_motion(branch):
    """``extra["motion"]`` (what the ABA replay integrates) agrees with the exact samples at the sample
    times, and between samples with the closed form of the quintic."""
    spec = quintic_spec(branch, samples=11)
    out = build_trajectory(branch, spec)
    ex = out["exact"]
    motion = ex.motion
    assert motion.segments == ((0, ex.n - 1),) and out["paper-fd"].motion is None
    for k in (0, 3, 10):
        q, v, a = motion.state(float(ex.t[k]), 0)
        np.testing.assert_allclose(q, ex.q[k], atol=1e-14)
        np.testing.assert_allclose(v, ex.v[k], atol=1e-14)
        np.testing.assert_allclose(a, ex.a[k], atol=1e-14)
    t, T = 0.37, spec["duration"]
    _, v, _ = motion.state(t, 0)
    s = t / T
    j = v_index(branch, "j_pitch")
    d = spec["goal"]["j_pitch"] - spec["start"]["j_pitch"]
    assert v[j] == pytest.approx(d * 30 * s**2 * (1 - s) ** 2 / T, abs=1e-14)


def test_quintic_paper_fd_is_eq17_on_the_same_positions(ur5):
    out = build_trajectory(ur5, quintic_spec(ur5))
    fd, ex = out["paper-fd"], out["exact"]
    np.testing.assert_array_equal(fd.q, ex.q)
    fv = 1.0 / ex.dt
    v = np.zeros_like(ex.v)
    v[1:] = fv * (ex.q[1:] - ex.q[:-1])  # UR5: q is the joint angle itself
    a = np.zeros_like(v)
    a[1:] = fv * (v[1:] - v[:-1])
    np.testing.assert_allclose(fd.v, v, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fd.a, a, rtol=1e-9, atol=1e-9)


def test_joints_map_by_name_not_by_file_order(branch):
    # the file lists j_roll, j_side, j_pitch, j_yaw; Pinocchio orders them depth-first
    assert list(branch.joint_names) != ["j_roll", "j_side", "j_pitch", "j_yaw"]
    start = {"j_side": 0.3, "j_roll": -0.2, "j_yaw": 0.1, "j_pitch": 0.4}  # deliberately unordered
    goal = {"j_pitch": -0.5, "j_yaw": 1.1, "j_side": -0.6, "j_roll": 2.5}
    ex = build_trajectory(branch, quintic_spec(branch, start=start, goal=goal))["exact"]
    for name in ("j_side", "j_yaw", "j_pitch"):
        assert q_of(branch, ex, name)[0] == pytest.approx(start[name])
        assert q_of(branch, ex, name)[-1] == pytest.approx(goal[name])
    # j_roll is continuous: Pinocchio stores (cos, sin) of the angle
    model = branch.model
    iq = model.joints[model.getJointId("j_roll")].idx_q
    np.testing.assert_allclose(ex.q[[0, -1], iq], np.cos([start["j_roll"], goal["j_roll"]]), atol=1e-12)
    np.testing.assert_allclose(ex.q[[0, -1], iq + 1], np.sin([start["j_roll"], goal["j_roll"]]), atol=1e-12)
    assert ex.q.shape == (ex.n, model.nq) and ex.v.shape == (ex.n, model.nv)


def test_continuous_joints_give_the_dynamics_of_the_same_revolute_arm():
    """example-robot-data's double pendulum ships as revolute and as continuous joints (same bodies): the
    joint torques of one angle trajectory must agree, though q has 2 entries per joint in one model."""
    import pinocchio as pin

    rev = load_robot("double_pendulum")
    cont = load_robot("double_pendulum_continuous")
    assert cont.model.nq == 4 and rev.model.nq == 2
    spec = {"kind": "fourier", "name": "swing", "duration": 4.0, "samples": 41, "base_frequency": 0.25,
            "offset": {"joint1": 0.3, "joint2": -0.4}, "a": {"joint1": [1.0, 0.2], "joint2": [-0.5]},
            "b": {"joint2": [0.0, 0.7]}}
    s_rev = build_trajectory(rev, spec)["exact"]
    s_cont = build_trajectory(cont, spec, allow_limits=True)["exact"]
    tau = []
    for robot, s in ((rev, s_rev), (cont, s_cont)):
        data = robot.model.createData()
        tau.append(np.array([pin.rnea(robot.model, data, s.q[i], s.v[i], s.a[i]) for i in range(s.n)]))
    np.testing.assert_allclose(tau[1], tau[0], atol=1e-10)
    assert np.ptp(tau[0]) > 0.01


# --- Fourier -----------------------------------------------------------------------------------------

def test_fourier_against_the_series_written_out(ur5):
    names = list(ur5.joint_names)
    a = {names[0]: [0.3, 0.1], names[2]: [-0.2, 0.0, 0.15]}
    b = {names[0]: [0.0, 0.2], names[1]: [0.25], names[5]: [0.1, -0.1]}
    offset = {n: 0.05 * i for i, n in enumerate(names)}
    f = 0.2
    spec = {"kind": "fourier", "name": "excite", "duration": 5.0, "samples": 251, "base_frequency": f,
            "offset": offset, "a": a, "b": b}
    ex = build_trajectory(ur5, spec)["exact"]
    wf = 2 * math.pi * f
    for i_t, t in enumerate(ex.t[::25]):
        k = 25 * i_t
        for name in names:
            q = offset[name]
            qd = qdd = 0.0
            for l, al in enumerate(a.get(name, []), start=1):
                q += al / (wf * l) * math.sin(wf * l * t)
                qd += al * math.cos(wf * l * t)
                qdd += -al * wf * l * math.sin(wf * l * t)
            for l, bl in enumerate(b.get(name, []), start=1):
                q -= bl / (wf * l) * math.cos(wf * l * t)
                qd += bl * math.sin(wf * l * t)
                qdd += bl * wf * l * math.cos(wf * l * t)
            j = v_index(ur5, name)
            assert q_of(ur5, ex, name)[k] == pytest.approx(q, abs=1e-12)
            assert ex.v[k, j] == pytest.approx(qd, abs=1e-12)
            assert ex.a[k, j] == pytest.approx(qdd, abs=1e-12)
    # one full period (5 s at 0.2 Hz): the excitation returns to its start
    np.testing.assert_allclose(ex.q[-1], ex.q[0], atol=1e-12)
    np.testing.assert_allclose(ex.v[-1], ex.v[0], atol=1e-12)


def test_fourier_velocity_is_the_derivative_of_the_position(ur5):
    names = list(ur5.joint_names)
    spec = {"kind": "fourier", "duration": 10.0, "samples": 20001, "base_frequency": 0.1,
            "offset": {n: 0.0 for n in names}, "a": {n: [0.2, 0.1] for n in names},
            "b": {n: [0.1, -0.05] for n in names}}
    ex = build_trajectory(ur5, spec)["exact"]
    # central differences of the positions: O(dt^2) ~ 1e-7 away from the exact velocity
    dq = (ex.q[2:] - ex.q[:-2]) / (2 * ex.dt)
    np.testing.assert_allclose(dq, ex.v[1:-1], atol=1e-6)


# --- CSV ---------------------------------------------------------------------------------------------

def write_csv(path, t, cols):
    header = ["t", *cols]
    lines = [",".join(header)] + [",".join(repr(float(x)) for x in [t[k], *(cols[c][k] for c in cols)])
                                  for k in range(len(t))]
    path.write_text("\n".join(lines) + "\n")


def test_csv_round_trip_central_is_exact_for_a_quadratic_on_a_nonuniform_grid(tmp_path, branch):
    t = np.sort(np.concatenate([[0.0, 1.0], np.random.default_rng(3).uniform(0, 1, 30)]))
    polys = {"j_yaw": Polynomial([0.1, -0.5, 0.8]), "j_pitch": Polynomial([-0.2, 0.3, -0.4]),
             "j_roll": Polynomial([1.0, 2.0, 0.5]), "j_side": Polynomial([0.0, 0.1, 0.2])}
    cols = {name: polys[name](t) for name in ("j_side", "j_roll", "j_yaw", "j_pitch")}  # any column order
    write_csv(tmp_path / "run.csv", t, cols)
    out = build_trajectory(branch, tmp_path / "run.csv")
    assert list(out) == ["central"]
    s = out["central"]
    for name, p in polys.items():
        j = v_index(branch, name)
        np.testing.assert_allclose(s.theta[:, j], p(t), atol=1e-14)
        np.testing.assert_allclose(s.v[:, j], p.deriv(1)(t), atol=1e-9)
        np.testing.assert_allclose(s.a[:, j], p.deriv(2)(t), atol=1e-7)
    assert s.name == "run"


def test_csv_spline_is_exact_for_a_cubic_and_central_is_not(tmp_path, ur5):
    t = np.linspace(0.0, 2.0, 41)
    polys = {n: Polynomial([0.1 * i, 0.2, -0.3 + 0.1 * i, 0.15]) for i, n in enumerate(ur5.joint_names)}
    write_csv(tmp_path / "cubic.csv", t, {n: p(t) for n, p in polys.items()})
    spec = {"kind": "csv", "name": "measured", "path": "cubic.csv", "derivatives": "spline"}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    s = build_trajectory(ur5, tmp_path / "spec.json")["spline"]
    c = build_trajectory(ur5, tmp_path / "cubic.csv", derivatives="central")["central"]
    assert s.name == "measured"
    for n, p in polys.items():
        j = v_index(ur5, n)
        np.testing.assert_allclose(s.v[:, j], p.deriv(1)(t), atol=1e-10)
        np.testing.assert_allclose(s.a[:, j], p.deriv(2)(t), atol=1e-8)
    # a cubic's third derivative 0.9 makes central differences err by ~h^2*0.9/3 inside, more at the ends
    err = max(np.max(np.abs(c.v[:, v_index(ur5, n)] - p.deriv(1)(t))) for n, p in polys.items())
    assert 1e-4 < err < 1e-2


def test_csv_paper_fd_and_given_columns(tmp_path, branch):
    t = np.linspace(0.0, 1.0, 11)
    names = ("j_yaw", "j_pitch", "j_roll", "j_side")
    cols = {n: np.sin(t + i) for i, n in enumerate(names)}
    write_csv(tmp_path / "a.csv", t, cols)
    fd = build_trajectory(branch, tmp_path / "a.csv", derivatives="paper-fd")["paper-fd"]
    j = v_index(branch, "j_pitch")
    x = cols["j_pitch"]
    v = np.concatenate([[0.0], np.diff(x) / np.diff(t)])
    np.testing.assert_allclose(fd.v[:, j], v, atol=1e-12)
    np.testing.assert_allclose(fd.a[:, j], np.concatenate([[0.0], np.diff(v) / np.diff(t)]), atol=1e-9)
    given = dict(cols)
    for i, n in enumerate(names):
        given[f"qd:{n}"] = np.cos(t + i)
        given[f"qdd:{n}"] = -np.sin(t + i)
    write_csv(tmp_path / "b.csv", t, given)
    out = build_trajectory(branch, tmp_path / "b.csv")
    assert list(out) == ["given"]
    np.testing.assert_array_equal(out["given"].v[:, j], given["qd:j_pitch"])
    np.testing.assert_array_equal(out["given"].a[:, j], given["qdd:j_pitch"])


# --- the paper's names -------------------------------------------------------------------------------

def test_paper_path_by_name_is_the_paper_module_samples():
    from dynval.paper.path import paper_path

    robot = load_robot("paper-2r")
    out = build_trajectory(robot, "paper-path")
    assert sorted(out) == ["exact", "paper-fd"]
    for s in ("exact", "paper-fd"):
        ref = paper_path(sampling=s)
        np.testing.assert_array_equal(out[s].phi, ref.phi)
        np.testing.assert_array_equal(out[s].omega, ref.omega)


def test_paper_speed_law_by_name_is_the_paper_module_samples():
    from dynval.paper.path import speed_law_samplings

    out = build_trajectory(load_robot("paper-2r"), {"kind": "paper-speed-law"})
    ref = speed_law_samplings()
    assert sorted(out) == sorted(ref)
    for s in ref:
        assert out[s].name == "paper-speed-law"
        np.testing.assert_array_equal(out[s].omega, ref[s].omega)


def test_paper_path_refuses_another_arm(ur5):
    with pytest.raises(TrajectoryError, match="paper-path.*planar 2R"):
        build_trajectory(ur5, "paper-path")


# --- limits ------------------------------------------------------------------------------------------

def test_position_limit_names_joint_and_first_k(ur5):
    names = list(ur5.joint_names)
    goal = {n: 0.0 for n in names}
    goal["elbow_joint"] = 4.0  # the UR5's elbow stops at +-pi
    spec = quintic_spec(ur5, start={n: 0.0 for n in names}, goal=goal, samples=101)
    # when does 4*p(s) pass pi? p(s) = 10s^3 - 15s^4 + 6s^5 solved here by bisection
    lo, hi = 0.0, 1.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if 4 * (10 * mid**3 - 15 * mid**4 + 6 * mid**5) < math.pi else (lo, mid)
    k_first = math.ceil(hi * 100)
    with pytest.raises(TrajectoryError) as info:
        build_trajectory(ur5, spec)
    assert info.value.joint == "elbow_joint" and info.value.k == k_first
    assert "elbow_joint" in str(info.value) and f"k = {k_first}" in str(info.value)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = build_trajectory(ur5, spec, allow_limits=True)
    assert any(issubclass(w.category, JointLimitWarning) and "elbow_joint" in str(w.message) for w in caught)
    assert out["exact"].warnings


def test_a_size_limit_is_raised_by_a_count_written_as_a_float(monkeypatch):
    """Issue 17, class 8: `--max-samples 1e7` was refused as "must be a whole number"; a count written with an
    exponent and no fraction is that whole number, anything else is still refused by name."""
    import argparse

    from dynval.errors import SettingsError
    from dynval.limits import SAMPLES, apply_options, snapshot, restore

    before = snapshot()
    try:
        for text, value in (("1e7", 10_000_000), ("2_000_000", 2_000_000), ("3000000", 3_000_000)):
            apply_options(argparse.Namespace(max_samples=text))
            assert SAMPLES.value() == value, text
        for text in ("1.5", "1e-3", "inf", "nan", "ten", "0", "-1e6"):
            with pytest.raises(SettingsError, match=f"--max-samples must be a whole number >= 1, got '{text}'"):
                apply_options(argparse.Namespace(max_samples=text))
        monkeypatch.setenv(SAMPLES.env, "4e6")
        assert SAMPLES.value() == 4_000_000
    finally:
        restore(before)


def test_velocity_limit(branch):
    start = {n: 0.0 for n in branch.joint_names}
    goal = dict(start, j_yaw=2.5)  # peak speed 1.875*2.5/0.5 = 9.4 rad/s > 3 rad/s
    with pytest.raises(TrajectoryError, match="j_yaw.*velocity limit 3 rad/s"):
        build_trajectory(branch, quintic_spec(branch, duration=0.5, start=start, goal=goal))


# --- the named errors of docs/trajectory-spec.md ------------------------------------------------------------

@pytest.mark.parametrize("change, joint, words", [
    (lambda s: s["start"].pop("elbow_joint"), "elbow_joint", "missing"),
    (lambda s: s["goal"].update(no_such_joint=1.0), "no_such_joint", "unknown joint"),
    (lambda s: s.update(duration=0.0), None, "duration must be positive"),
    (lambda s: s.update(duration=-1), None, "duration must be positive"),
    (lambda s: s.update(samples=2), None, "at least three samples"),
    (lambda s: s.update(samples=10.5), None, "integer"),
    (lambda s: s["goal"].update(elbow_joint=float("nan")), "elbow_joint", "finite"),
    (lambda s: s["goal"].update(elbow_joint="far"), "elbow_joint", "number"),
    (lambda s: s.update(kind="spline"), None, "unknown kind"),
    (lambda s: s.update(durration=2.0), None, "unknown field 'durration'"),
])
def test_spec_errors_are_named(ur5, change, joint, words):
    spec = quintic_spec(ur5)
    change(spec)
    with pytest.raises(TrajectoryError, match=words) as info:
        build_trajectory(ur5, spec)
    if joint is not None:
        assert info.value.joint == joint


def test_fourier_spec_errors(ur5):
    names = list(ur5.joint_names)
    base = {"kind": "fourier", "duration": 1.0, "samples": 11, "base_frequency": 1.0,
            "offset": {n: 0.0 for n in names}}
    with pytest.raises(TrajectoryError, match="base_frequency must be positive"):
        build_trajectory(ur5, {**base, "base_frequency": 0})
    with pytest.raises(TrajectoryError, match="missing") as info:
        build_trajectory(ur5, {**base, "offset": {n: 0.0 for n in names[1:]}})
    assert info.value.joint == names[0]
    with pytest.raises(TrajectoryError, match="unknown joint") as info:
        build_trajectory(ur5, {**base, "a": {"wrist_9_joint": [0.1]}})
    assert info.value.joint == "wrist_9_joint"


@pytest.mark.parametrize("text, words, k, joint", [
    ("t,j_yaw,j_pitch,j_roll\n0,0,0,0\n1,0,0,0\n2,0,0,0\n", "'j_side' is missing", None, "j_side"),
    ("t,j_yaw,j_pitch,j_roll,j_side,j_extra\n0,0,0,0,0,0\n1,0,0,0,0,0\n2,0,0,0,0,0\n", "unknown joint", None,
     "j_extra"),
    ("t,j_yaw,j_pitch,j_roll,j_side\n0,0,0,0,0\n1,0,0,0,0\n", "at least three samples", None, None),
    ("t,j_yaw,j_pitch,j_roll,j_side\n0,0,0,0,0\n1,0,nan,0,0\n2,0,0,0,0\n", "not finite at k = 1", 1, "j_pitch"),
    ("t,j_yaw,j_pitch,j_roll,j_side\n0,0,0,0,0\n1,0,0,inf,0\n2,0,0,0,0\n", "not finite at k = 1", 1, "j_roll"),
    ("t,j_yaw,j_pitch,j_roll,j_side\n0,0,0,0,0\n1,0,0,0,0\n1,0,0,0,0\n", "not strictly increasing at k = 2", 2, None),
    ("t,j_yaw,j_pitch,j_roll,j_side\n0,0,0,0,0\n2,0,0,0,0\n1,0,0,0,0\n", "not strictly increasing at k = 2", 2, None),
    ("t,j_yaw,j_pitch,j_roll,j_side,j_yaw\n0,0,0,0,0,0\n1,0,0,0,0,0\n2,0,0,0,0,0\n", "appears twice", None,
     "j_yaw"),
    ("j_yaw,j_pitch,j_roll,j_side\n0,0,0,0\n1,0,0,0\n2,0,0,0\n", "no 't' column", None, None),
    ("t,j_yaw,j_pitch,j_roll,j_side\n0,0,0,0,0\n1,0,x,0,0\n2,0,0,0,0\n", "is not a number", 1, "j_pitch"),
    ("t,j_yaw,j_pitch,j_roll,j_side,qd:j_nope\n0,0,0,0,0,0\n1,0,0,0,0,0\n2,0,0,0,0,0\n", "unknown joint", None,
     "j_nope"),
])
def test_csv_errors_are_named(tmp_path, branch, text, words, k, joint):
    (tmp_path / "bad.csv").write_text(text)
    with pytest.raises(TrajectoryError, match=words) as info:
        build_trajectory(branch, tmp_path / "bad.csv")
    if k is not None:
        assert info.value.k == k
    if joint is not None:
        assert info.value.joint == joint


def test_files_and_names(tmp_path, ur5):
    with pytest.raises(TrajectoryError, match="does not exist"):
        build_trajectory(ur5, tmp_path / "none.json")
    with pytest.raises(TrajectoryError, match="neither a name"):
        build_trajectory(ur5, "paper-parth")
    (tmp_path / "nan.json").write_text('{"kind": "quintic", "duration": NaN}')
    with pytest.raises(TrajectoryError, match="NaN"):
        load_spec(tmp_path / "nan.json")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(TrajectoryError, match="mapping"):
        load_spec(tmp_path / "list.yaml")
    yaml_text = "kind: quintic\nname: y\nduration: 1.0\nsamples: 5\nstart: {%s}\ngoal: {%s}\n" % (
        ", ".join(f"{n}: 0.0" for n in ur5.joint_names), ", ".join(f"{n}: 0.2" for n in ur5.joint_names))
    (tmp_path / "q.yaml").write_text(yaml_text)
    out = build_trajectory(ur5, tmp_path / "q.yaml")
    np.testing.assert_allclose(out["exact"].q[-1], 0.2)


@pytest.mark.parametrize("ending", ["\r", "\r\n"])
def test_a_csv_with_old_mac_or_windows_line_endings_reads_as_the_same_samples(tmp_path, ending):
    """A reviewer's finding: a CSV whose lines end in a lone \\r (an old Mac's export) was an internal error
    (csv.Error "new-line character seen in unquoted field"). Any line ending gives the same samples as \\n."""
    robot = load_robot(str(Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf"))
    t = np.linspace(0.0, 1.0, 21)
    rows = ["t,shoulder,elbow", *(f"{float(x)!r},{float(0.2 * np.sin(x))!r},{float(0.1 * x)!r}" for x in t)]
    unix, other = tmp_path / "unix.csv", tmp_path / "other.csv"
    unix.write_bytes(("\n".join(rows) + "\n").encode())
    other.write_bytes((ending.join(rows) + ending).encode())
    a, b = build_trajectory(robot, str(unix)), build_trajectory(robot, str(other))
    assert a.keys() == b.keys()
    for label in a:
        np.testing.assert_array_equal(a[label].t, b[label].t)
        np.testing.assert_array_equal(a[label].q, b[label].q)
