"""One case of a sweep, as a Dask task runs it: the perturbed robot, the study, the result document.

:func:`run_case` is the task: it takes a :class:`~dynval.sweep.case.Case`, runs the study and returns
a JSON-able result document; it never raises for a bad case (a :class:`~dynval.errors.DynvalError`
becomes ``status: error`` with the error's class name and one-line message; anything else too,
marked ``internal``), so one failing case never stops a sweep. It writes nothing outside a temporary
folder of its own: the client writes the result files, so the same task runs on a remote cluster
without a shared file system (robot and trajectory files named by path must then exist at the same
paths on the workers; their sha256 is checked).

Perturbed robot: the URDF rewritten by :func:`~dynval.sweep.perturb.perturb_urdf` is loaded with
:func:`~dynval.robots.load_robot` (every check again), so Pinocchio's model and the ``lagrange``
reference, which reads the URDF itself, see the same perturbed machine. Its text is returned with the
result (the client keeps it as ``cases/<id>/robot.urdf``).

Studies: the paper's 2R arm on the paper's trajectories goes through the paper preset
(:func:`~dynval.paper.study.paper_study`, with the paper's case at the case's FV); everything else
through :func:`~dynval.validate.validate`. For the paper's arms the settings are the paper's (gravity
-9.81*cg along y, RT at C); for other arms gravity (0, 0, -9.81*cg) m/s^2 and the trajectory spec's load;
a case's own gravity vector and servo drives replace those defaults.

The study stays with its worker: :func:`compute_case` returns a :class:`CaseRun` (the result document
and the study), so that a worst case's report folder is written later from the study already computed
(:func:`report_files`), where it is, instead of computing the case again.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from ..errors import DynvalError, ModelError, SettingsError
from ..paper.case import PAPER
from ..paper.study import paper_request
from ..references.lagrange import bind
from ..report import write_report
from ..robots import PAPER_ROBOTS, Robot, load_robot
from ..study import Study, StudyRequest, run_study
from ..trajectories.spec import parse_spec
from .case import Case, closures_file, code_versions, installed
from .perturb import perturb_urdf
from .spec import PAPER_KINDS

RESULT_SCHEMA = "dynval.sweep-case/2"


class WorkerMismatchError(SettingsError):
    """A worker refuses a case: its code (source hash, versions) or its installed extras differ from the
    client's (``diff`` or ``lacking``). Not the case's result: the sweep lists the case as missing."""


@contextlib.contextmanager
def case_robot(case: Case) -> Iterator[tuple[Robot, str | None]]:
    """(the case's Robot, the perturbed URDF text or None), valid while the block runs (the perturbed
    file lives in a temporary folder that the ``lagrange`` reference reads)."""
    ref = case.robot
    robot = load_robot(ref.arg, model=ref.model, closures=ref.closures)
    if robot.sha256 != ref.sha256:
        raise ModelError(f"robot {ref.label!r}: the file on this worker differs from the one the sweep was "
                         "expanded with (sha256)", path=ref.label)
    if case.perturbation is None:
        yield robot, None
        return
    text = perturb_urdf(Path(robot.path).read_bytes(), case.perturbation)
    closures = ref.closures if ref.closures is not None else closures_file(robot)
    with tempfile.TemporaryDirectory(prefix="dynval-case-") as tmp:
        path = Path(tmp) / f"{Path(robot.path).stem}.perturbed.urdf"
        path.write_text(text, encoding="utf-8")
        perturbed = load_robot(path, model=ref.model, closures=closures)
        perturbed = dataclasses.replace(perturbed, model_label=robot.model_label,
                                        source=f"{robot.source} (masses/inertias scaled, case {case.id})")
        yield perturbed, text


def study_request(case: Case, robot: Robot) -> StudyRequest:
    """The case's :class:`~dynval.study.StudyRequest` on its (possibly perturbed) robot: the paper's preset
    (:func:`~dynval.paper.study.paper_request`) for the paper's 2R arm on the paper's trajectories, else the
    request ``dynval validate`` makes; with the case's methods, references, gravity (m/s^2), cg, RT (N) and
    servo drives, and as its recorded command the one that reruns the case alone (:attr:`Case.command`)."""
    traj = case.trajectory
    kind = traj.spec.get("kind")
    paper = PAPER if traj.fv is None else dataclasses.replace(PAPER, fv=float(traj.fv))
    if robot.name == "paper-2r" and kind in PAPER_KINDS:
        shipped = case.robot.arg == "paper-2r" and case.perturbation is None
        request = paper_request(model=robot.model_label or "literal", cg=case.cg, rt=case.rt, trajectory=kind,
                                methods=case.methods, references=case.references, case=paper,
                                urdf=None if shipped else str(robot.path), servo=case.servo)
        if case.gravity is not None:
            s = request.settings
            request = dataclasses.replace(request, settings=dataclasses.replace(
                s, gravity=tuple(case.gravity), report={**s.report, "gravity": [float(x) for x in case.gravity]}))
        return dataclasses.replace(request, argv=tuple(case.command))
    paper_arm = robot.name in PAPER_ROBOTS
    gravity = case.gravity
    if gravity is None and case.cg == 0 and not paper_arm:  # an arm without a profile: cg switches gravity off
        gravity = (0.0, 0.0, 0.0)
    return StudyRequest(robot=robot, trajectory=parse_spec(dict(traj.spec), base_dir=traj.base_dir),
                        methods=tuple(case.methods), references=tuple(case.references), derivatives=case.derivatives,
                        allow_limits=case.allow_limits, gravity=gravity, cg=case.cg, rt=case.rt, servo=case.servo,
                        case=paper if paper_arm else None, argv=tuple(case.command))


def build_study(case: Case, robot: Robot) -> Study:
    """The study of one case on its (possibly perturbed) robot: :func:`study_request` run."""
    return run_study(study_request(case, robot))


#: The command-line hint of a joint-limit error, and what a sweep says instead.
_LIMIT_HINTS = (("use --allow-limits (allow_limits=True) to run anyway", "set allow_limits: true in the sweep spec "
                 "to run anyway"), ("use --allow-limits to run anyway", "set allow_limits: true in the sweep spec "
                                    "to run anyway"))


def _error(exc: BaseException) -> dict[str, Any]:
    internal = not isinstance(exc, DynvalError)
    message = " ".join(str(exc).split()) or type(exc).__name__
    for cli, spec in _LIMIT_HINTS:
        message = message.replace(cli, spec)
    return {"type": type(exc).__name__, "message": message, "internal": internal}


def _worker_name() -> str:
    """The Dask worker running this task (its address), or ``local`` outside a worker."""
    try:
        from distributed import get_worker  # the optional sweep extra

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"local (pid {os.getpid()})"


@dataclass(frozen=True, eq=False)
class CaseRun:
    """A computed case: its result document and, when it ran, the study (kept on the worker)."""

    doc: dict[str, Any]
    study: Study | None


def _check_worker(case: Case, doc: dict[str, Any]) -> None:
    """Refuse a case this worker would compute with other code or without a method/reference it asks for."""
    if doc["versions"] != dict(case.versions):
        diff = [f"{k} {doc['versions'].get(k)} != {v}" for k, v in sorted(case.versions.items())
                if doc["versions"].get(k) != v]
        raise WorkerMismatchError("this worker's code differs from the client's: " + ", ".join(diff), diff=diff)
    have_m, have_r = installed()
    lacking = [x for x in case.methods if x not in have_m] + [x for x in case.references if x not in have_r]
    if lacking:
        raise WorkerMismatchError(f"this worker cannot run {', '.join(lacking)} (its optional extra is not "
                                  "installed here, and it is on the client)", lacking=lacking)


def compute_case(case: Case) -> CaseRun:
    """Run one case (a Dask task) -> its :class:`CaseRun` (never raises for a bad case).

    The document: ``schema``, ``id``, ``key``, ``identity`` (:attr:`Case.identity`), ``params``, ``status``
    (``ok`` or ``error``), ``error`` (``{type, message, internal}`` or None), ``rows`` (metrics.json rows),
    ``notes``, ``warnings``, ``versions`` (this worker's), ``run`` (``worker``, ``seconds``,
    ``cpu_seconds``: where and how long it ran, wall clock and this process's CPU time), ``urdf`` (the perturbed URDF text or None).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    doc: dict[str, Any] = {"schema": RESULT_SCHEMA, "id": case.id, "key": case.key, "identity": case.identity,
                           "params": dict(case.params), "status": "ok", "error": None, "rows": [], "notes": {},
                           "warnings": [], "versions": code_versions(), "urdf": None}
    study = None
    try:
        _check_worker(case, doc)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with case_robot(case) as (robot, text):
                doc["urdf"] = text
                study = build_study(case, robot)
        doc["rows"] = [r.to_dict() for r in study.rows]
        doc["notes"] = {k: study.notes[k] for k in sorted(study.notes)}
        doc["warnings"] = sorted({" ".join(str(w.message).split()) for w in caught})
    except WorkerMismatchError as exc:  # not the case's result: the case runs again elsewhere or later
        doc.update(status="error", error=_error(exc), rows=[], notes={}, refused=True)
        study = None
    except Exception as exc:  # a failing case is a result, not the end of the sweep
        doc.update(status="error", error=_error(exc), rows=[], notes={})
        study = None
    doc["run"] = {"worker": _worker_name(), "seconds": round(time.perf_counter() - t0, 6),
                  "cpu_seconds": round(time.process_time() - c0, 6)}
    return CaseRun(doc=doc, study=study)


