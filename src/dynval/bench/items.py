"""What is timed: every registered method and reference, the reference pipeline, and bare Pinocchio
baselines on the same samples (:func:`items_for`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..loop_dynamics import ClosedLoop
from ..methods import METHODS
from ..references import REFERENCES
from ..references.aba import require_aba
from ..references.batched import kinetic_energy
from ..references.rnea import joint_torques
from ..robots import with_gravity
from .common import BARE, PIPELINE

# --- what is timed ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class Item:
    """One timed thing: ``prepare(ctx, samples)`` (untimed) returns the call that is timed.

    Attributes:
        id: the name in tables and files. kind: ``method``, ``reference``, ``pipeline`` or ``baseline``.
        title: what it is. variants: how many variants one call runs (methods).
        loop: a Python loop per sample (for the notes).
    """

    id: str
    kind: str
    title: str
    prepare: Callable[["Context", Any], Callable[[], Any]]
    variants: int = 1
    loop: bool = False


@dataclass
class Context:
    """What the items of one robot share: the robot, its settings, the gravity model, threads."""

    robot: Any
    settings: Any
    threads: int
    cache: dict[str, Any] = field(default_factory=dict)

    @property
    def model(self):
        if "model" not in self.cache:

            self.cache["model"] = with_gravity(self.robot.model, self.settings.gravity_vector)
        return self.cache["model"]


def _columns(x: np.ndarray) -> np.ndarray:
    """(N, n) samples -> the (n, N) column-stacked array Pinocchio's batched calls take (a view)."""
    return np.asarray(x, dtype=float).T


def _method_item(spec) -> Item:
    def prepare(ctx: Context, samples):
        def call():
            return [spec.run(ctx.robot, samples, variant=v, settings=ctx.settings) for v in spec.variants]
        return call
    return Item(spec.id, "method", spec.title or spec.id, prepare, variants=len(spec.variants))


def _reference_item(spec) -> Item:
    def prepare(ctx: Context, samples):
        return lambda: spec.run(ctx.robot, samples, settings=ctx.settings)
    return Item(spec.id, "reference", spec.title or spec.id, prepare)


def _pipeline(threads: int | None):
    def prepare(ctx: Context, samples):

        t = ctx.threads if threads is None else threads

        def call():
            tau = joint_torques(ctx.robot, samples.q, samples.v, samples.a, settings=ctx.settings, threads=t)
            return [tau, kinetic_energy(ctx.robot.model, samples.q, samples.v, threads=t)]
        return call
    return prepare


def _rnea_loop(ctx: Context, samples):
    import pinocchio as pin

    model, data = ctx.model, ctx.model.createData()
    q, v, a = samples.q, samples.v, samples.a

    def call():
        for i in range(len(q)):
            pin.rnea(model, data, q[i], v[i], a[i])
    return call


def _rnea_parallel(threads: int | None):
    def prepare(ctx: Context, samples):
        import pinocchio as pin

        n_threads = ctx.threads if threads is None else threads
        pool = pin.ModelPool(ctx.model, n_threads)
        Q, V, A = _columns(samples.q), _columns(samples.v), _columns(samples.a)
        out = np.empty((ctx.model.nv, samples.n), order="F")
        return lambda: pin.rneaInParallel(n_threads, pool, Q, V, A, out)
    return prepare


def _torques(ctx: Context, samples) -> np.ndarray:
    """RNEA torques of the samples (N, nv), untimed input of the forward-dynamics baselines."""
    import pinocchio as pin

    out = np.empty((samples.n, ctx.model.nv))
    pin.rneaInParallel(1, pin.ModelPool(ctx.model, 1), _columns(samples.q), _columns(samples.v), _columns(samples.a),
                       out.T)
    return out


def _aba_parallel(ctx: Context, samples):
    import pinocchio as pin

    require_aba(ctx.model, "pin.abaInParallel")  # it crashes (SIGSEGV) on a model with mimic joints
    pool = pin.ModelPool(ctx.model, 1)
    Q, V, TAU = _columns(samples.q), _columns(samples.v), _columns(_torques(ctx, samples))
    out = np.empty((ctx.model.nv, samples.n), order="F")
    return lambda: pin.abaInParallel(1, pool, Q, V, TAU, out)


