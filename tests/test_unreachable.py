"""Path points outside the arm's workspace: UnreachableError names the first k, from both IK solvers.

The path of C is rebuilt here from the paper's description (left by c per sample until the corner,
then up by c), and the first unreachable k is found from |AC| against [|AB - BC|, AB + BC].
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dynval.errors import DynvalError, TrajectoryError, UnreachableError
from dynval.paper.case import PAPER
from dynval.paper.path import ik_closed_form, ik_numeric, paper_path, path_points


def path_of_c(case):
    k = np.arange(case.k_max + 1)
    left = np.minimum(k, case.k_corner)
    up = np.maximum(k - case.k_corner, 0)
    return case.x0 - case.c * left, case.y0 + case.c * up


def first_unreachable(case) -> int:
    x, y = path_of_c(case)
    d = np.hypot(x, y)
    out = (d > case.ab + case.bc) | (d < abs(case.ab - case.bc))
    return int(np.argmax(out)) if out.any() else -1


@pytest.mark.parametrize("change, side", [
    (dict(c=0.2), "outside"),             # up the y axis past AB + BC = 11 m
    (dict(c=0.2, y0=0.5), "inside"),      # through the hole |AC| < |AB - BC| = 1 m near A
    (dict(x0=12.0), "outside"),           # the very first point
])
def test_the_first_unreachable_k_is_named(change, side):
    case = dataclasses.replace(PAPER, **change)
    k_bad = first_unreachable(case)
    assert k_bad >= 0
    x, y = path_of_c(case)
    assert (np.hypot(x[k_bad], y[k_bad]) > 11) == (side == "outside")
    _, xs, ys = path_points(case)
    np.testing.assert_allclose(np.c_[xs, ys], np.c_[x, y], atol=1e-12)  # the same path
    with pytest.raises(UnreachableError) as closed:
        ik_closed_form(xs, ys, ab=case.ab, bc=case.bc)
    with pytest.raises(UnreachableError) as numeric:
        ik_numeric(xs, ys, ab=case.ab, bc=case.bc, start=case.ik_start, k=np.arange(len(xs)))
    for err in (closed.value, numeric.value):
        assert isinstance(err, TrajectoryError) and isinstance(err, DynvalError)
        assert err.k == k_bad and f"k = {k_bad}" in str(err) and "\n" not in str(err)
        assert err.point == pytest.approx((x[k_bad], y[k_bad]))
    with pytest.raises(UnreachableError, match=f"k = {k_bad}"):
        paper_path(case, sampling="exact")


def test_the_paper_path_itself_is_reachable():
    assert first_unreachable(PAPER) == -1
    assert paper_path(PAPER, sampling="paper-fd").n == PAPER.k_max + 1
