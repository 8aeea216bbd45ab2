"""Method 1's premise (constant kinetic energy along the path) checked by its own equations.

The checks are written here from the physics: the kinetic energy of the solution from a closed-form
2R mass matrix must be the same at every path point; the time to run the path, integrated by scipy's
quad from this file's own arc-length formulation, must be the plan's 2 s; and eps must be d(omega)/dt
of the solution, differentiated numerically here along the path.
"""

from __future__ import annotations

import numpy as np
import pytest

from closed_form_2r import paper_parameters
from test_crba import kinetic_energy_absolute


def ik_abs(xc, yc, l1, l2):
    """Elbow-up IK written here: absolute angles of the links for C = (xc, yc) (B above the line AC)."""
    d = np.hypot(xc, yc)
    gamma = np.arctan2(yc, xc)
    alpha = np.arccos((l1**2 + d**2 - l2**2) / (2 * l1 * d))
    phi1 = gamma + alpha
    xb, yb = l1 * np.cos(phi1), l1 * np.sin(phi1)
    return phi1, np.arctan2(yc - yb, xc - xb)


def path_point(s):
    """The paper's path of C by arc length s (m): 2.5 m in -x from (10, 3), then 2.5 m in +y."""
    if s <= 2.5:
        return np.array([10.0 - s, 3.0]), np.array([-1.0, 0.0])
    return np.array([7.5, 3.0 + (s - 2.5)]), np.array([0.0, 1.0])


def path_state(s, T, par):
    """phi'(s) (rad/m) by the IK Jacobian, m(s) (kg), and omega = phi' * sqrt(2T/m) at arc length s."""
    c, u = path_point(s)
    l1, l2 = par["l1"], par["l2"]
    f1, f2 = ik_abs(c[0], c[1], l1, l2)
    jac = np.array([[-l1 * np.sin(f1), -l2 * np.sin(f2)], [l1 * np.cos(f1), l2 * np.cos(f2)]])
    dphi = np.linalg.solve(jac, u)
    two_t_unit = 2 * kinetic_energy_absolute(np.array([[f1, f2]]), dphi[None, :], par)[0]  # = m(s)
    return dphi, two_t_unit, dphi * np.sqrt(2 * T / two_t_unit)


@pytest.fixture(scope="module")
def premise(paper_robot, paper_samples):
    from dynval.references.premise_method1 import premise_solution

    return premise_solution(paper_robot, paper_samples["paper-fd"])


def test_kinetic_energy_is_constant_along_the_solution(paper_robot, paper_samples, premise):
    par = paper_parameters(paper_robot.model_label)
    phi = paper_samples["exact"].phi
    t = kinetic_energy_absolute(phi, premise.omega, par)
    np.testing.assert_allclose(t, premise.T, rtol=1e-11)


def test_traverse_time_is_the_plans(paper_robot, premise):
    """T = (int sqrt(m) ds)^2 / (2 D^2) with D = 2 s, the integral by scipy.quad on this file's geometry."""
    from scipy.integrate import quad

    par = paper_parameters(paper_robot.model_label)
    root_m = lambda s: np.sqrt(path_state(s, 1.0, par)[1])  # noqa: E731
    integral = sum(quad(root_m, a, b, epsabs=0, epsrel=1e-13, limit=200)[0] for a, b in ((0, 2.5), (2.5, 5.0)))
    assert premise.traverse_time == pytest.approx(2.0, rel=1e-12)
    assert premise.T == pytest.approx(integral**2 / (2 * 2.0**2), rel=1e-10)
    np.testing.assert_allclose(premise.s, 0.05 * np.arange(101), atol=1e-12)


def test_speeds_at_path_points(paper_robot, premise):
    par = paper_parameters(paper_robot.model_label)
    for k in (0, 17, 49, 50, 51, 88, 100):
        s = 0.05 * k
        _, _, omega = path_state(s, premise.T, par)
        np.testing.assert_allclose(premise.omega[k], omega, rtol=1e-10, err_msg=f"k = {k}")


def test_eps_is_the_time_derivative_of_omega(paper_robot, premise):
    """eps = d omega/dt = (d omega/ds) * sdot, by central differences along s (away from the corner)."""
    par = paper_parameters(paper_robot.model_label)
    h = 1e-5
    for k in (1, 20, 49, 51, 75, 99):
        s = 0.05 * k
        w_plus = path_state(s + h, premise.T, par)[2]
        w_minus = path_state(s - h, premise.T, par)[2]
        _, m, _ = path_state(s, premise.T, par)
        sdot = np.sqrt(2 * premise.T / m)
        expected = (w_plus - w_minus) / (2 * h) * sdot
        np.testing.assert_allclose(premise.eps[k], expected, rtol=1e-6, atol=1e-8, err_msg=f"k = {k}")


def test_corner_is_an_impulse_and_series(paper_robot, paper_samples):
    from dynval.references.premise_method1 import run

    series = {s.quantity: s for s in run(paper_robot, paper_samples["exact"], settings=None)}
    assert set(series) == {"T", "omega1", "omega2", "eps1", "eps2"}
    for s in series.values():
        assert s.applies_to == ("method1",) and s.source == "premise" and s.coordinates == "absolute"
    assert series["eps1"].undefined_k == [50] and "corner" in series["eps1"].why_undefined
    assert series["omega1"].defined.all()
    assert np.ptp(series["T"].values) == 0


def test_midrange_energy_option(paper_robot, paper_samples):
    from dynval.references.premise_method1 import premise_solution

    par = paper_parameters(paper_robot.model_label)
    for label, s in paper_samples.items():
        sol = premise_solution(paper_robot, s, energy="midrange")
        t_plan = kinetic_energy_absolute(s.phi, s.omega, par)
        assert sol.T == pytest.approx((t_plan.max() + t_plan.min()) / 2, rel=1e-12)
        # a higher energy runs the same path faster: time scales as 1/sqrt(T)
        base = premise_solution(paper_robot, s)
        assert sol.traverse_time == pytest.approx(2.0 * np.sqrt(base.T / sol.T), rel=1e-12)


def test_bad_energy_level(paper_robot, paper_samples):
    from dynval.errors import SettingsError
    from dynval.references.premise_method1 import premise_solution

    with pytest.raises(SettingsError):
        premise_solution(paper_robot, paper_samples["exact"], energy="median")
    with pytest.raises(SettingsError):
        premise_solution(paper_robot, paper_samples["exact"], duration=0.0)


def test_a_premise_that_does_not_apply_is_said_when_another_applies(monkeypatch):
    """premise.run skipped a method's premise that does not apply and said nothing when another's applied: its
    method's rows against `premise` were simply missing. The study now notes it, for a method that ran."""
    from dynval.errors import NotApplicableError
    from dynval.references import premise
    from dynval.study import StudyRequest, run_study

    def refused(robot, samples, *, settings):
        raise NotApplicableError("a reason of this test")

    monkeypatch.setitem(premise.PREMISES, "method1", refused)
    study = run_study(StudyRequest(robot="paper-2r", trajectory="paper-path", methods=("method1", "method2"),
                                   references=("premise",), samplings=("paper-fd",)))
    assert study.notes["premise (method1)"] == "not applicable: a reason of this test"
    assert {r.source for r in study.rows if r.reference == "premise"} == {"method2"}
    assert "premise (method2)" not in study.notes and "premise (method1-4)" not in study.notes
