"""The paper's path, its inverse kinematics and its two samplings."""

import numpy as np
import pytest

from dynval.errors import UnreachableError
from dynval.paper.case import PaperCase
from dynval.paper.path import ik_closed_form, ik_numeric, paper_angles, paper_path, path_points


def test_path_of_c_as_printed():
    k, xc, yc = path_points()
    assert len(k) == 101
    # Appendix step 1, written out: XC = 10 - 0.05 k (k <= 50) else 7.5; YC = 3 (k <= 50) else 3 + 0.05 (k - 50)
    for kk in (0, 1, 25, 50, 51, 100):
        assert xc[kk] == pytest.approx(10 - 0.05 * kk if kk <= 50 else 7.5, abs=1e-15)
        assert yc[kk] == pytest.approx(3.0 if kk <= 50 else 3 + 0.05 * (kk - 50), abs=1e-15)


def test_scipy_ik_from_1_1_agrees_with_closed_form_and_lengths_hold():
    closed = paper_angles(ik="closed-form")
    numeric = paper_angles(ik="scipy")
    np.testing.assert_allclose(numeric["xb"], closed["xb"], atol=1e-12, rtol=0)
    np.testing.assert_allclose(numeric["yb"], closed["yb"], atol=1e-12, rtol=0)
    for sol in (closed, numeric):
        ab = np.hypot(sol["xb"], sol["yb"])
        bc = np.hypot(sol["xc"] - sol["xb"], sol["yc"] - sol["yb"])
        assert np.max(np.abs(ab - 6.0)) <= 1e-12
        assert np.max(np.abs(bc - 5.0)) <= 1e-12
        # elbow up: B to the left of the ray A -> C (above the line AC)
        assert np.all(sol["xc"] * sol["yb"] - sol["yc"] * sol["xb"] > 0)
    assert closed["xb"][0] == pytest.approx(5.009, abs=1e-3)
    assert closed["yb"][0] == pytest.approx(3.303, abs=1e-3)


def test_angles_are_absolute_and_relative_q_is_their_difference():
    s = paper_path(sampling="paper-fd")
    xb, yb = s.case["xb"], s.case["yb"]
    np.testing.assert_allclose(s.phi[:, 0], np.arctan2(yb, xb), atol=1e-12)
    np.testing.assert_allclose(s.phi[:, 1], np.arctan2(s.case["yc"] - yb, s.case["xc"] - xb), atol=1e-12)
    np.testing.assert_allclose(s.q[:, 0], s.phi[:, 0])
    np.testing.assert_allclose(s.q[:, 1], s.phi[:, 1] - s.phi[:, 0])


def test_paper_fd_is_eq17():
    s = paper_path(sampling="paper-fd")
    fv = 50.0
    for kk in (1, 2, 50, 51, 100):
        np.testing.assert_allclose(s.omega[kk], fv * (s.phi[kk] - s.phi[kk - 1]), rtol=1e-14)
        np.testing.assert_allclose(s.eps[kk], fv * (s.omega[kk] - s.omega[kk - 1]), rtol=1e-12)
    assert np.all(s.omega[0] == 0) and np.all(s.eps[0] == 0)
    assert s.a_defined.all()


def test_exact_sampling_moves_c_at_the_path_velocity():
    s = paper_path(sampling="exact")
    p1, p2 = s.phi[:, 0], s.phi[:, 1]
    w1, w2 = s.omega[:, 0], s.omega[:, 1]
    vx = -6 * np.sin(p1) * w1 - 5 * np.sin(p2) * w2
    vy = 6 * np.cos(p1) * w1 + 5 * np.cos(p2) * w2
    first = s.k <= 50
    np.testing.assert_allclose(vx[first], -2.5, atol=1e-12)
    np.testing.assert_allclose(vy[first], 0.0, atol=1e-12)
    np.testing.assert_allclose(vx[~first], 0.0, atol=1e-12)
    np.testing.assert_allclose(vy[~first], 2.5, atol=1e-12)
    assert list(s.k[~s.a_defined]) == [50]  # the corner's impulse


def test_exact_acceleration_against_a_fine_numerical_derivative_of_the_ik():
    # independent: differentiate the closed-form IK along the first segment with a tiny central step
    s = paper_path(sampling="exact")
    h = 1e-4
    for t in (0.3, 0.7):
        def phi_at(tt):
            xc, yc = np.array([10 - 2.5 * tt]), np.array([3.0])
            xb, yb = ik_closed_form(xc, yc, ab=6, bc=5)
            return np.array([np.arctan2(yb, xb)[0], np.arctan2(yc - yb, xc - xb)[0]])
        kk = int(round(t * 50))
        w_num = (phi_at(t + h) - phi_at(t - h)) / (2 * h)
        e_num = (phi_at(t + h) - 2 * phi_at(t) + phi_at(t - h)) / h**2
        np.testing.assert_allclose(s.omega[kk], w_num, rtol=1e-7)
        np.testing.assert_allclose(s.eps[kk], e_num, rtol=1e-4)


def test_unreachable_point_names_k():
    far = PaperCase(x0=14.0)  # |AC| = sqrt(14^2 + 9) > 11 at k = 0
    with pytest.raises(UnreachableError) as info:
        paper_path(far)
    assert info.value.k == 0 and "k = 0" in str(info.value)
    with pytest.raises(UnreachableError) as info:
        ik_numeric(np.array([10.0, 20.0]), np.array([3.0, 3.0]), ab=6, bc=5, k=np.array([7, 8]))
    assert info.value.k == 8
