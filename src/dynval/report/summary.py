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

    ``per_quantity`` maps "quantity (coordinates)" to its ``max_rel_error`` (max |error| / max |reference|)
    and ``per_quantity_rms`` to its RMS error over max |reference|. ``score`` is the geometric mean of the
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
    """RMS error / max |reference| of a row (None when the reference is zero or nothing was compared)."""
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


def headline_sentences(rows: Sequence[Row], *, own_sampling: str = "paper-fd") -> list[str]:
    """The report's opening paragraph: three or four sentences generated from the numbers.

    1. how many comparisons, and their verdicts; 2. which outputs reproduce their references on the very
    samples they were given (the formula is exact); 3. which do not, and by how much (per source: its
    closest and its farthest reading, by the largest relative error of their rows on those samples);
    4. what the finite differences of the input add (the agreeing outputs against references fed the
    other samplings). Nothing here names a method: it only reads the rows.
    """
    rows = list(rows)
    if not rows:
        return ["No rows: nothing was compared."]
    try:  # rows whose source is a reference's own target (the motion it was asked to follow)
        from ..study import TARGET_SOURCE as target
    except ImportError:  # pragma: no cover - older study module
        target = None
    checks = [r for r in rows if r.source == target]
    referees = {r.reference for r in rows}
    cross = [r for r in rows if r.source in referees and r.source != target]  # references checked by references
    all_rows, rows = rows, [r for r in rows if r.source != target and r.source not in referees]
    sources = sorted({r.source for r in rows})
    references = sorted({r.reference for r in rows})
    counts = {v: sum(r.verdict == v for r in all_rows) for v in ("pass", "fail", "undefined")}
    undefined_k = sorted({k for r in all_rows for k in r.undefined_at})
    out = [f"{len(all_rows)} comparisons of {len(sources)} method{'s' * (len(sources) != 1)} ("
           + ", ".join(f"`{s}`" for s in sources) + f") with {len(references)} reference"
           + "s" * (len(references) != 1) + f": {counts['pass']} pass, {counts['fail']} fail, "
           f"{counts['undefined']} undefined" + (f" (a quantity that does not exist at k = {_klist(undefined_k, 6)})"
                                                 if undefined_k else "")
           + (f"; {len(checks)} of them check a simulated reference against the motion it was asked to follow "
              f"(`{target}`, {sum(r.verdict == 'pass' for r in checks)} pass)" if checks else "")
           + (_cross_text(cross, own_sampling) if cross else "") + "."]
    by_variant: dict[tuple[str, str], list[Row]] = defaultdict(list)
    for r in rows:
        by_variant[(r.source, r.variant)].append(r)
    agree: list[tuple[str, str, Row | None]] = []
    disagree: dict[str, list[tuple[str, Row]]] = defaultdict(list)
    for (source, variant), vrows in sorted(by_variant.items()):
        same = [r for r in vrows if r.sampling == own_sampling]
        if not same:
            continue
        verdicts = {r.verdict_where_defined or r.verdict for r in same}
        worst = _worst(same)
        if verdicts <= {"pass"}:
            agree.append((source, variant, worst))
        elif worst is not None:
            disagree[source].append((variant, worst))
    if agree:
        groups: dict[str, list[str]] = defaultdict(list)
        for source, variant, _ in agree:
            groups[source].append(variant)
        total = {s: len({v for (src, v) in by_variant if src == s}) for s in groups}
        named = []
        for source in sorted(groups):
            vs = groups[source]
            if len(vs) == total[source] and len(vs) > 2:
                named.append(f"`{source}` (all {len(vs)} readings)")
            elif len(vs) > 3:
                named.append(f"`{source}` ({len(vs)} of {total[source]} readings)")
            else:
                named.append(", ".join(_variant_label(source, v) for v in vs))
        worst = max((w for _, _, w in agree if w is not None), key=lambda r: (r.max_rel_error or 0.0), default=None)
        one = len(agree) == 1
        out.append("On the very samples they were given (`" + own_sampling + "`), " + "; ".join(named)
                   + (" reproduces its references" if one else " reproduce their references") + " within the tolerance"
                   + (f" (largest error {fmt(worst.max_abs_error)} {worst.unit}, {_where(worst)})" if worst else "")
                   + (": that formula is exact." if one else ": those formulas are exact."))
    if disagree:
        parts = []
        for source in sorted(disagree):
            items = sorted(disagree[source], key=lambda vr: (vr[1].max_rel_error or 0.0, vr[1].max_abs_error or 0.0))
            best_v, best = items[0]
            if len(items) == 1:
                parts.append(f"{_variant_label(source, best_v)} is off by {fmt(best.max_abs_error)} {best.unit} "
                             f"({_pct(best.max_rel_error)} of `{best.reference}`'s range) in {_where(best)}")
            else:
                worst_v, worst = items[-1]
                parts.append(f"the {len(items)} disagreeing readings of `{source}` are off by "
                             f"{_pct(best.max_rel_error)} (closest, `{best_v}`: {best.quantity} against "
                             f"`{best.reference}`) to {_pct(worst.max_rel_error)} (farthest, `{worst_v}`: "
                             f"{fmt(worst.max_abs_error)} {worst.unit} in {_where(worst)} against `{worst.reference}`)")
        out.append("On the same samples, " + "; ".join(parts) + " (largest error over each reading's rows, relative "
                   "to the reference's range).")
    exact_rows = [r for s, v, _ in agree for r in by_variant[(s, v)] if r.sampling != own_sampling]
    if not exact_rows:
        exact_rows = [r for r in rows if r.sampling != own_sampling and r.source in disagree]
    worst_exact = _worst(exact_rows)
    if worst_exact is not None:
        out.append(f"Fed the `{worst_exact.sampling}` samples instead, the references differ from "
                   + (("that exact formula" if len(agree) == 1 else "those exact formulas") if agree else "the methods")
                   + f" by up to {fmt(worst_exact.max_abs_error)} {worst_exact.unit} "
                   f"({_pct(worst_exact.max_rel_error)} of the range, {_where(worst_exact)}, "
                   f"`{worst_exact.source}`" + (f" `{worst_exact.variant}`" if worst_exact.variant else "")
                   + f" against `{worst_exact.reference}`)"
                   + (f": that part is the error of the `{own_sampling}` input, not of a formula." if agree else "."))
    return out


