"""The ``lagrange`` reference against Pinocchio (a second, independent algorithm), a closed form,
a deliberately wrong model, its disk cache, and the ``dynval compare`` command.

Pinocchio and the Lagrangian share nothing but the URDF file: the Lagrangian re-reads it with
yourdfpy and derives the dynamics from the energies. Agreement to round-off on random states of
arms with tilted axes, rpy origins, offset and rotated inertias, prismatic and continuous joints is
the evidence that both are right; a perturbed inertia given to one side only must make it fail.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

from closed_form_2r import paper_parameters, tau_closed_form
from dynval.errors import CacheWarning
from urdf_edits import perturbed

DATA = Path(__file__).resolve().parent / "data"
SPATIAL = DATA / "spatial_3joint.urdf"
TAU_RTOL = 1e-9
M_RTOL = 1e-10
#: (robot argument, model label, a frame for the load)
ROBOTS = [("paper-2r", "literal", "C"), ("paper-2r", "uniform", "C"), ("ur5", "", "tool0"),
          ("panda", "", "panda_hand_tcp"), (str(SPATIAL), "", "tool")]
IDS = ["2r-literal", "2r-uniform", "ur5", "panda", "spatial-3joint"]


def rel(a, b) -> float:
    """max |a - b| / max |b| over every entry and sample."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


@pytest.fixture(scope="session", params=list(zip(ROBOTS, IDS)), ids=IDS)
def arm(request):
    from dynval.robots import load_robot

    (name, model, frame), _ = request.param
    return load_robot(name, model=model or "literal"), frame


def random_states(model, n: int, seed: int):
    """q inside the joint limits (continuous joints as (cos, sin)), v and a standard normal."""
    rng = np.random.default_rng(seed)
    q = np.zeros((n, model.nq))
    for j in range(1, model.njoints):
        joint = model.joints[j]
        iq = joint.idx_q
        if joint.nq == 2:
            theta = rng.uniform(-np.pi, np.pi, n)
            q[:, iq], q[:, iq + 1] = np.cos(theta), np.sin(theta)
        else:
            lo = max(float(model.lowerPositionLimit[iq]), -np.pi)
            hi = min(float(model.upperPositionLimit[iq]), np.pi)
            q[:, iq] = rng.uniform(lo, hi, n)
    return q, rng.normal(size=(n, model.nv)), rng.normal(size=(n, model.nv))


def pinocchio_side(robot, q, v, a, settings):
    import pinocchio as pin

    from dynval.references import rnea
    from dynval.robots import with_gravity

    tau, _ = rnea.inverse_dynamics(robot, q, v, a, settings=settings)
    model = with_gravity(robot.model, settings.gravity_vector)
    data = model.createData()
    M = np.array([pin.crba(model, data, x) for x in q])
    M = np.triu(M) + np.swapaxes(np.triu(M, 1), 1, 2)
    h = np.array([pin.nonLinearEffects(model, data, x, y) for x, y in zip(q, v)])
    return tau, M, h


def test_random_states_agree_with_pinocchio(arm):
    from dynval.references import lagrange
    from dynval.settings import Load, Settings

    robot, frame = arm
    q, v, a = random_states(robot.model, 40, seed=7)
    settings = Settings(gravity=(0.7, -9.81, 2.3), load=Load(frame, (12.0, -30.0, 45.0)))
    tau, terms = lagrange.inverse_dynamics(robot, q, v, a, settings=settings)
    tau_p, M_p, h_p = pinocchio_side(robot, q, v, a, settings)
    assert rel(tau, tau_p) <= TAU_RTOL
    assert rel(terms["M"], M_p) <= M_RTOL
    assert rel(terms["Cqd"] + terms["g"], h_p) <= TAU_RTOL
    assert np.allclose(terms["M"], np.swapaxes(terms["M"], 1, 2), rtol=0, atol=0)  # symmetric by construction
    # energy: T = 1/2 v^T M v with Pinocchio's M
    T_p = 0.5 * np.einsum("ni,nij,nj->n", v, M_p, v)
    assert rel(terms["T"], T_p) <= M_RTOL


