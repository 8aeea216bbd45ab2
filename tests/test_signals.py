"""Signals while figures are drawn (issue 17, class 6): SIGHUP is handled like SIGTERM (the previous report
kept, nothing left behind), and the drawing processes die with dynval however it dies, SIGKILL included:
no orphan keeps writing."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (read from /proc, Linux)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _interrupt_while_drawing(folder: Path, signum: int):
    """Start a report with figures, send ``signum`` to dynval (not its group) while its drawing processes
    draw; return (exit code, stderr, the drawing processes still running 2 s after dynval ended, the files of
    its temporary folder when dynval ended and 2 s later)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("DYNVAL_")}
    proc = subprocess.Popen([sys.executable, "-m", "dynval", "paper", "--out", "report", "--cg", "0", "--methods",
                             "kinetostatics", "--references", "rnea", "--figures", "all"], cwd=folder, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 180
    while not (list(folder.glob(".report.tmp-*/figures")) and (workers := _children(proc.pid))):
        if proc.poll() is not None:
            pytest.skip("the report was written before its drawing processes could be seen")
        assert time.monotonic() < deadline
        time.sleep(0.01)
    time.sleep(0.5)  # mid-figure
    proc.send_signal(signum)
    proc.wait(timeout=60)  # not communicate(): an orphan holding dynval's stdout would keep it waiting
    then = sorted(p.name for p in folder.glob(".report.tmp-*/figures/*"))
    time.sleep(2.0)
    later = sorted(p.name for p in folder.glob(".report.tmp-*/figures/*"))
    alive = [w for w in workers if _running(w)]
    for w in alive:  # an orphan of a failing run: end it here, then fail
        os.kill(w, signal.SIGKILL)
    err = proc.stderr.read()
    proc.stdout.close()
    proc.stderr.close()
    return proc.returncode, err, alive, then, later


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """Both runs at once (each spends most of its time drawing)."""
    with ThreadPoolExecutor(2) as pool:
        runs = {s: pool.submit(_interrupt_while_drawing, tmp_path_factory.mktemp(s.name), s)
                for s in (signal.SIGHUP, signal.SIGKILL)}
        return {s: f.result() for s, f in runs.items()}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sighup_is_an_interrupt_that_leaves_nothing(interrupted, tmp_path_factory):
    code, err, workers, then, later = interrupted[signal.SIGHUP]
    assert code == 130 and err.splitlines() == ["dynval: interrupted (a report folder is never left half-written)"]
    assert workers == []  # none outlived dynval
    assert then == later == []  # the temporary folder is gone


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_takes_the_drawing_processes_with_it(interrupted):
    code, err, workers, then, later = interrupted[signal.SIGKILL]
    assert code == -signal.SIGKILL
    assert workers == [], "a drawing process outlived dynval"
    assert later == then, "a figure was written after dynval was killed"
