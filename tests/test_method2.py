"""Method 2 (section 2.2, eqs. 2-5): eq. 5 re-derived from eq. 3 with sympy, eq. 3 checked against
eq. 2 and Newton's law, and the implementation checked against the derivation on the paper's path.

Everything symbolic is typed here from the paper's text, not taken from dynval.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

# ---------------------------------------------------------------------------------------------
# Symbols. c_i, s_i are cos/sin of the absolute angles phi_i; S1 = AS1, S2 = BS2, l1 = AB.
m1, m2, S1, S2, l1, g, cg, RT, FV = sp.symbols("m1 m2 S1 S2 l1 g cg RT FV", positive=True)
w1, w2, e1, e2, d1, d2, h = sp.symbols("w1 w2 e1 e2 d1 d2 h", real=True)
c1, s1, c2, s2 = sp.symbols("c1 s1 c2 s2", real=True)


def eq3_printed(w1, w2, e1, e2, *, gravity):
    """Eq. 3 as printed, each row as LHS - RHS. ``gravity`` is the printed (m1 + m2)*g (or g*cg)."""
    row1 = (m1 * S1 * c1 * w1**2 + m1 * S1 * s1 * e1 + m2 * l1 * c1 * w1**2 + m2 * S2 * c2 * w2**2
            + m2 * l1 * s1 * e1 + m2 * S2 * s2 * e2)
    row2 = (m1 * S1 * s1 * w1**2 - m1 * S1 * c1 * e1 + m2 * l1 * s1 * w1**2 + m2 * S2 * s2 * w2**2
            - m2 * l1 * c1 * e1 - m2 * S2 * c2 * e2) - (gravity + RT)
    return row1, row2


def eq5_printed(*, close_early: bool = True):
    """Eq. 5's N1, n1, N2, n2 typed from the paper, with (m1*s1 + m2*AB) read as (m1*S1 + m2*l1) and
    m2*s2 (in N2, n2) as m2*S2. ``close_early``: the unbalanced bracket of the second term of N1 (N2)
    closes right after FV*c2 (FV*c1); otherwise it closes at the end of the term, as the print has
    its only closing bracket."""
    G = (m1 + m2) * g * cg + RT
    A = m1 * S1 + m2 * l1
    if close_early:
        second1 = c2 * (2 * w2 * s2 - FV * c2) - s2 * (2 * w2 * c2 + FV * s2)
        second2 = c2 * (2 * w1 * s1 - FV * c1) - s2 * (2 * w1 * c1 + FV * s1)
    else:
        second1 = c2 * (2 * w2 * s2 - FV * c2 - s2 * (2 * w2 * c2 + FV * s2))
        second2 = c2 * (2 * w1 * s1 - FV * c1 - s2 * (2 * w1 * c1 + FV * s1))
    N1 = (w1**2 * A * (c1 * (2 * w2 * s2 - FV * c2) - s1 * (2 * w2 * c2 + FV * s2))
          + m2 * S2 * w2**2 * second1 + G * (2 * w2 * c2 + FV * s2))
    n1 = A * ((2 * w1 * c1 + FV * s1) * (FV * c2 - 2 * w2 * s2) + (2 * w1 * s1 - FV * c1) * (2 * w2 * c2 + FV * s2))
    N2 = (w1**2 * A * (c1 * (2 * w1 * s1 - FV * c1) - s1 * (2 * w1 * c1 + FV * s1))
          + m2 * S2 * w2**2 * second2 + G * (2 * w1 * c1 + FV * s1))
    n2 = m2 * S2 * ((2 * w2 * c2 + FV * s2) * (FV * c1 - 2 * w1 * s1) + (2 * w2 * s2 - FV * c2) * (2 * w1 * c1 + FV * s1))
    return N1, n1, N2, n2


@pytest.fixture(scope="module")
def derivation():
    """Eq. 3 linearized: omega -> omega + h*d, eps -> FV*h*d, first order in h; Cramer's rule."""
    rows = eq3_printed(w1 + h * d1, w2 + h * d2, FV * h * d1, FV * h * d2, gravity=(m1 + m2) * g * cg)
    # keep the terms of order 0 and 1 in h (drop d_omega^2), then h = 1: a linear system in (d1, d2)
    eqs = [sum(sp.Poly(sp.expand(row), h).coeff_monomial(h**j) for j in (0, 1)) for row in rows]
    A, b = sp.linear_eq_to_matrix(eqs, [d1, d2])
    det = sp.expand(A.det())
    num1 = sp.expand(sp.Matrix([[b[0], A[0, 1]], [b[1], A[1, 1]]]).det())
    num2 = sp.expand(sp.Matrix([[A[0, 0], b[0]], [A[1, 0], b[1]]]).det())
    return {"A": A, "b": b, "det": det, "num1": num1, "num2": num2}


def test_linearization_keeps_first_order_only(derivation):
    # the coefficients of d1, d2 are those of eq. 3's d(omega^2) = 2*omega*d_omega and eps = FV*d_omega
    A = derivation["A"]
    assert sp.expand(A[0, 0] - (m1 * S1 + m2 * l1) * (2 * w1 * c1 + FV * s1)) == 0
    assert sp.expand(A[1, 1] - m2 * S2 * (2 * w2 * s2 - FV * c2)) == 0
    assert all(sp.Poly(a, d1, d2).total_degree() <= 0 for a in A)