def test_spatial_arm_covers_prismatic_and_continuous_joints():
    from dynval.references import lagrange
    from dynval.robots import load_robot

    robot = load_robot(SPATIAL)
    bound = lagrange.bind(robot)
    assert bound.model.tree.kinds == ("continuous", "revolute", "prismatic")
    assert (robot.nq, robot.nv) == (4, 3)  # the continuous joint holds (cos, sin) in q
    # gravity alone, at rest: the prismatic coordinate's generalized force is the weight it carries along its axis
    q, _, _ = random_states(robot.model, 5, seed=3)
    terms = bound.terms(q, np.zeros((5, 3)), np.array([0.0, 0.0, -9.81]))
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    for i in range(5):
        pin.forwardKinematics(model, data, q[i])
        pin.updateFramePlacements(model, data)
        jid = model.getJointId("j3")
        axis_world = data.oMi[jid].rotation @ model.joints[jid].extract().axis
        carried = sum(model.inertias[b].mass for b in range(jid, model.njoints))
        # Q_x = dV/dx = -m_carried g . axis   (every body from j3 on slides with it)
        assert terms["g"][i, 2] == pytest.approx(-carried * np.dot([0.0, 0.0, -9.81], axis_world), rel=1e-12)


def test_paper_arm_matches_closed_form(paper_robot):
    """An independent textbook 2R model written in the tests: no Pinocchio, no dynval."""
    from dynval.references import lagrange
    from dynval.settings import Load, Settings

    q, v, a = random_states(paper_robot.model, 30, seed=11)
    settings = Settings(gravity=(0.0, -9.81, 0.0), load=Load("C", (0.0, -500.0, 0.0)))
    tau, _ = lagrange.inverse_dynamics(paper_robot, q, v, a, settings=settings)
    expected = tau_closed_form(q, v, a, **paper_parameters(paper_robot.model_label), g0=9.81, rt=500.0)
    assert rel(tau, expected) <= TAU_RTOL


def quintic_spec(robot, seed: int) -> dict:
    """A rest-to-rest quintic between two random configurations inside the limits (angles, m)."""
    rng = np.random.default_rng(seed)
    start, goal = {}, {}
    model = robot.model
    for name in robot.joint_names:
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:
            lo, hi = -np.pi, np.pi
        else:
            lo = max(float(model.lowerPositionLimit[j.idx_q]), -np.pi)
            hi = min(float(model.upperPositionLimit[j.idx_q]), np.pi)
        pad = 0.05 * (hi - lo)
        first = rng.uniform(lo + pad, hi - pad)
        step = min(1.0, 0.5 * (hi - lo)) * rng.uniform(-1.0, 1.0)  # peak speed 1.875*|step|/2 s, within the limits
        start[name], goal[name] = float(first), float(np.clip(first + step, lo + pad, hi - pad))
    return {"kind": "quintic", "name": "random-reach", "duration": 2.0, "samples": 61, "start": start, "goal": goal}


@pytest.fixture(scope="session")
def trajectory_studies(arm):
    """The compare study along a trajectory: the paper path for the paper's arm, a quintic otherwise."""
    from dynval.validate import compare_engines as crosscheck

    robot, frame = arm
    if robot.name == "paper-2r":
        return crosscheck(robot, "paper-path", sampling="paper-fd")
    return crosscheck(robot, quintic_spec(robot, seed=5), load=f"{frame}:5,-8,12")


def test_along_a_trajectory_every_row_passes(trajectory_studies):
    study = trajectory_studies
    by_pair = {(r.source, r.reference) for r in study.rows}
    pinocchio = {("rnea", "lagrange"), ("crba", "lagrange"), ("nle", "lagrange")}
    assert by_pair in (pinocchio, pinocchio | {("mujoco", "lagrange")})  # MuJoCo when the extra is installed
    quantities = {r.quantity for r in study.rows}
    n = study.robot.nv
    assert {f"M_{i + 1}_{j + 1}" for i in range(n) for j in range(i, n)} <= quantities
    assert {f"h{i + 1}" for i in range(n)} <= quantities and "T" in quantities
    assert all((r.verdict_where_defined or r.verdict) == "pass" for r in study.rows)
    limits = {"tau": TAU_RTOL, "h": TAU_RTOL, "M": M_RTOL, "T": M_RTOL}
    for a in study.meta.agreement:
        assert a["max_rel_error"] <= limits[a["quantities"]], a


