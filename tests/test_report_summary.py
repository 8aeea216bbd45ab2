"""The report's summary (top of report.md and report.html), checked against numbers the test derives itself.

Every expected number is recomputed here from metrics.json's rows or series.csv's values (read as plain
JSON/CSV), never taken from the summary code: verdict counts, the worst method error by relative error
and its reference's scale, the per-unit largest differences of reference-vs-reference rows, the
comparisons where the finite differences dominate, and the 6R2T arm's findings (force ranges and spikes,
the second derivation, four elements vs six bodies).
"""

from __future__ import annotations

import csv
import dataclasses
import html as htmllib
import json
import re
from collections import defaultdict
from pathlib import Path

import pytest

from dynval.methods import METHODS
from dynval.report import write_report


def sig3(x: float) -> str:
    """3 significant digits, as people write them (written here, not imported from the report)."""
    return "0" if x == 0 else f"{x:.3g}"


def read_report(out: Path) -> dict:
    text = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    summary = text.split("## Summary\n", 1)[1].split("\n## ", 1)[0]
    # the summary opens with the verdict block (tests/test_verdicts.py), closed by the exit-code line
    verdict_block, top = summary.split("\nExit code ", 1)
    top = top.split("\n", 1)[1]
    html_top = page.split('<h2 id="summary">', 1)[1].split("<h2", 1)[0]
    plain = htmllib.unescape(re.sub(r"<[^>]+>", "", html_top))
    with (out / "series.csv").open() as f:
        series = list(csv.DictReader(f))
    return {"doc": json.loads((out / "metrics.json").read_text()), "text": text, "top": top, "verdicts": verdict_block,
            "html_top": plain, "series": series}


def values(series: list[dict], *, quantity: str, source: str, sampling: str, variant: str = "") -> dict[int, float]:
    """k -> value of one series of series.csv (undefined samples left out)."""
    return {int(r["k"]): float(r["value"]) for r in series
            if (r["quantity"], r["source"], r["variant"], r["sampling"]) == (quantity, source, variant, sampling)
            and r["value"] != "undefined"}


def documented_scale(series: list[dict], row: dict) -> float:
    """A method row's scale as docs/report-schema.md states it, from its reference's series in series.csv (written
    here from the document, not from dynval.scales): a mass-matrix entry the largest |M_ij| of the matrix; a
    reduced inertia, point or energy its own largest |value|; a speed, acceleration or generalized force its own,
    floored at 1e-3 of the largest of its group (the arm's gravity torque floor is not needed where it does not bind:
    the assertion against the row's scale says if it did)."""
    mine = [r for r in series if (r["source"], r["variant"], r["sampling"], r["coordinates"], r["unit"])
            == (row["reference"], "", row["sampling"], row["coordinates"], row["unit"]) and r["value"] != "undefined"]

    def peak(quantity: str) -> float:
        return max((abs(float(r["value"])) for r in mine if r["quantity"] == quantity), default=0.0)

    names = {r["quantity"] for r in mine}
    q = row["quantity"]
    if re.fullmatch(r"M_\d+_\d+", q):
        return max(peak(n) for n in names if re.fullmatch(r"M_\d+_\d+", n))
    group = re.fullmatch(r"(tau|M|h|F|omega|eps)(\d+)", q)
    if group is None:
        return peak(q)
    members = [n for n in names if re.fullmatch(group.group(1) + r"\d+", n)]
    return max(peak(q), 1e-3 * max(peak(n) for n in members))


def bullets(top: str) -> list[str]:
    return [ln[2:] for ln in top.splitlines() if ln.startswith("- ")]


def settled(row: dict) -> str:
    """A row's verdict where its quantity exists."""
    return row.get("verdict_where_defined") or row["verdict"]


# --- the paper's 2R arm (a small study: two methods, two references) -------------------------------------

@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    from dynval.paper.study import paper_study

    study = paper_study(methods=["kinetostatics", "method1"], references=["rnea", "crba"])
    out = write_report(study, tmp_path_factory.mktemp("summary") / "r", figures=False)
    return {"study": study, "out": out, **read_report(out)}


