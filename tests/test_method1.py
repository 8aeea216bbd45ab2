"""Method 1 (section 2.1, eq. 1, Appendix A step 7) against the paper's formulas redone here and CRBA.

The expected values are computed in this file from the paper's own printed formulas (Appendix steps
4, 5 and 7, written out term by term from the point velocities) or from Pinocchio's mass matrix, never
from dynval's Method 1 code.
"""

from __future__ import annotations

import numpy as np
import pytest

from closed_form_2r import paper_parameters


def appendix_two_t_terms(phi, omega, par):
    """The Appendix's numerators: m1*|vS1|^2, m2*|vS2|^2 written out from XS11, YS11, XS21, YS21 (step 5)."""
    ab, bc = par["l1"], par["l2"]
    f1, f2 = phi[:, 0], phi[:, 1]
    w1, w2 = omega[:, 0], omega[:, 1]
    xs11 = -ab / 2 * np.sin(f1) * w1
    ys11 = ab / 2 * np.cos(f1) * w1
    xb1 = -ab * np.sin(f1) * w1
    yb1 = ab * np.cos(f1) * w1
    xs21 = xb1 - bc / 2 * np.sin(f2) * w2
    ys21 = yb1 + bc / 2 * np.cos(f2) * w2
    return par["m1"] * (xs11**2 + ys11**2), par["m2"] * (xs21**2 + ys21**2)


def appendix_step7(phi, omega, par, fv):
    """Appendix step 7 exactly as printed: JAred, JBred, omega1D, omega2D, eps1D, eps2D."""
    t1, t2 = appendix_two_t_terms(phi, omega, par)
    w1, w2 = omega[:, 0], omega[:, 1]
    med = lambda x: (np.max(x) + np.min(x)) / 2  # noqa: E731  the Appendix's med()
    ja = par["I1"] + (t1 + par["I2"] * w2**2 + t2) / med(w1) ** 2
    jb = par["I2"] + (t1 + par["I1"] * w1**2 + t2) / med(w2) ** 2
    w1d = np.sqrt(med(ja)) * w1 / np.sqrt(ja)
    w2d = np.sqrt(med(jb)) * w2 / np.sqrt(jb)
    e1d = np.concatenate([[0.0], (w1d[1:] - w1d[:-1]) * fv])
    e2d = np.concatenate([[0.0], (w2d[1:] - w2d[:-1]) * fv])
    return {"Jred1": ja, "Jred2": jb, "omega1": w1d, "omega2": w2d, "eps1": e1d, "eps2": e2d}


def crba_two_t(model, q, v):
    import pinocchio as pin

    data = model.createData()
    out = np.empty(len(q))
    for i in range(len(q)):
        m = np.array(pin.crba(model, data, q[i]))
        m = np.triu(m) + np.triu(m, 1).T
        out[i] = v[i] @ m @ v[i]
    return out


@pytest.fixture(scope="module")
def method1_series(paper_robot, paper_samples):
    from dynval.methods import METHODS

    spec = METHODS["method1"]
    fd = paper_samples[spec.sampling]
    return {v: {s.quantity: s for s in spec.run(paper_robot, fd, variant=v, settings=None)} for v in spec.variants}


def test_appendix_reading_is_step7_term_by_term(paper_robot, paper_samples, method1_series):
    """med-midrange-inst is Appendix step 7 as printed, on the paper's backward differences."""
    from dynval.paper.case import PAPER

    fd = paper_samples["paper-fd"]
    expected = appendix_step7(fd.phi, fd.omega, paper_parameters(paper_robot.model_label), PAPER.fv)
    got = method1_series["med-midrange-inst"]
    for name, values in expected.items():
        s = got[name]
        assert s.coordinates == "absolute"
        assert s.defined.all(), name
        np.testing.assert_allclose(s.values, values, rtol=1e-12, atol=1e-12 * np.max(np.abs(values)), err_msg=name)


def test_identity_jstar_equals_js_plus_fraction_and_2t_over_omega2(paper_robot, paper_samples, method1_series):
    """J*_i = JS_i + (2T - JS_i w_i^2)/den_i^2, and with den = inst, J*_i = 2T/w_i^2 (2T from pin.crba)."""
    fd = paper_samples["paper-fd"]
    par = paper_parameters(paper_robot.model_label)
    t1, t2 = appendix_two_t_terms(fd.phi, fd.omega, par)
    w = fd.omega
    two_t_terms = t1 + t2 + par["I1"] * w[:, 0] ** 2 + par["I2"] * w[:, 1] ** 2
    two_t_crba = crba_two_t(paper_robot.model, fd.q, fd.v)
    # the Appendix's point velocities and the mass matrix give the same energy on the same samples
    np.testing.assert_allclose(two_t_terms, two_t_crba, rtol=1e-12, atol=1e-9)
    js = (par["I1"], par["I2"])
    for name, series in method1_series.items():
        den_kind, avg = name.split("-")[0], name[len(name.split("-")[0]) + 1:name.rfind("-")]
        for i in range(2):
            jred = series[f"Jred{i + 1}"]
            if den_kind == "inst":
                ok = w[:, i] != 0
                np.testing.assert_array_equal(jred.defined, ok)  # undefined exactly at w_i = 0 (k = 0)
                np.testing.assert_allclose(jred.values[ok], two_t_crba[ok] / w[ok, i] ** 2, rtol=1e-11,
                                           err_msg=f"{name} Jred{i + 1}")
            else:
                x = w[:, i] if avg != "midrange-no-k0" else w[1:, i]
                den = np.mean(x) if avg == "mean" else (np.max(x) + np.min(x)) / 2
                expected = js[i] + (two_t_terms - js[i] * w[:, i] ** 2) / den**2
                assert jred.defined.all()
                np.testing.assert_allclose(jred.values, expected, rtol=1e-12, err_msg=f"{name} Jred{i + 1}")


