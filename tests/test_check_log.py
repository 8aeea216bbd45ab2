"""``dynval check-log`` (issue 15, point 2): a torque log against the exact inverse dynamics on its own states.

The logs are made here: Pinocchio's RNEA along an analytic Fourier motion (whose exact derivatives are known),
plus a known viscous and Coulomb friction and Gaussian noise; a MuJoCo simulation written as a MuJoCo script
would write it; a ROS ``rostopic echo -p /joint_states`` export. What is asserted comes from those known
values: the friction coefficients put in, least-squares theory (the standard errors' coverage), the exact
derivatives (the derivative bound against the true error), MuJoCo's own dynamics.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dynval.checks.log import ColumnMap, check_log, fit_friction
from dynval.cli import main
from dynval.errors import SettingsError, TrajectoryError
from dynval.references.rnea import joint_torques
from dynval.robots import load_robot, urdf_bytes
from dynval.settings import Settings
from dynval.trajectories.csv_file import decimal_resolution
from dynval.trajectories.derivatives import derivatives, error_bound, noise_gain
from dynval.trajectories.spec import build_trajectory, resolve_trajectory

URDF = Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf"
JOINTS = ("shoulder", "elbow")
FV = (0.5, 0.2)   # N*m*s/rad, per joint
FC = (0.3, 0.8)   # N*m
NOISE = 0.02      # N*m


@pytest.fixture(scope="module")
def robot():
    return load_robot(str(URDF))


@pytest.fixture(scope="module")
def motion(robot):
    """401 samples over 4 s of an analytic Fourier motion, with its exact derivatives and RNEA torques."""
    spec = {"kind": "fourier", "name": "log", "duration": 4.0, "samples": 401, "base_frequency": 0.25,
            "offset": {"shoulder": 0.2, "elbow": 0.6}, "a": {"shoulder": [0.8, -0.5, 0.3], "elbow": [-0.6, 0.4]},
            "b": {"shoulder": [0.4, 0.2], "elbow": [0.3, -0.3, 0.2]}}
    s = build_trajectory(robot, resolve_trajectory(spec))["exact"]
    tau = joint_torques(robot, s.q, s.v, s.a, settings=Settings())
    return {"t": s.t, "q": s.theta, "v": s.v, "a": s.a, "tau": tau}


def write_log(path: Path, t, columns: dict, fmt: str = "%r") -> Path:
    names = ["t", *columns]
    lines = [",".join(names)] + [",".join(fmt % float(x) for x in [t[k], *(columns[c][k] for c in columns)])
                                 for k in range(len(t))]
    path.write_text("\n".join(lines) + "\n")
    return path


def native(path: Path, m, tau, *, rows=slice(None), given=False, fmt: str = "%r") -> Path:
    cols = {j: m["q"][rows, i] for i, j in enumerate(JOINTS)}
    if given:
        cols.update({f"qd:{j}": m["v"][rows, i] for i, j in enumerate(JOINTS)})
        cols.update({f"qdd:{j}": m["a"][rows, i] for i, j in enumerate(JOINTS)})
    cols.update({f"tau:{j}": tau[rows, i] for i, j in enumerate(JOINTS)})
    return write_log(path, m["t"][rows], cols, fmt)


def with_friction(m, seed=1):
    noise = NOISE * np.random.default_rng(seed).standard_normal(m["tau"].shape)
    return m["tau"] + np.asarray(FV) * m["v"] + np.asarray(FC) * np.sign(m["v"]) + noise


def test_derivative_bound_holds_and_is_tight_on_smooth_signals():
    """The Richardson bound is at least the true error and at most a few times it (both schemes, equal and
    jittered steps)."""
    rng = np.random.default_rng(0)
    for n in (51, 201, 1001):
        for jitter in (0.0, 0.3):
            h = 2.0 / (n - 1)
            t = np.linspace(0, 2, n) + jitter * h * np.r_[0, rng.uniform(-0.5, 0.5, n - 2), 0]
            w = np.array([1.7, 3.1])
            x = np.sin(w * t[:, None] + 0.4)
            v_true, a_true = w * np.cos(w * t[:, None] + 0.4), -w**2 * np.sin(w * t[:, None] + 0.4)
            for scheme in ("spline", "central"):
                v, a = derivatives(t, x, scheme)
                bv, ba = error_bound(t, x, scheme)
                ev, ea = np.abs(v - v_true).max(0), np.abs(a - a_true).max(0)
                assert np.all(bv >= ev) and np.all(ba >= ea), (n, jitter, scheme)
                assert np.all(bv <= 6 * ev) and np.all(ba <= 6 * ea), (n, jitter, scheme)


def test_noise_free_log_residual_is_at_the_derivative_bound(robot, motion, tmp_path):
    log = native(tmp_path / "clean.csv", motion, motion["tau"])
    check = check_log(robot, log, references=("rnea", "lagrange"))
    assert check.passed and check.log.scheme == "spline"
    for r in check.judged:
        i = int(r.quantity[3:]) - 1
        bar = check.bound.torque[i]
        assert r.verdict == "pass" and r.max_abs_error <= bar <= 5 * r.max_abs_error, (r.quantity, r.reference)
        assert r.tolerance == pytest.approx(bar)
    # the velocity and acceleration bounds hold against the motion's exact derivatives
    s = check.log.samples
    assert np.all(np.abs(s.a - motion["a"]).max(0) <= check.bound.acceleration)
    assert np.all(np.abs(s.v - motion["v"]).max(0) <= check.bound.velocity)
    # the report's own noise-free test signal: the bound holds there too
    for entry in check.study.meta.blocks["log"]["derivatives"]["test_signal"]:
        assert entry["qdd_error"] <= entry["qdd_bound"] and entry["qd_error"] <= entry["qd_bound"]
    # given exact derivatives: no bar, the residual is round-off
    exact = check_log(robot, native(tmp_path / "given.csv", motion, motion["tau"], given=True), references=("rnea",))
    assert exact.passed and all(r.max_abs_error < 1e-12 and r.tolerance == 1e-6 for r in exact.judged)


def test_noise_gain_and_the_files_rounding():
    """The schemes' noise gain (the infinity norm of each linear operator) against the closed form of central
    differences on uniform steps - its one-sided ends: v0 = (-3x0 + 4x1 - x2)/2h -> 4/h, a0 = (5x0 - 11x1 +
    7x2 - x3)/4h^2 -> 6/h^2 - and against the dense operator of the spline on jittered steps; the rounding
    of written decimals."""
    h = 0.01
    assert np.allclose(noise_gain(np.arange(50) * h, "central"), (4 / h, 6 / h**2), rtol=1e-12)
    t = np.cumsum(np.random.default_rng(3).uniform(0.8e-3, 1.2e-3, 700))
    v, a = derivatives(t, np.eye(len(t)), "spline")
    dense = (np.abs(v).sum(axis=1).max(), np.abs(a).sum(axis=1).max())
    assert np.allclose(noise_gain(t, "spline"), dense, rtol=1e-9)
    x = np.sin(np.arange(200) * 0.05) * 3.0
    assert decimal_resolution(["%.6f" % v for v in x]) == pytest.approx(5e-7)
    assert decimal_resolution(["%.9g" % v for v in x]) == pytest.approx(5e-9)  # 9 digits of values up to 3
    assert decimal_resolution(["1.5"] * 5) == 0.0  # a joint at rest, as written
    times = ["%.9g" % (k * 0.01) for k in range(100)]
    assert decimal_resolution(times, grid=True) == 0.0 and decimal_resolution(times) == pytest.approx(5e-3)


def test_a_log_written_with_six_decimals_is_judged_with_its_rounding(robot, motion, tmp_path):
    """Exact states and RNEA torques written with 6 decimals: the acceleration estimate magnifies the rounding
    (5e-7 rad) far beyond the scheme's own error, so the residual is beyond the bar of the same log written
    in full; the bar with the file's rounding covers it (the model and the log agree: exit 0)."""
    full = check_log(robot, native(tmp_path / "full.csv", motion, motion["tau"]), references=("rnea",))
    six = check_log(robot, native(tmp_path / "six.csv", motion, motion["tau"], fmt="%.6f"), references=("rnea",))
    assert six.passed and np.allclose(six.bound.resolution, 5e-7)
    for r, r_full in zip(six.judged, full.judged):
        i = int(r.quantity[3:]) - 1
        assert full.bound.torque[i] < r.max_abs_error <= six.bound.torque[i] <= 5 * r.max_abs_error


