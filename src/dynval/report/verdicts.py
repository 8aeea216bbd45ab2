"""The answer for any arm: three verdicts read from a study's rows, and the exit code they give.

* ``engines`` - do the exact engines agree on this arm? Rows of kind ``engine`` (Pinocchio's RNEA, CRBA,
  nonLinearEffects or constrained dynamics, and MuJoCo where it runs, each against the Lagrangian derived
  independently of Pinocchio), on every sampling: ``agree`` when every row passes where it is defined,
  ``disagree`` when one fails, ``not-run`` when no engine row compared a sample. The worst gap is the row
  with the largest relative error (max |error| / the family's scale, :mod:`dynval.scales`).
* ``simulations`` - do the forward-dynamics references follow what they were asked? Rows of kind
  ``target`` that are not informational (``Row.informational``: the open-loop replay over the whole
  motion, the paper's torques, a servo on held set-points or across a velocity jump): ``hold`` when every
  such row passes where it is defined, ``drift`` when one fails, ``not-run`` when none compared a sample.
  The informational rows are counted and their worst is named, never judged.
* ``methods`` - per method (rows of kind ``method``, on the samples the method was given: the paper's
  methods on its backward differences ``paper-fd``, a method on another arm on the samples it ran on):
  each reading (variant) is ``fail`` when one of its rows fails where defined, else ``undefined`` when one
  of its rows is undefined at some sample, else ``pass``; the best reading is the first of (pass,
  undefined, fail), then smallest largest relative error; the worst the last. Each names its row with
  the largest relative error: the error in the quantity's unit and relative to its family's scale. A
  method written for other arms (:class:`~dynval.methods.Generalization`) says what it computes here.

Exit code (:attr:`Verdicts.exit_code`): 0 when the engines do not disagree and the simulations do not
drift (a method that fails is the study's finding, not an error); :data:`EXIT_DISAGREE` (3) otherwise.
Bad input never gets this far (exit 2).
"""

from __future__ import annotations

import re
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any, Iterable, Literal, Mapping, Sequence

from ..metrics import Row, family
from .summary import fmt


def pct(x: float | None) -> str:
    """A relative error as a percentage for people (``-`` for None)."""
    return "-" if x is None else f"{fmt(100 * x)} %"

#: The exit code of a written report whose engines disagree or whose simulations drift.
EXIT_DISAGREE = 3

EngineVerdict = Literal["agree", "disagree", "not-run"]
SimulationVerdict = Literal["hold", "drift", "not-run"]
ReadingVerdict = Literal["pass", "fail", "undefined"]

#: Quantity families in a robotics engineer's words.
FAMILY_WORDS = {"tau": "joint torques", "F": "actuator forces", "M": "mass matrix", "h": "bias forces",
                "T": "kinetic energy"}


def _where(row: Row) -> str:
    return row.verdict_where_defined or row.verdict


def _gap_key(row: Row) -> tuple[float, float]:
    """Larger relative error first, then larger absolute error (rows without a number last)."""
    return (row.max_rel_error if row.max_rel_error is not None else -1.0,
            row.max_abs_error if row.max_abs_error is not None else -1.0)


def worst_row(rows: Iterable[Row]) -> Row | None:
    """The row with the largest relative error (then absolute error) among rows that compared a sample."""
    rows = [r for r in rows if r.max_abs_error is not None]
    return max(rows, key=_gap_key) if rows else None


def gap(row: Row | None) -> dict[str, Any] | None:
    """A row's identity and its largest error, for the verdicts block (None for no row)."""
    if row is None:
        return None
    return {"quantity": row.quantity, "unit": row.unit, "source": row.source, "variant": row.variant,
            "reference": row.reference, "sampling": row.sampling, "coordinates": row.coordinates,
            "max_abs_error": row.max_abs_error, "k_at_max": row.k_at_max, "max_rel_error": row.max_rel_error,
            "scale": row.scale, "verdict": row.verdict}


def _counts(rows: Sequence[Row]) -> dict[str, int]:
    return {v: sum(_where(r) == v for r in rows) for v in ("pass", "fail", "undefined")}


