"""Velocities and accelerations from sampled positions: the ``--derivatives`` schemes.

All schemes take times ``t`` (N,) in s, strictly increasing (not necessarily uniform), and positions
``x`` (N, n) (rad or m), and return ``(v, a)`` (N, n) in rad/s, rad/s^2 (or m/s, m/s^2):

* ``central``: second-order finite differences, central inside and one-sided (second-order) at the
  two ends (``numpy.gradient(x, t, edge_order=2)``); the acceleration is the same operator applied to
  the velocity. Exact for positions that are quadratic in t.
* ``spline``: a cubic spline through the positions (scipy ``CubicSpline``, not-a-knot ends) and its
  first and second derivatives. Exact for positions that are cubic in t.
* ``paper-fd``: the paper's eq. 17, backward differences v_k = (x_k - x_{k-1})/(t_k - t_{k-1}),
  v_0 = 0, and a likewise from v (a_0 = 0). On uniform samples 1/(t_k - t_{k-1}) is the paper's FV.

Pieces (:func:`piecewise`): samples with a gap in time between them are differentiated piece by piece,
never across the gap. Error bound (:func:`error_bound`): the scheme's own error on smooth positions,
estimated from the samples themselves by Richardson's rule (module :data:`ORDERS`).
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ..errors import SettingsError

SCHEMES = ("central", "spline", "paper-fd")


def central(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Second-order differences (central inside, one-sided at the ends); needs N >= 3."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    v = np.gradient(x, t, axis=0, edge_order=2)
    a = np.gradient(v, t, axis=0, edge_order=2)
    return v, a


def spline(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives of the not-a-knot cubic spline through (t, x); needs N >= 3 (N = 3: a parabola)."""
    from scipy.interpolate import CubicSpline

    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    cs = CubicSpline(t, x, axis=0, bc_type="not-a-knot")
    return cs(t, 1), cs(t, 2)


def backward(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Eq. 17 on one quantity: d_k = (x_k - x_{k-1})/(t_k - t_{k-1}) for k >= 1, d_0 = 0."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    dt = np.diff(t).reshape((-1,) + (1,) * (x.ndim - 1))
    out[1:] = (x[1:] - x[:-1]) / dt
    return out


def paper_fd(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The paper's backward differences (eq. 17): v from x, then a from v, both zero at k = 0."""
    v = backward(t, x)
    return v, backward(t, v)


_SCHEMES: dict[str, Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]] = {
    "central": central, "spline": spline, "paper-fd": paper_fd}


def derivatives(t: np.ndarray, x: np.ndarray, scheme: str = "central") -> tuple[np.ndarray, np.ndarray]:
    """(v, a) from positions by the named scheme.

    Raises:
        SettingsError: an unknown scheme.
    """
    try:
        fn = _SCHEMES[scheme]
    except KeyError:
        raise SettingsError(f"unknown derivatives scheme {scheme!r}: choose {', '.join(SCHEMES)}",
                            scheme=scheme) from None
    return fn(t, x)


def piecewise(t: np.ndarray, x: np.ndarray, scheme: str = "central", *, starts: Sequence[int] = ()
              ) -> tuple[np.ndarray, np.ndarray]:
    """(v, a) by the named scheme on each piece of the samples separately: a piece starts at index 0 and at
    every index of ``starts`` (e.g. after a gap in time); each piece needs the scheme's samples (N >= 3).

    Raises:
        SettingsError: an unknown scheme.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    bounds = [0, *sorted(int(k) for k in starts if 0 < int(k) < len(t)), len(t)]
    if len(bounds) == 2:
        return derivatives(t, x, scheme)
    v, a = np.empty_like(x), np.empty_like(x)
    for k0, k1 in zip(bounds[:-1], bounds[1:]):
        v[k0:k1], a[k0:k1] = derivatives(t[k0:k1], x[k0:k1], scheme)
    return v, a


#: The order p of each scheme's error in the step h, for the velocity and the acceleration, at its worst
#: sample (the ends included) on smooth positions: ``central`` v O(h^2), a O(h) (its one-sided ends);
#: ``spline`` (not-a-knot) v O(h^3), a O(h^2); ``paper-fd`` O(h) both (and no estimate at k = 0).
ORDERS: dict[str, tuple[int, int]] = {"central": (2, 1), "spline": (3, 2), "paper-fd": (1, 1)}
#: The factor on Richardson's estimate that makes it a bound: near the ends the error's observed order falls
#: short of the asymptotic one (the spline's acceleration: measured 1.11 vs a true 1.24 rad/s^2 at 101 samples).
BOUND_FACTOR = 2.0


def error_bound(t: np.ndarray, x: np.ndarray, scheme: str = "central", *, starts: Sequence[int] = ()
                ) -> tuple[np.ndarray, np.ndarray]:
    """The largest error of the scheme's velocity and acceleration per column (n,) each, on these samples.

    Richardson's rule: with D_h the scheme on every sample and D_2h on every other one (step 2h), the error
    of D_h is about |D_h - D_2h| / (2^p - 1) for an error of order p (:data:`ORDERS`); the bound is
    :data:`BOUND_FACTOR` times its largest value over the samples that both share, piece by piece. It bounds
    the scheme's truncation error on smooth positions (a test checks it against exact derivatives of smooth
    signals); on measured positions it is also the noise the scheme passes on, which it does not separate.
    A piece of fewer than 5 samples has no step-2h estimate: its bound is infinite.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    pv, pa = ORDERS.get(scheme, (1, 1))
    bounds = [0, *sorted(int(k) for k in starts if 0 < int(k) < len(t)), len(t)]
    ev, ea = np.zeros(x.shape[1]), np.zeros(x.shape[1])
    for k0, k1 in zip(bounds[:-1], bounds[1:]):
        if k1 - k0 < 5:
            return np.full(x.shape[1], np.inf), np.full(x.shape[1], np.inf)
        v, a = derivatives(t[k0:k1], x[k0:k1], scheme)
        v2, a2 = derivatives(t[k0:k1:2], x[k0:k1:2], scheme)
        ev = np.maximum(ev, np.abs(v[::2] - v2).max(axis=0) / (2**pv - 1))
        ea = np.maximum(ea, np.abs(a[::2] - a2).max(axis=0) / (2**pa - 1))
    return BOUND_FACTOR * ev, BOUND_FACTOR * ea



