"""Series (one quantity over samples), Row (one comparison), Tolerance, and ``compare``.

A :class:`Series` is exactly one block of ``series.csv``; a :class:`Row` is exactly one row of
``metrics.json`` (see docs/report-schema.md). Undefined samples (a division by a zero speed, an impulse,
a singular matrix) are carried by a boolean mask, never as NaN: a row that meets one says
``verdict: undefined`` and lists the samples in ``undefined_at``; its error numbers are then
computed over the samples where both sides exist (``samples_compared`` says how many).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Literal, Mapping, Sequence

import numpy as np

#: What a row compares (``Row.kind``): a method's series against a reference (``method``), two engines or
#: references against each other (``engine``), or a simulation against the motion it was asked to follow
#: (``target``).
RowKind = Literal["method", "engine", "target"]
Verdict = Literal["pass", "fail", "undefined"]
#: How v and a of a sampling were obtained: ``paper-fd`` (eq. 17 backward differences), ``exact`` (analytic),
#: a CSV's scheme (``central``, ``spline``) or ``given`` (columns of the file).
Sampling = str
Coordinates = Literal["absolute", "relative", "joint"]

#: ``source`` of a reference's target series: the motion a simulation was asked to follow (``plan``); a
#: target is compared with that reference's own series only (rows of kind ``target``).
TARGET_SOURCE = "plan"
#: ``variant`` of a target that is the samples' own motion (their speeds, accelerations, C and T): the
#: trajectory a simulation was asked to follow (:mod:`dynval.scales` measures every simulated motion on it).
PLAN_PATH = "path"

#: Units as docs/report-schema.md spells them.
UNITS = {"torque": "N*m", "force": "N", "inertia": "kg*m^2", "speed": "rad/s", "acceleration": "rad/s^2",
         "length": "m", "energy": "J"}


@dataclass(frozen=True, eq=False)
class Series:
    """One quantity over the samples of one trajectory.

    Attributes:
        quantity, unit, source, variant, sampling, coordinates: the columns of series.csv.
            A reference's own series has ``variant == ""``.
        k: sample indices (int, (N,)); t: times (s, (N,)).
        values: the values, float (N,); entries where ``defined`` is False are meaningless.
        defined: bool (N,), False where the quantity does not exist.
        applies_to: for a reference series, the method ids it is a reference for (None: any method
            with the same quantity and coordinates). A method's premise uses this.
        why_undefined: a short reason for the undefined samples, for the report.
        tolerance: this series' own error bar (in its unit), or None: a row comparing it is judged by the
            larger of the study's tolerance and this (a forward-dynamics target whose integration error
            is estimated, see :mod:`dynval.references.aba`); ``row_note`` says where the bar comes from.
        row_note: a note for every row that compares this series ("" for none).
        informational: for a simulation's target, why its rows inform rather than judge ("" for rows that
            judge): e.g. an open-loop replay over a whole motion, whose drift measures the arm's own
            stability as much as the engine. A row comparing an informational series carries the reason
            (``Row.informational``) and is left out of the ``simulations`` verdict (:mod:`dynval.verdicts`).
    """

    quantity: str
    unit: str
    source: str
    variant: str
    sampling: str
    coordinates: str
    k: np.ndarray
    t: np.ndarray
    values: np.ndarray
    defined: np.ndarray | None = None
    applies_to: tuple[str, ...] | None = None
    why_undefined: str = ""
    tolerance: float | None = None
    row_note: str = ""
    informational: str = ""

    def __post_init__(self) -> None:
        values = np.asarray(self.values, dtype=float)
        defined = np.ones(len(values), dtype=bool) if self.defined is None else np.asarray(self.defined, bool)
        defined = defined & np.isfinite(values)  # a non-finite number is never passed on as a value
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "defined", defined)
        object.__setattr__(self, "k", np.asarray(self.k, dtype=int))
        object.__setattr__(self, "t", np.asarray(self.t, dtype=float))
        if not (len(self.k) == len(self.t) == len(values) == len(defined)):
            raise ValueError(f"series {self.key}: k, t, values, defined differ in length")

    @property
    def key(self) -> tuple[str, str, str, str, str]:
        return (self.quantity, self.source, self.variant, self.sampling, self.coordinates)

    @property
    def undefined_k(self) -> list[int]:
        return [int(k) for k in self.k[~self.defined]]


class Partial(list):
    """What a reference returns when part of it does not apply: its series (a list, as always) and, in
    ``notes``, each part that did not apply and why (the ``premise`` reference: method id -> why that method's
    premise does not apply although another's does). A study says each such part whose method ran."""

    def __init__(self, series: Iterable["Series"] = (), notes: Mapping[str, str] | None = None) -> None:
        super().__init__(series)
        self.notes = dict(notes or {})


#: The smallest absolute tolerance of a row, as a fraction of its scale: float64 keeps ~16 significant digits
#: and a dynamics pipeline of thousands of operations loses a few (two engines differ by 1e-16..2e-14 of the
#: scale on the test arms: the two-link arm, the UR5, the Panda), so 1e-13 of the scale is round-off at any
#: size. It matters only from scales of 1e7 up, where the default 1e-6 absolute tolerance is below it, or where
#: a user's tolerance asks for less than float64 holds (2e-9 N on the 6R2T's forces of ~1e4 N is still above it).
ROUNDOFF = 1e-13
_TINY = float(np.finfo(float).tiny)


@dataclass(frozen=True)
class Tolerance:
    """The tolerances of a ``pass`` verdict: absolute ones by unit (SI) and one relative tolerance.

    A row passes when its largest error is within both: max |error| <= the absolute tolerance of its
    unit, and max |error| / scale <= ``relative``, the scale being that of the quantity's family over
    the trajectory (:mod:`dynval.scales`). A series' own error bar (``Series.tolerance``, an integrator's
    estimated error) widens both (:func:`compare`). The defaults say "agrees with the exact answer up to
    round-off of a double-precision pipeline", in the quantity's unit and relative to its size, so that
    an arm of grams and one of tonnes are judged alike; a method that models the dynamics approximately
    is expected to ``fail`` them, and its row says by how much.

    Attributes:
        torque: N*m (default 1e-6). force: N (1e-6). inertia: kg*m^2 (1e-6).
        speed: rad/s (1e-6). acceleration: rad/s^2 (1e-6). length: m (1e-6). energy: J (1e-6).
        other: for any other unit (1e-6).
        relative: the largest max |error| / scale of a passing row (default 1e-6), for every unit; None
            for no relative condition (rows judged on their absolute tolerance alone: a check whose
            tolerance is a measured noise level in N*m, as ``check-log --tolerance`` gives it).
    """

    torque: float = 1e-6
    force: float = 1e-6
    inertia: float = 1e-6
    speed: float = 1e-6
    acceleration: float = 1e-6
    length: float = 1e-6
    energy: float = 1e-6
    other: float = 1e-6
    relative: float | None = 1e-6

    def for_unit(self, unit: str) -> float:
        for name, u in UNITS.items():
            if u == unit:
                return float(getattr(self, name))
        return float(self.other)


@dataclass(frozen=True)
class Row:
    """One comparison of a method (or reference) series with a reference series: a metrics.json row.

    ``scale`` is what ``max_rel_error`` is relative to (:mod:`dynval.scales`; None: no relative error),
    ``tolerance`` the absolute and ``rel_tolerance`` the relative tolerance the verdict used (see
    :func:`compare`), ``informational`` why the row informs rather than judges ("" when it judges).
    """

    quantity: str
    unit: str
    source: str
    variant: str
    reference: str
    sampling: str
    coordinates: str
    max_abs_error: float | None
    k_at_max: int | None
    rms_error: float | None
    max_rel_error: float | None
    tolerance: float
    verdict: str
    samples_compared: int
    undefined_at: tuple[int, ...] = ()
    verdict_where_defined: str | None = None
    note: str = ""
    extra: dict[str, Any] = field(default_factory=dict)
    kind: RowKind = "method"
    scale: float | None = None
    rel_tolerance: float | None = None
    informational: str = ""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "quantity": self.quantity, "unit": self.unit, "source": self.source, "variant": self.variant,
            "reference": self.reference, "sampling": self.sampling, "coordinates": self.coordinates,
            "kind": self.kind,
            "max_abs_error": self.max_abs_error, "k_at_max": self.k_at_max, "rms_error": self.rms_error,
            "max_rel_error": self.max_rel_error, "scale": self.scale, "tolerance": self.tolerance,
            "rel_tolerance": self.rel_tolerance, "verdict": self.verdict, "samples_compared": self.samples_compared,
        }
        if self.informational:
            out["informational"] = self.informational
        if self.verdict == "undefined":
            out["undefined_at"] = list(self.undefined_at)
            out["verdict_where_defined"] = self.verdict_where_defined
        if self.note:
            out["note"] = self.note
        out.update(self.extra)
        return out

    @property
    def sort_key(self) -> tuple[str, ...]:
        return (self.quantity, self.source, self.variant, self.reference, self.sampling, self.coordinates)


