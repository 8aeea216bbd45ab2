"""The verdict block (issue 20): engines agree/disagree, simulations hold/drift, each method's readings, the
exit code, and errors scaled to what they measure.

Every expectation is derived here from the rows of metrics.json or from physics, never from the verdict code:
an arm whose engines are right agrees on its exact samples; the same arm with one inertia changed on the
Lagrangian's side only disagrees (and the command exits 3); an inverted double pendulum's open-loop replay
falls away from the motion while every one-interval shot stays on it; no passing row of any report shows an
error above its tolerances; a row's relative error is its absolute error over the scale the schema defines.
"""

from __future__ import annotations

import gzip
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from dynval.cli import main
from dynval.robots import load_robot
from dynval.study import StudyRequest, run_study
from dynval.report import write_report
from dynval.report.verdicts import study_verdicts

sys.path.insert(0, str(Path(__file__).parent))
from urdf_edits import perturbed  # noqa: E402

DATA = Path(__file__).parent / "data"
GOLDEN = Path(__file__).parent / "golden" / "files"


def quintic(names, start, goal, *, duration=1.5, samples=31, name="reach") -> dict:
    """A rest-to-rest quintic on the exact sampling only (the verdicts are judged on exact samples)."""
    return {"kind": "quintic", "name": name, "duration": duration, "samples": samples, "samplings": ["exact"],
            "start": dict(zip(names, start)), "goal": dict(zip(names, goal))}


ARMS = {
    "ur5": ("ur5", (0.0, -1.2, 1.0, -0.5, 0.3, 0.0), (0.8, -0.8, 1.4, 0.1, -0.3, 0.6)),
    "panda": ("panda", (0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8, 0.02), (0.5, 0.1, -0.3, -1.6, 0.4, 2.2, 0.3, 0.035)),
    # tilted axes, full inertias, a continuous, a revolute and a prismatic joint (tests/data/spatial_3joint.urdf)
    "spatial": (str(DATA / "spatial_3joint.urdf"), (0.2, 0.3, 0.05), (-2.4, 0.8, 0.12)),
    "6r2t": ("paper-6r2t", (1.75, 3.3), (2.8, 2.97)),
}


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """Each test arm on a short quintic, its report written (no figures): name -> (study, metrics.json)."""
    tmp = tmp_path_factory.mktemp("verdicts")
    out = {}
    for key, (name, start, goal) in ARMS.items():
        robot = load_robot(name)
        names = ["joint_L3", "joint_L4"] if robot.closures else list(robot.joint_names)
        study = run_study(StudyRequest(robot=robot, trajectory=quintic(names, start, goal)))
        folder = write_report(study, tmp / key, figures=False)
        out[key] = (study, json.loads((folder / "metrics.json").read_text()))
    return out


@pytest.mark.parametrize("arm", list(ARMS))
def test_exact_engines_agree_and_simulations_hold_on_every_test_arm(studies, arm):
    study, doc = studies[arm]
    v = doc["verdicts"]
    rows = doc["rows"]
    # what the verdicts must say, from the rows themselves: every engine row and every judged simulation row passes
    engine = [r for r in rows if r["kind"] == "engine"]
    judged = [r for r in rows if r["kind"] == "target" and not r.get("informational")]
    assert engine and judged
    assert all((r.get("verdict_where_defined") or r["verdict"]) == "pass" for r in engine + judged)
    assert v["engines"]["verdict"] == "agree" and v["simulations"]["verdict"] == "hold", v
    assert v["exit_code"] == 0
    worst = max(engine, key=lambda r: r["max_rel_error"])
    assert v["engines"]["worst"]["max_rel_error"] == worst["max_rel_error"] < 1e-10
    assert v["engines"]["rows"] == len(engine) and v["simulations"]["rows"] == len(judged)
    # the servo tracks its own exact, smooth samples to the integrator's accuracy: it is judged, and passes
    if not study.robot.closures:
        assert "aba-servo" in v["simulations"]["references"] and "aba-shooting" in v["simulations"]["references"]
    # the summary's first lines say the verdicts
    from dynval.report.markdown import render_markdown

    summary = render_markdown(study).split("## Summary\n", 1)[1].lstrip().splitlines()
    assert summary[0].startswith("- **Engines agree**") and summary[1].startswith("- **Simulations hold**")


