"""Batched rigid-body quantities (references/batched.py) against Pinocchio's per-sample algorithms: the same
numbers with any thread count, written in place without copies, M(q) x equal to CRBA's matrix times x, the
kinetic energy equal to Pinocchio's own computeKineticEnergy, and the load torque equal to RNEA with fext."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest


@pytest.fixture(scope="module")
def ur5_case():
    from dynval.robots import load_robot, with_gravity

    robot = load_robot("ur5")
    rng = np.random.default_rng(3)
    from dynval.references.batched import MIN_SAMPLES_PER_THREAD

    n = 2 * MIN_SAMPLES_PER_THREAD + 10  # so that two threads really run
    q = rng.uniform(-2.0, 2.0, (n, robot.nq))
    v = rng.uniform(-1.5, 1.5, (n, robot.nv))
    a = rng.uniform(-3.0, 3.0, (n, robot.nv))
    return robot, with_gravity(robot.model, np.array([0.0, 0.0, -9.81])), q, v, a


def test_rnea_batch_is_pinocchios_rnea_on_any_number_of_threads(ur5_case):
    from dynval.references.batched import batch_threads, rnea_batch

    robot, model, q, v, a = ur5_case
    assert batch_threads(len(q), 2) == 2 and batch_threads(100, 2) == 1
    one = rnea_batch(model, q, v, a, threads=1)
    two = rnea_batch(model, q, v, a, threads=2)
    np.testing.assert_array_equal(one, two)
    data = model.createData()
    for i in (0, 1234, len(q) - 1):
        np.testing.assert_allclose(one[i], pin.rnea(model, data, q[i], v[i], a[i]), atol=1e-10, rtol=0)
    out = np.full_like(one, np.nan)
    assert rnea_batch(model, q, v, a, out=out) is out
    np.testing.assert_array_equal(out, one)
    with pytest.raises(ValueError):
        rnea_batch(model, q, v, a, out=np.empty_like(one, order="F"))


def test_mass_times_and_kinetic_energy_against_crba_and_compute_kinetic_energy(ur5_case):
    from dynval.references import crba as crba_ref
    from dynval.references.batched import kinetic_energy, mass_times

    robot, model, q, v, _ = ur5_case
    q, v = q[:300], v[:300]
    mv = mass_times(model, q, v)
    energy = kinetic_energy(model, q, v)
    data = model.createData()
    for i in range(0, 300, 37):
        m = pin.crba(model, data, q[i])
        np.testing.assert_allclose(mv[i], m @ v[i], atol=1e-10, rtol=0)
        pin.forwardKinematics(model, data, q[i], v[i])
        expected = pin.computeKineticEnergy(model, data)
        assert energy[i] == pytest.approx(expected, rel=1e-12)
    # the crba reference's T and q'^T M q' (now batched) are the same quadratic form
    np.testing.assert_allclose(crba_ref.kinetic_energy(robot.model, q, v), energy, rtol=1e-12)
    np.testing.assert_allclose(crba_ref.path_inertia(robot.model, q, v), 2 * energy, rtol=1e-12)
    full = crba_ref.mass_matrices(robot.model, q[:5])
    np.testing.assert_allclose(crba_ref.kinetic_energy(robot.model, q[:5], v[:5], mass=full), energy[:5], rtol=1e-12)


def test_joint_torques_with_a_load_are_rnea_with_fext(ur5_case):
    """tau + load from the batched passes = pin.rnea with the force as fext on the frame's joint (local axes)."""
    from dynval.references.rnea import joint_torques
    from dynval.settings import Load, Settings

    robot, model, q, v, a = ur5_case
    q, v, a = q[:200], v[:200], a[:200]
    force = np.array([3.0, -4.0, -10.0])
    settings = Settings(gravity=(0.0, 0.0, -9.81), load=Load(frame="tool0", force=tuple(force)))
    tau = joint_torques(robot, q, v, a, settings=settings, threads=2)
    data = model.createData()
    fid = model.getFrameId("tool0")
    frame = model.frames[fid]
    for i in (0, 77, 199):
        pin.forwardKinematics(model, data, q[i])
        rot = data.oMi[frame.parentJoint].rotation
        f_local = rot.T @ force
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        fext[frame.parentJoint] = pin.Force(f_local, np.cross(frame.placement.translation, f_local))
        expected = pin.rnea(model, data, q[i], v[i], a[i], fext)
        np.testing.assert_allclose(tau[i], expected, atol=1e-9, rtol=0)


def test_default_threads_follow_the_environment(monkeypatch):
    from dynval.references.batched import MAX_THREADS, default_threads

    monkeypatch.delenv("DYNVAL_THREADS", raising=False)
    assert default_threads() == 1
    monkeypatch.setenv("DYNVAL_THREADS", "3")
    assert default_threads() == 3
    monkeypatch.setenv("DYNVAL_THREADS", "999")
    assert default_threads() == MAX_THREADS
    monkeypatch.setenv("DYNVAL_THREADS", "many")
    assert default_threads() == 1


