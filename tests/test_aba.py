"""Forward-dynamics references (references/aba.py) checked against physics and a second algorithm.

Independent values used here: the textbook closed-form 2R dynamics (tests/closed_form_2r.py, and the
mass matrix and angular momentum written out below), the printed path of C, energy and angular
momentum conservation, and scipy integrating the closed-form equations of motion.
"""

import json
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from closed_form_2r import paper_parameters, tau_closed_form
from dynval.cli import main
from dynval.paper.case import PAPER
from dynval.paper.path import PathMotion, paper_path
from dynval.references import aba
from dynval.settings import Servo


def series_of(out, quantity, source):
    found = [s for s in out if s.quantity == quantity and s.source == source]
    assert len(found) == 1, (quantity, source, [s.key for s in out])
    return found[0]


def mass_matrix(q, p):
    """The 2R mass matrix in relative coordinates (textbook closed form), (N, 2, 2)."""
    c2 = np.cos(q[:, 1])
    m11 = p["I1"] + p["I2"] + p["m1"] * p["a1"] ** 2 + p["m2"] * (p["l1"] ** 2 + p["a2"] ** 2 + 2 * p["l1"] * p["a2"] * c2)
    m12 = p["I2"] + p["m2"] * (p["a2"] ** 2 + p["l1"] * p["a2"] * c2)
    m22 = np.full_like(c2, p["I2"] + p["m2"] * p["a2"] ** 2)
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)


def kinetic_energy(q, v, p):
    return 0.5 * np.einsum("ni,nij,nj->n", v, mass_matrix(q, p), v)


def angular_momentum_about_a(q, v, p):
    """H_A (kg*m^2/s): sum of m*(r_S x v_S)_z + I*omega_abs over both links, from absolute angles."""
    f1, f2 = q[:, 0], q[:, 0] + q[:, 1]
    w1, w2 = v[:, 0], v[:, 0] + v[:, 1]
    xs1, ys1 = p["a1"] * np.cos(f1), p["a1"] * np.sin(f1)
    vxs1, vys1 = -p["a1"] * np.sin(f1) * w1, p["a1"] * np.cos(f1) * w1
    xs2 = p["l1"] * np.cos(f1) + p["a2"] * np.cos(f2)
    ys2 = p["l1"] * np.sin(f1) + p["a2"] * np.sin(f2)
    vxs2 = -p["l1"] * np.sin(f1) * w1 - p["a2"] * np.sin(f2) * w2
    vys2 = p["l1"] * np.cos(f1) * w1 + p["a2"] * np.cos(f2) * w2
    return (p["m1"] * (xs1 * vys1 - ys1 * vxs1) + p["I1"] * w1
            + p["m2"] * (xs2 * vys2 - ys2 * vxs2) + p["I2"] * w2)


@pytest.fixture(scope="module")
def robot():
    from dynval.robots import load_robot

    return load_robot("paper-2r", model="literal")


@pytest.fixture(scope="module")
def samples():
    return {s: paper_path(sampling=s) for s in ("paper-fd", "exact")}


@pytest.fixture(scope="module")
def settings():
    return PAPER.settings()


def test_arm_forward_and_inverse_dynamics_match_the_closed_form(robot, settings):
    """Arm.torque = the textbook 2R equations with gravity and RT at C; Arm.accel inverts it."""
    rng = np.random.default_rng(3)
    arm = aba.Arm(robot, gravity=settings.gravity_vector, load_frame="C", load_force=settings.load_force)
    p = paper_parameters("literal")
    q, v, a = rng.normal(size=(3, 20, 2))
    expected = tau_closed_form(q, v, a, **p, g0=9.81, rt=500.0)
    for i in range(20):
        tau = arm.torque(q[i], v[i], a[i])
        np.testing.assert_allclose(tau, expected[i], rtol=1e-11, atol=1e-8)
        np.testing.assert_allclose(arm.accel(q[i], v[i], tau), a[i], rtol=1e-9, atol=1e-9)