def test_friction_is_recovered_within_its_standard_errors(robot, motion, tmp_path):
    log = native(tmp_path / "friction.csv", motion, with_friction(motion))
    check = check_log(robot, log, friction=("viscous", "coulomb"), tolerance=5 * NOISE, references=("rnea",))
    for i, fit in enumerate(check.fits):
        (fv, fc), (sv, sc) = fit.coefficients, fit.standard_errors
        assert abs(fv - FV[i]) <= 3 * sv and abs(fc - FC[i]) <= 3 * sc, fit
        assert sv < 0.02 * FV[i] and sc < 0.02 * FC[i]
        assert fit.rms_after == pytest.approx(NOISE, rel=0.15)  # what is left is the noise put in
    assert check.passed and {r.variant for r in check.judged} == {"friction-removed"}
    # without the fit the same log is beyond the same tolerance on both joints: exit 3, rows say where
    out = tmp_path / "r"
    code = main(["check-log", str(URDF), str(log), "--tolerance", str(5 * NOISE), "--references", "rnea",
                 "--no-figures", "--out", str(out)])
    assert code == 3
    doc = json.loads((out / "metrics.json").read_text())
    failing = [r for r in doc["rows"] if r["kind"] == "method" and r["verdict"] == "fail"]
    assert {r["quantity"] for r in failing} == {"tau1", "tau2"} and all("t_at_max" in r for r in failing)
    assert any("BEYOND" in f and "shoulder" in f for f in doc["meta"]["findings"])