@pytest.mark.parametrize("case", ["ur5-inertia", "spatial-inertia-rpy"])
def test_a_wrong_parameter_on_one_side_fails_loudly(case, tmp_path, capsys, monkeypatch):
    from dynval import cli
    from dynval.cli import compare as crosscheck_module
    from dynval.robots import load_robot

    if case == "ur5-inertia":  # ixx of the upper arm (about its centre of mass) 1 % larger
        robot = load_robot("ur5")
        wrong = perturbed(robot, tmp_path, 'ixx="0.22689067591"', 'ixx="0.2291595826691"')
        spec = quintic_spec(robot, seed=2)
    else:  # the orientation of l2's inertia ellipsoid turned by 0.05 rad about one axis
        robot = load_robot(SPATIAL)
        wrong = perturbed(robot, tmp_path, 'xyz="0.22 -0.04 0.06" rpy="-0.3 0.8 0.2"',
                          'xyz="0.22 -0.04 0.06" rpy="-0.3 0.85 0.2"')
        spec = quintic_spec(robot, seed=2)
    study = crosscheck_module.compare_engines(wrong, spec)
    failing = [r for r in study.rows if r.verdict == "fail"]
    assert {r.quantity for r in failing} & {f"tau{i}" for i in range(1, 7)}
    assert any(r.quantity.startswith("M_") and r.source == "crba" for r in failing)
    tau = next(a for a in study.meta.agreement if a["quantities"] == "tau")
    assert tau["max_rel_error"] > 1e-5  # a million times the round-off level

    if case != "spatial-inertia-rpy":
        return
    # the command says so: exit code 3 and the failing rows on stderr (the same study, handed to the command)
    monkeypatch.setattr(crosscheck_module, "compare_engines", lambda *args, **kwargs: study)
    code = cli.main(["compare", robot.source, "--trajectory", "x.json", "--out", str(tmp_path / "report"),
                     "--no-figures"])
    assert code == 3
    err = capsys.readouterr().err
    assert "FAIL" in err and "vs lagrange" in err
    assert json.loads((tmp_path / "report" / "metrics.json").read_text())["rows"]


def test_paper_report_gains_lagrange_rows():
    from dynval.paper.study import paper_study

    study = paper_study(methods=["kinetostatics"], references=["rnea", "crba", "lagrange"])
    cross = {(r.quantity, r.coordinates, r.sampling): r for r in study.rows
             if r.source in ("rnea", "crba") and r.reference == "lagrange"}
    for sampling in ("paper-fd", "exact"):
        for coords in ("absolute", "relative"):
            for q in ("M1", "M2"):
                row = cross[(q, coords, sampling)]
                assert row.verdict_where_defined == "pass" and row.max_rel_error < TAU_RTOL
        assert cross[("T", "absolute", sampling)].verdict == "pass"
    assert cross[("M1", "absolute", "exact")].undefined_at == (50,)  # the corner's impulse, on both sides
    # the method is compared with the Lagrangian too, next to RNEA
    method = {(r.quantity, r.coordinates, r.sampling, r.variant): r for r in study.rows
              if r.source == "kinetostatics" and r.reference == "lagrange"}
    twin = {(r.quantity, r.coordinates, r.sampling, r.variant): r for r in study.rows
            if r.source == "kinetostatics" and r.reference == "rnea" and r.quantity in ("M1", "M2")}
    assert method.keys() == twin.keys() and method
    for key, row in method.items():
        assert row.max_abs_error == pytest.approx(twin[key].max_abs_error, rel=1e-6, abs=1e-9)


def test_cross_rows_pair_same_sampling_only():
    from dynval.metrics import Series
    from dynval.study import cross_rows

    k = np.arange(3)
    mk = lambda src, sampling, vals: Series("T", "J", src, "", sampling, "joint", k, k * 0.1, np.asarray(vals, float))  # noqa: E731
    series = [mk("a", "exact", [1, 2, 3]), mk("a", "paper-fd", [1, 2, 4]), mk("b", "exact", [1, 2, 3]),
              mk("b", "paper-fd", [1, 2, 3])]
    rows = cross_rows(series, [("a", "b")])
    assert [(r.source, r.reference, r.sampling, r.max_abs_error) for r in rows] == [
        ("a", "b", "exact", 0.0), ("a", "b", "paper-fd", 1.0)]


