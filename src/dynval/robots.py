"""URDF (a file or a known name) -> :class:`Robot`, the frozen record of what was loaded.

A URDF is read three times, in this order, and refused at the first failure:

1. as bytes, checked for a DTD / entity declarations (XXE, "billion laughs") with *defusedxml*
   before any other parser sees it; then by :mod:`dynval.urdf_checks` (tree, joints, masses and
   inertias judged body by body, mesh paths: one named error per problem, since Pinocchio accepts
   many broken files; what it tolerates is a warning, ``Robot.warnings``);
2. by *yourdfpy* (meshes are never loaded: dynamics does not need them), which validates the
   tree structure independently of Pinocchio (its reading of the same bytes is kept on disk as data,
   :mod:`dynval.urdf_reading`: a second run does not import yourdfpy);
3. by Pinocchio (``pin.buildModelFromXML``, with ``mimic=True`` when the file has ``<mimic>`` joints),
   which gives the model the references run on; a transmission's rotor inertia goes into
   ``model.armature`` (see :func:`load_robot`).

The bytes the engines read (``Robot.urdf``) are the file's, except that a ``world`` link the file
names without declaring it is declared (the fixed base, as simulators take it).

Conventions: SI units throughout; Pinocchio's joint order (depth-first over the tree) is the order
of ``q``, and ``Robot.joint_names`` lists it. Gravity is not part of a Robot: it is a study setting
(:func:`with_gravity` makes a model copy with the gravity a study asks for).
"""

from __future__ import annotations

import hashlib
import os
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .documents import check_name_length
from .errors import DynvalError, ModelError, NotApplicableError, SettingsError, UnknownRobotError, UnsafeFileError
from .trajectories.joints import joint_table
from .urdf_checks import (MAX_JOINTS, check_size, check_urdf, first_native_error, native_stderr_captured,
                          parser_stack_bytes, with_declared_prefixes, with_world_link,
                          without_negative_limits)
from .urdf_reading import read_urdf
from .xacro_files import expand_if_xacro

#: Folder of the URDF files shipped with dynval (the paper's arms).
URDF_DIR = Path(__file__).resolve().parent / "urdf"

#: The paper's arms: name -> model label -> file name in :data:`URDF_DIR`.
PAPER_ROBOTS: dict[str, dict[str, str]] = {
    "paper-2r": {"literal": "paper_2r_literal.urdf", "uniform": "paper_2r_uniform.urdf"},
    "paper-6r2t": {"literal": "paper_6r2t_literal.urdf", "uniform": "paper_6r2t_uniform.urdf"},
}