@dataclass(frozen=True)
class Engines:
    """The ``engines`` verdict (module docstring): its rows' count by verdict where defined, the engine
    pairs (``source`` vs ``reference``), the worst row, and why it did not run."""

    verdict: EngineVerdict
    rows: tuple[Row, ...] = ()
    pairs: tuple[tuple[str, str], ...] = ()
    worst: Row | None = None
    why: str = ""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"verdict": self.verdict, "rows": len(self.rows), **_counts(self.rows),
                               "pairs": [f"{a} vs {b}" for a, b in self.pairs], "worst": gap(self.worst)}
        if self.why:
            out["why"] = self.why
        return out


@dataclass(frozen=True)
class Simulations:
    """The ``simulations`` verdict (module docstring): the judged rows, the references they come from, the
    worst judged row, the informational rows and their worst, and why it did not run."""

    verdict: SimulationVerdict
    rows: tuple[Row, ...] = ()
    references: tuple[str, ...] = ()
    worst: Row | None = None
    informational: tuple[Row, ...] = ()
    worst_informational: Row | None = None
    why: str = ""

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"verdict": self.verdict, "rows": len(self.rows), **_counts(self.rows),
                               "references": list(self.references), "worst": gap(self.worst),
                               "informational_rows": len(self.informational),
                               "informational_references": sorted({r.reference for r in self.informational}),
                               "worst_informational": gap(self.worst_informational)}
        if self.why:
            out["why"] = self.why
        return out


@dataclass(frozen=True)
class Reading:
    """One reading (variant) of a method on its own samples: its verdict (module docstring), the row with
    its largest relative error, and how many of its rows compared a sample."""

    variant: str
    verdict: ReadingVerdict
    worst: Row | None
    rows: int

    def to_dict(self) -> dict[str, Any]:
        return {"variant": self.variant, "verdict": self.verdict, "rows": self.rows, "largest": gap(self.worst)}


_RANK = {"pass": 0, "undefined": 1, "fail": 2}


def reading_of(variant: str, rows: Sequence[Row]) -> Reading:
    """A reading's verdict from its rows on its own samples (module docstring)."""
    verdicts = {_where(r) for r in rows if r.max_abs_error is not None}
    if "fail" in verdicts:
        verdict: ReadingVerdict = "fail"
    elif any(r.verdict == "undefined" for r in rows) or not verdicts:
        verdict = "undefined"
    else:
        verdict = "pass"
    return Reading(variant, verdict, worst_row(rows), sum(r.max_abs_error is not None for r in rows))


def _reading_key(r: Reading) -> tuple:
    rel, ab = _gap_key(r.worst) if r.worst is not None else (float("inf"), float("inf"))
    return (_RANK[r.verdict], rel, ab, r.variant)


@dataclass(frozen=True)
class MethodVerdict:
    """The verdict of one method: its readings (best first), the sampling they are judged on, its title and,
    for a method written for other arms, what it computes on this one (``generalized``)."""

    method: str
    sampling: str
    readings: tuple[Reading, ...]
    title: str = ""
    generalized: str = ""
    name: str = ""
    origin: str = ""

    @property
    def best(self) -> Reading:
        return self.readings[0]

    @property
    def worst(self) -> Reading:
        return self.readings[-1]

    def count(self, verdict: str) -> int:
        return sum(r.verdict == verdict for r in self.readings)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"method": self.method, "title": self.title, "sampling": self.sampling,
                               "readings": len(self.readings),
                               **{v: self.count(v) for v in ("pass", "fail", "undefined")},
                               "best": self.best.to_dict(), "worst": self.worst.to_dict()}
        if self.generalized:
            out["generalized"] = self.generalized
        return out


@dataclass(frozen=True)
class Verdicts:
    """The three verdicts of a study, what did not apply, and the exit code (module docstring)."""

    engines: Engines
    simulations: Simulations
    methods: tuple[MethodVerdict, ...] = ()
    not_applicable: Mapping[str, str] = field(default_factory=dict)

    @property
    def exit_code(self) -> int:
        return EXIT_DISAGREE if self.engines.verdict == "disagree" or self.simulations.verdict == "drift" else 0

    def to_dict(self) -> dict[str, Any]:
        return {"engines": self.engines.to_dict(), "simulations": self.simulations.to_dict(),
                "methods": [m.to_dict() for m in self.methods],
                "not_applicable": {k: self.not_applicable[k] for k in sorted(self.not_applicable)},
                "exit_code": self.exit_code}

    def statements(self) -> list[tuple[str, str]]:
        """The verdicts in words, as (head, sentence): engines, simulations, one per method, one per method
        that does not apply (the summary's first lines, the terminal's block)."""
        return [engine_statement(self.engines), simulation_statement(self.simulations)] + \
            [method_statement(m) for m in self.methods] + \
            [(f"`{k}`", f"does not apply here: {_strip(v, k)}.") for k, v in sorted(self.not_applicable.items())]

    def lines(self) -> list[str]:
        """:meth:`statements` as one line each (``head: sentence``)."""
        return [f"{head}: {text}" for head, text in self.statements()]