def sample_list(ks: Iterable[int], limit: int = 10) -> str:
    """Sample indices for a sentence: ``3, 4, 5`` or ``0, 1, ..., ... (61 samples)`` beyond ``limit``."""
    ks = [int(k) for k in ks]
    text = ", ".join(str(k) for k in ks[:limit])
    return text + (f", ... ({len(ks)} samples)" if len(ks) > limit else "")


def compare(method: Series, reference: Series, tolerance: Tolerance | None = None, *, note: str = "",
            kind: RowKind = "method", scale: float | None | Literal["reference"] = "reference") -> Row:
    """Compare two series of the same quantity on the samples k they share.

    error = method - reference. ``scale`` is what the relative error is relative to, in the quantity's
    unit: the family scale of :mod:`dynval.scales` as the study gives it, None for none (a quantity
    that is zero everywhere), or ``"reference"``: the reference's largest |value| where it is defined
    (a comparison outside a study). ``max_rel_error`` = max|error| / scale (None without a scale, or
    when the ratio overflows a double).

    The verdict (on the samples where both sides exist): ``pass`` when

        max|error| <= tolerance      and      max|error| / scale <= rel_tolerance,

    ``tolerance`` being the study's absolute tolerance of the unit (:meth:`Tolerance.for_unit`) and
    ``rel_tolerance`` its relative one (:attr:`Tolerance.relative`), each widened by the series' own
    error bar b (``Series.tolerance``) if it has one: tolerance = max(tolerance, b), rel_tolerance =
    max(rel_tolerance, b / scale). The absolute tolerance is never below :data:`ROUNDOFF` times the scale
    when the study has a relative tolerance: 1e-6 N*m is beyond float64's resolution on an arm of 1e12 kg,
    whose torques of 1e13 N*m carry round-off of 1e-3 N*m in any engine. A row without a scale, or judged by
    a tolerance without a relative part, is judged on the first condition alone (and without that floor). So a
    passing row never shows a relative error above its ``rel_tolerance``, nor an absolute one above its
    ``tolerance``. Otherwise ``fail``.

    Samples where either side is undefined are listed in ``undefined_at`` and make the verdict
    ``undefined`` (``verdict_where_defined`` keeps the verdict above); so are samples where both sides
    exist but their difference overflows a double (|values| near 1e308): a row never carries an inf. The
    RMS is computed scaled by the largest error, so that it does not overflow where the errors themselves
    are finite. ``informational`` is the reason either series carries (``Series.informational``).
    """
    tolerance = tolerance or Tolerance()
    if method.quantity != reference.quantity or method.coordinates != reference.coordinates:
        raise ValueError(f"cannot compare {method.key} with {reference.key}")
    if len(method.k) == len(reference.k) and bool((method.k == reference.k).all()) and \
            (len(method.k) < 2 or bool((method.k[1:] > method.k[:-1]).all())):
        common = method.k  # the same samples (the usual case): what intersect1d gives, without sorting
        im = ir = np.arange(len(common))
    else:
        common, im, ir = np.intersect1d(method.k, reference.k, return_indices=True)
    both = method.defined[im] & reference.defined[ir]
    with np.errstate(over="ignore", invalid="ignore"):
        diff = method.values[im] - reference.values[ir]
    overflow = both & ~np.isfinite(diff)
    both = both & ~overflow
    if isinstance(scale, str):
        values = reference.values[reference.defined]
        scale = float(np.max(np.abs(values))) if len(values) else None
    if scale is not None and not (np.isfinite(scale) and scale >= _TINY):
        scale = None  # none, or subnormal: a quantity that is zero to within float64 (no relative error exists)
    own = [float(s.tolerance) for s in (method, reference) if s.tolerance is not None]
    tol = max([tolerance.for_unit(method.unit), *own])  # a series' own error bar never tightens the study's
    if scale is not None and tolerance.relative is not None:
        tol = max(tol, ROUNDOFF * scale)  # never below what float64 resolves at this size (an arm of 1e12 kg)
    rel_tol = (None if scale is None or tolerance.relative is None
               else max([float(tolerance.relative), *(b / scale for b in own)]))
    informational = "; ".join(dict.fromkeys(s.informational for s in (method, reference) if s.informational))
    undefined = tuple(common[~both].astype(np.int64, copy=False).tolist())
    notes = [note] if note else []
    notes += [s.row_note for s in (method, reference) if s.row_note]
    why = "; ".join(dict.fromkeys(s for s in (method.why_undefined, reference.why_undefined) if s))
    if undefined and why:
        notes.append(why)
    if overflow.any():
        notes.append("the difference overflows a double at k = " + ", ".join(str(int(k)) for k in common[overflow]))
    judged = dict(kind=kind, scale=scale, rel_tolerance=rel_tol, informational=informational)
    if not both.any():
        return Row(method.quantity, method.unit, method.source, method.variant, reference.source,
                   reference.sampling, method.coordinates, None, None, None, None, tol, "undefined", 0,
                   undefined, None, "; ".join(notes), **judged)
    err = diff[both]
    ks = common[both]
    abs_err = np.abs(err)
    i = int(abs_err.argmax())
    max_abs = float(abs_err[i])
    rel = max_abs / scale if scale is not None else None
    if rel is not None and not np.isfinite(rel):
        rel = None
    rms = max_abs * float(np.sqrt(((abs_err / max_abs) ** 2).mean())) if max_abs > 0 else 0.0
    within = max_abs <= tol and (rel_tol is None or (rel is not None and rel <= rel_tol))
    verdict_defined = "pass" if within else "fail"
    verdict = "undefined" if undefined else verdict_defined
    return Row(method.quantity, method.unit, method.source, method.variant, reference.source,
               reference.sampling, method.coordinates, max_abs, int(ks[i]), rms,
               rel, tol, verdict, int(len(ks)), undefined, verdict_defined, "; ".join(notes), **judged)