def test_methods_are_judged_per_reading_best_and_worst_from_their_rows(studies):
    study, doc = studies["ur5"]
    (m,) = [m for m in doc["verdicts"]["methods"] if m["method"] == "method1"]
    own = [r for r in doc["rows"] if r["kind"] == "method" and r["source"] == "method1" and r["sampling"] == "exact"]
    by = {}
    for r in own:
        by.setdefault(r["variant"], []).append(r)
    assert m["readings"] == len(by) == 12

    def verdict(rs):
        where = {r.get("verdict_where_defined") or r["verdict"] for r in rs if r["max_abs_error"] is not None}
        return "fail" if "fail" in where else ("undefined" if any(r["verdict"] == "undefined" for r in rs) else "pass")

    def largest(rs):
        return max((r for r in rs if r["max_abs_error"] is not None), key=lambda r: (r["max_rel_error"], r["max_abs_error"]))

    rank = {"pass": 0, "undefined": 1, "fail": 2}
    order = sorted(by, key=lambda v: (rank[verdict(by[v])], largest(by[v])["max_rel_error"], v))
    assert m["best"]["variant"] == order[0] and m["worst"]["variant"] == order[-1]
    for which in ("best", "worst"):
        got, rs = m[which], by[m[which]["variant"]]
        assert got["verdict"] == verdict(rs)
        want = largest(rs)
        assert got["largest"]["max_abs_error"] == want["max_abs_error"] and got["largest"]["unit"] == want["unit"]
        assert got["largest"]["max_rel_error"] == want["max_rel_error"]
    # the paper's Method 1 on another arm: said as such, in a section of its own, never in the engine verdict
    assert "element i is joint i's own body" in m["generalized"]
    assert all(r["kind"] != "method" for r in doc["rows"] if r["source"] in ("rnea", "crba", "lagrange"))
    from dynval.report.markdown import render_markdown

    text = render_markdown(study)
    section = text.split("## The paper's Method 1 applied to this arm\n", 1)[1].split("\n## ", 1)[0]
    assert "the paper's planar method for its 2R arm" in section and "not an engine" in section
    # a method that does not apply is one line of the verdict block, and nowhere else in the summary
    summary = text.split("## Summary\n", 1)[1].split("\n## ", 1)[0]
    assert summary.count("`kinetostatics`") == 1 and "**`kinetostatics`**: does not apply here" in summary


def test_an_inertia_changed_on_the_lagrangian_side_only_makes_the_engines_disagree_and_exit_3(tmp_path, monkeypatch,
                                                                                                capsys):
    robot = load_robot("ur5")
    # ixx of the upper arm 1 % larger in the file the Lagrangian reads; Pinocchio keeps the original model
    wrong = perturbed(robot, tmp_path, 'ixx="0.22689067591"', 'ixx="0.2291595826691"')
    names, start, goal = list(robot.joint_names), *ARMS["ur5"][1:]
    study = run_study(StudyRequest(robot=wrong, trajectory=quintic(names, start, goal, samples=11),
                                   methods=(), references=("rnea", "crba", "lagrange")))
    failing = [r for r in study.rows if r.kind == "engine" and (r.verdict_where_defined or r.verdict) == "fail"]
    assert failing and {r.quantity for r in failing} & {f"tau{i}" for i in range(1, 7)}
    from dynval.cli import validate as validate_module

    monkeypatch.setattr(validate_module, "validate", lambda *args, **kwargs: study)
    code = main(["validate", "ur5", "--trajectory", "x.json", "--out", str(tmp_path / "report"), "--figures", "none"])
    assert code == 3
    out, err = capsys.readouterr()
    assert out.startswith("Engines DISAGREE")
    assert "dynval: FAIL" in err and "vs lagrange" in err
    v = json.loads((tmp_path / "report" / "metrics.json").read_text())["verdicts"]
    assert v["engines"]["verdict"] == "disagree" and v["exit_code"] == 3
    assert v["engines"]["fail"] == len(failing)


