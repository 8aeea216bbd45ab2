"""Benchmarks: the time per trajectory sample of every method and reference, against bare Pinocchio.

``dynval bench`` and ``python benchmarks/run.py`` both call :func:`main` here.

What is measured, for each robot (:data:`ROBOTS`) and each N in :data:`SIZES`:

* every registered method (all its variants in one call, as a study runs them) and every registered
  reference (:data:`dynval.methods.METHODS`, :data:`dynval.references.REFERENCES`); one that does not
  apply to the arm (``NotApplicableError``) is skipped with its reason;
* the reference *pipeline* ``pipeline`` (the generalized forces with gravity and the load, and the
  kinetic energy: what the ``rnea`` and ``crba`` references compute, without their series);
* bare Pinocchio baselines, measured in the same run on the same samples: a Python loop of
  ``pin.rnea``, ``pin.rneaInParallel`` on column-stacked arrays (one thread: the *bare* baseline every
  ratio is taken against; and with the pipeline's threads), ``pin.abaInParallel``, Python loops of
  ``pin.crba`` and ``pin.aba``, and for closed-loop arms a loop of ``pin.constraintDynamics``.

The samples are a synthetic smooth trajectory (:func:`synthetic_samples`): a seeded finite Fourier series
with exact derivatives, sampled every :data:`DT` s (the paper's 1/FV), so that each sample is one paper-like
sample and an integrator's work grows with N as every other cost does. For the paper's arms it is a Fourier
series in the paper's absolute angles phi, with q, v, a mapped to Pinocchio's relative coordinates
(:mod:`dynval.coordinates`); for a closed-loop arm one period is closed by Newton and tiled (the series is
periodic, so the tiled samples are the same trajectory).

Timing: a first call at the first size (imports, caches, code generation; reported as ``first_call_s``),
then at each size ``repeats`` calls with the garbage collector off during each (as :mod:`timeit`); the
median per-sample time and its spread (quartiles, min, max) are reported. Memory: one more call under
:mod:`tracemalloc` (see :data:`MEMORY_METHOD`). A size whose one call is predicted (from the previous
size, linearly) to take longer than the budget's ``run_s``, or to allocate more than ``max_bytes``, is not
run: the item is *capped* there and the output says so.

Figures of merit are ratios taken in the same run: each item's per-sample time divided by the bare
``pin.rneaInParallel`` (one thread) per-sample time at the same N. Targets are checked in
:func:`evaluate_targets`. Absolute times on a shared machine are noisy; the machine's load average at the
start of each robot is recorded with the results.
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import statistics
import sys
import time
import tracemalloc
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .cli.options import Parser as _Parser
from .cli.options import whole_number_option
from .closures import ClosedLoop
from .coordinates import absolute_to_relative
from .errors import DynvalError, NotApplicableError, SettingsError, TrajectoryError
from .io import dumps_json, write_atomically
from .io import versions as io_versions
from .methods import METHODS
from .paper.case import PAPER
from .paper.path import paper_path
from .paper.sixr2t import sixr2t_samples
from .paper.study import TRAJECTORIES, paper_study
from .references import REFERENCES
from .references.batched import available_cpus, kinetic_energy
from .references.batched import default_threads as batched_threads
from .references.rnea import joint_torques
from .report import write_report
from .robots import load_robot, with_gravity
from .settings import Load, Settings
from .trajectories import Samples
from .trajectories.fourier import fourier_series
from .trajectories.joints import JointMap

SCHEMA = "dynval.bench/1"
#: Sample counts of a full run and of ``--quick``.
SIZES = (100, 1_000, 10_000, 100_000, 1_000_000)
QUICK_SIZES = (10, 100, 1_000, 10_000)
#: ``name[:model]`` of every robot benchmarked (a robot that does not load is reported and skipped).
ROBOTS = ("paper-2r:literal", "paper-2r:uniform", "paper-6r2t:literal", "ur5", "panda")
#: Sample spacing of the synthetic trajectory (s): the paper's 1/FV.
DT = 0.02
#: Base frequency (Hz) and number of harmonics of the synthetic Fourier series; its RNG seed.
BASE_FREQUENCY = 0.5
HARMONICS = 3
SEED = 0
#: The baseline every ratio is taken against.
BARE = "pin.rneaInParallel"
#: The item whose cost is the reference-pipeline target.
PIPELINE = "pipeline"
MEMORY_METHOD = ("tracemalloc: the peak of the Python and numpy allocations made during one call, inputs "
                 "excluded (Pinocchio's internal C++ workspaces are not traced; arrays it returns are)")
TIMER = "time.perf_counter, garbage collector off during each call"
#: What ratios and targets use: the CPU time of this process per sample (``time.process_time``), median of the
#: repeats. On a shared machine the wall time of a call longer than a scheduler slice (a few ms) grows with the
#: other processes' load (on a loaded 2-core machine 4x at 10^4 samples); the CPU time does not. For the
#: multi-threaded ``xP`` items the CPU time is the sum over threads (their speed-up shows in the wall time).
#: Wall times (median, quartiles, min, max) are reported beside it.
COST = "cpu_per_sample_s"
STAT = "median"


@dataclass(frozen=True)
class Budget:
    """How much time a measurement may take.

    Attributes:
        run_s: the longest predicted time (s) of ONE call at a size; beyond it the item is capped.
        total_s: the time (s) the repeats at one size should take (repeats = total_s / one call, clamped).
        min_repeats, max_repeats: bounds of the repeats (the median of at least ``min_repeats``).
        max_bytes: the largest predicted peak allocation of one call; beyond it the item is capped.
    """

    run_s: float
    total_s: float
    min_repeats: int = 3
    max_repeats: int = 7
    max_bytes: float = 2e9


FULL = Budget(run_s=1.5, total_s=2.0, min_repeats=3, max_repeats=5)
QUICK = Budget(run_s=0.2, total_s=0.25, min_repeats=3, max_repeats=5, max_bytes=5e8)


# --- the synthetic trajectory --------------------------------------------------------------------------

def _fourier_coefficients(rng: np.random.Generator, amplitude: np.ndarray, wf: float,
                          harmonics: int) -> tuple[np.ndarray, np.ndarray]:
    """Swevers coefficients a, b (n, L) (rad/s) whose position terms sum to at most ``amplitude`` (rad or m)."""
    n = len(amplitude)
    a = rng.standard_normal((n, harmonics))
    b = rng.standard_normal((n, harmonics))
    w = wf * np.arange(1, harmonics + 1)
    bound = np.sum(np.hypot(a, b) / w, axis=1)  # the largest |q - offset| the series can reach
    scale = np.where(bound > 0, amplitude / np.where(bound > 0, bound, 1.0), 0.0)
    return a * scale[:, None], b * scale[:, None]


class FourierMotion:
    """The synthetic trajectory at any time t: the continuous-motion protocol of ``Samples.extra["motion"]``
    (as :class:`dynval.paper.path.PathMotion`), so that the forward-dynamics references can replay it.

    ``segments`` = ((0, N - 1),): one smooth piece. ``state(t, 0)`` = Pinocchio's (q, v, a) at t (s), from
    the series' coordinates by ``to_pinocchio`` (theta, thetadot, thetaddot -> q, v, a).
    """

    def __init__(self, offset: np.ndarray, a: np.ndarray, b: np.ndarray, wf: float, n: int,
                 to_pinocchio: Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, ...]]) -> None:
        self.offset, self.a, self.b, self.wf = offset, a, b, wf
        self.segments = ((0, n - 1),)
        self._to = to_pinocchio

    def state(self, t, segment: int):

        scalar = np.ndim(t) == 0
        q, v, acc = fourier_series(np.atleast_1d(np.asarray(t, dtype=float)), self.offset, self.a, self.b, self.wf)
        q, v, acc = self._to(q, v, acc)
        return (q[0], v[0], acc[0]) if scalar else (q, v, acc)


def _fourier(n: int, offset: np.ndarray, amplitude: np.ndarray, *, seed: int, dt: float = DT):
    """t (N,), q, qd, qdd (N, len(offset)) of a seeded finite Fourier series (exact derivatives), and
    (offset, a, b, wf), its coefficients."""

    wf = 2 * np.pi * BASE_FREQUENCY
    offset = np.asarray(offset, float)
    a, b = _fourier_coefficients(np.random.default_rng(seed), np.asarray(amplitude, float), wf, HARMONICS)
    t = np.arange(n) * dt
    q, v, acc = fourier_series(t, offset, a, b, wf)
    return t, q, v, acc, (offset, a, b, wf)


def period_samples(dt: float = DT) -> int:
    """Samples in one period of the synthetic series (1 / (BASE_FREQUENCY * dt), an integer)."""
    p = 1.0 / (BASE_FREQUENCY * dt)
    if abs(p - round(p)) > 1e-9:
        raise ValueError(f"the period {p} is not a whole number of samples")
    return int(round(p))


def _paper_2r_samples(n: int, *, seed: int, amplitude: float, name: str):
    """Fourier series in the paper's absolute angles around the paper path's start pose."""

    phi0 = paper_path(sampling="exact").phi[0]  # the paper's elbow-up start pose (rad)
    t, phi, omega, eps, coeffs = _fourier(n, phi0, np.full(2, amplitude), seed=seed)

    def relative(*xs):
        return tuple(absolute_to_relative(x) for x in xs)

    return Samples(name=name, sampling="exact", k=np.arange(n), t=t, q=absolute_to_relative(phi),
                   v=absolute_to_relative(omega), a=absolute_to_relative(eps), a_defined=np.ones(n, dtype=bool),
                   coordinates="relative", phi=phi, omega=omega, eps=eps,
                   extra={"kind": "fourier", "amplitude": amplitude, "motion": FourierMotion(*coeffs, n, relative)})


def _tile(samples, n: int):
    """The first period of periodic samples repeated to n samples (t = k * DT)."""

    p = samples.n
    reps = -(-n // p)

    def tile(x):
        if isinstance(x, np.ndarray) and x.ndim >= 1 and len(x) == p:
            return np.concatenate([x] * reps, axis=0)[:n]
        return x

    k = np.arange(n)
    return Samples(name=samples.name, sampling=samples.sampling, k=k, t=k * DT, q=tile(samples.q), v=tile(samples.v),
                   a=tile(samples.a), a_defined=tile(samples.a_defined), coordinates=samples.coordinates,
                   phi=tile(samples.phi), omega=tile(samples.omega), eps=tile(samples.eps),
                   extra={key: tile(value) for key, value in samples.extra.items()})


def head(samples, m: int):
    """The first ``m`` samples (arrays of ``extra`` cut too; a continuous motion ends at sample m - 1)."""
    import copy


    n = samples.n

    def cut(x):
        return x[:m] if isinstance(x, np.ndarray) and x.ndim >= 1 and len(x) == n else x

    extra = {key: cut(value) for key, value in samples.extra.items()}
    if isinstance(extra.get("motion"), FourierMotion):
        motion = copy.copy(extra["motion"])
        motion.segments = ((0, m - 1),)
        extra["motion"] = motion
    return Samples(name=samples.name, sampling=samples.sampling, k=samples.k[:m], t=samples.t[:m], q=samples.q[:m],
                   v=samples.v[:m], a=samples.a[:m], a_defined=samples.a_defined[:m], coordinates=samples.coordinates,
                   phi=cut(samples.phi), omega=cut(samples.omega), eps=cut(samples.eps), extra=extra)


def _joint_amplitudes(jmap) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (mid-travel, 0 without limits) and amplitudes (a quarter of the half travel, at most 0.5)."""
    offset = np.zeros(jmap.nv)
    amplitude = np.full(jmap.nv, 0.5)
    for j in jmap.joints:
        if j.lower is not None:
            offset[j.index] = 0.5 * (j.lower + j.upper)
            amplitude[j.index] = min(0.5, 0.25 * 0.5 * (j.upper - j.lower))
    return offset, amplitude