def test_eq15_energy_balance_of_inst_readings(paper_samples, method1_series):
    """With J* = 2T/w^2 (den = inst), eq. 15's J*·(w^D)^2 = J*_med·num^2 holds sample by sample."""
    fd = paper_samples["paper-fd"]
    for name, series in method1_series.items():
        if not name.startswith("inst-") or not name.endswith("-inst"):
            continue
        for i in range(2):
            jred, wd = series[f"Jred{i + 1}"], series[f"omega{i + 1}"]
            ok = wd.defined
            jv = jred.values[ok]
            avg = name[len("inst-"):-len("-inst")]
            pool = jv if avg != "midrange-no-k0" else jred.values[jred.defined & (fd.k > 0)]
            jmed = np.mean(pool) if avg == "mean" else (np.max(pool) + np.min(pool)) / 2
            np.testing.assert_allclose(jv * wd.values[ok] ** 2, jmed * fd.omega[ok, i] ** 2, rtol=1e-11)


def test_twelve_variants_present_and_parse():
    from dynval.errors import SettingsError
    from dynval.methods import METHODS
    from dynval.methods.method1 import VARIANTS, Method1Variant

    expected = {f"{d}-{a}-{n}" for d in ("med", "inst") for a in ("midrange", "midrange-no-k0", "mean")
                for n in ("inst", "mean")}
    assert set(VARIANTS) == expected and len(VARIANTS) == 12
    assert VARIANTS[0] == "med-midrange-inst"
    assert METHODS["method1"].variants == VARIANTS
    for name in VARIANTS:
        assert str(Method1Variant.parse(name)) == name
    for bad in ("", "med", "med-midrange", "avg-midrange-inst", "med-median-inst", "med-midrange-inst-x",
                "med-midrange-no-k1-inst"):
        with pytest.raises(SettingsError):
            Method1Variant.parse(bad)


def test_every_variant_finite_or_undefined_with_samples_named(paper_robot, paper_samples, method1_series):
    fd = paper_samples["paper-fd"]
    for name, series in method1_series.items():
        assert set(series) == {"T", "Jred1", "Jred2", "omega1", "omega2", "eps1", "eps2"}, name
        for s in series.values():
            assert s.source == "method1" and s.variant == name and s.sampling == "paper-fd"
            assert np.all(np.isfinite(s.values)), (name, s.quantity)
            if not s.defined.all():
                assert s.why_undefined, (name, s.quantity)
        # where undefined: exactly the k where the element speed is zero (k = 0 on paper-fd), and eps also at
        # the next sample (a backward difference needs both ends)
        for i in range(2):
            zero = fd.omega[:, i] == 0
            if name.startswith("inst-"):
                np.testing.assert_array_equal(~series[f"Jred{i + 1}"].defined, zero)
                np.testing.assert_array_equal(~series[f"omega{i + 1}"].defined, zero)
                np.testing.assert_array_equal(~series[f"eps{i + 1}"].defined, zero | np.roll(zero, 1))
            else:
                assert series[f"omega{i + 1}"].defined.all() and series[f"eps{i + 1}"].defined.all()


def test_zero_midrange_denominator_is_undefined_not_nan():
    """A speed whose midrange is zero (max = -min) has no med-reading J*: every sample undefined, no NaN."""
    from dynval.methods.method1 import method1_core

    omega = np.array([[1.0, 2.0], [-1.0, 1.0], [0.5, 3.0]])
    two_t = np.array([4.0, 3.0, 5.0])
    out = method1_core(two_t, [0.5, 0.25], omega, variant="med-midrange-inst", dt=0.1)
    assert not out["Jred_defined"][:, 0].any() and not out["omega_D_defined"][:, 0].any()
    assert out["Jred_defined"][:, 1].all()
    for key in ("Jred", "omega_D", "eps_D"):
        assert np.all(np.isfinite(out[key]))
    # element 2 by hand: den = (3 + 1)/2 = 2, J* = 0.25 + (2T - 0.25 w^2)/4, w^D = sqrt(Jmid) w / sqrt(J*)
    j2 = 0.25 + (two_t - 0.25 * omega[:, 1] ** 2) / 4.0
    jmid = (j2.max() + j2.min()) / 2
    w2 = np.sqrt(jmid) * omega[:, 1] / np.sqrt(j2)
    np.testing.assert_allclose(out["Jred"][:, 1], j2, rtol=1e-14)
    np.testing.assert_allclose(out["omega_D"][:, 1], w2, rtol=1e-14)
    np.testing.assert_allclose(out["eps_D"][:, 1], [0.0, (w2[1] - w2[0]) / 0.1, (w2[2] - w2[1]) / 0.1], rtol=1e-13)


