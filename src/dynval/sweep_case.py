"""One case of a sweep, as a Dask task runs it: the perturbed robot, the study, the result document.

:func:`run_case` is the task: it takes a case's payload (:class:`dynval.sweep.Case`), runs the study
and returns a JSON-able result document; it never raises for a bad case (a
:class:`~dynval.errors.DynvalError` becomes ``status: error`` with the error's class name and
one-line message; anything else too, marked ``internal``), so one failing case never stops a sweep.
It writes nothing outside a temporary folder of its own: the client writes the result files, so the
same task runs on a remote cluster without a shared file system (robot and trajectory files named by
path must then exist at the same paths on the workers; their sha256 is checked).

Perturbed robot (:func:`perturb_urdf`): the URDF is rewritten with every listed link's ``<mass>``
scaled by its mass factor and its ``<inertia>`` (ixx, ixy, ixz, iyy, iyz, izz, kg*m^2 about the
centre of mass) by its inertia factor; ``<visual>`` and ``<collision>`` are dropped (meshes are
never loaded, and relative mesh paths would not resolve from the temporary folder). The rewritten
file is loaded with :func:`~dynval.robots.load_robot` (every check again), so Pinocchio's model and the
``lagrange`` reference, which reads the URDF itself, see the same perturbed machine. Its text is
returned with the result (the client keeps it as ``cases/<id>/robot.urdf``).

Studies: the paper's 2R arm on the paper's trajectories goes through the paper preset
(:func:`~dynval.paper.study.paper_study`, with the paper's case at the case's FV); everything else
through :func:`~dynval.validate.validate`. For the paper's arms the settings are the paper's (gravity
-9.81*cg along y, RT at C); for other arms gravity (0, 0, -9.81*cg) m/s^2 and the trajectory spec's load.
"""

from __future__ import annotations

import contextlib
import dataclasses
import tempfile
from pathlib import Path
from typing import Any, Iterator, Mapping

from .errors import DynvalError, ModelError, SettingsError

CASE_SCHEMA = "dynval.sweep-case/1"
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _parse(data: bytes):
    import defusedxml.ElementTree as DET

    return DET.fromstring(data, forbid_dtd=True, forbid_entities=True, forbid_external=True)


def massive_links(data: bytes) -> tuple[str, ...]:
    """Names of the URDF links whose ``<inertial>`` has a mass > 0, in document order."""
    root = _parse(data)
    out = []
    for link in root.findall("link"):
        mass = link.find("inertial/mass")
        try:
            if mass is not None and float(mass.get("value", "0")) > 0:
                out.append(str(link.get("name")))
        except ValueError:
            continue
    return tuple(out)


def perturb_urdf(data: bytes, factors: Mapping[str, Mapping[str, float]]) -> str:
    """The URDF text with masses and inertias scaled link by link (module docstring).

    Args:
        data: the URDF bytes (already checked by :func:`~dynval.robots.load_robot`).
        factors: ``{"mass": {link: f}, "inertia": {link: g}}``, dimensionless, > 0.

    Raises:
        ModelError: a factor names a link without ``<inertial>``.
    """
    import xml.etree.ElementTree as ET

    root = _parse(data)
    links = {str(link.get("name")): link for link in root.findall("link")}
    for what in ("mass", "inertia"):
        for name, f in sorted(factors.get(what, {}).items()):
            link = links.get(name)
            inertial = None if link is None else link.find("inertial")
            if inertial is None:
                raise ModelError(f"perturbation: link {name!r} has no <inertial> to scale", element=name)
            if what == "mass":
                el = inertial.find("mass")
                el.set("value", repr(float(el.get("value")) * float(f)))
            else:
                el = inertial.find("inertia")
                if el is None:
                    raise ModelError(f"perturbation: link {name!r} has no <inertia> to scale", element=name)
                for key in INERTIA_KEYS:
                    if el.get(key) is not None:
                        el.set(key, repr(float(el.get(key)) * float(f)))
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


@contextlib.contextmanager
def case_robot(payload: Mapping[str, Any]) -> Iterator[tuple[Any, str | None]]:
    """(the case's Robot, the perturbed URDF text or None), valid while the block runs (the perturbed
    file lives in a temporary folder that the ``lagrange`` reference reads)."""
    from .robots import load_robot

    spec = payload["robot"]
    robot = load_robot(spec["arg"], model=spec["model"], closures=spec.get("closures"))
    if robot.sha256 != spec["sha256"]:
        raise ModelError(f"robot {spec['label']!r}: the file on this worker differs from the one the sweep was "
                         "expanded with (sha256)", path=spec["label"])
    factors = payload.get("perturbation")
    if not factors:
        yield robot, None
        return
    text = perturb_urdf(Path(robot.path).read_bytes(), factors)
    closures = spec.get("closures")
    if closures is None and robot.closures:
        from .robots import _default_closures

        found = _default_closures(Path(robot.path))
        closures = None if found is None else str(found)
    with tempfile.TemporaryDirectory(prefix="dynval-case-") as tmp:
        path = Path(tmp) / f"{Path(robot.path).stem}.perturbed.urdf"
        path.write_text(text, encoding="utf-8")
        perturbed = load_robot(path, model=spec["model"], closures=closures)
        perturbed = dataclasses.replace(perturbed, model_label=robot.model_label,
                                        source=f"{robot.source} (masses/inertias scaled, case {payload['id']})")
        yield perturbed, text