#: Amplitudes (rad) tried for the paper's arms, largest first (a closed loop must stay closable).
PAPER_AMPLITUDES = (0.2, 0.1, 0.05)


def synthetic_samples(robot, n: int, *, seed: int = SEED, name: str = "bench-fourier"):
    """A smooth seeded trajectory of ``n`` samples, ``DT`` apart, with exact derivatives (``exact``).

    * the paper's 2R arm: phi = phi0 + Fourier (absolute angles, phi0 the paper path's first pose, amplitude
      ``PAPER_AMPLITUDES[0]`` rad per link), q = T phi (relative), phi/omega/eps set;
    * the paper's 6R2T arm: the same 2R motion for one period, closed by :func:`dynval.paper.sixr2t.sixr2t_samples`
      (Newton per sample), tiled to n samples; a smaller amplitude is tried if the loop cannot follow;
    * any other arm: every joint around mid-travel (rad or m, :func:`_joint_amplitudes`), ``joint`` coordinates.

    ``extra["amplitude"]`` records the amplitude used (paper arms).
    """
    if robot.name == "paper-2r":
        return _paper_2r_samples(n, seed=seed, amplitude=PAPER_AMPLITUDES[0], name=name)
    if robot.closures:

        last: Exception | None = None
        for amplitude in PAPER_AMPLITUDES:
            base = _paper_2r_samples(period_samples(), seed=seed, amplitude=amplitude, name=name)
            base.extra.pop("motion")  # the 2R motion is not the closed loop's
            try:
                one = sixr2t_samples(robot, base=base)
            except TrajectoryError as exc:  # ClosureError, DeadPointError, a joint out of its travel
                last = exc
                continue
            one.extra["amplitude"] = amplitude
            one.extra["tiled_period"] = one.n
            return _tile(one, n)
        raise last  # type: ignore[misc]
    from .trajectories.common import joint_samples

    jmap = JointMap.from_model(robot.model, robot_name=robot.name)
    offset, amplitude = _joint_amplitudes(jmap)
    t, q, v, a, coeffs = _fourier(n, offset, amplitude, seed=seed)

    def configuration(theta, vel, acc):
        return jmap.configuration(theta), vel, acc

    return joint_samples(jmap, name=name, sampling="exact", t=t, theta=q, v=v, a=a,
                         extra={"kind": "fourier", "motion": FourierMotion(*coeffs, n, configuration)})