def test_the_standard_errors_are_calibrated():
    """Over independent noise draws about 68 % of the estimates lie within one reported standard error."""
    t = np.linspace(0, 4, 400)
    qd = 1.3 * np.sin(1.1 * t) + 0.4 * np.cos(3.0 * t)
    inside = []
    for seed in range(40):
        r = 0.5 * qd + 0.3 * np.sign(qd) + NOISE * np.random.default_rng(100 + seed).standard_normal(len(t))
        fit = fit_friction("j", r, qd, ("viscous", "coulomb"))
        inside += [abs(c - true) <= se for c, se, true in zip(fit.coefficients, fit.standard_errors, (0.5, 0.3))]
    assert 0.55 <= np.mean(inside) <= 0.8


def test_a_joint_that_disagrees_is_named_with_where(robot, motion, tmp_path):
    tau = motion["tau"].copy()
    tau[250:, 1] += 0.05  # the elbow's log drifts by 0.05 N*m after t = 2.5 s
    log = native(tmp_path / "drift.csv", motion, tau, given=True)
    check = check_log(robot, log, tolerance=0.01, references=("rnea",))
    assert not check.passed
    bad = [r for r in check.judged if r.verdict == "fail"]
    assert [r.quantity for r in bad] == ["tau2"] and bad[0].max_abs_error == pytest.approx(0.05, abs=1e-9)
    assert bad[0].k_at_max >= 250
    finding = [f for f in check.study.meta.findings if f.startswith("elbow (tau2) against rnea: BEYOND its tolerance 0.01 N*m")]
    assert finding and finding[0].endswith(", 0.04 N*m over")  # 0.05 - 0.01; no relative condition with --tolerance


@pytest.fixture(scope="module")
def slow_log(robot, tmp_path_factory):
    """A slow motion of the two-link arm without gravity (|tau| of a few mN*m, the elbow's under 3e-3 N*m),
    logged as exact RNEA with qd:, qdd: given, and its exact torques (the reference side)."""
    spec = {"kind": "quintic", "name": "slow", "duration": 4.0, "samples": 41,
            "start": {"shoulder": 0.0, "elbow": 0.3}, "goal": {"shoulder": 0.02, "elbow": 0.31}}
    s = build_trajectory(robot, resolve_trajectory(spec))["exact"]
    tau = joint_torques(robot, s.q, s.v, s.a, settings=Settings(gravity=(0.0, 0.0, 0.0)))
    return {"t": s.t, "q": s.theta, "v": s.v, "a": s.a, "tau": tau, "dir": tmp_path_factory.mktemp("slow")}