def test_mean_numerator_reading_by_hand():
    """num = mean: w^D = sqrt(J_med/J*) * mean(w), a signed constant times the inertia ratio."""
    from dynval.methods.method1 import method1_core

    omega = np.array([[2.0], [1.0], [3.0], [2.0]])
    two_t = np.array([8.0, 3.0, 20.0, 9.0])
    out = method1_core(two_t, [1.0], omega, variant="inst-mean-mean", dt=0.5)
    j = two_t / omega[:, 0] ** 2
    np.testing.assert_allclose(out["Jred"][:, 0], j, rtol=1e-14)
    np.testing.assert_allclose(out["omega_D"][:, 0], np.sqrt(j.mean() / j) * omega.mean(), rtol=1e-14)


def test_bad_variant_in_run_is_settings_error(paper_robot, paper_samples):
    from dynval.errors import SettingsError
    from dynval.methods import method1

    with pytest.raises(SettingsError):
        method1.run(paper_robot, paper_samples["paper-fd"], variant="med-midrange", settings=None)


def test_study_rows_for_method1(paper_robot):
    """Every method1 row against crba and its premise is finite, or undefined with its samples named."""
    from dynval.methods.method1 import VARIANTS
    from dynval.paper.study import paper_study

    study = paper_study(model=paper_robot.model_label, methods=["method1"], references=["crba", "premise"])
    rows = [r for r in study.rows if r.source == "method1"]
    have = {(r.variant, r.reference, r.quantity, r.sampling) for r in rows}
    for v in VARIANTS:
        for sampling in ("paper-fd", "exact"):
            for q in ("T", "Jred1", "Jred2"):
                assert (v, "crba", q, sampling) in have
            for q in ("T", "omega1", "omega2", "eps1", "eps2"):
                assert (v, "premise", q, sampling) in have
    for r in rows:
        assert r.verdict in ("pass", "fail", "undefined")
        if r.verdict == "undefined":
            assert r.undefined_at and r.note
        else:
            assert np.isfinite(r.max_abs_error) and np.isfinite(r.rms_error)
    # the inst readings' J* is the exact 2T/w^2 on the same samples
    for r in rows:
        if r.reference == "crba" and r.sampling == "paper-fd" and r.quantity.startswith("Jred") \
                and r.variant.startswith("inst-"):
            assert r.verdict == "undefined" and r.undefined_at == (0,) and r.verdict_where_defined == "pass"
            assert r.max_rel_error < 1e-12


def test_every_reading_of_eq11_and_its_backward_difference(paper_samples, method1_series):
    """w^D = sqrt(J*_med / J*) * num, eps^D its backward difference, with the averages redone here.

    J* itself is checked above; here the AVG reading of J*_med and of the numerator is redone from the
    printed definitions (midrange (max+min)/2 over all k, over k >= 1, or the sample mean).
    """
    fd = paper_samples["paper-fd"]

    def avg(x, kind):
        if kind == "midrange-no-k0":
            x = x[1:]
        return np.mean(x) if kind == "mean" else (np.max(x) + np.min(x)) / 2

    for name, series in method1_series.items():
        den_kind, rest = name.split("-", 1)
        kind, num_kind = rest.rsplit("-", 1)
        for i in range(2):
            jr = series[f"Jred{i + 1}"]
            keep = jr.defined & ((fd.k > 0) if kind == "midrange-no-k0" else True)
            pool = jr.values[keep]  # J* where it exists (without k = 0 for midrange-no-k0)
            jmed = np.mean(pool) if kind == "mean" else (np.max(pool) + np.min(pool)) / 2
            num = fd.omega[:, i] if num_kind == "inst" else np.full(fd.n, avg(fd.omega[:, i], kind))
            wd = series[f"omega{i + 1}"]
            ok = wd.defined
            np.testing.assert_allclose(wd.values[ok], np.sqrt(jmed / jr.values[ok]) * num[ok], rtol=1e-12,
                                       err_msg=f"{name} omega{i + 1}")
            ed = series[f"eps{i + 1}"]
            both = ed.defined[1:]
            np.testing.assert_allclose(ed.values[1:][both], (np.diff(wd.values) * 50.0)[both], rtol=1e-12,
                                       atol=1e-12, err_msg=f"{name} eps{i + 1}")
