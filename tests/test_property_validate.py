"""Property test (hypothesis): random valid serial URDF arms and random trajectories through `validate`.

For every example: every row is finite or honestly `undefined` (it names the samples, and its numbers
are finite or absent), every verdict agrees with its own tolerance, no series passes a non-finite value
as defined, metrics.json has no NaN, and Pinocchio's RNEA agrees with the independently derived
Lagrangian (`lagrange`) within the tolerance on every joint and sampling.

The arms are generated here: 1-3 joints (revolute, continuous or prismatic) about random axes, random
joint origins, masses 0.2-5 kg, centres of mass and inertias with random principal axes whose principal
moments satisfy the triangle inequality strictly, and a massless tip frame that sometimes carries a load.
The trajectories are quintic or Fourier specs, or a CSV of random smooth positions (central or spline
differences). Small example counts, no deadline, derandomized: the same examples on every run.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("sympy")

PROFILE = settings(max_examples=10, deadline=None, derandomize=True, database=None, print_blob=True,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

finite = dict(allow_nan=False, allow_infinity=False)
unit3 = st.tuples(*[st.floats(-1, 1, **finite)] * 3).filter(lambda v: math.hypot(*v) > 0.2)


@st.composite
def bodies(draw):
    """Mass (kg), centre of mass (m), and inertia about it (kg*m^2) with triangle-true principal moments."""
    a = draw(st.floats(0.01, 0.5, **finite))
    b = draw(st.floats(0.01, 0.5, **finite))
    c = draw(st.floats(abs(a - b) + 0.2 * min(a, b), a + b - 0.2 * min(a, b), **finite))
    rpy = draw(st.tuples(*[st.floats(-math.pi, math.pi, **finite)] * 3))
    return {"mass": draw(st.floats(0.2, 5.0, **finite)),
            "com": draw(st.tuples(*[st.floats(-0.3, 0.3, **finite)] * 3)),
            "moments": (a, b, c), "rpy": rpy, "in_origin": draw(st.booleans())}


def rotation(rpy):
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


@st.composite
def arms(draw):
    n = draw(st.sampled_from([3, 2, 1]))  # sampled_from: no shrinking bias towards one joint
    joints = []
    for _ in range(n):
        joints.append({"type": draw(st.sampled_from(["revolute", "revolute", "continuous", "prismatic"])),
                       "axis": draw(unit3),
                       "xyz": draw(st.tuples(*[st.floats(-0.6, 0.6, **finite)] * 3)),
                       "rpy": draw(st.tuples(*[st.floats(-math.pi, math.pi, **finite)] * 3)),
                       "body": draw(bodies())})
    return joints


def urdf_text(joints) -> str:
    f = lambda v: " ".join(repr(float(x)) for x in v)  # noqa: E731
    parts = ['<robot name="random-arm">', '<link name="base"/>']
    parent = "base"
    for i, j in enumerate(joints):
        b = j["body"]
        if b["in_origin"]:  # principal moments in a rotated inertial frame
            tensor, inertial_rpy = np.diag(b["moments"]), b["rpy"]
        else:  # the full tensor in the link frame
            R = rotation(b["rpy"])
            tensor, inertial_rpy = R @ np.diag(b["moments"]) @ R.T, (0.0, 0.0, 0.0)
        t = [[float(x) for x in r] for r in tensor]
        parts.append(f'<link name="link{i + 1}"><inertial><origin xyz="{f(b["com"])}" rpy="{f(inertial_rpy)}"/>'
                     f'<mass value="{b["mass"]!r}"/><inertia ixx="{t[0][0]!r}" ixy="{t[0][1]!r}" ixz="{t[0][2]!r}" '
                     f'iyy="{t[1][1]!r}" iyz="{t[1][2]!r}" izz="{t[2][2]!r}"/></inertial></link>')
        limit = ('<limit lower="-2" upper="2" effort="1e6" velocity="1e3"/>' if j["type"] == "prismatic" else
                 '<limit lower="-20" upper="20" effort="1e6" velocity="1e3"/>' if j["type"] == "revolute" else "")
        parts.append(f'<joint name="j{i + 1}" type="{j["type"]}"><parent link="{parent}"/>'
                     f'<child link="link{i + 1}"/><origin xyz="{f(j["xyz"])}" rpy="{f(j["rpy"])}"/>'
                     f'<axis xyz="{f(j["axis"])}"/>{limit}</joint>')
        parent = f"link{i + 1}"
    parts.append(f'<link name="tip"/><joint name="to_tip" type="fixed"><parent link="{parent}"/>'
                 '<child link="tip"/><origin xyz="0.2 0.1 0.0"/></joint></robot>')
    return "".join(parts)


amplitude = st.floats(-1.0, 1.0, **finite)


@st.composite
def trajectories(draw, names):
    kind = draw(st.sampled_from(["csv", "fourier", "quintic"]))
    duration = draw(st.floats(0.5, 2.0, **finite))
    samples = draw(st.integers(11, 31))
    if kind == "quintic":
        return {"kind": "quintic", "name": "random-quintic", "duration": duration, "samples": samples,
                "start": {n: draw(amplitude) for n in names}, "goal": {n: draw(amplitude) for n in names}}
    if kind == "fourier":
        terms = draw(st.integers(1, 3))
        coeffs = lambda: {n: [draw(st.floats(-0.5, 0.5, **finite)) for _ in range(terms)] for n in names}  # noqa: E731
        return {"kind": "fourier", "name": "random-fourier", "duration": duration, "samples": samples,
                "base_frequency": draw(st.floats(0.2, 1.0, **finite)), "offset": {n: draw(amplitude) for n in names},
                "a": coeffs(), "b": coeffs()}
    freq = [draw(st.floats(0.2, 2.0, **finite)) for _ in names]
    amp = [draw(amplitude) for _ in names]
    return {"kind": "csv", "name": "random-csv", "derivatives": draw(st.sampled_from(["central", "spline"])),
            "_rows": [(float(t), *[a * math.sin(2 * math.pi * w * t) for a, w in zip(amp, freq)])
                      for t in np.linspace(0.0, duration, samples)], "_names": list(names)}


@pytest.fixture(scope="module", autouse=True)
def private_lagrange_cache():
    """Keep the Lagrangian code generated for random arms out of the user's cache."""
    with tempfile.TemporaryDirectory() as tmp:
        old = os.environ.get("DYNVAL_CACHE")
        os.environ["DYNVAL_CACHE"] = tmp
        yield
        if old is None:
            os.environ.pop("DYNVAL_CACHE", None)
        else:
            os.environ["DYNVAL_CACHE"] = old