def test_an_unstable_arm_holds_in_short_shots_while_its_open_loop_replay_drifts_informational():
    """example-robot-data's double pendulum (centres of mass above its joints at q = 0: an inverted pendulum),
    leaning over 3 s from upright: open loop it falls away from the motion; every one-interval shot stays on it."""
    robot = load_robot("double_pendulum")
    spec = quintic(robot.joint_names, (0.0, 0.0), (0.3, -0.2), duration=3.0, name="lean")
    study = run_study(StudyRequest(robot=robot, trajectory=spec, methods=(),
                                   references=("aba-replay", "aba-shooting", "aba-free-coast")))
    v = study_verdicts(study).to_dict()
    replay = [r for r in study.rows if r.kind == "target" and r.reference == "aba-replay"]
    shots = [r for r in study.rows if r.kind == "target" and r.reference == "aba-shooting"]
    # the open-loop drift is shown, labelled, and left out of the verdict
    speeds = [r for r in replay if r.quantity.startswith("omega")]
    assert max(r.max_abs_error for r in speeds) > 1.0  # rad/s: it falls
    assert all(r.informational and "open loop" in r.informational for r in replay)
    assert all((r.verdict_where_defined or r.verdict) == "pass" and not r.informational for r in shots)
    assert v["simulations"]["verdict"] == "hold" and "aba-shooting" in v["simulations"]["references"]
    assert "aba-replay" not in v["simulations"]["references"]
    assert v["simulations"]["informational_rows"] == len(replay)
    assert v["simulations"]["worst_informational"]["reference"] == "aba-replay"
    assert v["exit_code"] == 0


def golden_reports() -> dict[str, dict]:
    """The metrics.json of every paper preset and of the ur5/panda studies (tests/golden, kept equal to what the
    commands write by tests/test_golden.py)."""
    return {p.parent.name: json.loads(gzip.decompress(p.read_bytes())) for p in sorted(GOLDEN.glob("*/metrics.json.gz"))}


def _check_rows(name: str, rows: list[dict]) -> int:
    passing = 0
    for r in rows:
        # max_rel_error is max_abs_error over the row's scale
        if r["max_abs_error"] is not None and r["scale"] is not None:
            assert r["max_rel_error"] == pytest.approx(r["max_abs_error"] / r["scale"], rel=1e-15), (name, r)
        if (r.get("verdict_where_defined") or r["verdict"]) != "pass":
            continue
        passing += 1
        assert r["max_abs_error"] <= r["tolerance"], (name, r)
        if r["max_rel_error"] is not None:
            assert r["max_rel_error"] <= r["rel_tolerance"], (name, r)
        # the study's tolerances are 1e-6 absolute and relative; only a simulation's own error bar widens them
        # (its row's note says so: an estimated error, or the servo's relative tolerance), and float64's
        # round-off at the row's scale (1e-13 of it) is the absolute tolerance's floor
        if r["tolerance"] > 1e-6 and r["scale"] is not None and r["tolerance"] == 1e-13 * r["scale"]:
            continue
        if r["tolerance"] > 1e-6 or (r["rel_tolerance"] or 0) > 1e-6:
            assert r["kind"] == "target", (name, r)
            note = r.get("note", "")
            if "servo's integration error, estimated" in note:  # a servo row beyond its bar, checked by a second run
                assert r["reference"] == "aba-servo" and "estimate" in note, (name, r)
            elif "relative to the motion's size" in note:
                assert r["reference"] == "aba-servo" and r["tolerance"] == pytest.approx(1e-6 * r["scale"]), (name, r)
            else:
                assert "estimate" in note, (name, r)
    return passing


