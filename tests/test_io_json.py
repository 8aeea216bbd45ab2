"""dynval's JSON writer against the standard library's: the same bytes on any plain document."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynval.io import dumps_json, plain

scalars = st.one_of(st.none(), st.booleans(), st.integers(min_value=-10**30, max_value=10**30),
                    st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=8),
                    st.floats(allow_nan=False, allow_infinity=False).map(np.float64),
                    st.integers(min_value=-2**31, max_value=2**31 - 1).map(np.int32), st.booleans().map(np.bool_))
keys = st.one_of(st.text(max_size=6), st.integers(-5, 5), st.floats(allow_nan=False, allow_infinity=False), st.none())
documents = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.lists(inner, max_size=3).map(tuple), st.dictionaries(keys, inner, max_size=4),
    st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=4).map(np.array)), max_leaves=30)


@settings(max_examples=150, deadline=None)
@given(documents, st.sampled_from([2, 4]))
def test_dumps_json_writes_what_json_dumps_writes(doc, indent):
    assert dumps_json(doc, indent=indent) == json.dumps(plain(doc), indent=indent, allow_nan=False) + "\n"


@pytest.mark.parametrize("bad", [{"x": float("nan")}, [1.0, np.float64("inf")], {"a": [np.array([-np.inf])]}])
def test_a_nonfinite_number_is_refused_or_written_as_null(bad):
    with pytest.raises(ValueError, match="not JSON compliant"):
        dumps_json(bad)
    assert dumps_json(bad, nonfinite_as_null=True) == json.dumps(plain(bad, nonfinite_as_null=True), indent=2) + "\n"


def test_a_subclass_of_a_json_type_is_written_as_json_writes_it():
    class Ratio(float):
        pass

    doc = {"r": Ratio(0.5), "zero": np.array(2.5)}
    assert dumps_json(doc) == json.dumps(plain(doc), indent=2) + "\n"


@pytest.mark.parametrize("doc", [{1: "a", "1": "b"}, {True: 1, "True": 2}, {"k": {2.5: [1], None: ()}}])
def test_keys_that_plain_makes_equal_are_one_key_as_in_json_dumps(doc):
    assert dumps_json(doc) == json.dumps(plain(doc), indent=2, allow_nan=False) + "\n"


def test_a_numpy_scalar_without_a_python_type_is_refused_as_json_refuses_it():
    for doc in (np.longdouble(1.5), [np.array(np.longdouble(1.5))], {"z": np.clongdouble(1)}):
        with pytest.raises(TypeError, match="not JSON serializable"):
            dumps_json(doc)