@PROFILE
@given(data=st.data(), joints=arms(), with_load=st.booleans())
def test_random_arms_and_trajectories_give_finite_or_honestly_undefined_rows(data, joints, with_load):
    from dynval.report.files import dumps_json, metrics_document
    from dynval.settings import Load
    from dynval.validate import validate

    names = [f"j{i + 1}" for i in range(len(joints))]
    spec = data.draw(trajectories(names))
    load = Load("tip", tuple(data.draw(st.floats(-50, 50, **finite)) for _ in range(3))) if with_load else None
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "arm.urdf"
        path.write_text(urdf_text(joints), encoding="utf-8")
        if spec["kind"] == "csv":
            rows = spec.pop("_rows")
            header = ",".join(["t", *spec.pop("_names")])
            (Path(tmp) / "traj.csv").write_text(header + "\n" + "\n".join(",".join(repr(x) for x in r) for r in rows)
                                                + "\n", encoding="utf-8")
            spec["path"] = str(Path(tmp) / "traj.csv")
        study = validate(path, spec, references=["rnea", "crba", "lagrange"], load=load)

    assert study.rows
    for row in study.rows:
        numbers = (row.max_abs_error, row.rms_error, row.max_rel_error)
        assert all(x is None or math.isfinite(x) for x in numbers), row
        if row.verdict == "undefined":
            assert row.undefined_at, row
            assert set(row.undefined_at) <= set(int(k) for s in study.samples.values() for k in s.k)
        else:
            assert row.verdict in ("pass", "fail") and row.samples_compared > 0, row
            within_rel = row.rel_tolerance is None or (row.max_rel_error is not None
                                                       and row.max_rel_error <= row.rel_tolerance)
            assert (row.verdict == "pass") == (row.max_abs_error <= row.tolerance and within_rel), row
    for s in study.series:
        assert np.all(np.isfinite(s.values[s.defined])), s.key
    json.loads(dumps_json(metrics_document(study)))  # allow_nan=False inside: raises on NaN

    cross = [r for r in study.rows if r.source == "rnea" and r.reference == "lagrange"]
    expected = {(f"tau{i + 1}", s) for i in range(len(joints)) for s in study.samples}
    assert {(r.quantity, r.sampling) for r in cross} == expected
    for r in cross:
        assert r.verdict == "pass", (r.quantity, r.sampling, r.max_abs_error, r.tolerance)
