"""Sweeps on Dask (the dynval.sweep package).

One LocalCluster (2 worker processes) serves the whole module. The sweeps are tiny (the paper's 2R
arm, cheap methods and references). What is checked, and against what:

* the table of a 2-worker sweep against the same cases run one by one in this process, without Dask,
  on URDFs this test writes itself (masses scaled by its own text substitution);
* the perturbation against a physical law: the printed kinetostatics M1 differs from the exact one
  only by (|Fi_S1| - Fix_S1)*(yS1 - yA), a term linear in m1, so its error grows exactly by the mass
  factor;
* a worker killed mid-sweep, and a sweep interrupted in a subprocess and rerun: every case ends in the
  tables exactly once, with the numbers of an uninterrupted run;
* random draws against numpy's generator used as documented; spec errors by name.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")
distributed = pytest.importorskip("distributed")

from dynval.errors import SettingsError  # noqa: E402
from dynval.sweep import expand, parse_sweep, run_sweep  # noqa: E402

FVS = [25.0, 40.0, 50.0, 80.0, 100.0]
MASS = [0.9, 1.0, 1.1]
METHODS = ["kinetostatics", "method1"]
REFERENCES = ["rnea", "crba"]
KEY = ["quantity", "source", "variant", "reference", "sampling", "coordinates"]
NUMBERS = ["max_abs_error", "k_at_max", "rms_error", "max_rel_error", "samples_compared"]


def small_spec(**over):
    doc = {"name": "paper-2r-speeds-masses", "robots": ["paper-2r"],
           "trajectories": [{"kind": "paper-path", "vary": {"fv": FVS}}],
           "perturbations": [{"kind": "scale", "name": "mass", "mass": MASS}],
           "methods": METHODS, "references": REFERENCES, "reports": {"worst": 1, "figures": False}}
    doc.update(over)
    return doc


@pytest.fixture(scope="module")
def client():
    import logging

    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def main_sweep(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "out"
    outcome = run_sweep(parse_sweep(small_spec()), out, scheduler=client, progress=False)
    return outcome, out


def _table(out: Path, name: str = "metrics"):
    return pd.read_parquet(out / f"{name}.parquet")


def _scaled_urdf(tmp: Path, factor: float) -> Path:
    """The shipped literal 2R URDF with both masses scaled, written by this test's own substitution."""
    from dynval.robots import URDF_DIR

    text = (URDF_DIR / "paper_2r_literal.urdf").read_text()
    text, n = re.subn(r'<mass value="([0-9.]+)"/>', lambda m: f'<mass value="{float(m.group(1)) * factor!r}"/>', text)
    assert n == 2
    path = tmp / f"paper_2r_mass_{factor}.urdf"
    path.write_text(text)
    return path


def test_two_worker_table_matches_cases_run_one_by_one_without_dask(main_sweep, tmp_path):
    from dynval.paper.case import PAPER
    from dynval.paper.study import paper_study

    outcome, out = main_sweep
    assert not outcome.errors and not outcome.missing and len(outcome.cases) == len(FVS) * len(MASS)
    table = _table(out)
    for fv in FVS:
        for f in MASS:
            study = paper_study(case=dataclasses.replace(PAPER, fv=fv), methods=METHODS, references=REFERENCES,
                                urdf=str(_scaled_urdf(tmp_path, f)))
            expected = pd.DataFrame([r.to_dict() for r in study.rows]).sort_values(KEY).reset_index(drop=True)
            got = table[(table.case_fv == fv) & (table.case_mass_scale == f)].sort_values(KEY).reset_index(drop=True)
            assert len(got) == len(expected) > 0
            assert (got[KEY].to_numpy() == expected[KEY].to_numpy()).all()
            assert (got["verdict"].to_numpy() == expected["verdict"].to_numpy()).all()
            for col in NUMBERS:
                a = got[col].to_numpy(dtype=float)
                b = expected[col].astype(float).to_numpy()
                assert np.array_equal(np.isnan(a), np.isnan(b)), col
                assert np.allclose(a[~np.isnan(a)], b[~np.isnan(b)], rtol=1e-12, atol=0.0), (fv, f, col)
    # every row carries its case's parameters
    assert set(table.case_fv) == set(FVS) and set(table.case_mass_scale) == set(MASS)
    assert set(table.case_robot) == {"paper-2r"} and set(table.case_rt) == {PAPER.rt}


def test_a_sweep_folder_holding_what_dynval_did_not_write_is_refused_whole(main_sweep, tmp_path):
    """A rerun replaces a case's report/ and figures/: a user's file in either (or a case folder that is a
    link to elsewhere) is refused by name before any case runs, and the folder is left as it was."""
    import shutil

    from dynval.errors import OutputError
    from dynval.sweep.folder import check_sweep_folder

    outcome, out = main_sweep
    reported = [p for p in (out / "cases").iterdir() if (p / "report" / "metrics.json").is_file()]
    assert reported, "the fixture's sweep keeps the worst case's report"
    check_sweep_folder(out)  # as dynval wrote it: accepted
    copy = tmp_path / "copy"
    shutil.copytree(out, copy, symlinks=True)
    key = reported[0].name
    (copy / "cases" / key / "report" / "figures").mkdir(exist_ok=True)
    (copy / "cases" / key / "report" / "figures" / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match=rf"holds 'cases/{key}/report/figures/notes.txt', which dynval did not "
                                          r"write: refusing to write into it \(nothing was deleted\)"):
        check_sweep_folder(copy)
    shutil.rmtree(copy / "cases" / key / "report" / "figures")
    elsewhere = tmp_path / "elsewhere"
    (copy / "cases" / key).rename(elsewhere)
    (copy / "cases" / key).symlink_to(elsewhere)
    with pytest.raises(OutputError, match=rf"holds 'cases/{key}', which dynval did not write"):
        check_sweep_folder(copy)
    assert (elsewhere / "result.json").is_file()


