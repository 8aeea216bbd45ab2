"""The ``crba`` reference against a closed-form 2R kinetic energy and mass matrix written here."""

from __future__ import annotations

import numpy as np
import pytest

from closed_form_2r import paper_parameters

from dynval.settings import Settings


def kinetic_energy_absolute(phi, omega, par):
    """T of the 2R arm in the paper's absolute angles: links as rigid bodies, S1, S2 at a1, a2 (J)."""
    l1, a1, a2 = par["l1"], par["a1"], par["a2"]
    w1, w2 = omega[:, 0], omega[:, 1]
    v_s1_sq = (a1 * w1) ** 2
    v_s2_sq = (l1 * w1) ** 2 + (a2 * w2) ** 2 + 2 * l1 * a2 * w1 * w2 * np.cos(phi[:, 0] - phi[:, 1])
    return 0.5 * (par["m1"] * v_s1_sq + par["I1"] * w1**2 + par["m2"] * v_s2_sq + par["I2"] * w2**2)


def mass_matrix_relative(q, par):
    l1, a1, a2, m1, m2, I1, I2 = (par[k] for k in ("l1", "a1", "a2", "m1", "m2", "I1", "I2"))
    c2 = np.cos(q[:, 1])
    m = np.empty((len(q), 2, 2))
    m[:, 0, 0] = I1 + I2 + m1 * a1**2 + m2 * (l1**2 + a2**2 + 2 * l1 * a2 * c2)
    m[:, 0, 1] = m[:, 1, 0] = I2 + m2 * (a2**2 + l1 * a2 * c2)
    m[:, 1, 1] = I2 + m2 * a2**2
    return m


@pytest.fixture(scope="module")
def crba_series(paper_robot, paper_samples):
    from dynval.references import REFERENCES

    return {label: {s.quantity: s for s in REFERENCES["crba"].run(paper_robot, s, settings=Settings())}
            for label, s in paper_samples.items()}


def test_mass_matrix_full_and_symmetric(paper_robot, paper_samples):
    """Both triangles equal the closed form: a half-filled (upper-only) matrix fails on M[1, 0]."""
    from dynval.references.crba import mass_matrices

    par = paper_parameters(paper_robot.model_label)
    q = paper_samples["exact"].q
    got = mass_matrices(paper_robot.model, q)
    expected = mass_matrix_relative(q, par)
    assert np.min(np.abs(expected[:, 1, 0])) > 1.0  # the off-diagonal term is far from zero on this path
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-10)


def test_kinetic_energy_against_closed_form(paper_robot, paper_samples, crba_series):
    par = paper_parameters(paper_robot.model_label)
    for label, s in paper_samples.items():
        t = crba_series[label]["T"]
        assert t.unit == "J" and t.coordinates == "absolute" and t.source == "crba" and t.variant == ""
        assert t.defined.all()
        expected = kinetic_energy_absolute(s.phi, s.omega, par)
        np.testing.assert_allclose(t.values, expected, rtol=1e-12, atol=1e-12, err_msg=label)


def test_reduced_inertia_is_2t_over_absolute_speed_squared(paper_robot, paper_samples, crba_series):
    par = paper_parameters(paper_robot.model_label)
    for label, s in paper_samples.items():
        two_t = 2 * kinetic_energy_absolute(s.phi, s.omega, par)
        for i in range(2):
            jr = crba_series[label][f"Jred{i + 1}"]
            assert jr.unit == "kg*m^2" and jr.coordinates == "absolute"
            zero = s.omega[:, i] == 0
            np.testing.assert_array_equal(jr.defined, ~zero)
            ok = ~zero
            np.testing.assert_allclose(jr.values[ok], two_t[ok] / s.omega[ok, i] ** 2, rtol=1e-11)
            if zero.any():
                assert "omega" in jr.why_undefined and "= 0" in jr.why_undefined
    # paper-fd: every speed is zero at k = 0 (eq. 17), and only there
    assert crba_series["paper-fd"]["Jred1"].undefined_k == [0]
    assert crba_series["exact"]["Jred1"].undefined_k == []


