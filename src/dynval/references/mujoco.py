"""MuJoCo as a third engine: the ``mujoco`` reference (optional extra: ``pip install -e ".[mujoco]"``).

The robot's own URDF file is loaded into MuJoCo (``MjModel.from_xml_string``; mujoco is imported only
here, when the reference runs) and evaluated on the same samples:

* generalized forces ``tau = mj_inverse(q, qd, qdd) - J_p^T F`` (``qfrc_inverse``; the load F, N, world
  axes, at a frame's origin through MuJoCo's own point Jacobian ``mj_jac``), named as
  :func:`~dynval.quantities.generalized_force_series` names them;
* the kinetic energy ``T`` (J) from ``mj_energyVel``; for ``dynval compare`` also the mass matrix
  (``mj_fullM``, quantities ``M_i_j``) and the bias forces ``qfrc_bias = C qd + g`` (``h_i``).

Import quirks, handled so that MuJoCo models the machine Pinocchio and the Lagrangian model:

* meshes are not needed: ``<visual>``, ``<collision>``, ``<gazebo>`` and ``<transmission>`` elements are
  stripped before MuJoCo sees the file;
* ``<mujoco><compiler fusestatic="false" discardvisual="true" balanceinertia="false"
  inertiafromgeom="false"/></mujoco>`` is added: links behind fixed joints stay bodies (their frames
  can carry the load), inertias are the URDF's (never recomputed from geometry nor "balanced");
* inertia frames: MuJoCo stores each body's inertia in its principal axes (``body_iquat``); that is
  the URDF's inertia rotated, not changed (round-off of the eigen-decomposition only);
* joint damping and friction (``<dynamics>``) and springs are set to zero and MuJoCo's constraints
  are disabled (joint limits, contacts): Pinocchio's RNEA and the Lagrangian have none of them; the
  armature is the robot's rotor (reflected) inertia where the URDF gives one (``Robot.rotors``), else 0;
* a ``<mimic>`` joint: MuJoCo reads it as a joint equality q_f = a0 + a1 q_leader (its own reading of
  the file); the follower is set from its leader and the results are projected on the independent
  coordinates by virtual work, tau = S^T qfrc, M = S^T M_mj S, h = S^T qfrc_bias (qvel = S v), as
  Pinocchio's mimic joints and the Lagrangian do; any other equality makes the reference not applicable;
* gravity is the study's; continuous joints enter as the angle ``atan2(sin, cos)`` of Pinocchio's
  ``(cos, sin)``; joints are matched by name (MuJoCo's dof order is its own).

A closed-loop arm, or a URDF MuJoCo refuses (e.g. an inertia that violates the triangle inequality),
is ``not applicable`` with MuJoCo's reason. MuJoCo's own warnings (its compiler's, e.g. a joint with equal
lower and upper limits, and its runtime's) are said as dynval's (:class:`~dynval.errors.EngineWarning`,
one ``dynval: warning: mujoco: ...`` line each): MuJoCo's default handler would print them on stdout and
append them to a ``MUJOCO_LOG.TXT`` in the user's working folder.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ..errors import EngineWarning, NotApplicableError, SettingsError
from ..metrics import Series
from ..quantities import bias_series, energy_coordinates, generalized_force_series, joint_force_units, matrix_series
from ..robots import Robot, check_xml_safe, urdf_bytes
from ..settings import Settings
from ..trajectories import Samples

CONVENTIONS = (
    "`mujoco`: the same URDF loaded into MuJoCo (meshes stripped; fusestatic, balanceinertia and "
    "inertiafromgeom off; joint damping, friction, springs zero and constraints - limits, contacts - disabled, "
    "as Pinocchio and the Lagrangian have none; armature = the URDF's rotor inertia, else zero; a mimic joint "
    "set from its leader and the results projected on the independent coordinates, S^T qfrc, S^T M S): tau "
    "from mj_inverse minus J^T F (mj_jac), M from mj_fullM, h from qfrc_bias, T from mj_energyVel.",
)
COMPILER = {"fusestatic": "false", "discardvisual": "true", "balanceinertia": "false", "inertiafromgeom": "false"}
STRIP = ("visual", "collision")
STRIP_TOP = ("gazebo", "transmission")


def available() -> bool:
    """True when the ``mujoco`` package can be imported."""
    import importlib.util

    return importlib.util.find_spec("mujoco") is not None


@contextmanager
def said_as_dynval(mujoco: Any, label: str) -> Iterator[None]:
    """Run a block with MuJoCo's warning handler replaced: what MuJoCo warns meanwhile is said afterwards as
    :class:`~dynval.errors.EngineWarning` (``mujoco: LABEL: MESSAGE``, each distinct message once, in the
    order heard), not written to stdout and ``MUJOCO_LOG.TXT`` in the working folder. The previous handler
    (MuJoCo's default: None) is put back, also when the block raises. The handler is process-wide: MuJoCo
    is called from one thread at a time here."""
    heard: list[str] = []

    def hear(message: str) -> None:
        heard.append(" ".join(str(message).split()))

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(hear)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)
        for message in dict.fromkeys(heard):
            warnings.warn(f"mujoco: {label}: {message}", EngineWarning, stacklevel=3)


def prepared_urdf(data: bytes, *, label: str = "URDF") -> tuple[str, dict[str, str]]:
    """The URDF text MuJoCo is given (module docstring), and joint name -> child link (every joint).

    Raises:
        UnsafeFileError, ModelError: as :func:`~dynval.robots.check_xml_safe`.
    """
    check_xml_safe(data, label)
    root = ET.fromstring(data)
    for element in list(root):
        if element.tag in STRIP_TOP or element.tag == "mujoco":
            root.remove(element)
    for link in root.findall("link"):
        for tag in STRIP:
            for element in link.findall(tag):
                link.remove(element)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", COMPILER)
    children = {}
    for joint in root.findall("joint"):
        child = joint.find("child")
        if child is not None and joint.get("name"):
            children[joint.get("name")] = child.get("link", "")
    return ET.tostring(root, encoding="unicode"), children


@dataclass(frozen=True, eq=False)
class Engine:
    """A robot's MuJoCo model and how its coordinates map to Pinocchio's (by joint name).

    ``qpos``, ``dof``, ``pin_q``, ``pin_v``, ``continuous``: per independent joint (Pinocchio's). ``follow``:
    per MuJoCo joint that an equality couples to another (a ``<mimic>``, as MuJoCo's own URDF reader
    makes it: q_f = a0 + a1 q_leader), (qpos, dof, index of its leader in the lists above, a0, a1).
    ``select`` (MuJoCo nv, Pinocchio nv): S with qvel = S v, so tau = S^T qfrc, M = S^T M_mj S.
    """

    model: Any
    qpos: tuple[int, ...]
    dof: tuple[int, ...]
    pin_q: tuple[int, ...]
    pin_v: tuple[int, ...]
    continuous: tuple[bool, ...]
    children: dict[str, str]
    nv: int
    follow: tuple[tuple[int, int, int, float, float], ...] = ()
    select: Any = None

    def body(self, frame: str) -> int:
        """The MuJoCo body of a Pinocchio frame name (a link, or a joint: its child link).

        Raises:
            SettingsError: no such link or joint.
        """
        import mujoco

        for name in (frame, self.children.get(frame)):
            if name:
                bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
                if bid >= 0:
                    return int(bid)
        raise SettingsError(f"mujoco: no body for the load frame {frame!r}", frame=frame)


_ENGINES: dict[tuple[Any, ...], Engine] = {}


def engine(robot: Robot) -> Engine:
    """The MuJoCo model of ``robot``'s URDF file (cached per file hash).

    Raises:
        NotApplicableError: mujoco not installed, a closed-loop arm, a URDF MuJoCo refuses.
        ModelError: the file changed since the robot was loaded.
    """
    if not available():
        raise NotApplicableError("the optional extra mujoco is not installed (pip install -e \".[mujoco]\")")
    if robot.closures:
        raise NotApplicableError(f"{robot.name}: closed loops are not modelled in the mujoco reference",
                                 robot=robot.name)
    key = (robot.sha256, robot.joint_names, tuple(robot.rotors))
    if key in _ENGINES:
        return _ENGINES[key]
    import mujoco

    data = urdf_bytes(robot)  # NotApplicableError without a URDF behind the robot
    text, children = prepared_urdf(data, label=Path(robot.path).name if robot.path else robot.source)
    try:
        with said_as_dynval(mujoco, robot.source):
            model = mujoco.MjModel.from_xml_string(text)
    except Exception as exc:  # mujoco raises ValueError with its compiler's message
        raise NotApplicableError(f"{robot.source}: MuJoCo cannot load it: {' '.join(str(exc).split())}",
                                 robot=robot.name) from None
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    model.dof_damping[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    model.dof_armature[:] = 0.0
    model.jnt_stiffness[:] = 0.0
    pmodel = robot.model
    for r in robot.rotors:  # the rotor (reflected) inertia, as MuJoCo's armature
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, r.joint)
        if jid >= 0:
            model.dof_armature[int(model.jnt_dofadr[jid])] = r.reflected
    qpos, dof, pin_q, pin_v, cont = [], [], [], [], []
    for name in robot.joint_names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            raise NotApplicableError(f"{robot.source}: MuJoCo has no joint {name!r}", robot=robot.name)
        pj = pmodel.joints[pmodel.getJointId(name)]
        kind = int(model.jnt_type[jid])
        if kind not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            raise NotApplicableError(f"{robot.source}: joint {name!r} is not a hinge or slide in MuJoCo",
                                     robot=robot.name)
        qpos.append(int(model.jnt_qposadr[jid]))
        dof.append(int(model.jnt_dofadr[jid]))
        pin_q.append(int(pj.idx_q))
        pin_v.append(int(pj.idx_v))
        cont.append(int(pj.nq) == 2)
    follow = _couplings(mujoco, model, robot, dof)
    if model.nv != pmodel.nv + len(follow):
        raise NotApplicableError(f"{robot.source}: MuJoCo made {model.nv} degrees of freedom, Pinocchio "
                                 f"{pmodel.nv}" + (f" and {len(follow)} coupled" if follow else ""), robot=robot.name)
    select = np.zeros((model.nv, pmodel.nv))
    select[dof, pin_v] = 1.0
    for _, d, leader, _, a1 in follow:
        select[d, pin_v[leader]] = a1
    out = Engine(model, tuple(qpos), tuple(dof), tuple(pin_q), tuple(pin_v), tuple(cont), children, int(pmodel.nv),
                 follow, select)
    _ENGINES[key] = out
    return out


def _couplings(mujoco: Any, model: Any, robot: Robot, dof: list[int]) -> tuple[tuple[int, int, int, float, float], ...]:
    """MuJoCo's joint equalities (its reading of the URDF's ``<mimic>``) as (qpos, dof, leader's index in
    ``dof``, a0, a1); each must couple a follower that is no Pinocchio coordinate to one that is, by a
    polynomial of degree 1, and Pinocchio must hold the same follower as a mimic joint.

    Raises:
        NotApplicableError: any other equality (this reference would have to model it).
    """
    names = set(robot.joint_names)
    mimics = {m.follower for m in robot.mimics}
    out = []
    for i in range(model.neq):
        follower = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.eq_obj1id[i]))
        leader = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.eq_obj2id[i]))
        poly = np.asarray(model.eq_data[i][:5], dtype=float)
        if int(model.eq_type[i]) != int(mujoco.mjtEq.mjEQ_JOINT) or follower not in mimics or leader not in names \
                or np.any(poly[2:] != 0):
            raise NotApplicableError(f"{robot.source}: MuJoCo holds an equality ({follower} on {leader}) that is not "
                                     "Pinocchio's mimic coupling: not modelled here", robot=robot.name)
        jid, lid = int(model.eq_obj1id[i]), int(model.eq_obj2id[i])
        out.append((int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid]), dof.index(int(model.jnt_dofadr[lid])),
                    float(poly[0]), float(poly[1])))
    return tuple(out)


def _full_matrix(mujoco, model, data, dst: np.ndarray) -> None:
    try:
        mujoco.mj_fullM(model, data, dst)  # mujoco >= 4
    except TypeError:
        mujoco.mj_fullM(model, dst, data.qM)  # mujoco 3


def evaluate(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, settings: Settings,
             defined: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """tau (N, nv), M (N, nv, nv), h = C qd + g (N, nv), T (N,) by MuJoCo, in Pinocchio's order (SI).

    tau is zero where ``defined`` is False (the caller marks it undefined).
    """
    eng = engine(robot)  # NotApplicableError first when the extra is not installed
    import mujoco

    model = eng.model
    model.opt.gravity[:] = settings.gravity_vector
    data = mujoco.MjData(model)
    n = len(q)
    defined = np.ones(n, dtype=bool) if defined is None else np.asarray(defined, bool)
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    a = np.asarray(a, dtype=float)
    tau = np.zeros((n, eng.nv))
    mass = np.zeros((n, eng.nv, eng.nv))
    bias = np.zeros((n, eng.nv))
    energy = np.zeros(n)
    full = np.zeros((model.nv, model.nv))
    body = eng.body(settings.load.frame) if settings.load is not None else None
    force = settings.load_force
    jacp = np.zeros((3, model.nv))
    dof = list(eng.dof)
    pin_v = list(eng.pin_v)
    with said_as_dynval(mujoco, robot.source):  # its warnings as dynval's, no MUJOCO_LOG.TXT
        for i in range(n):
            for qa, pq, cont in zip(eng.qpos, eng.pin_q, eng.continuous):
                data.qpos[qa] = np.arctan2(q[i, pq + 1], q[i, pq]) if cont else q[i, pq]
            data.qvel[dof] = v[i, pin_v]
            data.qacc[dof] = a[i, pin_v] if defined[i] else 0.0
            for qa, d, lead, a0, a1 in eng.follow:  # q_f = a0 + a1 q_leader; its rates a1 times the leader's
                data.qpos[qa] = a0 + a1 * data.qpos[eng.qpos[lead]]
                data.qvel[d] = a1 * data.qvel[dof[lead]]
                data.qacc[d] = a1 * data.qacc[dof[lead]]
            mujoco.mj_inverse(model, data)
            mujoco.mj_energyVel(model, data)
            _full_matrix(mujoco, model, data, full)
            energy[i] = data.energy[1]
            if eng.follow:  # virtual work on the coupled coordinates: S^T (.) and S^T M S
                S = eng.select
                mass[i] = S.T @ full @ S
                bias[i] = S.T @ data.qfrc_bias
            else:
                mass[i][np.ix_(pin_v, pin_v)] = full[np.ix_(dof, dof)]
                bias[i, pin_v] = data.qfrc_bias[dof]
            if defined[i]:
                generalized = np.array(data.qfrc_inverse)
                if body is not None:
                    mujoco.mj_jac(model, data, jacp, None, data.xpos[body].copy(), body)
                    generalized = generalized - jacp.T @ force
                if eng.follow:
                    tau[i] = eng.select.T @ generalized
                else:
                    tau[i, pin_v] = generalized[dof]
    return {"tau": tau, "M": mass, "h": bias, "T": energy}


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``mujoco`` reference: generalized forces and T, as the ``lagrange`` reference names them; the
    mass-matrix entries and bias forces too when the study asks for families ``M``, ``h``."""
    out = evaluate(robot, samples.q, samples.v, samples.a, settings=settings, defined=samples.a_defined)
    why = "" if samples.a_defined.all() else "the acceleration is an impulse there (no finite torque)"
    units = joint_force_units(robot.model)
    series = generalized_force_series(samples, out["tau"], source="mujoco", defined=samples.a_defined,
                                      why_undefined=why, units=units)
    series.append(Series(quantity="T", unit="J", source="mujoco", variant="", sampling=samples.sampling,
                         coordinates=energy_coordinates(samples), k=samples.k, t=samples.t, values=out["T"]))
    if settings.wants("M", default=False):
        series += matrix_series(samples, out["M"], source="mujoco", units=units)
    if settings.wants("h", default=False):
        series += bias_series(samples, out["h"], source="mujoco", units=units)
    return series
