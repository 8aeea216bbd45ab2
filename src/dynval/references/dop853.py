"""The forward-dynamics references' integrator: the explicit Runge-Kutta method DOP853 of Dormand and Prince
(order 8, error estimated by embedded formulas of order 5 and 3, dense output of order 7; Hairer, Norsett and
Wanner, *Solving Ordinary Differential Equations I*, sec. II.4-II.6), stepped as scipy's
``solve_ivp(method="DOP853")`` steps it.

Why not solve_ivp itself: importing ``scipy.integrate`` costs about twice a whole bare Pinocchio script (it
pulls scipy.special, scipy.optimize and scipy.sparse: 0.6 s on a quiet 2-CPU machine), and solve_ivp's
bookkeeping costs several times a small arm's right-hand side per evaluation (its wrappers, its per-step
solver object calls, one interpolant object per step with output), which the references' hundreds of short
held-torque intervals pay at every call. :func:`solve` makes the same floating-point operations in the same
order - the same initial step selection, step-size control (safety 0.9, factors 0.2..10), error norm and
interpolant - so its states are bit-equal to solve_ivp's at the same tolerances (tests/test_dop853.py
compares them on arms' dynamics and random systems); what it leaves out is what the references never use
(several events or non-terminal ones, vectorized or complex right-hand sides, ``max_step``).

The Butcher tableau and the interpolant's coefficients are scipy's own (``scipy/integrate/_ivp/
dop853_coefficients.py``, which imports only numpy), read from scipy's installed file without running
``scipy.integrate``'s package import; where that file is not found, from the regular import.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

#: Step-size control, as scipy's explicit Runge-Kutta solvers: the new step is the old one times
#: SAFETY * err**(-1/8), within [MIN_FACTOR, MAX_FACTOR] (never growing right after a rejected step).
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1 / (7 + 1)  # the error estimator's order is 7
#: solve_ivp's message where the step needed falls below ten times the spacing of floats at t.
TOO_SMALL_STEP = "Required step size is less than spacing between numbers."


def _coefficients():
    """scipy's ``dop853_coefficients`` module, without importing ``scipy.integrate`` where possible."""
    spec = importlib.util.find_spec("scipy")  # a top-level package: found, not imported
    if spec is not None and spec.submodule_search_locations:
        for root in spec.submodule_search_locations:
            path = Path(root) / "integrate" / "_ivp" / "dop853_coefficients.py"
            if path.is_file():
                file_spec = importlib.util.spec_from_file_location("dynval._scipy_dop853_coefficients", path)
                module = importlib.util.module_from_spec(file_spec)
                file_spec.loader.exec_module(module)
                return module
    from scipy.integrate._ivp import dop853_coefficients

    return dop853_coefficients


_C = _coefficients()
N_STAGES = int(_C.N_STAGES)
A = _C.A[:N_STAGES, :N_STAGES]
B = _C.B
C = _C.C[:N_STAGES]
E3, E5, D = _C.E3, _C.E5, _C.D
A_EXTRA = _C.A[N_STAGES + 1:]
C_EXTRA = _C.C[N_STAGES + 1:]
N_STAGES_EXTENDED = int(_C.N_STAGES_EXTENDED)
INTERPOLATOR_POWER = int(_C.INTERPOLATOR_POWER)
#: (stage, its row of A, its c) of the main stages 1..11 and of the interpolant's extra stages 13..15.
_STAGES = tuple((s, A[s, :s].copy(), float(C[s])) for s in range(1, N_STAGES))
_EXTRA = tuple((s, A_EXTRA[i, :s].copy(), float(C_EXTRA[i]))
               for i, s in enumerate(range(N_STAGES + 1, N_STAGES_EXTENDED)))

Rhs = Callable[[float, np.ndarray], np.ndarray]


@dataclass
class Solution:
    """What :func:`solve` returns (as solve_ivp's result, the fields the references read).

    ``t`` (m,) s and ``y`` (n, m) the states at ``t_eval``, or, without ``t_eval``, at the start and after
    every step; ``status`` 0 = reached the end, 1 = stopped at the event, -1 = failed (``message`` says
    why); ``nfev`` evaluations of the right-hand side; ``last_step`` the size in s of the last step taken
    (None before the first); ``t_event`` (s) and ``y_event`` (n,) where the event stopped it (else None).
    """

    t: np.ndarray
    y: np.ndarray
    status: int
    message: str
    nfev: int
    last_step: float | None
    t_event: float | None = None
    y_event: np.ndarray | None = None


