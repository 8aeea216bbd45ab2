"""The optional third engine: MuJoCo on the same URDF (``pip install -e ".[mujoco]"``).

MuJoCo is checked against Pinocchio (so that neither the Lagrangian nor dynval's own code is on the
other side), then inside ``dynval compare`` against the Lagrangian. The import quirks it needs
(damping, limits, mimic equality, fixed links, inertia frames) are each exercised by a case where
getting them wrong would change the numbers.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="the optional extra mujoco is not installed "
                                              "(pip install -e \".[mujoco]\")")

from test_lagrange import IDS, M_RTOL, ROBOTS, TAU_RTOL, pinocchio_side, quintic_spec, random_states, rel  # noqa: E402


@pytest.fixture(scope="module", params=list(zip(ROBOTS, IDS)), ids=IDS)
def arm(request):
    from dynval.robots import load_robot

    (name, model, frame), _ = request.param
    return load_robot(name, model=model or "literal"), frame


def test_mujoco_agrees_with_pinocchio(arm):
    from dynval.references import mujoco as reference
    from dynval.settings import Load, Settings

    robot, frame = arm
    q, v, a = random_states(robot.model, 25, seed=21)
    settings = Settings(gravity=(-1.1, 0.4, -9.81), load=Load(frame, (-20.0, 15.0, 30.0)))
    out = reference.evaluate(robot, q, v, a, settings=settings)
    tau, M, h = pinocchio_side(robot, q, v, a, settings)
    assert rel(out["tau"], tau) <= TAU_RTOL
    assert rel(out["M"], M) <= M_RTOL
    assert rel(out["h"], h) <= TAU_RTOL
    assert rel(out["T"], 0.5 * np.einsum("ni,nij,nj->n", v, M, v)) <= M_RTOL


def test_quirks_damping_mimic_limits():
    """Panda declares joint damping and a mimic finger; left in, MuJoCo would add -d*qd and a coupling."""
    from dynval.references import mujoco as reference
    from dynval.robots import load_robot
    from dynval.settings import Settings

    robot = load_robot("panda")
    root = ET.fromstring(Path(robot.path).read_bytes())
    damping = [float(d.get("damping")) for d in root.iter("dynamics") if d.get("damping")]
    assert max(damping) > 0 and any(j.find("mimic") is not None for j in root.iter("joint"))
    text, _ = reference.prepared_urdf(Path(robot.path).read_bytes())
    raw = mujoco.MjModel.from_xml_string(text)
    assert np.max(raw.dof_damping) > 0 and raw.neq >= 1  # what MuJoCo's importer makes of them
    eng = reference.engine(robot)
    assert np.all(eng.model.dof_damping == 0) and eng.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    # states far outside the joint limits, moving fast: no limit force, no damping, no mimic coupling
    q, v, a = random_states(robot.model, 10, seed=5)
    q[:, 3] = 2.5  # panda_joint4 is limited to [-3.07, -0.07]
    q[:, 7] = 0.2  # a finger at 0.2 m, limited to [0, 0.04]
    v *= 5.0
    settings = Settings(gravity=(0.0, 0.0, -9.81))
    out = reference.evaluate(robot, q, v, a, settings=settings)
    tau, _, _ = pinocchio_side(robot, q, v, a, settings)
    assert rel(out["tau"], tau) <= TAU_RTOL


def test_fixed_links_stay_bodies():
    """fusestatic off: UR5's tool0 (behind fixed joints) is a body whose origin carries the load."""
    from dynval.references import mujoco as reference
    from dynval.robots import load_robot

    eng = reference.engine(load_robot("ur5"))
    names = {eng.model.body(i).name for i in range(eng.model.nbody)}
    assert {"tool0", "ee_link"} <= names
    assert eng.body("ee_fixed_joint") == eng.body("ee_link")


def test_compare_with_mujoco_passes(tmp_path):
    from dynval.validate import compare_engines as crosscheck
    from dynval.robots import load_robot

    robot = load_robot(Path(__file__).resolve().parent / "data" / "spatial_3joint.urdf")
    study = crosscheck(robot, quintic_spec(robot, seed=4), load="tool:3,4,-5", mujoco=True)
    pairs = {(r.source, r.reference) for r in study.rows}
    assert ("mujoco", "lagrange") in pairs
    assert all(r.verdict == "pass" for r in study.rows)
    mj = {a["quantities"]: a["max_rel_error"] for a in study.meta.agreement if a["source"] == "mujoco"}
    assert set(mj) == {"tau", "M", "h", "T"} and max(mj.values()) <= TAU_RTOL


def test_paper_study_gains_mujoco_rows():
    from dynval.paper.study import paper_study

    study = paper_study(methods=["kinetostatics"], references=["rnea", "lagrange", "mujoco"])
    rows = [r for r in study.rows if r.source == "mujoco" and r.reference == "lagrange"]
    assert {(r.quantity, r.coordinates) for r in rows} >= {("M1", "absolute"), ("M2", "relative"), ("T", "absolute")}
    assert all((r.verdict_where_defined or r.verdict) == "pass" for r in rows)
    assert any(r.source == "kinetostatics" and r.reference == "mujoco" for r in study.rows)


def test_mujoco_warnings_are_dynval_warnings_and_leave_no_log(tmp_path, monkeypatch, capfd):
    """A joint with equal lower and upper limits: MuJoCo's compiler warns. Its default handler printed the
    warning on stdout and appended it to MUJOCO_LOG.TXT in the working folder (a file dynval never said it
    writes); it is now one EngineWarning with MuJoCo's own words, and MuJoCo's handler is put back."""
    from dynval.errors import EngineWarning
    from dynval.references import mujoco as reference
    from dynval.robots import load_robot
    from dynval.settings import Settings

    text = (Path(__file__).resolve().parents[1] / "src" / "dynval" / "urdf" / "paper_2r_literal.urdf").read_text()
    limit = '<limit lower="-3.141592653589793" upper="3.141592653589793"'
    assert limit in text
    path = tmp_path / "equal_limits.urdf"
    path.write_text(text.replace(limit, '<limit lower="0.5" upper="0.5"', 1))
    monkeypatch.chdir(tmp_path)
    robot = load_robot(path)
    q, v, a = random_states(robot.model, 3, seed=2)
    capfd.readouterr()
    with pytest.warns(EngineWarning, match=r"mujoco: equal_limits\.urdf: joint 'joint_A' has equal lower and "
                                           r"upper limits, limit ignored") as heard:
        out = reference.evaluate(robot, q, v, a, settings=Settings(gravity=(0.0, -9.81, 0.0)))
    assert len([w for w in heard if issubclass(w.category, EngineWarning)]) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["equal_limits.urdf"]  # no MUJOCO_LOG.TXT
    assert "WARNING" not in capfd.readouterr().out
    assert mujoco.get_mju_user_warning() is None  # MuJoCo's default handler again
    tau, _, _ = pinocchio_side(robot, q, v, a, Settings(gravity=(0.0, -9.81, 0.0)))
    assert rel(out["tau"], tau) <= TAU_RTOL  # the limit is ignored by both (constraints are off)