def bench_settings(robot):
    """The settings of a robot's benchmark: the paper's for its arms (gravity -y, RT at C); for other arms
    gravity -z and a 10 N downward load at the model's last frame (so that the load path is timed too)."""

    if robot.name in ("paper-2r", "paper-6r2t"):
        return PAPER.settings()
    frame = str(robot.model.frames[len(robot.model.frames) - 1].name)
    return Settings(gravity=(0.0, 0.0, -9.81), load=Load(frame=frame, force=(0.0, 0.0, -10.0)),
                    report={"load_frame": frame, "load_force": [0.0, 0.0, -10.0]})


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

    model, data = ctx.model, ctx.model.createData()
    q, v, tau = samples.q, samples.v, _torques(ctx, samples)

    def call():
        for i in range(len(q)):
            pin.aba(model, data, q[i], v[i], tau[i])
    return call


#: The proximal settings of the constraintDynamics baseline (absolute and relative accuracy, iterations),
#: as :meth:`dynval.closures.ClosedLoop.forward_dynamics` uses them.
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


# --- measuring -------------------------------------------------------------------------------------

def _timed(fn: Callable[[], Any]) -> tuple[float, float]:
    """(wall, CPU) seconds of one call, the garbage collector off."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        return time.perf_counter() - t0, time.process_time() - c0
    finally:
        if enabled:
            gc.enable()


def _timings(entry: dict[str, Any], times: Sequence[tuple[float, float]], n: int) -> None:
    walls, cpus = [w for w, _ in times], [c for _, c in times]
    entry.update(repeats=len(times), run_s=_spread(walls), cpu_s=_spread(cpus),
                 per_sample_s=_spread([w / n for w in walls]), cpu_per_sample_s=_spread([c / n for c in cpus]))


def _peak_bytes(fn: Callable[[], Any]) -> int:
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        fn()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return int(max(peak - before, 0))


def _spread(values: Sequence[float]) -> dict[str, float]:
    q1, med, q3 = (float(x) for x in np.percentile(values, [25, 50, 75]))
    return {"median": med, "q1": q1, "q3": q3, "min": float(min(values)), "max": float(max(values))}


@dataclass
class _State:
    """An item's progress over the sizes of one robot."""

    item: Item
    status: str = "ok"
    reason: str = ""
    first_call_s: float | None = None
    returned: int | None = None  # series (or arrays) the first call returned
    spent_s: float = 0.0  # wall time spent on this item (first call, repeats, memory run)
    probe: tuple[int, float] | None = None  # (n, wall s) of one extra call at a smaller size, for predict()
    memory_factor: float | None = None  # wall time of the tracemalloc run / of a timed call (last size)
    bytes_per_sample: float | None = None
    capped: str = ""
    sizes: list[dict[str, Any]] = field(default_factory=list)

    def measured(self) -> list[dict[str, Any]]:
        return [e for e in self.sizes if e.get("status") == "measured"]

    def predict(self, n: int) -> float | None:
        """Predicted time (s) of one call at n: affine through the last two measured sizes (the slope between
        5% and 100% of the last per-sample time), linear from the last one, or the first call's time."""
        points = sorted([(e["n"], e["run_s"]["median"]) for e in self.measured()] +
                        ([self.probe] if self.probe else []))
        if not points:
            return None if self.first_call_s is None else self.first_call_s * n / self.sizes[0]["n"]
        n2, t2 = points[-1]
        if len(points) == 1:
            return t2 * n / n2
        n1, t1 = points[-2]
        rate1, rate2 = t1 / n1, t2 / n2
        if rate2 > 1.2 * rate1:  # the cost per sample grows (e.g. an integrator whose steps shrink): follow it
            alpha = np.log(rate2 / rate1) / np.log(n2 / n1)
            return t2 * (n / n2) ** (1.0 + alpha)
        slope = min(max((t2 - t1) / (n2 - n1), 0.05 * rate2), rate2)
        return t2 + slope * (n - n2)


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:300]


def _returned(result: Any) -> int | None:
    if isinstance(result, (list, tuple)):
        return len(result)
    return None