def test_first_line_counts_the_rows_of_metrics_json(paper):
    rows = paper["doc"]["rows"]
    n = {v: sum(r["verdict"] == v for r in rows) for v in ("pass", "fail", "undefined")}
    first = paper["top"].lstrip("\n").splitlines()[0]
    assert first.startswith(f"{len(rows)} rows: {n['pass']} pass, {n['fail']} fail, {n['undefined']} undefined")
    undefined = [r for r in rows if r["verdict"] == "undefined"]
    assert undefined  # k = 0 and the corner: the study has some
    where = {v: sum(r.get("verdict_where_defined") == v for r in undefined) for v in ("pass", "fail")}
    assert f"where it exists, {where['pass']} pass, {where['fail']} fail" in first
    ks = sorted({k for r in undefined for k in r["undefined_at"]})
    assert "k = " + ", ".join(str(k) for k in ks[:6]) in first
    assert first in " ".join(paper["html_top"].split())  # the page says the same, at its top


def test_top_is_terse_and_every_pair_is_in_the_details_section(paper):
    top, text = paper["top"], paper["text"]
    lines = [ln for ln in top.splitlines() if ln.strip()]
    assert len(lines) <= 12, lines
    assert "disagrees with" not in top  # the per-pair statements are below their own heading
    details = text.split("## Details: every source against every reference\n", 1)[1].split("\n## ", 1)[0]
    assert text.index("## Summary") < text.index("## Details") < text.index("## Metrics")
    pairs = {(r["source"], r["variant"], r["reference"]) for r in paper["doc"]["rows"] if r["sampling"] == "paper-fd"}
    assert len(bullets(details)) == len(pairs)
    for source, variant, reference in pairs:
        head = f"`{source}`" + (f" `{variant}`" if variant else "")
        assert any(b.startswith(head + " ") and f"with `{reference}`" in b for b in bullets(details)), (source, variant)
    assert '<h2 id="details">' in (paper["out"] / "report.html").read_text()


def test_worst_method_error_is_ranked_by_relative_error_and_says_why(paper):
    rows = [r for r in paper["doc"]["rows"] if r["source"] in METHODS and r["sampling"] == "paper-fd"]
    by_variant = defaultdict(list)
    for r in rows:
        by_variant[(r["source"], r["variant"])].append(r)
    disagreeing = [rs for rs in by_variant.values() if any(settled(r) != "pass" for r in rs)]
    worst = max((r for rs in disagreeing for r in rs if r["max_rel_error"] is not None),
                key=lambda r: r["max_rel_error"])
    (line,) = [b for b in bullets(paper["top"]) if b.startswith("Worst method error")]
    assert "ranked by |error| / scale" in line
    assert f"{sig3(worst['max_abs_error'])} {worst['unit']} in {worst['quantity']} ({worst['coordinates']}), " \
           f"k = {worst['k_at_max']}" in line
    assert f"{sig3(100 * worst['max_rel_error'])} %" in line
    # why: the scale of the quantity's family, read from series.csv by the rule docs/report-schema.md states
    scale = documented_scale(paper["series"], worst)
    assert worst["scale"] == pytest.approx(scale, rel=1e-12)
    assert f"its scale (the largest |value| of its family over the trajectory) is {sig3(scale)} {worst['unit']}" in line
    spike = worst["rms_error"] < 0.2 * worst["max_abs_error"]
    assert ("a spike: RMS" if spike else "spread over the motion") in line


def test_finite_difference_line_counts_the_comparisons_they_dominate(paper):
    rows = [r for r in paper["doc"]["rows"] if r["source"] in METHODS]
    table = defaultdict(dict)
    for r in rows:
        table[(r["source"], r["variant"], r["reference"], r["quantity"], r["coordinates"])][r["sampling"]] = r
    dominated = [t["exact"] for t in table.values() if "paper-fd" in t and "exact" in t
                 and t["exact"]["max_abs_error"] is not None
                 and settled(t["paper-fd"]) == "pass" and settled(t["exact"]) != "pass"]
    assert dominated
    (line,) = [b for b in bullets(paper["top"]) if b.startswith("Finite differences dominate")]
    assert line.startswith(f"Finite differences dominate {len(dominated)} comparisons")
    worst = max(dominated, key=lambda r: r["max_rel_error"])
    assert f"{sig3(worst['max_abs_error'])} {worst['unit']} in {worst['quantity']}" in line
    at = defaultdict(int)
    for r in dominated:
        at[r["k_at_max"]] += 1
    k, count = min(at.items(), key=lambda kv: (-kv[1], kv[0]))
    assert f"k = {k} ({count}" in line


