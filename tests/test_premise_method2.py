"""Method 2's premise (eq. 3 as an ODE), checked by its own equation and by the physics it implies.

Eq. 3's residual is computed here from the printed equation, with the accelerations taken as the time
derivative of the solution itself (central differences on a fine grid), not from the code's eps.
Eq. 2 with no base reaction means the centre of mass falls freely: m*r_com must be a parabola with
acceleration (0, -((m1 + m2)*g*cg + RT)), reaching the edge of its reach |m*r_com| = A1 + B2 (arm
stretched) where the integration has to stop.
"""

from __future__ import annotations

import numpy as np
import pytest

from closed_form_2r import paper_parameters

RT = 500.0
G0 = 9.81


def eq3_residual(phi, omega, eps, mp, *, cg, magnitude=False):
    """Eq. 3 as printed (row 2 with (m1 + m2)*g*cg), LHS - RHS, N; or with ``magnitude`` the sum of
    the absolute values of its terms (the size of what cancels)."""
    m1, m2, S1, S2, l1 = mp["m1"], mp["m2"], mp["a1"], mp["a2"], mp["l1"]
    c1, s1, c2, s2 = np.cos(phi[:, 0]), np.sin(phi[:, 0]), np.cos(phi[:, 1]), np.sin(phi[:, 1])
    w1, w2, e1, e2 = omega[:, 0], omega[:, 1], eps[:, 0], eps[:, 1]
    rows = ([m1 * S1 * c1 * w1**2, m1 * S1 * s1 * e1, m2 * l1 * c1 * w1**2, m2 * S2 * c2 * w2**2,
             m2 * l1 * s1 * e1, m2 * S2 * s2 * e2],
            [m1 * S1 * s1 * w1**2, -m1 * S1 * c1 * e1, m2 * l1 * s1 * w1**2, m2 * S2 * s2 * w2**2,
             -m2 * l1 * c1 * e1, -m2 * S2 * c2 * e2, -((m1 + m2) * G0 * cg + RT) * np.ones_like(w1)])
    if magnitude:
        return np.stack([sum(np.abs(x) for x in row) for row in rows], axis=1)
    return np.stack([sum(row) for row in rows], axis=1)


def mass_moment(phi, mp):
    """m * r_com = m1*r_S1 + m2*r_S2 (kg*m) and its lengths A1 = m1*S1 + m2*l1, B2 = m2*S2."""
    a1 = mp["m1"] * mp["a1"] + mp["m2"] * mp["l1"]
    b2 = mp["m2"] * mp["a2"]
    return (a1 * np.stack([np.cos(phi[:, 0]), np.sin(phi[:, 0])], axis=1)
            + b2 * np.stack([np.cos(phi[:, 1]), np.sin(phi[:, 1])], axis=1)), a1, b2


def free_fall_start(sol, mp, *, cg):
    """What the centre of mass starts its free fall with: (P, A1, B2) of :func:`mass_moment` along the
    solution, the start index i0, the start velocity V0 = d(m*r_com)/dt at i0 (kg*m/s, from the
    solution's phi and omega) and the constant downward force G = (m1 + m2)*g*cg + RT (N)."""
    P, a1, b2 = mass_moment(sol.phi, mp)
    i0 = sol.start_index
    ph0, w0 = sol.phi[i0], sol.omega[i0]
    V0 = (a1 * np.array([-np.sin(ph0[0]), np.cos(ph0[0])]) * w0[0]
          + b2 * np.array([-np.sin(ph0[1]), np.cos(ph0[1])]) * w0[1])
    G = (mp["m1"] + mp["m2"]) * G0 * cg + RT
    return P, a1, b2, i0, V0, G


@pytest.fixture(scope="module", params=[1, 0], ids=["cg1", "cg0"])
def premise_case(request):
    from dynval.methods.planar2r import Planar2R
    from dynval.paper.path import paper_path
    from dynval.references.premise_method2 import solve_premise
    from dynval.robots import load_robot

    cg = request.param
    robot = load_robot("paper-2r", model="literal")
    p = Planar2R.from_robot(robot)
    fd = paper_path(sampling="paper-fd")
    # the sample times and, around each, t +- h and t +- 2h for the derivatives of the solution
    hstep = 1e-4
    fine = np.sort(np.concatenate([fd.t + j * hstep for j in (-2, -1, 0, 1, 2)]))
    start = int(np.argmin(np.abs(fine - fd.t[1])))
    sol = solve_premise(p, fine, fd.phi[1], fd.omega[1], gy=-G0 * cg, rt=RT, start_index=start)
    return {"cg": cg, "fd": fd, "p": p, "sol": sol, "fine": fine, "h": hstep, "mp": paper_parameters("literal")}


def _derivative(x, c, h):
    """Richardson-extrapolated central difference at the indices c of a grid with steps h: O(h^4)."""
    d1 = (x[c + 1] - x[c - 1]) / (2 * h)
    d2 = (x[c + 2] - x[c - 2]) / (4 * h)
    return (4 * d1 - d2) / 3


