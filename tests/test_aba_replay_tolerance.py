"""The `aba-replay` rows' tolerance: why the open-loop replay drifts on the Panda, and that each row's
error bar (the integrator's global error, estimated by a second run) is what the integration delivers.

Independent ground truths here: the Panda's open-loop equations of motion written out with bare
Pinocchio calls on the quintic's closed form (q0 + (q1 - q0)(10 s^3 - 15 s^4 + 6 s^5), s = t/T), and
integrated with a second, implicit integrator (Radau) that shares nothing with the reference's DOP853
runs; the growth of a perturbation of the start state; a replay fed the torques of another plan.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from inputs import PANDA_GOAL, PANDA_START

from dynval.metrics import Tolerance, compare_all
from dynval.references import aba
from dynval.robots import load_robot
from dynval.settings import Settings
from dynval.trajectories.spec import build_trajectory

START, GOAL = PANDA_START, PANDA_GOAL
DURATION = 2.0
N = 41
SETTINGS = Settings()  # gravity (0, 0, -9.81), no load: what `dynval validate panda` uses
STUDY_TOL = Tolerance()


def spec(goal=GOAL, duration=DURATION):
    return {"kind": "quintic", "name": "panda-reach", "duration": duration, "samples": N, "start": START,
            "goal": goal}


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


class Quintic:
    """The quintic's closed form in joint coordinates (rad, rad/s, rad/s^2; m for the fingers)."""

    def __init__(self, robot, goal=GOAL, duration=DURATION):
        self.q0 = np.array([START[n] for n in robot.joint_names])
        self.q1 = np.array([goal[n] for n in robot.joint_names])
        self.T = duration

    def __call__(self, t):
        s, d = t / self.T, self.q1 - self.q0
        return (self.q0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5), d * (30 * s**2 - 60 * s**3 + 30 * s**4) / self.T,
                d * (60 * s - 180 * s**2 + 120 * s**3) / self.T**2)


def forward(model, data, q, v, tau):
    """Forward dynamics of Pinocchio's model, M(q) a = tau - h(q, v) with CRBA and RNEA (the Panda's mimic
    finger: Pinocchio's ABA does not take mimic joints)."""
    import pinocchio as pin

    return np.linalg.solve(pin.crba(model, data, q), tau - pin.rnea(model, data, q, v, np.zeros(model.nv)))


def open_loop(robot, plan):
    """dy/dt of the arm driven by the plan's RNEA torque, y = [q, v] (bare Pinocchio, gravity -9.81 z)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    nv = model.nv

    def rhs(t, y):
        q, v, a = plan(t)
        tau = pin.rnea(model, data, q, v, a)
        return np.concatenate([y[nv:], forward(model, data, y[:nv], y[nv:], tau)])

    return rhs


@pytest.fixture(scope="module")
def replay(panda):
    """The reference's series and targets, and the rows the study builds from them."""
    samples = build_trajectory(panda, spec())["exact"]
    out = aba.run(panda, samples, settings=SETTINGS, scenario="replay")
    own = [s for s in out if s.source == "aba-replay"]
    plan = [s for s in out if s.source == "plan"]
    rows = {r.quantity: r for r in compare_all(plan, own, STUDY_TOL)}
    return {"samples": samples, "own": {s.quantity: s for s in own}, "plan": {s.quantity: s for s in plan},
            "rows": rows}


@pytest.fixture(scope="module")
def radau(panda):
    """The same open-loop motion integrated by Radau (implicit, rtol 1e-11): states at the samples."""
    import pinocchio as pin

    plan = Quintic(panda)
    t = np.linspace(0.0, DURATION, N)
    q0, v0, _ = plan(0.0)
    sol = solve_ivp(open_loop(panda, plan), (0.0, DURATION), np.concatenate([q0, v0]), method="Radau",
                    rtol=1e-11, atol=1e-13, t_eval=t)
    assert sol.status == 0
    model = panda.model
    nv = model.nv
    data = model.createData()
    q, v = sol.y[:nv].T, sol.y[nv:].T
    a = np.array([forward(model, data, q[k], v[k], pin.rnea(model, data, *plan(t[k]))) for k in range(N)])
    exact = [plan(tk) for tk in t]
    return {"v": v, "a": a, "v_plan": np.array([e[1] for e in exact]), "a_plan": np.array([e[2] for e in exact])}


def columns(quantity):
    """(state, joint column) of an omega_i / eps_i series (the Panda's joints are all rotating or sliding;
    the series number revolute joints by their velocity index + 1)."""
    kind = "v" if quantity.startswith("omega") else "a"
    return kind, int(re.sub(r"\D", "", quantity)) - 1