def test_eq5_is_cramer_on_linearized_eq3_under_the_bracket_reading(derivation):
    N1, n1, N2, n2 = eq5_printed(close_early=True)
    det, num1, num2 = derivation["det"], derivation["num1"], derivation["num2"]
    # N1/n1 == num1/det and N2/n2 == num2/det as polynomial identities (no trigonometric identity used)
    assert sp.expand(N1 * det - num1 * n1) == 0
    assert sp.expand(N2 * det - num2 * n2) == 0
    # and n1, n2 are the determinant up to the factors m2*S2, (m1*S1 + m2*l1): they vanish together
    assert sp.expand(n1 * m2 * S2 + det) == 0
    assert sp.expand(n2 * (m1 * S1 + m2 * l1) - det) == 0


def test_the_other_bracket_reading_does_not_give_cramer(derivation):
    N1, n1, N2, n2 = eq5_printed(close_early=False)
    det, num1, num2 = derivation["det"], derivation["num1"], derivation["num2"]
    assert sp.expand(N1 * det - num1 * n1) != 0
    assert sp.expand(N2 * det - num2 * n2) != 0


def test_reading_s1_as_sin_phi1_does_not_give_cramer(derivation):
    # (m1*s1 + m2*AB) with s1 = sin(phi1) instead of the distance AS1
    N1, n1, _, _ = eq5_printed(close_early=True)
    wrong_N1 = N1.subs(m1 * S1 + m2 * l1, m1 * s1 + m2 * l1)
    wrong_n1 = n1.subs(m1 * S1 + m2 * l1, m1 * s1 + m2 * l1)
    assert sp.expand(wrong_N1 * derivation["det"] - derivation["num1"] * wrong_n1) != 0


# ---------------------------------------------------------------------------------------------
# Eq. 3 against eq. 2 and against Newton's law for the two links.

t = sp.symbols("t", real=True)
phi1, phi2 = sp.Function("phi1")(t), sp.Function("phi2")(t)


def _to_symbols(expr):
    """Replace phi'' -> e, phi' -> w, cos/sin phi -> c/s."""
    rep = {sp.Derivative(phi1, (t, 2)): e1, sp.Derivative(phi2, (t, 2)): e2}
    expr = expr.subs(rep).subs({sp.Derivative(phi1, t): w1, sp.Derivative(phi2, t): w2})
    return sp.expand(expr.subs({sp.cos(phi1): c1, sp.sin(phi1): s1, sp.cos(phi2): c2, sp.sin(phi2): s2}))


@pytest.fixture(scope="module")
def newton():
    """Accelerations of S1 and S2 by differentiating their positions; inertia forces as Appendix step 6."""
    rS1 = sp.Matrix([S1 * sp.cos(phi1), S1 * sp.sin(phi1)])
    rS2 = sp.Matrix([l1 * sp.cos(phi1) + S2 * sp.cos(phi2), l1 * sp.sin(phi1) + S2 * sp.sin(phi2)])
    aS1 = rS1.diff(t, 2).applyfunc(_to_symbols)
    aS2 = rS2.diff(t, 2).applyfunc(_to_symbols)
    weight = sp.Matrix([0, -g * cg])
    load = sp.Matrix([0, -RT])  # RT: a -y force at C
    Fi1 = -m1 * aS1 + m1 * weight  # inertia force + weight (F^i of eq. 2)
    Fi2 = -m2 * aS2 + m2 * weight
    # Newton for the two links together: m1 aS1 + m2 aS2 = RA + weights + load
    RA = m1 * aS1 + m2 * aS2 - (m1 + m2) * weight - load
    return {"Fi1": Fi1, "Fi2": Fi2, "RA": RA}


def test_eq3_is_eq2_written_out_with_g_times_cg(newton):
    Fi1, Fi2 = newton["Fi1"], newton["Fi2"]
    eq2x = Fi1[0] + Fi2[0]                 # sum Fx = 0
    eq2y = Fi1[1] + Fi2[1] - RT            # sum Fy - RT = 0
    row1, row2 = eq3_printed(w1, w2, e1, e2, gravity=(m1 + m2) * g * cg)
    assert sp.expand(row1 - eq2x) == 0
    assert sp.expand(row2 - eq2y) == 0


def test_printed_eq3_lacks_cg_it_is_the_cg_1_case(newton):
    Fi1, Fi2 = newton["Fi1"], newton["Fi2"]
    _, row2 = eq3_printed(w1, w2, e1, e2, gravity=(m1 + m2) * g)
    diff = sp.expand(row2 - (Fi1[1] + Fi2[1] - RT))
    assert diff != 0
    assert sp.expand(diff - (m1 + m2) * g * (cg - 1)) == 0