def test_path_motion_is_the_exact_path_at_any_time(samples):
    """At the sample times the motion is the exact sampling; C moves at (-2.5, 0) then (0, 2.5) m/s."""
    exact = samples["exact"]
    motion = exact.motion
    assert isinstance(motion, PathMotion) and motion.segments == ((0, 50), (50, 100))
    for seg, (k0, k1) in enumerate(motion.segments):
        ks = np.arange(k0 + (seg > 0), k1 + 1)
        q, v, acc = motion.state(exact.t[ks], seg)
        np.testing.assert_allclose(q, exact.q[ks], atol=1e-12)
        np.testing.assert_allclose(v, exact.v[ks], atol=1e-12)
        ok = exact.a_defined[ks]
        np.testing.assert_allclose(acc[ok], exact.a[ks][ok], atol=1e-10)
    # C's velocity by the Jacobian of the absolute angles, at odd times on each segment, both ends of the corner
    for seg, t, vc in ((0, 0.313, (-2.5, 0.0)), (0, 1.0, (-2.5, 0.0)), (1, 1.0, (0.0, 2.5)), (1, 1.777, (0.0, 2.5))):
        phi, w, _ = motion.absolute(t, seg)
        vx = -6 * np.sin(phi[0]) * w[0] - 5 * np.sin(phi[1]) * w[1]
        vy = 6 * np.cos(phi[0]) * w[0] + 5 * np.cos(phi[1]) * w[1]
        np.testing.assert_allclose([vx, vy], vc, atol=1e-12)
        q_scalar = motion.state(t, seg)[0]
        np.testing.assert_allclose(q_scalar, motion.state(np.array([t]), seg)[0][0], atol=1e-14)


def test_replay_keeps_c_on_the_printed_path(robot, samples, settings):
    """Open-loop exact torques, restarted at the corner: C within 1e-6 m of XC, YC as Appendix step 1 prints."""
    out = aba.run(robot, samples["exact"], settings=settings, scenario="replay")
    k = np.arange(101)
    xc_printed = np.where(k <= 50, 10 - 0.05 * k, 10 - 0.05 * 50)
    yc_printed = np.where(k <= 50, 3.0, 3 + 0.05 * (k - 50))
    xc, yc = series_of(out, "xC", "aba-replay"), series_of(out, "yC", "aba-replay")
    assert xc.defined.all() and yc.defined.all()
    drift = np.hypot(xc.values - xc_printed, yc.values - yc_printed)
    assert drift.max() <= 1e-6
    for i in (1, 2):
        w = series_of(out, f"omega{i}", "aba-replay")
        np.testing.assert_allclose(w.values, samples["exact"].omega[:, i - 1], atol=1e-6)
        e = series_of(out, f"eps{i}", "aba-replay")
        assert list(e.k[~e.defined]) == [50]  # the restart at the corner is an impulse of the plan
    # on samples without a continuous motion there is nothing to replay
    assert aba.run(robot, samples["paper-fd"], settings=settings, scenario="replay") == []


@pytest.mark.parametrize("sampling", ["paper-fd", "exact"])
def test_free_coast_conserves_energy_and_angular_momentum(robot, samples, settings, sampling):
    """No torque, no gravity, no load: T and H_A (closed forms, not the code's) constant to 1e-8."""
    s = samples[sampling]
    sim = aba.simulate(robot, s, settings=settings, scenario="free-coast")
    assert sim.defined.all()
    np.testing.assert_allclose(sim.q[1], s.q[1], atol=1e-15)
    np.testing.assert_allclose(sim.v[1], s.v[1], atol=1e-15)
    p = paper_parameters("literal")
    energy = kinetic_energy(sim.q, sim.v, p)
    momentum = angular_momentum_about_a(sim.q, sim.v, p)
    assert np.max(np.abs(energy / energy[1] - 1)) <= 1e-8
    assert np.max(np.abs(momentum - momentum[1])) <= 1e-8 * abs(momentum[1])
    # the arm really moves (a coast that stands still would conserve anything)
    assert np.max(np.abs(sim.q - sim.q[1])) > 0.1
    # and the reference's own T series agrees with the closed form
    t_series = series_of(aba.run(robot, s, settings=settings, scenario="free-coast"), "T", "aba-free-coast")
    np.testing.assert_allclose(t_series.values, energy, rtol=1e-10)