def test_findings_of_a_study_are_rendered_in_the_summary(paper, tmp_path):
    study = paper["study"]
    assert not study.meta.findings
    assert "findings" not in paper["text"].split("## Details", 1)[0].lower()
    extra = ["A first finding: 1.5 N at k = 3.", "A second one, with a <tag> & `code`."]
    out = write_report(dataclasses.replace(study, meta=dataclasses.replace(study.meta, findings=tuple(extra))), tmp_path / "f",
                       figures=False)
    got = read_report(out)
    assert bullets(got["top"])[-2:] == extra
    page = (out / "report.html").read_text()
    summary_html = page.split('<h2 id="summary">', 1)[1].split("<h2", 1)[0]
    assert "A second one, with a &lt;tag&gt; &amp; <code>code</code>." in summary_html
    assert got["doc"]["meta"]["findings"] == extra  # metrics.json keeps them (an added meta field)


# --- dynval compare: engines and references against the Lagrangian, no method --------------------------

@pytest.fixture(scope="module")
def compare(tmp_path_factory):
    from dynval.validate import compare_engines as crosscheck

    spec = {"kind": "quintic", "name": "reach", "duration": 2.0, "samples": 21,
            "start": {"shoulder_pan_joint": 0.0, "shoulder_lift_joint": -1.0, "elbow_joint": 1.0,
                      "wrist_1_joint": 0.0, "wrist_2_joint": 0.5, "wrist_3_joint": 0.0},
            "goal": {"shoulder_pan_joint": 1.2, "shoulder_lift_joint": -0.4, "elbow_joint": 0.3,
                     "wrist_1_joint": -0.5, "wrist_2_joint": 1.0, "wrist_3_joint": 0.7}}
    out = write_report(crosscheck("ur5", spec), tmp_path_factory.mktemp("compare") / "c", figures=False)
    return read_report(out)


def test_compare_summary_says_references_not_methods(compare):
    rows, top = compare["doc"]["rows"], compare["top"]
    sources = sorted({r["source"] for r in rows})
    assert sources and not set(sources) & set(METHODS)
    assert not re.search(r"\d+ methods?\b", top), top
    (line,) = [b for b in bullets(top) if "against one another" in b]
    assert line.startswith("No method is compared here:") and "reference against reference" in line
    assert ", ".join(f"`{s}`" for s in sources) + " against `lagrange`" in line


def test_compare_summary_gives_the_largest_difference_per_unit(compare):
    rows, top = compare["doc"]["rows"], compare["top"]
    (line,) = [b for b in bullets(top) if "against one another" in b]
    largest = {}
    for r in rows:
        if r["max_abs_error"] is not None and r["max_abs_error"] >= largest.get(r["unit"], (-1.0,))[0]:
            largest[r["unit"]] = (r["max_abs_error"], r["quantity"])
    assert len(largest) > 1  # several units: none is ranked against another
    for unit, (x, quantity) in largest.items():
        assert f"{sig3(x)} {unit} (" in line, (unit, line)
    assert line.count(" k = ") == len(largest)


# --- the paper's 6R2T arm: its findings at the top -------------------------------------------------------

@pytest.fixture(scope="module")
def sixr2t(tmp_path_factory):
    from dynval.paper.study_6r2t import sixr2t_study

    study = sixr2t_study(references=["constraint", "lagrange", "crba"])  # what the findings below rest on
    out = write_report(study, tmp_path_factory.mktemp("sixr2t") / "r", figures=False)
    return read_report(out)


def finding(report: dict, start: str) -> str:
    (line,) = [b for b in bullets(report["top"]) if b.startswith(start)]
    assert line.replace("`", "") in report["html_top"]  # the page shows it in its summary too (as <code>)
    return line


def newton(x: float) -> str:
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.4g}"


def test_6r2t_force_range_is_series_csv_min_and_max(sixr2t):
    line = finding(sixr2t, "Actuator forces")
    for q in ("F3", "F4"):
        f = values(sixr2t["series"], quantity=q, source="constraint", sampling="exact")
        assert f"{q} {newton(min(f.values()))}..{newton(max(f.values()))} N" in line
        corner = [k for k in range(101) if k not in f]
        assert corner == [50] and "k = 50" in line