def _crba_loop(ctx: Context, samples):
    import pinocchio as pin

    model, data, q = ctx.model, ctx.model.createData(), samples.q

    def call():
        for i in range(len(q)):
            pin.crba(model, data, q[i])
    return call


def _aba_loop(ctx: Context, samples):
    import pinocchio as pin

    require_aba(ctx.model, "pin.aba loop")
    model, data = ctx.model, ctx.model.createData()
    q, v, tau = samples.q, samples.v, _torques(ctx, samples)

    def call():
        for i in range(len(q)):
            pin.aba(model, data, q[i], v[i], tau[i])
    return call


#: The proximal settings of the constraintDynamics baseline (absolute and relative accuracy, iterations),
#: as :meth:`dynval.loop_dynamics.ClosedLoop.forward_dynamics` uses them.
PROX = (1e-12, 1e-8, 20)


def _constraint_dynamics_loop(ctx: Context, samples):
    import pinocchio as pin


    loop = ClosedLoop(ctx.model, ctx.robot.closures)
    model, data = loop.model, loop.model.createData()
    cms = loop.constraint_models
    cds = pin.StdVec_RigidConstraintData()
    for cm in cms:
        cds.append(cm.createData())
    pin.initConstraintDynamics(model, data, cms, cds)
    prox = pin.ProximalSettings(*PROX)
    q, v, tau = samples.q, samples.v, _torques(ctx, samples)

    def call():
        for i in range(len(q)):
            pin.constraintDynamics(model, data, q[i], v[i], tau[i], cms, cds, prox)
    return call


def baseline_items(robot, parallel: int) -> list[Item]:
    """The bare Pinocchio baselines of a robot (constraintDynamics for closed-loop arms only); with
    ``parallel`` > 1 also rneaInParallel on that many threads."""
    items = [
        Item("pin.rnea loop", "baseline", "a Python loop of pin.rnea(model, data, q, v, a)", _rnea_loop, loop=True),
        Item(BARE, "baseline", "pin.rneaInParallel(1 thread, ModelPool, Q, V, A, out): column-stacked, no copies",
             _rnea_parallel(1)),
    ]
    if parallel > 1:
        items.append(Item(f"{BARE} x{parallel}", "baseline", f"pin.rneaInParallel with {parallel} threads",
                          _rnea_parallel(parallel)))
    items += [
        Item("pin.abaInParallel", "baseline", "pin.abaInParallel(1 thread, ...) with the RNEA torques", _aba_parallel),
        Item("pin.crba loop", "baseline", "a Python loop of pin.crba(model, data, q)", _crba_loop, loop=True),
        Item("pin.aba loop", "baseline", "a Python loop of pin.aba(model, data, q, v, tau)", _aba_loop, loop=True),
    ]
    if robot.closures:
        items.append(Item("pin.constraintDynamics loop", "baseline",
                          "a Python loop of pin.constraintDynamics (closures as RigidConstraintModels, proximal "
                          f"settings {PROX})", _constraint_dynamics_loop, loop=True))
    return items


def items_for(robot, threads: int, parallel: int = 1) -> list[Item]:
    """Every method, every reference, the pipeline (on ``threads``; and on ``parallel`` threads when that is
    more) and the baselines, in that order."""

    items = [_method_item(spec) for spec in METHODS.values()]
    items += [_reference_item(spec) for spec in REFERENCES.values()]
    items.append(Item(PIPELINE, "pipeline", "generalized forces with gravity and the load (rnea.joint_torques) "
                      f"and kinetic energy (batched.kinetic_energy), {threads} thread(s): the rnea and crba "
                      "references' numbers", _pipeline(threads)))
    if parallel > threads:
        items.append(Item(f"{PIPELINE} x{parallel}", "pipeline", f"the pipeline on {parallel} threads",
                          _pipeline(parallel)))
    return items + baseline_items(robot, parallel)