def test_reduced_inertia_explodes_near_the_zero_crossing_and_says_where(paper_samples, crba_series):
    """omega1 changes sign between k = 99 and 100 on the paper path: 2T/omega1^2 is huge there, and named."""
    fd = paper_samples["paper-fd"]
    assert fd.omega[99, 0] > 0 > fd.omega[100, 0]
    jr = crba_series["paper-fd"]["Jred1"]
    assert np.argmax(jr.values) in (99, 100)
    assert jr.values[100] > 1e3 * np.median(jr.values[jr.defined])
    assert "k = 99, 100" in jr.why_undefined


def test_path_inertia_closed_form(paper_robot, paper_samples):
    from dynval.references.crba import path_inertia

    par = paper_parameters(paper_robot.model_label)
    s = paper_samples["exact"]
    dq = np.cos(s.q + 0.3)  # any direction field
    m = mass_matrix_relative(s.q, par)
    np.testing.assert_allclose(path_inertia(paper_robot.model, s.q, dq),
                               np.einsum("ni,nij,nj->n", dq, m, dq), rtol=1e-12)


def test_zero_speed_threshold_is_relative():
    from dynval.references.crba import reduced_inertia

    speed = np.array([[1.0, 0.0], [1e-13, 0.0], [2e-12, 0.0]])
    values, ok = reduced_inertia(np.array([2.0, 2.0, 2.0]), speed)
    np.testing.assert_array_equal(ok, [[True, False], [False, False], [True, False]])
    assert np.all(np.isfinite(values))
    np.testing.assert_allclose(values[2, 0], 2.0 / 4e-24)


def test_other_arm_energy_by_bodies():
    """On UR5 (6 revolute joints), T = 1/2 qd^T M qd equals the sum over bodies of 1/2 (m v_S^2 + w^T I_S w)
    from Pinocchio's forward velocities (a second algorithm); Jred_i = 2T/qd_i^2 in joint coordinates."""
    import pinocchio as pin

    from dynval.references.crba import run
    from dynval.robots import load_robot
    from dynval.trajectories import Samples

    robot = load_robot("ur5")
    model = robot.model
    rng = np.random.default_rng(7)
    n = 12
    q = rng.uniform(-2, 2, (n, model.nq))
    v = rng.uniform(-1.5, 1.5, (n, model.nv))
    v[3, 2] = 0.0
    samples = Samples(name="random", sampling="exact", k=np.arange(n), t=0.1 * np.arange(n), q=q, v=v,
                      a=np.zeros_like(v), a_defined=np.ones(n, bool))
    data = model.createData()
    expected = np.zeros(n)
    for i in range(n):
        pin.forwardKinematics(model, data, q[i], v[i])
        for j in range(1, model.njoints):
            inertia = model.inertias[j]
            vel = data.v[j]
            w = vel.angular
            v_com = vel.linear + np.cross(w, inertia.lever)
            expected[i] += 0.5 * (inertia.mass * v_com @ v_com + w @ inertia.inertia @ w)
    series = {s.quantity: s for s in run(robot, samples, settings=Settings())}
    assert set(series) == {"T"} | {f"Jred{i}" for i in range(1, 7)}
    np.testing.assert_allclose(series["T"].values, expected, rtol=1e-12)
    jr = series["Jred3"]
    assert jr.coordinates == "joint" and jr.undefined_k == [3]
    ok = jr.defined
    np.testing.assert_allclose(jr.values[ok], 2 * expected[ok] / v[ok, 2] ** 2, rtol=1e-11)


def test_prismatic_joints_get_no_reduced_inertia():
    """The 6R2T tree has prismatic joints L3, L4 (v indices 3 and 5): Jred only for the four revolute ones."""
    from dynval.references.crba import run
    from dynval.robots import load_robot
    from dynval.trajectories import Samples

    robot = load_robot("paper-6r2t")
    model = robot.model
    kinds = [model.joints[j].shortname() for j in range(1, model.njoints)]
    revolute_v = sorted(model.joints[j].idx_v for j in range(1, model.njoints) if kinds[j - 1].startswith("JointModelR"))
    assert len(revolute_v) == 4 and model.nv == 6
    n = 4
    q = np.full((n, model.nq), 0.3)
    v = np.ones((n, model.nv))
    samples = Samples(name="still", sampling="exact", k=np.arange(n), t=0.1 * np.arange(n), q=q, v=v,
                      a=np.zeros_like(v), a_defined=np.ones(n, bool))
    names = {s.quantity for s in run(robot, samples, settings=Settings())}
    assert names == {"T"} | {f"Jred{i + 1}" for i in revolute_v}
