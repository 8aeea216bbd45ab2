"""The paper's second speed law (eq. 16) as the trajectory ``paper-speed-law``, and every row of both
trajectories: finite, or honestly undefined with its samples named.

Eq. 16 is recomputed here from scratch: the path of C as Appendix step 1 prints it, the elbow-up
inverse kinematics by the law of cosines (not dynval's IK), the signs of the steps, eq. 17's
differences.
"""

import json
import math

import numpy as np
import pytest

from dynval.cli import main
from dynval.paper.path import paper_path, speed_law_samplings, speed_law_summary


def printed_path():
    k = np.arange(101)
    return k, np.where(k <= 50, 10 - 0.05 * k, 7.5), np.where(k <= 50, 3.0, 3 + 0.05 * (k - 50))


def elbow_up_angles(xc, yc, l1=6.0, l2=5.0):
    """Absolute link angles by the law of cosines; B above the line A-C."""
    d = np.hypot(xc, yc)
    alpha = np.arccos((l1**2 + d**2 - l2**2) / (2 * l1 * d))  # angle at A between AC and AB
    phi1 = np.arctan2(yc, xc) + alpha
    xb, yb = l1 * np.cos(phi1), l1 * np.sin(phi1)
    return np.stack([phi1, np.arctan2(yc - yb, xc - xb)], axis=1)


@pytest.fixture(scope="module")
def law():
    return speed_law_samplings()


def test_paper_fd_samples_are_eq16_with_path_positions(law):
    s = law["paper-fd"]
    assert s.name == "paper-speed-law" and s.sampling == "paper-fd" and s.n == 101
    _, xc, yc = printed_path()
    phi = elbow_up_angles(xc, yc)
    np.testing.assert_allclose(s.phi, phi, atol=1e-12)
    omega = np.zeros((101, 2))
    eps = np.zeros((101, 2))
    for k in range(1, 101):
        for i, w in enumerate((5.0, 3.0)):
            step = phi[k, i] - phi[k - 1, i]
            omega[k, i] = 0.0 if step == 0 else math.copysign(w, step)
        eps[k] = 50.0 * (omega[k] - omega[k - 1])
    np.testing.assert_array_equal(s.omega, omega)
    np.testing.assert_allclose(s.eps, eps, atol=1e-12)
    # the relative coordinates Pinocchio gets are q2 = phi2 - phi1, and likewise for the derivatives
    np.testing.assert_allclose(s.q, np.stack([phi[:, 0], phi[:, 1] - phi[:, 0]], 1), atol=1e-12)
    np.testing.assert_allclose(s.v, np.stack([omega[:, 0], omega[:, 1] - omega[:, 0]], 1), atol=1e-12)
    np.testing.assert_allclose(s.a, np.stack([eps[:, 0], eps[:, 1] - eps[:, 0]], 1), atol=1e-12)
    assert s.a_defined.all()
    # what the law does on this path: phi1 rises all the way but the last step, phi2 falls then rises
    assert list(np.unique(omega[1:100, 0])) == [5.0] and omega[100, 0] == -5.0
    assert set(omega[1:51, 1]) == {-3.0} and set(omega[51:, 1]) == {3.0}


def test_exact_sampling_is_the_motion_along_the_path(law):
    """Same positions, so their exact derivatives are the path's: paper-path's exact samples."""
    e, ref = law["exact"], paper_path(sampling="exact")
    assert e.name == "paper-speed-law" and e.sampling == "exact"
    for a in ("q", "v", "a", "a_defined", "phi", "omega"):
        np.testing.assert_array_equal(getattr(e, a), getattr(ref, a))
    np.testing.assert_array_equal(e.q, law["paper-fd"].q)


def test_integrated_speeds_take_c_far_from_the_path(law):
    """phi_k = phi_k-1 + omega_k / FV from phi_0 (eq. 17 inverted), C by forward kinematics."""
    _, xc, yc = printed_path()
    phi0 = elbow_up_angles(xc, yc)[0]
    w = law["paper-fd"].omega
    phi = phi0 + np.cumsum(w, axis=0) * 0.02
    cx = 6 * np.cos(phi[:, 0]) + 5 * np.cos(phi[:, 1])
    cy = 6 * np.sin(phi[:, 0]) + 5 * np.sin(phi[:, 1])
    dev = np.hypot(cx - xc, cy - yc)
    np.testing.assert_allclose(law["paper-fd"].case["deviation_integrated"], dev, atol=1e-12)
    summary = speed_law_summary()
    assert summary["c_deviation_integrated_max_m"] == pytest.approx(dev.max(), abs=1e-12)
    assert summary["k_at_max"] == int(np.argmax(dev))
    # one step at 5 rad/s is 0.1 rad of link 1: C leaves the path at once, by more than the path's own step
    assert dev[1] > 0.05 and dev.max() > 10.0


@pytest.fixture(scope="module")
def studies():
    from dynval.paper.study import paper_study

    return {t: paper_study(trajectory=t) for t in ("paper-path", "paper-speed-law")}


@pytest.mark.parametrize("trajectory", ["paper-path", "paper-speed-law"])
def test_every_row_is_finite_or_undefined_with_its_samples(studies, trajectory):
    from dynval.methods import METHODS
    from dynval.references import default_references

    study = studies[trajectory]
    assert study.trajectory == trajectory
    assert study.rows
    for r in study.rows:
        where = (r.quantity, r.source, r.variant, r.reference, r.sampling, r.coordinates)
        if r.verdict == "undefined":
            assert len(r.undefined_at) > 0, where
            assert r.max_abs_error is None or math.isfinite(r.max_abs_error), where
            assert all(isinstance(k, int) and 0 <= k <= 100 for k in r.undefined_at), where
        else:
            assert r.verdict in ("pass", "fail"), where
            assert r.max_abs_error is not None and math.isfinite(r.max_abs_error), where
            assert math.isfinite(r.rms_error) and r.samples_compared > 0, where
    # every method that applies shows every one of its variants; every reference that applies has rows
    for mid, spec in METHODS.items():
        if mid in study.notes:
            continue
        assert {r.variant for r in study.rows if r.source == mid} == set(spec.variants), mid
    for rid in default_references():  # the references a study runs when it names none
        if rid in study.notes:
            continue
        assert any(r.reference == rid for r in study.rows), rid
    # the forward-dynamics references are compared with the paper's omega^D as well as with their plan
    assert any(r.reference.startswith("aba-") and r.source not in ("plan",) and r.quantity == "omega1"
               for r in study.rows) or not ({"method1", "method2"} & set(METHODS))


def test_cli_runs_the_speed_law(tmp_path):
    out = tmp_path / "law"
    code = main(["paper", "--out", str(out), "--trajectory", "paper-speed-law", "--methods", "kinetostatics",
                 "--references", "rnea,aba-paper-torques", "--no-figures"])
    assert code == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["trajectory"]["name"] == "paper-speed-law"
    assert doc["meta"]["speed_law"]["c_deviation_integrated_max_m"] > 10.0
    drift = [r for r in doc["rows"] if r["source"] == "plan" and r["quantity"] == "xC"]
    assert len(drift) == 1 and drift[0]["reference"] == "aba-paper-torques" and drift[0]["max_abs_error"] > 0.1
    assert ",xC,m,plan,path,paper-fd,absolute," in (out / "series.csv").read_text()
