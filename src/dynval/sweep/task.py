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
-9.81*cg along y, RT at C); for other arms gravity (0, 0, -9.81*cg) m/s^2 and the trajectory spec's load.
"""

from __future__ import annotations

import contextlib
import dataclasses
import tempfile
import warnings
from pathlib import Path
from typing import Any, Iterator

from ..errors import DynvalError, ModelError, SettingsError
from ..paper.case import PAPER
from ..paper.study import paper_study
from ..report import write_report
from ..robots import PAPER_ROBOTS, Robot, load_robot
from ..study import Study
from ..trajectories.spec import parse_spec
from ..validate import DEFAULT_GRAVITY, validate
from .case import Case, closures_file, code_versions
from .perturb import perturb_urdf

RESULT_SCHEMA = "dynval.sweep-case/1"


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


def build_study(case: Case, robot: Robot) -> Study:
    """The study of one case on its (possibly perturbed) robot."""
    traj = case.trajectory
    spec = dict(traj.spec)
    kind = spec.get("kind")
    paper = PAPER if traj.fv is None else dataclasses.replace(PAPER, fv=float(traj.fv))
    if robot.name == "paper-2r" and kind in ("paper-path", "paper-speed-law"):
        shipped = case.robot.arg in ("paper-2r", "2r") and case.perturbation is None
        urdf = None if shipped else str(robot.path)
        return paper_study(model=robot.model_label or "literal", cg=case.cg, rt=case.rt, trajectory=kind,
                           methods=case.methods, references=case.references, case=paper, urdf=urdf)
    parsed = parse_spec(spec, base_dir=traj.base_dir)
    if robot.name in PAPER_ROBOTS:
        return validate(robot, parsed, settings=paper.settings(cg=case.cg, rt=case.rt), methods=case.methods,
                        references=case.references, derivatives=case.derivatives, allow_limits=case.allow_limits,
                        case=paper)
    gravity = tuple(case.cg * g for g in DEFAULT_GRAVITY)
    return validate(robot, parsed, gravity=gravity, methods=case.methods, references=case.references,
                    derivatives=case.derivatives, allow_limits=case.allow_limits)


def _error(exc: BaseException) -> dict[str, Any]:
    internal = not isinstance(exc, DynvalError)
    message = " ".join(str(exc).split()) or type(exc).__name__
    return {"type": type(exc).__name__, "message": message, "internal": internal}


def run_case(case: Case, *, report: bool = False, figures: bool = False) -> dict[str, Any]:
    """Run one case (a Dask task): -> its result document (never raises for a bad case).

    The document: ``schema``, ``id``, ``params``, ``status`` (``ok`` or ``error``), ``error``
    (``{type, message, internal}`` or None), ``rows`` (metrics.json rows), ``notes``, ``versions``
    (this worker's), ``urdf`` (the perturbed URDF text or None). With ``report``: also ``report``,
    the report folder's files ``{relative path: bytes}`` (written by
    :func:`~dynval.report.write_report` into a temporary folder).
    """
    doc: dict[str, Any] = {"schema": RESULT_SCHEMA, "id": case.id, "params": dict(case.params),
                           "status": "ok", "error": None, "rows": [], "notes": {}, "warnings": [],
                           "versions": code_versions(), "urdf": None}
    try:
        if doc["versions"] != dict(case.versions):
            diff = [f"{k} {doc['versions'].get(k)} != {v}" for k, v in sorted(case.versions.items())
                    if doc["versions"].get(k) != v]
            raise SettingsError("this worker's versions differ from the client's: " + ", ".join(diff))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with case_robot(case) as (robot, text):
                doc["urdf"] = text
                study = build_study(case, robot)
                if report:
                    doc["report"] = _report_files(study, figures=figures)
        doc["rows"] = [r.to_dict() for r in study.rows]
        doc["notes"] = {k: study.notes[k] for k in sorted(study.notes)}
        doc["warnings"] = sorted({" ".join(str(w.message).split()) for w in caught})
    except Exception as exc:  # a failing case is a result, not the end of the sweep
        doc.update(status="error", error=_error(exc), rows=[], notes={})
        doc.pop("report", None)
    return doc


def _report_files(study: Study, *, figures: bool) -> dict[str, bytes]:
    with tempfile.TemporaryDirectory(prefix="dynval-report-") as tmp:
        out = Path(tmp) / "report"
        write_report(study, out, figures=figures, workers=1)
        files = {}
        for path in sorted(out.rglob("*")):
            if path.is_file():
                files[path.relative_to(out).as_posix()] = path.read_bytes()
        return files