def test_mass_factor_scales_the_printed_m1_error_exactly(main_sweep):
    """Printed minus exact M1 = (|Fi_S1| - Fix_S1)*(yS1 - yA): linear in m1 (weight and inertia force
    alike), independent of the inertias and of RT; so at each FV its max |error| scales by the factor."""
    _, out = main_sweep
    t = _table(out)
    sel = t[(t.source == "kinetostatics") & (t.variant == "printed") & (t.reference == "rnea")
            & (t.quantity == "M1") & (t.coordinates == "absolute") & (t.sampling == "paper-fd")]
    for fv in FVS:
        err = {f: float(sel[(sel.case_fv == fv) & (sel.case_mass_scale == f)].max_abs_error.iloc[0]) for f in MASS}
        assert err[1.0] > 1.0  # the printed form is wrong by newton-metres, not round-off
        for f in (0.9, 1.1):
            assert err[f] / err[1.0] == pytest.approx(f, rel=1e-9)
    # the x-component reading is exact with the same samples, whatever the masses: both sides were perturbed
    xc = t[(t.source == "kinetostatics") & (t.variant == "x-component") & (t.reference == "rnea")
           & (t.sampling == "paper-fd")]
    assert len(xc) and float(xc.max_rel_error.max()) < 1e-12


def test_perturbed_urdf_and_summary_are_in_the_folder(main_sweep):
    outcome, out = main_sweep
    by_params = {(c.params["fv"], c.params["mass_scale"]): c for c in outcome.cases}
    case = by_params[(50.0, 1.1)]
    text = (out / "cases" / case.key / "robot.urdf").read_text()
    masses = sorted(float(x) for x in re.findall(r'<mass value="([^"]+)"', text))
    assert masses == pytest.approx([15.0 * 1.1, 18.0 * 1.1], rel=1e-15)
    cases = _table(out, "cases")
    assert list(cases.case_index) == list(range(len(outcome.cases)))
    assert set(cases.status) == {"ok"}
    summary = (out / "summary.md").read_text()
    assert "## Methods: pass/fail and errors" in summary and "![" in summary
    assert (out / "summary.html").read_text().count("data:image/png;base64,") >= 2
    # the worst cases are linked to report folders that hold the same rows as their results
    links = re.findall(r"\(cases/([0-9a-f]{16})/report/report\.md\)", summary)
    keys = {c.id: c.key for c in outcome.cases}
    assert links and set(links) <= {keys[i] for i in outcome.reports}
    key = links[0]
    metrics = json.loads((out / "cases" / key / "report" / "metrics.json").read_text())
    result = json.loads((out / "cases" / key / "result.json").read_text())
    assert metrics["rows"] == result["rows"]