def _strip(note: str, name: str = "") -> str:
    """A not-applicable note without its "not applicable: " and its own method's name in front (the line
    already names the method), nor a final full stop."""
    note = note.removeprefix("not applicable: ")
    if name:
        note = note.removeprefix(f"{name}: ")
    return note[:-1] if note.endswith(".") else note


def note_text(key: str, note: str) -> str:
    """A study note without its own id said again after its kind: the note "not applicable: aba-free-coast:
    needs ..." of aba-free-coast reads "not applicable: needs ..." where the line already names it."""
    for head in ("not applicable: ", "error: ", ""):
        if note.startswith(f"{head}{key}: "):
            return head + note[len(f"{head}{key}: "):]
    return note


def _families(rows: Iterable[Row]) -> str:
    fams = sorted({family(r.quantity) for r in rows}, key=lambda f: list(FAMILY_WORDS).index(f)
                  if f in FAMILY_WORDS else len(FAMILY_WORDS))
    words = [FAMILY_WORDS.get(f, f) for f in fams]
    return ", ".join(words[:-1]) + " and " + words[-1] if len(words) > 1 else (words[0] if words else "")


def _gap_text(r: Row | None) -> str:
    """``1.3e-14 of its scale (7.22e-15 N*m in tau4, `mujoco` vs `lagrange`, `exact` samples, k = 70)``."""
    if r is None:
        return "-"
    rel = f"{fmt(r.max_rel_error)} of its scale" if r.max_rel_error is not None else "no relative error (no scale)"
    return (f"{rel} ({fmt(r.max_abs_error)} {r.unit} in {r.quantity}, `{r.source}`"
            + (f" `{r.variant}`" if r.variant else "") + f" vs `{r.reference}`, `{r.sampling}` samples, "
            f"k = {r.k_at_max})")


def _failing_text(failing: Sequence[Row]) -> str:
    """The worst of the failing rows (not of all rows: a passing row may show a larger relative error than
    the one that fails on its absolute tolerance), with the tolerance it is beyond."""
    w = worst_row(failing)
    if w is None:
        return "-"
    rel = f", {fmt(w.rel_tolerance)} relative" if w.rel_tolerance is not None else ""
    return f"{_gap_text(w)}, beyond its tolerance {fmt(w.tolerance)} {w.unit}{rel}"


def _ids(names: Iterable[str]) -> str:
    return ", ".join(f"`{n}`" for n in sorted(set(names)))


def engine_statement(e: Engines) -> tuple[str, str]:
    """The engines verdict in words: (head, sentence)."""
    if e.verdict == "not-run":
        return "Engines: not run", f"{e.why}; nothing says whether the exact engines agree on this arm."
    engines = _ids(a for a, _ in e.pairs)
    against = _ids(b for _, b in e.pairs)
    if e.verdict == "agree":
        derived = "the independently derived " if against == "`lagrange`" else ""  # else MuJoCo (no Lagrangian)
        return "Engines agree", (f"the {_families(e.rows)} of {engines} equal those of {derived}"
                                 f"{against} at every sample, within tolerance; the largest gap is "
                                 f"{_gap_text(e.worst)}.")
    failing = [r for r in e.rows if _where(r) == "fail"]
    return "Engines DISAGREE", (f"{len(failing)} of {len(e.rows)} rows differ beyond tolerance although both sides "
                                f"are fed the same samples ({_families(failing)} of {_ids(r.source for r in failing)}"
                                f" vs {_ids(r.reference for r in failing)}); the largest of them is "
                                f"{_failing_text(failing)}. "
                                "The URDF is read differently by them, or one of them is wrong.")