@dataclass(frozen=True, eq=False)
class Robot:
    """What was loaded, frozen.

    Attributes:
        name: the URDF's robot name (``paper-2r`` for the paper's arm).
        model_label: ``literal`` / ``uniform`` for the paper's arms, else ``""``.
        source: where it came from, as the report prints it (a path relative to the package or the
            working directory, never an absolute path of this machine).
        sha256: hash of the URDF bytes.
        model: the Pinocchio model (gravity as loaded: Pinocchio's default; see :func:`with_gravity`).
        joint_names: actuated joint names in Pinocchio's order (= the order of q, v, tau).
        closures: loop-closure declarations (closed-loop arms), empty for trees.
        path: the file on this machine (not written to reports).
        urdf: the URDF bytes the engines read (the file's, with an undeclared ``world`` link declared);
            empty: read ``path`` again.
        summary: what :func:`~dynval.urdf_checks.check_urdf` found (bodies, mimic couplings, rotors...).
        rotors: the rotor inertias applied, as the file gives them per joint (summed into ``model.armature`` by
            :func:`rotor_armature`; empty with ``rotor_inertia=False``).
        warnings: what was tolerated in the file, one sentence each naming its link or joint.
    """

    name: str
    model_label: str
    source: str
    sha256: str
    model: Any
    joint_names: tuple[str, ...]
    closures: tuple[Any, ...] = ()
    path: Path | None = field(default=None, repr=False)
    urdf: bytes = field(default=b"", repr=False)
    summary: Any = field(default=None, repr=False)
    rotors: tuple[Any, ...] = ()
    warnings: tuple[str, ...] = ()

    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    def describe(self) -> dict[str, Any]:
        """The ``robot`` block of metrics.json: name, model, source, sha256, ``joints`` (every joint in
        Pinocchio's order, :func:`~dynval.trajectories.joints.joint_table`, with the file's ``mimic`` coupling
        (and whether the model couples it) and its ``rotor`` inertia where it has one) and, for a closed loop,
        ``closures`` (as the closure file gives them)."""
        declared = {m.follower: m for m in (self.summary.mimics if self.summary is not None else ())}
        held = {m.follower for m in self.mimics}
        rotors = {r.joint: r for r in self.rotors}
        joints = joint_table(self.model)
        for joint in joints:
            m = declared.get(joint["name"])
            if m is not None:  # the file's <mimic>; ``coupled``: whether the model holds it (else a joint of its own)
                joint["mimic"] = {"leader": m.leader, "multiplier": float(m.multiplier), "offset": float(m.offset),
                                  "coupled": m.follower in held}
            r = rotors.get(joint["name"])
            if r is not None:
                joint["rotor"] = {"reflected_inertia": float(r.reflected), "rotor_inertia": float(r.rotor_inertia),
                                  "gear_ratio": float(r.gear_ratio), "source": r.source}
        out: dict[str, Any] = {"name": self.name, "model": self.model_label, "source": self.source,
                               "sha256": self.sha256, "joints": joints}
        if self.closures:
            out["closures"] = [c.describe() for c in self.closures]
        return out

    @property
    def mimics(self) -> tuple[Any, ...]:
        """The ``<mimic>`` couplings Pinocchio's model holds (:class:`~dynval.urdf_checks.Mimic`)."""
        if self.summary is None:
            return ()
        return held_mimics(self.model, self.summary.mimics)

    def description_notes(self) -> list[str]:
        """What the report's settings say about the description: the base, couplings, rotors, what is
        ignored (one sentence each; none for a plain tree of rigid bodies)."""
        s = self.summary
        if s is None:
            return []
        out = []
        if s.world:
            out.append("base: the link `world`, named by the file without being declared, is the fixed base")
        for m in self.mimics:
            out.append(f"mimic: {m.follower} = {m.multiplier:g} * {m.leader} + {m.offset:g} (not a coordinate of "
                       "its own: trajectories give its leader)")
        for r in self.rotors:
            how = (f"rotor inertia {r.rotor_inertia:g} kg*m^2 x gear ratio {r.gear_ratio:g}^2" if r.source == "drake"
                   else "armature")
            source, ratio = rotor_coupling(self.model, r.joint, self.mimics)
            if source == r.joint:
                out.append(f"rotor: {r.joint} carries a reflected inertia of {r.reflected:.6g} ({how}) on the "
                           "diagonal of M")
                continue
            out.append(f"rotor: {r.joint} carries a reflected inertia of {r.reflected:.6g} ({how}); it turns "
                       f"{ratio:g} times as fast as {source}, so it adds {ratio:g}^2 x {r.reflected:.6g} = "
                       f"{ratio * ratio * r.reflected:.6g} to {source}'s diagonal entry of M (virtual work)")
        if s.rotors and not self.rotors:
            out.append("rotor: the file's rotor inertias (" + ", ".join(r.joint for r in s.rotors) + ") are left "
                       "out (--no-rotor-inertia): the bare rigid bodies")
        if s.damped:
            out.append("joint damping and friction (" + ", ".join(s.damped) + ") are ignored: the inverse dynamics "
                       "of rigid bodies has no friction term, and no engine here includes them (Pinocchio's RNEA, "
                       "MuJoCo's mj_inverse with damping and friction set to zero, the Lagrangian)")
        return out


