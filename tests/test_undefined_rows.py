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
    from dynval.study import study_from_samples

    mp = pytest.MonkeyPatch()
    mp.setitem(METHODS, "probe", MethodSpec("probe", ("power-over-speed",), probe_run, sampling="paper-fd"))
    try:
        samples = {"paper-fd": paper_path(PAPER, sampling="paper-fd")}
        yield study_from_samples(load_robot("paper-2r"), samples, settings=PAPER.settings(cg=1), methods=["probe"],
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


def _series(values, source):
    n = len(values)
    return Series(quantity="Jred1", unit="kg*m^2", source=source, variant="", sampling="exact", coordinates="joint",
                  k=np.arange(n), t=np.arange(n) * 0.1, values=values)


def test_huge_but_finite_values_never_give_an_inf_in_a_row():
    """Found by the property test: Jred = 2T/omega^2 near omega = 0 reaches 1e285 on both sides; the
    squared errors overflowed the RMS to inf (and metrics.json then refused to be written)."""
    from dynval.metrics import compare
    from dynval.report.files import dumps_json

    method = _series([1.0, 3e285, -1e308, 2.0], "m")
    reference = _series([1.5, 1e285, 1e308, 2.0], "r")
    row = compare(method, reference)
    # k = 2: -1e308 - 1e308 overflows a double: that sample cannot be compared
    assert row.verdict == "undefined" and list(row.undefined_at) == [2] and "overflows" in row.note
    errors = np.array([0.5, 2e285, 0.0])  # the compared samples k = 0, 1, 3, written out
    assert row.max_abs_error == pytest.approx(2e285, rel=1e-15) and row.k_at_max == 1
    assert row.rms_error == pytest.approx(2e285 / np.sqrt(3), rel=1e-12)
    assert row.rms_error == pytest.approx(float(np.sqrt(np.mean((errors / 1e285) ** 2))) * 1e285, rel=1e-12)
    # relative to the reference's largest |value| over the trajectory (k = 2 included: it exists there)
    assert row.scale == 1e308 and row.max_rel_error == pytest.approx(2e285 / 1e308)
    dumps_json(row.to_dict())  # allow_nan=False: would raise on inf


def test_a_ratio_that_overflows_is_left_out_not_written_as_inf():
    from dynval.metrics import compare

    row = compare(_series([1e300, 0.0], "m"), _series([1e-300, 0.0], "r"))
    assert row.verdict == "fail" and row.max_abs_error == pytest.approx(1e300) and row.max_rel_error is None