def simulation_statement(s: Simulations) -> tuple[str, str]:
    """The simulations verdict in words, the informational rows said as such: (head, sentence)."""
    info = ""
    if s.informational:
        info = (f" Informational only, not part of the verdict: {_ids(r.reference for r in s.informational)} "
                f"({len(s.informational)} rows, each saying why; largest {_gap_text(s.worst_informational)}).")
    if s.verdict == "not-run":
        return "Simulations: not run", f"{s.why}." + info
    if s.verdict == "hold":
        return "Simulations hold", (f"the integrated forward dynamics ({_ids(s.references)}) follow the motion each "
                                    f"was asked to follow, within tolerance; the largest gap is {_gap_text(s.worst)}."
                                    + info)
    failing = [r for r in s.rows if _where(r) == "fail"]
    return "Simulations DRIFT", (f"{len(failing)} of {len(s.rows)} rows leave the motion they were asked to follow "
                                 f"beyond tolerance ({_ids(r.reference for r in failing)}); the largest of them is "
                                 f"{_failing_text(failing)}." + info)


def _reading_text(r: Reading) -> str:
    w = r.worst
    if w is None:
        return f"`{r.variant}` ({r.verdict}: no sample compared)"
    return (f"`{r.variant}` ({r.verdict}): largest error {fmt(w.max_abs_error)} {w.unit} in {w.quantity} against "
            f"`{w.reference}`, {pct(w.max_rel_error)} of its scale")


def method_statement(m: MethodVerdict) -> tuple[str, str]:
    """One method's verdict in words: (head, sentence)."""
    head = f"`{m.method}`" + (f" ({m.name} applied to this arm)" if m.generalized else "")
    n = len(m.readings)
    where = f"on its `{m.sampling}` samples"
    if n == 1:
        return head, f"{where}: {_reading_text(m.best)}."
    return head, (f"{m.count('pass')} of {n} readings reproduce every reference {where}"
                  + (f" ({m.count('undefined')} undefined somewhere)" if m.count("undefined") else "")
                  + f"; closest {_reading_text(m.best)}; farthest {_reading_text(m.worst)}.")


def verdicts_of(rows: Sequence[Row], *, notes: Mapping[str, str] | None = None,
                method_samplings: Mapping[str, str] | None = None,
                method_info: Mapping[str, Any] | None = None, robot=None) -> Verdicts:
    """The verdicts of a study's rows (module docstring).

    Args:
        rows: the study's rows.
        notes: reference/method id -> why it did not run (``Study.notes``).
        method_samplings: method id -> the sampling it ran on (default: the sampling of most of its rows).
        method_info: method id -> the Method object (its title and ``generalization``).
        robot: the robot (whether a method's generalization applies to it).
    """
    notes = dict(notes or {})
    method_samplings = dict(method_samplings or {})
    method_info = dict(method_info or {})
    engine_rows = tuple(r for r in rows if r.kind == "engine")
    compared = [r for r in engine_rows if r.max_abs_error is not None]
    pairs = tuple(sorted({(r.source, r.reference) for r in engine_rows}))
    if not compared:
        said = "; ".join(f"`{k}` {_strip(notes[k], k)}" for k in ("lagrange",) if k in notes)
        why = (f"no pair of engines ran: {said}" if said else
               "no pair of engines ran (each engine is compared with the independently derived `lagrange`: "
               "run it with `rnea`, `crba`, `nle`, `aba` or `mujoco`; without it, they are compared with `mujoco`)")
        engines = Engines("not-run", engine_rows, pairs, None, why if engine_rows == () else
                          "no engine row compared a sample")
    else:
        engines = Engines("disagree" if any(_where(r) == "fail" for r in compared) else "agree",
                          engine_rows, pairs, worst_row(compared))
    targets = [r for r in rows if r.kind == "target"]
    judged = tuple(r for r in targets if not r.informational)
    info = tuple(r for r in targets if r.informational)
    judged_compared = [r for r in judged if r.max_abs_error is not None]
    refs = tuple(sorted({r.reference for r in judged}))
    if not judged_compared:
        why = ("only informational simulations ran" if info else "no forward-dynamics reference ran") \
            if not judged else "no simulation row compared a sample"
        simulations = Simulations("not-run", judged, refs, None, info, worst_row(info), why)
    else:
        simulations = Simulations("drift" if any(_where(r) == "fail" for r in judged_compared) else "hold",
                                  judged, refs, worst_row(judged_compared), info, worst_row(info))
    by_method: dict[str, list[Row]] = defaultdict(list)
    for r in rows:
        if r.kind == "method":
            by_method[r.source].append(r)
    methods = []
    for mid in sorted(by_method):
        mrows = by_method[mid]
        own = method_samplings.get(mid) or _usual_sampling(mrows)
        variants: dict[str, list[Row]] = defaultdict(list)
        for r in mrows:
            if r.sampling == own:
                variants[r.variant].append(r)
        if not variants:
            continue
        readings = sorted((reading_of(v, vr) for v, vr in variants.items()), key=_reading_key)
        method = method_info.get(mid)
        gen = getattr(method, "generalization", None)
        applies = gen is not None and robot is not None and gen.applies(robot)
        methods.append(MethodVerdict(mid, own, tuple(readings), title=getattr(method, "title", ""),
                                     generalized=gen.computes if applies else "",
                                     name=gen.name if applies else "", origin=gen.origin if applies else ""))
    methods_ran = set(by_method)
    not_applicable = {k: v for k, v in notes.items() if k in method_info and k not in methods_ran}
    return Verdicts(engines, simulations, tuple(methods), not_applicable)


