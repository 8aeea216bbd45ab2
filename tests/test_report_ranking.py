"""The generic ranking of variants in the report text, on rows built here with known errors."""

from __future__ import annotations

import math


def make_row(variant, quantity, rel, *, source="m", reference="r", sampling="exact", k=3, unit="rad/s"):
    from dynval.metrics import Row

    return Row(quantity, unit, source, variant, reference, sampling, "absolute", rel * 10.0, k, rel, rel, 1e-6,
               "fail", 10)


def test_ranking_by_geometric_mean_of_discriminating_quantities():
    from dynval.report.summary import rank_variants, ranking_sentences

    rows = []
    # a: (0.01, 1.0) -> gm 0.1 ; b: (0.2, 0.2) -> gm 0.2 ; c: identical to a ; T the same for all (not decisive)
    for v, (x, y) in {"a": (0.01, 1.0), "b": (0.2, 0.2), "c": (0.01, 1.0)}.items():
        rows += [make_row(v, "omega1", x), make_row(v, "eps1", y), make_row(v, "T", 0.5, unit="J")]
    rows.append(make_row("a", "omega1", 0.3, source="other"))  # one-variant source: not ranked
    ranked = rank_variants(rows)
    assert len(ranked) == 1
    (key, scores, same) = ranked[0]
    assert key == ("m", "r", "exact") and same == ("T (absolute)",)
    assert [s.variant for s in scores] == ["a", "c", "b"]
    assert math.isclose(scores[0].score, math.sqrt(0.01 * 1.0), rel_tol=1e-12)
    assert math.isclose(scores[2].score, 0.2, rel_tol=1e-12)
    assert scores[2].worst.quantity in ("omega1", "eps1")
    text = ranking_sentences(rows)
    assert len(text) == 1
    assert "Closest: `a`" in text[0] and "farthest: `b`" in text[0]
    assert "`a`, `c`" in text[0]  # a tie is named
    assert "T (absolute)" in text[0] and "does not depend on the reading" in text[0]
    assert "omega1 (absolute) `a` 1 %" in text[0] and "eps1 (absolute) `b` 20 %" in text[0]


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
    from dynval.paper.study import paper_study
    from dynval.report.markdown import render_markdown

    study = paper_study(methods=["method1"], references=["crba"])
    md = render_markdown(study)
    assert "## Readings ranked by error" in md
    section = md.split("## Readings ranked by error")[1].split("\n## ")[0]
    # every one of the 12 readings appears in the table of each sampling
    from dynval.methods.method1 import VARIANTS

    for v in VARIANTS:
        assert section.count(f"`{v}` |") >= 2
