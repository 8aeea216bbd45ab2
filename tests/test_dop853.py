"""dynval's DOP853 stepping (references/dop853.py) against scipy's solve_ivp(method="DOP853"), a second
implementation of the same scheme: the same states bit for bit, the same evaluations, the same event
times; and against closed forms (a harmonic oscillator, a free fall stopped by an event)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from dynval.references import dop853


def _system(seed: int, n: int):
    rng = np.random.default_rng(seed)
    A, b = rng.normal(size=(n, n)), rng.normal(size=n)
    return (lambda t, y: np.tanh(A @ y) + b * np.sin(3 * t)), rng.normal(size=n)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 14), backwards=st.booleans(), span=st.floats(0.01, 3.0),
       log_rtol=st.floats(-12.0, -4.0), with_eval=st.booleans(), first=st.one_of(st.none(), st.floats(0.01, 1.0)))
def test_states_and_evaluations_equal_solve_ivps(seed, n, backwards, span, log_rtol, with_eval, first):
    fun, y0 = _system(seed, n)
    t0, t1 = 0.3, 0.3 + (-span if backwards else span)
    rtol = 10.0 ** log_rtol
    atol = rtol * 1e-2
    t_eval = None
    if with_eval:
        t_eval = np.sort(np.random.default_rng(seed + 1).uniform(min(t0, t1), max(t0, t1), size=7))
        t_eval = t_eval[::-1] if backwards else t_eval
    first_step = None if first is None else first * span
    want = solve_ivp(fun, (t0, t1), y0, method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval,
                     **({} if first_step is None else {"first_step": first_step}))
    got = dop853.solve(fun, t0, t1, y0, rtol=rtol, atol=atol, t_eval=t_eval, first_step=first_step)
    assert got.status == want.status == 0
    assert np.array_equal(got.t, want.t)
    assert np.array_equal(got.y, want.y)  # bit for bit
    assert got.nfev == want.nfev
    if t_eval is None:
        assert got.last_step == abs(want.t[-1] - want.t[-2])


def test_harmonic_oscillator_within_its_tolerance():
    """y'' = -w^2 y over 5 periods: the global error stays within a few hundred times rtol * |y|."""
    w = 2 * math.pi
    t = np.linspace(0.0, 5.0, 51)
    sol = dop853.solve(lambda _t, y: np.array([y[1], -w * w * y[0]]), 0.0, 5.0, np.array([1.0, 0.0]),
                       rtol=1e-10, atol=1e-12, t_eval=t)
    assert sol.status == 0
    assert np.max(np.abs(sol.y[0] - np.cos(w * t))) < 1e-8
    assert np.max(np.abs(sol.y[1] + w * np.sin(w * t))) < 1e-7


def test_terminal_event_as_solve_ivp_and_the_closed_form():
    """A ball thrown up at 10 m/s (g = 9.81) lands at t = 2 v0 / g: the event stops the integration there,
    at solve_ivp's time and state; the t_eval beyond it are not reported."""
    g, v0 = 9.81, 10.0

    def fun(_t, y):
        return [y[1], -g]  # a list: solve_ivp takes any sequence

    def ground(_t, y):
        return y[0]

    ground.terminal, ground.direction = True, -1
    t_eval = np.linspace(0.0, 3.0, 31)
    want = solve_ivp(fun, (0.0, 3.0), [0.0, v0], method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t_eval,
                     events=ground)
    got = dop853.solve(fun, 0.0, 3.0, [0.0, v0], rtol=1e-10, atol=1e-12, t_eval=t_eval, event=ground,
                       event_direction=-1)
    assert want.status == got.status == 1
    assert got.t_event == want.t_events[0][0]
    assert np.array_equal(got.y_event, want.y_events[0][0])
    assert np.array_equal(got.y, want.y)
    assert got.t_event == pytest.approx(2 * v0 / g, rel=1e-12)
    assert got.t[-1] <= got.t_event


def test_a_step_below_float_spacing_fails_with_solve_ivps_message():
    """dy/dt = 1/(1 - t) blows up at t = 1: the step shrinks below the spacing of floats and the run fails."""
    got = dop853.solve(lambda t, y: np.array([1.0 / (1.0 - t) ** 2]), 0.0, 2.0, np.array([1.0]), rtol=1e-10,
                       atol=1e-12)
    want = solve_ivp(lambda t, y: np.array([1.0 / (1.0 - t) ** 2]), (0.0, 2.0), np.array([1.0]), method="DOP853",
                     rtol=1e-10, atol=1e-12)
    assert got.status == want.status == -1
    assert got.message == want.message
    assert got.t[-1] == want.t[-1] < 1.0


def test_an_empty_span_as_solve_ivp():
    """t0 = t_bound: no step; without t_eval the start state is the one output, with t_eval there is none
    (solve_ivp's behaviour; the references never integrate an empty span, aba.integrate holds the state)."""
    fun, y0 = _system(3, 4)
    for t_eval in (None, np.array([1.0, 1.0])):
        want = solve_ivp(fun, (1.0, 1.0), y0, method="DOP853", t_eval=t_eval)
        got = dop853.solve(fun, 1.0, 1.0, y0, rtol=1e-10, atol=1e-12, t_eval=t_eval)
        assert got.status == want.status == 0
        assert np.array_equal(got.t, want.t)
        # the same states; with no output, an empty (n, 0) array where solve_ivp gives a bare []
        assert np.array_equal(got.y, np.asarray(want.y).reshape(len(y0), -1))


def test_coefficients_are_scipys():
    from scipy.integrate._ivp import dop853_coefficients as theirs

    for name in ("A", "B", "C", "D", "E3", "E5"):
        assert np.array_equal(getattr(dop853._C, name), getattr(theirs, name)), name


def test_a_non_finite_start_fails_without_evaluating():
    """solve_ivp refuses a NaN start (ValueError); here the run fails at once and says why (it used to loop)."""
    got = dop853.solve(lambda t, y: -y, 0.0, 1.0, np.array([np.nan, 1.0]), rtol=1e-8, atol=1e-10)
    assert got.status == -1 and got.nfev == 0 and "not finite" in got.message


def test_a_division_by_zero_in_the_right_hand_side_warns_as_in_solve_ivp():
    """The stage times are numpy floats, as solve_ivp's: 1/(t - 1) at t = 1 warns and the run fails, no exception."""
    import warnings

    def fun(t, y):
        return np.array([1.0 / (t - 1.0)])

    outcomes = []
    for run in (lambda: solve_ivp(fun, (0.0, 2.0), [0.0], method="DOP853", first_step=1.0),
                lambda: dop853.solve(fun, 0.0, 2.0, np.array([0.0]), rtol=1e-3, atol=1e-6, first_step=1.0)):
        with warnings.catch_warnings(record=True) as heard, np.errstate(divide="warn", invalid="warn"):
            warnings.simplefilter("always")
            sol = run()
        outcomes.append((sol.status, bool(heard)))
    assert outcomes[0] == outcomes[1]
    assert outcomes[1][1]