def build_study(payload: Mapping[str, Any], robot):
    """The study of one case on its (possibly perturbed) robot."""
    from .paper.case import PAPER
    from .robots import PAPER_ROBOTS
    from .trajectories.spec import parse_spec

    traj = payload["trajectory"]
    spec = dict(traj["spec"])
    kind = spec.get("kind")
    cg = int(payload["settings"]["cg"])
    rt = payload["settings"]["rt"]
    methods = payload.get("methods")
    references = payload.get("references")
    paper_arm = robot.name in PAPER_ROBOTS
    case = PAPER if traj.get("fv") is None else dataclasses.replace(PAPER, fv=float(traj["fv"]))
    if robot.name == "paper-2r" and kind in ("paper-path", "paper-speed-law"):
        from .paper.study import paper_study

        shipped = payload["robot"]["arg"] in ("paper-2r", "2r") and not payload.get("perturbation")
        urdf = None if shipped else str(robot.path)
        return paper_study(model=robot.model_label or "literal", cg=cg, rt=rt, trajectory=kind, methods=methods,
                           references=references, case=case, urdf=urdf)
    from .validate import DEFAULT_GRAVITY, validate

    parsed = parse_spec(spec, base_dir=traj.get("base_dir"))
    if paper_arm:
        return validate(robot, parsed, settings=case.settings(cg=cg, rt=rt), methods=methods, references=references,
                        derivatives=payload.get("derivatives"), allow_limits=bool(payload.get("allow_limits")),
                        case=case)
    gravity = tuple(cg * g for g in DEFAULT_GRAVITY)
    return validate(robot, parsed, gravity=gravity, methods=methods, references=references,
                    derivatives=payload.get("derivatives"), allow_limits=bool(payload.get("allow_limits")))


def _error(exc: BaseException) -> dict[str, Any]:
    internal = not isinstance(exc, DynvalError)
    message = " ".join(str(exc).split()) or type(exc).__name__
    return {"type": type(exc).__name__, "message": message, "internal": internal}


def run_case(payload: Mapping[str, Any], *, report: bool = False, figures: bool = False) -> dict[str, Any]:
    """Run one case (a Dask task): -> its result document (never raises for a bad case).

    The document: ``schema``, ``id``, ``params``, ``status`` (``ok`` or ``error``), ``error``
    (``{type, message, internal}`` or None), ``rows`` (metrics.json rows), ``notes``, ``versions``
    (this worker's), ``urdf`` (the perturbed URDF text or None). With ``report``: also ``report``,
    the report folder's files ``{relative path: bytes}`` (written by
    :func:`~dynval.report.write_report` into a temporary folder).
    """
    import warnings

    from .sweep import code_versions

    doc: dict[str, Any] = {"schema": CASE_SCHEMA, "id": payload["id"], "params": dict(payload["params"]),
                           "status": "ok", "error": None, "rows": [], "notes": {}, "warnings": [],
                           "versions": code_versions(), "urdf": None}
    try:
        if doc["versions"] != payload["versions"]:
            diff = [f"{k} {doc['versions'].get(k)} != {v}" for k, v in sorted(payload["versions"].items())
                    if doc["versions"].get(k) != v]
            raise SettingsError("this worker's versions differ from the client's: " + ", ".join(diff))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with case_robot(payload) as (robot, text):
                doc["urdf"] = text
                study = build_study(payload, robot)
                if report:
                    doc["report"] = _report_files(study, figures=figures)
        doc["rows"] = [r.to_dict() for r in study.rows]
        doc["notes"] = {k: study.notes[k] for k in sorted(study.notes)}
        doc["warnings"] = sorted({" ".join(str(w.message).split()) for w in caught})
    except Exception as exc:  # a failing case is a result, not the end of the sweep
        doc.update(status="error", error=_error(exc), rows=[], notes={})
        doc.pop("report", None)
    return doc


def _report_files(study, *, figures: bool) -> dict[str, bytes]:
    from .report import write_report

    with tempfile.TemporaryDirectory(prefix="dynval-report-") as tmp:
        out = Path(tmp) / "report"
        write_report(study, out, figures=figures, workers=1)
        files = {}
        for path in sorted(out.rglob("*")):
            if path.is_file():
                files[path.relative_to(out).as_posix()] = path.read_bytes()
        return files

