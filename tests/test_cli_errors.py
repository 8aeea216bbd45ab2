"""The CLI's error contract: a DynvalError is one line and exit 2; an unexpected exception is exit 1 with a
short message and a hint, its traceback only with --debug (before or after the subcommand)."""

from __future__ import annotations

import subprocess
import sys

import pytest

# A child that runs dynval's main() with a bug planted in it (the summary printer raises).
PLANTED = """
import sys
import dynval.urdf_checks as checks
def broken(robot):
    raise RuntimeError("planted bug 4417")
checks.summary_lines = broken
from dynval.cli import main
sys.exit(main(sys.argv[1:]))
"""


def run(*args: str, planted: bool = False) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-c", PLANTED, *args] if planted else [sys.executable, "-m", "dynval", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def test_an_unexpected_exception_is_exit_1_with_a_hint_and_no_traceback():
    proc = run("check-urdf", "paper-2r", planted=True)
    assert proc.returncode == 1
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert "internal error: RuntimeError: planted bug 4417" in lines[0]
    assert "bug in dynval" in lines[0] and "--debug" in lines[0] and "report" in lines[0]


@pytest.mark.parametrize("args", [("--debug", "check-urdf", "paper-2r"), ("check-urdf", "paper-2r", "--debug"),
                                  ("--deb", "check-urdf", "paper-2r")], ids=["before", "after", "abbreviated"])
def test_debug_shows_the_traceback_before_or_after_the_subcommand(args):
    proc = run(*args, planted=True)
    assert proc.returncode == 1
    assert proc.stderr.startswith("Traceback (most recent call last):")
    assert 'RuntimeError: planted bug 4417' in proc.stderr and "in broken" in proc.stderr
    assert proc.stderr.splitlines()[-1].startswith("dynval: internal error:")


def test_debug_parses_in_both_places():
    from dynval.cli import build_parser

    parser = build_parser()
    for argv in (["--debug", "check-urdf", "x"], ["check-urdf", "x", "--debug"],
                 ["--debug", "paper", "--out", "o"], ["paper", "--out", "o", "--debug"]):
        assert parser.parse_args(argv).debug is True, argv
    assert parser.parse_args(["check-urdf", "x"]).debug is False


def test_debug_does_not_turn_a_bad_input_into_a_traceback(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'>")
    proc = run("--debug", "check-urdf", str(bad))
    assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1 and "not well-formed XML" in proc.stderr


def test_check_urdf_summarizes_a_robot_from_its_own_file():
    """The summary lists every moving joint of the UR5 file and its total moving mass."""
    import xml.etree.ElementTree as ET

    from dynval.robots import EXAMPLE_ROBOTS, example_robot_data_dir

    proc = run("check-urdf", "ur5")
    assert proc.returncode == 0, proc.stderr
    root = ET.parse(example_robot_data_dir() / EXAMPLE_ROBOTS["ur5"]).getroot()
    movable = [j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"]
    assert len(movable) == 6
    for name in movable:
        assert f"  {name}: " in proc.stdout
    assert f"{len(movable)} joints, nq = 6, nv = 6" in proc.stdout


def test_a_usage_error_is_one_line():
    proc = run("check-urdf")
    assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1 and "robot" in proc.stderr


@pytest.mark.parametrize("where", ["out", "trajectory", "robot", "sweep-out"])
def test_a_name_longer_than_the_file_system_allows_is_one_line(tmp_path, capsys, where):
    """A reviewer's finding: Path.exists()/is_file()/is_symlink() raise OSError (ENAMETOOLONG) on a name over
    255 bytes instead of answering False, so `--out`, `--trajectory`, a robot or a sweep folder named so was
    an internal error (exit 1). Each is now exit 2 with one line naming the argument."""
    from pathlib import Path

    from dynval.cli import main

    long = str(tmp_path / ("a" * 300))
    urdf = str(Path(__file__).resolve().parents[1] / "examples" / "two_link.urdf")
    spec = str(Path(__file__).resolve().parents[1] / "examples" / "two_link_swing.yaml")
    argv = {"out": ["validate", urdf, "--trajectory", spec, "--references", "rnea", "--no-figures", "--out", long],
            "trajectory": ["validate", urdf, "--trajectory", long + ".json", "--out", str(tmp_path / "o")],
            "robot": ["validate", long + ".urdf", "--trajectory", spec, "--out", str(tmp_path / "o")],
            "sweep-out": ["sweep", str(tmp_path / "sweep.json"), "--out", long]}[where]
    (tmp_path / "sweep.json").write_text('{"robots": ["paper-2r"], "trajectories": ["paper-path"]}')
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("dynval: error: ") and "longer than the file system allows" in err[0]
    assert {"out": "output", "trajectory": "trajectory", "robot": "robot", "sweep-out": "sweep folder"}[where] in err[0]
