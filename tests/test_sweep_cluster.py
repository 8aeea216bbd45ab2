"""A sweep whose Dask scheduler dies, and a Ctrl-C on a local-cluster sweep (real processes on 127.0.0.1).

The test starts its own ``dask scheduler`` and ``dask worker`` processes (loopback only, no dashboard),
runs ``dynval sweep`` against them in a subprocess and kills the scheduler once a few cases are written:
the command must end with one named line and exit code 5, keep the finished cases and write a partial
summary that lists the missing ones; a rerun on a new cluster must then finish the sweep with the same
bytes as an uninterrupted run. The Ctrl-C test sends SIGINT to the whole process group, as a terminal does.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

FVS = [20.0, 30.0, 40.0, 50.0, 60.0]
SPEC = {"name": "cluster-loss", "robots": ["paper-2r"], "trajectories": [{"kind": "paper-path", "vary": {"fv": FVS}}],
        "methods": ["kinetostatics"], "references": ["rnea"], "reports": {"worst": 1}}
#: What an interrupted and resumed sweep must give byte for byte (runs.csv says where and how long: not these).
SAME_BYTES = ("metrics.csv", "metrics.parquet", "cases.csv", "cases.parquet", "summary.md", "summary.html")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def dask_cluster():
    """A ``dask scheduler`` and one ``dask worker`` (one thread) on 127.0.0.1 -> (address, scheduler process)."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    sched = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                              "--port", str(port), "--no-dashboard"], **quiet)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                               "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"], **quiet)
    try:
        from distributed import Client

        with Client(address, timeout="60s") as c:
            c.wait_for_workers(1, timeout=120)
        yield address, sched
    finally:
        for p in (worker, sched):
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)


def _sweep(spec: Path, out: Path, address: str, **env: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "dynval", "sweep", str(spec), "--out", str(out),
                             "--scheduler", address], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, **env})


def _wait_for_results(out: Path, n: int, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + 180
    while len(list(out.glob("cases/*/result.json"))) < n:
        assert proc.poll() is None, proc.communicate()[1].decode()
        assert time.monotonic() < deadline
        time.sleep(0.05)


def test_a_killed_scheduler_gives_a_named_error_a_partial_summary_and_a_rerun_finishes_the_same(tmp_path):
    spec = tmp_path / "sweep.json"
    spec.write_text(json.dumps(SPEC))
    out = tmp_path / "out"
    with dask_cluster() as (address, sched):
        proc = _sweep(spec, out, address, DYNVAL_TEST_WRITE_PAUSE="0.3")
        _wait_for_results(out, 2, proc)
        sched.kill()
        _, err = proc.communicate(timeout=120)
    lines = err.decode().strip().splitlines()
    assert proc.returncode == 5, err.decode()
    assert len(lines) == 1 and lines[0].startswith(f"dynval: error: the Dask scheduler at {address} went away")
    assert "Traceback" not in err.decode()
    kept = {p.parent.name for p in out.glob("cases/*/result.json")}
    assert 2 <= len(kept) < len(FVS)
    import pandas as pd

    cases = pd.read_csv(out / "cases.csv")
    done = set(cases[cases.status == "ok"].case_key)
    assert done <= kept and len(done) >= 2 and set(cases.status) == {"ok", "missing"}
    summary = (out / "summary.md").read_text()
    assert "**Partial**" in summary and "## Missing cases" in summary
    for key in cases[cases.status == "missing"].case_key:
        assert f"`{key}`" in summary.split("## Missing cases")[1]
    assert set(pd.read_csv(out / "metrics.csv").case_key) == done
    # a rerun on a new cluster finishes it, with the bytes of a sweep that was never interrupted
    from dynval.sweep import run_sweep

    whole = tmp_path / "whole"
    with dask_cluster() as (address, _):
        resumed = run_sweep(spec, out, scheduler=address, progress=False)
        run_sweep(spec, whole, scheduler=address, progress=False)
    assert set(resumed.skipped) == {c.id for c in resumed.cases if c.key in done}
    assert not resumed.missing and not resumed.errors
    for name in SAME_BYTES:
        assert (out / name).read_bytes() == (whole / name).read_bytes(), name
    figures = sorted(p.name for p in (whole / "figures").iterdir())
    assert figures and figures == sorted(p.name for p in (out / "figures").iterdir())
    for name in figures:
        assert (out / "figures" / name).read_bytes() == (whole / "figures" / name).read_bytes(), name


def test_ctrl_c_on_a_local_cluster_sweep_is_one_line_and_keeps_what_finished(tmp_path):
    spec = tmp_path / "sweep.json"
    spec.write_text(json.dumps({**SPEC, "reports": {"worst": 0}}))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "dynval", "sweep", str(spec), "--out", str(out), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            env={**os.environ, "DYNVAL_TEST_WRITE_PAUSE": "0.5"})
    try:
        _wait_for_results(out, 2, proc)
        os.killpg(proc.pid, signal.SIGINT)  # the whole process group, as a terminal's Ctrl-C
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    lines = err.decode().strip().splitlines()
    assert proc.returncode == 130, err.decode()
    assert len(lines) == 1 and lines[0].startswith("dynval: interrupted: "), err.decode()
    assert "(rerun the same command to go on)" in lines[0]
    assert (out / "summary.md").read_text().startswith("# dynval sweep: cluster-loss\n\n**Partial**")
