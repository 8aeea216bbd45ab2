"""A user's own model as a method (issue 15, point 1): a hand-derived model of the example two-link arm.

The expected values are the textbook Lagrangian of a planar 2R arm, written out here from the URDF's
numbers (examples/two_link.urdf), independent of dynval: right, it must agree with rnea, crba, nle, aba and
lagrange to round-off; with one term wrong it must fail on exactly the joints that term touches.
"""

from __future__ import annotations

import inspect
import json
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from dynval.cli import main
from dynval.errors import MethodWarning, SettingsError
from dynval.methods.user import ENTRY_POINT_GROUP, MAX_MESSAGE, UserModel, _one_line, load_method
from dynval.validate import validate
from two_link import L1, LC2, M2, terms

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
URDF = EXAMPLES / "two_link.urdf"
SPEC = {"kind": "fourier", "name": "swing", "duration": 1.0, "samples": 41, "base_frequency": 1.0,
        "offset": {"shoulder": 0.3, "elbow": 0.8}, "a": {"shoulder": [1.2, -0.4], "elbow": [-0.9, 0.6]},
        "b": {"shoulder": [0.3], "elbow": [0.5, 0.2]}}
#: the fast references (the simulations are not what these tests are about)
REFS = ("rnea", "crba", "nle", "aba", "lagrange")


def full_model(q, v, a, tau):
    M, h = terms(q, v)
    return {"tau": np.einsum("nij,nj->ni", M, a) + h, "M": M, "h": h, "T": 0.5 * np.einsum("ni,nij,nj->n", v, M, v),
            "ddq": np.linalg.solve(M, (tau - h)[:, :, None])[:, :, 0]}


def missing_coriolis(q, v, a):
    M, h = terms(q, v, coriolis=0.0)
    return {"tau": np.einsum("nij,nj->ni", M, a) + h, "M": M, "h": h}


def raises(q):
    raise ZeroDivisionError("my bug")


def wrong_shape(q, v, a):
    return {"tau": np.zeros((len(q), 3)), "M": terms(q, v)[0]}


def not_finite(q, v, a):
    M, h = terms(q, v)
    h = h.copy()
    h[5, 1] = np.nan
    return {"h": h, "M": M}


def _rows(study, source):
    return [r for r in study.rows if r.source == source]


@pytest.fixture(scope="module")
def study():
    """One study of every function above (one of them right, the others wrong in named ways)."""
    models = [full_model, missing_coriolis, raises, wrong_shape, not_finite]
    with pytest.warns(MethodWarning) as caught:
        out = validate(str(URDF), SPEC, methods=models, references=REFS)
    CAUGHT[:] = [str(w.message) for w in caught if issubclass(w.category, MethodWarning)]
    return out


CAUGHT: list[str] = []


def test_right_model_passes_every_reference_to_round_off(study):
    rows = _rows(study, "full_model")
    by_quantity: dict[str, set[str]] = {}
    for r in rows:
        by_quantity.setdefault(r.quantity, set()).add(r.reference)
        assert r.kind == "method" and r.variant == "function" and r.sampling == "exact"
        assert r.verdict == "pass" and r.max_abs_error < 1e-12, r
    assert by_quantity["tau1"] == by_quantity["tau2"] == {"rnea", "lagrange"}
    assert by_quantity["M_1_1"] == by_quantity["M_1_2"] == by_quantity["M_2_2"] == {"crba", "lagrange"}
    assert by_quantity["h1"] == {"nle", "lagrange"}
    assert by_quantity["T"] == {"crba", "lagrange"}
    assert by_quantity["ddq1"] == by_quantity["ddq2"] == {"aba", "lagrange"}
    # the driving torque is the motion's own: the exact forward dynamics is the samples' acceleration
    ddq = {s.quantity: s for s in study.series if s.source == "aba"}
    samples = study.samples["exact"]
    assert np.allclose(ddq["ddq1"].values, samples.a[:, 0], atol=1e-10)
    assert set(study.samples) == {"exact"}  # a user's model runs on the exact samples only
    fed = [c for c in study.meta.conventions if c.startswith("`full_model`")]
    assert len(fed) == 1 and "is fed the `exact` samples" in fed[0]  # the report says what the function was fed