def test_no_passing_row_of_any_preset_or_test_arm_shows_an_error_above_its_tolerance(studies):
    reports = golden_reports()
    assert {"paper-2r-literal-paper-path", "paper-6r2t-uniform-paper-path", "validate-panda"} <= set(reports)
    reports.update({f"arm-{k}": doc for k, (_, doc) in studies.items()})
    for name, doc in reports.items():
        assert _check_rows(name, doc["rows"]) > 0, name


def test_a_mass_matrix_of_mixed_units_is_scaled_by_its_diagonal_blocks():
    """The spatial arm's prismatic joint j3: M_3_3 (kg) against the largest kg entry S_p, the rotational entries
    (kg*m^2) against their largest S_r, the couplings M_1_3, M_2_3 (kg*m) against sqrt(S_r * S_p), the bound a
    positive definite matrix puts on them; every one far below 1e-6 of it (round-off)."""
    robot = load_robot(str(DATA / "spatial_3joint.urdf"))
    study = run_study(StudyRequest(robot=robot, trajectory=quintic(robot.joint_names, *ARMS["spatial"][1:], samples=11),
                                   command="compare"))
    peak = {}
    for s in study.series:
        if s.source == "lagrange" and re.fullmatch(r"M_\d+_\d+", s.quantity):
            peak[s.unit] = max(peak.get(s.unit, 0.0), float(np.max(np.abs(s.values))))
    assert set(peak) == {"kg*m^2", "kg*m", "kg"}
    want = {"kg*m^2": peak["kg*m^2"], "kg": peak["kg"], "kg*m": float(np.sqrt(peak["kg*m^2"] * peak["kg"]))}
    rows = [r for r in study.rows if re.fullmatch(r"M_\d+_\d+", r.quantity)]
    assert {r.unit for r in rows} == set(want)
    for r in rows:
        assert r.scale == pytest.approx(want[r.unit], rel=1e-12) and r.max_rel_error < 1e-12 and r.verdict == "pass"


def test_scales_are_the_families_over_the_trajectory(studies):
    """A mass-matrix entry is relative to the largest |M_ij| of every entry and sample; a joint torque to its own
    largest |tau_i|, floored at 1e-3 of the largest joint torque and of the arm's gravity torque (computed here
    with Pinocchio's generalized gravity, sample by sample)."""
    import pinocchio as pin

    study = run_study(StudyRequest(robot="ur5", trajectory=quintic(load_robot("ur5").joint_names, *ARMS["ur5"][1:],
                                                                   samples=11), command="compare"))
    series = {s.key: s for s in study.series}
    crba = [s for s in study.series if s.source == "lagrange" and re.fullmatch(r"M_\d+_\d+", s.quantity)]
    top = max(float(np.max(np.abs(s.values))) for s in crba)
    for r in study.rows:
        if re.fullmatch(r"M_\d+_\d+", r.quantity):
            assert r.scale == top
    model = pin.Model(study.robot.model)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81]), np.zeros(3))
    data = model.createData()
    samples = study.samples["exact"]
    g = max(float(np.max(np.abs(pin.computeGeneralizedGravity(model, data, q)))) for q in samples.q)
    taus = {r.quantity: series[(r.quantity, "lagrange", "", "exact", "joint")] for r in study.rows
            if r.quantity.startswith("tau")}
    biggest = max(float(np.max(np.abs(s.values))) for s in taus.values())
    for r in study.rows:
        if r.quantity.startswith("tau"):
            own = float(np.max(np.abs(taus[r.quantity].values)))
            assert r.scale == pytest.approx(max(own, 1e-3 * max(biggest, g)), rel=1e-12)