def test_eq2_is_the_statement_that_the_base_reaction_is_zero(newton):
    Fi1, Fi2, RA = newton["Fi1"], newton["Fi2"], newton["RA"]
    assert sp.expand(Fi1[0] + Fi2[0] + RA[0]) == 0
    assert sp.expand(Fi1[1] + Fi2[1] - RT + RA[1]) == 0


# ---------------------------------------------------------------------------------------------
# The implementation against the sympy solution, on the paper's path.

@pytest.fixture(scope="module")
def cramer_numeric(derivation):
    args = (m1, m2, S1, S2, l1, g, cg, RT, FV, w1, w2, c1, s1, c2, s2)
    f1 = sp.lambdify(args, derivation["num1"] / derivation["det"], "numpy")
    f2 = sp.lambdify(args, derivation["num2"] / derivation["det"], "numpy")

    def solve(phi, omega, *, model_params, cg_value, rt, fv):
        mp = model_params
        vals = (mp["m1"], mp["m2"], mp["a1"], mp["a2"], mp["l1"], 9.81, cg_value, rt, fv, omega[:, 0], omega[:, 1],
                np.cos(phi[:, 0]), np.sin(phi[:, 0]), np.cos(phi[:, 1]), np.sin(phi[:, 1]))
        return np.stack([f1(*vals), f2(*vals)], axis=1)

    return solve


@pytest.mark.parametrize("cg_value", [1, 0])
def test_implementation_matches_the_derivation_on_the_paper_path(paper_robot, paper_samples, cramer_numeric, cg_value):
    from closed_form_2r import paper_parameters
    from dynval.methods import METHODS
    from dynval.paper.case import PAPER

    fd = paper_samples["paper-fd"]
    mp = paper_parameters(paper_robot.model_label)
    dw = cramer_numeric(fd.phi, fd.omega, model_params=mp, cg_value=cg_value, rt=500.0, fv=50.0)
    settings = PAPER.settings(cg=cg_value)
    spec = METHODS["method2"]
    assert {"omega", "omega-mean"} <= set(spec.variants)
    midrange = (fd.omega.max(axis=0) + fd.omega.min(axis=0)) / 2.0
    time_mean = fd.omega.mean(axis=0)
    no_k0 = (fd.omega[1:].max(axis=0) + fd.omega[1:].min(axis=0)) / 2.0
    bases = {"omega": fd.omega, "omega-mean": midrange, "omega-mean-no-k0": no_k0, "omega-mean-time": time_mean}
    assert set(spec.variants) == set(bases)
    for variant in spec.variants:
        series = {s.quantity: s for s in spec.run(paper_robot, fd, variant=variant, settings=settings)}
        expected = bases[variant] + dw
        for i in (0, 1):
            got = series[f"omega{i + 1}"]
            assert got.defined.all() and got.coordinates == "absolute" and got.unit == "rad/s"
            np.testing.assert_allclose(got.values, expected[:, i], rtol=1e-11, atol=1e-12)
            # eps^D: backward difference of omega^D at FV = 1/dt, eps_0 = 0
            eps = np.concatenate([[0.0], np.diff(expected[:, i]) * 50.0])
            np.testing.assert_allclose(series[f"eps{i + 1}"].values, eps, rtol=1e-9, atol=1e-9)
        # the premise of eq. 2 emitted as the method's own base reaction
        assert np.all(series["RAx"].values == 0.0) and np.all(series["RAy"].values == 0.0)
        assert series["RAx"].variant == variant and series["RAx"].unit == "N"


def test_singular_system_is_undefined_not_nan(paper_robot):
    from dynval.methods import METHODS
    from dynval.paper.case import PAPER
    from dynval.trajectories import Samples
    from dynval.coordinates import absolute_to_relative

    # at rest the system's determinant is FV^2 * A1 * B2 * sin(phi2 - phi1): zero when the arm is stretched
    phi = np.array([[0.3, -0.2], [0.3, 0.1], [0.5, 0.5], [0.4, 0.0], [0.4, -0.3]])
    omega = np.zeros_like(phi)
    k = np.arange(5)
    smp = Samples(name="stretched", sampling="paper-fd", k=k, t=k / 50.0, q=absolute_to_relative(phi),
                  v=absolute_to_relative(omega), a=np.zeros_like(phi), a_defined=np.ones(5, bool),
                  coordinates="relative", phi=phi, omega=omega, eps=np.zeros_like(phi))
    series = {s.quantity: s for s in METHODS["method2"].run(paper_robot, smp, variant="omega", settings=PAPER.settings())}
    assert series["omega1"].undefined_k == [2] and series["omega2"].undefined_k == [2]
    assert series["eps1"].undefined_k == [2, 3]
    assert "singular" in series["omega1"].why_undefined
    assert np.all(np.isfinite(series["omega1"].values)) and np.all(np.isfinite(series["eps2"].values))


def test_unknown_variant_is_a_settings_error(paper_robot, paper_samples):
    from dynval.errors import SettingsError
    from dynval.methods import METHODS
    from dynval.paper.case import PAPER

    with pytest.raises(SettingsError, match="unknown variant"):
        METHODS["method2"].run(paper_robot, paper_samples["paper-fd"], variant="omega-median", settings=PAPER.settings())
