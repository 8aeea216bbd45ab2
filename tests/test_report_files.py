"""The report folder: schema fields, rows, determinism, atomic writes."""

import csv
import json

import numpy as np
import pytest

from dynval.paper.study import paper_study
from dynval.report import write_report


@pytest.fixture(scope="module")
def study():
    return paper_study(methods=["kinetostatics"], references=["rnea"])


def test_rows_cover_every_kinetostatics_combination(study, tmp_path):
    out = write_report(study, tmp_path / "r", figures=False)
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["schema"] == "dynval.metrics/1"
    assert doc["robot"]["name"] == "paper-2r" and doc["robot"]["model"] == "literal"
    assert doc["robot"]["source"] == "urdf/paper_2r_literal.urdf"
    assert doc["trajectory"]["name"] == "paper-path" and doc["trajectory"]["samples"] == 101
    assert doc["trajectory"]["dt"] == 0.02
    assert doc["settings"]["cg"] == 1 and doc["settings"]["rt"] == 500.0 and doc["settings"]["fv"] == 50
    assert {"dynval", "pinocchio", "numpy", "python"} <= set(doc["versions"])
    rows = doc["rows"]
    keys = {(r["quantity"], r["variant"], r["sampling"], r["coordinates"]) for r in rows if r["source"] == "kinetostatics"}
    for q in ("M1", "M2"):
        for v in ("printed", "x-component"):
            for s in ("paper-fd", "exact"):
                for c in ("absolute", "relative"):
                    assert (q, v, s, c) in keys
    fields = {"quantity", "unit", "source", "variant", "reference", "sampling", "coordinates", "max_abs_error",
              "k_at_max", "rms_error", "max_rel_error", "tolerance", "verdict"}
    for r in rows:
        assert fields <= set(r)
        assert r["verdict"] in ("pass", "fail", "undefined")
        if r["verdict"] == "undefined":
            assert r["undefined_at"]
        if r["verdict"] == "pass":
            assert r["max_abs_error"] <= r["tolerance"]


def test_verdicts_say_which_variant_agrees(study):
    by = {(r.quantity, r.variant, r.sampling, r.coordinates): r for r in study.rows
          if r.source == "kinetostatics" and r.reference == "rnea"}
    for c in ("absolute", "relative"):
        assert by[("M1", "x-component", "paper-fd", c)].verdict == "pass"
        assert by[("M1", "printed", "paper-fd", c)].verdict == "fail"
        # exact derivatives: the corner's impulse is undefined, not a number
        assert by[("M1", "x-component", "exact", c)].verdict == "undefined"
        assert by[("M1", "x-component", "exact", c)].undefined_at == (50,)


def test_two_runs_give_identical_bytes(study, tmp_path):
    a = write_report(study, tmp_path / "a", figures=False)
    again = paper_study(methods=["kinetostatics"], references=["rnea"])
    b = write_report(again, tmp_path / "b", figures=False)
    for name in ("metrics.json", "series.csv", "report.md"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_series_csv_is_tidy_sorted_and_reads_back_exactly(study, tmp_path):
    out = write_report(study, tmp_path / "r", figures=False)
    with open(out / "series.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["k", "t", "quantity", "unit", "source", "variant", "sampling", "coordinates", "value"]
    keys = [(r["quantity"], r["source"], r["variant"], r["sampling"], r["coordinates"], int(r["k"])) for r in rows]
    assert keys == sorted(keys)
    (m1,) = [s for s in study.series if s.key == ("M1", "rnea", "", "paper-fd", "absolute")]
    back = np.array([float(r["value"]) for r in rows if (r["quantity"], r["source"], r["sampling"], r["coordinates"])
                     == ("M1", "rnea", "paper-fd", "absolute")])
    assert np.array_equal(back, m1.values)  # repr round-trips exactly
    corner = [r for r in rows if r["source"] == "rnea" and r["sampling"] == "exact" and r["k"] == "50"]
    assert corner and all(r["value"] == "undefined" for r in corner)
    assert "nan" not in (out / "series.csv").read_text().lower()


def test_report_md_explains_the_variants_with_numbers(study, tmp_path):
    out = write_report(study, tmp_path / "r", figures=False)
    text = (out / "report.md").read_text()
    assert "`kinetostatics` `x-component` agrees with `rnea`" in text
    assert "`kinetostatics` `printed` disagrees with `rnea`" in text
    worst = max((r for r in study.rows if r.variant == "printed" and r.sampling == "paper-fd"),
                key=lambda r: r.max_abs_error)
    assert f"{worst.max_abs_error:.3g}" in text and f"k = {worst.k_at_max}" in text
    assert "## Conventions" in text and "## Versions" in text and "dynval paper --model literal" in text


def test_replacing_a_report_keeps_no_temp_folders(study, tmp_path):
    from dynval.errors import OutputError

    out = write_report(study, tmp_path / "r", figures=False)
    with pytest.raises(OutputError):
        write_report(study, out, figures=False)  # needs force
    write_report(study, out, force=True, figures=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]