def _cross_text(cross: Sequence[Row], own_sampling: str) -> str:
    """A clause on the rows where a reference is checked against another reference."""
    pairs = sorted({(r.source, r.reference) for r in cross})
    same = [r for r in cross if r.sampling == own_sampling] or list(cross)
    ok = all((r.verdict_where_defined or r.verdict) == "pass" for r in same)
    worst = max((r for r in same if r.max_abs_error is not None), key=lambda r: r.max_rel_error or 0.0, default=None)
    text = (f"; {len(cross)} rows check the references against one another ("
            + ", ".join(f"`{a}` against `{b}`" for a, b in pairs) + ")")
    if worst is not None:
        text += (", which agree within the tolerance" if ok else ", which DISAGREE") + \
            f" (largest difference {fmt(worst.max_abs_error)} {worst.unit}, {_where(worst)})"
    return text


def target_sentences(rows: Sequence[Row]) -> list[str]:
    """One sentence per simulated reference and sampling: how far its motion is from the motion it was
    asked to follow (rows whose source is the study's target source, ``plan``; see :mod:`dynval.study`).

    C's drift is the largest error of the ``xC``/``yC`` rows, the speeds' of the ``omega*`` rows, the
    energy's of the ``T`` row (relative for a conserved energy, variant ``coast``). Read from the rows only.
    """
    from ..study import TARGET_SOURCE

    groups: dict[tuple[str, str], list[Row]] = defaultdict(list)
    for r in rows:
        if r.source == TARGET_SOURCE:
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
