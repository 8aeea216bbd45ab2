"""Batched rigid-body quantities over many samples, without a Python loop per sample.

Everything here is built on Pinocchio's ``rneaInParallel`` (RNEA over column-stacked samples in C++),
using three identities of inverse dynamics tau = RNEA_g(q, v, a) = M(q) a + C(q, v) v + g(q):

* mass-matrix products: with gravity off, RNEA_0(q, 0, x) = M(q) x, so T = 1/2 v . RNEA_0(q, 0, v)
  (kinetic energy, J) and column j of M(q) is RNEA_0(q, 0, e_j);
* a constant world force F (N) at the origin of a frame: its generalized force is J(q)^T F, and the
  torque that balances it, -J(q)^T F, is exactly the static torque that holds a point mass of 1 kg at
  that point under a "gravity" F (m/s^2) in a model with every other inertia zero:
  tau_load(q) = RNEA_load(q, 0, 0).

Arrays are (N, nq) / (N, nv) in and out (samples along the first axis, Pinocchio's joint order);
units SI (N*m for revolute joints, N for prismatic ones).

Cost: one ``rneaInParallel`` pass per quantity (torques, load, M v), each costing about what Pinocchio's
RNEA costs per joint and sample; no copies: a C-ordered (N, nv) array is passed as its transposed view,
which is the column-stacked (nv, N) array Pinocchio reads, and the result is written in place into a
C-ordered (N, nv) array the same way. Threads: :func:`default_threads` (``$DYNVAL_THREADS``, else one),
fewer for small batches; the numbers do not depend on it (each sample is its own RNEA). One thread is the
default because on a machine whose cores are busy (other processes, a sweep's workers, figure workers)
Pinocchio's OpenMP threads wait for each other and a call gets slower, not faster (measured in
``benchmarks/``: 2.5x slower at 10^4 samples on a loaded 2-core machine).
"""

from __future__ import annotations

import os

import numpy as np

#: A batched call uses at most one thread per this many samples (starting threads costs more below).
MIN_SAMPLES_PER_THREAD = 8192
#: The most threads a batched call uses by default.
MAX_THREADS = 8


def default_threads() -> int:
    """Threads of the batched calls: ``$DYNVAL_THREADS`` if set (a whole number >= 1, at most
    :data:`MAX_THREADS`), else 1 (module docstring)."""
    env = os.environ.get("DYNVAL_THREADS", "").strip()
    try:
        return max(1, min(int(env), MAX_THREADS)) if env else 1
    except ValueError:
        return 1


def available_cpus() -> int:
    """The CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def batch_threads(n: int, threads: int | None = None) -> int:
    """The threads a batch of ``n`` samples runs on: ``threads`` (default :func:`default_threads`), at most
    one per :data:`MIN_SAMPLES_PER_THREAD` samples, at least 1."""
    t = default_threads() if threads is None else max(1, int(threads))
    return max(1, min(t, n // MIN_SAMPLES_PER_THREAD))


def _columns(x: np.ndarray) -> np.ndarray:
    """(N, n) -> the column-stacked (n, N) view Pinocchio's batched calls take (no copy for C-ordered input)."""
    return np.ascontiguousarray(x, dtype=float).T


def rnea_batch(model, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, threads: int | None = None,
               out: np.ndarray | None = None, pool=None) -> np.ndarray:
    """RNEA on every sample (N, nv), gravity as set in ``model``.

    ``threads``: see :func:`batch_threads`. ``out``: a C-ordered float (N, nv) array to write into
    (returned); default a new one. ``pool``: a ``pin.ModelPool`` of ``model`` to reuse (one thread then),
    default a new one per call.
    """
    return _in_parallel("rneaInParallel", model, q, v, a, threads=threads, out=out, pool=pool)


def has_mimic(model) -> bool:
    """True when a Pinocchio model holds mimic joints, which Pinocchio 4.1's ABA, ``abaInParallel`` and
    ``computeKineticEnergy`` do not take (``aba`` raises; ``abaInParallel`` crashes the process, SIGSEGV)."""
    return any(j.shortname() == "JointModelMimic" for j in model.joints)


def aba_batch(model, q: np.ndarray, v: np.ndarray, tau: np.ndarray, *, threads: int | None = None,
              pool=None) -> np.ndarray:
    """ABA on every sample (N, nv): the joint accelerations under tau (N, nv), gravity as set in ``model``
    (``threads``, ``pool``: as :func:`rnea_batch`). A model with mimic joints solves M(q) a = tau - h(q, v)
    instead (M by CRBA per sample, h = RNEA(q, v, 0): :func:`has_mimic`)."""
    if has_mimic(model) and len(q):
        bias = rnea_batch(model, q, v, np.zeros((len(q), model.nv)), threads=threads, pool=pool)
        rhs = np.asarray(tau, dtype=float) - bias
        return np.linalg.solve(mass_matrices(model, q), rhs[:, :, None])[:, :, 0]
    return _in_parallel("abaInParallel", model, q, v, tau, threads=threads, out=None, pool=pool)


