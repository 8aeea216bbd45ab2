"""Constrained dynamics of a closed loop (:class:`ClosedLoop`): the tree's terms and the closures' Jacobians
in one Pinocchio pass per sample, the KKT inverse dynamics (the actuated generalized forces that impose the
independent coordinates' accelerations; N or N*m, conjugate to the actuated joints), and the forward
dynamics with Baumgarte stabilisation. The kinematics it builds on are :class:`dynval.closures.LoopKinematics`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .closures import DeadPointError, LoopKinematics, UnknownFrameError, regular_stack, v_index
from .errors import ModelError


@dataclass(frozen=True)
class Baumgarte:
    """Baumgarte stabilisation of the closure drift in forward dynamics.

    The constraint acceleration is asked to be ``-Kp*e - Kd*de/dt`` (e the closure residual, m)
    instead of 0: a critically damped second-order decay of the drift with natural frequency
    ``omega_n`` (rad/s): ``Kp = omega_n^2`` (1/s^2), ``Kd = 2*omega_n`` (1/s).
    """

    omega_n: float = 20.0

    @property
    def kp(self) -> float:
        return float(self.omega_n**2)

    @property
    def kd(self) -> float:
        return float(2.0 * self.omega_n)

    def describe(self) -> str:
        return (f"Baumgarte stabilisation Kp = {self.kp:g} 1/s^2, Kd = {self.kd:g} 1/s (critically damped, "
                f"natural frequency {self.omega_n:g} rad/s)")


class ClosedLoop(LoopKinematics):
    """A Pinocchio model with loop closures: its constrained kinematics (:class:`LoopKinematics`) and dynamics,
    one sample at a time (the inverse dynamics also over a stack of samples: :meth:`inverse_dynamics_batch`).

    Args:
        model: the Pinocchio model of the spanning tree, with the gravity of the study (m/s^2).
        closures: its closures (:func:`dynval.closures.load_closures`).
    """

    # -- dynamics -----------------------------------------------------------------------------------
    def _bound(self) -> tuple:
        """The Pinocchio functions and objects of :meth:`dynamics_terms`' per-sample loop, looked up once."""
        if self._pass is None:
            import pinocchio as pin

            cms, cds = self.constraint_models, self.constraint_datas
            self._pass = (pin.crba, pin.nonLinearEffects, pin.computeJointJacobians, pin.updateFramePlacements,
                          tuple((cm.calc, cd) for cm, cd in zip(cms, cds)), pin.getConstraintsJacobian,
                          pin.getFrameJacobian, pin.forwardKinematics, pin.getFrameClassicalAcceleration,
                          tuple(enumerate(self._frames)), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
                          np.zeros(self.model.nv))
        return self._pass

    def dynamics_terms(self, q: np.ndarray, v: np.ndarray, *, load: tuple[str, np.ndarray] | None = None
                       ) -> dict[str, np.ndarray]:
        """The tree's dynamics and the closures' kinematics at N states (one Pinocchio pass per sample).

        Args:
            q (N, nq), v (N, nv): tree states (rad, m; rad/s, m/s) in Pinocchio's order.
            load: (frame, force): a force (N, world axes) at the origin of ``frame``, or None.

        Returns:
            ``mass`` (N, nv, nv) = ``pin.crba``; ``h`` (N, nv) = ``pin.nonLinearEffects`` (Coriolis,
            centrifugal, gravity); ``jc`` (N, nc, nv) = :meth:`jacobian`; ``gamma`` (N, nc) =
            :meth:`drift`; with ``load``, ``tau_load`` (N, nv) = the load's ``J^T f``
            (:meth:`frame_force_torque`). The same Pinocchio calls as those methods make (the same
            numbers, bit for bit), with one ``computeJointJacobians`` per sample serving both the
            closure Jacobian and the load's.

        Raises:
            UnknownFrameError: the load's frame is not in the model.
        """
        model, data = self.model, self.data
        q = np.asarray(q, dtype=float).reshape(-1, model.nq)
        v = np.asarray(v, dtype=float).reshape(-1, model.nv)
        n, nv, ncl = len(q), model.nv, len(self._frames)
        (crba, nle, jacobians, placements, calcs, constraints_jacobian, frame_jacobian, kinematics, classical,
         frames, world, zero) = self._bound()
        cms, cds = self.constraint_models, self.constraint_datas
        mass = np.empty((n, nv, nv))
        h = np.empty((n, nv))
        full = np.empty((n, 3 * ncl, nv))
        rot = np.empty((n, ncl, 3, 3))  # R1^T (world -> frame1 axes)
        dacc = np.empty((n, ncl, 3))  # a1 - a2 (m/s^2, world axes)
        fid = None
        if load is not None:
            if not model.existFrame(load[0]):
                raise UnknownFrameError(f"no frame {load[0]!r} for the load", frame=load[0])
            fid = model.getFrameId(load[0])
            jl = np.empty((n, 3, nv))
        oMf = data.oMf  # updated in place by updateFramePlacements
        for i in range(n):
            qi, vi = q[i], v[i]
            mass[i] = crba(model, data, qi)
            h[i] = nle(model, data, qi, vi)
            jacobians(model, data, qi)
            placements(model, data)
            for calc, cd in calcs:
                calc(model, data, cd)
            full[i] = constraints_jacobian(model, data, cms, cds)
            if fid is not None:
                jl[i] = frame_jacobian(model, data, fid, world)[:3]
            kinematics(model, data, qi, vi, zero)
            placements(model, data)
            for j, (i1, i2) in frames:
                dacc[i, j] = classical(model, data, i1, world).linear - classical(model, data, i2, world).linear
                rot[i, j] = oMf[i1].rotation.T
        # gamma = R1^T (a1 - a2) per closure, then the kept rows (as :meth:`drift`; R1^T stored C-contiguous,
        # so that matmul takes the same BLAS path, and gives the same bits, as drift's per-sample product)
        local = np.matmul(rot, dacc[..., None])[..., 0].reshape(n, 3 * ncl)
        out = {"mass": mass, "h": h, "jc": np.matmul(self.selection, full),
               "gamma": np.matmul(self.selection, local[..., None])[..., 0]}
        if fid is not None:
            out["tau_load"] = np.matmul(np.swapaxes(jl, 1, 2), np.asarray(load[1], dtype=float))
        return out

    def _kkt_layout(self, independent: Sequence[str], actuated: Sequence[str]
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(independent v indices, actuated v indices, the KKT matrix with only its constant entries: the
        -S^T and P blocks of :meth:`inverse_dynamics`), checked to be as many drives as independent coordinates."""
        key = (tuple(independent), tuple(actuated))
        hit = self._layouts.get(key)
        if hit is not None:
            return hit
        ind, _ = self._split(independent)
        act = v_index(self.model, actuated)
        if len(act) != len(ind):
            raise ModelError(f"{len(act)} actuated joints for {len(ind)} independent coordinates: the inverse "
                             "dynamics needs as many drives as degrees of freedom")
        nv, nc, na = self.model.nv, self.nc, len(act)
        template = np.zeros((nv + nc + na, nv + nc + na))
        template[:nv, nv + nc:][act, np.arange(na)] = -1.0
        template[nv + nc:, :nv][np.arange(na), ind] = 1.0
        template.flags.writeable = False
        self._layouts[key] = (ind, act, template)
        return ind, act, template

    def inverse_dynamics_batch(self, q: np.ndarray, v: np.ndarray, a_independent: np.ndarray,
                               independent: Sequence[str], actuated: Sequence[str] | None = None, *,
                               tau_ext: np.ndarray | None = None, load: tuple[str, np.ndarray] | None = None,
                               k: Sequence[int] | None = None, singular: str = "raise") -> dict[str, np.ndarray]:
        """:meth:`inverse_dynamics` at N states: the KKT systems as one (N, m, m) stack.

        The Pinocchio terms come sample by sample (:meth:`dynamics_terms`); the KKT matrices, their
        regularity (:func:`regular_stack`: a Frobenius condition estimate, singular values only where it
        cannot decide) and the solves are batched: the same numbers, bit for bit, as one KKT system built
        and solved per sample (the same Pinocchio calls and products; numpy's stacked solve makes the same
        LAPACK calls per matrix).

        Args:
            q (N, nq), v (N, nv), a_independent (N, n_ind): closed states and the independent
                accelerations to impose (SI, Pinocchio's order). tau_ext (N, nv): generalized
                external forces, or None. load: (frame, force (3,), N, world axes): a force at a
                frame's origin whose ``J^T f`` is added to tau_ext, or None. k (N,): sample indices
                for error messages (None: no index named).
            singular: ``raise`` (a singular KKT matrix is an error) or ``mask`` (its rows are zero and
                ``solved`` is False there: the caller reports them as undefined).

        Returns:
            ``F`` (N, n_act), ``lam`` (N, nc), ``qdd`` (N, nv), ``rcond`` (N,) (a lower estimate of the KKT
            matrix's reciprocal 2-norm condition number, within a factor of its size: see
            :func:`regular_stack`), ``solved`` (N,): the reciprocal condition is at least
            :data:`SINGULAR_RCOND`.

        Raises:
            DeadPointError: a singular KKT matrix (``singular="raise"``); names the first such sample.
        """
        actuated = self.actuated if actuated is None else tuple(actuated)
        ind, act, template = self._kkt_layout(independent, actuated)
        nv, nc, na = self.model.nv, self.nc, len(act)
        q = np.asarray(q, dtype=float).reshape(-1, self.model.nq)
        n = len(q)
        if n == 0:
            return {"F": np.zeros((0, na)), "lam": np.zeros((0, nc)), "qdd": np.zeros((0, nv)), "rcond": np.zeros(0),
                    "solved": np.zeros(0, dtype=bool)}
        a_independent = np.asarray(a_independent, dtype=float).reshape(n, len(ind))
        terms = self.dynamics_terms(q, v, load=load)
        jc = terms["jc"]
        kkt = np.empty((n,) + template.shape)
        kkt[:] = template
        kkt[:, :nv, :nv] = terms["mass"]
        kkt[:, :nv, nv:nv + nc] = -np.swapaxes(jc, 1, 2)
        kkt[:, nv:nv + nc, :nv] = jc
        if tau_ext is None:
            tau = terms["tau_load"] if load is not None else np.zeros((n, nv))
        else:
            tau = np.asarray(tau_ext, dtype=float).reshape(n, nv)
            if load is not None:
                tau = tau + terms["tau_load"]
        rhs = np.concatenate([tau - terms["h"], -terms["gamma"], a_independent], axis=1)
        rcond, solved = regular_stack(kkt)
        singular_rows = np.flatnonzero(~solved)
        if len(singular_rows) and singular == "mask":
            x = np.zeros((n, kkt.shape[1]))
            if solved.any():
                x[solved] = np.linalg.solve(kkt[solved], rhs[solved][..., None])[..., 0]
            return {"F": x[:, nv + nc:], "lam": x[:, nv:nv + nc], "qdd": x[:, :nv], "rcond": rcond, "solved": solved}
        if len(singular_rows):
            i = int(singular_rows[0])
            ki = None if k is None else int(np.asarray(k)[i])
            where = f" at k = {ki}" if ki is not None else ""
            raise DeadPointError(f"dead point{where}: the constrained inverse dynamics is singular (reciprocal "
                                 f"condition {rcond[i]:.3g}); the actuators {', '.join(actuated)} cannot drive "
                                 f"{', '.join(independent)} there", k=ki, rcond=float(rcond[i]))
        x = np.linalg.solve(kkt, rhs[..., None])[..., 0]
        return {"F": x[:, nv + nc:], "lam": x[:, nv:nv + nc], "qdd": x[:, :nv], "rcond": rcond, "solved": solved}

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a_independent: np.ndarray,
                         independent: Sequence[str], actuated: Sequence[str] | None = None, *,
                         tau_ext: np.ndarray | None = None, load: tuple[str, np.ndarray] | None = None,
                         k: int | None = None) -> dict[str, np.ndarray]:
        """Actuator forces that make the closed loop follow the given independent accelerations.

        Solves the KKT system (units: kg, m, s; rows in v's order)::

            [ M   -Jc^T  -S^T ] [ qdd    ]   [ tau_ext - h ]
            [ Jc    0     0   ] [ lambda ] = [ -gamma      ]
            [ P     0     0   ] [ F      ]   [ qdd_ind     ]

        with M = ``pin.crba``, h = ``pin.nonLinearEffects`` (Coriolis, centrifugal, gravity), Jc the
        kept constraint rows, gamma their drift, S the selection of the actuated joints (their
        generalized forces F: N for prismatic, N*m for revolute joints; every other joint is passive),
        P the selection of the independent coordinates and tau_ext the generalized force of external
        loads (e.g. ``J^T f`` of a force at a frame; ``load`` = (frame, force) adds that one). lambda
        (nc,) are the closure forces in Pinocchio's convention (M qdd + h = tau + Jc^T lambda).
        One sample of :meth:`inverse_dynamics_batch`.

        Returns:
            ``F`` (n_act,), ``lam`` (nc,), ``qdd`` (nv,) (all accelerations, dependent ones solved), and
            ``rcond`` (a lower estimate of the KKT matrix's reciprocal condition number, as the batch's).

        Raises:
            DeadPointError: the KKT matrix is singular (the actuators have lost control of the motion).
        """
        sol = self.inverse_dynamics_batch(np.asarray(q, dtype=float)[None], np.asarray(v, dtype=float)[None],
                                          np.asarray(a_independent, dtype=float)[None], independent, actuated,
                                          tau_ext=None if tau_ext is None else np.asarray(tau_ext, dtype=float)[None],
                                          load=load, k=None if k is None else [k])
        return {"F": sol["F"][0], "lam": sol["lam"][0], "qdd": sol["qdd"][0], "rcond": np.asarray(sol["rcond"][0])}

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, *,
                         baumgarte: Baumgarte | None = None, prox: tuple[float, float, int] = (1e-12, 1e-8, 20)
                         ) -> np.ndarray:
        """qdd from ``pin.constraintDynamics`` (all 3 rows of each closure; the proximal solver with
        mu > 0 copes with the rows that are identically zero in a planar loop) with Baumgarte terms.

        tau (nv,) is the full generalized force (drives plus external loads).
        """
        import pinocchio as pin

        if not getattr(self, "_forward_ready", False):
            pin.initConstraintDynamics(self.model, self.data, self.constraint_models, self.constraint_datas)
            self._forward_ready = True
        b = baumgarte or Baumgarte()
        for cm in self.constraint_models:
            cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(b.kp, b.kd))
        settings = pin.ProximalSettings(*prox)
        return np.array(pin.constraintDynamics(self.model, self.data, np.asarray(q, float), np.asarray(v, float),
                                               np.asarray(tau, float), self.constraint_models,
                                               self.constraint_datas, settings))

    def frame_force_torque(self, q: np.ndarray, frame: str, force: np.ndarray) -> np.ndarray:
        """Generalized force (nv,) of a force (N, world axes) applied at the origin of ``frame``: J^T f."""
        import pinocchio as pin

        if not self.model.existFrame(frame):
            raise UnknownFrameError(f"no frame {frame!r} for the load", frame=frame)
        fid = self.model.getFrameId(frame)
        pin.computeJointJacobians(self.model, self.data, np.asarray(q, float))
        pin.updateFramePlacements(self.model, self.data)
        jac = pin.getFrameJacobian(self.model, self.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        return jac.T @ np.asarray(force, dtype=float)
