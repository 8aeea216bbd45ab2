"""Report folders: interrupted runs leave the previous report intact and no temporary folder; foreign
folders and files are never overwritten; signals cannot split the final renames."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dynval.errors import OutputError
from dynval.report.files import PAUSE_ENV, _signals_held, check_target, write_folder_atomically, write_text

QUICK = ["--methods", "kinetostatics", "--references", "rnea"]


@pytest.fixture(scope="module")
def previous_report(tmp_path_factory):
    from dynval.cli import main

    out = tmp_path_factory.mktemp("previous") / "report"
    assert main(["paper", "--out", str(out), *QUICK, "--no-figures"]) == 0
    return out


def snapshot(root: Path) -> dict[str, bytes | None]:
    return {p.relative_to(root).as_posix(): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


def start_slow_run(parent: Path, *extra: str) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if not k.startswith("DYNVAL_")}
    env[PAUSE_ENV] = "8"  # seconds after each report file: the signal lands between files
    return subprocess.Popen([sys.executable, "-m", "dynval", "paper", "--out", "report", "--cg", "0", *QUICK,
                             "--no-figures", *extra],
                            cwd=parent, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_half_written(parent: Path, proc: subprocess.Popen) -> list[str]:
    """Wait until the temporary sibling holds its first file; return what it holds then."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        temps = [p for p in parent.iterdir() if p.name.startswith(".report.tmp-")]
        if temps and (temps[0] / "metrics.json").is_file():
            return sorted(p.name for p in temps[0].iterdir())
        time.sleep(0.02)
    proc.kill()
    raise AssertionError("the run never started writing")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_mid_write_keeps_the_previous_report(tmp_path, previous_report, signum):
    shutil.copytree(previous_report, tmp_path / "report")
    before = snapshot(tmp_path)
    proc = start_slow_run(tmp_path, "--force")
    inside = wait_for_half_written(tmp_path, proc)
    assert inside == ["metrics.json"], "the signal is sent while the report is half-written"
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.splitlines() == ["dynval: interrupted (a report folder is never left half-written)"]
    assert snapshot(tmp_path) == before  # the old report byte for byte, and no .report.tmp-* / .old-*


def test_an_interrupted_first_run_leaves_nothing(tmp_path):
    proc = start_slow_run(tmp_path)
    wait_for_half_written(tmp_path, proc)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_to_the_process_group_while_figures_are_drawn(tmp_path, previous_report):
    """As a terminal's Ctrl-C does: SIGINT to the whole process group (drawing workers included)."""
    shutil.copytree(previous_report, tmp_path / "report")
    before = snapshot(tmp_path)
    env = {k: v for k, v in os.environ.items() if not k.startswith("DYNVAL_")}
    proc = subprocess.Popen([sys.executable, "-m", "dynval", "paper", "--out", "report", "--force", "--cg", "0",
                             *QUICK], cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".report.tmp-*/figures/*")):
        if proc.poll() is not None:
            pytest.skip("this report was written before any figure could be seen")
        assert time.monotonic() < deadline
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.splitlines() == ["dynval: interrupted (a report folder is never left half-written)"]
    assert snapshot(tmp_path) == before


def test_the_pause_hook_ignores_values_out_of_range(tmp_path, monkeypatch):
    for value in ("1000", "-1", "nan", "soon"):
        monkeypatch.setenv(PAUSE_ENV, value)
        start = time.monotonic()
        write_text(tmp_path / "x.txt", "a\nb\n")
        assert time.monotonic() - start < 1.0
    assert (tmp_path / "x.txt").read_bytes() == b"a\nb\n"


def test_signals_are_held_during_the_swap_and_delivered_after():
    """Also with another thread alive (the kernel may hand the signal to it)."""
    import threading

    other = threading.Thread(target=time.sleep, args=(0.5,))
    other.start()
    events = []
    with pytest.raises(KeyboardInterrupt):
        with _signals_held():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            events.append("block finished")  # not interrupted inside
    assert events == ["block finished"]
    other.join()


def test_a_failing_fill_leaves_the_previous_report_and_no_temp(tmp_path, previous_report):
    out = tmp_path / "report"
    shutil.copytree(previous_report, out)
    before = snapshot(tmp_path)

    def fill(tmp: Path) -> None:
        (tmp / "metrics.json").write_text("{}")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        write_folder_atomically(out, fill, force=True)
    assert snapshot(tmp_path) == before


def test_a_folder_that_appears_while_computing_is_not_replaced(tmp_path):
    out = tmp_path / "report"

    def fill(tmp: Path) -> None:  # someone else creates the target meanwhile
        out.mkdir()
        (out / "notes.txt").write_text("mine")
        (tmp / "metrics.json").write_text("{}")

    with pytest.raises(OutputError, match="not a dynval report"):
        write_folder_atomically(out, fill, force=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


def test_a_report_with_foreign_files_is_not_replaced_even_with_force(tmp_path, previous_report):
    out = tmp_path / "report"
    shutil.copytree(previous_report, out)
    (out / "my-notes.md").write_text("keep")
    with pytest.raises(OutputError, match="'my-notes.md', which dynval did not write"):
        check_target(out, force=True)


def test_symlinks_and_roots_are_refused(tmp_path, previous_report):
    shutil.copytree(previous_report, tmp_path / "real")
    (tmp_path / "link").symlink_to(tmp_path / "real")
    with pytest.raises(OutputError, match="symbolic link"):
        check_target(tmp_path / "link", force=True)
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    with pytest.raises(OutputError, match="symbolic link"):
        check_target(tmp_path / "dangling", force=True)
    with pytest.raises(OutputError, match="names no folder"):
        check_target(Path("/"), force=True)


def test_a_parent_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="is not a folder"):
        check_target(tmp_path / "file" / "report", force=False)