def test_paper_torques_agree_with_closed_form_equations_integrated_by_scipy(robot, samples, settings):
    """Held torques, sample k's over (t_k-1, t_k]: the closed-form equations of motion, integrated here
    with scipy, give the same states (a second algorithm: no Pinocchio, no kinetostatics)."""
    s = samples["paper-fd"]
    p = paper_parameters("literal")
    tau = tau_closed_form(s.q, s.v, s.a, **p, g0=9.81, rt=500.0)  # = the paper's M1 + M2, M2 (x-component)

    def rhs(t, y, tk):
        q, v = y[None, :2], y[None, 2:]
        h = tau_closed_form(q, v, np.zeros_like(v), **p, g0=9.81, rt=500.0)[0]
        return np.concatenate([y[2:], np.linalg.solve(mass_matrix(q, p)[0], tk - h)])

    y = np.concatenate([s.q[0], s.v[0]])
    states = [y]
    for k in range(1, s.n):
        sol = solve_ivp(rhs, (s.t[k - 1], s.t[k]), y, args=(tau[k],), method="DOP853", rtol=1e-11, atol=1e-13)
        y = sol.y[:, -1]
        states.append(y)
    states = np.array(states)
    sim = aba.simulate(robot, s, settings=settings, scenario="paper-torques")
    assert sim.defined.all()
    np.testing.assert_allclose(sim.q, states[:, :2], atol=1e-7)
    np.testing.assert_allclose(sim.v, states[:, 2:], atol=1e-6)
    # the paper's own torques do not keep C on the path: open loop, it drifts by centimetres or more
    out = aba.run(robot, s, settings=settings, scenario="paper-torques")
    xc = series_of(out, "xC", "aba-paper-torques").values
    assert np.max(np.abs(xc - s.case["xc"])) > 0.01
    assert aba.run(robot, samples["exact"], settings=settings, scenario="paper-torques") == []


def _tracking(robot, s, settings, feedforward):
    st = PAPER.settings()
    st = type(st)(gravity=st.gravity, load=st.load, report=st.report, servo=Servo(feedforward=feedforward))
    out = aba.run(robot, s, settings=st, scenario="servo")
    dc = np.hypot(series_of(out, "xC", "aba-servo").values - s.case["xc"],
                  series_of(out, "yC", "aba-servo").values - s.case["yc"])
    dw = np.abs(np.stack([series_of(out, f"omega{i}", "aba-servo").values for i in (1, 2)], 1) - s.omega)
    return dc, dw


@pytest.mark.parametrize("sampling", ["paper-fd", "exact"])
def test_servo_tracks_better_with_feedforward(robot, samples, settings, sampling):
    s = samples[sampling]
    dc_ff, dw_ff = _tracking(robot, s, settings, True)
    dc_pd, dw_pd = _tracking(robot, s, settings, False)
    assert np.sqrt(np.mean(dc_ff**2)) < 0.5 * np.sqrt(np.mean(dc_pd**2))
    assert np.max(dw_ff) < np.max(dw_pd)
    # without feed-forward the PD alone holds gravity and RT: C sags by a visible amount
    assert np.max(dc_pd) > 1e-3
    if sampling == "exact":
        # exact feed-forward from the exact start state: no tracking error until the corner
        assert np.max(dc_ff[:51]) <= 1e-6 and np.max(dw_ff[:51]) <= 1e-6