@dataclass(frozen=True)
class GeneralizedSection:
    """The report's section on a method run on an arm it was not written for: a title, paragraphs, and a
    table of its closest and farthest readings' largest errors per quantity and reference."""

    title: str
    paragraphs: tuple[str, ...]
    header: tuple[str, ...]
    table: tuple[tuple[str, ...], ...]


def _cell(rows: Sequence[Row]) -> str:
    w = worst_row(rows)
    return "-" if w is None else f"{fmt(w.max_abs_error)} {w.unit} ({pct(w.max_rel_error)})"


def generalized_sections(verdicts: Verdicts, rows: Sequence[Row]) -> list[GeneralizedSection]:
    """One section per method that runs generalized on this arm (``MethodVerdict.generalized``): what it
    computes here, that it is the method of other arms generalized and not an engine, how far it is."""
    out = []
    for m in verdicts.methods:
        if not m.generalized:
            continue
        mine = [r for r in rows if r.kind == "method" and r.source == m.method and r.sampling == m.sampling]
        head, text = method_statement(m)
        paragraphs = (
            f"`{m.method}` is {m.origin or m.name}, generalized to an arm it was not written for. {m.generalized}",
            "It is not an engine: its rows are this study's finding about the method on this arm, and never enter "
            "the engines' or the simulations' verdict.",
            f"How far it is: {text}",
        )
        groups: dict[tuple[str, str], dict[str, list[Row]]] = defaultdict(lambda: defaultdict(list))
        for r in mine:
            groups[(re.sub(r"\d+$", "", r.quantity), r.reference)][r.variant].append(r)
        table = []
        for (q, ref), by in sorted(groups.items()):
            names = sorted({r.quantity for vr in by.values() for r in vr})
            label = names[0] if len(names) == 1 else f"{q}_i ({len(names)} elements)"
            table.append((label, f"`{ref}`", _cell(by.get(m.best.variant, ())), _cell(by.get(m.worst.variant, ()))))
        title = f"{m.name[:1].upper()}{m.name[1:]} applied to this arm"
        out.append(GeneralizedSection(title, paragraphs, ("quantity", "reference",
                                                          f"closest reading `{m.best.variant}`",
                                                          f"farthest reading `{m.worst.variant}`"), tuple(table)))
    return out


def _usual_sampling(rows: Sequence[Row]) -> str:
    counts: dict[str, int] = defaultdict(int)
    for r in rows:
        counts[r.sampling] += 1
    return max(sorted(counts), key=lambda s: counts[s])


def study_verdicts(study) -> Verdicts:
    """The verdicts of a :class:`~dynval.study.Study` (its rows, notes, methods and robot)."""
    info = {m.id: m for m in getattr(study, "methods", ())}
    samplings = {}
    for s in study.series:
        if s.source in info:
            samplings.setdefault(s.source, s.sampling)
    return verdicts_of(study.rows, notes=study.notes, method_samplings=samplings, method_info=info,
                       robot=study.robot)