@dataclass(frozen=True)
class LoadOptions:
    """How a robot description is read (the keyword arguments of :func:`load_robot` besides the robot
    itself), as one value a study can carry and record: see :func:`load_robot` for each."""

    strict: bool = False
    rotor_inertia: bool = True
    package_dirs: tuple[tuple[str, str], ...] = ()
    xacro_args: tuple[tuple[str, str], ...] = ()
    max_joints: int | None = None

    def kwargs(self) -> dict[str, Any]:
        """The keyword arguments of :func:`load_robot`."""
        return {"strict": self.strict, "rotor_inertia": self.rotor_inertia, "package_dirs": dict(self.package_dirs),
                "xacro_args": dict(self.xacro_args), "max_joints": self.max_joints}

    def argv(self) -> list[str]:
        """The command-line words that give these options (for a study's recorded command)."""
        words = ["--strict"] if self.strict else []
        if not self.rotor_inertia:
            words.append("--no-rotor-inertia")
        for name, folder in self.package_dirs:
            words += ["--package-dir", f"{name}={_portable(folder)}"]
        for name, value in self.xacro_args:
            words += ["--xacro-arg", f"{name}:={value}"]
        if self.max_joints is not None:
            words += ["--max-joints", str(self.max_joints)]
        return words


def _portable(folder: str) -> str:
    """A folder for a recorded command: relative to the cwd when inside it, else its name."""
    path = Path(folder).resolve()
    try:
        return path.relative_to(Path.cwd().resolve()).as_posix() or "."
    except ValueError:
        return path.name


def description_settings(robot: "Robot") -> dict[str, Any]:
    """The report settings' entry about the description (:meth:`Robot.description_notes`), empty when
    there is nothing to say (a plain tree of rigid bodies: the paper's arms)."""
    notes = robot.description_notes()
    return {"description": notes} if notes else {}


