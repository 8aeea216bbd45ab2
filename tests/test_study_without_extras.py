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


def test_terminal_summary_prints_notes_verbatim(tmp_path, monkeypatch):
    # a note such as 'pip install -e ".[mujoco]"' must not be eaten as rich markup
    import io

    from dynval.paper.study import paper_study
    from dynval.references import mujoco as mujoco_reference
    from dynval.report.terminal import print_summary

    monkeypatch.setattr(mujoco_reference, "available", lambda: False)
    study = paper_study(methods=["kinetostatics"], references=["rnea", "mujoco"])
    out = io.StringIO()
    print_summary(study, tmp_path / "r[1]", file=out)
    text = out.getvalue()
    assert study.notes["mujoco"] in text and '".[mujoco]"' in text
    assert "r[1]" in text