def _measure_size(states: Sequence[_State], ctx: Context, samples, budget: Budget, *, memory: bool,
                  log: Callable[[str], None]) -> None:
    """Measure every item at one size.

    The repeats run in rounds over the items (one call of each item per round), so that a change of the
    machine's load during the size is shared by all items and the ratios between them stay fair.
    """

    n = samples.n
    active: list[tuple[_State, dict[str, Any], Callable[[], Any], int, list[float]]] = []

    def fail(st: _State, entry: dict[str, Any], exc: BaseException) -> None:
        if isinstance(exc, NotApplicableError):
            st.status, st.reason = "not-applicable", " ".join(str(exc).split())
            entry.update(status="skipped", reason=st.reason)
        else:  # the bench reports a failing item and goes on
            st.status, st.reason = "error", _error_text(exc)
            entry.update(status="error", reason=st.reason)

    for st in states:
        entry: dict[str, Any] = {"n": n}
        st.sizes.append(entry)
        if st.status != "ok" or st.capped:
            entry.update(status="skipped" if st.status != "ok" else "capped",
                         reason=st.reason if st.status != "ok" else st.capped)
            continue
        predicted = st.predict(n)
        last = st.measured()
        if predicted is not None and predicted > budget.run_s and st.probe is None and len(last) == 1 \
                and last[0]["n"] >= 4 and last[0]["run_s"]["median"] <= budget.run_s:
            # one point predicts linearly, which overestimates a call whose time is mostly fixed costs:
            # time one call at half the measured size and predict through both points
            try:
                m = last[0]["n"] // 2
                probe = st.item.prepare(ctx, head(samples, m))
                st.probe = (m, _timed(probe)[0])
                del probe
            except Exception:
                st.probe = None
            predicted = st.predict(n)
        if predicted is not None:
            predicted_bytes = (st.bytes_per_sample or 0.0) * n
            if predicted > budget.run_s or predicted_bytes > budget.max_bytes:
                why = (f"one call predicted {predicted:.3g} s (budget {budget.run_s:g} s)"
                       if predicted > budget.run_s else
                       f"one call predicted to allocate {predicted_bytes / 1e9:.3g} GB "
                       f"(budget {budget.max_bytes / 1e9:g} GB)")
                last = st.measured()
                st.capped = f"capped above N = {last[-1]['n'] if last else 0}: {why}"
                entry.update(status="capped", reason=st.capped)
                continue
        t_item = time.perf_counter()
        first_cpu = 0.0
        try:
            fn = st.item.prepare(ctx, samples)
            if st.first_call_s is None:
                t0, c0 = time.perf_counter(), time.process_time()
                result = fn()
                st.first_call_s = time.perf_counter() - t0
                first_cpu = time.process_time() - c0
                st.returned = _returned(result)
                del result
                predicted = st.first_call_s
        except Exception as exc:
            fail(st, entry, exc)
            continue
        finally:
            st.spent_s += time.perf_counter() - t_item
        if predicted is not None and st.first_call_s == predicted and predicted > budget.run_s:
            # the first call alone is over the budget: it is the only measurement, and the item stops here
            entry.update(status="measured", memory="not measured (time budget)",
                         note="the first call only (it includes one-time costs)")
            _timings(entry, [(predicted, first_cpu)], n)
            st.capped = f"capped above N = {n}: its first call took {predicted:.3g} s (budget {budget.run_s:g} s)"
            continue
        repeats = int(np.clip(budget.total_s / max(predicted or 0.0, 1e-9), budget.min_repeats, budget.max_repeats))
        active.append((st, entry, fn, repeats, []))
    for r in range(max((a[3] for a in active), default=0)):
        for i, (st, entry, fn, repeats, times) in enumerate(active):
            if r >= repeats or st.status != "ok":
                continue
            try:
                times.append(_timed(fn))
            except Exception as exc:
                fail(st, entry, exc)
                continue
            st.spent_s += times[-1][0]
            if r == 0:  # the repeats from the real time of a call, not the prediction
                wall = times[0][0]
                repeats = 1 if wall > budget.run_s else int(np.clip(budget.total_s / max(wall, 1e-9),
                                                                     budget.min_repeats, budget.max_repeats))
                active[i] = (st, entry, fn, repeats, times)
                if wall > 2 * budget.run_s:
                    st.capped = f"capped above N = {n}: one call took {wall:.3g} s (budget {budget.run_s:g} s)"
    for st, entry, fn, repeats, times in active:
        if st.status != "ok":
            continue
        entry["status"] = "measured"
        _timings(entry, times, n)
        call = entry["run_s"]["min"]
        if memory and call * (st.memory_factor or 1.0) <= budget.run_s / 2:
            t0 = time.perf_counter()
            try:
                peak = _peak_bytes(fn)
            except Exception as exc:
                fail(st, entry, exc)
                continue
            finally:
                st.spent_s += time.perf_counter() - t0
            st.memory_factor = (time.perf_counter() - t0) / max(call, 1e-9)
            entry.update(peak_bytes=peak, bytes_per_sample=peak / n)
            st.bytes_per_sample = peak / n
        else:
            entry["memory"] = "not measured (time budget)" if memory else "not measured"
        log(f"{ctx.robot.name} N={n} {st.item.id}: {entry[COST][STAT] * 1e6:.4g} us/sample CPU "
            f"({len(times)} runs)")
    active.clear()
    gc.collect()


