"""The bad-input corpus (tests/bad_inputs/): every case refused in a subprocess with one named line, exit 2.

Each case runs `python -m dynval ...` in a scratch folder holding a copy of the bad file, a secret file
with a random token (the XXE payloads point at it), and a previous report in `out/`. After the run the
scratch folder must be byte-for-byte what it was: nothing overwritten, nothing created, and the token
nowhere in stdout, stderr or any file.
"""

from __future__ import annotations

import re
import secrets
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

CORPUS = Path(__file__).parent / "bad_inputs"
MANIFEST = yaml.safe_load((CORPUS / "manifest.yaml").read_text(encoding="utf-8"))
NOT_CASES = {"manifest.yaml", "README.md", "round2"}  # round2/: tests/test_bad_inputs_round2.py
for _entry in MANIFEST:  # a test id per case: the file name, or the case's words
    _entry["_id"] = _entry.get("file") or re.sub(r"\W+", "_", _entry["case"]).strip("_")


@pytest.fixture(scope="module")
def previous_report(tmp_path_factory):
    """A real dynval report, written once (the folder each case must leave untouched)."""
    from dynval.cli import main

    out = tmp_path_factory.mktemp("previous") / "out"
    assert main(["paper", "--out", str(out), "--methods", "kinetostatics", "--references", "rnea",
                 "--no-figures"]) == 0
    return out


def _snapshot(root: Path) -> dict[str, bytes | None]:
    return {p.relative_to(root).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(root.rglob("*"))}


def _scratch(tmp_path: Path, entry: dict, previous_report: Path) -> tuple[Path, dict[str, str], str]:
    work = tmp_path / "work"
    work.mkdir()
    token = "SECRET-" + secrets.token_hex(16)
    (work / "secret.txt").write_text(token + "\n", encoding="utf-8")
    (work / "secret.dtd").write_text(f'<!ENTITY leak "{token}">\n', encoding="utf-8")
    shutil.copytree(previous_report, work / "out")
    places = {"out": "out"}
    if entry.get("file"):
        source = CORPUS / entry["file"]
        if source.is_dir():
            shutil.copytree(source, work / entry["file"])
        else:
            shutil.copy(source, work / entry["file"])
        places["file"] = entry["file"]
    return work, places, token


def test_the_corpus_is_complete():
    files = sorted(p.name for p in CORPUS.iterdir() if p.name not in NOT_CASES)
    listed = [e["file"] for e in MANIFEST if e.get("file")]
    assert sorted(listed) == files, "every corpus file has exactly one manifest entry"
    assert len(files) >= 20
    for entry in MANIFEST:
        assert entry["case"] and entry["command"].split()[0] in ("check-urdf", "paper", "validate")
        assert entry["words"] and all(isinstance(w, str) for w in entry["words"]), entry


