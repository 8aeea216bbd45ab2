"""The second bad-input corpus (tests/bad_inputs/round2/, issue 17): every case in a subprocess under
``python -W error``, refused in one named line (exit 2) or, for a valid input, answered (exit 0) with
nothing on stderr but dynval's own warnings; never exit 1, a signal, a hang or a Python warning.

See tests/bad_inputs/round2/manifest.yaml for the format. Cases run at once on a small thread pool.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import secrets
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml

from test_bad_inputs import previous_report  # noqa: F401  (the fixture: a real report, written once)

CORPUS = Path(__file__).parent / "bad_inputs" / "round2"
MANIFEST = yaml.safe_load((CORPUS / "manifest.yaml").read_text(encoding="utf-8"))
for _entry in MANIFEST:
    _entry["_id"] = re.sub(r"\W+", "_", _entry["case"]).strip("_")[:60]
CLASSES = {1, 2, 3, 4, 5, 7, 8}  # 6 (signals) is tests/test_signals.py


def test_the_corpus_is_complete():
    files = sorted(p.name for p in CORPUS.iterdir() if p.name != "manifest.yaml")
    assert sorted(e["file"] for e in MANIFEST if e.get("file")) == files
    assert {e["class"] for e in MANIFEST} == CLASSES, "at least one case per class"
    assert len({e["_id"] for e in MANIFEST}) == len(MANIFEST)
    for entry in MANIFEST:
        assert set(entry) <= {"case", "class", "file", "setup", "env", "cwd", "command", "exit", "words", "timeout", "_id"}
        assert entry.get("setup") is None or entry["setup"] in SETUPS, entry


# --- setups: what git cannot hold or what is too big to keep --------------------------------------------

def _planted_cache(work: Path, places: dict) -> None:
    """A cache entry for the paper 2R arm with the right key and a correct sha256 of its body (the old
    header), whose first line writes a marker: valid-looking in every way but the signature."""
    from dynval.references import lagrange
    from dynval.references.lagrange import cache
    from dynval.robots import resolve_robot

    urdf = resolve_robot("paper-2r")[0].read_bytes()
    key = cache.cache_key(hashlib.sha256(urdf).hexdigest())
    body = f"open({str(places['marker'])!r}, 'w').write('ran')\n" + lagrange.generate_source(
        lagrange.parse_urdf(urdf), key=key)
    folder = Path(places["cache"])
    folder.mkdir(mode=0o700, parents=True)
    digest = hashlib.sha256(body.encode()).hexdigest()
    (folder / cache.entry_name(key)).write_text(f"# dynval-lagrange-cache key={key} body-sha256={digest}\n" + body)


def _fifo_cache(work: Path, places: dict) -> None:
    from dynval.references.lagrange import cache
    from dynval.robots import resolve_robot

    key = cache.cache_key(hashlib.sha256(resolve_robot("paper-2r")[0].read_bytes()).hexdigest())
    folder = Path(places["cache"])
    folder.mkdir(mode=0o700, parents=True)
    os.mkfifo(folder / cache.entry_name(key), 0o600)


def _sparse(path: Path, head: bytes, size: int) -> None:
    with open(path, "wb") as fh:
        fh.write(head)
        fh.truncate(size)  # a hole: nothing more on disk


def _deep_metrics(work: Path, places: dict) -> None:
    (work / "deep").mkdir()
    (work / "deep" / "metrics.json").write_text("[" * 200_000 + "]" * 200_000)


def _fourier(work: Path, places: dict) -> None:
    coefficients = [0.0] * 90_000
    doc = {"kind": "fourier", "name": "many", "duration": 1.0, "samples": 11, "base_frequency": 0.5,
           "offset": {"joint_A": 0.1, "joint_B": 0.5}, "a": {"joint_A": coefficients}, "b": {}}
    (work / "fourier.json").write_text(json.dumps(doc))


def _rows(work: Path, places: dict) -> None:
    (work / "rows.csv").write_text("t,joint_A,joint_B\n" + "".join(f"{k * 0.001!r},0.1,0.5\n" for k in range(5000)))


def _secret_cell(work: Path, places: dict) -> None:
    (work / "cell.csv").write_text(f"t,joint_A,joint_B\n0,0.1,0.5\n0.1,{places['token']},0.5\n0.2,0.1,0.5\n")


def _chains(work: Path, places: dict) -> None:
    """Planar serial chains of 201 and 41 revolute joints (links 0.1 m, 1 kg at mid-link) and a quintic of the
    41-joint one (every joint from 0 to 0.01 rad)."""
    for n in (41, 201):
        parts = ['<robot name="chain"><link name="l0"/>']
        for i in range(1, n + 1):
            parts.append(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
                         '<origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" '
                         'velocity="10"/></joint>')
            parts.append(f'<link name="l{i}"><inertial><origin xyz="0.05 0 0"/><mass value="1"/><inertia ixx="0.01" '
                         'iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>')
        (work / f"chain{n}.urdf").write_text("\n".join(parts + ["</robot>"]))
    joints = [f"j{i}" for i in range(1, 42)]
    (work / "q41.json").write_text(json.dumps({"kind": "quintic", "name": "q", "duration": 1.0, "samples": 5,
                                               "start": dict.fromkeys(joints, 0.0), "goal": dict.fromkeys(joints, 0.01)}))


def _sweep_folder(work: Path) -> Path:
    """A folder marked as a sweep folder (the first bytes of sweep.json, all dynval looks at) and the spec
    beside it as spec.yaml."""
    shutil.copy(CORPUS / "sweep_three_cases.yaml", work / "spec.yaml")
    (work / "sw" / "cases").mkdir(parents=True)
    (work / "sw" / "sweep.json").write_text('{\n "schema": "dynval.sweep/2"\n}\n')
    return work / "sw"


def _sweep_bad_results(work: Path, places: dict) -> None:
    from dynval.sweep import expand, load_sweep

    folder = _sweep_folder(work)
    deep, fifo, sparse = (folder / "cases" / c.key / "result.json" for c in expand(load_sweep(work / "spec.yaml")))
    for path in (deep, fifo, sparse):
        path.parent.mkdir()
    deep.write_text("[" * 200_000 + "]" * 200_000)
    os.mkfifo(fifo)
    _sparse(sparse, b'{"schema": "dynval.sweep-result/1", "rows": [', 20 * 1024**3)


def _sweep_fifo_marker(work: Path, places: dict) -> None:
    folder = _sweep_folder(work)
    (folder / "sweep.json").unlink()
    os.mkfifo(folder / "sweep.json")


SETUPS = {
    "planted-cache": _planted_cache,
    "fifo-cache": _fifo_cache,
    "notes-in-figures": lambda work, places: ((work / "out" / "figures").mkdir(),
                                              (work / "out" / "figures" / "thesis-notes.txt").write_text("mine")),
    "harmonics-90000": _fourier,
    "csv-5000-rows": _rows,
    "fifo-closures": lambda work, places: os.mkfifo(work / "pipe.yaml"),
    "closures-30mb": lambda work, places: _sparse(work / "big.yaml", b"closures:\n", 30 * 1024 * 1024),
    "deep-metrics": _deep_metrics,
    "sparse-metrics": lambda work, places: ((work / "sparse").mkdir(), _sparse(
        work / "sparse" / "metrics.json", b'{\n  "schema": "dynval.metrics/1",\n', 20 * 1024**3)),
    "fifo-trajectory": lambda work, places: os.mkfifo(work / "pipe.csv"),
    "fifo-loop": lambda work, places: os.mkfifo(work / "loop.yaml"),
    "sparse-csv": lambda work, places: _sparse(work / "big.csv", b"t,joint_A,joint_B\n0,0.1,0.5\n", 20 * 1024**3),
    "secret-cell": _secret_cell,
    "chains": _chains,
    "sweep-bad-results": _sweep_bad_results,
    "sweep-fifo-marker": _sweep_fifo_marker,
    "sweep-notes-in-figures": lambda work, places: ((_sweep_folder(work) / "figures").mkdir(),
                                                    (work / "sw" / "figures" / "thesis-notes.txt").write_text("mine")),
}


def _snapshot(root: Path) -> dict[str, bytes | str | None]:
    """Every entry below ``root``: a regular file's bytes (a sparse one by its size), else its kind."""
    out: dict[str, bytes | str | None] = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root).as_posix()
        if p.is_fifo():
            out[rel] = "fifo"
        elif p.is_file():
            out[rel] = p.read_bytes() if p.stat().st_size < 64 * 1024 * 1024 else f"{p.stat().st_size} bytes"
        else:
            out[rel] = None
    return out