def test_compare_command_writes_a_report(tmp_path, capsys):
    from dynval.cli import main

    spec = tmp_path / "reach.json"
    from dynval.robots import load_robot

    spec.write_text(json.dumps(quintic_spec(load_robot("ur5"), seed=9)))
    out = tmp_path / "report"
    assert main(["compare", "ur5", "--trajectory", str(spec), "--out", str(out), "--load", "tool0:0,0,-50",
                 "--no-figures"]) == 0
    printed = capsys.readouterr().out
    assert "rnea vs lagrange (tau)" in printed
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["rows"] and {r["reference"] for r in doc["rows"]} == {"lagrange"}
    assert all(r["verdict"] == "pass" for r in doc["rows"])
    header = (out / "series.csv").read_text().splitlines()[0]
    assert header == "k,t,quantity,unit,source,variant,sampling,coordinates,value"
    # same inputs, same bytes (computed again from scratch, derived code included)
    from dynval.validate import compare_engines as crosscheck
    from dynval.references import lagrange
    from dynval.report.files import dumps_json, metrics_document, series_csv

    lagrange.clear_memory_cache()
    again = crosscheck("ur5", str(spec), load="tool0:0,0,-50")
    assert series_csv(again.series) == (out / "series.csv").read_text()
    assert dumps_json(metrics_document(again)) == (out / "metrics.json").read_text()
    # bad input: one line, exit 2
    assert main(["compare", "no-such-robot", "--trajectory", str(spec), "--out", str(tmp_path / "x")]) == 2
    assert main(["compare", "ur5", "--trajectory", str(spec), "--out", str(tmp_path / "y"),
                 "--sampling", "nope"]) == 2


# ---------------------------------------------------------------------------------------------- cache