def test_6r2t_spikes_are_the_paper_fd_forces_at_the_corner_and_start(sixr2t):
    line = finding(sixr2t, "Force spikes")
    f3 = values(sixr2t["series"], quantity="F3", source="constraint", sampling="paper-fd")
    f4 = values(sixr2t["series"], quantity="F4", source="constraint", sampling="paper-fd")
    assert f"k = 51 after the corner F3 = {newton(f3[51])} N, F4 = {newton(f4[51])} N" in line
    assert f"against {newton(f3[50])} N, {newton(f4[50])} N at k = 50" in line
    assert f"k = 1 F3 = {newton(f3[1])} N, F4 = {newton(f4[1])} N" in line
    assert abs(f3[1]) > 3 * abs(f3[2])  # a spike indeed: the start-up against the sample after it


def test_6r2t_second_derivation_and_four_vs_six_from_the_rows(sixr2t):
    rows = sixr2t["doc"]["rows"]
    second = [r for r in rows if r["source"] == "constraint" and r["reference"] == "lagrange"]
    line = finding(sixr2t, "Second derivation")
    assert f"within {sig3(max(r['max_abs_error'] for r in second))} N" in line
    t = {r["source"]: r["max_abs_error"] for r in rows if r["quantity"] == "T" and r["reference"] == "crba"
         and r["variant"] == "inst-midrange-inst" and r["sampling"] == "paper-fd"}
    line = finding(sixr2t, "Four elements vs six bodies")
    assert f"`method1-4` off by {sig3(t['method1-4'])} J" in line and f"`method1-6` by {sig3(t['method1-6'])} J" in line
    # the geometry line names the reconstruction; the long explanations stay in the Conventions
    assert "reconstructed" in finding(sixr2t, "Geometry")
    conventions = sixr2t["text"].split("## Conventions\n", 1)[1]
    assert "Koenig" in conventions and "6R2T corner k = 50" in conventions
    assert len(bullets(sixr2t["top"])) <= 14


def test_two_engines_that_differ_on_another_sampling_are_said_to_disagree():
    """Reference against reference: fed the same samples they must agree on every sampling, so a 5 N
    difference on `exact` is a disagreement even when `paper-fd` agrees to 1e-11 N."""
    import numpy as np

    from dynval.metrics import Series, compare
    from dynval.report.summary import _cross_text, summary_sentences

    k = np.arange(5)
    base = np.linspace(1000.0, 2000.0, 5)

    def series(source, sampling, values):
        return Series(quantity="F3", unit="N", source=source, variant="", sampling=sampling, coordinates="joint",
                      k=k, t=0.1 * k, values=values)

    rows = [compare(series("constraint", "paper-fd", base + 1e-11), series("lagrange", "paper-fd", base), kind="engine"),
            compare(series("constraint", "exact", base + 5.0), series("lagrange", "exact", base), kind="engine")]
    text = " ".join(summary_sentences(rows))
    assert "DISAGREE" in text and "`exact` samples max |error| 5 N" in text and "agrees" not in text
    assert "1 row DISAGREES" in _cross_text(rows, "paper-fd")
    fine = [rows[0], compare(series("constraint", "exact", base + 2e-11), series("lagrange", "exact", base),
                             kind="engine")]
    assert "agrees" in " ".join(summary_sentences(fine)) and "they agree" in _cross_text(fine, "paper-fd")


def test_a_note_does_not_say_its_own_id_twice():
    """compare and validate printed "aba-free-coast: not applicable: aba-free-coast: needs ..." (the reference's
    message names itself, and the line names it again); the id is said once, other notes as they are."""
    from dynval.report.terminal import note_lines

    notes = {"aba-free-coast": "not applicable: aba-free-coast: needs at least two samples (it starts at k = 1)",
             "mujoco": "not applicable: the optional extra mujoco is not installed",
             "mine": "error: mine: tau has shape (3,), expected (2,)",
             "lagrange": "not applicable: a lagrange of 41 joints is beyond the limit"}
    assert note_lines(notes) == [
        "aba-free-coast: not applicable: needs at least two samples (it starts at k = 1)",
        "lagrange: not applicable: a lagrange of 41 joints is beyond the limit",
        "mine: error: tau has shape (3,), expected (2,)",
        "mujoco: not applicable: the optional extra mujoco is not installed"]
