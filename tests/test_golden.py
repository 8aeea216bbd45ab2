"""Refactors and speed-ups keep every number: the paper presets and the ur5/panda studies give the bytes
of their golden copies (tests/golden/files, made by tests/golden/cases.py before the change).

Regenerate a golden copy only when a number is meant to change, and say which and why in the commit.
"""

from __future__ import annotations

import difflib
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "golden"))
from cases import CASES, comparable, read_golden, run_case  # noqa: E402


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every case run once, two at a time (each is its own process): name -> (exit code, output folder)."""
    root = tmp_path_factory.mktemp("golden")
    with ThreadPoolExecutor(max_workers=2) as pool:
        codes = dict(zip(CASES, pool.map(lambda name: run_case(name, root / name), CASES)))
    return {name: (codes[name], root / name) for name in CASES}


def _first_difference(want: bytes, got: bytes) -> str:
    diff = difflib.unified_diff(want.decode().splitlines(), got.decode().splitlines(), "golden", "now",
                                lineterm="", n=1)
    return "\n".join(list(diff)[:12])


@pytest.mark.parametrize("name", list(CASES))
def test_report_numbers_keep_their_bytes(runs, name):
    (code, err), folder = runs[name]
    assert code in (0, 3), f"{name}: dynval exited {code}: {err}"
    got = comparable(folder)
    for file, data in got.items():
        want = read_golden(name, file)
        assert data == want, f"{name}/{file} differs from its golden copy:\n{_first_difference(want, data)}"
