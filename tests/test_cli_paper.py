"""`dynval paper` from the command line: outputs, and one-line errors with exit code 2 on bad input."""

import json
import subprocess
import sys

import pytest

from dynval.cli import main


def run_cli(*args, cwd=None):
    proc = subprocess.run([sys.executable, "-m", "dynval", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def test_paper_command_writes_the_report(tmp_path):
    code, out, err = run_cli("paper", "--out", str(tmp_path / "report"), "--methods", "kinetostatics",
                             "--references", "rnea", "--no-figures")
    assert code == 0, err
    for name in ("metrics.json", "series.csv", "report.md"):
        assert (tmp_path / "report" / name).is_file()
    assert "report" in out


@pytest.mark.parametrize("args, words", [
    (["--model", "steel"], "unknown model"),
    (["--cg", "2"], "cg must be 0 or 1"),
    (["--rt", "lots"], "--rt must be a number"),
    (["--urdf", "no/such/file.urdf"], "no/such/file.urdf"),
    (["--methods", "method9"], "unknown method"),
])
def test_bad_options_give_one_line_and_exit_2(tmp_path, args, words):
    code, out, err = run_cli("paper", "--out", str(tmp_path / "r"), "--no-figures", *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], err
    assert "Traceback" not in err
    assert not (tmp_path / "r").exists()


def test_unparsable_urdf(tmp_path):
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    code, _, err = run_cli("paper", "--out", str(tmp_path / "r"), "--no-figures", "--urdf", str(bad))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "broken.urdf" in err


def test_output_that_is_a_file_or_a_foreign_folder_is_not_touched(tmp_path):
    target = tmp_path / "file.txt"
    target.write_text("keep me")
    code, _, err = run_cli("paper", "--out", str(target))
    assert code == 2 and "not a folder" in err and target.read_text() == "keep me"
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("precious")
    code, _, err = run_cli("paper", "--out", str(folder))
    assert code == 2 and "not a dynval report" in err
    assert [p.name for p in folder.iterdir()] == ["notes.txt"]


def test_existing_report_needs_force(tmp_path, capsys):
    out = str(tmp_path / "r")
    assert main(["paper", "--out", out, "--methods", "kinetostatics", "--references", "rnea", "--no-figures"]) == 0
    before = (tmp_path / "r" / "metrics.json").read_bytes()
    assert main(["paper", "--out", out, "--cg", "0", "--methods", "kinetostatics", "--references", "rnea",
                 "--no-figures"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "r" / "metrics.json").read_bytes() == before
    assert main(["paper", "--out", out, "--cg", "0", "--force", "--methods", "kinetostatics",
                 "--references", "rnea", "--no-figures"]) == 0
    assert json.loads((tmp_path / "r" / "metrics.json").read_text())["settings"]["cg"] == 0
