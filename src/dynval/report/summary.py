"""Sentences and tables generated from the rows: the report's words come from its numbers.

Nothing here names a method or a reference: it groups the rows it is given by (source, variant,
reference) and compares each group's rows on the method's own samples with its rows on the exact
samples, which separates the error of a formula from the error of the finite differences.

Methods are the ids registered in :data:`dynval.methods.METHODS`; any other source (``rnea``, ``crba``,
``nle``, ``constraint``...) is an engine or reference checked against a reference, and its rows are
described as reference against reference. Absolute errors are only compared within one unit (``max
|error| per unit``); a pick across units is by the relative error (|error| / the scale of the quantity's
family over the trajectory, :mod:`dynval.scales`) and says so.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..metrics import TARGET_SOURCE, Row, sample_list


def fmt(x: float | None, digits: int = 3) -> str:
    """A number for people: 3 significant digits, or ``-`` for None."""
    if x is None:
        return "-"
    if x == 0:
        return "0"
    return f"{x:.{digits}g}"


@dataclass(frozen=True)
class Budget:
    """One quantity of one (source, variant, reference): error on the same samples vs on exact ones."""

    source: str
    variant: str
    reference: str
    quantity: str
    coordinates: str
    unit: str
    same: Row | None
    exact: Row | None


def error_budget(rows: Sequence[Row], *, own_sampling: str = "paper-fd", exact_sampling: str = "exact") -> list[Budget]:
    """Pair each row on the method's own sampling with its twin on the exact sampling."""
    table: dict[tuple, dict[str, Row]] = defaultdict(dict)
    for r in rows:
        table[(r.source, r.variant, r.reference, r.quantity, r.coordinates, r.unit)][r.sampling] = r
    out = []
    for key in sorted(table):
        by = table[key]
        if own_sampling in by or exact_sampling in by:
            out.append(Budget(*key, same=by.get(own_sampling), exact=by.get(exact_sampling)))
    return out


def _worst(rows: Iterable[Row]) -> Row | None:
    rows = [r for r in rows if r is not None and r.max_abs_error is not None]
    return max(rows, key=lambda r: (r.max_rel_error or 0.0, r.max_abs_error)) if rows else None


def _where(r: Row) -> str:
    return f"{r.quantity} ({r.coordinates}), k = {r.k_at_max}"


def is_method(row: Row) -> bool:
    """Whether a row compares a method with a reference (``Row.kind``); other rows are engines checked
    against each other, or simulations against their targets."""
    return row.kind == "method"


def largest_per_unit(rows: Iterable[Row]) -> list[Row]:
    """The row with the largest max |error| of each unit (units sorted): errors in different units are
    never ranked against one another."""
    best: dict[str, Row] = {}
    for r in rows:
        if r is None or r.max_abs_error is None:
            continue
        b = best.get(r.unit)
        if b is None or r.max_abs_error > b.max_abs_error:
            best[r.unit] = r
    return [best[u] for u in sorted(best)]


def per_unit_text(rows: Iterable[Row], *, name_source: bool = False) -> str:
    """``max |error|`` of the rows, one figure per unit: "1.7e-11 N (F4 (joint), k = 1); 2.2e-15 kg*m (...)"."""
    items = largest_per_unit(rows)
    parts = [f"{fmt(r.max_abs_error)} {r.unit} ({_where(r)}" + (f", `{r.source}`" if name_source else "") + ")"
             for r in items]
    return ("max |error| per unit: " if len(items) > 1 else "max |error| ") + "; ".join(parts)


def _tolerance_text(rows: Sequence[Row]) -> str:
    tols = sorted({r.tolerance for r in rows})
    return f"the tolerance {fmt(tols[0])}" if len(tols) == 1 else "each row's tolerance"