def machine_info(threads: int) -> dict[str, Any]:
    """CPU model (from /proc/cpuinfo), CPU and thread counts, the threading environment."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        available = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        available = os.cpu_count() or 1
    env = {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OMP_WAIT_POLICY", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                      "DYNVAL_THREADS") if k in os.environ}
    return {"cpu_model": cpu, "cpu_count": os.cpu_count(), "cpus_available": available,
            "threads": threads, "threads_note": "threads of the batched Pinocchio calls of the references and "
                                                "the pipeline ($DYNVAL_THREADS, default 1); the bare baseline "
                                                "runs on 1; the 'xP' items on all available CPUs",
            "environment": env,
            "system": f"{platform.system()} {platform.release()}", "python": platform.python_version()}


def versions() -> dict[str, str]:
    import matplotlib  # the figures' renderer; only the benchmark of figures needs it

    return {**io_versions(), "matplotlib": matplotlib.__version__}


def _git() -> dict[str, Any] | None:
    import subprocess

    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True, text=True,
                                timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    if commit.returncode != 0:
        return None
    return {"commit": commit.stdout.strip(), "dirty": bool(dirty.stdout.strip())}


def _robot_label(spec: str) -> tuple[str, str, str]:
    """``name[:model]`` -> (name, model, file stem)."""
    name, _, model = spec.partition(":")
    stem = f"{name}-{model}" if model else name
    return name, model, stem


def bench_robot(spec: str, sizes: Sequence[int], budget: Budget, *, threads: int, parallel: int | None = None,
                memory: bool = True, only: Sequence[str] | None = None,
                log: Callable[[str], None] = lambda s: None) -> dict[str, Any]:
    """Benchmark one robot (``name[:model]``); returns its results document (see the module docstring).

    ``threads``: of the pipeline and the references (the library's default); ``parallel``: the threads of
    the extra ``pipeline xP`` and ``pin.rneaInParallel xP`` items (default: the CPUs available).
    """

    name, model, stem = _robot_label(spec)
    doc: dict[str, Any] = {"schema": SCHEMA, "robot": {"spec": spec, "file": stem}}
    try:
        robot = load_robot(name, model=model or "literal")
    except Exception as exc:
        doc.update(status="error", reason=_error_text(exc))
        return doc
    ctx = Context(robot=robot, settings=bench_settings(robot), threads=threads)
    doc["robot"].update(robot.describe(), nq=robot.nq, nv=robot.nv, closures=len(robot.closures))
    doc["settings"] = {"gravity": list(ctx.settings.gravity),
                       "load": None if ctx.settings.load is None else
                       {"frame": ctx.settings.load.frame, "force": list(ctx.settings.load.force)}}

    items = items_for(robot, threads, available_cpus() if parallel is None else parallel)
    if only:
        items = [it for it in items if it.id in only or it.kind in only]
    states = [_State(it) for it in items]
    doc["load_average_at_start"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    trajectory: dict[str, Any] = {"kind": "fourier", "dt": DT, "base_frequency": BASE_FREQUENCY,
                                  "harmonics": HARMONICS, "seed": SEED, "sampling": "exact", "build_s": {}}
    for n in sizes:
        t0 = time.perf_counter()
        try:
            samples = synthetic_samples(robot, n)
        except Exception as exc:
            doc.update(status="error", reason=f"no synthetic trajectory: {_error_text(exc)}")
            return doc
        trajectory["build_s"][str(n)] = time.perf_counter() - t0
        for key in ("amplitude", "tiled_period"):
            if key in samples.extra:
                trajectory[key] = samples.extra[key]
        trajectory["coordinates"] = samples.coordinates
        _measure_size(states, ctx, samples, budget, memory=memory, log=log)
        del samples
        gc.collect()
    doc["trajectory"] = trajectory
    bare = {e["n"]: e for st in states if st.item.id == BARE for e in st.sizes if e.get("status") == "measured"}
    out_items = []
    for st in states:
        for e in st.sizes:
            if e.get("status") == "measured" and e["n"] in bare:
                e["ratio_to_bare"] = e[COST][STAT] / bare[e["n"]][COST][STAT]
                e["ratio_to_bare_wall_min"] = e["per_sample_s"]["min"] / bare[e["n"]]["per_sample_s"]["min"]
            if e.get("status") == "measured" and st.item.variants > 1:
                e["per_variant_sample_s"] = e[COST][STAT] / st.item.variants
                e["variant_samples_per_s"] = 1.0 / e["per_variant_sample_s"]
        measured = [e for e in st.sizes if e.get("status") == "measured"]
        note = ""
        if st.returned == 0:
            note = "returned nothing on these samples (the times are of finding that out)"
        out_items.append({"id": st.item.id, "kind": st.item.kind, "title": st.item.title, "variants": st.item.variants,
                          "python_loop_per_sample": st.item.loop, "status": st.status, "reason": st.reason,
                          "first_call_s": st.first_call_s, "returned": st.returned, "note": note,
                          "spent_s": st.spent_s,
                          "capped": st.capped, "largest_n": measured[-1]["n"] if measured else None,
                          "sizes": st.sizes})
    doc["items"] = out_items
    doc["status"] = "ok"
    return doc


# --- the paper study -------------------------------------------------------------------------------

def bench_paper_study(*, repeats: int, figures: bool = True, figure_repeats: int = 1) -> dict[str, Any]:
    """Wall and CPU time of the full paper study (every method, variant and reference, both trajectories)
    without report files (medians of ``repeats``), and wall time with ``write_report`` (figures included;
    ``figure_repeats`` runs), literal model."""
    import tempfile


    doc: dict[str, Any] = {"trajectories": list(TRAJECTORIES), "model": "literal", "repeats": repeats,
                           "figure_repeats": figure_repeats if figures else 0}
    cold = {}
    for trajectory in TRAJECTORIES:
        t0 = time.perf_counter()
        paper_study(trajectory=trajectory)
        cold[trajectory] = time.perf_counter() - t0
    doc["first_call_s"] = cold
    warm = {tr: [_timed(lambda tr=tr: paper_study(trajectory=tr)) for _ in range(repeats)] for tr in TRAJECTORIES}
    doc["study_s"] = {tr: _spread([w for w, _ in v]) for tr, v in warm.items()}
    doc["study_cpu_s"] = {tr: _spread([c for _, c in v]) for tr, v in warm.items()}
    doc["study_total_s"] = sum(statistics.median([w for w, _ in v]) for v in warm.values())
    doc["study_total_cpu_s"] = sum(statistics.median([c for _, c in v]) for v in warm.values())
    if figures:
        runs = []
        try:
            with tempfile.TemporaryDirectory() as tmp:
                for r in range(figure_repeats):
                    total = 0.0
                    for tr in TRAJECTORIES:
                        t0 = time.perf_counter()
                        study = paper_study(trajectory=tr)
                        write_report(study, Path(tmp) / f"{tr}-{r}", figures=True)
                        total += time.perf_counter() - t0
                    runs.append(total)
            doc["with_figures_total_s"] = _spread(runs)
        except Exception as exc:  # the report code is another module's; its failure is a result here
            doc["with_figures_error"] = _error_text(exc)
    return doc


# --- targets ---------------------------------------------------------------------------------------

def _entry(doc: dict[str, Any], item_id: str, n: int | None = None) -> dict[str, Any] | None:
    """The measured size entry of an item (at n, or its largest measured n)."""
    for it in doc.get("items", ()):
        if it["id"] != item_id:
            continue
        measured = [e for e in it["sizes"] if e.get("status") == "measured" and (n is None or e["n"] == n)]
        return measured[-1] if measured else None
    return None


def _target(tid: str, robot: str, what: str, value: float | None, limit: float, *, at_most: bool = True,
            note: str = "") -> dict[str, Any]:
    met = None if value is None else (value <= limit if at_most else value >= limit)
    return {"id": tid, "robot": robot, "what": what, "value": value, "limit": limit,
            "comparison": "<=" if at_most else ">=", "met": met, "note": note}


def evaluate_targets(docs: Sequence[dict[str, Any]], paper: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The issue's targets, from the results of one run (``met`` is None where a number is missing)."""
    out = []
    for doc in docs:
        if doc.get("status") != "ok":
            continue
        stem = doc["robot"]["file"]
        name = doc["robot"].get("name")
        bare = _entry(doc, BARE)
        if name == "paper-2r":
            pipe = _entry(doc, PIPELINE)
            same_n = _entry(doc, BARE, pipe["n"]) if pipe else None
            value = pipe[COST][STAT] / same_n[COST][STAT] if pipe and same_n else None
            threaded = next((it["id"] for it in doc["items"] if it["id"].startswith(f"{BARE} x")), None)
            note = f"N = {pipe['n']}" if pipe else "pipeline not measured"
            if pipe and threaded:
                bt = _entry(doc, threaded, pipe["n"])
                if bt:
                    note += (f"; against {threaded} (wall): "
                             f"{pipe['per_sample_s'][STAT] / bt['per_sample_s'][STAT]:.3g}x")
            if pipe and threaded:
                pt = _entry(doc, f"{PIPELINE} x{threaded.rsplit('x', 1)[1]}", pipe["n"])
                if pt:
                    note += (f"; {PIPELINE} x{threaded.rsplit('x', 1)[1]} / bare (wall): "
                             f"{pt['per_sample_s'][STAT] / same_n['per_sample_s'][STAT]:.3g}x")
            out.append(_target("pipeline-vs-bare", stem, "reference pipeline (tau + load, T) per sample / bare "
                               "pin.rneaInParallel (1 thread) per sample", value, 1.5, note=note))
            for mid in ("kinetostatics", "method1", "method2"):
                e = _entry(doc, mid)
                rate = e.get("variant_samples_per_s", 1.0 / e[COST][STAT]) if e else None
                out.append(_target(f"{mid}-throughput", stem, f"{mid}: samples per second per variant",
                                   rate, 1e7, at_most=False, note=f"N = {e['n']}" if e else "not measured"))
        if doc["robot"].get("closures"):
            ref = _entry(doc, "constraint")
            cd = _entry(doc, "pin.constraintDynamics loop", ref["n"]) if ref else None
            if ref and cd is None:
                cd = _entry(doc, "pin.constraintDynamics loop")
            value = ref[COST][STAT] / cd[COST][STAT] if ref and cd else None
            note = (f"constraint at N = {ref['n']}, constraintDynamics at N = {cd['n']}" if ref and cd
                    else "not measured")
            out.append(_target("constraint-vs-constraintDynamics", stem, "constraint reference per sample / "
                               "pin.constraintDynamics loop per sample", value, 2.0, note=note))
        for it in doc["items"]:
            measured = {e["n"]: e for e in it["sizes"] if e.get("status") == "measured"}
            if len(measured) < 2:
                continue
            top = max(measured)
            low = top // 100
            if low not in measured:
                continue
            r = measured[top][COST][STAT] / measured[low][COST][STAT]
            out.append(_target("linear-time", stem, f"{it['id']}: per-sample time at N = {top} / at N = {low}", r, 1.5))
            if "bytes_per_sample" in measured[top] and "bytes_per_sample" in measured[low] and \
                    measured[low]["bytes_per_sample"] > 0:
                rm = measured[top]["bytes_per_sample"] / measured[low]["bytes_per_sample"]
                out.append(_target("linear-memory", stem, f"{it['id']}: bytes per sample at N = {top} / at N = {low}",
                                   rm, 1.5))
        del bare
    if paper:
        cpu = paper.get("study_total_cpu_s")
        out.append(_target("paper-study", "paper-2r-literal", "full paper study (both trajectories, no figures), "
                           "s of CPU", cpu, 0.5, note=(f"wall {paper['study_total_s']:.3g} s" if cpu is not None
                                                      else paper.get("error", ""))))
        if "with_figures_total_s" in paper or "with_figures_error" in paper:
            wall = paper.get("with_figures_total_s", {}).get("median")
            out.append(_target("paper-study-figures", "paper-2r-literal",
                               "paper study with write_report (figures, drawn in worker processes), both "
                               "trajectories, s of wall time", wall, 5.0, note=paper.get("with_figures_error", "")))
    return out


# --- output ----------------------------------------------------------------------------------------

def _fmt_time(s: float | None) -> str:
    if s is None:
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if s >= scale:
            return f"{s / scale:.3g} {unit}"
    return f"{s / 1e-9:.3g} ns"


def _fmt_bytes(b: float | None) -> str:
    if b is None:
        return "-"
    return f"{b:.3g} B" if b < 1e4 else f"{b / 1e3:.3g} kB"


def table_rows(doc: dict[str, Any], sizes: Sequence[int]) -> list[list[str]]:
    """[item, kind, CPU per sample at each size, ratio to bare and wall/CPU at the largest size, B/sample, note]."""
    rows = []
    for it in doc.get("items", ()):
        by_n = {e["n"]: e for e in it["sizes"]}
        cells = [it["id"], it["kind"]]
        for n in sizes:
            e = by_n.get(n)
            if e is None or e.get("status") != "measured":
                cells.append({"capped": "capped", "skipped": "n/a", "error": "error"}.get(
                    (e or {}).get("status", ""), "-"))
                continue
            cells.append(_fmt_time(e[COST][STAT]))
        measured = [e for e in it["sizes"] if e.get("status") == "measured"]
        last = measured[-1] if measured else None
        cells.append(f"{last['ratio_to_bare']:.3g}x" if last and "ratio_to_bare" in last else "-")
        cells.append(f"{last['run_s']['median'] / last['cpu_s']['median']:.2g}" if last and last["cpu_s"]["median"] > 0
                     else "-")
        cells.append(_fmt_bytes(last.get("bytes_per_sample")) if last else "-")
        note = it["reason"] if it["status"] != "ok" else "; ".join(x for x in (it.get("note"), it.get("capped")) if x)
        if it["variants"] > 1:
            note = (f"{it['variants']} variants per call" + (f"; {note}" if note else ""))
        cells.append(note)
        rows.append(cells)
    return rows


def _n_label(n: int) -> str:
    exp = int(round(np.log10(n))) if n > 0 else 0
    return f"N=1e{exp}" if 10**exp == n else f"N={n}"


def print_tables(docs: Sequence[dict[str, Any]], targets: Sequence[dict[str, Any]], sizes: Sequence[int],
                 paper: dict[str, Any] | None = None, *, file=None) -> None:
    """The results as rich tables (one per robot, then the paper study and the targets)."""
    from rich.console import Console
    from rich.table import Table

    out = file or sys.stdout
    tty = bool(getattr(out, "isatty", lambda: False)())
    console = Console(file=out, highlight=False, soft_wrap=False, width=None if tty else 200)
    for doc in docs:
        stem = doc["robot"]["file"]
        if doc.get("status") != "ok":
            console.print(f"{stem}: not benchmarked ({doc.get('reason', '')})")
            continue
        table = Table(title=f"{stem}: CPU time per sample (median of the repeats); x bare = that / bare {BARE} "
                            "(1 thread) at the item's largest N; wall/cpu = how much the machine's load added",
                      title_justify="left")
        for col, justify in (("item", "left"), ("kind", "left"), *[(_n_label(n), "right") for n in sizes],
                             ("x bare", "right"), ("wall/cpu", "right"), ("mem/sample", "right"),
                             ("note", "left")):
            table.add_column(col, justify=justify, overflow="fold")
        for cells in table_rows(doc, sizes):
            table.add_row(*cells)
        console.print(table)
    if paper and "study_total_s" in paper:
        line = (f"paper study (both trajectories, literal, no files): {paper['study_total_s']:.3g} s wall, "
                f"{paper['study_total_cpu_s']:.3g} s CPU")
        if "with_figures_total_s" in paper:
            line += f"; with write_report and figures: {paper['with_figures_total_s']['median']:.3g} s wall"
        if "with_figures_error" in paper:
            line += f"; write_report failed: {paper['with_figures_error']}"
        console.print(line)
    elif paper:
        console.print(f"paper study: {paper.get('error', 'not measured')}")
    if targets:
        table = Table(title="targets", title_justify="left")
        for col in ("target", "robot", "what", "value", "limit", "met"):
            table.add_column(col, overflow="fold")
        for t in targets:
            if t["id"].startswith("linear") and t["met"]:
                continue  # only failing linearity checks are listed (all are in the JSON)
            value = "-" if t["value"] is None else f"{t['value']:.3g}"
            met = {True: "yes", False: "NO", None: "?"}[t["met"]]
            table.add_row(t["id"], t["robot"], t["what"] + (f" ({t['note']})" if t["note"] else ""), value,
                          f"{t['comparison']} {t['limit']:g}", met)
        linear = [t for t in targets if t["id"].startswith("linear")]
        console.print(table)
        console.print(f"linearity checks: {sum(bool(t['met']) for t in linear)} of {len(linear)} within "
                      "1.5x (failures listed above)")


def markdown_summary(docs: Sequence[dict[str, Any]], targets: Sequence[dict[str, Any]],
                     paper: dict[str, Any] | None = None) -> str:
    """A compact Markdown summary (for the README): per robot, each measured item's CPU time per sample at
    N = 10^4 and at its largest N, its ratio to bare there; then the paper study and the targets."""
    lines = []
    for doc in docs:
        if doc.get("status") != "ok":
            lines += [f"**{doc['robot']['file']}**: not benchmarked ({doc.get('reason', '')})", ""]
            continue
        m = doc["machine"]
        lines += [f"**{doc['robot']['file']}** ({doc['robot']['nv']} dof; {m['cpu_model']}, {m['cpus_available']} CPUs, "
                  f"load average {doc['load_average_at_start'][0]:.1f} at the start)", "",
                  "| item | kind | CPU/sample at N=1e4 | at largest N | largest N | x bare there | note |",
                  "|---|---|---:|---:|---:|---:|---|"]
        for it in doc["items"]:
            measured = [e for e in it["sizes"] if e.get("status") == "measured"]
            if not measured:
                continue
            at4 = next((e for e in measured if e["n"] == 10_000), None)
            last = measured[-1]
            note = "; ".join(x for x in (it.get("note"), it.get("capped")) if x)
            note = note.replace("|", "/")
            lines.append(f"| {it['id']} | {it['kind']} | {_fmt_time(at4[COST][STAT]) if at4 else '-'} | "
                         f"{_fmt_time(last[COST][STAT])} | {last['n']:.0e} | "
                         f"{last.get('ratio_to_bare', float('nan')):.3g} | {note} |")
        skipped = [it["id"] for it in doc["items"] if it["status"] != "ok"]
        if skipped:
            lines.append(f"\nNot applicable here: {', '.join(skipped)}.")
        lines.append("")
    if paper and "study_total_s" in paper:
        text = (f"Paper study (every method, variant and reference, both trajectories, literal model, no files): "
                f"{paper['study_total_cpu_s']:.3g} s CPU, {paper['study_total_s']:.3g} s wall")
        if "with_figures_total_s" in paper:
            text += f"; with `write_report` and its figures: {paper['with_figures_total_s']['median']:.3g} s wall"
        lines += [text + ".", ""]
    if targets:
        lines += ["| target | robot | value | limit | met |", "|---|---|---:|---:|---|"]
        for t in targets:
            if t["id"].startswith("linear"):
                continue
            value = "-" if t["value"] is None else f"{t['value']:.3g}"
            lines.append(f"| {t['id']} | {t['robot']} | {value} | {t['comparison']} {t['limit']:g} | "
                         f"{ {True: 'yes', False: 'no', None: '?'}[t['met']]} |")
        linear = [t for t in targets if t["id"].startswith("linear")]
        bad = [f"{t['robot']}: {t['what']} = {t['value']:.3g}" for t in linear if t["met"] is False]
        lines += ["", f"Linear cost (per-sample CPU time at the largest N / at N/100 <= 1.5, and the same for bytes "
                      f"per sample): {sum(bool(t['met']) for t in linear)} of {len(linear)} checks pass"
                  + (f"; not: {'; '.join(bad)}." if bad else ".")]
    return "\n".join(lines) + "\n"


#: Matplotlib settings of the plots (fixed, independent of the user's matplotlibrc).
PLOT_STYLE = {"font.family": "DejaVu Sans", "font.size": 8.0, "axes.grid": True, "grid.alpha": 0.35,
              "lines.linewidth": 1.2, "lines.markersize": 3.5, "legend.fontsize": 6.5, "axes.unicode_minus": True,
              "svg.hashsalt": "dynval", "path.simplify": False}
PLOT_DPI = 100
KIND_STYLE = {"method": "-", "reference": "-.", "pipeline": "-", "baseline": "--"}
KIND_MARKER = {"method": "o", "reference": "s", "pipeline": "D", "baseline": "^"}


def plot(doc: dict[str, Any], path: Path) -> Path:
    """Log-log plot of the per-sample median time against N for every measured item (PNG, no metadata)."""
    import matplotlib

    if matplotlib.get_backend().lower() != "agg":
        matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    colors = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#8c564b", "#7f7f7f",
              "#bcbd22", "#17becf", "#9467bd", "#F0E442", "#ff9896", "#98df8a", "#c5b0d5", "#c49c94", "#f7b6d2")
    with matplotlib.rc_context({**matplotlib.rcParamsDefault, **PLOT_STYLE}):
        fig = Figure(figsize=(10.0, 6.0), dpi=PLOT_DPI)
        ax = fig.add_subplot(1, 1, 1)
        drawn = 0
        for i, it in enumerate(doc.get("items", ())):
            pts = [(e["n"], e[COST][STAT], e[COST]["min"], e[COST]["max"])
                   for e in it["sizes"] if e.get("status") == "measured"]
            if not pts:
                continue
            n, med, lo, hi = (np.array(c, dtype=float) for c in zip(*pts))
            color = colors[i % len(colors)]
            style = KIND_STYLE.get(it["kind"], "-")
            width = 2.4 if it["id"] in (BARE, PIPELINE) else 1.2
            ax.plot(n, med, style, marker=KIND_MARKER.get(it["kind"], "o"), color=color, linewidth=width,
                    label=f"{it['id']} ({it['kind']})")
            ax.fill_between(n, lo, hi, color=color, alpha=0.15, linewidth=0)
            drawn += 1
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("N (samples)")
        ax.set_ylabel("CPU time per sample (s), median; band: min to max")
        ax.set_title(f"{doc['robot']['file']}: CPU time per sample against N")
        if drawn:
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
        fig.subplots_adjust(left=0.08, right=0.68, top=0.93, bottom=0.09)
        fig.savefig(path, format="png", dpi=PLOT_DPI, metadata={"Software": None})
    return path