@pytest.mark.parametrize("offset", [5e-7, 2e-6, 5e-8])
def test_a_finding_names_the_condition_a_joint_breaks(robot, slow_log, offset):
    """Without --tolerance a row must meet |r| <= 1e-6 N*m AND |r| / scale <= 1e-6: an offset of 5e-7 N*m on
    the elbow (scale = its largest |torque|, ~2e-3 N*m) breaks only the relative one (2.5e-4 of the scale),
    as does 5e-8 N*m (2.5e-5); 2e-6 N*m breaks both."""
    tau = slow_log["tau"].copy()
    tau[:, 1] += offset
    log = native(slow_log["dir"] / f"off{offset:g}.csv", slow_log, tau, given=True)
    check = check_log(robot, log, gravity=(0.0, 0.0, 0.0), references=("rnea",))
    scale = float(np.abs(slow_log["tau"][:, 1]).max())  # above SCALE_FLOOR x the shoulder's: its own
    assert not check.passed and scale < 3e-3
    elbow = [f for f in check.study.meta.findings if f.startswith("elbow (tau2) against rnea: ")][0]
    assert " -" not in elbow and "derivative estimate" not in elbow
    rel = f"{offset / scale:.3g} of the scale"
    if offset < 1e-6:
        assert elbow.startswith(f"elbow (tau2) against rnea: BEYOND its relative tolerance 1e-06 of its scale "
                                f"{scale:.3g} N*m: worst |residual| {offset:.3g} N*m is {rel} at k = ")
        assert elbow.endswith("(within its absolute tolerance 1e-06 N*m)") and " over" not in elbow
    else:
        assert elbow.startswith(f"elbow (tau2) against rnea: BEYOND its tolerance 1e-06 N*m and its relative "
                                f"tolerance 1e-06 of its scale {scale:.3g} N*m: worst |residual| {offset:.3g} N*m "
                                f"({rel})")
        assert elbow.endswith(f", {offset - 1e-6:.3g} N*m over the absolute one")
    shoulder = [f for f in check.study.meta.findings if f.startswith("shoulder (tau1)")][0]
    assert shoulder.startswith("shoulder (tau1) against rnea: within its tolerance 1e-06 N*m and 1e-06 of its "
                               f"scale {np.abs(slow_log['tau'][:, 0]).max():.3g} N*m: worst |residual| ")
    assert any("meets both conditions" in c and "relative condition alone" in c for c in check.study.meta.conventions)


def test_a_raised_tolerance_says_what_raised_it(robot, slow_log):
    """The absolute tolerance is raised by the error bar of estimated derivatives (no qd:, qdd: columns), or by
    metrics.ROUNDOFF times the scale (an arm whose torques are ~1e8 N*m: 1e-5 N*m)."""
    import dataclasses

    from dynval.checks.log import _residual_finding
    from dynval.metrics import ROUNDOFF

    log = native(slow_log["dir"] / "estimated.csv", slow_log, slow_log["tau"], given=False)
    check = check_log(robot, log, gravity=(0.0, 0.0, 0.0), references=("rnea",))
    bar = float(check.bound.torque[1])
    assert bar > 1e-6  # the spline's bound on 41 samples, well above the study's 1e-6 N*m
    elbow = [f for f in check.study.meta.findings if f.startswith("elbow (tau2)")][0]
    assert f"its tolerance {bar:.3g} N*m (its error bar from the derivative estimates and the file's rounding; " \
           "the study's is 1e-06 N*m)" in elbow
    row = check.judged[1]
    big = dataclasses.replace(row, scale=1e8, tolerance=ROUNDOFF * 1e8, max_abs_error=2e-5, max_rel_error=2e-13,
                              rel_tolerance=1e-6, verdict="fail", verdict_where_defined=None)
    text = _residual_finding(big, where="k = 0", own=1e-6, bar=0.0)
    assert text.startswith("BEYOND its tolerance 1e-05 N*m (1e-13 of its scale, float64's round-off at this size; "
                           "the study's is 1e-06 N*m): worst |residual| 2e-05 N*m at k = 0")
    assert text.endswith(", 1e-05 N*m over (within 1e-06 of its scale 1e+08 N*m)")