#: The noise gain's rows come from windows of this many samples...
GAIN_CHUNK = 100
#: ...each with this many more on either side: a spline's dependence on a sample falls by at least a half per
#: knot (its tridiagonal system is diagonally dominant by a factor 2; by 0.27 on uniform steps), so the rows
#: kept are those of the whole piece to 2^-30 (1e-9) relative at worst; the central scheme's reach two samples.
GAIN_MARGIN = 30


def noise_gain(t: np.ndarray, scheme: str = "central", *, starts: Sequence[int] = ()) -> tuple[float, float]:
    """How much the scheme magnifies a position error: max_k sum_j |dv_k/dx_j| (1/s) and max_k sum_j
    |da_k/dx_j| (1/s^2) on these times, piece by piece (every scheme is linear in x: the infinity norms of its
    two operators, computed by applying it to the identity on windows of :data:`GAIN_CHUNK` rows). A position
    error of at most eps at every sample (a file's rounding) moves v by at most gain_v eps and a by gain_a eps.
    ``central`` on uniform steps h: 4/h and 6/h^2 (its one-sided ends); ``spline``: about 8.6/h and 17.9/h^2
    (its not-a-knot ends). About 2 s of CPU per 1e5 samples for the spline.
    """
    t = np.asarray(t, dtype=float)
    bounds = [0, *sorted(int(k) for k in starts if 0 < int(k) < len(t)), len(t)]
    gv = ga = 0.0
    for k0, k1 in zip(bounds[:-1], bounds[1:]):
        for c0 in range(k0, k1, GAIN_CHUNK):
            c1 = min(c0 + GAIN_CHUNK, k1)
            w0, w1 = max(k0, c0 - GAIN_MARGIN), min(k1, c1 + GAIN_MARGIN)
            if w1 - w0 < 3:
                continue
            v, a = derivatives(t[w0:w1], np.eye(w1 - w0), scheme)
            rows = slice(c0 - w0, c1 - w0)
            gv = max(gv, float(np.abs(v[rows]).sum(axis=1).max()))
            ga = max(ga, float(np.abs(a[rows]).sum(axis=1).max()))
    return gv, ga
