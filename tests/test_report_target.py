"""What ``--force`` may replace (dynval.report.files): only a tree dynval wrote, checked whole before any
work; a report is recognised by a bounded look at its marker, never by parsing what is there."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from dynval.errors import OutputError
from dynval.report.files import check_target, foreign_entries, is_report_folder

SPEC = ("kind: quintic\nname: q\nduration: 1.0\nsamples: 11\n"
        "start: {joint_A: 0.1, joint_B: 0.5}\ngoal: {joint_A: 0.6, joint_B: 1.0}\n")


@pytest.fixture(scope="module")
def drawn_report(tmp_path_factory) -> Path:
    """A real report with figures (method 1's three error plots), drawn once in this process."""
    from dynval.report import write_report
    from dynval.validate import validate

    root = tmp_path_factory.mktemp("drawn")
    (root / "q.yaml").write_text(SPEC, encoding="utf-8")
    study = validate("paper-2r", str(root / "q.yaml"), methods=["method1"], references=["rnea", "crba"])
    out = write_report(study, root / "report", figures="all", workers=1)  # the error plots: default draws none here
    assert sorted(p.name for p in (out / "figures").iterdir())  # figures were drawn
    return out


def snapshot(root: Path) -> dict[str, bytes | None]:
    return {p.relative_to(root).as_posix(): (p.read_bytes() if p.is_file() and not p.is_symlink() else None)
            for p in sorted(root.rglob("*"))}


def test_dynval_s_own_tree_is_replaced_and_a_user_file_anywhere_in_it_is_not(drawn_report, tmp_path):
    from dynval.cli import main

    out = tmp_path / "report"
    shutil.copytree(drawn_report, out)
    assert foreign_entries(out) == []
    check_target(out, force=True)  # dynval's own figures are dynval's
    figures = sorted((out / "figures").iterdir())

    # a user's file in figures/, a picture the pages do not show, a link, a subfolder: each named, kept
    plants = {"figures/thesis-notes.txt": lambda p: p.write_text("my notes"),
              "figures/my-plot.png": lambda p: p.write_bytes(figures[0].read_bytes()),
              "figures/" + figures[0].name: lambda p: (p.unlink(), p.symlink_to(tmp_path / "thesis.png")),
              "figures/drafts": lambda p: p.mkdir(),
              "series.csv": lambda p: (p.unlink(), p.mkdir())}
    (tmp_path / "thesis.png").write_bytes(b"mine")
    for name, plant in plants.items():
        case = tmp_path / f"case-{len(list(tmp_path.iterdir()))}"
        shutil.copytree(drawn_report, case)
        plant(case / name)
        before = snapshot(case)
        assert foreign_entries(case) == [name]
        with pytest.raises(OutputError, match=f"{name!r}, which dynval did not write.*nothing was deleted"):
            check_target(case, force=True)
        code = main(["validate", "paper-2r", "--trajectory", "paper-path", "--references", "rnea",
                     "--methods", "method1", "--no-figures", "--force", "--out", str(case)])
        assert code == 2 and snapshot(case) == before
    assert (tmp_path / "thesis.png").read_bytes() == b"mine"


def test_a_report_is_recognised_without_reading_it(tmp_path):
    deep = tmp_path / "deep"
    deep.mkdir()
    (deep / "metrics.json").write_text("[" * 200_000 + "]" * 200_000)  # json.loads: RecursionError
    assert not is_report_folder(deep)
    marked = tmp_path / "marked"
    marked.mkdir()
    (marked / "metrics.json").write_text('{\n  "schema": "dynval.metrics/1", "x": ' + "[" * 200_000 + "]" * 200_000
                                         + "}")
    assert is_report_folder(marked)  # the marker is dynval's; what follows is not parsed
    check_target(marked, force=True)
    sparse = tmp_path / "sparse"
    sparse.mkdir()
    with open(sparse / "metrics.json", "wb") as fh:
        fh.write(b'{\n  "schema": "dynval.metrics/1",')
        fh.truncate(20 * 1024**3)  # 20 GB on paper, nothing on disk
    assert not is_report_folder(sparse)
    with pytest.raises(OutputError, match="is not a dynval report"):
        check_target(sparse, force=True)
    fifo = tmp_path / "fifo"
    fifo.mkdir()
    os.mkfifo(fifo / "metrics.json")
    assert not is_report_folder(fifo)  # not opened for reading until a writer comes


def test_the_current_folder_is_refused_before_any_work(drawn_report, tmp_path, monkeypatch, capsys):
    """``--out .`` inside a report, or ``newsub/..``: refused at once (nothing computed, nothing created)."""
    from dynval.cli import main

    report = tmp_path / "report"
    shutil.copytree(drawn_report, report)
    before = snapshot(tmp_path)
    monkeypatch.chdir(report)
    for out in (".", "newsub/..", "figures/.."):
        assert main(["paper", "--out", out, "--force", "--methods", "kinetostatics", "--references", "rnea"]) == 2
        err = capsys.readouterr().err
        assert err.splitlines() == [f"dynval: error: output {out} is the current folder or holds it: a report "
                                    "folder is replaced whole; give a path to a folder outside the current one"]
    monkeypatch.chdir(report / "figures")
    assert main(["paper", "--out", "..", "--force", "--methods", "kinetostatics", "--references", "rnea"]) == 2
    assert "is the current folder or holds it" in capsys.readouterr().err
    assert snapshot(tmp_path) == before  # no newsub, no temporary folder