def test_same_spec_gives_the_same_bytes(main_sweep, client, tmp_path):
    _, out = main_sweep
    again = tmp_path / "again"
    run_sweep(parse_sweep(small_spec()), again, scheduler=client, progress=False, figures=False)
    for name in ("metrics.csv", "metrics.parquet", "cases.csv"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
    # a rerun into the same folder computes nothing and rewrites the same tables
    before = (again / "metrics.parquet").read_bytes()
    outcome = run_sweep(parse_sweep(small_spec()), again, scheduler=client, progress=False, figures=False)
    assert outcome.computed == [] and len(outcome.skipped) == len(outcome.cases)
    assert (again / "metrics.parquet").read_bytes() == before


def _expected_rows(main_out: Path, source: str):
    t = _table(main_out)
    t = t[t.source == source]
    return t.sort_values(["case_fv", "case_mass_scale", *KEY]).reset_index(drop=True)


def test_a_worker_killed_mid_sweep_loses_no_case_and_duplicates_none(main_sweep, client, tmp_path):
    _, main_out = main_sweep
    spec = parse_sweep(small_spec(methods=["kinetostatics"], references=["rnea"], reports={"worst": 0}))
    before = set(client.run(os.getpid).values())
    killed = []

    def kill_one(case, result):
        if not killed:
            pid = sorted(before)[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    events = []
    outcome = run_sweep(spec, tmp_path / "killed", scheduler=client, progress=False, on_result=kill_one,
                        on_event=events.append, figures=False)
    assert killed and outcome.missing == [] and not outcome.errors
    # the loss is said in one line naming the worker (Dask's own logs stay silent)
    assert len(events) == 1 and re.fullmatch(r"worker tcp://127\.0\.0\.1:\d+ lost \(it was running \d+ case\(s\)\); "
                                             r"Dask runs its cases on the other workers", events[0]), events
    for attempt in range(10):  # the nanny's new worker may still be settling in (a loaded machine)
        try:
            client.wait_for_workers(2, timeout=60)
            after = set(client.run(os.getpid).values())
            break
        except (OSError, distributed.comm.core.CommClosedError):
            time.sleep(1.0)
    assert killed[0] not in after  # the worker did die (its nanny started a new one)
    cases = _table(tmp_path / "killed", "cases")
    assert sorted(cases.case_id) == sorted(c.id for c in outcome.cases) and cases.case_id.is_unique
    t = _table(tmp_path / "killed")
    assert not t.duplicated(["case_id", *KEY]).any()
    assert t.groupby("case_id").size().nunique() == 1 and t.case_id.nunique() == len(outcome.cases)
    got = t.sort_values(["case_fv", "case_mass_scale", *KEY]).reset_index(drop=True)
    want = _expected_rows(main_out, "kinetostatics")
    assert (got[KEY].to_numpy() == want[KEY].to_numpy()).all()
    assert np.array_equal(got.max_abs_error.to_numpy(), want.max_abs_error.to_numpy())


def test_an_interrupted_sweep_resumes_and_ends_with_every_case_once(main_sweep, client, tmp_path):
    _, main_out = main_sweep
    doc = small_spec(methods=["kinetostatics"], references=["crba", "rnea"], reports={"worst": 0})
    spec_file = tmp_path / "sweep.json"
    spec_file.write_text(json.dumps(doc))
    out = tmp_path / "out"
    env = {**os.environ, "DYNVAL_TEST_WRITE_PAUSE": "0.4"}
    proc = subprocess.Popen([sys.executable, "-m", "dynval", "sweep", str(spec_file), "--out", str(out),
                             "--scheduler", client.scheduler_info()["address"], "--no-figures"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(list(out.glob("cases/*/result.json"))) < 2:
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err.decode()
    done = {p.parent.name for p in out.glob("cases/*/result.json")}
    assert 2 <= len(done) < len(FVS) * len(MASS)
    assert not list(out.glob("cases/*/.*tmp*"))  # no half-written result
    outcome = run_sweep(spec_file, out, scheduler=client, progress=False, figures=False)
    done_ids = {c.id for c in outcome.cases if c.key in done}
    assert set(outcome.skipped) == done_ids and set(outcome.computed) == {c.id for c in outcome.cases} - done_ids
    t = _table(out)
    assert t.case_id.nunique() == len(outcome.cases) and not t.duplicated(["case_id", *KEY]).any()
    got = t[t.source == "kinetostatics"].sort_values(["case_fv", "case_mass_scale", *KEY]).reset_index(drop=True)
    want = _expected_rows(main_out, "kinetostatics")
    assert (got[KEY].to_numpy() == want[KEY].to_numpy()).all()
    assert np.array_equal(got.max_abs_error.to_numpy(), want.max_abs_error.to_numpy())


def test_a_failing_case_records_its_named_error_and_the_others_run(client, tmp_path):
    doc = {"name": "one-bad", "robots": ["paper-2r"], "methods": ["kinetostatics"], "references": ["rnea"],
           "trajectories": [{"kind": "paper-path", "fv": 50},
                            {"kind": "quintic", "name": "bad", "duration": 1.0, "samples": 11,
                             "start": {"joint_A": 0.0, "no_such_joint": 0.0}, "goal": {"joint_A": 0.5}}],
           "reports": {"worst": 0}}
    outcome = run_sweep(parse_sweep(doc), tmp_path / "o", scheduler=client, progress=False, figures=False)
    cases = _table(tmp_path / "o", "cases").set_index("case_trajectory")
    assert cases.loc["paper-path", "status"] == "ok" and cases.loc["paper-path", "rows"] > 0
    assert cases.loc["bad", "status"] == "error" and cases.loc["bad", "error_type"] == "TrajectoryError"
    assert "no_such_joint" in cases.loc["bad", "error_message"] and not cases.loc["bad", "error_internal"]
    assert "no_such_joint" in (tmp_path / "o" / "summary.md").read_text()
    assert len(outcome.errors) == 1


def test_lagrange_reads_the_same_perturbed_arm_as_pinocchio():
    """The lagrange reference re-reads the URDF; Pinocchio's RNEA uses the model. On a perturbed case they
    agree to round-off, which they would not (by the 20 % of the masses) if only one side were perturbed;
    and the perturbed model's inertias are the nominal ones times the factors."""
    import pinocchio as pin

    from dynval.robots import load_robot
    from dynval.sweep.task import case_robot, run_case

    doc = small_spec(trajectories=[{"kind": "paper-path", "fv": 50}], methods=["kinetostatics"],
                     references=["rnea", "crba", "lagrange"],
                     perturbations=[{"kind": "scale", "name": "heavy", "mass": 1.2, "inertia": 0.7}])
    (case,) = expand(parse_sweep(doc))
    result = run_case(case)
    assert result["status"] == "ok", result["error"]
    cross = [r for r in result["rows"] if r["source"] in ("rnea", "crba") and r["reference"] == "lagrange"]
    assert {r["source"] for r in cross} == {"rnea", "crba"}
    assert max(r["max_rel_error"] for r in cross) < 1e-12
    nominal = load_robot("paper-2r").model
    with case_robot(case) as (robot, text):
        assert text is not None and "<visual" not in text
        for j in (1, 2):
            a, b = nominal.inertias[j], robot.model.inertias[j]
            assert b.mass == pytest.approx(1.2 * a.mass, rel=1e-15)
            assert np.allclose(b.lever, a.lever, rtol=0, atol=0)
            assert np.allclose(b.inertia, 0.7 * a.inertia, rtol=1e-13, atol=0)  # rotational inertia about the COM
            assert isinstance(b, pin.Inertia)


def test_random_draws_follow_numpy_as_documented_and_ids_are_stable():
    doc = small_spec(perturbations=[{"kind": "random", "seed": 11, "count": 3,
                                     "mass": {"distribution": "uniform", "low": 0.8, "high": 1.2},
                                     "inertia": {"distribution": "normal", "mean": 1.0, "std": 0.05}}])
    cases = expand(parse_sweep(doc))
    rng = np.random.default_rng(11)
    per_draw = []
    for _ in range(3):
        per_draw.append((rng.uniform(0.8, 1.2, 2), rng.normal(1.0, 0.05, 2)))
    for c in cases:
        m, i = per_draw[c.params["perturbation_draw"]]
        assert [c.params["mass_scale.link1"], c.params["mass_scale.link2"]] == list(m)
        assert [c.params["inertia_scale.link1"], c.params["inertia_scale.link2"]] == list(i)
    assert len({c.id for c in cases}) == len(cases) == 3 * len(FVS)
    # the same spec: the same ids; an extended sweep keeps the old cases' ids; other methods: new ids
    assert [c.id for c in expand(parse_sweep(doc))] == [c.id for c in cases]
    wider = {**doc, "trajectories": [{"kind": "paper-path", "vary": {"fv": [*FVS, 60.0]}}]}
    assert {c.id for c in cases} < {c.id for c in expand(parse_sweep(wider))}
    other = {**doc, "methods": ["kinetostatics"]}
    assert not {c.id for c in cases} & {c.id for c in expand(parse_sweep(other))}


def test_random_fourier_draws_and_quintic_durations():
    doc = {"robots": ["double_pendulum"], "methods": ["kinetostatics"], "references": ["rnea"],
           "trajectories": [{"kind": "random-fourier", "name": "excite", "seed": 5, "count": 2, "harmonics": 3,
                             "amplitude": 0.4, "base_frequency": 0.5, "duration": 2.0, "samples": 21},
                            {"kind": "quintic", "name": "reach", "samples": 11,
                             "start": {"joint1": 0.0, "joint2": 0.0}, "goal": {"joint1": 1.0, "joint2": -0.5},
                             "vary": {"duration": {"from": 1.0, "to": 2.0, "num": 3}}}]}
    try:
        cases = expand(parse_sweep(doc))
    except SettingsError as exc:
        pytest.skip(f"example-robot-data's double pendulum: {exc}")
    fourier = [c for c in cases if c.params["trajectory_kind"] == "random-fourier"]
    names = ("joint1", "joint2")
    w = 2 * np.pi * 0.5
    t = np.linspace(0.0, 4.0, 4001)  # two periods, finer than the samples
    for c in fourier:
        rng = np.random.default_rng([5, c.params["trajectory_draw"]])
        spec = c.trajectory.spec
        for name in names:  # position coefficients uniform in +-A/(sqrt(2) H), velocity ones times w*l
            draws = rng.uniform(-0.4 / (np.sqrt(2) * 3), 0.4 / (np.sqrt(2) * 3), size=(3, 2))
            lw = w * np.arange(1, 4)
            assert np.allclose(spec["a"][name], draws[:, 0] * lw, rtol=1e-15, atol=0)
            assert np.allclose(spec["b"][name], draws[:, 1] * lw, rtol=1e-15, atol=0)
            # the series of docs/trajectory-spec.md stays within the amplitude of its offset (rad)
            a, b = np.asarray(spec["a"][name]), np.asarray(spec["b"][name])
            q = sum(a[i] / lw[i] * np.sin(lw[i] * t) - b[i] / lw[i] * np.cos(lw[i] * t) for i in range(3))
            assert np.max(np.abs(q)) <= 0.4
    assert sorted(c.params["duration"] for c in cases if c.params["trajectory"] == "reach") == [1.0, 1.5, 2.0]


def test_random_fourier_on_a_closed_loop_drives_its_actuated_joints():
    """The 6R2T arm: the draws go to the actuators (offset = the middle of their URDF travel, read here with
    yourdfpy), and a case runs with the constrained dynamics and its Lagrangian agreeing."""
    import yourdfpy

    from dynval.robots import URDF_DIR
    from dynval.sweep.task import run_case

    doc = {"robots": ["paper-6r2t"], "methods": ["method1"], "references": ["constraint", "lagrange"],
           "trajectories": [{"kind": "random-fourier", "name": "excite", "seed": 7, "count": 1, "harmonics": 2,
                             "amplitude": {"prismatic": 0.05}, "base_frequency": 0.5, "duration": 2.0,
                             "samples": 21}]}
    (case,) = expand(parse_sweep(doc))
    spec = case.trajectory.spec
    urdf = yourdfpy.URDF.load(str(URDF_DIR / "paper_6r2t_literal.urdf"), build_scene_graph=False, load_meshes=False)
    travel = {j.name: (j.limit.lower, j.limit.upper) for j in urdf.robot.joints if j.name in ("joint_L3", "joint_L4")}
    assert set(spec["offset"]) == set(spec["a"]) == set(travel)
    for name, (lo, hi) in travel.items():
        assert spec["offset"][name] == pytest.approx(0.5 * (lo + hi))
    rng = np.random.default_rng([7, 0])
    lw = 2 * np.pi * 0.5 * np.arange(1, 3)
    for name in spec["a"]:  # Pinocchio's order of the actuated joints (prismatic: m), as documented
        draws = rng.uniform(-0.05 / (np.sqrt(2) * 2), 0.05 / (np.sqrt(2) * 2), size=(2, 2))
        assert np.allclose(spec["a"][name], draws[:, 0] * lw, rtol=1e-15, atol=0)
        assert np.allclose(spec["b"][name], draws[:, 1] * lw, rtol=1e-15, atol=0)
    result = run_case(case)
    rows = [r for r in result["rows"] if r["source"] == "constraint" and r["reference"] == "lagrange"]
    assert {r["quantity"] for r in rows} == {"F3", "F4"} and all(r["verdict"] == "pass" for r in rows)


@pytest.mark.parametrize("change, words", [
    ({"colour": 1}, "unknown field 'colour'"),
    ({"methods": ["method9"]}, "unknown id 'method9'"),
    ({"settings": {"cg": [2]}}, "must be 0 or 1"),
    ({"robots": ["no-such-robot"]}, "neither a known name nor a file"),
    ({"trajectories": [{"kind": "spiral"}]}, "unknown kind 'spiral'"),
    ({"trajectories": [{"kind": "paper-path", "vary": {"fv": {"from": 10, "to": 20}}}]}, "missing 'num'"),
    ({"trajectories": [{"kind": "paper-path", "fv": -5}]}, "must be positive"),
    ({"perturbations": [{"kind": "random", "count": 2, "mass": {"distribution": "uniform", "low": 0.9,
                                                                "high": 1.1}}]}, "need a seed"),
    ({"perturbations": [{"kind": "random", "seed": 1, "count": 2,
                         "mass": {"distribution": "uniform", "low": 1.1, "high": 0.9}}]}, "0 < low < high"),
    ({"perturbations": [{"kind": "scale", "mass": [0.0]}]}, "must be positive"),
    ({"reports": {"worst": -1}}, "reports.worst"),
])
def test_bad_specs_are_named_settings_errors(change, words):
    with pytest.raises(SettingsError, match=re.escape(words)):
        parse_sweep(small_spec(**change))


def test_errors_found_at_expansion_are_named():
    bad_link = small_spec(perturbations=[{"kind": "scale", "mass": 1.1, "links": ["link7"]}])
    with pytest.raises(SettingsError, match="no link 'link7' with mass"):
        expand(parse_sweep(bad_link))
    wide = small_spec(perturbations=[{"kind": "random", "seed": 0, "count": 50,
                                      "mass": {"distribution": "normal", "mean": 1.0, "std": 2.0}}])
    with pytest.raises(SettingsError, match="factors must be > 0"):
        expand(parse_sweep(wide))


def test_sweep_folder_refuses_a_foreign_folder(tmp_path):
    from dynval.cli import main

    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    spec = tmp_path / "s.json"
    spec.write_text(json.dumps(small_spec()))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "mine")]) == 2
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep"
    assert main(["sweep", str(spec), "--out", str(tmp_path / "x"), "--workers", "0"]) == 2


# --- issue 19: identity, columns, the summary, the spec's new fields -------------------------------------

def test_a_resume_after_the_installed_references_change_recomputes_exactly_the_affected_cases(
        client, tmp_path, monkeypatch):
    """mujoco's availability is hidden on the client (as if the extra were not installed): the cases that ask
    for it run without it. With it back, a resume recomputes exactly those cases (now with mujoco rows), says
    why, and reuses the others."""
    import dataclasses as dc

    from dynval.references import REFERENCES
    from dynval.sweep import main_summary

    if not REFERENCES["mujoco"].available():
        pytest.skip("the mujoco extra is not installed")
    doc = {"name": "extras", "methods": ["kinetostatics"], "reports": {"worst": 0},
           "robots": [{"robot": "paper-2r", "references": ["rnea", "mujoco"]},
                      {"robot": "paper-2r", "model": "uniform", "references": ["rnea"]}],
           "trajectories": [{"kind": "paper-path", "vary": {"fv": [25.0, 50.0]}}]}
    out = tmp_path / "extras"
    with monkeypatch.context() as m:
        m.setitem(REFERENCES, "mujoco", dc.replace(REFERENCES["mujoco"], installed=lambda: False))
        first = run_sweep(parse_sweep(doc), out, scheduler=client, progress=False, figures=False)
    assert len(first.computed) == 4 and not first.errors
    assert not (_table(out).reference == "mujoco").any()
    second = run_sweep(parse_sweep(doc), out, scheduler=client, progress=False, figures=False)
    literal = {c.id for c in second.cases if c.params["model"] == "literal"}
    assert set(second.computed) == set(second.stale) == literal and len(literal) == 2
    assert set(second.skipped) == {c.id for c in second.cases} - literal
    assert set(second.stale.values()) == {"references now installed: mujoco"}
    lines = main_summary(second, file=open(os.devnull, "w"))
    assert "resume: 2 case(s) recomputed instead of reused: references now installed: mujoco (2 case(s))" in lines
    t = _table(out)
    with_mujoco = set(t[t.reference == "mujoco"].case_model)
    assert with_mujoco == {"literal"} and t.case_id.nunique() == 4


def test_every_varied_field_is_its_own_typed_column():
    """A spec varying a load, a goal, samplings, an amplitude, gravity, servo gains, per-axis inertias and
    centres of mass: each field its own column, as many distinct values as the spec gives it, typed."""
    import pyarrow as pa

    from dynval.sweep.report import arrow_table, by_column, cases_records

    quintic = {"kind": "quintic", "name": "reach", "duration": 1.0, "samples": 11,
               "start": {"joint1": 0.0, "joint2": 0.0}, "goal": {"joint1": 0.5, "joint2": 0.2}}
    doc = {"name": "columns", "robots": ["double_pendulum"], "methods": ["method1"], "references": ["rnea"],
           "trajectories": [
               {**quintic, "vary": {"load": [{"frame": "link2", "force": [0.0, 0.0, -1.0]},
                                             {"frame": "link2", "force": [0.0, 0.0, -2.5]}]}},
               {**quintic, "name": "goals", "vary": {"goal": [{"joint1": 0.5, "joint2": 0.2},
                                                             {"joint1": 1.0, "joint2": -0.3}]}},
               {**quintic, "name": "samplings", "vary": {"samplings": [["exact"], ["exact", "paper-fd"]]}},
               {"kind": "random-fourier", "name": "excite", "seed": 1, "count": 1, "harmonics": 2,
                "base_frequency": 0.5, "duration": 2.0, "samples": 21, "vary": {"amplitude": [0.2, 0.4]}}],
           "perturbations": [{"kind": "none"},
                             {"kind": "scale", "name": "axes", "inertia": {"xx": [1.0, 1.5]}},
                             {"kind": "scale", "name": "com", "com": [[0.0, 0.0, 0.01], [0.0, 0.0, 0.02]]}],
           "settings": {"g": [9.81, 3.71], "servo": {"zeta": [0.7, 1.0]}}}
    try:
        cases = expand(parse_sweep(doc))
    except SettingsError as exc:
        pytest.skip(f"example-robot-data's double pendulum: {exc}")
    columns, records = cases_records(cases, {})
    table = arrow_table(by_column(columns, records))
    expected = {"case_load.force.z": ({-1.0, -2.5}, pa.float64()), "case_load.frame": ({"link2"}, pa.string()),
                "case_goal.joint1": ({0.5, 1.0}, pa.float64()), "case_goal.joint2": ({0.2, -0.3}, pa.float64()),
                "case_samplings": ({"exact", "exact,paper-fd"}, pa.string()),
                "case_amplitude": ({0.2, 0.4}, pa.float64()), "case_g": ({9.81, 3.71}, pa.float64()),
                "case_gravity.z": ({-9.81, -3.71}, pa.float64()), "case_servo.zeta": ({0.7, 1.0}, pa.float64()),
                "case_inertia_axes.xx": ({1.0, 1.5}, pa.float64()), "case_com_shift.z": ({0.01, 0.02}, pa.float64())}
    for name, (values, typ) in expected.items():
        col = table.column(name)
        assert col.type == typ, name
        assert {v for v in col.to_pylist() if v is not None} == values, name
    # the cases differ exactly where their columns do: no two cases have the same parameters
    params = [tuple(r[c] for c in columns if c.startswith("case_") and c not in ("case_key", "case_id",
                                                                                "case_index")) for r in records]
    assert len(set(params)) == len(cases) == 8 * 5 * 2 * 2  # 8 trajectories, 5 robots (perturbed), 2 g, 2 zeta


def test_a_load_sweep_summary_shows_the_kinetostatics_error_against_the_load(client, tmp_path):
    """RT (the load at C, N) varied: the summary has the pass/fail counts of every kinetostatics group at each
    load (checked against the metrics table, counted here with pandas) and the error against the load (its
    points against the table's rows). Physics: the printed M1 differs from the exact one by
    (|Fi_S1| - Fix_S1)*(yS1 - yA), which does not depend on RT, so its max |error| is the same at every load,
    while the x-component reading is exact on the paper's own samples at every load."""
    loads = [0.0, 250.0, 500.0, 1000.0]
    doc = {"name": "loads", "robots": ["paper-2r"], "trajectories": [{"kind": "paper-path"}],
           "settings": {"rt": loads}, "methods": ["kinetostatics"], "references": ["rnea", "crba"],
           "reports": {"worst": 1, "figures": False}}
    out = tmp_path / "loads"
    run_sweep(parse_sweep(doc), out, scheduler=client, progress=False)
    t = _table(out)
    t = t[t.source == "kinetostatics"].copy()
    printed = t[(t.variant == "printed") & (t.quantity == "M1") & (t.sampling == "paper-fd")]
    errs = printed.groupby("case_rt").max_abs_error.max()
    assert sorted(errs.index) == loads and errs.max() > 1.0
    assert np.allclose(errs.to_numpy(), errs.iloc[0], rtol=1e-9, atol=0)
    xc = t[(t.variant == "x-component") & (t.sampling == "paper-fd")]
    assert set(xc.verdict) == {"pass"} and set(xc.case_rt) == set(loads)
    # pass/fail per load, counted from the table: a group fails in a case when one of its rows fails
    t["effective"] = np.where(t.verdict == "undefined", t.verdict_where_defined, t.verdict)
    per_case = t.groupby(["variant", "quantity", "sampling", "case_rt", "case_id"]).effective.agg(
        lambda v: "fail" if (v == "fail").any() else "pass")
    counts = per_case.groupby(["variant", "quantity", "sampling", "case_rt"]).agg(
        lambda v: f"{(v == 'pass').sum()}/{(v == 'fail').sum()}")
    summary = (out / "summary.md").read_text()
    section = summary.split("### Pass/fail against `rt`")[1].split("\n## ")[0].split("\n###")[0]
    header = "| method | variant | quantity | sampling | " + " | ".join(f"rt = {x:g}" for x in loads) + " |"
    assert header in section
    for (variant, quantity, sampling), row in counts.groupby(level=[0, 1, 2]):
        cells = " | ".join(row.loc[(variant, quantity, sampling, x)] for x in loads)
        assert f"| kinetostatics | {variant} | {quantity} | {sampling} | {cells} |" in section
    assert "| kinetostatics | printed | M1 | paper-fd | " + " | ".join(["0/1"] * 4) + " |" in section
    # the figure of the error against the load, and its points (the largest max_rel_error of each group)
    assert "### kinetostatics: error against rt" in summary and (out / "figures" / "error-kinetostatics-rt.png").is_file()
    pts = pd.read_csv(out / "figures" / "error-kinetostatics-rt.csv")
    want = t.groupby(["variant", "quantity", "sampling", "case_key"]).max_rel_error.max()
    got = pts.set_index(["variant", "quantity", "sampling", "case_key"]).max_rel_error
    assert len(got) == len(want) == 12 * 2 * len(loads)
    assert np.array_equal(got.sort_index().to_numpy(), want.sort_index().to_numpy())
    assert set(pts.rt) == set(loads) and set(pts.robot) == {"paper-2r"}


def test_a_worst_case_reruns_alone_from_its_command(client, tmp_path, monkeypatch):
    """sweep.json keeps each case's generated trajectory spec and the command that reruns it alone; run from
    the spec's folder, the command writes a report whose rows are the sweep's rows of that case."""
    import shlex

    from dynval.cli import main

    monkeypatch.chdir(tmp_path)
    doc = small_spec(methods=["kinetostatics"], references=["rnea"], reports={"worst": 1},
                     trajectories=[{"kind": "paper-path", "vary": {"fv": [25.0, 50.0]}}])
    (tmp_path / "s.json").write_text(json.dumps(doc))
    outcome = run_sweep("s.json", tmp_path / "o", scheduler=client, progress=False, figures=False)
    marker = json.loads((tmp_path / "o" / "sweep.json").read_text())
    worst = json.loads((tmp_path / "o" / "cases" / outcome.cases[0].key / "result.json").read_text())
    record = next(r for r in marker["cases"] if r["key"] == worst["key"])
    assert record["trajectory"] == {"spec": {"kind": "paper-path"}, "fv": record["params"]["fv"]}
    assert record["perturbation"]["mass"] == {"link1": record["params"]["mass_scale"],
                                              "link2": record["params"]["mass_scale"]}
    words = shlex.split(record["command"])
    assert words[:5] == ["dynval", "sweep", "s.json", "--case", worst["key"]]
    assert main(words[1:] + ["--no-figures"]) == 0
    alone = json.loads((tmp_path / words[-1] / "metrics.json").read_text())
    assert alone["rows"] == worst["rows"]


def test_random_fourier_amplitudes_per_joint_kind_and_left_out_joints():
    """The Panda: revolute joints in rad, the fingers (prismatic, travel [0, 0.04] m) in m; a joint left out
    has no harmonics; a plain number cannot reach a prismatic joint; an amplitude beyond a joint's travel
    points to the spec's allow_limits."""
    base = {"kind": "random-fourier", "name": "excite", "seed": 3, "count": 1, "harmonics": 2,
            "base_frequency": 0.25, "duration": 4.0, "samples": 41}
    doc = {"robots": ["panda"], "methods": ["method1"], "references": ["rnea"],
           "trajectories": [{**base, "amplitude": {"revolute": 0.3, "prismatic": 0.01,
                                                   "joints": {"panda_joint4": 0.1}},
                             "exclude": ["panda_joint7"]}]}  # (panda_finger_joint2 is a mimic joint: no coordinate)
    (case,) = expand(parse_sweep(doc))
    spec = case.trajectory.spec
    assert "panda_joint7" not in spec["a"] and "panda_finger_joint1" in spec["a"]
    assert spec["offset"]["panda_finger_joint1"] == pytest.approx(0.02)
    w = 2 * np.pi * 0.25 * np.arange(1, 3)
    rng = np.random.default_rng([3, 0])
    for name in spec["a"]:  # Pinocchio's order; the left-out joint takes no draws
        amp = 0.01 if "finger" in name else (0.1 if name == "panda_joint4" else 0.3)
        draws = rng.uniform(-amp / (2 * np.sqrt(2)), amp / (2 * np.sqrt(2)), size=(2, 2))
        assert np.allclose(spec["a"][name], draws[:, 0] * w, rtol=1e-15, atol=0), name
    number = {**doc, "trajectories": [{**base, "amplitude": 0.3}]}
    with pytest.raises(SettingsError, match="'panda_finger_joint1' is prismatic \\(m\\) and has no amplitude"):
        expand(parse_sweep(number))
    wide = {**doc, "trajectories": [{**base, "amplitude": {"revolute": 0.3, "prismatic": 0.05}}]}
    with pytest.raises(SettingsError, match="may leave its URDF limits .* set allow_limits: true in the sweep spec"):
        expand(parse_sweep(wide))
    assert expand(parse_sweep({**wide, "allow_limits": True}))


def test_centre_of_mass_and_per_axis_inertia_changes_reach_the_model():
    """A shift of the centre of mass (m, link frame) moves Pinocchio's lever by exactly it and keeps the
    rotational inertia about the centre of mass; a per-axis factor scales Ixx alone."""
    from dynval.robots import load_robot
    from dynval.sweep.task import case_robot

    doc = small_spec(trajectories=[{"kind": "paper-path"}],
                     perturbations=[{"kind": "scale", "name": "moved", "com": [0.1, -0.2, 0.05],
                                     "inertia": {"xx": 2.0, "yy": 1.0, "zz": 1.0}}])
    (case,) = expand(parse_sweep(doc))
    nominal = load_robot("paper-2r").model
    with case_robot(case) as (robot, _):
        for j in (1, 2):
            a, b = nominal.inertias[j], robot.model.inertias[j]
            assert b.mass == a.mass
            assert np.allclose(b.lever - a.lever, [0.1, -0.2, 0.05], rtol=0, atol=1e-15)
            assert b.inertia[0, 0] == pytest.approx(2 * a.inertia[0, 0], rel=1e-15)
            assert np.array_equal(b.inertia[1:, 1:], a.inertia[1:, 1:])


def test_the_documented_example_runs(client, tmp_path):
    """docs/sweep-spec.md's example, as written: every case runs; the UR5 runs only its own methods."""
    import yaml

    text = (Path(__file__).resolve().parents[1] / "docs" / "sweep-spec.md").read_text()
    block = text.split("## Example")[1].split("```yaml\n")[1].split("```")[0]
    spec = tmp_path / "example.yaml"
    spec.write_text(block)
    assert yaml.safe_load(block)["name"] == "example"
    outcome = run_sweep(spec, tmp_path / "out", scheduler=client, progress=False)
    assert len(outcome.cases) == 2 * 2 * 2 + 2 and not outcome.errors and not outcome.missing
    t = _table(tmp_path / "out")
    assert set(t[t.case_robot == "ur5"].source) <= {"method1", "rnea", "crba"}
    assert set(t[t.case_robot == "ur5"].reference) <= {"rnea", "crba"}
    assert {"kinetostatics", "method1"} <= set(t[t.case_robot == "paper-2r"].source)
    assert (tmp_path / "out" / "summary.html").is_file()


def test_a_worker_without_a_references_extra_or_with_other_code_refuses_the_case(monkeypatch):
    """A case asking for mujoco on a worker without it, or made by a client with other code, is refused
    (named, flagged as no result of the case) instead of running without mujoco or with the other code."""
    import dataclasses as dc

    from dynval.references import REFERENCES
    from dynval.sweep.task import compute_case

    if not REFERENCES["mujoco"].available():
        pytest.skip("the mujoco extra is not installed")
    doc = small_spec(trajectories=[{"kind": "paper-path"}], perturbations=[{"kind": "none"}],
                     methods=["kinetostatics"], references=["rnea", "mujoco"])
    (case,) = expand(parse_sweep(doc))
    assert case.references == ("rnea", "mujoco")
    with monkeypatch.context() as m:
        m.setitem(REFERENCES, "mujoco", dc.replace(REFERENCES["mujoco"], installed=lambda: False))
        run = compute_case(case)
    assert run.doc["refused"] and run.doc["error"]["type"] == "WorkerMismatchError" and run.study is None
    assert "cannot run mujoco" in run.doc["error"]["message"]
    other = dc.replace(case, versions={**case.versions, "dynval_source": "0" * 64})
    run = compute_case(other)
    assert run.doc["refused"] and "dynval_source" in run.doc["error"]["message"]
    assert compute_case(case).doc["status"] == "ok"


def test_gravity_servo_and_derivatives_reach_each_case_request(tmp_path):
    """Each point of the settings grid reaches its study: gravity (m/s^2, cg applied; g along the robot's own
    down: -y for the paper's arms, -z for the others), the servo drives, the derivative scheme of a CSV."""
    from dynval.settings import Servo
    from dynval.study import study_settings
    from dynval.sweep.task import case_robot, study_request

    csv = tmp_path / "swing.csv"
    t = np.linspace(0.0, 1.0, 21)
    csv.write_text("t,joint1,joint2\n" + "".join(f"{x!r},{0.3 * x * x!r},{-0.2 * x!r}\n" for x in t))
    doc = {"robots": ["double_pendulum", "paper-2r"], "methods": ["method1"], "references": ["rnea"],
           "trajectories": [{"kind": "csv", "name": "swing", "path": "swing.csv", "robots": ["double_pendulum"]},
                            {"kind": "paper-path", "robots": ["paper-2r"]}],
           "derivatives": ["central", "spline"],
           "settings": {"cg": [0, 1], "g": [3.71], "servo": {"omega_n": [10.0], "zeta": [0.5]}}}
    try:
        cases = expand(parse_sweep(doc, base_dir=tmp_path))
    except SettingsError as exc:
        pytest.skip(f"example-robot-data's double pendulum: {exc}")
    pendulum = [c for c in cases if c.params["robot"] == "double_pendulum"]
    assert sorted((c.cg, c.derivatives) for c in pendulum) == [(0, "central"), (0, "spline"), (1, "central"),
                                                               (1, "spline")]
    assert {c.derivatives for c in cases if c.params["robot"] == "paper-2r"} == {None}  # exact derivatives
    for c in cases:
        with case_robot(c) as (robot, _):
            request = study_request(c, robot)
            settings = request.settings if request.settings is not None else study_settings(robot, request)
        down = (0.0, -1.0, 0.0) if c.params["robot"] == "paper-2r" else (0.0, 0.0, -1.0)
        assert np.allclose(settings.gravity, [3.71 * c.cg * x for x in down], rtol=0, atol=0)
        assert settings.servo == Servo(omega_n=10.0, zeta=0.5) and request.derivatives == c.derivatives
        assert request.argv == ("sweep", "SPEC", "--case", c.key)


def test_table_cells_are_written_as_their_values():
    """The CSV cell of each kind of value, written per column (repeated values formatted once): signed zeros
    stay apart (0.0 == -0.0 in Python), None is empty, bools are true/false, a float column with ints is float
    in Parquet and keeps the int's own text in the CSV."""
    import pyarrow as pa

    from dynval.sweep.report import arrow_table, csv_text

    table = {"x": [0.0, -0.0, 1.5, 1.5, None, 1.5, 1.5, 1.5], "k": [3, 3, 3, None, 3, 3, 3, 3],
             "mixed": [1, 2.5, 1, 1, 1, 1, 1, 1], "ok": [True, False, None, True, True, True, True, True],
             "s": ["a,b", None, "c", "c", "c", "c", "c", "c"]}
    lines = csv_text(table).splitlines()
    assert lines[0] == "x,k,mixed,ok,s"
    assert lines[1:4] == ['0.0,3,1,true,"a,b"', "-0.0,3,2.5,false,", "1.5,3,1,,c"]
    assert lines[4:7] == ["1.5,,1,true,c", ",3,1,true,c", "1.5,3,1,true,c"] and len(lines) == 9
    t = arrow_table(table)
    assert [t.column(n).type for n in table] == [pa.float64(), pa.int64(), pa.float64(), pa.bool_(), pa.string()]
    assert t.column("mixed").to_pylist()[:2] == [1.0, 2.5] and str(t.column("x").to_pylist()[1]) == "-0.0"


def test_a_nested_cell_of_a_subclass_is_written_as_json():
    """A tuple or mapping of a subclass (namedtuple, OrderedDict) is a JSON cell, as a plain one is."""
    from collections import OrderedDict, namedtuple

    from dynval.sweep.report import _cells

    point = namedtuple("point", "a b")
    assert _cells([point(1, 2), OrderedDict(b=1, a=2), 3.0, None]) == ["[1, 2]", '{"a": 2, "b": 1}', 3.0, None]
