"""Kinetostatics (Appendix step 6) and RNEA against a closed-form 2R Lagrangian written in the test."""

import numpy as np
import pytest

from closed_form_2r import paper_parameters, tau_closed_form
from dynval.coordinates import forces_absolute_to_relative
from dynval.methods import kinetostatics
from dynval.methods.planar2r import Planar2R
from dynval.paper.case import PAPER
from dynval.references.rnea import inverse_dynamics


def _series(series, quantity, coordinates, variant=None):
    (s,) = [x for x in series if x.quantity == quantity and x.coordinates == coordinates
            and (variant is None or x.variant == variant)]
    return s


@pytest.mark.parametrize("cg", [0, 1])
@pytest.mark.parametrize("sampling", ["paper-fd", "exact"])
def test_rnea_matches_closed_form_lagrangian(paper_robot, paper_samples, cg, sampling):
    s = paper_samples[sampling]
    settings = PAPER.settings(cg=cg)
    tau, _ = inverse_dynamics(paper_robot, s.q, s.v, s.a, settings=settings, defined=s.a_defined)
    ref = tau_closed_form(s.q, s.v, s.a, **paper_parameters(paper_robot.model_label), g0=9.81 * cg, rt=500.0)
    ok = s.a_defined
    np.testing.assert_allclose(tau[ok], ref[ok], rtol=0, atol=1e-8)


@pytest.mark.parametrize("cg", [0, 1])
def test_x_component_kinetostatics_agrees_with_rnea_and_lagrangian(paper_robot, paper_samples, cg):
    s = paper_samples["paper-fd"]
    settings = PAPER.settings(cg=cg)
    out = kinetostatics.run(paper_robot, s, variant="x-component", settings=settings)
    tau_rel = np.stack([_series(out, "M1", "relative").values, _series(out, "M2", "relative").values], axis=1)
    ref = tau_closed_form(s.q, s.v, s.a, **paper_parameters(paper_robot.model_label), g0=9.81 * cg, rt=500.0)
    assert np.max(np.abs(tau_rel - ref)) <= 1e-8
    rnea, _ = inverse_dynamics(paper_robot, s.q, s.v, s.a, settings=settings)
    assert np.max(np.abs(tau_rel - rnea)) <= 1e-8
    # absolute coordinates: the paper's M1 balances link 1 alone (tau1 - tau2), M2 = tau2
    m1_abs = _series(out, "M1", "absolute").values
    np.testing.assert_allclose(m1_abs, ref[:, 0] - ref[:, 1], atol=1e-8, rtol=0)


def test_printed_variant_differs_by_the_magnitude_typo(paper_robot, paper_samples):
    # printed M1 uses |Fi_S1| where the x-component form uses Fix_S1: the difference is
    # (|Fi_S1| - Fix_S1) * YS1, computed here from the paper's own kinematics.
    s = paper_samples["paper-fd"]
    settings = PAPER.settings(cg=1)
    printed = _series(kinetostatics.run(paper_robot, s, variant="printed", settings=settings), "M1", "absolute")
    xcomp = _series(kinetostatics.run(paper_robot, s, variant="x-component", settings=settings), "M1", "absolute")
    p1, w1, e1 = s.phi[:, 0], s.omega[:, 0], s.eps[:, 0]
    ax = -3 * np.cos(p1) * w1**2 - 3 * np.sin(p1) * e1
    ay = -3 * np.sin(p1) * w1**2 + 3 * np.cos(p1) * e1
    fix, fiy = -18 * ax, -18 * ay - 18 * 9.81
    expected = (np.hypot(fix, fiy) - fix) * 3 * np.sin(p1)
    np.testing.assert_allclose(printed.values - xcomp.values, expected, atol=1e-8, rtol=1e-12)
    assert np.max(np.abs(expected)) > 100.0  # the typo matters: hundreds of N*m