def _in_parallel(call: str, model, q: np.ndarray, v: np.ndarray, x: np.ndarray, *, threads: int | None,
                 out: np.ndarray | None, pool) -> np.ndarray:
    """One of Pinocchio's batched calls (``rneaInParallel``, ``abaInParallel``) on (N, nq), (N, nv), (N, nv)."""
    import pinocchio as pin

    n = len(q)
    if out is None:
        out = np.empty((n, model.nv))
    elif out.shape != (n, model.nv) or out.dtype != np.float64 or not out.flags.c_contiguous:
        raise ValueError(f"out must be a C-ordered float64 array of shape {(n, model.nv)}")
    if n == 0:
        return out
    t = 1 if pool is not None else batch_threads(n, threads)
    pool = pool if pool is not None else pin.ModelPool(model, t)
    getattr(pin, call)(t, pool, _columns(q), _columns(v), _columns(x), out.T)
    return out


def zero_gravity(model):
    """A copy of ``model`` with gravity off."""
    import pinocchio as pin

    m = pin.Model(model)
    m.gravity = pin.Motion.Zero()
    return m


def load_model(model, frame: str, force: np.ndarray):
    """The point-mass model whose static RNEA is the torque balancing ``force`` (N, world) at ``frame``.

    Every inertia of ``model`` is set to zero except a 1 kg point at the frame's origin on its parent
    joint, and gravity is set to ``force`` (so the "weight" of that point is the load).
    """
    import pinocchio as pin

    m = pin.Model(model)
    fid = m.getFrameId(frame)
    f = m.frames[fid]
    for j in range(m.njoints):
        m.inertias[j] = pin.Inertia.Zero()
    m.inertias[f.parentJoint] = pin.Inertia(1.0, f.placement.translation.copy(), np.zeros((3, 3)))
    m.gravity = pin.Motion(np.asarray(force, dtype=float), np.zeros(3))
    return m


def load_torques(model, q: np.ndarray, *, frame: str, force: np.ndarray, threads: int | None = None) -> np.ndarray:
    """-J(q)^T F per sample (N, nv): the joint torques that balance a world force F at ``frame``."""
    n = len(q)
    lm = load_model(model, frame, force)
    zeros = np.zeros((n, model.nv))
    return rnea_batch(lm, q, zeros, zeros, threads=threads)


def mass_times(model, q: np.ndarray, x: np.ndarray, *, threads: int | None = None) -> np.ndarray:
    """M(q) x per sample (N, nv), from RNEA_0(q, 0, x) (gravity off; ``x`` (N, nv))."""
    return rnea_batch(zero_gravity(model), q, np.zeros((len(q), model.nv)), x, threads=threads)


def kinetic_energy(model, q: np.ndarray, v: np.ndarray, *, threads: int | None = None) -> np.ndarray:
    """T = 1/2 v^T M(q) v per sample (J), from RNEA_0(q, 0, v) = M(q) v."""
    v = np.asarray(v, dtype=float)
    return 0.5 * np.einsum("ij,ij->i", v, mass_times(model, q, v, threads=threads))


# --- forces transmitted by joints ---------------------------------------------------------------
#
# The force that joint j transmits from its parent body to its child body is what a joint with no motion
# placed just before it would carry: a translation joint ("probe") at joint j's placement, with q = 0,
# v = 0, a = 0, does not change the motion of anything, and RNEA's generalized force of its three
# coordinates is that force, in the probe's axes (the parent body's axes turned by joint j's placement).
# Its world axes need the parent body's rotation, a product of the ancestors' joint rotations.

#: Joint types whose rotation :func:`_joint_rotations` can write (revolute about x, y, z; prismatic).
_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


def _parent_rotations(model, q: np.ndarray, joint: int) -> np.ndarray | None:
    """World rotation (N, 3, 3) of joint ``joint``'s probe frame (parent body's frame times the joint's
    placement), or None when an ancestor's joint type is not one of :data:`_AXES` / prismatic."""
    chain = []
    j = int(model.parents[joint])
    while j > 0:
        chain.append(j)
        j = int(model.parents[j])
    n = len(q)
    rot = np.broadcast_to(np.eye(3), (n, 3, 3))
    for j in reversed(chain):
        kind = model.joints[j].shortname()
        rot = rot @ np.asarray(model.jointPlacements[j].rotation)
        if kind in _AXES:
            angle = q[:, int(model.joints[j].idx_q)]
            c, s = np.cos(angle), np.sin(angle)
            r = np.zeros((n, 3, 3))
            i = _AXES[kind]
            a, b = (i + 1) % 3, (i + 2) % 3  # cyclic: Rx, Ry, Rz by the right-hand rule
            r[:, i, i] = 1.0
            r[:, a, a], r[:, a, b], r[:, b, a], r[:, b, b] = c, -s, s, c
            rot = rot @ r
        elif kind not in _PRISMATIC:
            return None
    return rot @ np.asarray(model.jointPlacements[joint].rotation)


