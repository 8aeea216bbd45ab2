"""The Lagrangian of a closed-loop arm: the spanning tree's Euler-Lagrange equations with the loop
closures as Lagrange multipliers (the ``lagrange`` reference on an arm with closures: the 6R2T arm).

Nothing here comes from Pinocchio's model or from :mod:`dynval.closures`' kinematics: the tree's
M(q), C(q, qd) qd, g(q), the load's generalized force and the pinned frames' positions, rotations,
Jacobians and convective accelerations are all :mod:`dynval.references.lagrange`'s (the URDF read
again with yourdfpy, exact symbolic derivatives). From the closure file only its data are used: which
frames each closure pins together, its kept directions (from its type and pin axis), and which joints
are actuated.

Equations (tree coordinates q, n of them, in Pinocchio's v order by joint name; SI units: m, rad, s,
kg, N, N*m):

* closure i pins the origin p2 of ``frame2`` to the origin p1 of ``frame1``:
  ``Phi_i(q) = B_i (p1(q) - p2(q)) = 0`` (m), with ``B_i`` the closure's kept directions (frame1's three
  axes for a ``point`` closure; for a ``planar-pin`` the two orthogonal to the pin axis: the component
  along it is identically zero in a planar loop and is dropped) turned into world axes by frame1's
  rotation R1 at the sample. The vector equations below are projected on ``B_i`` taken at the sample,
  so no derivative of ``B`` enters;
* velocities: ``Phi_q qd = 0`` with ``Phi_q = B (J1 - J2)``; accelerations:
  ``Phi_q qdd + B (A1 - A2) = 0`` with ``A = d^2 p/dt^2`` at ``qdd = 0`` (the convective
  acceleration, ``qd^T (dJ/dq) qd``);
* dynamics: ``M qdd + C qd + g - Q_load = S^T F + Phi_q^T lambda``: F the actuated joints' generalized
  forces (N for a prismatic joint, N*m for a revolute one; every other joint is passive), ``lambda``
  (N) the closure forces: ``B_i^T lambda_i`` is the force (world axes) that closure i applies to
  ``frame1``'s body at p1, and its opposite acts on ``frame2``'s at p2.

Given the independent coordinates' motion (``samples.independent``, else the actuated joints;
the 6R2T arm: joints A and B, whose motion the paper's path gives), the other coordinates' positions
are found by Newton on ``Phi`` starting from the samples' pose (to :data:`POSITION_TOL`), their
velocities and accelerations from the two linear systems, and ``[S^T Phi_q^T] [F; lambda] = M qdd + C qd
+ g - Q_load`` is solved per sample (batched over samples). The samples' dependent rates, which the
trajectory builder completed with Pinocchio, are not used.

Where a step is impossible at a sample (the loop does not close there, the closures do not determine
the dependent coordinates, the drives are at a dead point) the quantities are undefined at that sample,
with the reason and the samples in ``why_undefined``; the other samples are unaffected.

Series (as the ``constraint`` reference names them, so that the rows pair up): the actuator forces
(``F3``, ``F4`` for the 6R2T arm, ``joint`` coordinates, N; ``tau<i>`` otherwise) and the closed motion's
kinetic energy ``T = 1/2 qd^T M qd`` (J) with this module's own completed velocities.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...closures import SINGULAR_RCOND, rcond_stack  # singularity: one threshold, one measure
from ...errors import ModelError
from ...metrics import Series, sample_list
from ...robots import Robot
from ...settings import Settings
from ...trajectories import Samples
from ..constraint import actuator_quantities, independent_of
from .model import Bound, bind, energy_coordinates
from .tree import link_of

#: Newton on the closure positions stops when every |Phi| is below this (m).
POSITION_TOL = 1e-12
#: Newton iterations before a closure counts as not met.
MAX_NEWTON = 30


@dataclass(frozen=True)
class LoopPin:
    """One closure as this module uses it: its name, the two point indices and its kept constraint
    directions ``rows`` (r, 3) in frame1's axes (the closure file's data: all three for ``point``, the two
    orthogonal to the pin axis for ``planar-pin``; :attr:`dynval.closures.Closure.rows`)."""

    name: str
    point1: int
    point2: int
    rows: np.ndarray

    @property
    def size(self) -> int:
        return int(self.rows.shape[0])


@dataclass(frozen=True, eq=False)
class LoopLagrangian:
    """A closed-loop arm's Lagrangian: the tree (``bound``) and its closures.

    ``independent``, ``actuated``: joint names; ``iv_ind``, ``iv_dep``, ``iv_act``: their places in v.
    """

    robot: Robot
    bound: Bound
    pins: tuple[LoopPin, ...]
    independent: tuple[str, ...]
    actuated: tuple[str, ...]
    iv_ind: np.ndarray
    iv_dep: np.ndarray
    iv_act: np.ndarray

    @property
    def nc(self) -> int:
        return sum(p.size for p in self.pins)

    # -- kinematics ---------------------------------------------------------------------------------
    def closure(self, q: np.ndarray, v: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Phi (N, nc) m, Phi_q (N, nc, nv) in v's order, the drift B (A1 - A2) (N, nc) m/s^2 (zero
        without ``v``) and the projections B (N, nc, 3) (row r of closure i: a world direction)."""
        bound = self.bound
        c, s, x = bound.split(q)
        n = len(c)
        qd = np.zeros((n, bound.model.n)) if v is None else bound.to_urdf_v(v)
        P, R, J, A = bound.model.points(c, s, x, qd)
        rows_phi, rows_jac, rows_acc, rows_b = [], [], [], []
        for lp in self.pins:
            B = np.einsum("ra,nba->nrb", lp.rows, R[:, lp.point1])  # frame1's kept directions, in world axes
            rows_phi.append(np.einsum("nra,na->nr", B, P[:, lp.point1] - P[:, lp.point2]))
            rows_jac.append(np.einsum("nra,nak->nrk", B, J[:, lp.point1] - J[:, lp.point2]))
            rows_acc.append(np.einsum("nra,na->nr", B, A[:, lp.point1] - A[:, lp.point2]))
            rows_b.append(B)
        jac = np.zeros((n, self.nc, bound.nv))
        jac[:, :, list(bound.idx_v)] = np.concatenate(rows_jac, axis=1)
        drift = np.concatenate(rows_acc, axis=1) if v is not None else np.zeros((n, self.nc))
        return np.concatenate(rows_phi, axis=1), jac, drift, np.concatenate(rows_b, axis=1)

    def _coordinate(self, name: str) -> tuple[str, int]:
        tree = self.bound.model.tree
        i = tree.coordinates.index(name)
        return tree.kinds[i], self.bound.idx_q[i]

    def close_positions(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The samples' pose with the dependent coordinates moved onto the closures (Newton, batched).

        Returns the pose (Pinocchio's layout), the max |Phi| (m) left at each sample (below
        :data:`POSITION_TOL` where the loop closed) and Phi_q at the returned pose (N, nc, nv). Samples
        whose dependent coordinates the closures do not determine (a singular Jacobian) stop moving
        where they are.
        """
        q = np.array(np.atleast_2d(q), dtype=float, copy=True)
        names = self.bound.model.tree.coordinates
        by_v = {self.bound.idx_v[i]: names[i] for i in range(len(names))}
        dep = [(int(iv), *self._coordinate(by_v[int(iv)])) for iv in self.iv_dep]
        phi, jac, _, _ = self.closure(q)
        for _ in range(MAX_NEWTON):
            err = np.max(np.abs(phi), axis=1)
            moving = (err >= POSITION_TOL) & np.isfinite(err)
            if not moving.any():
                break
            jd = jac[moving][:, :, self.iv_dep]
            regular = rcond_stack(jd) >= SINGULAR_RCOND
            moving[moving] = regular
            if not moving.any():
                break
            step = -np.einsum("nij,nj->ni", np.linalg.pinv(jd[regular]), phi[moving])
            for col, (_, kind, iq) in enumerate(dep):
                if kind == "continuous":
                    angle = np.arctan2(q[moving, iq + 1], q[moving, iq]) + step[:, col]
                    q[moving, iq], q[moving, iq + 1] = np.cos(angle), np.sin(angle)
                else:
                    q[moving, iq] += step[:, col]
            phi, jac, _, _ = self.closure(q)
        err = np.max(np.abs(phi), axis=1)
        return q, np.where(np.isfinite(err), err, np.inf), jac

    # -- the solve ----------------------------------------------------------------------------------
    def solve(self, samples: Samples, *, settings: Settings) -> dict[str, Any]:
        """Actuator forces and closure forces along the samples (module docstring).

        Returns ``F`` (N, n_act) in ``actuated`` order (N or N*m), ``lam`` (N, nc) (N),
        ``pin_force`` (N, n_closures, 3): the force each closure applies to frame1's body (N, world),
        ``q``, ``v``, ``a`` the completed closed motion (Pinocchio's layout), ``T`` (N,) J, ``rcond``
        (N,) of the dynamics system, ``residual`` (N,) the closures' max |Phi| left (m), and the masks
        ``defined`` (F, lam, a: the samples' ``a_defined`` and every step below possible) and
        ``defined_T`` (T: the loop closed and its velocities determined), with ``why`` and ``why_T``
        naming the samples where they are not (one sentence per reason). F, lam, a, T are zero where
        undefined. Reasons: the loop does not close at the samples' independent coordinates (Newton
        leaves |Phi| >= :data:`POSITION_TOL`); the closures do not determine the dependent coordinates
        (a singular Jacobian: the independent coordinates are at a singularity of the loop); the actuators
        cannot drive the motion (the system for F, lambda is singular: a dead point of the drives).
        """
        k = np.asarray(samples.k)
        q, residual, jac = self.close_positions(samples.q)
        n = len(q)
        closed = residual < POSITION_TOL
        jd, ji = jac[:, :, self.iv_dep], jac[:, :, self.iv_ind]
        determined = closed & (rcond_stack(jd) >= SINGULAR_RCOND)
        pinv = np.linalg.pinv(np.where(determined[:, None, None], jd, 0.0))
        v = np.zeros((n, self.bound.nv))
        v[:, self.iv_ind] = np.asarray(samples.v, dtype=float)[:, self.iv_ind]
        v[:, self.iv_dep] = -np.einsum("nij,nj->ni", pinv, np.einsum("nij,nj->ni", ji, v[:, self.iv_ind]))
        v[~determined] = 0.0
        _, _, drift, basis = self.closure(q, v)
        has_a = np.asarray(samples.a_defined, dtype=bool) & determined
        a = np.zeros((n, self.bound.nv))
        a[:, self.iv_ind] = np.where(has_a[:, None], np.asarray(samples.a, dtype=float)[:, self.iv_ind], 0.0)
        a[:, self.iv_dep] = -np.einsum("nij,nj->ni", pinv, np.einsum("nij,nj->ni", ji, a[:, self.iv_ind]) + drift)
        a[~has_a] = 0.0
        terms = self.bound.terms(q, v, settings.gravity_vector)
        rhs = np.einsum("nij,nj->ni", terms["M"], a) + terms["Cqd"] + terms["g"]
        if settings.load is not None:
            rhs = rhs - self.bound.load_torque(q, settings.load.frame, settings.load_force)
        na = len(self.iv_act)
        system = np.zeros((n, self.bound.nv, na + self.nc))
        system[:, self.iv_act, np.arange(na)] = 1.0
        system[:, :, na:] = np.transpose(jac, (0, 2, 1))
        rcond = rcond_stack(system)
        drivable = rcond >= SINGULAR_RCOND
        x = np.einsum("nij,nj->ni", np.linalg.pinv(np.where(drivable[:, None, None], system, 0.0)), rhs)
        miss = np.abs(np.einsum("nij,nj->ni", system, x) - rhs).max(axis=1)
        balanced = miss <= 1e-9 * (1.0 + np.abs(rhs).max(axis=1))
        defined = has_a & drivable & balanced
        x[~defined] = 0.0
        lam = x[:, na:]
        pin_force = np.zeros((n, len(self.pins), 3))
        row = 0
        for i, lp in enumerate(self.pins):
            pin_force[:, i] = np.einsum("nr,nra->na", lam[:, row:row + lp.size], basis[:, row:row + lp.size])
            row += lp.size
        energy = np.where(determined, 0.5 * np.einsum("ni,nij,nj->n", v, terms["M"], v), 0.0)
        worst = float(np.max(residual[~closed])) if (~closed).any() else 0.0
        shape = [(~closed, f"the loop does not close there (|residual| up to {worst:.3g} m after {MAX_NEWTON} Newton "
                           "steps from the samples' pose)"),
                 (closed & ~determined, "the closures do not determine the dependent coordinates there (singular "
                                        "closure Jacobian)")]
        drive = [(determined & ~drivable, f"dead point: the actuators {', '.join(self.actuated)} cannot drive "
                                          f"{', '.join(self.independent)} there (singular system for F, lambda)"),
                 (determined & drivable & ~balanced, f"the actuators {', '.join(self.actuated)} cannot balance "
                                                     "the motion there (fewer drives than degrees of freedom)")]
        return {"F": x[:, :na], "lam": lam, "pin_force": pin_force, "q": q, "v": v, "a": a, "T": energy,
                "rcond": rcond, "residual": residual, "defined": defined, "defined_T": determined,
                "why": _reasons(k, shape + drive), "why_T": _reasons(k, shape)}


def _reasons(k: np.ndarray, reasons: list[tuple[np.ndarray, str]]) -> str:
    """One sentence per reason that applies: ``<reason> (k = 3, 4, 5)``; at most 10 k listed."""
    out = []
    for mask, text in reasons:
        if np.any(mask):
            out.append(f"{text} (k = {sample_list(k[mask])})")
    return "; ".join(out)


def loop_lagrangian(robot: Robot, samples: Samples | None = None, *, bound: Bound | None = None) -> LoopLagrangian:
    """The :class:`LoopLagrangian` of a closed-loop robot (its URDF read again, its closure file's data).

    ``samples`` give the independent coordinates (``independent``); without them, or without
    that entry, the actuated joints are independent.

    Raises:
        ModelError: no closures, a closure frame the URDF does not have, a joint that is not a moving
            joint of the URDF, not as many actuated joints as independent coordinates, or fewer closure
            rows than dependent coordinates.
    """
    if not robot.closures:
        raise ModelError(f"{robot.name}: no loop closures", robot=robot.name)
    bound = bind(robot) if bound is None else bound
    points = list(bound.model.namespace.get("POINTS") or [])
    tree = bound.model.tree
    pins = []
    for c in robot.closures:
        links = [link_of(tree, name) for name in (c.frame1, c.frame2)]
        if any(link not in points for link in links):
            raise ModelError(f"{robot.source}: closure {c.name!r} pins frames the lagrange model lacks", path=robot.source,
                             element=c.name)
        pins.append(LoopPin(c.name, points.index(links[0]), points.index(links[1]), np.asarray(c.rows, dtype=float)))
    actuated = tuple(dict.fromkeys(j for c in robot.closures for j in c.actuated))
    independent = tuple(independent_of(robot, samples)) if samples is not None else actuated
    index = {name: bound.idx_v[i] for i, name in enumerate(tree.coordinates)}
    for name in (*independent, *actuated):
        if name not in index:
            raise ModelError(f"{robot.source}: {name!r} is not a moving joint of the URDF", path=robot.source,
                             element=name)
    if len(actuated) != len(independent):
        raise ModelError(f"{robot.name}: {len(actuated)} actuated joints for {len(independent)} independent "
                         "coordinates: the inverse dynamics needs as many drives as degrees of freedom",
                         robot=robot.name)
    iv_ind = np.array([index[n] for n in independent], dtype=int)
    iv_dep = np.array(sorted(set(range(bound.nv)) - set(iv_ind.tolist())), dtype=int)
    rows = sum(lp.size for lp in pins)
    if rows < len(iv_dep):  # then no sample could determine them: a free branch, or too few independent joints
        raise ModelError(f"{robot.name}: {rows} closure rows cannot determine {len(iv_dep)} dependent coordinates "
                         f"(independent: {', '.join(independent)}); give as many independent coordinates as the "
                         "loop has degrees of freedom", robot=robot.name)
    return LoopLagrangian(robot=robot, bound=bound, pins=tuple(pins), independent=independent, actuated=actuated,
                          iv_ind=iv_ind, iv_dep=iv_dep, iv_act=np.array([index[n] for n in actuated], dtype=int))


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``lagrange`` reference on a closed-loop arm: actuator forces and T (module docstring)."""
    loop = loop_lagrangian(robot, samples)
    sol = loop.solve(samples, settings=settings)
    order = {name: i for i, name in enumerate(loop.actuated)}
    names = actuator_quantities(robot, loop.actuated)
    by_v = {int(iv): name for name, iv in zip(loop.actuated, loop.iv_act)}
    impulse = "" if samples.a_defined.all() else "the acceleration is an impulse there (no finite force)"
    why = "; ".join(w for w in (impulse, sol["why"]) if w)
    common = dict(source="lagrange", variant="", sampling=samples.sampling, k=samples.k, t=samples.t)
    series = [Series(quantity=q, unit=u, coordinates="joint", values=sol["F"][:, order[by_v[iv]]],
                     defined=sol["defined"], why_undefined=why, **common) for q, u, iv in names]
    series.append(Series(quantity="T", unit="J", coordinates=energy_coordinates(samples), values=sol["T"],
                         defined=sol["defined_T"], why_undefined=sol["why_T"], **common))
    return series
