"""The optional MuJoCo extra missing must give a visible note, never a crash (CI installs only `.[test]`)."""

import sys


def test_paper_study_without_mujoco_notes_it(monkeypatch):
    from dynval.paper.study import paper_study
    from dynval.references import mujoco as mujoco_reference

    monkeypatch.setattr(mujoco_reference, "available", lambda: False)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # any import of it would now raise ImportError
    study = paper_study(methods=["kinetostatics"], references=["rnea", "lagrange", "mujoco"])
    assert "not installed" in study.notes["mujoco"]
    assert not any(r.source == "mujoco" or r.reference == "mujoco" for r in study.rows)
    assert any(r.source == "rnea" and r.reference == "lagrange" and r.verdict == "pass" for r in study.rows)