def test_disk_cache_cold_warm_corrupt(tmp_path, monkeypatch):
    from dynval.references import lagrange

    monkeypatch.setenv("DYNVAL_CACHE", str(tmp_path / "cache" / "nested"))
    from dynval.robots import resolve_robot

    data = resolve_robot("paper-2r")[0].read_bytes()  # the smallest arm: six derivations in this test
    lagrange.clear_memory_cache()
    try:
        cold = lagrange.load_model(data)
        assert cold.cache == "generated (written)" and cold.generation_s > 0
        folder = tmp_path / "cache" / "nested"
        # the source and its compiled code (the URDF's reading may be there too), no temporary file left behind
        names = sorted((f.suffix, f.name) for f in folder.iterdir() if not f.name.startswith("urdf-reading-"))
        assert len(names) == 2 and names[1][1] == f"lagrange-{cold.key[:32]}.py", names
        assert re.fullmatch(r"lagrange-[0-9a-f]{32}\.code", names[0][1]), names
        files = [folder / names[1][1]]
        lagrange.clear_memory_cache()
        warm = lagrange.load_model(data)
        assert warm.cache == "disk" and warm.generation_s == 0.0
        assert lagrange.load_model(data).cache == "memory"

        rng = np.random.default_rng(1)
        c, s = np.cos(th := rng.uniform(-3, 3, (4, 2))), np.sin(th)
        x = np.zeros((4, 2))
        qd = rng.normal(size=(4, 2))
        ref = cold.dynamics(c, s, x, qd, [0, 0, -9.81])

        for damage in ("truncate", "edit", "garbage"):
            text = files[0].read_text()
            if damage == "truncate":
                files[0].write_text(text[: len(text) // 2])
            elif damage == "edit":  # one digit changed in the code: the checksum no longer matches
                head, body = text.split("\n", 1)
                i = next(i for i, ch in enumerate(body) if ch in "123456789")
                files[0].write_text(head + "\n" + body[:i] + str(int(body[i]) % 9 + 1) + body[i + 1:])
            else:
                files[0].write_bytes(b"\x00\xff not python")
            lagrange.clear_memory_cache()
            with pytest.warns(CacheWarning, match="not executed, derived again"):
                again = lagrange.load_model(data)
            assert again.cache.startswith("regenerated (entry refused: ") and again.cache.endswith("; written)")
            assert "not signed with this user's key" in again.cache
            for got, want in zip(again.dynamics(c, s, x, qd, [0, 0, -9.81]), ref):
                np.testing.assert_array_equal(got, want)
        lagrange.clear_memory_cache()
        assert lagrange.load_model(data).cache == "disk"  # the rebuilt entry is sound

        # a different URDF (one digit) is a different entry
        lagrange.clear_memory_cache()
        other = lagrange.load_model(data.replace(b'mass value="18"', b'mass value="18.5"'))
        assert other.key != cold.key and other.cache == "generated (written)"
    finally:
        lagrange.clear_memory_cache()


def test_unwritable_cache_still_works(tmp_path, monkeypatch):
    from dynval.references import lagrange

    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("DYNVAL_CACHE", str(blocker / "cache"))
    lagrange.clear_memory_cache()
    try:
        from dynval.robots import resolve_robot

        with pytest.warns(CacheWarning, match="lagrange cache: not used: cannot open"):
            model = lagrange.load_model(resolve_robot("paper-2r")[0].read_bytes())
        assert model.cache.startswith("generated (not written")
        M, _, _ = model.dynamics(np.ones((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)), [0, 0, 0])
        assert np.all(np.linalg.eigvalsh(M[0]) > 0)
    finally:
        lagrange.clear_memory_cache()


# --------------------------------------------------------------------------------------------- errors

PLANAR = """<?xml version="1.0"?>
<robot name="bad"><link name="a"/><link name="b"><inertial><mass value="1"/>
<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
<joint name="p" type="{kind}"><parent link="a"/><child link="b"/><axis xyz="{axis}"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.parametrize("kind,axis,words", [("planar", "0 0 1", "'planar'"), ("floating", "0 0 1", "'floating'"),
                                              ("revolute", "0 0 0", "zero axis")])
def test_unsupported_urdf_is_a_named_error(kind, axis, words):
    from dynval.errors import ModelError
    from dynval.references.lagrange import parse_urdf

    with pytest.raises(ModelError, match=words):
        parse_urdf(PLANAR.format(kind=kind, axis=axis).encode(), label="bad.urdf")


def test_changed_file_and_unknown_load_frame_are_refused(tmp_path):
    from dynval.errors import ModelError
    from dynval.references import lagrange
    from dynval.robots import load_robot
    from dynval.settings import Load, Settings

    robot = load_robot(SPATIAL)
    assert robot.urdf == SPATIAL.read_bytes()  # a loaded robot holds the bytes Pinocchio read
    moved = dataclasses.replace(robot, path=tmp_path / "x.urdf", sha256=robot.sha256, urdf=b"")  # a file only
    (tmp_path / "x.urdf").write_bytes(SPATIAL.read_bytes() + b"\n")
    with pytest.raises(ModelError, match="changed since"):
        lagrange.bind(moved)
    from dynval.errors import SettingsError

    q, v, a = random_states(robot.model, 2, seed=0)
    with pytest.raises(SettingsError, match="no frame 'nowhere'"):
        lagrange.inverse_dynamics(robot, q, v, a, settings=Settings(load=Load("nowhere", (1.0, 0.0, 0.0))))


def test_compare_says_when_mujoco_is_missing(monkeypatch):
    from dynval.validate import compare_engines as crosscheck
    from dynval.references import mujoco

    monkeypatch.setattr(mujoco, "available", lambda: False)
    study = crosscheck(SPATIAL, {"kind": "quintic", "name": "short", "duration": 1.0, "samples": 5,
                                 "start": {"j1": 0.0, "j2": 0.1, "j3": 0.0}, "goal": {"j1": 0.5, "j2": -0.3, "j3": 0.1}})
    assert "not installed" in study.notes["mujoco"]
    assert "mujoco" not in {r.source for r in study.rows}
    from dynval.errors import NotApplicableError

    with pytest.raises(NotApplicableError, match="not installed"):
        mujoco.engine(study.robot)