#: How a study picks the scale of a row: (method-side series, reference series) -> scale, or None for none.
ScaleOf = Callable[[Series, Series], "float | None"]


def compare_all(method_series: Iterable[Series], reference_series: Iterable[Series],
                tolerance: Tolerance | None = None, *, kind: RowKind = "method",
                scale_of: ScaleOf | None = None) -> list[Row]:
    """Every (method series, reference series) pair with the same quantity and coordinates.

    A reference series with ``applies_to`` is only paired with those sources. A series is never
    compared with itself (same source). Rows come back sorted by their schema key. ``scale_of``: each
    row's scale (:func:`compare`; default: the reference's largest |value|).
    """
    refs = list(reference_series)
    rows = []
    for m in method_series:
        for r in refs:
            if r.quantity != m.quantity or r.coordinates != m.coordinates or r.source == m.source:
                continue
            if r.applies_to is not None and m.source not in r.applies_to:
                continue
            rows.append(compare(m, r, tolerance, kind=kind,
                                scale="reference" if scale_of is None else scale_of(m, r)))
    return sorted(rows, key=lambda row: row.sort_key)


def cross_rows(series: Sequence[Series], pairs: Sequence[tuple[str, str]],
               tolerance: Tolerance | None = None, *, scale_of: ScaleOf | None = None) -> list[Row]:
    """Engine rows: for each pair ``(a, b)`` of reference ids, every series of source ``a`` against the
    series of source ``b`` with the same quantity, coordinates and sampling (``source = a``,
    ``reference = b``, kind ``engine``; a ``b`` series with ``applies_to`` is used only if it applies to ``a``)."""
    out: list[Row] = []
    for a, b in pairs:
        right = {(s.quantity, s.coordinates, s.sampling): s for s in series if s.source == b
                 and (s.applies_to is None or a in s.applies_to)}
        for s in series:
            if s.source == a and (s.quantity, s.coordinates, s.sampling) in right:
                r = right[(s.quantity, s.coordinates, s.sampling)]
                out.append(compare(s, r, tolerance, kind="engine",
                                   scale="reference" if scale_of is None else scale_of(s, r)))
    return sorted(out, key=lambda r: r.sort_key)