def test_abas_own_equations_are_exact_on_the_plan(panda):
    """Forward dynamics is not what drifts: on the plan's own states FD(RNEA(a)) gives a back to round-off, and the
    mass matrix is well conditioned (cond < 1e3, so round-off stays ~1e-13)."""
    import pinocchio as pin

    model, plan = panda.model, Quintic(panda)
    data = model.createData()
    worst, cond = 0.0, 0.0
    for t in np.linspace(0.0, DURATION, N):
        q, v, a = plan(t)
        worst = max(worst, float(np.max(np.abs(forward(model, data, q, v, pin.rnea(model, data, q, v, a)) - a))))
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        cond = max(cond, float(np.linalg.cond(m)))
    assert worst < 1e-11
    assert cond < 1e3


def test_open_loop_panda_amplifies_a_start_error_enormously(panda):
    """The cause of the drift: without its drives' feedback the arm's motion is unstable; an error of
    1e-7 rad in joint 3's start angle is more than 1e7 times larger at the end of the 2 s reach (a turn
    about joint 1's vertical axis, which gravity does not see, is not amplified), so the integrator's
    per-step errors of ~1e-13 end up near 1e-6."""
    plan = Quintic(panda)
    rhs = open_loop(panda, plan)
    q0, v0, _ = plan(0.0)
    y0 = np.concatenate([q0, v0])
    nv = panda.model.nv

    def growth(index):
        kick = np.zeros(2 * nv)
        kick[index] = 1e-7
        ends = [solve_ivp(rhs, (0.0, DURATION), y, method="DOP853", rtol=1e-13, atol=1e-16).y[:, -1]
                for y in (y0, y0 + kick)]
        return np.max(np.abs(ends[1] - ends[0])) / 1e-7

    assert growth(2) > 1e7
    assert growth(0) < 10


def test_replay_error_estimate_agrees_with_a_second_integrator(replay, radau):
    """Each row's note states the estimated global error of the replay; the replay's actual error, measured
    against Radau's run, must be that estimate to within a factor 2 (where it is above Radau's own error)."""
    checked = 0
    for quantity, own in replay["own"].items():
        if not quantity.startswith(("omega", "eps")):
            continue
        kind, col = columns(quantity)
        ok = own.defined
        truth = float(np.max(np.abs(own.values[ok] - radau[kind][ok, col])))
        note = replay["rows"][quantity].note
        est = float(re.search(r"is ([0-9.e+-]+) rad/s", note).group(1))
        if truth > 1e-7:
            assert 0.5 * truth <= est <= 2 * truth, (quantity, est, truth)
            checked += 1
    assert checked >= 10


def test_replay_rows_pass_within_what_the_integrator_delivers(replay, radau):
    """Every replay row passes, and its tolerance is the larger of the study's and twice the replay's
    actual integration error (measured against Radau, to 10 %): neither a fixed number nor a rubber stamp."""
    for quantity, row in replay["rows"].items():
        assert row.verdict == "pass", (quantity, row.max_abs_error, row.tolerance, row.note)
        if not quantity.startswith(("omega", "eps")):
            continue
        kind, col = columns(quantity)
        own = replay["own"][quantity]
        truth = float(np.max(np.abs(own.values - radau[kind][:, col])))
        expected = max(STUDY_TOL.for_unit(own.unit), 2 * truth)
        assert row.tolerance == pytest.approx(expected, rel=0.1), (quantity, row.tolerance, expected)
        # Radau's own distance from the plan is far inside the bar: the bar is the replay's error, not the plan's
        plan_key = "v_plan" if kind == "v" else "a_plan"
        assert np.max(np.abs(radau[kind][:, col] - radau[plan_key][:, col])) < 0.05 * row.tolerance


def test_the_largest_drift_is_in_the_wrist_accelerations(replay, radau):
    """What a user sees: eps5 drifts most (the light wrist, about 5e-5 rad/s^2 after 2 s); its row passes
    because that is the integrator's error, which Radau confirms independently."""
    worst = max((r for q, r in replay["rows"].items() if q.startswith("eps")), key=lambda r: r.max_abs_error)
    kind, col = columns(worst.quantity)
    own = replay["own"][worst.quantity]
    assert worst.quantity in ("eps5", "eps6")
    assert worst.max_abs_error == pytest.approx(np.max(np.abs(own.values - radau[kind][:, col])), rel=0.05)
    assert worst.max_abs_error > STUDY_TOL.acceleration  # the fixed round-off tolerance alone would fail it