@pytest.fixture(scope="module")
def runs(request, tmp_path_factory, previous_report):
    """Every selected case, started at once on a small thread pool (each is its own subprocess):
    case id -> future of (scratch folder, snapshot before, token, CompletedProcess)."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    selected = {item.callspec.params["entry"]["_id"] for item in request.session.items
                if getattr(item, "originalname", "") == "test_bad_input_is_refused_in_one_line"
                and hasattr(item, "callspec")}

    # read here, before the threads start: pytest sets and removes PYTEST_CURRENT_TEST in os.environ while they
    # run, and a thread iterating os.environ then met a KeyError (seen once in a full suite run)
    env = _clean_env()

    def run_case(entry):
        tmp = tmp_path_factory.mktemp(entry["_id"][:40])
        work, places, token = _scratch(tmp, entry, previous_report)
        before = _snapshot(work)
        args = [a.format(**places) for a in entry["command"].split()]
        proc = subprocess.run([sys.executable, "-m", "dynval", *args], cwd=work, capture_output=True, text=True,
                              timeout=300, env=env)
        return work, before, token, proc

    pool = ThreadPoolExecutor(max_workers=max(2, min(4, os.cpu_count() or 2)))
    futures = {e["_id"]: pool.submit(run_case, e) for e in MANIFEST if e["_id"] in selected}
    yield futures
    pool.shutdown(wait=True, cancel_futures=True)


@pytest.mark.parametrize("entry", MANIFEST, ids=[e["_id"] for e in MANIFEST])
def test_bad_input_is_refused_in_one_line(entry, runs):
    work, before, token, proc = runs[entry["_id"]].result()
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and proc.stderr.endswith("\n"), proc.stderr
    assert lines[0].startswith("dynval: error: ")
    for word in entry["words"]:
        assert word in lines[0], f"{word!r} not in {lines[0]!r}"
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    assert token not in proc.stdout and token not in proc.stderr
    after = _snapshot(work)
    assert after == before, "the scratch folder changed"
    leaked = [name for name, data in after.items()
              if data is not None and token.encode() in data and name not in ("secret.txt", "secret.dtd")]
    assert leaked == []


def _clean_env() -> dict[str, str]:
    import os

    env = {k: v for k, v in os.environ.items() if not k.startswith("DYNVAL_")}
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


URDF_CASES = [e for e in MANIFEST if e.get("file", "").endswith(".urdf")]


@pytest.mark.parametrize("entry", URDF_CASES, ids=[e["file"] for e in URDF_CASES])
def test_every_bad_urdf_is_refused_by_paper_and_validate_too(entry, tmp_path, previous_report, capsys):
    """In-process: `dynval paper --urdf BAD --out OUT --force` and `dynval validate BAD ... --out OUT --force`
    refuse with the same words, OUT intact."""
    from dynval.cli import main

    work, places, token = _scratch(tmp_path, entry, previous_report)
    before = _snapshot(work)
    urdf, out = str(work / places["file"]), str(work / "out")
    for argv in (["paper", "--urdf", urdf, "--out", out, "--force", "--methods", "kinetostatics",
                  "--references", "rnea", "--no-figures"],
                 ["validate", urdf, "--trajectory", "paper-path", "--out", out, "--force", "--references", "rnea"]):
        code = main(argv)
        captured = capsys.readouterr()
        assert code == 2, argv
        line = captured.err.strip()
        assert "\n" not in line and line.startswith("dynval: error: ")
        for word in entry["words"]:
            assert word in line
        assert token not in captured.out + captured.err
        assert _snapshot(work) == before


def test_the_xxe_payload_is_real(tmp_path):
    """A permissive parser (lxml resolving entities) WOULD read the secret into the document."""
    from lxml import etree

    token = "SECRET-" + secrets.token_hex(8)
    (tmp_path / "secret.txt").write_text(token, encoding="utf-8")
    shutil.copy(CORPUS / "xxe_external_entity.urdf", tmp_path / "x.urdf")
    parser = etree.XMLParser(resolve_entities=True, no_network=True, load_dtd=True)
    root = etree.parse(str(tmp_path / "x.urdf"), parser).getroot()
    assert token in root.find("gazebo").text


def test_the_billion_laughs_payload_is_real():
    """The corpus file's entities expand to 3e9 characters (counted from its DTD here), and a
    non-defused parser does expand the same structure when it is cut down to three levels."""
    import xml.etree.ElementTree as ET

    text = (CORPUS / "billion_laughs.urdf").read_text(encoding="utf-8")
    entities = dict(re.findall(r'<!ENTITY (\w+) "([^"]*)">', text))
    size: dict[str, int] = {}

    def expanded(name: str) -> int:
        if name not in size:
            value = entities[name]
            refs = re.findall(r"&(\w+);", value)
            size[name] = len(re.sub(r"&\w+;", "", value)) + sum(expanded(r) for r in refs)
        return size[name]

    assert expanded("lol9") == 3 * 10**9
    small = re.sub(r'  <!ENTITY lol[4-9] "[^"]*">\n', "", text).replace('name="&lol9;"', 'name="&lol3;"')
    assert ET.fromstring(small.encode()).get("name") == "lol" * 1000


def test_billion_laughs_is_refused_quickly_and_small(tmp_path):
    """In a subprocess with a 1 GiB address-space limit: refused (exit 2) well before any expansion."""
    import resource
    import time

    def limit():  # runs in the child before exec
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    shutil.copy(CORPUS / "billion_laughs.urdf", tmp_path / "b.urdf")
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "dynval", "check-urdf", "b.urdf"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60, preexec_fn=limit, env=_clean_env())
    assert proc.returncode == 2 and "refused" in proc.stderr, proc.stderr
    assert time.monotonic() - start < 30


def test_yaml_aliases_that_do_not_explode_still_load(tmp_path):
    """The alias-bomb check counts expanded values; a spec that reuses a mapping by alias is fine."""
    from dynval.trajectories.spec import load_spec

    (tmp_path / "s.yaml").write_text("kind: quintic\nname: there-and-back\nduration: 1.0\nsamples: 11\n"
                                     "start: &home {joint_A: 0.0, joint_B: 0.0}\ngoal: *home\n", encoding="utf-8")
    spec = load_spec(tmp_path / "s.yaml")
    assert spec.start == spec.goal == {"joint_A": 0.0, "joint_B": 0.0}