def test_a_log_that_matches_rnea_still_exits_3_when_the_engines_disagree(robot, motion, tmp_path, monkeypatch,
                                                                          capsys):
    """The forearm's iyy (its joints turn about -y) 20 % larger in the file the Lagrangian reads (Pinocchio keeps
    the original): the exact log passes against rnea, but rnea and lagrange disagree on tau1 and tau2, so the
    check cannot be trusted."""
    from urdf_edits import perturbed

    from dynval.cli import check_log as cli_check_log

    wrong = perturbed(robot, tmp_path, 'ixx="0.001" ixy="0" ixz="0" iyy="0.03"', 'ixx="0.001" ixy="0" ixz="0" iyy="0.036"')
    log = native(tmp_path / "exact.csv", motion, motion["tau"], given=True)
    check = check_log(wrong, log, tolerance=1e-6, references=("rnea", "lagrange"))
    judged_rnea = [r for r in check.judged if r.reference == "rnea"]
    assert judged_rnea and all((r.verdict_where_defined or r.verdict) == "pass" for r in judged_rnea)
    engines = [r for r in check.study.rows if r.kind == "engine"]
    assert any(r.source == "rnea" and r.reference == "lagrange" and r.verdict == "fail" for r in engines)
    monkeypatch.setattr(cli_check_log, "check_log", lambda *args, **kwargs: check)
    code = main(["check-log", str(URDF), str(log), "--no-figures", "--out", str(tmp_path / "r")])
    assert code == 3
    assert "vs lagrange" in capsys.readouterr().err


def test_unequal_steps_and_gaps_are_handled_duplicates_refused(robot, motion, tmp_path):
    keep = np.r_[0:150, 190:401]  # a gap of 0.4 s (40 steps) after k = 149
    check = check_log(robot, native(tmp_path / "gap.csv", motion, motion["tau"], rows=keep), references=("rnea",))
    assert check.log.pieces == (150,) and check.passed
    s = check.log.samples  # the pieces are differentiated apart: no smearing across the gap
    assert np.abs(s.a - motion["a"][keep]).max() <= check.bound.acceleration.max()
    short = np.r_[0:150, 190:193, 240:401]  # a piece of three samples between two gaps
    with pytest.raises(TrajectoryError, match="too few to estimate"):
        check_log(robot, native(tmp_path / "short.csv", motion, motion["tau"], rows=short), references=("rnea",))
    lone = np.r_[0:150, 190, 240:401]  # given rates: a one-sample piece is fine
    given = check_log(robot, native(tmp_path / "lone.csv", motion, motion["tau"], rows=lone, given=True),
                      references=("rnea",))
    assert given.log.pieces == (150, 151) and given.passed and given.log.scheme is None
    text = (tmp_path / "gap.csv").read_text().splitlines()
    (tmp_path / "dup.csv").write_text("\n".join(text[:11] + [text[10]] + text[11:]) + "\n")
    code = main(["check-log", str(URDF), str(tmp_path / "dup.csv"), "--no-figures", "--out", str(tmp_path / "d")])
    assert code == 2
    with pytest.raises(TrajectoryError, match="a duplicated sample"):
        check_log(robot, tmp_path / "dup.csv")
    with pytest.raises(SettingsError, match="--friction takes"):
        check_log(robot, tmp_path / "gap.csv", friction=("stribeck",))