def test_a_replay_of_another_plans_torque_fails(panda, replay):
    """The bar does not hide a wrong pipeline: a replay driven by the torques of a plan whose joint 1 goal
    is 0.01 rad off must fail its rows by far more than its error bar."""
    goal = dict(GOAL, panda_joint1=GOAL["panda_joint1"] + 0.01)
    other = build_trajectory(panda, spec(goal=goal))["exact"]
    samples = replay["samples"]
    wrong = dataclasses.replace(samples, motion=other.motion)
    out = aba.run(panda, wrong, settings=SETTINGS, scenario="replay")
    rows = {r.quantity: r for r in compare_all([s for s in out if s.source == "plan"],
                                               [s for s in out if s.source == "aba-replay"], STUDY_TOL)}
    assert rows["omega1"].verdict == "fail" and rows["eps1"].verdict == "fail"
    assert rows["omega1"].max_abs_error > 100 * rows["omega1"].tolerance


def test_the_paper_arm_keeps_the_study_tolerance():
    """On the paper's 2R arm the replay's estimated error (~1e-10) is far below 1e-6: its rows keep the
    study's tolerance, and the estimate agrees with a Radau run of the same pieces."""
    from dynval.paper.study import paper_study

    study = paper_study(references=("aba-replay",), methods=())
    rows = [r for r in study.rows if r.source == "plan" and r.reference == "aba-replay"]
    assert rows and all(r.tolerance == STUDY_TOL.for_unit(r.unit) for r in rows)
    assert all((r.verdict_where_defined or r.verdict) == "pass" for r in rows)
    robot = study.robot
    samples = study.samples["exact"]
    settings = study.settings
    own = aba.simulate(robot, samples, settings=settings, scenario="replay")
    second = aba.simulate(robot, samples, settings=settings, scenario="replay",
                          integrators={"smooth": ("Radau", 1e-12, 1e-14)})
    truth = float(np.max(np.abs(own.v - second.v)))
    omega = [r for r in rows if r.quantity.startswith("omega")]
    # absolute speeds are sums of relative ones: their error is at most twice the joints' largest
    assert 0 < max(r.max_abs_error for r in omega) <= 2 * truth + 1e-12
    assert max(r.max_abs_error for r in omega) < 1e-8


def test_a_replay_the_integrator_cannot_follow_is_not_passed(panda):
    """The same reach in 4 s: the open loop's amplification (~e^(9/s * 4 s)) exceeds what double precision
    can hold, the replay leaves the plan by more than 0.1 % of its range. Its rows keep the study's
    tolerance and fail, saying why; a Radau run of the same open loop is just as far off, so it is the
    open loop, not the reference's integrator, that cannot be replayed."""
    duration = 4.0
    samples = build_trajectory(panda, spec(duration=duration))["exact"]
    out = aba.run(panda, samples, settings=SETTINGS, scenario="replay")
    rows = {r.quantity: r for r in compare_all([s for s in out if s.source == "plan"],
                                               [s for s in out if s.source == "aba-replay"], STUDY_TOL)}
    plan = Quintic(panda, duration=duration)
    q0, v0, _ = plan(0.0)
    t = np.linspace(0.0, duration, N)
    sol = solve_ivp(open_loop(panda, plan), (0.0, duration), np.concatenate([q0, v0]), method="Radau",
                    rtol=1e-11, atol=1e-13, t_eval=t)
    nv = panda.model.nv
    v_plan = np.array([plan(tk)[1] for tk in t])
    for quantity in ("omega3", "omega5"):
        row = rows[quantity]
        col = columns(quantity)[1]
        assert row.verdict == "fail" and row.tolerance == STUDY_TOL.speed
        assert "cannot be integrated closely enough" in row.note
        radau_off = np.max(np.abs(sol.y[nv + col] - v_plan[:, col]))
        assert radau_off > 1e-3 * np.max(np.abs(v_plan[:, col]))


def test_a_series_error_bar_widens_never_tightens_the_study_tolerance():
    """The mechanism the replay rows use (metrics.Series.tolerance, row_note): the verdict follows
    max(study tolerance, the series' bar); the note is carried into the row."""
    from dynval.metrics import Series, compare

    k = np.arange(3)
    ref = Series("omega1", "rad/s", "aba-replay", "", "exact", "joint", k, k * 0.1, np.array([0.0, 1.0, 2.0]))
    off = np.array([0.0, 1.0, 2.0 + 5e-6])  # 5e-6 off at k = 2
    loose = Series("omega1", "rad/s", "plan", "path", "exact", "joint", k, k * 0.1, off, tolerance=1e-5,
                   row_note="bar from a second run")
    tight = dataclasses.replace(loose, tolerance=1e-9, row_note="")
    row = compare(loose, ref, STUDY_TOL)
    assert (row.verdict, row.tolerance, row.note) == ("pass", 1e-5, "bar from a second run")
    row = compare(tight, ref, STUDY_TOL)
    assert (row.verdict, row.tolerance, row.note) == ("fail", 1e-6, "")
