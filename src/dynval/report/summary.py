"""Sentences and tables generated from the rows: the report's words come from its numbers.

Nothing here names a method or a reference: it groups the rows it is given by (source, variant,
reference) and compares each group's rows on the method's own samples with its rows on the exact
samples, which separates the error of a formula from the error of the finite differences.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import Iterable, Sequence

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