def _run(entry: dict, tmp: Path, previous: Path, base_env: dict[str, str]):
    work = tmp / "work"
    work.mkdir()
    token = "SECRET-" + secrets.token_hex(16)
    (work / "secret.txt").write_text(token + "\n", encoding="utf-8")
    shutil.copytree(previous, work / "out")
    places = {"out": "out", "new": "new", "scratch": str(work), "token": token,
              "cache": str(tmp / "cache"), "marker": str(tmp / "marker")}
    if entry.get("file"):
        shutil.copy(CORPUS / entry["file"], work / entry["file"])
        places["file"] = entry["file"]
    if entry.get("setup"):
        SETUPS[entry["setup"]](work, places)
    env = dict(base_env)
    env.update(PYTHONDONTWRITEBYTECODE="1", DYNVAL_CACHE=places["cache"], XDG_CONFIG_HOME=str(tmp / "config"))
    for name, value in (entry.get("env") or {}).items():
        if value is None:
            env.pop(name, None)
        else:
            env[name] = value.format(**places)
    cwd = work / entry.get("cwd", ".")
    before = _snapshot(work)
    args = [a.format(**places) for a in entry["command"].split()]
    proc = subprocess.run([sys.executable, "-W", "error", "-m", "dynval", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=entry.get("timeout", 120), env=env)
    return work, before, token, places, proc


@pytest.fixture(scope="module")
def runs(request, tmp_path_factory, previous_report):
    selected = {item.callspec.params["entry"]["_id"] for item in request.session.items
                if getattr(item, "originalname", "") == "test_round2_case" and hasattr(item, "callspec")}
    # os.environ read here, not in the threads: pytest sets and removes PYTEST_CURRENT_TEST while they run (a
    # thread iterating os.environ then meets a KeyError, seen once in tests/test_bad_inputs.py)
    base_env = {k: v for k, v in os.environ.items() if not k.startswith("DYNVAL_")}
    pool = ThreadPoolExecutor(max_workers=max(2, min(4, os.cpu_count() or 2)))
    futures = {e["_id"]: pool.submit(_run, e, tmp_path_factory.mktemp(e["_id"][:40]), previous_report, base_env)
               for e in MANIFEST if e["_id"] in selected}
    yield futures
    pool.shutdown(wait=True, cancel_futures=True)


@pytest.mark.parametrize("entry", MANIFEST, ids=[e["_id"] for e in MANIFEST])
def test_round2_case(entry, runs):
    work, before, token, places, proc = runs[entry["_id"]].result()
    expected = entry.get("exit", 2)
    assert proc.returncode == expected, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr + proc.stdout and "Warning:" not in proc.stderr, proc.stderr
    assert token not in proc.stdout + proc.stderr
    lines = proc.stderr.splitlines()
    if expected == 2:
        assert len(lines) == 1 and lines[0].startswith("dynval: error: "), proc.stderr
        assert _snapshot(work) == before, "the scratch folder changed"
    else:
        assert all(line.startswith("dynval: warning: ") for line in lines), proc.stderr
    for word in entry["words"]:
        assert word in proc.stderr, f"{word!r} not in {proc.stderr!r}"
    assert not Path(places["marker"]).exists(), "a planted cache entry ran"
    leaked = [name for name, data in _snapshot(work).items()
              if isinstance(data, bytes) and token.encode() in data and name not in ("secret.txt", "cell.csv")]
    assert leaked == []


def test_the_stretched_start_is_answered_with_undefined_samples(tmp_path):
    """Method 1's premise from the stretched pose q = (0, 0): omega undefined at k = 0 only (no speed along the
    path exists there), and wherever it is defined its kinetic energy 1/2 qd^T M(q) qd (CRBA) is the premise's
    constant T (the premise's own law, checked by an independent engine)."""
    import numpy as np
    import pinocchio as pin

    from dynval.coordinates import absolute_to_relative
    from dynval.references import premise_method1
    from dynval.robots import load_robot
    from dynval.trajectories.spec import build_trajectory

    robot = load_robot("paper-2r")
    samples = build_trajectory(robot, CORPUS / "stretched_start.yaml")["exact"]
    series = {s.quantity: s for s in premise_method1.run(robot, samples, settings=None)}
    assert series["omega1"].defined.tolist() == [False] + [True] * (samples.n - 1)
    assert "stretched or folded at k = 0" in series["omega1"].why_undefined
    T = float(series["T"].values[0])
    data = robot.model.createData()
    for k in range(1, samples.n):
        qd = absolute_to_relative(np.array([[series["omega1"].values[k], series["omega2"].values[k]]]))[0]
        M = pin.crba(robot.model, data, samples.q[k])
        M = np.triu(M) + np.triu(M, 1).T
        assert 0.5 * qd @ M @ qd == pytest.approx(T, rel=1e-9)


def test_values_past_a_limit_are_said_as_given():
    """In process (no subprocess needed): a servo rate that overflows is said as the product written, not
    'inf'; a time just past the 1e10 s limit is said with the digits that show it past, not as '1e+10'."""
    from dynval.errors import SettingsError, TrajectoryError
    from dynval.settings import Servo
    from dynval.trajectories.csv_file import parse_csv

    with pytest.raises(SettingsError, match=r"omega_n \* max\(1, zeta\) = 20 \* 1e\+308 rad/s is beyond"):
        Servo(omega_n=20.0, zeta=1e308)
    with pytest.raises(TrajectoryError, match=r"t = 10000000000\.000099 s at k = 1 is beyond the 1e\+10 s"):
        parse_csv("t,joint_A\n1e10,0.1\n1.00000000000001e10,0.2\n1.00000000000002e10,0.3\n", source="log.csv")

