"""Absolute <-> relative angles and generalized forces, checked by virtual work on random states."""

import numpy as np

from dynval.coordinates import (absolute_to_relative, forces_absolute_to_relative, forces_relative_to_absolute,
                                relative_to_absolute)


def test_virtual_work_is_the_same_in_both_coordinate_sets():
    rng = np.random.default_rng(7)
    for n in (2, 3, 5):
        tau = rng.normal(size=(50, n))          # forces conjugate to relative q
        dphi = rng.normal(size=(50, n))         # a virtual displacement in absolute angles
        dq = np.concatenate([dphi[:, :1], np.diff(dphi, axis=1)], axis=1)  # q_i = phi_i - phi_{i-1}
        Q = forces_relative_to_absolute(tau)
        np.testing.assert_allclose(np.sum(Q * dphi, axis=1), np.sum(tau * dq, axis=1), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(forces_absolute_to_relative(Q), tau, rtol=1e-12, atol=1e-12)


def test_angle_maps_are_inverse_and_match_the_definition():
    rng = np.random.default_rng(3)
    phi = rng.uniform(-3, 3, size=(20, 2))
    q = absolute_to_relative(phi)
    np.testing.assert_allclose(q[:, 1], phi[:, 1] - phi[:, 0])
    np.testing.assert_allclose(relative_to_absolute(q), phi, atol=1e-15)


def test_2r_force_map_by_hand():
    # tau1 = M1 + M2, tau2 = M2 (the paper's M1 balances link 1 alone)
    Q = np.array([[3.0, 5.0]])
    np.testing.assert_allclose(forces_absolute_to_relative(Q), [[8.0, 5.0]])
    np.testing.assert_allclose(forces_relative_to_absolute(np.array([[8.0, 5.0]])), Q)


def test_generalized_force_units_follow_the_joint_type():
    # Panda: seven revolute arm joints and two prismatic fingers (URDF joint types read with yourdfpy); the
    # second finger mimics the first, so it has no velocity coordinate (and no generalized force) of its own
    import yourdfpy

    from dynval.quantities import joint_force_units
    from dynval.robots import load_robot

    robot = load_robot("panda")
    urdf = yourdfpy.URDF.load(str(robot.path), build_scene_graph=False, load_meshes=False)
    kinds = {j.name: j.type for j in urdf.robot.joints}
    expected = tuple("N" if kinds[name] == "prismatic" else "N*m" for name in robot.joint_names)
    assert joint_force_units(robot.model) == expected
    assert expected.count("N") == 1 and len(expected) == robot.nv == 8
