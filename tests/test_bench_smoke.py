"""The benchmark harness (``dynval bench`` / ``benchmarks/run.py``): it runs, writes the files it promises,
and its synthetic trajectory is what it claims to be. Speed is never asserted here."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dynval import bench


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """The quick mode with tiny N on the paper's 2R arm (every registered item), no paper study."""
    out = tmp_path_factory.mktemp("bench")
    code = bench.main(["--quick", "--sizes", "8,16", "--robots", "paper-2r:literal", "--out", str(out),
                       "--no-paper-study", "--budget", "0.02"])
    return code, out


def test_quick_mode_writes_valid_json_and_a_plot(quick_run):
    code, out = quick_run
    assert code == 0
    doc = json.loads((out / "paper-2r-literal.json").read_text())
    assert doc["schema"] == bench.SCHEMA and doc["status"] == "ok"
    assert doc["robot"]["name"] == "paper-2r" and doc["robot"]["model"] == "literal"
    assert doc["machine"]["cpu_model"] and doc["machine"]["threads"] >= 1 and doc["machine"]["cpu_count"] >= 1
    assert doc["versions"]["pinocchio"] and doc["versions"]["numpy"]
    assert doc["run"]["sizes"] == [8, 16] and doc["trajectory"]["dt"] == bench.DT
    assert (out / "paper-2r-literal.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_registered_method_and_reference_is_an_item(quick_run):
    from dynval.methods import METHODS
    from dynval.references import REFERENCES

    _, out = quick_run
    doc = json.loads((out / "paper-2r-literal.json").read_text())
    ids = {it["id"]: it for it in doc["items"]}
    for mid in METHODS:
        assert ids[mid]["kind"] == "method" and ids[mid]["variants"] == len(METHODS[mid].variants)
    for rid in REFERENCES:
        assert ids[rid]["kind"] == "reference"
    for baseline in (bench.BARE, "pin.rnea loop", "pin.crba loop", "pin.aba loop"):
        assert ids[baseline]["kind"] == "baseline"
    assert ids[bench.PIPELINE]["kind"] == "pipeline"
    # the 2R arm has no closures: the constraint reference is skipped with its reason, no baseline for it
    assert ids["constraint"]["status"] == "not-applicable" and "closure" in ids["constraint"]["reason"]
    assert "pin.constraintDynamics loop" not in ids


def test_measured_sizes_carry_times_spread_and_ratios(quick_run):
    _, out = quick_run
    doc = json.loads((out / "paper-2r-literal.json").read_text())
    measured = 0
    for it in doc["items"]:
        for e in it["sizes"]:
            assert e["n"] in (8, 16)
            assert e["status"] in ("measured", "capped", "skipped", "error")
            if e["status"] != "measured":
                assert e["reason"]
                continue
            measured += 1
            for key in ("per_sample_s", "cpu_per_sample_s", "run_s", "cpu_s"):
                st = e[key]
                assert st["min"] <= st["q1"] <= st["median"] <= st["q3"] <= st["max"]
            assert e["repeats"] >= 1 and e["ratio_to_bare"] > 0
            assert abs(e["run_s"]["median"] / e["n"] - e["per_sample_s"]["median"]) <= 1e-12
    bare = next(it for it in doc["items"] if it["id"] == bench.BARE)
    assert all(e["status"] == "measured" and e["ratio_to_bare"] == 1.0 for e in bare["sizes"])
    assert measured >= 10
    targets = {t["id"] for t in doc["targets"]}
    assert {"pipeline-vs-bare", "kinetostatics-throughput", "method1-throughput", "method2-throughput"} <= targets


def test_bad_options_are_one_line_errors(capsys):
    assert bench.main(["--sizes", "ten"]) == 2
    assert bench.main(["--sizes", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("bench: error: --sizes") for line in err)


def test_paper_arm_samples_are_the_series_in_both_angle_sets():
    """q = (phi1, phi2 - phi1); v, a the derivatives of the positions (central differences of the continuous
    motion with a tiny step, an independent check of the analytic derivatives)."""
    from dynval.robots import load_robot

    robot = load_robot("paper-2r")
    s = bench.synthetic_samples(robot, 400)
    assert s.coordinates == "relative" and s.sampling == "exact" and np.allclose(np.diff(s.t), bench.DT)
    np.testing.assert_array_equal(s.q[:, 0], s.phi[:, 0])
    np.testing.assert_allclose(s.q[:, 1], s.phi[:, 1] - s.phi[:, 0], atol=1e-15)
    np.testing.assert_allclose(s.v[:, 1], s.omega[:, 1] - s.omega[:, 0], atol=1e-15)
    np.testing.assert_allclose(s.a[:, 1], s.eps[:, 1] - s.eps[:, 0], atol=1e-14)
    motion = s.motion
    h = 1e-5
    for k in (0, 37, 251, 399):
        q_plus, v_plus, _ = motion.state(s.t[k] + h, 0)
        q_minus, v_minus, _ = motion.state(s.t[k] - h, 0)
        np.testing.assert_allclose((q_plus - q_minus) / (2 * h), s.v[k], atol=1e-8)
        np.testing.assert_allclose((v_plus - v_minus) / (2 * h), s.a[k], atol=1e-6)
        np.testing.assert_allclose(motion.state(s.t[k], 0)[0], s.q[k], atol=1e-15)
    from dynval.paper.path import paper_path

    phi0 = paper_path(sampling="exact").phi[0]
    assert np.max(np.abs(s.phi - phi0)) <= bench.PAPER_AMPLITUDES[0] + 1e-12
    # the series is periodic with period_samples() samples
    p = bench.period_samples()
    np.testing.assert_allclose(s.q[p:2 * p], s.q[:p], atol=1e-12)


def test_other_arms_stay_inside_their_joint_limits_and_repeat_the_seed():
    from dynval.robots import load_robot

    robot = load_robot("panda")
    a = bench.synthetic_samples(robot, 300)
    b = bench.synthetic_samples(robot, 300)
    np.testing.assert_array_equal(a.q, b.q)
    lo, hi = np.asarray(robot.model.lowerPositionLimit), np.asarray(robot.model.upperPositionLimit)
    assert np.all(a.q >= lo) and np.all(a.q <= hi)
    head = bench.head(a, 120)
    assert head.n == 120 and head.motion.segments == ((0, 119),)
    np.testing.assert_array_equal(head.q, a.q[:120])


def test_closed_loop_samples_are_one_closed_period_tiled():
    from dynval.robots import load_robot

    try:
        robot = load_robot("paper-6r2t")
    except Exception as exc:  # the 6R2T arm is built by another module; without it there is nothing to check
        pytest.skip(f"paper-6r2t does not load: {exc}")
    from dynval.loop_dynamics import ClosedLoop

    p = bench.period_samples()
    s = bench.synthetic_samples(robot, 2 * p + 7)
    assert s.case["tiled_period"] == p and s.n == 2 * p + 7
    np.testing.assert_array_equal(s.q[p:2 * p], s.q[:p])
    loop = ClosedLoop(robot.model, robot.closures)
    for k in (3, p + 3, 2 * p + 6):
        assert np.max(np.abs(loop.residual(s.q[k]))) < 1e-9
        assert np.max(np.abs(loop.jacobian(s.q[k]) @ s.v[k])) < 1e-9  # velocities meet the closure


def test_paper_study_timing_has_its_fields():
    doc = bench.bench_paper_study(repeats=1, figures=False)
    from dynval.paper.study import TRAJECTORIES

    assert doc["trajectories"] == list(TRAJECTORIES)
    assert set(doc["study_s"]) == set(TRAJECTORIES) == set(doc["first_call_s"])
    assert doc["study_total_s"] > 0 and doc["study_total_cpu_s"] > 0
    targets = bench.evaluate_targets([], doc)
    assert [t["id"] for t in targets] == ["paper-study"] and targets[0]["value"] == doc["study_total_cpu_s"]