def test_solution_satisfies_eq3_with_its_own_derivatives(premise_case):
    sol, fine, h, mp, cg = (premise_case[k] for k in ("sol", "fine", "h", "mp", "cg"))
    centre = np.arange(2, len(fine) - 2, 5)  # every sample time (the middle of each t-2h ... t+2h group)
    ok = np.all([sol.defined[centre + j] for j in (-2, -1, 0, 1, 2)], axis=0)
    c = centre[ok]
    assert len(c) >= 40
    eps_num = _derivative(sol.omega, c, h)
    omega_num = _derivative(sol.phi, c, h)
    scale = (mp["m1"] + mp["m2"]) * G0 * cg + RT
    res = eq3_residual(sol.phi[c], sol.omega[c], eps_num, mp, cg=cg)
    size = eq3_residual(sol.phi[c], sol.omega[c], eps_num, mp, cg=cg, magnitude=True).max(axis=1, keepdims=True)
    assert np.all(size >= scale)
    assert np.max(np.abs(res) / size) < 1e-6
    np.testing.assert_allclose(omega_num, sol.omega[c], rtol=1e-6, atol=1e-8)
    # with the reference's own eps the printed equation holds to round-off everywhere it is defined
    res_own = eq3_residual(sol.phi[sol.defined], sol.omega[sol.defined], sol.eps[sol.defined], mp, cg=cg)
    assert np.max(np.abs(res_own)) / scale < 1e-10


def test_centre_of_mass_falls_freely(premise_case):
    sol, fine, mp, cg = (premise_case[k] for k in ("sol", "fine", "mp", "cg"))
    P, a1, b2, i0, V0, G = free_fall_start(sol, mp, cg=cg)
    tau = fine - fine[i0]
    parabola = P[i0] + np.outer(tau, V0) + np.outer(tau**2 / 2, [0.0, -G])
    d = sol.defined
    np.testing.assert_allclose(P[d], parabola[d], rtol=0, atol=1e-8 * (a1 + b2))


def test_integration_stops_where_the_arm_would_have_to_stretch(premise_case):
    from scipy.optimize import brentq

    from dynval.references.premise_method2 import COND_MAX

    sol, fine, mp, cg = (premise_case[k] for k in ("sol", "fine", "mp", "cg"))
    P, a1, b2, i0, V0, G = free_fall_start(sol, mp, cg=cg)

    def radius_gap(tt):
        tau = tt - fine[i0]
        q = P[i0] + tau * V0 + np.array([0.0, -G]) * tau**2 / 2
        return np.hypot(*q) - (a1 + b2)

    grid = np.linspace(fine[i0], fine[-1], 2001)
    gaps = np.array([radius_gap(x) for x in grid])
    j = int(np.argmax(gaps > 0))
    assert gaps[j] > 0, "the freely falling centre of mass never leaves the arm's reach"
    t_reach = brentq(radius_gap, grid[j - 1], grid[j], xtol=1e-14)
    assert sol.t_stop is not None and sol.t_stop <= t_reach
    assert t_reach - sol.t_stop < 1e-4
    assert sol.cond_stop == pytest.approx(COND_MAX, rel=1e-3)
    assert np.cos(sol.q2_stop) > 0.99  # stretched: phi2 - phi1 near 0
    after = fine > sol.t_stop
    assert not sol.defined[after].any() and sol.defined[~after].all()
    assert np.all(np.isfinite(sol.omega)) and np.all(np.isfinite(sol.eps))


def test_premise_series_and_rows(paper_samples):
    from dynval.paper.study import paper_study

    study = paper_study(methods=["method2"], references=["premise", "rnea"])
    mine = [s for s in study.series if s.source == "premise" and s.variant == "method2"]
    assert {(s.quantity, s.sampling) for s in mine} == {(q, smp) for q in ("omega1", "omega2", "eps1", "eps2")
                                                        for smp in ("paper-fd", "exact")}
    for s in mine:
        assert s.applies_to == ("method2",) and s.coordinates == "absolute"
        assert s.defined[:42].all() and not s.defined[42:].any()  # the paper-fd and exact starts both stop at k 41..42
        assert "stops at t = 0.82" in s.why_undefined and "condition number" in s.why_undefined
        # the start state is the samples' own k = 1 state
        if s.quantity.startswith("omega"):
            i = int(s.quantity[-1]) - 1
            assert s.values[1] == pytest.approx(paper_samples[s.sampling].omega[1, i], abs=1e-12)
    rows = [r for r in study.rows if r.source == "method2" and r.reference == "premise"]
    variants = {r.variant for r in rows}
    assert variants == {"omega", "omega-mean", "omega-mean-no-k0", "omega-mean-time"}
    for r in rows:
        assert r.verdict == "undefined" and r.undefined_at[0] == 42 and r.max_abs_error is not None
        assert np.isfinite(r.max_abs_error) and "stops at t" in r.note