def _norm(x: np.ndarray) -> float:
    """The Euclidean norm of a 1-D array, as ``np.linalg.norm`` computes it (sqrt of x.x), without its checks;
    a numpy float, so that a division by a zero or NaN norm warns (and gives inf or NaN) as in solve_ivp."""
    return np.sqrt(x.dot(x))


def _rms(x: np.ndarray) -> float:
    return _norm(x) / x.size ** 0.5


def initial_step(fun: Rhs, t0: float, y0: np.ndarray, t_bound: float, f0: np.ndarray, direction: float,
                 rtol: float, atol: float) -> float:
    """The first step's size (s), by Hairer's empirical rule (as scipy's ``select_initial_step``, order 7)."""
    interval_length = abs(t_bound - t0)
    if interval_length == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0 = _rms(y0 / scale)
    d1 = _rms(f0 / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval_length)
    f1 = fun(t0 + h0 * direction, y0 + h0 * direction * f0)
    d2 = _rms((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / (7 + 1))
    return min(100 * h0, h1, interval_length)


def _error_norm(K: np.ndarray, h: float, scale: np.ndarray) -> float:
    """The step's scaled RMS error estimate (the 5th- and 3rd-order estimators blended as DOP853 does)."""
    err5 = np.dot(K.T, E5) / scale
    err3 = np.dot(K.T, E3) / scale
    err5_norm_2 = _norm(err5) ** 2
    err3_norm_2 = _norm(err3) ** 2
    if err5_norm_2 == 0 and err3_norm_2 == 0:
        return 0.0
    denom = err5_norm_2 + 0.01 * err3_norm_2
    return np.abs(h) * err5_norm_2 / np.sqrt(denom * len(scale))


def _interpolant(fun: Rhs, K: np.ndarray, t_old: float, h: float, y_old: np.ndarray, y: np.ndarray,
                 f: np.ndarray) -> np.ndarray:
    """The coefficients F (7, n) of the step's 7th-order interpolant (three more evaluations of ``fun``)."""
    for s, a, c in _EXTRA:
        K[s] = fun(t_old + c * h, y_old + np.dot(K[:s].T, a) * h)
    F = np.empty((INTERPOLATOR_POWER, len(y)))
    delta_y = y - y_old
    F[0] = delta_y
    F[1] = h * K[0] - delta_y
    F[2] = 2 * delta_y - h * (f + K[0])
    F[3:] = h * np.dot(D, K)
    return F


def _interpolate(F: np.ndarray, t_old: float, h: float, y_old: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The interpolant's states (n, len(t)) at the times t (s) of its step."""
    x = ((t - t_old) / h)[:, None]
    y = np.zeros((len(x), len(y_old)))
    for i, f in enumerate(F[::-1]):
        y += f
        if i % 2 == 0:
            y *= x
        else:
            y *= 1 - x
    y += y_old
    return y.T


def _crosses(g: float, g_new: float, direction: float) -> bool:
    """Whether an event function went through zero in its direction over a step (as solve_ivp decides)."""
    up, down = g <= 0 <= g_new, g >= 0 >= g_new
    return (up and direction > 0) or (down and direction < 0) or ((up or down) and direction == 0)


def solve(fun: Rhs, t0: float, t_bound: float, y0: np.ndarray, *, rtol: float, atol: float,
          t_eval: np.ndarray | None = None, first_step: float | None = None,
          event: Callable[[float, np.ndarray], float] | None = None, event_direction: float = 0.0) -> Solution:
    """Integrate dy/dt = fun(t, y) from t0 to t_bound (s; either direction) with DOP853.

    ``rtol``, ``atol``: the local error per step is kept below atol + rtol * |y| per component (RMS over the
    components; units of y). ``t_eval``: sorted in the direction of integration, within [t0, t_bound];
    the states there come from each step's interpolant. ``first_step`` (s, > 0, at most the span): the
    first step tried, instead of the empirical choice. ``event``: a terminal event, g(t, y) (any unit):
    the integration stops where g crosses zero in ``event_direction`` (> 0 rising, < 0 falling, 0 either),
    located on the step's interpolant by scipy's ``brentq`` (xtol = rtol = 4 eps, as solve_ivp); the
    states at the ``t_eval`` up to it are reported. Exceptions raised by ``fun`` propagate.
    """
    y = np.asarray(y0, dtype=float)
    t = float(t0)
    # a numpy float (as solve_ivp's): the stage times are numpy floats, so a division by zero in fun warns
    direction = np.sign(np.float64(t_bound) - t) if t_bound != t else np.float64(1.0)
    if t_eval is not None:
        t_eval = np.asarray(t_eval, dtype=float)
        if direction < 0:
            t_eval = t_eval[::-1]  # increasing, for searchsorted
        t_eval_i = 0 if direction > 0 else len(t_eval)
    nfev = 0

    def f_of(time: float, state: np.ndarray) -> np.ndarray:
        nonlocal nfev
        nfev += 1
        return np.asarray(fun(time, state), dtype=float)  # as solve_ivp: a list or tuple is a state too

    ts: list = [] if t_eval is not None else [t]
    ys: list = [] if t_eval is not None else [y]
    if not np.isfinite(y).all():  # solve_ivp refuses it (ValueError); here a failed run, before any evaluation
        return Solution(np.array([t]) if t_eval is None else np.zeros(0),
                        y[:, None] if t_eval is None else np.zeros((len(y), 0)), -1,
                        "the initial state is not finite", 0, None)
    f = f_of(t, y)
    if first_step is None:
        h_abs = initial_step(f_of, t, y, t_bound, f, direction, rtol, atol)
    else:
        h_abs = first_step
    K = np.empty((N_STAGES_EXTENDED, len(y)))
    stages = [(s, K[:s].T, a, c) for s, a, c in _STAGES]  # the views each stage combines, made once
    KT_main = K[:N_STAGES].T
    last = None
    status, message = 0, ""
    g = event(t, y) if event is not None else None
    t_event = y_event = None
    if t == t_bound and t_eval is None:  # no step: solve_ivp's one "finished" step reports the start again
        ts.append(t)
        ys.append(y)
    while t != t_bound:
        min_step = 10 * np.abs(np.nextafter(t, direction * np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                status, message = -1, TOO_SMALL_STEP
                break
            if not np.isfinite(h_abs):  # a NaN derivative at the start: no step size exists
                status, message = -1, "the step size is not finite (the state's derivative is not finite)"
                break
            t_new = t + h_abs * direction
            if direction * (t_new - t_bound) > 0:
                t_new = t_bound
            h = t_new - t
            h_abs = np.abs(h)
            K[0] = f
            for s, KT, a, c in stages:
                K[s] = f_of(t + c * h, y + np.dot(KT, a) * h)
            y_new = y + h * np.dot(KT_main, B)
            f_new = f_of(t + h, y_new)
            K[N_STAGES] = f_new
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            error_norm = _error_norm(K[:N_STAGES + 1], h, scale)
            if error_norm < 1:
                factor = MAX_FACTOR if error_norm == 0 else min(MAX_FACTOR, SAFETY * error_norm ** ERROR_EXPONENT)
                h_abs *= min(1, factor) if rejected else factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * error_norm ** ERROR_EXPONENT)
            rejected = True
        if status:
            break
        t_old, y_old, last = t, y, h
        t, y, f = t_new, y_new, f_new
        F = None
        if event is not None:
            g_new = event(t, y)
            if _crosses(g, g_new, event_direction):
                from scipy.optimize import brentq  # scipy.optimize's import is heavy: only where an event fires

                F = _interpolant(f_of, K, t_old, h, y_old, y, f)

                def at(time: float, F: np.ndarray = F, t_old: float = t_old, h: float = h,
                       y_old: np.ndarray = y_old) -> np.ndarray:
                    return _interpolate(F, t_old, h, y_old, np.array([time]))[:, 0]

                eps4 = 4 * np.finfo(float).eps
                t_event = float(brentq(lambda time: event(time, at(time)), t_old, t, xtol=eps4, rtol=eps4))
                y_event = at(t_event)
                status, t, y = 1, t_event, y_event
            g = g_new
        if t_eval is None:
            ts.append(t)
            ys.append(y)
            if status:
                break
            continue
        if direction > 0:
            i_new = int(np.searchsorted(t_eval, t, side="right"))
            step_t = t_eval[t_eval_i:i_new]
        else:
            i_new = int(np.searchsorted(t_eval, t, side="left"))
            step_t = t_eval[i_new:t_eval_i][::-1]
        if step_t.size:
            F = _interpolant(f_of, K, t_old, h, y_old, y_new, f) if F is None else F
            ts.append(step_t)
            ys.append(_interpolate(F, t_old, h, y_old, step_t))
            t_eval_i = i_new
        if status:
            break
    if t_eval is None:
        t_out, y_out = np.array(ts), np.vstack(ys).T
    elif ts:
        t_out, y_out = np.hstack(ts), np.hstack(ys)
    else:
        t_out, y_out = np.zeros(0), np.zeros((len(y), 0))
    return Solution(t_out, y_out, status, message, nfev, None if last is None else float(abs(last)),
                    t_event, y_event)
