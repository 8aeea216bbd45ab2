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
"""

from __future__ import annotations

from typing import Callable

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