def write_json(doc: dict[str, Any], path: Path) -> Path:
    """``doc`` as indented JSON (no NaN: a non-finite number is null), written atomically."""
    return write_atomically(path, dumps_json(doc, nonfinite_as_null=True))


# --- entry points ----------------------------------------------------------------------------------

def default_threads() -> int:

    return batched_threads()


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help=f"N = {', '.join(str(n) for n in QUICK_SIZES)} and a small time budget (about a minute)")
    p.add_argument("--robots", default=None,
                   help=f"comma-separated name[:model] (default: {','.join(ROBOTS)})")
    p.add_argument("--sizes", default=None, help="comma-separated sample counts (default: 1e2..1e6; --quick: 1e1..1e4)")
    p.add_argument("--items", default=None,
                   help="comma-separated item ids or kinds (method, reference, pipeline, baseline) to time")
    p.add_argument("--out", default="benchmarks/results", help="folder for <robot>.json and <robot>.png")
    p.add_argument("--budget", default=None,
                   help=f"the longest one call may take, s (default {FULL.run_s:g}; --quick {QUICK.run_s:g}); "
                        "an item whose next size would take longer is capped")
    p.add_argument("--threads", default=None,
                   help="threads of the references' batched Pinocchio calls (default: $DYNVAL_THREADS, else 1)")
    p.add_argument("--no-memory", dest="memory", action="store_false", help="skip the tracemalloc runs")
    p.add_argument("--no-plot", dest="plot", action="store_false", help="write no PNG")
    p.add_argument("--no-paper-study", dest="paper_study", action="store_false",
                   help="skip the timing of the full paper study")
    p.add_argument("--no-figures", dest="figures", action="store_false",
                   help="time the paper study without write_report's figures (always so with --quick)")
    p.add_argument("--verbose", action="store_true", help="log each measurement on stderr")