def scaled_arm(tmp_path: Path, factor: float):
    """examples/two_link.urdf with every mass and inertia times ``factor``: the same motion needs ``factor``
    times the torques and holds ``factor`` times the kinetic energy (the equations of motion are linear in
    the inertial parameters), so every relative error should be what the original arm shows."""
    text = (Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf").read_text(encoding="utf-8")
    text = re.sub(r'(mass value|ixx|iyy|izz)="([0-9.]+)"', lambda m: f'{m[1]}="{float(m[2]) * factor!r}"', text)
    path = tmp_path / f"two_link_x{factor:g}.urdf"
    path.write_text(text, encoding="utf-8")
    return load_robot(str(path))


def test_a_heavy_arm_is_judged_like_a_light_one(tmp_path):
    """Issue 17 (class 3, accepted extremes): on the two-link arm scaled to 10 t and to 1e12 kg (its upper arm the heaviest body
    dynval accepts) the engines differ by round-off (~1e-16 of the torques, 1e-3 N*m at 1e13 N*m) and the servo
    by its integration (~1e-9 of its T): `compare` exited 3 ("engines DISAGREE") and `validate` 3
    ("simulations DRIFT") on the 1e-6 absolute tolerances. By the scaling law the relative errors equal the
    light arm's, and so must the verdicts."""
    spec = {"kind": "fourier", "name": "swing", "duration": 1.0, "samples": 51, "base_frequency": 1.0,
            "samplings": ["exact"], "offset": {"shoulder": 0.3, "elbow": 0.8},
            "a": {"shoulder": [0.6, -0.2], "elbow": [-0.5, 0.3]}}
    refs = ("rnea", "crba", "lagrange", "aba-servo")
    rows = {}
    for factor in (1.0, 1e4, 5e11):
        study = run_study(StudyRequest(robot=scaled_arm(tmp_path, factor), trajectory=spec, methods=(),
                                       references=refs))
        v = study_verdicts(study).to_dict()
        assert (v["engines"]["verdict"], v["simulations"]["verdict"], v["exit_code"]) == ("agree", "hold", 0), factor
        rows[factor] = {(r.quantity, r.source, r.reference): r for r in study.rows if r.kind in ("engine", "target")}
    for factor in (1e4, 5e11):
        assert rows[factor].keys() == rows[1.0].keys()
        for key, light in rows[1.0].items():
            heavy = rows[factor][key]
            if key[2] == "aba-servo":  # the same motion: the same relative drift, to the integrator's own scatter
                assert heavy.max_rel_error == pytest.approx(light.max_rel_error, rel=0.5), key
            else:  # round-off: both within a few units in the last place of their scale
                assert heavy.max_rel_error < 1e-14 and light.max_rel_error < 1e-14, key
            dynamic = heavy.unit in ("N*m", "J", "kg*m^2")  # speeds and accelerations are the same motion's
            assert heavy.scale == pytest.approx((factor if dynamic else 1.0) * light.scale, rel=1e-12), key


SWING = {"kind": "fourier", "name": "swing", "duration": 1.0, "samples": 51, "base_frequency": 1.0,
         "samplings": ["exact"], "offset": {"shoulder": 0.3, "elbow": 0.8},
         "a": {"shoulder": [0.6, -0.2], "elbow": [-0.5, 0.3]}}


def _servo_rows(tmp_path: Path):
    study = run_study(StudyRequest(robot=scaled_arm(tmp_path, 1.0), trajectory=SWING, methods=(),
                                   references=("aba-servo",)))
    rows = [r for r in study.rows if r.kind == "target" and r.reference == "aba-servo"]
    assert rows
    return study_verdicts(study).to_dict()["simulations"]["verdict"], rows


def test_a_servo_row_off_its_bar_is_checked_by_a_second_run(tmp_path, monkeypatch):
    """The judged servo's rows that leave their bar (1e-6 of the motion) are checked by a second run, 100 times
    tighter: integrated loosely (LSODA at rtol 1e-6), the servo drifts ~1e-5 of the motion, which the second run
    measures (its estimate equals the row's error against the exact plan to a few per cent, the loose run's
    error being 100 times the tight one's): every row then passes, its note giving the estimate. Valkyrie's eps
    rows (1.03-1.21e-6 of their size at rtol 1e-10) failed the bar alone."""
    from dynval.references import aba

    monkeypatch.setitem(aba.INTEGRATORS, "servo", {**aba.INTEGRATORS["servo"], "smooth": ("LSODA", 1e-6, 1e-8)})
    verdict, rows = _servo_rows(tmp_path)
    assert verdict == "hold"
    checked = [r for r in rows if "second run" in r.note]
    assert checked and any(r.max_abs_error > 1e-6 * r.scale for r in checked)  # beyond the bar alone
    for r in checked:
        est = float(re.search(r"\), is ([0-9.e+-]+) ", r.note).group(1))
        assert r.tolerance == pytest.approx(2 * est, rel=1e-2) and r.max_abs_error <= r.tolerance
        assert est == pytest.approx(r.max_abs_error, rel=0.1), r.quantity


def test_an_engine_error_is_not_hidden_by_the_servo_check(tmp_path, monkeypatch):
    """ABA's accelerations 1 % too large (in both runs): the servo's rows leave the plan by far more than the
    integrator's estimate, and the simulation drifts."""
    from dynval.references import aba

    accel = aba.Arm.accel
    monkeypatch.setattr(aba.Arm, "accel", lambda self, q, v, tau: 1.01 * accel(self, q, v, tau))
    verdict, rows = _servo_rows(tmp_path)
    assert verdict == "drift"
    assert any(r.verdict == "fail" and "second run" in r.note for r in rows)


def test_engines_not_run_says_why_and_what_would_run_them(tmp_path):
    """A reviewer's finding: a study with rnea alone said "Engines: not run: no pair of engines ran: ; nothing
    says ..." (an empty reason after a colon). It now names the reason (the Lagrangian's note) or what to run."""
    from dynval.report.verdicts import engine_statement

    spec = {"kind": "quintic", "name": "reach", "duration": 1.0, "samples": 11, "samplings": ["exact"],
            "start": {"shoulder": 0.0, "elbow": 0.0}, "goal": {"shoulder": 0.5, "elbow": 0.3}}
    study = run_study(StudyRequest(robot=str(Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf"),
                                   trajectory=spec, methods=(), references=("rnea",)))
    head, text = engine_statement(study_verdicts(study).engines)
    assert head == "Engines: not run"
    assert text.startswith("no pair of engines ran (each engine is compared with the independently derived "
                           "`lagrange`: run it with `rnea`")
    assert ": ;" not in text and not text.startswith("no pair of engines ran: ")


def test_a_methods_best_and_worst_readings_on_hand_built_rows():
    """The rule of the verdicts' docstring on rows written here (not recomputed by a copy of the code): a reading
    fails when a row fails where defined, is undefined when a row is undefined somewhere, else passes; best is
    the first of pass < undefined < fail then the smallest largest relative error, worst the last."""
    from dynval.metrics import Row
    from dynval.report.verdicts import verdicts_of

    def row(variant, quantity, rel, verdict, where=None):
        return Row(quantity, "N*m", "mine", variant, "rnea", "exact", "joint", rel * 10.0, 3, rel * 5.0, rel, 1e-6,
                   verdict, 11, undefined_at=(4,) if verdict == "undefined" else (), verdict_where_defined=where,
                   kind="method", scale=10.0, rel_tolerance=1e-6)

    rows = [row("a", "tau1", 1e-3, "pass"), row("a", "tau2", 2e-3, "pass"),  # pass, largest 2e-3
            row("b", "tau1", 1e-4, "fail"), row("b", "tau2", 1e-2, "pass"),  # fail, largest 1e-2
            row("c", "tau1", 1e-5, "pass"), row("c", "tau2", 1e-6, "undefined", where="pass"),  # undefined
            row("d", "tau1", 5e-4, "pass"), row("d", "tau2", 1e-4, "pass"),  # pass, largest 5e-4: best
            row("e", "tau1", 0.5, "fail"), row("e", "tau2", 1e-7, "pass")]   # fail, largest 0.5: worst
    (m,) = verdicts_of(rows).methods
    assert [r.variant for r in m.readings] == ["d", "a", "c", "b", "e"]
    assert [r.verdict for r in m.readings] == ["pass", "pass", "undefined", "fail", "fail"]
    assert (m.best.variant, m.worst.variant) == ("d", "e")
    assert m.best.worst.quantity == "tau1" and m.best.worst.max_rel_error == 5e-4
    assert m.worst.worst.max_abs_error == 5.0 and m.count("pass") == 2


def test_a_subnormal_scale_is_no_scale():
    """A reviewer's finding: a row whose scale is subnormal (a quantity zero to within float64) had its relative
    error overflow to None and failed, although a row without a scale is judged on its absolute error alone."""
    from dynval.metrics import Series, compare

    k = np.arange(3)

    def series(values, source):
        return Series(quantity="tau1", unit="N*m", source=source, variant="", sampling="exact", coordinates="joint",
                      k=k, t=0.1 * k, values=np.array(values), defined=np.ones(3, dtype=bool))

    row = compare(series([1e-300, 0.0, 0.0], "a"), series([1e-310, 0.0, 0.0], "b"), scale=1e-310)
    assert (row.verdict, row.scale, row.max_rel_error) == ("pass", None, None)
    row = compare(series([2e-6, 0.0, 0.0], "a"), series([0.0, 0.0, 0.0], "b"), scale=1e-310)
    assert row.verdict == "fail" and row.max_abs_error == 2e-6  # beyond the 1e-6 N*m absolute tolerance


def test_without_the_lagrangian_the_engines_are_compared_with_mujoco(monkeypatch, tmp_path):
    """Tried on NASA's Valkyrie (58 joints, beyond the symbolic Lagrangian's 40): every engine pair was against
    `lagrange`, so "Engines: not run" although MuJoCo had run; and the reason said its id twice ("`lagrange`
    lagrange: ..."). Without the Lagrangian, Pinocchio's engines are compared with MuJoCo; the reason is said once."""
    from dynval.report.verdicts import engine_statement

    text = (Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf").read_text(encoding="utf-8")
    urdf = tmp_path / "two_link_beyond.urdf"  # bytes of its own: no Lagrangian of it derived or cached before
    urdf.write_text(text + "<!-- beyond the Lagrangian's joint limit -->\n", encoding="utf-8")
    urdf = str(urdf)
    spec = {"kind": "quintic", "name": "reach", "duration": 1.0, "samples": 11, "samplings": ["exact"],
            "start": {"shoulder": 0.0, "elbow": 0.0}, "goal": {"shoulder": 0.5, "elbow": 0.3}}
    monkeypatch.setenv("DYNVAL_LAGRANGE_MAX_JOINTS", "1")  # the two-link arm is then beyond it, as Valkyrie is
    study = run_study(StudyRequest(robot=urdf, trajectory=spec, methods=(), references=("rnea", "crba", "lagrange")))
    head, text = engine_statement(study_verdicts(study).engines)
    assert head == "Engines: not run" and "`lagrange` " in text and "`lagrange` lagrange" not in text
    pytest.importorskip("mujoco")
    study = run_study(StudyRequest(robot=urdf, trajectory=spec, methods=(),
                                   references=("rnea", "crba", "lagrange", "mujoco")))
    assert "lagrange" in study.notes  # still beyond the limit
    engine = [r for r in study.rows if r.kind == "engine"]
    assert engine and {r.reference for r in engine} == {"mujoco"} and {r.source for r in engine} == {"rnea", "crba"}
    head, text = engine_statement(study_verdicts(study).engines)
    assert head == "Engines agree" and "of `crba`, `rnea` equal those of `mujoco` at every sample" in text