@pytest.mark.parametrize("model", ["literal", "uniform"])
def test_static_pose_by_hand(model):
    # omega = eps = 0: M2 = m2 g (XS2 - XB) + RT (XC - XB); M1 (absolute) = m1 g XS1 + (m2 g + RT) XB
    from dynval.robots import load_robot

    robot = load_robot("paper-2r", model=model)
    p = Planar2R.from_robot(robot)
    phi = np.array([[0.4, -0.3], [1.0, 0.2], [0.0, 0.0]])
    zero = np.zeros_like(phi)
    out = kinetostatics.kinetostatics_arrays(p, phi, zero, zero, gy=-9.81, rt=500.0, variant="x-component")
    xb = 6 * np.cos(phi[:, 0])
    xs1 = 3 * np.cos(phi[:, 0])
    xs2 = xb + 2.5 * np.cos(phi[:, 1])
    xc = xb + 5 * np.cos(phi[:, 1])
    np.testing.assert_allclose(out["M2"], 15 * 9.81 * (xs2 - xb) + 500 * (xc - xb), rtol=1e-13)
    np.testing.assert_allclose(out["M1"], 18 * 9.81 * xs1 + (15 * 9.81 + 500) * xb, rtol=1e-13)
    np.testing.assert_allclose(out["RA"], np.tile([0.0, 18 * 9.81 + 15 * 9.81 + 500], (3, 1)), atol=1e-10)
    # and RNEA at rest: joint torques tau = (M1 + M2, M2)
    q = np.stack([phi[:, 0], phi[:, 1] - phi[:, 0]], axis=1)
    tau, forces = inverse_dynamics(robot, q, zero, zero, settings=PAPER.settings(cg=1))
    np.testing.assert_allclose(tau, forces_absolute_to_relative(np.stack([out["M1"], out["M2"]], 1)), atol=1e-9)
    # the ground carries both weights and the load
    np.testing.assert_allclose(forces[:, 0, 1], 18 * 9.81 + 15 * 9.81 + 500, rtol=1e-13)


def test_planar2r_parameters_read_from_the_model(paper_robot):
    p = Planar2R.from_robot(paper_robot)
    expected = paper_parameters(paper_robot.model_label)
    assert (p.ab, p.bc, p.as1, p.bs2, p.m1, p.m2) == (6.0, 5.0, 3.0, 2.5, 18.0, 15.0)
    assert (p.js1, p.js2) == pytest.approx((expected["I1"], expected["I2"]))


def test_batched_torques_equal_the_per_sample_loop(paper_robot):
    # two algorithms: rneaInParallel + point-mass load model vs pin.rnea with fext, one sample at a time
    from dynval.references.batched import kinetic_energy, mass_matrices
    from dynval.references.rnea import joint_torques

    rng = np.random.default_rng(11)
    q, v, a = (rng.normal(size=(64, 2)) for _ in range(3))
    settings = PAPER.settings(cg=1, rt=321.0)
    loop, _ = inverse_dynamics(paper_robot, q, v, a, settings=settings)
    np.testing.assert_allclose(joint_torques(paper_robot, q, v, a, settings=settings), loop, atol=1e-9, rtol=0)
    p = paper_parameters(paper_robot.model_label)
    ref = tau_closed_form(q, v, a, **p, g0=9.81, rt=321.0)
    np.testing.assert_allclose(loop, ref, atol=1e-9, rtol=0)
    # M(q) (CRBA per sample, completed from its upper triangle) against its columns from RNEA without gravity
    # at rest with a unit acceleration, T = v.Mv/2 (full symmetric matrix, not a triangle)
    import pinocchio as pin

    model0 = pin.Model(paper_robot.model)
    model0.gravity = pin.Motion.Zero()
    data0 = model0.createData()
    columns = np.array([np.column_stack([pin.rnea(model0, data0, qq, np.zeros(2), e) for e in np.eye(2)])
                        for qq in q])
    crba = mass_matrices(paper_robot.model, q)
    assert np.all(np.abs(crba[:, 1, 0]) > 0) and np.array_equal(crba, np.transpose(crba, (0, 2, 1)))
    np.testing.assert_allclose(crba, columns, atol=1e-10)
    np.testing.assert_allclose(kinetic_energy(paper_robot.model, q, v),
                               0.5 * np.einsum("ni,nij,nj->n", v, crba, v), atol=1e-10)
