"""The base reaction RA: RNEA's against Newton's law for both links, and Method 2's RA = 0 against it.

Newton for the two links together (planar, world axes): m1*a_S1 + m2*a_S2 = RA + (m1 + m2)*g_vec + F_C,
with g_vec = (0, -g*cg) and F_C = (0, -RT) the load at C; so RA = m1*a_S1 + m2*a_S2 - (m1 + m2)*g_vec - F_C,
the force the ground transmits through joint A to link 1. a_S is written here from the absolute angles.
"""

from __future__ import annotations

import numpy as np
import pytest

from closed_form_2r import paper_parameters

G0 = 9.81
RT = 500.0


def newton_base_reaction(phi, omega, eps, mp, *, cg, rt=RT):
    """RA (N, (N, 2)) from the centres of mass' accelerations (AS1 = a1 on link 1, BS2 = a2 on link 2)."""
    def acc(r, i):
        c, s, w, e = np.cos(phi[:, i]), np.sin(phi[:, i]), omega[:, i], eps[:, i]
        return np.stack([-r * c * w**2 - r * s * e, -r * s * w**2 + r * c * e], axis=1)

    a_s1 = acc(mp["a1"], 0)
    a_s2 = acc(mp["l1"], 0) + acc(mp["a2"], 1)
    m = mp["m1"] + mp["m2"]
    return mp["m1"] * a_s1 + mp["m2"] * a_s2 - m * np.array([0.0, -G0 * cg]) - np.array([0.0, -rt])


@pytest.mark.parametrize("cg", [1, 0])
@pytest.mark.parametrize("sampling", ["paper-fd", "exact"])
def test_rnea_base_reaction_is_newtons_sum_over_both_links(paper_robot, paper_samples, cg, sampling):
    from dynval.paper.case import PAPER
    from dynval.references.rnea import run

    smp = paper_samples[sampling]
    series = {s.quantity: s for s in run(paper_robot, smp, settings=PAPER.settings(cg=cg))}
    expected = newton_base_reaction(smp.phi, smp.omega, smp.eps, paper_parameters(paper_robot.model_label), cg=cg)
    d = smp.a_defined
    for i, name in enumerate(("RAx", "RAy")):
        s = series[name]
        assert s.unit == "N" and s.coordinates == "absolute"
        assert np.array_equal(s.defined, d)
        np.testing.assert_allclose(s.values[d], expected[d, i], rtol=0, atol=1e-9 * np.abs(expected).max())


def test_method2_assumes_zero_base_reaction_and_the_rows_measure_rnea(paper_samples):
    from dynval.paper.study import paper_study

    study = paper_study(methods=["method2"], references=["rnea"])
    mp = paper_parameters("literal")
    rows = [r for r in study.rows if r.source == "method2" and r.quantity in ("RAx", "RAy")]
    assert {r.variant for r in rows} == {"omega", "omega-mean", "omega-mean-no-k0", "omega-mean-time"}
    assert {(r.quantity, r.sampling) for r in rows} == {(q, s) for q in ("RAx", "RAy") for s in ("paper-fd", "exact")}
    for r in rows:
        smp = paper_samples[r.sampling]
        ra = newton_base_reaction(smp.phi, smp.omega, smp.eps, mp, cg=1)[smp.a_defined]
        component = ra[:, 0 if r.quantity == "RAx" else 1]
        # error = 0 - RA: its largest size is the largest |RA| the premise ignores
        assert r.max_abs_error == pytest.approx(np.abs(component).max(), rel=1e-12)
        assert r.max_rel_error == pytest.approx(1.0, rel=1e-12)
        assert r.verdict in ("fail", "undefined")
    # on the exact motion RA_y is close to the weight plus the load (the premise misses it all)
    exact_y = [r for r in rows if r.sampling == "exact" and r.quantity == "RAy"][0]
    assert exact_y.max_abs_error > 0.9 * ((mp["m1"] + mp["m2"]) * G0 + RT)