def test_a_ros_joint_states_export(robot, motion, tmp_path):
    """``rostopic echo -p /joint_states``: %time in ns since 1970, text columns, the publisher's own joint order
    (elbow first) with a joint the URDF does not have, read by the name columns."""
    t_ns = 1_718_000_000_123_456_789 + np.round(motion["t"] * 1e9).astype(np.int64)
    n = 3  # the file's order: elbow, gripper, shoulder
    head = ["%time", "field.header.seq", "field.header.stamp", "field.header.frame_id",
            *(f"field.{f}{i}" for f in ("name", "position", "velocity", "effort") for i in range(n))]
    tau = with_friction(motion)

    def row(k, names=("elbow", "gripper", "shoulder")):
        q, v, e = motion["q"][k], motion["v"][k], tau[k]
        return ",".join([str(t_ns[k]), str(k), str(t_ns[k]), "", *names, *(repr(float(x)) for x in (
            q[1], 0.01, q[0], v[1], 0.0, v[0], e[1], 0.5, e[0]))])

    path = tmp_path / "joint_states.csv"
    path.write_text("\n".join([",".join(head), *(row(k) for k in range(len(t_ns)))]) + "\n")
    cmap = ColumnMap.parse("t=%time,name=field.name{i},q=field.position{i},qd=field.velocity{i},tau=field.effort{i}",
                           time_scale=1e-9)
    ros = check_log(robot, path, columns=cmap, friction=("viscous", "coulomb"), tolerance=5 * NOISE,
                    references=("rnea",))
    mine = check_log(robot, native(tmp_path / "same.csv", motion, tau), friction=("viscous", "coulomb"),
                     tolerance=5 * NOISE, references=("rnea",))
    assert np.array_equal(ros.log.samples.t, np.round(motion["t"] * 1e9) * 1e-9)  # ns resolution kept
    assert ros.log.given == ("qd:elbow", "qd:shoulder") and ros.log.file_joints == ("elbow", "gripper", "shoulder")
    assert np.array_equal(ros.log.tau, tau)  # each joint's effort found by its name
    for a, b in zip(ros.fits, mine.fits):
        assert np.allclose(a.coefficients, b.coefficients, atol=3 * max(b.standard_errors))
    with pytest.raises(TrajectoryError, match="no column 'field.name0'"):
        check_log(robot, native(tmp_path / "plain.csv", motion, tau), columns=cmap)
    lines = path.read_text().splitlines()
    lines[8] = row(7, names=("shoulder", "gripper", "elbow"))
    (tmp_path / "swapped.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(TrajectoryError, match="'field.name0' names 'elbow' at k = 0 and 'shoulder' at k = 7"):
        check_log(robot, tmp_path / "swapped.csv", columns=cmap)
    with pytest.raises(SettingsError, match="put {i} in it"):
        ColumnMap.parse("name=field.name")


def test_a_mujoco_simulation_log(robot, tmp_path):
    """A MuJoCo script's log (time, qpos[i], qvel[i], qacc[i], qfrc_applied[i]) of the same URDF driven by a PD
    loop: MuJoCo's dynamics and Pinocchio's agree on every logged state."""
    mujoco = pytest.importorskip("mujoco")
    from dynval.references.mujoco import prepared_urdf  # the URDF as MuJoCo should read it (no meshes)

    model = mujoco.MjModel.from_xml_string(prepared_urdf(urdf_bytes(robot))[0])
    model.opt.timestep = 1e-3
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    data = mujoco.MjData(model)
    data.qpos[:] = (0.3, 0.5)
    rows = []
    for k in range(600):
        goal = np.array([0.3 + 0.4 * np.sin(2.0 * data.time), 0.5 + 0.5 * np.sin(3.0 * data.time)])
        data.qfrc_applied[:] = 60.0 * (goal - data.qpos) - 8.0 * data.qvel  # a PD drive in the script
        mujoco.mj_forward(model, data)
        rows.append([data.time, *data.qpos, *data.qvel, *data.qacc, *data.qfrc_applied])
        mujoco.mj_step(model, data)
    head = ["time", "qpos[0]", "qpos[1]", "qvel[0]", "qvel[1]", "qacc[0]", "qacc[1]", "qfrc_applied[0]",
            "qfrc_applied[1]"]
    path = tmp_path / "mujoco.csv"
    path.write_text("\n".join([",".join(head)] + [",".join(repr(float(x)) for x in r) for r in rows]) + "\n")
    cmap = ColumnMap.parse("t=time,q=qpos[{i}],qd=qvel[{i}],qdd=qacc[{i}],tau=qfrc_applied[{i}]")
    check = check_log(robot, path, columns=cmap, references=("rnea", "lagrange"))
    assert check.passed and all(r.max_abs_error < 1e-9 for r in check.judged)
    # positions only (velocities and accelerations estimated): within the derivative bound
    only_q = ColumnMap.parse("t=time,q=qpos[{i}],tau=qfrc_applied[{i}]")
    est = check_log(robot, path, columns=only_q, references=("rnea",))
    assert est.passed and all(r.max_abs_error > 1e-9 for r in est.judged)


@pytest.mark.filterwarnings("ignore::dynval.trajectories.common.JointLimitWarning")
def test_a_panda_log_whose_finger_is_a_mimic_joint(tmp_path):
    """Pinocchio's RNEA derivatives refuse mimic joints (check-log on the Panda was an internal error): the
    error bar goes through the tree model. Second algorithm: pin.crba on the mimic model and dtau/dqd by central
    differences of its RNEA (exact to round-off: RNEA is quadratic in qd)."""
    import pinocchio as pin

    panda = load_robot("panda")
    names = panda.joint_names
    spec = {"kind": "fourier", "name": "p", "duration": 1.0, "samples": 41, "base_frequency": 1.0,
            "offset": dict(zip(names, [0, -0.5, 0, -2.0, 0, 1.5, 0.8, 0.02])),
            "a": {n: [0.01] if "finger" in n else [0.3, -0.1] for n in names}}
    s = build_trajectory(panda, resolve_trajectory(spec), allow_limits=True)["exact"]
    tau = joint_torques(panda, s.q, s.v, s.a, settings=Settings())
    path = write_log(tmp_path / "panda.csv", s.t, {**{n: s.q[:, i] for i, n in enumerate(names)},
                                                     **{f"tau:{n}": tau[:, i] for i, n in enumerate(names)}})
    check = check_log(panda, path, references=("rnea",), allow_limits=True)
    assert check.passed
    model = panda.model.copy()
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    data = model.createData()
    ls = check.log.samples
    want = np.zeros(panda.nv)
    for k in range(ls.n):
        mass = pin.crba(model, data, ls.q[k])
        mass = np.triu(mass) + np.triu(mass, 1).T
        h = 1e-3
        dtau_dv = np.column_stack([(pin.rnea(model, data, ls.q[k], ls.v[k] + h * e, ls.a[k])
                                    - pin.rnea(model, data, ls.q[k], ls.v[k] - h * e, ls.a[k])) / (2 * h)
                                   for e in np.eye(panda.nv)])
        want = np.maximum(want, np.abs(mass) @ check.bound.acceleration + np.abs(dtau_dv) @ check.bound.velocity)
    assert np.allclose(check.bound.torque, want, rtol=1e-7, atol=0)


def test_the_time_scale_is_applied_before_the_time_checks(robot, motion, tmp_path):
    """Issue 17, class 3: `--time-scale` multiplied the times after the limit and increase checks, so 1e308
    overflowed them to inf (an internal error in the spline) and 1e20 ran a log lasting 4e20 s; a 20 s log in
    nanoseconds (2e10 ns, relative to its first row) was refused as beyond 1e10 s. The checks now see the
    scaled times: the limit is 1e10 s, a step that float64 cannot hold once scaled is named."""
    from dynval.trajectories.csv_file import parse_csv

    text = "t,x\n" + "".join(f"{k * 10**9},{k}\n" for k in range(21))  # 0 .. 20 s in ns
    table = parse_csv(text, source="ns.csv", relative_time=True, time_scale=1e-9)
    assert np.allclose(table.t, np.arange(21.0), rtol=1e-15, atol=0)  # refused before: 2e10 "s" unscaled
    with pytest.raises(TrajectoryError, match=r"t = 1e\+20 s at k = 1 \(the 't' column times the time scale 1e\+11\)"):
        parse_csv(text, source="ns.csv", relative_time=True, time_scale=1e11)
    with pytest.raises(TrajectoryError, match="a step too small for float64 once scaled"):
        parse_csv("t,x\n1.0,0\n1.1,1\n1.2,2\n", source="s.csv", time_scale=5e-324)  # 1.1 * 5e-324 == 5e-324
    with pytest.raises(TrajectoryError, match=r"the step from k = 0 to k = 1 is 1e-13 s \(the 't' column times "
                                              r"the time scale 1e-13\), shorter than the 1e-12 s dynval accepts"):
        parse_csv("t,x\n0,0\n1,1\n2,2\n", source="s.csv", time_scale=1e-13)
    log = native(tmp_path / "log.csv", motion, motion["tau"])
    with pytest.raises(TrajectoryError, match="shorter than the 1e-12 s dynval accepts"):
        check_log(robot, log, columns=ColumnMap.parse(None, time_scale=1e-308))
    for scale in (1e308, 1e20):
        with pytest.raises(TrajectoryError, match="beyond the 1e\\+10 s dynval accepts"):
            check_log(robot, log, columns=ColumnMap.parse(None, time_scale=scale))
