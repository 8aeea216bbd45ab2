"""The generated dynamics of one URDF (:class:`LagrangeModel`), and its binding to a robot's q/v layout
(:class:`Bound`): SI units, Pinocchio's joint order on the outside, the URDF's coordinate order inside."""

from __future__ import annotations

import functools
import hashlib
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...blocks import blocks
from ...errors import ModelError, NotApplicableError, SettingsError
from ...quantities import energy_coordinates  # noqa: F401  (re-exported for the loops module)
from ...robots import Robot, urdf_bytes
from ...settings import Settings
from .cache import CacheUnavailable, _compile, cache_dir, cache_key, read_entry, signing_key, warn, write_entry
from .codegen import generate_source
from .tree import Tree, link_of, parse_urdf

# --------------------------------------------------------------------------------------------------
# The model: generated functions for one URDF
# --------------------------------------------------------------------------------------------------

#: The generated code on bounded inputs (finite URDF numbers, samples within dynval.limits) cannot overflow or
#: divide by zero: if it does, that is a defect, raised (FloatingPointError) rather than a numpy warning and a
#: non-finite torque (underflow to zero is harmless and stays quiet).
_DEFECT_IF_NOT_FINITE = np.errstate(over="raise", invalid="raise", divide="raise", under="ignore")


@dataclass(frozen=True, eq=False)
class LagrangeModel:
    """The generated dynamics of one URDF, in the URDF's own coordinate order (``tree.coordinates``).

    Attributes:
        tree: the parsed URDF. key: cache key. sha256: of the URDF bytes.
        cache: how the code was obtained: ``memory``, ``disk``, ``generated (written)``,
            ``regenerated (entry refused: WHY; written)``, ``generated (not written: WHY)``.
        generation_s: seconds spent deriving (0.0 when loaded from a cache); not written to reports.
    """

    tree: Tree
    key: str
    sha256: str
    namespace: dict[str, Any] = field(repr=False)
    cache: str = ""
    generation_s: float = 0.0

    @property
    def n(self) -> int:
        return len(self.tree.coordinates)

    @_DEFECT_IF_NOT_FINITE
    def dynamics(self, c: np.ndarray, s: np.ndarray, x: np.ndarray, qd: np.ndarray,
                 gravity: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M (N, n, n), C(q, qd) qd (N, n) and g(q) (N, n) (SI; the URDF's coordinate order).

        The generated code is per sample, evaluated on cache-sized blocks of samples (:func:`_evaluate`).
        """

        return _evaluate(self.namespace, "dynamics", (c, s, x, qd), np.asarray(gravity, dtype=float))

    @_DEFECT_IF_NOT_FINITE
    def frame(self, link: str, c: np.ndarray, s: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World origin (N, 3) of ``link`` (m) and its Jacobian d p / d q (N, 3, n).

        Column k: ``z_k x (p - o_k)`` for a rotational ancestor coordinate k (world axis z_k through
        the joint origin o_k), ``z_k`` for a prismatic one, zero for the others.
        """
        P, Z, O = _evaluate(self.namespace, "kinematics", (c, s, x), samples_last=True)
        p = P[self.namespace["LINKS"].index(link)]
        J = np.zeros((3, self.n, p.shape[1]))
        for k in self.namespace["CHAINS"][link]:
            if self.tree.kinds[k] == "prismatic":
                J[:, k] = Z[k]
            else:
                _cross(Z[k], p - O[k], J[:, k])
        return np.ascontiguousarray(p.T), np.ascontiguousarray(J.transpose(2, 0, 1))

    @_DEFECT_IF_NOT_FINITE
    def points(self, c: np.ndarray, s: np.ndarray, x: np.ndarray, qd: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The point links' origins (``namespace["POINTS"]`` order; see :func:`generate_source`):
        P (N, np, 3) m, R (N, np, 3, 3), J (N, np, 3, n) and convective acceleration A (N, np, 3) m/s^2.

        Raises:
            NotApplicableError: the model was generated without points.
        """
        if not self.namespace.get("POINTS"):
            raise NotApplicableError("this lagrange model was generated without point links")
        return _evaluate(self.namespace, "points", (c, s, x, qd))


#: The most memory (bytes) the generated code's scratch rows take in one call (its blocks of samples are as large
#: as this allows: a Panda's 1156 rows, 128 MiB: 14500 samples).
SCRATCH_BYTES = 128 * 2**20
#: ... but blocks of at least this many samples.
_MIN_BLOCK = 1024


def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """``out = a x b`` for arrays (3, N) (the samples last), with ``np.cross``'s operations (a1 b2 - a2 b1, ...)."""
    tmp = np.empty_like(out[0])
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.multiply(a[j], b[k], out=out[i])
        np.subtract(out[i], np.multiply(a[k], b[j], out=tmp), out=out[i])


def _evaluate(namespace: dict[str, Any], name: str, per_sample: tuple[np.ndarray, ...], *rest: Any,
              samples_last: bool = False) -> tuple[np.ndarray, ...]:
    """The outputs (N, ...) of the generated function ``name`` (see :func:`generate_source`) at the samples
    ``per_sample`` (arrays (N, n); ``rest``: the same for all samples), C-ordered; ``samples_last``: as the
    code computes them, (..., N).

    The generated code computes with the samples last (inputs, outputs and its scratch rows contiguous per
    value: one numpy call per operation, into preallocated rows), on equal blocks of samples, as few as
    :data:`SCRATCH_BYTES` allows (each block costs a numpy call per operation: for a Panda's 16000 about 25 ms,
    measured on a loaded 2-core machine, 2.5 us per sample of a 10^4-sample block); the scratch rows are
    allocated once per call, not per block (each fresh page of memory costs a page fault).
    """
    fn, rows, shapes = namespace[name], namespace["ROWS"][name], namespace["SHAPES"][name]
    n = len(per_sample[0])
    inputs = [np.ascontiguousarray(np.asarray(a, dtype=float).T) for a in per_sample]
    outputs = [np.zeros(tuple(shape) + (n,)) for shape in shapes]
    most = max(_MIN_BLOCK, SCRATCH_BYTES // (8 * max(rows, 1)))
    block = -(-n // -(-n // most)) if n else 1  # ceil(n / ceil(n / most))
    work = np.empty((rows, min(n, block)))
    for sl in blocks(n, block):
        fn(*(a[:, sl] for a in inputs), *rest, *(o[..., sl] for o in outputs), work[:, :sl.stop - sl.start])
    return tuple(outputs) if samples_last else tuple(np.ascontiguousarray(np.moveaxis(o, -1, 0)) for o in outputs)


_MEMORY: dict[str, LagrangeModel] = {}

#: Most moving joints the symbolic Lagrangian is derived for (``$DYNVAL_LAGRANGE_MAX_JOINTS`` raises it).
#: The derivation grows as about the cube of the joints: a planar serial chain (links 0.1 m long, centres
#: of mass at mid-link) took 8 s CPU and 0.28 GB at 20 joints, 36 s and 0.74 GB at 40, 110 s and 1.8 GB at
#: 60 (one core of a loaded 2-core machine; a chain whose joints all turn about one line, where the
#: expressions collapse, took 17 s at 60). Fixed-base arms have up to a few tens.
MAX_JOINTS = 40


def max_joints() -> int:
    """The limit in force: ``$DYNVAL_LAGRANGE_MAX_JOINTS`` when it is a whole number >= 1, else :data:`MAX_JOINTS`."""
    import os

    text = os.environ.get("DYNVAL_LAGRANGE_MAX_JOINTS", "").strip()
    return int(text) if text.isdigit() and int(text) >= 1 else MAX_JOINTS


def load_model(data: bytes, *, label: str = "URDF", use_disk: bool = True,
               points: tuple[str, ...] = ()) -> LagrangeModel:
    """The :class:`LagrangeModel` of a URDF (bytes): from memory, the disk cache, or derived now.

    ``points``: frames (link names, or joint names for their child links, as Pinocchio names frames)
    whose origins' position, rotation, Jacobian and convective acceleration are generated too
    (:meth:`LagrangeModel.points`, in this order; a closed loop's pinned frames).

    The disk cache holds generated Python source; an entry is executed only when it is this user's own,
    signed with this user's key (:mod:`~dynval.references.lagrange.cache`); an entry that is not (altered,
    planted, not a regular file) is derived again and replaced, with a :class:`CacheWarning` saying why,
    as is a cache that cannot be used at all (then nothing is written).
    More moving joints than :func:`max_joints` is ``NotApplicableError``, said before any derivation.
    """
    sha = hashlib.sha256(data).hexdigest()
    points = tuple(points)
    key = cache_key(sha, points)
    if key in _MEMORY:
        hit = _MEMORY[key]
        return LagrangeModel(hit.tree, hit.key, hit.sha256, hit.namespace, cache="memory")
    tree = parse_urdf(data, label=label)
    limit = max_joints()
    if len(tree.coordinates) > limit:
        raise NotApplicableError(f"lagrange: {label} has {len(tree.coordinates)} moving joints, more than the {limit} "
                                 "the symbolic Lagrangian is derived for (its derivation grows as the cube of the "
                                 "joints: 36 s and 0.7 GB at 40, 110 s and 1.8 GB at 60); "
                                 "DYNVAL_LAGRANGE_MAX_JOINTS=N raises the limit", joints=len(tree.coordinates))
    links = tuple(link_of(tree, p) for p in points)
    for name, link in zip(points, links):
        if link is None:
            raise ModelError(f"{label}: no link or joint {name!r} (asked for as a point)", path=label, element=name)
    refused, folder, secret, written = "", None, b"", "not written (disk cache off)"
    if use_disk:
        try:
            folder, secret = cache_dir(), signing_key()
            found = read_entry(folder, key, secret=secret)
        except CacheUnavailable as exc:
            warn(f"not used: {exc.reason}")
            folder, written = None, f"not written: {exc.reason}"
        else:
            namespace = _compile(found.body, key, links, folder=folder, secret=secret) if found.body is not None \
                else None
            if namespace is not None and namespace.get("COORDINATES") == list(tree.coordinates):
                model = LagrangeModel(tree, key, sha, namespace, cache="disk")
                _MEMORY[key] = model
                return model
            if found.refused:
                refused = found.refused
                warn(f"{refused}: not executed, derived again")
            elif found.body is not None:
                refused = "a signed entry that does not define this model"
                warn(f"{refused}: derived again")
    start = time.perf_counter()
    body = generate_source(tree, key=key, points=links)
    namespace = _compile(body, key, links, folder=folder, secret=secret)
    elapsed = time.perf_counter() - start
    if namespace is None:  # pragma: no cover - a generator bug, not a user error
        raise RuntimeError("lagrange: the generated code does not compile")
    if folder is not None:
        written = write_entry(folder, key, body, secret=secret)
        if written != "written":
            warn(written)
    status = f"regenerated (entry refused: {refused}; {written})" if refused else f"generated ({written})"
    model = LagrangeModel(tree, key, sha, namespace, cache=status, generation_s=elapsed)
    _MEMORY[key] = model
    return model


def clear_memory_cache() -> None:
    """Forget the models derived in this process (the disk cache stays)."""
    _MEMORY.clear()


# --------------------------------------------------------------------------------------------------
# Binding to a Robot: Pinocchio's q/v layout (by joint name) <-> the URDF's coordinates
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Bound:
    """A :class:`LagrangeModel` bound to a robot's sample layout (Pinocchio's q, v order).

    ``idx_q[i]``, ``idx_v[i]``: where URDF coordinate i's source sits in q and v - the coordinate itself,
    or for a ``<mimic>`` follower its leader; a continuous joint's q holds ``(cos, sin)`` at ``idx_q,
    idx_q + 1``. ``factor[i]``, ``offset[i]``: the coupling q_i = factor * q_source + offset (1, 0 for an
    independent coordinate). With S the (n, nv) matrix of the factors, the URDF's full coordinates are
    q_full = S q + offset, qd_full = S v, and the generalized forces, mass matrix and loads of the
    independent coordinates are tau = S^T tau_full, M = S^T M_full S (virtual work). ``armature`` (nv,):
    the rotor (reflected) inertias added to M's diagonal (kg*m^2 or kg), zero when there are none.
    """

    model: LagrangeModel
    idx_q: tuple[int, ...]
    idx_v: tuple[int, ...]
    nv: int
    factor: tuple[float, ...] = ()
    offset: tuple[float, ...] = ()
    armature: tuple[float, ...] = ()

    @property
    def coupled(self) -> bool:
        """True when some URDF coordinate follows another (a ``<mimic>`` joint)."""
        return len(set(self.idx_v)) != len(self.idx_v)

    def split(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pinocchio's q (N, nq) -> (c, s, x) (N, n) in the URDF's order (followers from their leaders)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = self.model.n
        c = np.zeros((len(q), n))
        s = np.zeros((len(q), n))
        x = np.zeros((len(q), n))
        factor = self.factor or (1.0,) * n
        offset = self.offset or (0.0,) * n
        for i, (kind, iq, f, o) in enumerate(zip(self.model.tree.kinds, self.idx_q, factor, offset)):
            if kind == "continuous":
                c[:, i], s[:, i] = q[:, iq], q[:, iq + 1]
                continue
            value = q[:, iq] if (f, o) == (1.0, 0.0) else f * q[:, iq] + o
            if kind == "revolute":
                c[:, i], s[:, i] = np.cos(value), np.sin(value)
            else:
                x[:, i] = value
        return c, s, x

    def _factors(self) -> np.ndarray:
        return np.asarray(self.factor or (1.0,) * len(self.idx_v), dtype=float)

    def to_urdf_v(self, v: np.ndarray) -> np.ndarray:
        """Pinocchio's v (N, nv) -> the URDF coordinates' rates S v (N, n)."""
        out = np.atleast_2d(np.asarray(v, dtype=float))[:, list(self.idx_v)]
        return out * self._factors() if self.coupled else out

    def to_pin_v(self, w: np.ndarray) -> np.ndarray:
        """A generalized force (N, n) in the URDF's order -> Pinocchio's v order, S^T w (N, nv)."""
        out = np.zeros((len(w), self.nv))
        if self.coupled:
            _add_at(out, _scaled(np.asarray(w), self._factors()), self.idx_v)
        else:
            out[:, list(self.idx_v)] = w
        return out

    def to_pin_matrix(self, m: np.ndarray) -> np.ndarray:
        """A matrix (N, n, n) in the URDF's order -> S^T m S (N, nv, nv)."""
        out = np.zeros((len(m), self.nv, self.nv))
        idx = np.asarray(self.idx_v)
        if self.coupled:
            f, n = self._factors(), len(idx)
            values = _scaled(np.asarray(m), np.outer(f, f)).reshape(len(m), n * n)
            _add_at(out.reshape(len(m), self.nv * self.nv), values,
                    tuple(int(a) * self.nv + int(b) for a in idx for b in idx))
        else:
            out[:, idx[:, None], idx[None, :]] = m
        return out

    def terms(self, q: np.ndarray, v: np.ndarray, gravity: np.ndarray, *,
              split: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """M (N, nv, nv), C qd, g (N, nv), T (N,), in Pinocchio's order (SI); ``split``: ``self.split(q)`` when
        the caller has it."""
        c, s, x = self.split(q) if split is None else split
        qd = self.to_urdf_v(v)
        M, cqd, g = self.model.dynamics(c, s, x, qd, gravity)
        energy = 0.5 * np.einsum("ni,nij,nj->n", qd, M, qd)
        mass = self.to_pin_matrix(M)
        if any(self.armature):  # the rotors' kinetic energy 1/2 armature v^2 and M's diagonal
            arm = np.asarray(self.armature, dtype=float)
            vv = np.atleast_2d(np.asarray(v, dtype=float))
            mass[:, np.arange(self.nv), np.arange(self.nv)] += arm
            energy = energy + 0.5 * np.einsum("ni,i,ni->n", vv, arm, vv)
        return {"M": mass, "Cqd": self.to_pin_v(cqd), "g": self.to_pin_v(g), "T": energy}

    def load_torque(self, q: np.ndarray, frame: str, force: np.ndarray, *,
                    split: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """J_p(q)^T F (N, nv): the generalized force of a world force F (N) at a frame's origin.

        ``frame`` is a link name, or a joint name (its child link's origin, as Pinocchio's joint frames);
        ``split``: ``self.split(q)`` when the caller has it.

        Raises:
            SettingsError: no such link or joint.
        """
        tree = self.model.tree
        link = link_of(tree, frame)
        if link is None:
            raise SettingsError(f"{tree.name}: no frame {frame!r} for the load", frame=frame)
        c, s, x = self.split(q) if split is None else split
        _, J = self.model.frame(link, c, s, x)
        return self.to_pin_v(np.einsum("nak,a->nk", J, np.asarray(force, dtype=float)))


@functools.lru_cache(maxsize=64)
def _layers(targets: tuple[int, ...]) -> tuple[tuple[slice, np.ndarray], ...]:
    """The additions of :func:`_add_at` as whole-column steps (target columns, source columns): step k adds the
    k-th source of some targets (sources in order), so a target's sources come in source order; each step's
    targets are an arithmetic progression (a slice: numpy's column fancy-indexing is slow)."""
    seen: dict[int, int] = {}
    layers: list[list[tuple[int, int]]] = []
    for source, target in enumerate(targets):
        k = seen[target] = seen.get(target, -1) + 1
        if k == len(layers):
            layers.append([])
        layers[k].append((target, source))
    steps: list[tuple[slice, np.ndarray]] = []

    def flush(run: list[tuple[int, int]]) -> None:
        stride = run[1][0] - run[0][0] if len(run) > 1 else 1
        steps.append((slice(run[0][0], run[-1][0] + 1, stride), np.asarray([f for _, f in run], dtype=np.intp)))

    for layer in layers:  # a layer's targets are distinct: its additions may come in any order
        run: list[tuple[int, int]] = []
        for target, source in sorted(layer):
            if len(run) >= 2 and target - run[-1][0] != run[1][0] - run[0][0]:
                flush(run)
                run = []
            run.append((target, source))
        flush(run)
    return tuple(steps)


def _scaled(values: np.ndarray, factors: np.ndarray) -> np.ndarray:
    """``values * factors`` (broadcast over the samples); ``values`` itself when every factor is 1.0 (x * 1.0 is x,
    bit for bit, signed zeros and NaN included)."""
    return values if np.all(factors == 1.0) else values * factors


def _add_at(out: np.ndarray, values: np.ndarray, targets: tuple[int, ...]) -> None:
    """``np.add.at(out, (slice(None), targets), values)`` on 2-d arrays (N, *): the same additions in the same
    order (each target's sources in source order, starting from ``out``), so the same bits, as a few whole-column
    operations instead of numpy's per-element loop (5 us per sample for a Panda's 81 mass-matrix entries)."""
    for cols, sources in _layers(tuple(targets)):
        out[:, cols] += np.take(values, sources, axis=1)


_BOUND: dict[tuple[Any, ...], Bound] = {}


def closure_frames(robot: Robot) -> tuple[str, ...]:
    """The frames a robot's loop closures pin together (frame1, frame2 of each, in closure order)."""
    return tuple(dict.fromkeys(name for c in robot.closures for name in (c.frame1, c.frame2)))


def bind(robot: Robot, model: LagrangeModel | None = None) -> Bound:
    """The lagrange model of ``robot``'s URDF (:func:`robot_urdf`: parsed again by yourdfpy), bound to its q layout.

    For a closed-loop arm this is its spanning tree (the URDF), with the closures' pinned frames
    generated as points (:func:`closure_frames`); :mod:`dynval.references.lagrange.loops` adds the
    closures.

    Raises:
        NotApplicableError: no URDF file behind the robot.
        ModelError: the URDF changed since the robot was loaded, or its joints differ from the
            model's (then they do not describe the same machine).
    """
    if model is None:
        model = load_model(urdf_bytes(robot), label=Path(robot.path).name if robot.path else robot.source,
                           points=closure_frames(robot))
    key = (model.key, robot.sha256, robot.joint_names, tuple(robot.rotors))
    hit = _BOUND.get(key)
    if hit is not None and hit.model is model:
        return hit
    pmodel = robot.model
    tree = model.tree
    names = set(robot.joint_names)
    independent = [n for n in tree.coordinates if n not in tree.mimics]
    if set(independent) != names:
        missing = sorted(names ^ set(independent))
        raise ModelError(f"{robot.source}: the URDF's moving joints and the robot's differ ({', '.join(missing)})",
                         path=robot.source)
    kinds = dict(zip(tree.coordinates, tree.kinds))
    idx_q, idx_v, factor, offset = [], [], [], []
    for name, kind in zip(tree.coordinates, tree.kinds):
        source, f, o = tree.mimics.get(name, (name, 1.0, 0.0))
        if source not in names or (source != name and "continuous" in (kind, kinds.get(source))):
            raise ModelError(f"{robot.source}: joint {name!r} follows {source!r}, which is not an independent "
                             "bounded joint of the robot's model", path=robot.source, element=name)
        joint = pmodel.joints[pmodel.getJointId(source)]
        want = 2 if kind == "continuous" else 1
        if joint.nq != want or joint.nv != 1:
            raise ModelError(f"{robot.source}: joint {name!r} ({kind}) has nq = {joint.nq}, nv = {joint.nv} "
                             "in the robot's model", path=robot.source, element=name)
        idx_q.append(int(joint.idx_q))
        idx_v.append(int(joint.idx_v))
        factor.append(float(f))
        offset.append(float(o))
    # the rotors' diagonal as Pinocchio's model holds it: a mimic follower's rotor as multiplier^2 x its
    # reflected inertia on its leader's entry (robots.rotor_armature: virtual work)
    armature = tuple(float(x) for x in pmodel.armature) if robot.rotors else ()
    out = Bound(model, tuple(idx_q), tuple(idx_v), int(pmodel.nv), tuple(factor), tuple(offset), armature)
    _BOUND[key] = out
    return out


def inverse_dynamics(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, *, settings: Settings,
                     defined: np.ndarray | None = None, bound: Bound | None = None) -> tuple[np.ndarray, dict]:
    """tau = M qdd + C qd + g - J_p^T F (N, nv) in Pinocchio's order, and the terms (see :meth:`Bound.terms`).

    Rows where ``defined`` is False get tau = 0 (the caller marks them undefined).
    """
    bound = bind(robot) if bound is None else bound
    split = bound.split(q)
    terms = bound.terms(q, v, settings.gravity_vector, split=split)
    a = np.asarray(a, dtype=float)
    if defined is not None:
        a = np.where(np.asarray(defined, bool)[:, None], a, 0.0)
    tau = np.einsum("nij,nj->ni", terms["M"], a) + terms["Cqd"] + terms["g"]
    if settings.load is not None:
        tau = tau - bound.load_torque(q, settings.load.frame, settings.load_force, split=split)
    if defined is not None:
        tau = np.where(np.asarray(defined, bool)[:, None], tau, 0.0)
    return tau, terms
