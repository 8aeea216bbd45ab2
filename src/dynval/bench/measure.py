"""Measuring: CPU time per sample (median over repeats, garbage collector off), peak memory (tracemalloc),
the budget's caps, and one robot's whole table (:func:`bench_robot`)."""

from __future__ import annotations

import gc
import os
import platform
import time
import tracemalloc
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import NotApplicableError
from ..io import versions as io_versions
from ..references.batched import available_cpus
from ..robots import load_robot
from .common import BARE, BASE_FREQUENCY, COST, DT, HARMONICS, SCHEMA, SEED, STAT, Budget
from .items import Context, Item, items_for
from .samples import bench_settings, head, synthetic_samples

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
            if key in samples.case:
                trajectory[key] = samples.case[key]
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
