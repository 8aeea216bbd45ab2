"""The lagrange model's array helpers do numpy's own operations in numpy's order, so their bits are numpy's:
``_add_at`` is ``np.add.at`` (a mimic joint's S^T m S, S^T w) and ``_cross`` is ``np.cross`` on arrays that hold
the samples last. Inputs include repeated targets, signed zeros and magnitudes whose sums depend on the order."""

from __future__ import annotations

import numpy as np

from dynval.references.lagrange.model import _add_at, _cross


def awkward(rng, shape):
    """Values of every magnitude (sums of them depend on their order), with zeros of both signs."""
    values = rng.standard_normal(shape) * 10.0 ** rng.integers(-17, 17, shape)
    values[rng.random(shape) < 0.15] = 0.0
    values[rng.random(shape) < 0.15] = -0.0
    return values


def test_add_at_has_the_bits_of_numpys_add_at():
    rng = np.random.default_rng(5)
    for trial in range(400):
        n, width, k = int(rng.integers(0, 25)), int(rng.integers(1, 7)), int(rng.integers(0, 15))
        targets = tuple(int(t) for t in rng.integers(0, width, k))
        values = awkward(rng, (n, k))
        want = awkward(rng, (n, width)) if trial % 2 else np.zeros((n, width))
        got = want.copy()
        np.add.at(want, (slice(None), list(targets)), values)
        _add_at(got, values, targets)
        assert got.tobytes() == want.tobytes(), targets


def test_add_at_on_a_mimic_layout():
    """The Panda's fingers: URDF coordinates 7 and 8 both drive v[7] (M's 81 entries onto 64)."""
    rng = np.random.default_rng(6)
    idx = [0, 1, 2, 3, 4, 5, 6, 7, 7]
    m = awkward(rng, (40, 9, 9))
    m[0, 7:, 7:] = [[1e16, 1.0], [-1e16, 1.0]]  # the order of the four additions into (7, 7) shows
    want = np.zeros((40, 8, 8))
    np.add.at(want, (slice(None), np.asarray(idx)[:, None], np.asarray(idx)[None, :]), m)
    got = np.zeros((40, 8, 8))
    _add_at(got.reshape(40, 64), m.reshape(40, 81), tuple(a * 8 + b for a in idx for b in idx))
    assert got.tobytes() == want.tobytes()


def test_cross_has_the_bits_of_numpys_cross():
    rng = np.random.default_rng(7)
    a, b = awkward(rng, (3000, 3)), awkward(rng, (3000, 3))
    b[:100] = a[:100]  # parallel: exact cancellations
    out = np.empty((3, 3000))
    _cross(a.T.copy(), b.T.copy(), out)
    assert out.T.copy().tobytes() == np.cross(a, b).tobytes()