def summary_sentences(rows: Sequence[Row], *, own_sampling: str = "paper-fd") -> list[str]:
    """Three or four sentences per (source, reference) group, generated from the numbers.

    An absolute error is only ever compared with errors of the same unit (``max |error| per unit``); a
    choice across units is by the relative error (|error| / its scale) and says so.
    """
    groups: dict[tuple[str, str], dict[str, list[Row]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        groups[(r.source, r.reference)][r.variant].append(r)
    out = []
    for (source, reference), variants in sorted(groups.items()):
        agree, disagree = [], []
        method = all(is_method(r) for vrows in variants.values() for r in vrows)
        for variant, vrows in sorted(variants.items()):
            same = [r for r in vrows if r.sampling == own_sampling]
            if not same:
                continue
            # a method is judged on its own samples (elsewhere the input's error adds); two engines or
            # references fed the same samples must agree on every sampling
            verdicts = {r.verdict_where_defined or r.verdict for r in (same if method else vrows)}
            (agree if verdicts <= {"pass"} else disagree).append((variant, same, vrows))
        label = lambda v: f"`{source}`" + (f" `{v}`" if v else "")  # noqa: E731
        for variant, same, vrows in agree:
            worst = _worst(same)
            text = (f"{label(variant)} agrees with `{reference}` on the same samples: {per_unit_text(same)}, "
                    f"within {_tolerance_text(same)}, "
                    + ("so its formula is exact." if method else "so the two computations agree.")) if worst else ""
            exact = _worst(r for r in vrows if r.sampling != own_sampling)
            if worst and exact and not method:  # two engines fed the same other samples: one more agreement
                for sampling in sorted({r.sampling for r in vrows} - {own_sampling}):
                    text += f" On the `{sampling}` samples: " + per_unit_text(
                        [r for r in vrows if r.sampling == sampling]) + "."
            elif worst and exact:
                text += (f" Against `{reference}` on the `{exact.sampling}` samples the same output is off by up "
                         f"to {fmt(100 * (exact.max_rel_error or 0))} % of its scale (its largest "
                         f"relative error: {fmt(exact.max_abs_error)} {exact.unit} in {_where(exact)}): all of that "
                         f"is the error of the `{own_sampling}` input, not of the formula.")
            undefined = sorted({k for r in vrows for k in r.undefined_at})
            if undefined:
                text += f" Undefined at k = {_klist(undefined)} (see the rows' notes)."
            if text:
                out.append(text)
        for variant, same, vrows in disagree:
            worst = _worst(same)
            if not method:  # two computations fed the same samples: where they differ, sampling by sampling
                parts = []
                for sampling in sorted({r.sampling for r in vrows}):
                    failing = [r for r in vrows if r.sampling == sampling
                               and (r.verdict_where_defined or r.verdict) not in ("pass", "undefined")]
                    if failing:
                        parts.append(f"on the `{sampling}` samples {per_unit_text(failing)}")
                out.append(f"{label(variant)} and `{reference}` DISAGREE although fed the same samples: "
                           + "; ".join(parts) + f" (beyond {_tolerance_text(vrows)}).")
                continue
            if worst is None:
                out.append(f"{label(variant)} cannot be compared with `{reference}`: every sample is undefined.")
                continue
            text = (f"{label(variant)} disagrees with `{reference}` on the same samples; its largest relative error "
                    f"is in {worst.quantity} ({worst.coordinates}): max |error| {fmt(worst.max_abs_error)} "
                    f"{worst.unit} at k = {worst.k_at_max}, {fmt(100 * (worst.max_rel_error or 0))} % of its "
                    f"scale; RMS {fmt(worst.rms_error)} {worst.unit}.")
            exact = _worst(r for r in vrows if r.sampling != own_sampling)
            if exact:
                text += (f" Against the `{exact.sampling}` samples, largest relative error "
                         f"{fmt(100 * (exact.max_rel_error or 0))} %: max |error| {fmt(exact.max_abs_error)} "
                         f"{exact.unit} ({_where(exact)}).")
            out.append(text)
    return out


def _klist(ks: Sequence[int], limit: int = 12) -> str:
    return sample_list(ks, limit)


@dataclass(frozen=True)
class VariantScore:
    """How far one variant of one source is from one reference on one sampling.

    ``per_quantity`` maps "quantity (coordinates)" to its ``max_rel_error`` (max |error| / scale)
    and ``per_quantity_rms`` to its RMS error over the same scale. ``score`` is the geometric mean of the
    RMS relative errors over the *discriminating* quantities (the ones whose error differs between the
    variants): RMS, so that one sample (a start-up or corner spike) does not decide the ranking alone, and
    a geometric mean, so that every quantity weighs the same whatever its scale (None when a
    discriminating quantity has no number). ``worst`` is the row with the largest relative error;
    ``undefined`` lists the quantities whose rows are undefined somewhere.
    """

    variant: str
    score: float | None
    worst: Row | None
    per_quantity: dict[str, float | None]
    undefined: tuple[str, ...]
    per_quantity_rms: dict[str, float | None] = None  # type: ignore[assignment]


def _qname(r: Row) -> str:
    return f"{r.quantity} ({r.coordinates})"


def rms_rel_error(r: Row) -> float | None:
    """RMS error / scale of a row (None without a scale or when nothing was compared)."""
    if r.max_abs_error is None or r.rms_error is None:
        return None
    if r.max_abs_error == 0:
        return 0.0
    if not r.max_rel_error:
        return None
    return r.rms_error * r.max_rel_error / r.max_abs_error


def _close(x: float | None, y: float | None, rtol: float = 1e-9) -> bool:
    if x is None or y is None:
        return x is None and y is None
    return abs(x - y) <= rtol * max(abs(x), abs(y), 1e-300)


def rank_variants(rows: Sequence[Row], *, min_variants: int = 3
                  ) -> list[tuple[tuple[str, str, str], list[VariantScore], tuple[str, ...]]]:
    """Rank the variants of every (source, reference, sampling) with at least ``min_variants`` variants.

    Returns (key, scores sorted closest first, the quantities every variant gets the same error in).
    Variants are compared on the quantities they all have rows for; variants without a score come last.
    """
    groups: dict[tuple[str, str, str], dict[str, list[Row]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        groups[(r.source, r.reference, r.sampling)][r.variant].append(r)
    out = []
    for key in sorted(groups):
        variants = groups[key]
        if len(variants) < min_variants:
            continue
        common = set.intersection(*({_qname(r) for r in vr} for vr in variants.values()))
        per_variant = {v: {_qname(r): r.max_rel_error for r in vr if _qname(r) in common}
                       for v, vr in variants.items()}
        rms_variant = {v: {_qname(r): rms_rel_error(r) for r in vr if _qname(r) in common}
                       for v, vr in variants.items()}
        first, first_rms = next(iter(per_variant.values())), next(iter(rms_variant.values()))
        same = tuple(sorted(q for q in common if all(_close(first[q], per_variant[v][q])
                                                     and _close(first_rms[q], rms_variant[v][q]) for v in variants)))
        decisive = sorted(set(common) - set(same)) or sorted(common)
        scores = []
        for variant, vrows in variants.items():
            mine = [r for r in vrows if _qname(r) in common]
            per = per_variant[variant]
            worst = max((r for r in mine if r.max_rel_error is not None and _qname(r) in decisive),
                        key=lambda r: r.max_rel_error, default=None)
            values = [rms_variant[variant][q] for q in decisive]
            score = None if any(x is None for x in values) else \
                float(np.exp(np.mean(np.log(np.maximum(values, 1e-300)))))
            undefined = tuple(sorted(r.quantity for r in mine if r.verdict == "undefined"))
            scores.append(VariantScore(variant, score, worst, per, undefined, rms_variant[variant]))
        scores.sort(key=lambda s: (s.score is None, s.score if s.score is not None else 0.0, s.variant))
        out.append((key, scores, same))
    return out


def _same_errors(a: VariantScore, b: VariantScore) -> bool:
    return a.per_quantity.keys() == b.per_quantity.keys() and all(
        _close(x, b.per_quantity[q]) for q, x in a.per_quantity.items())


def _ranking_text(source: str, reference: str, samplings: Sequence[str], scores: Sequence[VariantScore],
                  same: Sequence[str]) -> str:
    where = " and ".join(f"`{s}`" for s in samplings)
    numbered = [s for s in scores if s.score is not None]
    if not numbered:
        return f"`{source}` against `{reference}` ({where} samples): no variant can be compared (rows undefined)."
    best, worst = numbered[0], numbered[-1]
    decisive = [q for q in sorted(best.per_quantity) if q not in same]
    if not decisive:
        return (f"`{source}` against `{reference}` ({where} samples): all {len(scores)} variants have the same "
                f"errors in " + ", ".join(same) + " (they do not depend on the reading)"
                + (f"; largest {fmt(100 * best.worst.max_rel_error)} % in {_where(best.worst)}." if best.worst else "."))
    text = (f"`{source}` against `{reference}` ({where} samples"
            + (", identical results on each" if len(samplings) > 1 else "")
            + f"): {len(scores)} variants ranked by the geometric mean of their RMS relative errors in "
            + ", ".join(decisive) + f". Closest: `{best.variant}` (mean RMS {fmt(100 * best.score)} %"
            + (f"; its largest, {fmt(100 * best.worst.max_rel_error)} %, in {_where(best.worst)}" if best.worst else "")
            + ")")
    if len(numbered) > 1:
        text += (f"; farthest: `{worst.variant}` (mean RMS {fmt(100 * worst.score)} %"
                 + (f"; {fmt(100 * worst.worst.max_rel_error)} % in {_where(worst.worst)}" if worst.worst else "")
                 + ")")
    text += "."
    per_best = []
    for q in decisive:
        cands = [s for s in numbered if s.per_quantity_rms.get(q) is not None]
        if cands:
            b = min(cands, key=lambda s: (s.per_quantity_rms[q], s.variant))
            per_best.append(f"{q} `{b.variant}` RMS {fmt(100 * b.per_quantity_rms[q])} % "
                            f"(max {fmt(100 * b.per_quantity[q])} %)")
    if per_best:
        text += " Closest per quantity: " + "; ".join(per_best) + "."
    if same:
        text += " Every variant has the same error in " + ", ".join(same) + " (it does not depend on the reading)."
    ties, seen = [], set()
    for i, a in enumerate(numbered):
        if a.variant in seen:
            continue
        twins = [b.variant for b in numbered[i + 1:] if _same_errors(a, b)]
        if twins:
            seen.update(twins)
            ties.append("`" + "`, `".join([a.variant] + twins) + "`")
    if ties:
        text += " Readings that coincide on these samples (identical errors): " + "; ".join(ties) + "."
    w = best.worst
    if w is not None and w.rms_error is not None and w.max_abs_error and w.rms_error < 0.2 * w.max_abs_error:
        text += (f" The closest variant's largest error sits near k = {w.k_at_max} (RMS {fmt(w.rms_error)} "
                 f"{w.unit} against a maximum of {fmt(w.max_abs_error)} {w.unit}).")
    return text


def merged_rankings(rows: Sequence[Row], *, min_variants: int = 3
                    ) -> list[tuple[str, str, list[str], list[VariantScore], tuple[str, ...]]]:
    """:func:`rank_variants` with the samplings of one (source, reference) that give identical errors merged:
    (source, reference, samplings, scores, quantities with the same error for every variant)."""
    ranked = rank_variants(rows, min_variants=min_variants)
    merged: list[tuple[str, str, list[str], list[VariantScore], tuple[str, ...]]] = []
    for (source, reference, sampling), scores, same in ranked:
        for m in merged:
            if m[0] == source and m[1] == reference and len(m[3]) == len(scores) and all(
                    a.variant == b.variant and _same_errors(a, b) for a, b in zip(m[3], scores)):
                m[2].append(sampling)
                break
        else:
            merged.append((source, reference, [sampling], scores, same))
    return merged


def ranking_sentences(rows: Sequence[Row], *, min_variants: int = 3) -> list[str]:
    """One paragraph per ranked (source, reference): closest and farthest variants, per-quantity winners,
    ties; samplings that give identical rankings are reported once."""
    return [_ranking_text(src, ref, samplings, scores, same)
            for src, ref, samplings, scores, same in merged_rankings(rows, min_variants=min_variants)]


def ranking_table(scores: Sequence[VariantScore]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a table: rank, variant, score, RMS / max relative error (%) per quantity, worst row."""
    quantities = sorted({q for s in scores for q in s.per_quantity})
    header = ["rank", "variant", "score %"] + [f"{q} RMS / max %" for q in quantities] + ["largest at"]
    body = []
    for i, s in enumerate(scores, 1):
        cells = []
        for q in quantities:
            rms, mx = s.per_quantity_rms.get(q), s.per_quantity.get(q)
            cells.append(f"{fmt(100 * rms) if rms is not None else '-'} / {fmt(100 * mx) if mx is not None else '-'}")
        body.append([str(i), f"`{s.variant}`", fmt(100 * s.score) if s.score is not None else "-"] + cells
                    + [_where(s.worst) if s.worst else "-"])
    return header, body


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{fmt(100 * x)} %"


def _variant_label(source: str, variant: str) -> str:
    return f"`{source}`" + (f" `{variant}`" if variant else "")


def _near_mark(k: int | None, marks: Sequence[Mapping[str, Any]]) -> str:
    """Words for where sample ``k`` sits against the study's marked samples (e.g. a corner) or the start."""
    if k is None:
        return ""
    for m in marks:
        mk = int(m["k"])
        label = str(m.get("label") or f"k = {mk}")
        if k == mk:
            return f"at the {label}"
        if k == mk + 1:
            return f"the sample right after the {label}"
    if k <= 1:
        return "at the start of the motion"
    return ""


def _why(r: Row, marks: Sequence[Mapping[str, Any]]) -> str:
    """Why a row's largest error is what it is, from its own numbers: the reference's scale, where the
    largest error sits (a marked sample, the start) and whether it is one sample's spike or spread out."""
    parts = []
    if r.max_rel_error:
        parts.append(f"its scale (the largest |value| of its family over the trajectory) is "
                     f"{fmt(r.scale if r.scale is not None else r.max_abs_error / r.max_rel_error)} {r.unit}")
    where = _near_mark(r.k_at_max, marks)
    if where:
        parts.append(f"k = {r.k_at_max} is {where}")
    if r.rms_error is not None and r.max_abs_error:
        parts.append(("a spike: " if r.rms_error < 0.2 * r.max_abs_error else "spread over the motion: ")
                     + f"RMS {fmt(r.rms_error)} {r.unit}")
    return "; ".join(parts)


def _names(items: Iterable[str], limit: int = 5, noun: str = "") -> str:
    items = sorted(set(items))
    if len(items) > limit:
        return f"{len(items)} {noun}".strip()
    return ", ".join(f"`{x}`" for x in items)


def headline_sentences(rows: Sequence[Row], *, own_sampling: str = "paper-fd",
                       marks: Sequence[Mapping[str, Any]] = ()) -> list[str]:
    """The report's summary, terse: the first line counts the verdicts, each further line is one point.

    1. the rows' verdicts (and, for undefined rows, the verdict where the quantity exists);
    2. what was compared: methods (ids registered in :data:`dynval.methods.METHODS`) against references,
       simulated references against their target motion, and engines/references against one another
       (reference-vs-reference rows: no method in them), with their largest difference per unit;
    3. which methods reproduce their references on the very samples they were given (the formula is exact);
    4. one line per method with disagreeing readings: its closest and farthest reading, ranked by the
       largest relative error (|error| / scale) of their rows on those samples;
    5. the worst method error overall (by relative error) and why it is that large (the reference's scale,
       where it sits against ``marks`` and the start, spike or spread);
    6. where the finite differences of the input dominate: outputs within the tolerance on their own
       samples that are off against the exact ones.
    Nothing here names a particular method: it only reads the rows.
    """
    rows = list(rows)
    if not rows:
        return ["No rows: nothing was compared."]
    checks = [r for r in rows if r.kind == "target"]  # a simulation against the motion it was asked to follow
    methods = [r for r in rows if r.kind == "method"]
    cross = [r for r in rows if r.kind == "engine"]
    counts = verdict_counts(rows)
    undefined = [r for r in rows if r.verdict == "undefined"]
    undefined_k = sorted({k for r in undefined for k in r.undefined_at})
    first = f"{len(rows)} rows: {counts['pass']} pass, {counts['fail']} fail, {counts['undefined']} undefined"
    if undefined:
        elsewhere = {v: sum((r.verdict_where_defined or "never defined") == v for r in undefined)
                     for v in ("pass", "fail", "never defined")}
        first += (f" (a quantity that does not exist at some samples, k = {_klist(undefined_k, 6)}; where it "
                  "exists, " + ", ".join(f"{n} {v}" for v, n in elsewhere.items() if n) + ")")
    out = [first + "."]
    compared = []
    if methods:
        refs = {r.reference for r in methods}
        n_src = len({r.source for r in methods})
        compared.append(f"{len(methods)} rows compare {n_src} method{'s' * (n_src != 1)} ("
                        + _names(r.source for r in methods) + f") with {len(refs)} reference" + "s" * (len(refs) != 1)
                        + (f" ({_names(refs)})" if len(refs) <= 5 else ""))
    if checks:
        compared.append(f"{len(checks)} rows check a simulated reference against the motion it was asked to follow "
                        f"(`{TARGET_SOURCE}`: {sum(r.verdict == 'pass' for r in checks)} pass)")
    if compared:
        out.append("; ".join(compared) + ".")
    if cross:
        out.append(("" if methods else "No method is compared here: ") + _cross_text(cross, own_sampling))
    by_variant: dict[tuple[str, str], list[Row]] = defaultdict(list)
    for r in methods:
        by_variant[(r.source, r.variant)].append(r)
    agree: list[tuple[str, str, list[Row]]] = []
    disagree: dict[str, list[tuple[str, Row]]] = defaultdict(list)
    for (source, variant), vrows in sorted(by_variant.items()):
        same = [r for r in vrows if r.sampling == own_sampling]
        if not same:
            continue
        verdicts = {r.verdict_where_defined or r.verdict for r in same}
        worst = _worst(same)
        if verdicts <= {"pass"}:
            agree.append((source, variant, same))
        elif worst is not None:
            disagree[source].append((variant, worst))
    total = {s: len({v for (src, v) in by_variant if src == s}) for s, _ in rows_by_source(methods)}
    if agree:
        groups: dict[str, list[str]] = defaultdict(list)
        for source, variant, _ in agree:
            groups[source].append(variant)
        named = []
        for source in sorted(groups):
            vs = groups[source]
            if len(vs) == total[source] and len(vs) > 2:
                named.append(f"`{source}` (all {len(vs)} readings)")
            elif len(vs) > 3:
                named.append(f"`{source}` ({len(vs)} of {total[source]} readings)")
            else:
                named.append(", ".join(_variant_label(source, v) for v in vs))
        same_rows = [r for _, _, rs in agree for r in rs]
        one = len(agree) == 1
        out.append(f"Exact on the very samples they were given (`{own_sampling}`): " + "; ".join(named)
                   + (" reproduces its references" if one else " reproduce their references")
                   + f" within {_tolerance_text(same_rows)} ({per_unit_text(same_rows)}).")
    n_disagree = sum(len(v) for v in disagree.values())
    for source in sorted(disagree):
        items = sorted(disagree[source], key=lambda vr: (vr[1].max_rel_error or 0.0, vr[1].max_abs_error or 0.0))
        best_v, best = items[0]
        if len(items) == 1:
            why = _why(best, marks) if n_disagree == 1 else ""
            out.append(f"{_variant_label(source, best_v)}" + (f" ({len(items)} of {total[source]} readings)"
                                                             if total[source] > 1 else "")
                       + f" disagrees on the same samples: {fmt(best.max_abs_error)} {best.unit} in {_where(best)}, "
                       f"{_pct(best.max_rel_error)} of its scale against `{best.reference}` (its largest relative error)"
                       + (f"; why: {why}" if why else "") + ".")
        else:
            worst_v, worst = items[-1]
            out.append(f"`{source}`: {len(items)} of {total[source]} readings disagree on the same samples, by "
                       f"{_pct(best.max_rel_error)} (closest, `{best_v}`: {best.quantity} against `{best.reference}`) "
                       f"to {_pct(worst.max_rel_error)} (farthest, `{worst_v}`: {fmt(worst.max_abs_error)} "
                       f"{worst.unit} in {_where(worst)} against `{worst.reference}`) of their scale "
                       "(each reading's largest relative error).")
    if n_disagree > 1:  # the farthest reading of each source (as its line names it), then the farthest of those
        farthest = [sorted(items, key=lambda vr: (vr[1].max_rel_error or 0.0, vr[1].max_abs_error or 0.0))[-1][1]
                    for _, items in sorted(disagree.items())]
        w = max(farthest, key=lambda r: (r.max_rel_error or 0.0, r.max_abs_error or 0.0))
        why = _why(w, marks)
        out.append(f"Worst method error, ranked by |error| / scale: {_variant_label(w.source, w.variant)} "
                   f"against `{w.reference}`, {fmt(w.max_abs_error)} {w.unit} in {_where(w)} "
                   f"({_pct(w.max_rel_error)})" + (f"; why: {why}" if why else "") + ".")
    fd = _fd_text(methods, own_sampling, marks)
    if fd:
        out.append(fd)
    return out


def _fd_text(rows: Sequence[Row], own_sampling: str, marks: Sequence[Mapping[str, Any]]) -> str:
    """Where the finite differences dominate: outputs (source, variant, reference, quantity) within the
    tolerance on their own samples that are off against the exact samples. Empty when there are none."""
    if own_sampling == "exact":
        return ""
    dominated = [b for b in error_budget(rows, own_sampling=own_sampling)
                 if b.same is not None and b.exact is not None and b.exact.max_abs_error is not None
                 and (b.same.verdict_where_defined or b.same.verdict) == "pass"
                 and (b.exact.verdict_where_defined or b.exact.verdict) != "pass"]
    if not dominated:
        return ""
    exact = [b.exact for b in dominated]
    worst = _worst(exact)
    at: dict[int, int] = defaultdict(int)
    for r in exact:
        if r.k_at_max is not None:
            at[r.k_at_max] += 1
    ks = sorted(at, key=lambda k: (-at[k], k))
    spots = []
    for k in ks[:4]:
        where = _near_mark(k, marks)
        spots.append(f"k = {k} ({at[k]}" + (f", {where}" if where else "") + ")")
    outputs = sorted({f"{b.quantity}" for b in dominated}, key=lambda q: (len(q), q))
    sources = sorted({_variant_label(b.source, b.variant) if total_variants(rows, b.source) <= 3
                      else f"`{b.source}`" for b in dominated})
    return (f"Finite differences dominate {len(dominated)} comparisons ({', '.join(outputs)} of "
            + ", ".join(sources) + f"): within the tolerance on the `{own_sampling}` samples, off against the "
            f"`{worst.sampling}` ones by up to {_pct(worst.max_rel_error)} of its scale (largest relative error: "
            f"{fmt(worst.max_abs_error)} {worst.unit} in {_where(worst)}, {_variant_label(worst.source, worst.variant)} "
            f"against `{worst.reference}`); their largest errors sit at " + ", ".join(spots)
            + (f" and {len(ks) - 4} more sample{'s' * (len(ks) > 5)}" if len(ks) > 4 else "") + ".")


def total_variants(rows: Sequence[Row], source: str) -> int:
    """How many variants ``source`` has among the rows."""
    return len({r.variant for r in rows if r.source == source})


def _cross_text(cross: Sequence[Row], own_sampling: str) -> str:
    """A line on the rows where an engine or reference is checked against another reference (no method)."""
    by_ref: dict[str, set[str]] = defaultdict(set)
    for r in cross:
        by_ref[r.reference].add(r.source)
    pairs = "; ".join(", ".join(f"`{s}`" for s in sorted(srcs)) + f" against `{ref}`"
                      for ref, srcs in sorted(by_ref.items()))
    same = [r for r in cross if r.sampling == own_sampling] or list(cross)
    ok = all((r.verdict_where_defined or r.verdict) == "pass" for r in cross)  # on every sampling
    bad = sum((r.verdict_where_defined or r.verdict) != "pass" for r in cross)
    text = (f"{len(cross)} rows check engines and references against one another, reference against reference "
            f"({pairs})")
    failing = [r for r in cross if (r.verdict_where_defined or r.verdict) not in ("pass", "undefined")]
    if not ok and failing:
        text += f": {bad} {'row DISAGREES' if bad == 1 else 'rows DISAGREE'} ({per_unit_text(failing, name_source=True)})"
    elif any(r.max_abs_error is not None for r in same):
        text += (": they agree within " + _tolerance_text(same) if ok else f": {bad} rows DISAGREE") + \
            f" ({per_unit_text(same, name_source=True)}" + (f", on the `{own_sampling}` samples" if any(
                r.sampling != own_sampling for r in cross) else "") + ")"
    return text + "."


def target_sentences(rows: Sequence[Row]) -> list[str]:
    """One sentence per simulated reference and sampling: how far its motion is from the motion it was
    asked to follow (rows of kind ``target``; see :mod:`dynval.study`).

    C's drift is the largest error of the ``xC``/``yC`` rows, the speeds' of the ``omega*`` rows, the
    energy's of the ``T`` row (relative for a conserved energy, variant ``coast``). Read from the rows only.
    """
    groups: dict[tuple[str, str], list[Row]] = defaultdict(list)
    for r in rows:
        if r.kind == "target":
            groups[(r.reference, r.sampling)].append(r)
    out = []
    for (reference, sampling), grp in sorted(groups.items()):
        numbered = [r for r in grp if r.max_abs_error is not None]
        ok = all((r.verdict_where_defined or r.verdict) == "pass" for r in grp)
        head = f"`{reference}` (`{sampling}` samples)"

        def worst(prefixes: tuple[str, ...]) -> Row | None:
            cands = [r for r in numbered if r.quantity.startswith(prefixes) and r.variant != "coast"]
            return max(cands, key=lambda r: r.max_abs_error, default=None)

        parts = []
        for prefixes, what, unit in ((("xC", "yC"), "C", "m"), (("omega",), "speeds", "rad/s"),
                                     (("eps",), "accelerations", "rad/s^2"), (("T",), "kinetic energy", "J")):
            r = worst(prefixes)
            if r is not None:
                parts.append(f"{what} {fmt(r.max_abs_error)} {unit} ({r.quantity}, k = {r.k_at_max}"
                             + (f", {_pct(r.max_rel_error)} of its range" if unit == "J" else "") + ")")
        sentences = []
        if parts:
            sentences.append(head + (" follows the motion it was given, every row within its tolerance: largest "
                                     "errors " if ok else " leaves the motion it was given: largest errors ")
                             + ", ".join(parts) + ".")
        for t in (r for r in numbered if r.quantity == "T" and r.variant == "coast"):
            sentences.append(f"{head} keeps the kinetic energy of its state at k = 1 to {fmt(t.max_rel_error)} "
                             f"relative ({fmt(t.max_abs_error)} J at k = {t.k_at_max}; the row's absolute tolerance "
                             f"is {fmt(t.tolerance)} J, verdict {t.verdict}).")
        if not sentences:
            continue
        text = " ".join(sentences)
        undefined = sorted({k for r in grp for k in r.undefined_at})
        if undefined:
            text += f" Undefined at k = {_klist(undefined)} (the plan's acceleration is an impulse there)."
        out.append(text)
    return out


VERDICTS = ("pass", "fail", "undefined")


def verdict_counts(rows: Sequence[Row]) -> dict[str, int]:
    """How many rows have each verdict (pass, fail, undefined)."""
    return {v: sum(r.verdict == v for r in rows) for v in VERDICTS}


def rows_by_source(rows: Sequence[Row]) -> list[tuple[str, list[Row]]]:
    """The rows grouped by source, sources sorted, rows in their given order."""
    groups: dict[str, list[Row]] = defaultdict(list)
    for r in rows:
        groups[r.source].append(r)
    return [(source, groups[source]) for source in sorted(groups)]