def probe_model(model, joints) -> tuple:
    """A copy of ``model`` with a zero-motion translation joint before each joint id in ``joints``.

    Returns (probed model, q columns of the original joints' coordinates, v columns of them, v columns of
    each probe (3 per joint, in ``joints`` order)). Frames are copied (same names, parents mapped), gravity kept.
    """
    import pinocchio as pin

    joints = [int(j) for j in joints]
    new = pin.Model()
    new.name = model.name
    new.gravity = model.gravity
    ids = {0: 0}
    probes = {}
    for j in range(1, model.njoints):
        parent, placement = ids[int(model.parents[j])], model.jointPlacements[j]
        if j in joints:
            probes[j] = new.addJoint(parent, pin.JointModelTranslation(), placement, f"probe:{model.names[j]}")
            parent, placement = probes[j], pin.SE3.Identity()
        ids[j] = new.addJoint(parent, model.joints[j], placement, str(model.names[j]))
        new.appendBodyToJoint(ids[j], model.inertias[j], pin.SE3.Identity())
    for f in list(model.frames)[1:]:
        if not new.existFrame(f.name):
            new.addFrame(pin.Frame(f.name, ids[int(f.parentJoint)], f.placement, f.type), False)
    q_cols = np.concatenate([np.arange(new.joints[ids[j]].idx_q, new.joints[ids[j]].idx_q + model.joints[j].nq)
                             for j in range(1, model.njoints)]).astype(int)
    v_cols = np.concatenate([np.arange(new.joints[ids[j]].idx_v, new.joints[ids[j]].idx_v + model.joints[j].nv)
                             for j in range(1, model.njoints)]).astype(int)
    probe_cols = [np.arange(new.joints[probes[j]].idx_v, new.joints[probes[j]].idx_v + 3) for j in joints]
    return new, q_cols, v_cols, probe_cols


def torques_and_joint_forces(model, q: np.ndarray, v: np.ndarray, a: np.ndarray, joints, *,
                             load: tuple[str, np.ndarray] | None = None,
                             threads: int | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """Joint torques (N, nv) with gravity (as set in ``model``) and a load, and the force (N, len(joints), 3;
    N, world axes) that each joint in ``joints`` transmits from its parent body to its child body, batched.

    ``load``: (frame, force): a constant world force (N) at a frame's origin (tau gets -J^T F, as
    :func:`load_torques`; the forces include its share). Returns None when a joint on the way to a probed
    joint is of a type whose rotation is not written here, or when the model has mimic joints (the probed
    copy does not carry the coupling: the Panda's finger gave torques off by 0.27 N*m); the caller then
    loops over the samples.
    """
    if has_mimic(model):
        return None
    rotations = [_parent_rotations(model, np.asarray(q, dtype=float), j) for j in joints]
    if any(r is None for r in rotations):
        return None
    new, q_cols, v_cols, probe_cols = probe_model(model, joints)
    n = len(q)
    qq, vv, aa = np.zeros((n, new.nq)), np.zeros((n, new.nv)), np.zeros((n, new.nv))
    qq[:, q_cols], vv[:, v_cols], aa[:, v_cols] = q, v, a
    out = rnea_batch(new, qq, vv, aa, threads=threads)
    if load is not None:
        out += rnea_batch(load_model(new, load[0], load[1]), qq, np.zeros_like(vv), np.zeros_like(aa), threads=threads)
    forces = np.stack([np.einsum("nij,nj->ni", r, out[:, cols]) for r, cols in zip(rotations, probe_cols)], axis=1)
    return out[:, v_cols], forces


def mass_matrices(model, q: np.ndarray) -> np.ndarray:
    """M(q) per sample, (N, nv, nv), full and symmetric (kg*m^2 / kg for revolute / prismatic joints): one
    ``pin.crba`` per sample, completed from its upper triangle (pin 4.1.0 fills both triangles, older releases
    only the upper one). CRBA takes mimic joints. One CRBA costs about what one RNEA does, so this loop is
    ~nv times cheaper than M's columns from nv batched RNEA passes (the Panda: 0.5 against 2.7 ms for 101
    samples), although it is a Python loop."""
    import pinocchio as pin

    data = model.createData()
    q = np.asarray(q, dtype=float)
    out = np.empty((len(q), model.nv, model.nv))
    for i in range(len(q)):
        out[i] = pin.crba(model, data, q[i])
    upper = np.triu(out)
    return upper + np.swapaxes(np.triu(out, 1), 1, 2)


__all__ = ["has_mimic", "aba_batch", "rnea_batch", "load_torques", "kinetic_energy", "mass_matrices", "mass_times", "zero_gravity", "load_model",
           "default_threads", "batch_threads", "available_cpus", "probe_model", "torques_and_joint_forces"]
