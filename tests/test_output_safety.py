"""Report folders: interrupted runs leave the previous report intact and no temporary folder; foreign
folders and files are never overwritten; signals cannot split the final renames."""

from __future__ import annotations

import json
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


def dead_pids(count: int) -> list[int]:
    """PIDs of processes that have exited and been reaped (so no process has them, barring reuse)."""
    procs = [subprocess.Popen([sys.executable, "-c", "pass"]) for _ in range(count)]
    for proc in procs:
        proc.wait()
    return [proc.pid for proc in procs]


def test_a_killed_writer_leaves_a_folder_that_the_next_write_removes(tmp_path, previous_report):
    """kill -9 mid-write: nothing can clean up then, so the previous report stays (byte for byte) next to
    the killed writer's .report.tmp-PID; the next write removes that folder and writes the same bytes a
    clean run writes."""
    from dynval.cli import main

    shutil.copytree(previous_report, tmp_path / "report")
    before = snapshot(tmp_path / "report")
    proc = start_slow_run(tmp_path, "--force")
    wait_for_half_written(tmp_path, proc)
    proc.kill()  # SIGKILL: no handler runs
    proc.communicate(timeout=60)
    stale = tmp_path / f".report.tmp-{proc.pid}"
    assert sorted(p.name for p in tmp_path.iterdir()) == [stale.name, "report"]
    assert snapshot(tmp_path / "report") == before

    args = ["paper", "--cg", "0", *QUICK, "--no-figures", "--force"]
    assert main([*args, "--out", str(tmp_path / "report")]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    clean = tmp_path.parent / f"{tmp_path.name}-clean"
    assert main([*args, "--out", str(clean / "report")]) == 0
    assert snapshot(tmp_path / "report") == snapshot(clean / "report")


def test_only_stale_folders_of_this_target_are_removed(tmp_path):
    """Removed: our pattern, this target, a PID no process has, a real folder holding only report entries.
    Kept: a live process's folder, foreign content, a link (and what it points to), a file, another
    target's folder, names that only look alike."""
    dead = dead_pids(6)
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        def folder(name: str, *files: str) -> Path:
            path = tmp_path / name
            path.mkdir()
            for f in files:
                (path / f).write_text("x")
            return path

        removed = [folder(f".report.tmp-{dead[0]}", "metrics.json", "series.csv"),
                   folder(f".report.tmp-{dead[1]}")]
        (removed[0] / "figures").mkdir()
        elsewhere = folder("elsewhere", "metrics.json")
        kept = [folder(f".report.tmp-{live.pid}", "metrics.json"),
                folder(f".report.tmp-{dead[2]}", "metrics.json", "notes.txt"),
                folder(f".other.tmp-{dead[3]}", "metrics.json"),
                folder(f"report.tmp-{dead[3]}", "metrics.json"),
                folder(f".report.tmp-{dead[3]}x", "metrics.json"),
                folder(".report.tmp-0", "metrics.json"),
                folder(".report.tmp-00123", "metrics.json"),
                folder(f".report.bak-{dead[3]}", "metrics.json")]
        link = tmp_path / f".report.tmp-{dead[4]}"
        link.symlink_to(elsewhere, target_is_directory=True)
        file = tmp_path / f".report.old-{dead[5]}"
        file.write_text("not a folder")
        kept += [link, file]
        before = {p: snapshot(p) if p.is_dir() and not p.is_symlink() else p.read_text()
                  for p in kept if not p.is_symlink()}

        def fill(tmp: Path) -> None:
            (tmp / "metrics.json").write_text('{"schema": "dynval.metrics/1"}')

        write_folder_atomically(tmp_path / "report", fill)
        assert not any(p.exists() for p in removed)
        assert all(p.exists() or p.is_symlink() for p in kept)
        assert {p: snapshot(p) if p.is_dir() else p.read_text() for p in before} == before
        assert link.is_symlink() and snapshot(elsewhere) == {"metrics.json": b"x"}
        assert (tmp_path / "report" / "metrics.json").is_file()
    finally:
        live.kill()
        live.wait()


def test_a_writer_killed_between_its_renames_gets_the_previous_report_back(tmp_path, previous_report):
    """Killed after setting the previous report aside as .report.old-PID and before renaming the new one
    in: the next write puts the previous report back first, so without --force it is refused as usual
    and nothing is lost; with --force it is replaced and the stale folders go."""
    from dynval.cli import main

    pid_old, pid_tmp = dead_pids(2)
    shutil.copytree(previous_report, tmp_path / f".report.old-{pid_old}")
    shutil.copytree(previous_report, tmp_path / f".report.tmp-{pid_tmp}")  # its finished new report
    before = snapshot(previous_report)
    args = ["paper", "--cg", "0", *QUICK, "--no-figures", "--out", str(tmp_path / "report")]
    assert main(args) == 2  # "holds a report already: use --force"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert snapshot(tmp_path / "report") == before
    assert main([*args, "--force"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert json.loads((tmp_path / "report" / "metrics.json").read_text())["settings"]["cg"] == 0


def test_a_stale_old_folder_is_removed_once_the_target_exists(tmp_path, previous_report):
    """Killed while removing the replaced report (after both renames): the target is the new report; the
    leftover .report.old-PID is removed by the next write and the target replaced only as asked."""
    (pid,) = dead_pids(1)
    shutil.copytree(previous_report, tmp_path / "report")
    shutil.copytree(previous_report, tmp_path / f".report.old-{pid}")
    (tmp_path / f".report.old-{pid}" / "series.csv").unlink()  # half removed
    before = snapshot(tmp_path / "report")
    with pytest.raises(OutputError, match="use --force"):
        write_folder_atomically(tmp_path / "report", lambda tmp: None)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert snapshot(tmp_path / "report") == before