def _int_list(text: str, what: str) -> list[int]:

    try:
        out = [int(float(x)) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SettingsError(f"--{what}: expected comma-separated numbers, got {text!r}") from None
    if not out or any(n < 3 for n in out):
        raise SettingsError(f"--{what}: every sample count must be at least 3, got {text!r}")
    return sorted(set(out))


def run(args: argparse.Namespace) -> int:
    """Run the benchmark as parsed by :func:`add_arguments`; 0 on success."""

    # OpenMP threads that spin after a parallel call would steal the core of the next measurement
    # (effective only if Pinocchio's OpenMP runtime is not loaded yet; recorded in machine.environment)
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    sizes = _int_list(args.sizes, "sizes") if args.sizes else list(QUICK_SIZES if args.quick else SIZES)
    budget = QUICK if args.quick else FULL
    if args.budget is not None:
        try:
            run_s = float(args.budget)
        except ValueError:
            raise SettingsError(f"--budget must be a number of seconds, got {args.budget!r}") from None
        if not run_s > 0:
            raise SettingsError(f"--budget must be positive, got {args.budget!r}")
        budget = Budget(run_s=run_s, total_s=2 * run_s, max_repeats=budget.max_repeats, max_bytes=budget.max_bytes)
    if args.threads is not None:

        os.environ["DYNVAL_THREADS"] = str(whole_number_option(args.threads, "threads"))
    threads = default_threads()
    robots = [r.strip() for r in args.robots.split(",") if r.strip()] if args.robots else list(ROBOTS)
    if args.robots:  # robots asked for by name must exist (the default list reports one that does not load)
        from .robots import resolve_robot

        for spec in robots:
            name, model, _ = _robot_label(spec)
            resolve_robot(name, model=model or "literal")
    only = [x.strip() for x in args.items.split(",") if x.strip()] if args.items else None
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def log(text: str) -> None:
        if args.verbose:
            print(text, file=sys.stderr, flush=True)

    common = {"versions": versions(), "machine": machine_info(threads), "git": _git(),
              "run": {"quick": bool(args.quick), "sizes": sizes, "budget": vars(budget), "memory": MEMORY_METHOD,
                      "timer": TIMER, "baseline": f"{BARE}, 1 thread"}}
    docs = []
    t_all = time.perf_counter()
    for spec in robots:
        t0 = time.perf_counter()
        doc = bench_robot(spec, sizes, budget, threads=threads, memory=args.memory, only=only, log=log)
        doc.update(common)
        doc["wall_s"] = time.perf_counter() - t0
        docs.append(doc)
        log(f"{doc['robot']['file']}: {doc['wall_s']:.1f} s")
    paper = None
    if args.paper_study:
        try:
            # --quick times the study without figures (drawing them takes longer than the rest of --quick)
            paper = bench_paper_study(repeats=1 if args.quick else 3, figures=args.figures and not args.quick)
        except Exception as exc:
            paper = {"error": _error_text(exc)}
        paper.update({"schema": SCHEMA, **common})
    targets = evaluate_targets(docs, paper)
    for doc in docs:
        stem = doc["robot"]["file"]
        doc["targets"] = [t for t in targets if t["robot"] == stem]
        write_json(doc, out / f"{stem}.json")
        if args.plot and doc.get("status") == "ok":
            plot(doc, out / f"{stem}.png")
    if paper is not None:
        paper["targets"] = [t for t in targets if t["id"].startswith("paper-study")]
        write_json(paper, out / "paper-study.json")
    (out / "summary.md").write_text(markdown_summary(docs, targets, paper), encoding="utf-8")
    print_tables(docs, targets, sizes, paper)
    print(f"results: {out}/ ({time.perf_counter() - t_all:.0f} s)")
    return 0


def add_subcommand(sub) -> None:
    """Add ``bench`` to the ``dynval`` subparsers (``dynval bench --quick`` ...)."""
    b = sub.add_parser("bench", help="time every method and reference per sample against bare Pinocchio "
                                     "(writes benchmarks/results/<robot>.json and .png)")
    add_arguments(b)


def main(argv: Sequence[str] | None = None) -> int:
    """``python benchmarks/run.py [options]`` (the same options as ``dynval bench``)."""

    parser = _Parser(prog="benchmarks/run.py", description=__doc__.splitlines()[0])
    add_arguments(parser)
    try:
        return run(parser.parse_args(argv))
    except DynvalError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return 2


__all__ = ["ROBOTS", "SIZES", "QUICK_SIZES", "synthetic_samples", "bench_robot", "bench_paper_study",
           "evaluate_targets", "main", "run", "add_arguments", "add_subcommand"]