def prepare_case(case: Case) -> bool:
    """Derive (or read) the Lagrangian of the case's robot once, into the ``lagrange`` reference's disk cache,
    before the other cases on the same URDF run: two workers then never derive the same one at the same
    time. True when it was prepared (False: the case does not run ``lagrange``, or it failed: the case will
    say why itself)."""
    if "lagrange" not in case.references:
        return False
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with case_robot(case) as (robot, _):
                bind(robot)
    except Exception:  # noqa: BLE001 - the case itself reports what is wrong with its robot
        return False
    return True


def compute_after(case: Case, ready: bool) -> CaseRun:  # noqa: ARG001 - ``ready`` orders the task after its prepare
    """:func:`compute_case`, as a task that runs after the case's :func:`prepare_case`."""
    return compute_case(case)


def result_doc(run: CaseRun) -> dict[str, Any]:
    """The result document of a computed case (the small task the client gathers)."""
    return run.doc


def report_files(run: CaseRun, *, figures: bool) -> dict[str, bytes]:
    """The report folder of a computed case, ``{relative path: bytes}`` (written by
    :func:`~dynval.report.write_report` into a temporary folder); empty for a case that failed."""
    if run.study is None:
        return {}
    with tempfile.TemporaryDirectory(prefix="dynval-report-") as tmp:
        out = Path(tmp) / "report"
        write_report(run.study, out, figures=figures, workers=1)
        return {path.relative_to(out).as_posix(): path.read_bytes() for path in sorted(out.rglob("*"))
                if path.is_file()}


def run_case(case: Case, *, report: bool = False, figures: bool = False) -> dict[str, Any]:
    """:func:`compute_case` -> the result document, with ``report`` (the report folder's files,
    :func:`report_files`) when asked."""
    run = compute_case(case)
    if report and run.study is not None:
        return {**run.doc, "report": report_files(run, figures=figures)}
    return run.doc