def check_xml_safe(data: bytes, path: Path | str) -> None:
    """Refuse XML with a DTD, entity declarations or external references (before parsing).

    Raises:
        UnsafeFileError: the file declares a DTD or entities (XXE, entity expansion).
        ModelError: the file is not well-formed XML.
    """
    import defusedxml.ElementTree as DET
    from defusedxml import DefusedXmlException

    try:
        DET.fromstring(data, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as exc:
        raise UnsafeFileError(
            f"{path}: refused: the XML declares a DTD or entities ({type(exc).__name__}); "
            "URDF needs neither", path=str(path)) from None
    except Exception as exc:  # xml.etree.ElementTree.ParseError and friends
        from .errors import MalformedURDFError

        raise MalformedURDFError(f"{path}: not well-formed XML: {' '.join(str(exc).split())}", path=str(path),
                                 tag=None, element=None) from None


def _source_label(path: Path) -> str:
    """A path for reports: relative to the package's urdf folder, to example-robot-data's robots/ folder
    (``example-robot-data/...``, the same on every machine) or to the cwd, else the file name."""
    path = path.resolve()
    erd = example_robot_data_dir()
    bases = [(URDF_DIR, "urdf/")]
    if erd is not None:
        bases.append((erd.resolve(), "example-robot-data/"))
    bases.append((Path.cwd().resolve(), ""))
    for base, prefix in bases:
        try:
            return prefix + path.relative_to(base).as_posix()
        except ValueError:
            continue
    return path.name


def example_robot_data_dir() -> Path | None:
    """The ``robots/`` folder of the installed example-robot-data (it ships files, no loader)."""
    import sys

    candidates = []
    for entry in sys.path:
        if entry:
            candidates.append(Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots")
    candidates.append(Path(sys.prefix) / "share" / "example-robot-data" / "robots")
    for c in candidates:
        if c.is_dir():
            return c
    return None


#: example-robot-data names -> URDF path inside its robots/ folder: its fixed-base arms, every entry
#: checked against example-robot-data 6.0.0 (so101 and talos_left_arm load since links that are no rigid
#: body on their own are judged in their merged body; legged robots, hands, humanoids, mobile bases and
#: flying arms are not fixed-base arms). ``dynval robots`` loads each and says whether it loads, and why not.
EXAMPLE_ROBOTS: dict[str, str] = {
    "asr_twodof": "asr_twodof_description/urdf/TwoDofs.urdf",
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
    "double_pendulum_continuous": "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
    "double_pendulum_simple": "double_pendulum_description/urdf/double_pendulum_simple.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "so_arm100": "so_arm_description/urdf/so100.urdf",
    "so101": "so_arm_description/urdf/so101.urdf",
    "talos_left_arm": "talos_data/robots/talos_left_arm.urdf",
    "finger_edu": "finger_edu_description/robots/finger_edu.urdf",
    "baxter": "baxter_description/urdf/baxter.urdf",
    "ur3_gripper": "ur_description/urdf/ur3_gripper.urdf",
    "ur5_gripper": "ur_description/urdf/ur5_gripper.urdf",
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
    "z1": "z1_description/urdf/z1.urdf",
}


def resolve_robot(name_or_path: str | os.PathLike[str], *, model: str = "literal") -> tuple[Path, str]:
    """Turn a robot argument into (file, model label).

    Accepts a paper name (``paper-2r``, ``paper-6r2t``) with ``model``
    ``literal``/``uniform``, an example-robot-data name (``ur5``, ``panda``...), or a URDF path.

    Raises:
        UnknownRobotError: nothing of that name or path exists.
        SettingsError: an unknown model label for a paper arm.
    """

    text = os.fspath(name_or_path)
    key = text
    if key in PAPER_ROBOTS:
        files = PAPER_ROBOTS[key]
        if model not in files:
            raise SettingsError(f"unknown model {model!r} for {key}: choose one of {', '.join(files)}",
                                model=model)
        return URDF_DIR / files[model], model
    if text in EXAMPLE_ROBOTS:
        base = example_robot_data_dir()
        if base is None or not (base / EXAMPLE_ROBOTS[text]).is_file():
            raise UnknownRobotError(f"robot {text!r}: example-robot-data is not installed here", name=text)
        return base / EXAMPLE_ROBOTS[text], ""
    path = Path(text)
    check_name_length(path, error=UnknownRobotError, what="robot", name=text)
    if path.is_file():
        return path, ""
    if path.exists():
        raise UnknownRobotError(f"robot {text!r} is not a file", name=text)
    known = ", ".join([*PAPER_ROBOTS, *EXAMPLE_ROBOTS])
    raise UnknownRobotError(f"robot {text!r} is neither a URDF file nor a known name ({known})", name=text)


def _check_with_yourdfpy(path: Path, data: bytes) -> None:
    reading = read_urdf(data, label=path.name, path=str(path))  # yourdfpy's, or its stored reading of these bytes
    if not reading.joints and len(reading.links) > 1:
        raise ModelError(f"{path.name}: links but no joints", path=str(path))


def load_robot(robot: str | os.PathLike[str], *, model: str = "literal", closures: str | os.PathLike[str] | None = None,
               check: bool = True, strict: bool = False, rotor_inertia: bool = True,
               package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
               xacro_args: Mapping[str, str] | None = None, max_joints: int | None = None) -> Robot:
    """Load a robot by paper name, example-robot-data name, URDF or xacro path (fixed base).

    Args:
        robot: ``paper-2r`` / ``paper-6r2t`` / an example-robot-data name / a URDF or xacro file.
        model: ``literal`` or ``uniform`` (the paper's arms only; ignored otherwise).
        closures: an optional loop-closure file (YAML/JSON) beside the URDF; for the paper's
            6R2T arm the shipped ``*.closures.yaml`` is used automatically.
        check: run the yourdfpy cross-check (on by default).
        strict: refuse what is otherwise tolerated with a warning (an undeclared ``world`` link, a link
            that is no rigid body on its own although its merged body is: see :mod:`dynval.urdf_checks`).
        rotor_inertia: apply the file's rotor (reflected) inertias, rotor_inertia * gear_ratio^2 on the
            diagonal of M (Pinocchio's ``model.armature``; a ``<mimic>`` follower's as multiplier^2 times it
            on its leader's entry: :func:`rotor_armature`); False: the bare rigid bodies.
        package_dirs: package name -> folder, for a xacro file's ``$(find PKG)`` (with ``ROS_PACKAGE_PATH``;
            see :mod:`dynval.xacro_files`). xacro_args: a xacro file's ``$(arg NAME)`` values.
        max_joints: the most joints read (default :data:`~dynval.urdf_checks.MAX_JOINTS`).

    Returns:
        A frozen :class:`Robot`.

    Raises:
        ModelError (and subclasses): unreadable, unsafe or inconsistent URDF.
    """

    path, label = resolve_robot(robot, model=model)
    check_size(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ModelError(f"{path}: cannot read: {exc.strerror}", path=str(path)) from None
    data, undeclared = with_declared_prefixes(data)  # <sensor:camera> without xmlns:sensor (read as declared)
    check_xml_safe(data, path.name)
    sha = hashlib.sha256(data).hexdigest()

    expanded = expand_if_xacro(data, path, package_dirs=package_dirs, xacro_args=xacro_args)
    if expanded is not None:  # the file alone does not fix the robot: hash what it expands to
        data, more = with_declared_prefixes(expanded)
        undeclared = sorted({*undeclared, *more})
        check_xml_safe(data, path.name)
        sha = hashlib.sha256(data).hexdigest()
    limit = MAX_JOINTS if max_joints is None else int(max_joints)
    summary = check_urdf(data, path, strict=strict, max_joints=limit)  # urdf_checks.py
    if undeclared:
        said = ", ".join(f"{p}:" for p in undeclared)
        summary = dataclasses.replace(summary, warnings=(*summary.warnings, (
            f"the file uses the XML prefix{'es' if len(undeclared) > 1 else ''} {said} without declaring "
            f"{'them' if len(undeclared) > 1 else 'it'} (xmlns:...; ROS's urdfdom does not check): read as "
            "declared")))
    urdf = without_negative_limits(with_world_link(data) if summary.world else data)
    if check:
        _check_with_yourdfpy(path, urdf)
    import pinocchio as pin  # only now: a refused file is refused quickly

    try:
        with native_stderr_captured() as native:  # urdfdom prints C++ diagnostics on fd 2
            pmodel = _build_model(pin, urdf.decode("utf-8"), joints=len(summary.joints), mimic=bool(summary.mimics))
    except Exception as exc:
        detail = first_native_error(native[0] if native else "") or " ".join(str(exc).split())
        if "mimic joint is not in the kinematic tree" in detail:
            detail = _mimic_order_detail(summary)
        raise ModelError(f"{path.name}: Pinocchio cannot build a model: {detail}", path=str(path)) from None
    rotors = tuple(summary.rotors) if rotor_inertia else ()
    pmodel.armature[:] = rotor_armature(pmodel, rotors, summary.mimics)
    joint_names = tuple(str(n) for i, n in enumerate(pmodel.names) if i and pmodel.joints[i].nv)
    closure_path = Path(closures) if closures is not None else _default_closures(path)
    closure_decl: tuple[Any, ...] = ()
    if closure_path is not None:
        from .closures import load_closures  # only closed-loop arms need it

        closure_decl = tuple(load_closures(closure_path, pmodel))
    return Robot(name=str(pmodel.name), model_label=label, source=_source_label(path), sha256=sha, model=pmodel,
                 joint_names=joint_names, closures=closure_decl, path=path, urdf=urdf, summary=summary,
                 rotors=rotors, warnings=tuple(summary.warnings))


def held_mimics(model: Any, mimics: Sequence[Any]) -> tuple[Any, ...]:
    """The ``<mimic>`` couplings (:class:`~dynval.urdf_checks.Mimic`) Pinocchio's ``model`` holds (its follower
    a ``JointModelMimic``; a follower it made a joint of its own is no coupling)."""
    return tuple(m for m in mimics if model.existJointName(m.follower)
                 and model.joints[model.getJointId(m.follower)].shortname() == "JointModelMimic")


def rotor_coupling(model: Any, joint: str, mimics: Sequence[Any]) -> tuple[str, float]:
    """The coordinate whose rate drives ``joint`` in Pinocchio's ``model`` and the ratio of their rates:
    ``(joint, 1.0)`` for a joint of its own, ``(leader, multiplier)`` for a ``<mimic>`` follower the model
    couples (qd_follower = multiplier * qd_leader; a follower of a follower multiplies the ratios)."""
    coupled = {m.follower: m for m in held_mimics(model, mimics)}
    ratio, seen = 1.0, {joint}
    while joint in coupled:
        m = coupled[joint]
        joint, ratio = m.leader, ratio * float(m.multiplier)
        if joint in seen:  # a cycle of couplings: Pinocchio builds none, kept finite here all the same
            break
        seen.add(joint)
    return joint, ratio


def rotor_armature(model: Any, rotors: Sequence[Any], mimics: Sequence[Any] = ()) -> np.ndarray:
    """The diagonal the rotors add to Pinocchio's M (``model.armature``, (nv,), kg*m^2 for a revolute joint,
    kg for a prismatic one): each rotor's reflected inertia I = rotor_inertia * gear_ratio^2 on its joint's
    entry; a rotor on a ``<mimic>`` follower turns ``multiplier`` times as fast as the leader, so its kinetic
    energy 1/2 I (multiplier qd_leader)^2 adds multiplier^2 * I to the LEADER's entry (virtual work), summed
    with the leader's own rotor, never in place of it."""
    armature = np.zeros(int(model.nv))
    for r in rotors:
        source, ratio = rotor_coupling(model, r.joint, mimics)
        armature[int(model.joints[model.getJointId(source)].idx_v)] += ratio * ratio * float(r.reflected)
    return armature


def _build_model(pin: Any, text: str, *, joints: int, mimic: bool) -> Any:
    """``pin.buildModelFromXML`` on a thread whose stack is sized for ``joints`` (Pinocchio's parser
    recurses once per joint of a chain; see :data:`~dynval.urdf_checks.MAX_JOINTS`)."""
    import threading


    out: list[Any] = []
    failed: list[BaseException] = []

    def build() -> None:
        try:
            out.append(pin.buildModelFromXML(text, mimic=mimic))
        except BaseException as exc:  # handed to the caller's thread
            failed.append(exc)

    previous = threading.stack_size(parser_stack_bytes(joints))
    try:
        worker = threading.Thread(target=build, name="dynval-urdf-parser")
        worker.start()
    finally:
        threading.stack_size(previous)
    worker.join()
    if failed:
        raise failed[0]
    return out[0]


def _mimic_order_detail(summary: Any) -> str:
    return ("a <mimic> joint comes before the joint it follows in Pinocchio's depth-first order (it visits "
            "sibling joints sorted by name); Pinocchio builds a mimic joint only after its leader: "
            + ", ".join(f"{m.follower!r} follows {m.leader!r}" for m in summary.mimics)
            + " (renaming the joints so that each leader sorts first among siblings fixes it)")


def urdf_bytes(robot: Robot) -> bytes:
    """The URDF bytes the robot was built from: ``robot.urdf`` (what Pinocchio read), else its file read
    again (it must still hash to ``robot.sha256``).

    Raises:
        NotApplicableError: neither bytes nor a file behind the robot.
        ModelError: the file cannot be read, or changed since the robot was loaded.
    """
    if robot.urdf:
        return robot.urdf
    if robot.path is None:

        raise NotApplicableError(f"{robot.name}: no URDF behind the robot", robot=robot.name)
    try:
        data = Path(robot.path).read_bytes()
    except OSError as exc:
        raise ModelError(f"{robot.source}: cannot read: {exc.strerror}", path=robot.source) from None
    if hashlib.sha256(data).hexdigest() != robot.sha256:
        raise ModelError(f"{robot.source}: the file changed since the robot was loaded", path=robot.source)
    return data


def tree_model(robot: Robot) -> Any:
    """Pinocchio's model of the robot's URDF with every ``<mimic>`` follower a coordinate of its own (built
    with ``mimic=False``: the same joints in the same order, the same bodies; no armature), for the algorithms
    Pinocchio 4.1 does not run on mimic joints (``computeJointTorqueRegressor``). ``robot.model`` itself when
    it has no mimic joint."""
    if not robot.mimics:
        return robot.model
    import pinocchio as pin  # start-up time: as in load_robot

    text = urdf_bytes(robot).decode("utf-8")
    return _build_model(pin, text, joints=len(robot.summary.joints), mimic=False)


def tree_coordinates(robot: Robot, tree: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The samples q (N, nq), v and a (N, nv) of ``robot.model`` as coordinates of its :func:`tree_model`
    (every mimic follower a coordinate: q_f = multiplier q_l + offset, v_f = multiplier v_l, a_f likewise),
    and S (tree nv, nv) with v_tree = S v: a torque is S^T tau_tree, a mass matrix S^T M_tree S (virtual work).
    ``tree`` is ``robot.model`` (no mimic joint): the samples as they are and S = I.

    Raises:
        NotApplicableError: the tree model's joints are not the robot's, or a mimic joint of several coordinates.
    """
    model = robot.model
    if tree is model:
        return q, v, a, np.eye(model.nv)
    if list(tree.names) != list(model.names):
        raise NotApplicableError(f"{robot.name}: the model without mimic couplings has other joints "
                                 f"({', '.join(tree.names[1:])})", robot=robot.name)
    couplings = {m.follower: m for m in robot.mimics}
    n = len(q)
    qt, vt, at = np.zeros((n, tree.nq)), np.zeros((n, tree.nv)), np.zeros((n, tree.nv))
    select = np.zeros((tree.nv, model.nv))
    for j in range(1, model.njoints):
        jt, jm = tree.joints[j], model.joints[j]
        name = str(model.names[j])
        if name in couplings:
            c = couplings[name]
            lead = model.joints[model.getJointId(c.leader)]
            if jt.nq != 1 or jt.nv != 1:
                raise NotApplicableError(f"{robot.name}: mimic joint {name!r} has {jt.nq} coordinates (1 taken)",
                                         joint=name)
            qt[:, jt.idx_q] = c.multiplier * q[:, lead.idx_q] + c.offset
            for out, src in ((vt, v), (at, a)):
                out[:, jt.idx_v] = c.multiplier * src[:, lead.idx_v]
            select[jt.idx_v, lead.idx_v] = c.multiplier
            continue
        qt[:, jt.idx_q: jt.idx_q + jt.nq] = q[:, jm.idx_q: jm.idx_q + jm.nq]
        for out, src in ((vt, v), (at, a)):
            out[:, jt.idx_v: jt.idx_v + jt.nv] = src[:, jm.idx_v: jm.idx_v + jm.nv]
        select[jt.idx_v: jt.idx_v + jt.nv, jm.idx_v: jm.idx_v + jm.nv] = np.eye(jt.nv)
    return qt, vt, at, select


def _default_closures(path: Path) -> Path | None:
    for suffix in (".closures.yaml", ".closures.json"):
        candidate = path.with_name(path.stem + suffix)
        if candidate.is_file():
            return candidate
    return None


def with_gravity(model: Any, gravity: np.ndarray) -> Any:
    """A copy of ``model`` with ``gravity`` (m/s^2, world frame, 3-vector)."""
    import pinocchio as pin

    m = pin.Model(model)
    m.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    return m


@dataclass(frozen=True)
class KnownRobot:
    """A robot name dynval knows: ``kind`` (``paper`` or ``example-robot-data``), whether its file(s)
    are here, and where they are (relative to dynval's urdf folder or example-robot-data's robots/)."""

    name: str
    kind: str
    available: bool
    file: str


def load_status(name: str) -> str:
    """Whether a known name loads here: ``loads (N joints)``, or the one-line reason it does not."""
    try:
        robot = load_robot(name)
    except DynvalError as exc:
        return f"refused: {exc}"
    return f"loads ({robot.nv} joints" + (f", {len(robot.mimics)} mimic" if robot.mimics else "") + \
        (f", {len(robot.warnings)} warnings" if robot.warnings else "") + ")"


def known_robots() -> list[KnownRobot]:
    """Every name :func:`resolve_robot` accepts (besides file paths), the paper's arms first."""
    out = []
    for name, files in PAPER_ROBOTS.items():
        present = all((URDF_DIR / f).is_file() for f in files.values())
        out.append(KnownRobot(name, "paper", present, ", ".join(f"urdf/{f}" for f in files.values())))
    base = example_robot_data_dir()
    for name in sorted(EXAMPLE_ROBOTS):
        rel = EXAMPLE_ROBOTS[name]
        out.append(KnownRobot(name, "example-robot-data", base is not None and (base / rel).is_file(), rel))
    return out
