"""The README's "Check your own model" example, run exactly as it is shown (issue 15, point 4).

Its code block must be examples/two_link_model.py, its command is run in a copy of examples/, and the report
lines it quotes must be in the report; the fix it names must make every row pass. The size it quotes is the
missing term's, recomputed here from the textbook model (tests/two_link.py).
"""

from __future__ import annotations

import json
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from dynval.checks.log import ColumnMap
from dynval.cli import build_parser, main
from two_link import L1, LC2, M2

ROOT = Path(__file__).resolve().parents[1]


def _section() -> str:
    text = (ROOT / "README.md").read_text()
    start = text.index("## Check your own model")
    return text[start:text.index("\n## ", start + 5)]


def _blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", _section(), flags=re.S)


def _command(block: str) -> list[list[str]]:
    return [shlex.split(line) for line in block.replace("\\\n", " ").splitlines() if line.strip()]


def test_the_readme_example_runs_as_shown(tmp_path):
    assert _blocks("python")[0] == (ROOT / "examples" / "two_link_model.py").read_text()
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    (words,) = _command(_blocks("bash")[0])
    assert words[0] == "dynval"
    done = subprocess.run([sys.executable, "-m", "dynval", *words[1:]], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    out = tmp_path / words[words.index("--out") + 1]
    report = (out / "report.md").read_text()
    quoted = [line for line in _blocks("text")[0].splitlines() if line.strip()]
    assert len(quoted) == 4
    for line in quoted:
        assert line in report.splitlines(), line
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["command"].startswith("dynval validate examples/two_link.urdf")  # the recorded command reruns it
    # the fix the README names makes every row pass
    model = tmp_path / "examples" / "two_link_model.py"
    text = model.read_text()
    broken = "tau1 = m11 * a[:, 0] + m12 * a[:, 1] - k * v[:, 1]**2 \\"
    assert broken in text and "Add `- k * 2 * v[:, 0] * v[:, 1]` to `tau1`" in _section()
    model.write_text(text.replace(broken, broken[:-1] + "- k * 2 * v[:, 0] * v[:, 1] \\"))
    fixed = [str(tmp_path / w) if w.startswith("examples/") else w for w in words[1:]]
    fixed[fixed.index("--out") + 1] = str(tmp_path / "fixed")
    fixed[fixed.index("--method") + 1] = f"{model}:inverse_dynamics"
    assert main(fixed) == 0
    rows = json.loads((tmp_path / "fixed" / "metrics.json").read_text())["rows"]
    mine = [r for r in rows if r["source"] == "inverse_dynamics"]
    assert mine and all(r["verdict"] == "pass" and r["max_abs_error"] < 1e-12 for r in mine)


def test_the_quoted_error_is_the_missing_term():
    from dynval.robots import load_robot
    from dynval.trajectories.spec import build_trajectory, resolve_trajectory

    robot = load_robot(str(ROOT / "examples" / "two_link.urdf"))
    s = build_trajectory(robot, resolve_trajectory(str(ROOT / "examples" / "two_link_swing.yaml")))["exact"]
    term = np.abs(2 * M2 * L1 * LC2 * np.sin(s.q[:, 1]) * s.v[:, 0] * s.v[:, 1])
    assert f"{term.max():.3g}" == "0.591" and int(np.argmax(term)) == 103
    assert "0.591 N*m in tau1 (joint), k = 103" in _section()


def test_the_other_commands_of_the_section_parse():
    blocks = _blocks("bash")
    assert len(blocks) == 2
    for words in _command(blocks[1]):
        assert words[0] == "dynval"
        args = build_parser().parse_args(words[1:])
        assert args.command in ("check-log", "diff")
        if args.command == "check-log" and args.columns:
            ColumnMap.parse(args.columns)  # the column map as written is one dynval reads