def test_one_wrong_term_fails_exactly_on_the_joint_it_touches(study):
    verdicts = {(r.quantity, r.reference): r.verdict for r in _rows(study, "missing_coriolis")}
    failing = {q for (q, _), v in verdicts.items() if v == "fail"}
    assert failing == {"tau1", "h1"}  # -2 k v1 v2 is in joint 1's equation only
    assert all(v == "pass" for (q, _), v in verdicts.items() if q not in failing)
    # the size of the failure is the missing term itself, at its largest
    q, v = study.samples["exact"].q, study.samples["exact"].v
    term = np.abs(2 * M2 * L1 * LC2 * np.sin(q[:, 1]) * v[:, 0] * v[:, 1])
    row = next(r for r in _rows(study, "missing_coriolis") if r.quantity == "tau1" and r.reference == "rnea")
    assert row.max_abs_error == pytest.approx(term.max(), rel=1e-12)
    assert row.k_at_max == int(np.argmax(term))


def test_failures_are_one_line_each_and_the_rest_runs(study):
    notes = study.notes
    line = inspect.getsourcelines(raises)[1] + 1  # the raise statement's line in this file
    assert notes["raises"].startswith("error: method raises (") and notes["raises"].endswith(
        f":raises) raised ZeroDivisionError: my bug (test_user_model.py, line {line}, in raises; called with "
        "q (41, 2): nq = 2, nv = 2)")
    assert not _rows(study, "raises")
    shape = notes["wrong_shape"]
    assert "tau has shape (41, 3), expected (N, nv) = (41, 2)" in shape
    assert {r.quantity for r in _rows(study, "wrong_shape")} == {"M_1_1", "M_1_2", "M_2_2"}  # its M is still compared
    assert all(r.verdict == "pass" for r in _rows(study, "wrong_shape"))
    nan = notes["not_finite"]
    assert "h of shape (41, 2) is not finite at k = 5, entry (1,) (nan; 1 sample in all)" in nan
    assert not any(r.quantity.startswith("h") for r in _rows(study, "not_finite"))
    for line in CAUGHT:
        assert "\n" not in line
    assert len(CAUGHT) == 3
    # a long message (a C++ library's: file, signature, then the cause) keeps its start and its cause
    long = "From file: rnea.hxx\nin function: " + "Eigen::Ref<const Eigen::Matrix<double, -1, 1> >, " * 8 \
        + "\nmessage:\nwrong argument size: expected 9, got 8"
    short = _one_line(long)
    assert len(short) <= MAX_MESSAGE and short.startswith("From file: rnea.hxx in function:")
    assert short.endswith("message: wrong argument size: expected 9, got 8")


def test_the_command_line_names_the_file_and_reruns(tmp_path, capsys):
    model = tmp_path / "my_model.py"
    model.write_text(textwrap.dedent('''
        import numpy as np
        print("the user's file ran")

        def bad(q, v, a):
            return {"tau": np.ones((len(q), 5))}
    '''))
    spec = tmp_path / "swing.json"
    spec.write_text(json.dumps(SPEC))
    code = main(["validate", str(URDF), "--trajectory", str(spec), "--method", f"{model}:bad", "--references",
                 "rnea", "--no-figures", "--out", str(tmp_path / "r")])
    err = capsys.readouterr()
    assert code == 0 and "the user's file ran" in err.out
    lines = [x for x in err.err.splitlines() if "bad" in x]
    assert len(lines) == 1 and "tau has shape (41, 5)" in lines[0] and lines[0].startswith("dynval: warning: method bad")
    doc = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert f"--method {model.name}:bad" in doc["command"] or f"--method {model}:bad" in doc["command"]
    assert doc["notes"]["bad"].startswith("error: method bad")


def test_continuous_joints_take_theta(tmp_path):
    """With continuous joints q holds (cos, sin) per joint (nq = 4, nv = 2): the textbook model takes theta,
    the joint angles, and passes to round-off; the same formulas on q read cos(q1), sin(q1) as angles and fail."""
    urdf = tmp_path / "two_link_continuous.urdf"
    urdf.write_text(URDF.read_text().replace('type="revolute"', 'type="continuous"'))

    def on_theta(theta, v, a):
        M, h = terms(theta, v)
        return {"tau": np.einsum("nij,nj->ni", M, a) + h, "M": M}

    def on_q(q, v, a):
        return on_theta(q, v, a)

    study = validate(str(urdf), SPEC, methods=[on_theta, on_q], references=("rnea", "crba"))
    assert study.robot.nq == 4
    rows = _rows(study, "on_theta")
    assert {r.quantity for r in rows} == {"tau1", "tau2", "M_1_1", "M_1_2", "M_2_2"}
    assert all(r.verdict == "pass" and r.max_abs_error < 1e-12 for r in rows)
    assert {r.quantity for r in _rows(study, "on_q") if r.verdict == "fail"} >= {"tau1", "tau2", "M_1_1"}