@pytest.mark.parametrize("name", ["paper-2r", "ur5", "panda"])
def test_joint_forces_from_probe_joints_are_pinocchios_joint_forces(name):
    """The forces every joint transmits (zero-motion translation joints inserted before them) against the loop
    of pin.rnea with fext and data.f[j] in world axes (rnea.inverse_dynamics), torques too, load included."""
    from dynval.paper.case import PAPER
    from dynval.references.batched import probe_model, torques_and_joint_forces
    from dynval.references.rnea import inverse_dynamics
    from dynval.robots import load_robot, with_gravity
    from dynval.settings import Load, Settings

    robot = load_robot(name)
    if name == "paper-2r":
        settings = PAPER.settings()
    else:
        frame = str(robot.model.frames[len(robot.model.frames) - 1].name)
        settings = Settings(gravity=(0.0, 0.0, -9.81), load=Load(frame, (1.0, 2.0, -30.0)))
    rng = np.random.default_rng(11)
    q = rng.uniform(-1.0, 1.0, (40, robot.nq))
    v = rng.uniform(-1.0, 1.0, (40, robot.nv))
    a = rng.uniform(-2.0, 2.0, (40, robot.nv))
    model = with_gravity(robot.model, settings.gravity_vector)
    joints = list(range(1, model.njoints))
    batched = torques_and_joint_forces(model, q, v, a, joints, load=(settings.load.frame, settings.load_force))
    if robot.mimics:  # the Panda's mimic finger: the probed copy cannot hold it, the caller loops instead
        assert batched is None
        return
    tau, forces = batched
    tau_loop, forces_loop = inverse_dynamics(robot, q, v, a, settings=settings)
    scale = max(1.0, float(np.abs(forces_loop).max()))
    np.testing.assert_allclose(tau, tau_loop, atol=1e-10 * scale, rtol=0)
    np.testing.assert_allclose(forces, forces_loop, atol=1e-11 * scale, rtol=0)
    probed, _, _, probe_cols = probe_model(model, joints)
    assert probed.nv == model.nv + 3 * len(joints) and [len(c) for c in probe_cols] == [3] * len(joints)


def test_base_forces_fall_back_to_the_loop_where_a_rotation_is_not_written():
    """Continuous joints (cos, sin coordinates) are not written by the batched rotations: the loop is used."""
    from dynval.references.batched import torques_and_joint_forces
    from dynval.references.rnea import inverse_dynamics, torques_and_base_forces
    from dynval.robots import load_robot, with_gravity
    from dynval.settings import Settings

    robot = load_robot("double_pendulum_continuous")
    settings = Settings(gravity=(0.0, 0.0, -9.81))
    angles = np.linspace(0.1, 1.3, 12)
    q = np.stack([np.cos(angles), np.sin(angles), np.cos(2 * angles), np.sin(2 * angles)], axis=1)
    v = np.stack([angles, -angles], axis=1)
    a = np.stack([np.ones_like(angles), angles], axis=1)
    model = with_gravity(robot.model, settings.gravity_vector)
    assert torques_and_joint_forces(model, q, v, a, (1, 2)) is None
    tau, forces = torques_and_base_forces(robot, q, v, a, settings=settings)
    tau_loop, forces_loop = inverse_dynamics(robot, q, v, a, settings=settings)
    np.testing.assert_allclose(tau, tau_loop, atol=1e-10)
    np.testing.assert_array_equal(forces, forces_loop[:, :2])


def test_forward_dynamics_of_an_arm_with_a_mimic_joint_inverts_rnea():
    """aba_batch on the Panda (its finger follower a <mimic> joint, which Pinocchio's ABA does not take) solves
    M(q) a = tau - h(q, v) with CRBA's M: RNEA of its answer gives the torques back (RNEA takes mimic joints),
    and its M equals M's columns from RNEA at rest without gravity."""
    from dynval.references.batched import aba_batch, has_mimic, mass_matrices, rnea_batch, zero_gravity
    from dynval.robots import load_robot, with_gravity

    robot = load_robot("panda")
    model = with_gravity(robot.model, np.array([0.0, 0.0, -9.81]))
    assert has_mimic(model)
    rng = np.random.default_rng(5)
    n = 40
    q = np.array([pin.neutral(model)] * n) + rng.uniform(-0.5, 0.5, (n, model.nq)) * (np.arange(model.nq) < 7)
    v, tau = rng.uniform(-1.0, 1.0, (n, model.nv)), rng.uniform(-5.0, 5.0, (n, model.nv))
    a = aba_batch(model, q, v, tau)
    np.testing.assert_allclose(rnea_batch(model, q, v, a), tau, atol=1e-9, rtol=0)
    columns = np.stack([rnea_batch(zero_gravity(model), q, np.zeros_like(v), np.tile(e, (n, 1)))
                        for e in np.eye(model.nv)], axis=2)
    np.testing.assert_allclose(mass_matrices(model, q), columns, atol=1e-12, rtol=0)
