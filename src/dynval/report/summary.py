"""Sentences and tables generated from the rows: the report's words come from its numbers.

Nothing here names a method or a reference: it groups the rows it is given by (source, variant,
reference) and compares each group's rows on the method's own samples with its rows on the exact
samples, which separates the error of a formula from the error of the finite differences.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from ..metrics import Row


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


def summary_sentences(rows: Sequence[Row], *, own_sampling: str = "paper-fd") -> list[str]:
    """Three or four sentences per (source, reference) group, generated from the numbers."""
    groups: dict[tuple[str, str], dict[str, list[Row]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        groups[(r.source, r.reference)][r.variant].append(r)
    out = []
    for (source, reference), variants in sorted(groups.items()):
        agree, disagree = [], []
        for variant, vrows in sorted(variants.items()):
            same = [r for r in vrows if r.sampling == own_sampling]
            if not same:
                continue
            verdicts = {r.verdict_where_defined or r.verdict for r in same}
            (agree if verdicts <= {"pass"} else disagree).append((variant, same, vrows))
        label = lambda v: f"`{source}`" + (f" `{v}`" if v else "")  # noqa: E731
        for variant, same, vrows in agree:
            worst = _worst(same)
            text = (f"{label(variant)} agrees with `{reference}` on the same samples: max |error| "
                    f"{fmt(worst.max_abs_error)} {worst.unit} ({_where(worst)}), within the tolerance "
                    f"{fmt(worst.tolerance)}, so its formula is exact.") if worst else ""
            exact = _worst(r for r in vrows if r.sampling != own_sampling)
            if worst and exact:
                text += (f" Against `{reference}` on the `{exact.sampling}` samples the same output is off by up "
                         f"to {fmt(exact.max_abs_error)} {exact.unit} ({fmt(100 * (exact.max_rel_error or 0))} % "
                         f"of the reference's range, {_where(exact)}): all of that is the error of the "
                         f"`{own_sampling}` input, not of the formula.")
            undefined = sorted({k for r in vrows for k in r.undefined_at})
            if undefined:
                text += f" Undefined at k = {_klist(undefined)} (see the rows' notes)."
            if text:
                out.append(text)
        for variant, same, vrows in disagree:
            worst = _worst(same)
            if worst is None:
                out.append(f"{label(variant)} cannot be compared with `{reference}`: every sample is undefined.")
                continue
            text = (f"{label(variant)} disagrees with `{reference}` on the same samples: max |error| "
                    f"{fmt(worst.max_abs_error)} {worst.unit}, {fmt(100 * (worst.max_rel_error or 0))} % of the "
                    f"reference's range, at {_where(worst)}; RMS {fmt(worst.rms_error)} {worst.unit}.")
            exact = _worst(r for r in vrows if r.sampling != own_sampling)
            if exact:
                text += (f" Against the `{exact.sampling}` samples: max |error| {fmt(exact.max_abs_error)} "
                         f"{exact.unit} ({_where(exact)}).")
            out.append(text)
    return out


def _klist(ks: Sequence[int], limit: int = 12) -> str:
    ks = list(ks)
    text = ", ".join(str(k) for k in ks[:limit])
    return text + (f", ... ({len(ks)} samples)" if len(ks) > limit else "")


@dataclass(frozen=True)
class VariantScore:
    """How far one variant of one source is from one reference on one sampling.

    ``per_quantity`` maps "quantity (coordinates)" to its ``max_rel_error`` (max |error| / max |reference|);
    ``score`` is the geometric mean of those relative errors over the *discriminating* quantities (the
    ones whose error differs between the variants), so that every quantity weighs the same whatever its
    scale (None when a discriminating quantity has no number); ``worst`` is the row with the largest
    relative error; ``undefined`` lists the quantities whose rows are undefined somewhere.
    """

    variant: str
    score: float | None
    worst: Row | None
    per_quantity: dict[str, float | None]
    undefined: tuple[str, ...]


def _qname(r: Row) -> str:
    return f"{r.quantity} ({r.coordinates})"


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
        first = next(iter(per_variant.values()))
        same = tuple(sorted(q for q in common if all(_close(first[q], pv[q]) for pv in per_variant.values())))
        decisive = sorted(set(common) - set(same)) or sorted(common)
        scores = []
        for variant, vrows in variants.items():
            mine = [r for r in vrows if _qname(r) in common]
            per = per_variant[variant]
            worst = max((r for r in mine if r.max_rel_error is not None and _qname(r) in decisive),
                        key=lambda r: r.max_rel_error, default=None)
            values = [per[q] for q in decisive]
            score = None if any(x is None for x in values) else \
                float(np.exp(np.mean(np.log(np.maximum(values, 1e-300)))))
            undefined = tuple(sorted(r.quantity for r in mine if r.verdict == "undefined"))
            scores.append(VariantScore(variant, score, worst, per, undefined))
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
            + f"): {len(scores)} variants ranked by the geometric mean of their relative errors in "
            + ", ".join(decisive) + f". Closest: `{best.variant}` (mean {fmt(100 * best.score)} %"
            + (f"; its largest, {fmt(100 * best.worst.max_rel_error)} %, in {_where(best.worst)}" if best.worst else "")
            + ")")
    if len(numbered) > 1:
        text += (f"; farthest: `{worst.variant}` (mean {fmt(100 * worst.score)} %"
                 + (f"; {fmt(100 * worst.worst.max_rel_error)} % in {_where(worst.worst)}" if worst.worst else "")
                 + ")")
    text += "."
    per_best = []
    for q in decisive:
        cands = [s for s in numbered if s.per_quantity.get(q) is not None]
        if cands:
            b = min(cands, key=lambda s: (s.per_quantity[q], s.variant))
            per_best.append(f"{q} `{b.variant}` {fmt(100 * b.per_quantity[q])} %")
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


def ranking_sentences(rows: Sequence[Row], *, min_variants: int = 3) -> list[str]:
    """One paragraph per ranked (source, reference): closest and farthest variants, per-quantity winners,
    ties; samplings that give identical rankings are reported once."""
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
    return [_ranking_text(src, ref, samplings, scores, same) for src, ref, samplings, scores, same in merged]


def ranking_table(scores: Sequence[VariantScore]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of a table: rank, variant, score, max relative error (%) per quantity, worst row."""
    quantities = sorted({q for s in scores for q in s.per_quantity})
    header = ["rank", "variant", "mean rel. err. %"] + [f"{q} %" for q in quantities] + ["largest at"]
    body = []
    for i, s in enumerate(scores, 1):
        cells = [fmt(100 * s.per_quantity[q]) if s.per_quantity.get(q) is not None else "-" for q in quantities]
        body.append([str(i), f"`{s.variant}`", fmt(100 * s.score) if s.score is not None else "-"] + cells
                    + [_where(s.worst) if s.worst else "-"])
    return header, body