def test_named_errors_when_loading():
    with pytest.raises(SettingsError, match="no file"):
        load_method("nowhere/missing.py:f")
    with pytest.raises(SettingsError, match="a lambda has none"):
        UserModel(lambda q: {})
    with pytest.raises(SettingsError, match="no installed package provides a method of that name"):
        load_method("no_such_entry_point_anywhere")
    with pytest.raises(SettingsError, match="has a reference's id"):
        def rnea(q, v, a):
            return {}
        validate(str(URDF), SPEC, methods=[rnea], references=("rnea",))


@pytest.fixture()
def installed_package(tmp_path, monkeypatch):
    """A small package with a method in the entry-point group, importable from a temporary folder with its
    own distribution metadata (what pip writes into site-packages), found by importlib.metadata."""
    pkg = tmp_path / "twolink_models"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(textwrap.dedent('''
        import numpy as np
        M1, M2, L1, LC1, LC2, I1, I2, G = 2.0, 1.5, 0.5, 0.25, 0.2, 0.05, 0.03, 9.81

        def mass_matrix(q):
            c2 = np.cos(q[:, 1])
            m11 = M1 * LC1**2 + I1 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * c2) + I2
            m12 = M2 * (LC2**2 + L1 * LC2 * c2) + I2
            m22 = np.full_like(m11, M2 * LC2**2 + I2)
            return {"M": np.stack([np.stack([m11, m12], 1), np.stack([m12, m22], 1)], 1)}
    '''))
    info = tmp_path / "twolink_models-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: twolink-models\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\ntwolink-mass = twolink_models:mass_matrix\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    sys.modules.pop("twolink_models", None)


def test_entry_point_group_and_module_name(installed_package, tmp_path):
    spec = tmp_path / "swing.json"
    spec.write_text(json.dumps(SPEC))
    code = main(["validate", str(URDF), "--trajectory", str(spec), "--method", "twolink-mass", "--method",
                 "twolink_models:mass_matrix", "--references", "crba", "--no-figures", "--out", str(tmp_path / "r")])
    assert code == 0
    doc = json.loads((tmp_path / "r" / "metrics.json").read_text())
    rows = [r for r in doc["rows"] if r["kind"] == "method"]
    assert {r["source"] for r in rows} == {"twolink-mass", "mass_matrix"}
    assert {r["quantity"] for r in rows} == {"M_1_1", "M_1_2", "M_2_2"}
    assert all(r["verdict"] == "pass" and r["max_abs_error"] < 1e-13 for r in rows)
    assert "--method twolink-mass --method twolink_models:mass_matrix" in doc["command"]


class _RequiresGrad:
    """A torch tensor that still requires grad, as numpy sees it: converting it raises RuntimeError."""

    def __array__(self, dtype=None, copy=None):
        raise RuntimeError("Can't call numpy() on Tensor that requires grad")


class _BrokenMapping(dict):
    def __getitem__(self, key):
        raise KeyError(f"lazy {key} failed")


def tensor_result(q, v, a):
    M, h = terms(q, v)
    return {"tau": _RequiresGrad(), "M": M}


def broken_mapping(q, v, a):
    return _BrokenMapping(tau=None)


def test_a_result_whose_conversion_runs_the_users_code_and_fails_is_a_line():
    """A reviewer's finding: converting what the model returned runs the user's code too (a value's
    __array__, a mapping's __getitem__); only TypeError/ValueError were caught, so a torch tensor that
    requires grad was an internal error. Each is now a note, and the rest of the study (its M) runs."""
    with pytest.warns(MethodWarning):
        study = validate(str(URDF), SPEC, methods=[tensor_result, broken_mapping], references=("crba",))
    assert "tau is not an array of numbers (_RequiresGrad: Can't call numpy() on Tensor that requires grad)" \
        in study.notes["tensor_result"]
    assert {r.quantity for r in _rows(study, "tensor_result")} == {"M_1_1", "M_1_2", "M_2_2"}
    assert all(r.verdict == "pass" for r in _rows(study, "tensor_result"))
    assert "result could not be read: KeyError: 'lazy tau failed'" in study.notes["broken_mapping"]
    assert not _rows(study, "broken_mapping")