_FAMILIES = ((re.compile(r"tau\d+|M[12]"), "tau"), (re.compile(r"F\d+"), "F"), (re.compile(r"M_\d+_\d+"), "M"),
             (re.compile(r"h\d+"), "h"), (re.compile(r"T"), "T"), (re.compile(r"ddq\d+"), "ddq"))
#: The families two engines are compared on (``dynval compare``): generalized forces, actuator forces, mass
#: matrix entries, bias forces, kinetic energy. Every other quantity (reduced inertias, speeds, points, base
#: reactions) is of family ``other``.
ENGINE_FAMILIES = frozenset({"tau", "F", "M", "h", "T"})


def family(quantity: str) -> str:
    """The family a quantity belongs to: ``tau`` (generalized forces tau_i, the paper's M1, M2), ``F`` (a
    closed loop's actuator forces), ``M`` (mass-matrix entries M_i_j), ``h`` (bias forces), ``T``
    (kinetic energy), ``ddq`` (forward dynamics: the accelerations ddq_i under a given torque), else
    ``other``."""
    for pattern, name in _FAMILIES:
        if pattern.fullmatch(quantity):
            return name
    return "other"


def agreement(series: Sequence[Series], pairs: Sequence[tuple[str, str]]) -> list[dict[str, Any]]:
    """Per (source, reference, family): max |difference| and its size relative to the family's largest
    reference value (over every entry, sample and sampling where both are defined).

    A relative error per entry would be meaningless for entries that are zero up to round-off (e.g.
    M_5_6 of the UR5): this is the scale-aware summary of an engine comparison.
    """
    out = []
    for a, b in pairs:
        right = {(s.quantity, s.coordinates, s.sampling): s for s in series if s.source == b}
        acc: dict[str, list[float]] = {}
        for s in series:
            r = right.get((s.quantity, s.coordinates, s.sampling))
            if s.source != a or r is None or family(s.quantity) not in ENGINE_FAMILIES:
                continue
            both = s.defined & r.defined
            entry = acc.setdefault(family(s.quantity), [0.0, 0.0])
            if np.any(both):
                entry[0] = max(entry[0], float(np.max(np.abs(s.values[both] - r.values[both]))))
                entry[1] = max(entry[1], float(np.max(np.abs(r.values[both]))))
        for fam in sorted(acc):
            diff, scale = acc[fam]
            out.append({"source": a, "reference": b, "quantities": fam, "max_abs_error": diff,
                        "reference_scale": scale, "max_rel_error": diff / scale if scale > 0 else None})
    return out
