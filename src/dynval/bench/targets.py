"""The targets the benchmark checks: ratios against bare ``pin.rneaInParallel`` taken in the same run."""

from __future__ import annotations

from typing import Any, Sequence

from .common import BARE, COST, PIPELINE, STAT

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
