"""The generic ranking of variants in the report text, on rows built here with known errors."""

from __future__ import annotations

import math


def make_row(variant, quantity, rel, rms_rel=None, *, source="m", reference="r", sampling="exact", k=3,
             unit="rad/s"):
    """A row whose reference spans 10 units: max |error| = 10*rel, RMS error = 10*rms_rel (default rel/2)."""
    from dynval.metrics import Row

    rms_rel = rel / 2 if rms_rel is None else rms_rel
    return Row(quantity, unit, source, variant, reference, sampling, "absolute", rel * 10.0, k, rms_rel * 10.0,
               rel, 1e-6, "fail", 10)


def test_ranking_by_geometric_mean_of_rms_over_discriminating_quantities():
    from dynval.report.summary import rank_variants, ranking_sentences

    rows = []
    # RMS relative errors: a (0.005, 0.5) -> gm 0.05; b (0.1, 0.1) -> 0.1; c = a; T the same for all
    for v, (x, y) in {"a": (0.01, 1.0), "b": (0.2, 0.2), "c": (0.01, 1.0)}.items():
        rows += [make_row(v, "omega1", x), make_row(v, "eps1", y), make_row(v, "T", 0.5, unit="J")]
    rows.append(make_row("a", "omega1", 0.3, source="other"))  # one-variant source: not ranked
    ranked = rank_variants(rows)
    assert len(ranked) == 1
    (key, scores, same) = ranked[0]
    assert key == ("m", "r", "exact") and same == ("T (absolute)",)
    assert [s.variant for s in scores] == ["a", "c", "b"]
    assert math.isclose(scores[0].score, math.sqrt(0.005 * 0.5), rel_tol=1e-12)
    assert math.isclose(scores[2].score, 0.1, rel_tol=1e-12)
    assert scores[2].worst.quantity in ("omega1", "eps1")
    text = ranking_sentences(rows)
    assert len(text) == 1
    assert "Closest: `a`" in text[0] and "farthest: `b`" in text[0]
    assert "`a`, `c`" in text[0]  # a tie is named
    assert "T (absolute)" in text[0] and "does not depend on the reading" in text[0]
    assert "omega1 (absolute) `a` RMS 0.5 % (max 1 %)" in text[0]
    assert "eps1 (absolute) `b` RMS 10 % (max 20 %)" in text[0]


def test_one_spike_does_not_decide_the_ranking():
    """A variant with one large spike (max 90 %) but tiny RMS beats one that is off everywhere (max 20 %)."""
    from dynval.report.summary import rank_variants

    rows = [make_row("spike", "omega1", 0.9, 0.01), make_row("everywhere", "omega1", 0.2, 0.2),
            make_row("middle", "omega1", 0.5, 0.1)]
    (_, scores, _), = rank_variants(rows)
    assert [s.variant for s in scores] == ["spike", "middle", "everywhere"]


def test_identical_samplings_are_reported_once():
    from dynval.report.summary import ranking_sentences

    rows = []
    for sampling in ("exact", "paper-fd"):
        for v, x in {"a": 0.1, "b": 0.2, "c": 0.3}.items():
            rows.append(make_row(v, "omega1", x, sampling=sampling))
    text = ranking_sentences(rows)
    assert len(text) == 1 and "`exact` and `paper-fd` samples" in text[0]
    rows.append(make_row("d", "omega1", 0.4, sampling="exact"))
    assert len(ranking_sentences(rows)) == 2


def test_paper_report_has_ranked_readings():
    from dynval.methods.method1 import VARIANTS
    from dynval.paper.study import paper_study
    from dynval.report.markdown import render_markdown

    study = paper_study(methods=["method1"], references=["crba"])
    md = render_markdown(study)
    assert "## Readings ranked by error" in md
    section = md.split("## Readings ranked by error")[1].split("\n## ")[0]
    for v in VARIANTS:  # every one of the 12 readings appears in the table of each sampling
        assert section.count(f"`{v}` |") >= 2
