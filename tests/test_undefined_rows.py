"""Numerics: a method that produces NaN or inf at some samples gives `undefined` rows naming those samples,
never a NaN hidden in a number (metrics.json has no NaN, series.csv says `undefined`)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dynval.methods import METHODS, MethodSpec
from dynval.metrics import Series

OVERFLOW_AT = {37: np.inf, 80: -np.inf}  # samples where the probe's arithmetic overflows


def probe_run(robot, samples, *, variant, settings):
    """A 'power over speed' estimate of the joint torques: tau_i = (tau_i * v_i) / v_i.

    Exact where v_i != 0; 0/0 = NaN where a joint is at rest (k = 0 of paper-fd, where omega_0 = 0);
    and it overflows to +-inf at the samples of OVERFLOW_AT (as a careless formula might).
    """
    from dynval.references.rnea import inverse_dynamics

    tau, _ = inverse_dynamics(robot, samples.q, samples.v, samples.a, settings=settings)
    with np.errstate(divide="ignore", invalid="ignore"):
        est = (tau * samples.v) / samples.v
    for k, value in OVERFLOW_AT.items():
        est[list(samples.k).index(k), :] = value
    return [Series(quantity=f"M{i + 1}", unit="N*m", source="probe", variant=variant, sampling=samples.sampling,
                   coordinates="relative", k=samples.k, t=samples.t, values=est[:, i]) for i in range(est.shape[1])]


@pytest.fixture(scope="module")
def study():
    from dynval.paper.case import PAPER
    from dynval.paper.path import paper_path
    from dynval.robots import load_robot
    from dynval.study import run_study

    mp = pytest.MonkeyPatch()
    mp.setitem(METHODS, "probe", MethodSpec("probe", ("power-over-speed",), probe_run, sampling="paper-fd"))
    try:
        samples = {"paper-fd": paper_path(PAPER, sampling="paper-fd")}
        yield run_study(load_robot("paper-2r"), samples, settings=PAPER.settings(cg=1), methods=["probe"],
                        references=["rnea"])
    finally:
        mp.undo()


def test_series_never_carry_a_non_finite_value_as_defined():
    s = Series(quantity="M1", unit="N*m", source="x", variant="", sampling="exact", coordinates="relative",
               k=np.arange(5), t=np.arange(5) * 0.1, values=[1.0, np.nan, np.inf, -np.inf, 2.0],
               defined=np.ones(5, bool))
    assert s.defined.tolist() == [True, False, False, False, True]
    assert s.undefined_k == [1, 2, 3]


def test_nan_and_inf_samples_make_the_row_undefined_and_are_named(study):
    samples = study.samples["paper-fd"]
    rows = [r for r in study.rows if r.source == "probe" and r.coordinates == "relative"]
    assert sorted(r.quantity for r in rows) == ["M1", "M2"]
    for row in rows:
        i = int(row.quantity[1]) - 1
        at_rest = {int(k) for k, v in zip(samples.k, samples.v[:, i]) if v == 0.0}
        assert 0 in at_rest  # paper-fd starts at rest (omega_0 = 0)
        expected = sorted(at_rest | set(OVERFLOW_AT))
        assert row.verdict == "undefined"
        assert list(row.undefined_at) == expected
        assert row.samples_compared == samples.n - len(expected)
        assert row.verdict_where_defined == "pass" and row.max_abs_error <= 1e-8
        assert all(np.isfinite(x) for x in (row.max_abs_error, row.rms_error, row.max_rel_error))
        assert row.k_at_max not in expected


def test_the_files_say_undefined_and_hold_no_nan(study):
    from dynval.report.files import dumps_json, metrics_document, series_csv

    text = dumps_json(metrics_document(study))  # allow_nan=False: raises on a NaN
    assert "NaN" not in text and "Infinity" not in text
    doc = json.loads(text)
    for row in (r for r in doc["rows"] if r["source"] == "probe"):
        assert row["verdict"] == "undefined" and set(OVERFLOW_AT) <= set(row["undefined_at"])
    csv = series_csv(study.series).splitlines()
    probe = {int(line.split(",")[0]): line.rsplit(",", 1)[1] for line in csv if ",M1,N*m,probe," in line}
    assert {k for k, v in probe.items() if v == "undefined"} >= set(OVERFLOW_AT) | {0}
    assert all(v == "undefined" or np.isfinite(float(v)) for v in probe.values())