def test_servo_gains_follow_natural_frequency_and_damping(robot, samples):
    """Kp = M_ii(q0)*omega_n^2, Kd = 2*zeta*omega_n*M_ii(q0), with M from the closed form."""
    s = samples["exact"]
    st = PAPER.settings()
    st = type(st)(gravity=st.gravity, load=st.load, report=st.report, servo=Servo(omega_n=7.0, zeta=0.3))
    kp, kd = aba.servo_gains(robot, s.q[0], st)
    m = mass_matrix(s.q[:1], paper_parameters("literal"))[0]
    np.testing.assert_allclose(kp, np.diag(m) * 49.0, rtol=1e-12)
    np.testing.assert_allclose(kd, 2 * 0.3 * 7.0 * np.diag(m), rtol=1e-12)


def test_failed_integration_leaves_the_rest_undefined_with_a_reason(robot, settings):
    arm = aba.Arm(robot, gravity=settings.gravity_vector, load_frame=None, load_force=np.zeros(3))
    t = np.array([0.0, 0.1, 0.2])
    good = aba.Piece(0.0, 0.1, np.array([0, 1]), lambda time, q, v: np.zeros(2), np.array([0.3, 0.2, 0.0, 0.0]))
    bad = aba.Piece(0.1, 0.2, np.array([2]), lambda time, q, v: np.full(2, np.nan))
    sim = aba.integrate(arm, [good, bad], t, 2, {"smooth": ("DOP853", 1e-8, 1e-10)})
    assert list(sim.defined) == [True, True, False]
    assert "failed" in sim.why_undefined and "t = 0.1" in sim.why_undefined


def test_an_integration_beyond_its_evaluation_budget_stops_with_a_reason(robot, settings, monkeypatch):
    """DYNVAL_MAX_EVALUATIONS bounds one simulation's evaluations of the dynamics, all pieces together: with the
    budget equal to what scipy's DOP853 counts for the first piece alone (sol.nfev, its own count), that piece
    is defined and the second stops at its first evaluation; and a solver's warnings (numpy's overflow on a
    diverging state) end a piece with their words, never reaching the terminal (also under -W error)."""
    arm = aba.Arm(robot, gravity=settings.gravity_vector, load_frame=None, load_force=np.zeros(3))
    start = np.array([0.3, 0.2, 0.0, 0.0])

    def rhs(time, y):
        return np.concatenate((y[2:], arm.accel(y[:2], y[2:], np.zeros(2))))

    first = solve_ivp(rhs, (0.0, 0.1), start, method="DOP853", rtol=1e-8, atol=1e-10, t_eval=[0.0, 0.1])
    t = np.array([0.0, 0.1, 0.2])
    pieces = [aba.Piece(0.0, 0.1, np.array([0, 1]), lambda time, q, v: np.zeros(2), start),
              aba.Piece(0.1, 0.2, np.array([2]), lambda time, q, v: np.zeros(2))]
    monkeypatch.setenv("DYNVAL_MAX_EVALUATIONS", str(first.nfev))
    sim = aba.integrate(arm, pieces, t, 2, {"smooth": ("DOP853", 1e-8, 1e-10)})
    assert list(sim.defined) == [True, True, False]
    np.testing.assert_allclose(sim.q[1], first.y[:2, 1], rtol=0, atol=0)
    assert sim.why_undefined == (f"the integration stopped at t = 0.1 s after {first.nfev:,} evaluations of the "
                                 "dynamics, the limit of one simulation (raise it with --max-evaluations N or "
                                 "$DYNVAL_MAX_EVALUATIONS)")
    monkeypatch.delenv("DYNVAL_MAX_EVALUATIONS")
    assert aba.integrate(arm, pieces, t, 2, {"smooth": ("DOP853", 1e-8, 1e-10)}).defined.all()
    huge = aba.Piece(0.0, 1e3, np.array([0, 1]), lambda time, q, v: np.full(2, 1e200), start)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sim = aba.integrate(arm, [huge], np.array([0.0, 1e3]), 2, {"smooth": ("DOP853", 1e-10, 1e-12)})
    assert not sim.defined.any() and "overflow encountered" in sim.why_undefined


def test_study_rows_name_the_drift_of_each_scenario():
    """The plan rows: one per scenario and sampling it runs on, and their verdicts say what physics says."""
    from dynval.paper.study import paper_study

    study = paper_study(methods=["kinetostatics"],
                        references=["aba-replay", "aba-paper-torques", "aba-free-coast", "aba-servo"])
    rows = {(r.quantity, r.variant, r.reference, r.sampling): r for r in study.rows if r.source == "plan"}
    assert {(ref, smp) for _, _, ref, smp in rows} == {
        ("aba-replay", "exact"), ("aba-paper-torques", "paper-fd"), ("aba-free-coast", "paper-fd"),
        ("aba-free-coast", "exact"), ("aba-servo", "paper-fd"), ("aba-servo", "exact")}
    for q in ("xC", "yC", "omega1", "omega2", "T"):
        assert rows[(q, "path", "aba-replay", "exact")].verdict == "pass"
    assert rows[("xC", "path", "aba-paper-torques", "paper-fd")].max_abs_error > 0.01
    for smp in ("paper-fd", "exact"):
        assert rows[("T", "coast", "aba-free-coast", smp)].max_rel_error <= 1e-8
    # series.csv gets each plan series once
    keys = [s.key for s in study.series]
    assert len(keys) == len(set(keys))


def test_cli_servo_options_are_recorded_and_checked(tmp_path, capsys):
    out = tmp_path / "r"
    code = main(["paper", "--out", str(out), "--methods", "kinetostatics", "--references", "aba-free-coast",
                 "--servo-omega-n", "12.5", "--servo-zeta", "0.7", "--servo-feedforward", "off", "--no-figures"])
    assert code == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["settings"]["servo_omega_n"] == 12.5 and doc["settings"]["servo_zeta"] == 0.7
    assert doc["settings"]["servo_feedforward"] is False
    assert "--servo-feedforward off" in doc["command"]
    for args, words in ((["--servo-zeta", "-1"], "damping ratio"), (["--servo-omega-n", "0"], "natural frequency"),
                        (["--servo-omega-n", "fast"], "--servo-omega-n must be a number"),
                        (["--servo-feedforward", "maybe"], "invalid choice"),
                        (["--references", "aba-nope"], "unknown reference")):
        capsys.readouterr()
        assert main(["paper", "--out", str(tmp_path / "x"), *args]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0]
        assert not (tmp_path / "x").exists()


def test_report_sentence_gives_the_drift_of_c_from_the_printed_path(robot, samples, settings):
    """The report's sentence on aba-paper-torques quotes the largest |xC - XC|, |yC - YC| against the
    printed path (computed here from the simulated series), at its k."""
    from dynval.paper.study import paper_study
    from dynval.report.summary import fmt, target_sentences

    out = aba.run(robot, samples["paper-fd"], settings=settings, scenario="paper-torques")
    k = np.arange(101)
    errors = {"xC": np.abs(series_of(out, "xC", "aba-paper-torques").values - np.where(k <= 50, 10 - 0.05 * k, 7.5)),
              "yC": np.abs(series_of(out, "yC", "aba-paper-torques").values
                           - np.where(k <= 50, 3.0, 3 + 0.05 * (k - 50)))}
    name = max(errors, key=lambda q: errors[q].max())
    study = paper_study(methods=["kinetostatics"], references=["aba-paper-torques"])
    (text,) = [s for s in target_sentences(study.rows) if s.startswith("`aba-paper-torques`")]
    assert "leaves the motion" in text
    assert f"C {fmt(errors[name].max())} m ({name}, k = {int(np.argmax(errors[name]))})" in text
