"""The figures a reader of any arm's report looks at first: do the engines agree, do the simulations hold.

Drawn from the rows (and the series behind them), for any arm; nothing here names a method or a reference:

* ``engines-forces``: the generalized forces (``tau_i``; the paper's ``M1``, ``M2``; a closed loop's actuator
  forces ``F_i``) and the kinetic energy ``T``, and ``engines-h`` the bias forces ``h_i``: one small panel per
  quantity, one line
  per engine pair and coordinates (``rnea - lagrange``, ``mujoco - lagrange``...), |difference| against the
  sample k on a log axis, the rows' tolerance dashed, and the quantity's own scale (its largest |value| over
  the trajectory) in the panel's title.
* ``engines-M``: the mass matrix, one heat map per engine pair: entry (i, j) coloured by the largest
  |difference| over the samples relative to the largest |M_ij| of the same unit (over every entry and sample),
  the absolute value written in the cell, entries outside the tolerance framed red.
* ``simulations``: every simulation against the motion it was asked to follow (target rows: source ``plan``):
  one row of panels per simulation (reference and plan variant), one panel per unit (speeds, accelerations,
  positions, energy), the worst quantity's |difference| at each sample, one line per sampling. Rows a
  simulation adds later (e.g. shooting segments of the replay) are drawn the same way, as rows of their own.

A row's kind is ``Row.kind`` where rows carry it; otherwise a row whose source is ``plan`` is a target row and
a row without a variant (a reference's own series against another reference's) an engine row.
"""

from __future__ import annotations

import re
from collections import defaultdict
from typing import Any, Sequence

import numpy as np

from ..metrics import TARGET_SOURCE
from .figures import (EVERY_REPORT, Caption, ErrorCurve, FigureJob, SkipFigure, _fmt, error_curves, layout_figure,
                      mark_undefined, set_log_y)


#: Display names of quantity families: the Greek letter of a joint quantity, the rest as written.
SYMBOLS = {"tau": "τ", "omega": "ω", "eps": "ε", "h": "h", "F": "F"}

#: Words for a simulation's units (panel titles).
UNIT_WORDS = {"rad/s": "speeds", "rad/s^2": "accelerations", "m/s": "speeds", "m/s^2": "accelerations",
              "m": "positions", "rad": "angles", "J": "energy"}

#: Engine colours (one per engine pair), distinct from the methods' paper colours.
PAIR_COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7")
#: Line styles per coordinates / sampling (the first is solid).
DASHES = ("-", "--", "-.", ":")


def row_kind(row) -> str:
    """``engine``, ``target`` or ``method`` (module docstring)."""
    kind = getattr(row, "kind", None)
    if kind:
        return str(kind)
    if row.source == TARGET_SOURCE:
        return "target"
    return "engine" if not row.variant else "method"


_FORCE = re.compile(r"(tau|F)\d+|M[12]")
_BIAS = re.compile(r"h\d+")
_MASS = re.compile(r"M_(\d+)_(\d+)")


def _natural(quantity: str) -> tuple:
    return tuple(int(p) if p.isdigit() else p for p in re.split(r"(\d+)", quantity))


def quantity_label(quantity: str, joint_names: Sequence[str] = ()) -> str:
    """``tau3`` -> ``τ3 (joint_3)``; ``T`` -> ``T (kinetic energy)``; anything else as written."""
    m = re.fullmatch(r"([A-Za-z]+?)(\d+)", quantity)
    if quantity == "T":
        return "T (kinetic energy)"
    if not m or m.group(1) not in SYMBOLS:
        return quantity
    sym, i = SYMBOLS[m.group(1)], int(m.group(2))
    name = joint_names[i - 1] if m.group(1) in ("tau", "h") and 0 < i <= len(joint_names) else ""
    return f"{sym}{i}" + (f" ({name})" if name else "")


def _series_index(study) -> dict[tuple[str, str, str, str], Any]:
    """(quantity, source, sampling, coordinates) -> a reference's own series (no variant)."""
    return {(s.quantity, s.source, s.sampling, s.coordinates): s for s in study.series if not s.variant}


def _scale(index, quantity: str, source: str, samplings: Sequence[str], coordinates: str) -> float | None:
    """The largest |value| of a reference's series over the samplings (None when it has none)."""
    best = None
    for smp in samplings:
        s = index.get((quantity, source, smp, coordinates))
        if s is not None and np.any(s.defined):
            v = float(np.max(np.abs(s.values[s.defined])))
            best = v if best is None else max(best, v)
    return best


def _pick_sampling(rows: Sequence[Any]) -> str:
    """The sampling an engine figure shows: ``exact`` where the rows have it (the engines are fed the same
    samples on every sampling), else the first."""
    have = sorted({r.sampling for r in rows})
    return "exact" if "exact" in have else have[0]


def _pair_label(row) -> str:
    return f"{row.source} − {row.reference}"


def _grid(n: int) -> tuple[int, int]:
    ncols = 1 if n == 1 else 2 if n <= 4 else 3 if n <= 9 else 4
    return -(-n // ncols), ncols


def _positive_log(ax, ys: Sequence[np.ndarray]) -> bool:
    """A log y axis when some value is positive (exact zeros are then not drawn)."""
    v = np.concatenate([y[np.isfinite(y)] for y in ys]) if ys else np.zeros(0)
    if np.any(v > 0):
        set_log_y(ax, numticks=5)  # small panels: five decade labels read well (and draw fast)
        return True
    return False


def _top_band(n_keys: int) -> float:
    """Inches above the first row of panels: the suptitle, the legend's rows (four keys a row), two title lines."""
    return 0.42 + 0.19 * -(-n_keys // 4) + 0.42


def _top_legend(fig, handles: Sequence[Any], *, top_in: float, height: float) -> None:
    """One legend for the figure, in a band under the suptitle (outside every panel)."""
    fig.legend(handles=list(handles), loc="upper center", bbox_to_anchor=(0.5, 1.0 - top_in / height),
               ncol=min(len(handles), 4), fontsize=7.0, frameon=False, borderaxespad=0.0, columnspacing=1.6)


def _panels(key: str, nrows: int, ncols: int, *, width: float, height: float, top_in: float, bottom_in: float,
            left_in: float = 0.75, right_in: float = 0.2, hspace: float = 0.75, wspace: float = 0.3):
    adjust = {"left": left_in / width, "right": 1.0 - right_in / width, "bottom": bottom_in / height,
              "top": 1.0 - top_in / height, "hspace": hspace, "wspace": wspace}

    def build(fig):
        fig.subplots_adjust(**adjust)
        return np.asarray(fig.subplots(nrows, ncols, squeeze=False)).ravel()

    return layout_figure((key, nrows, ncols, tuple(sorted(adjust.items()))), width, height, build)


# --- the jobs -------------------------------------------------------------------------------------

def engine_jobs(study) -> list[FigureJob]:
    """The engine and simulation figures this study's rows call for (none when it has no such rows)."""
    engine = [r for r in study.rows if row_kind(r) == "engine"]
    target = [r for r in study.rows if row_kind(r) == "target"]
    colours = {p: PAIR_COLOURS[i % len(PAIR_COLOURS)] for i, p in enumerate(sorted({(r.source, r.reference)
                                                                                    for r in engine}))}
    forces = [r for r in engine if _FORCE.fullmatch(r.quantity) or r.quantity == "T"]
    bias = [r for r in engine if _BIAS.fullmatch(r.quantity)]
    mass = [r for r in engine if _MASS.fullmatch(r.quantity)]
    jobs = []
    if forces:
        jobs.append(FigureJob("engines-forces", "engines", "Figure G1: do the engines agree on the forces and energy",
                              lambda: draw_forces(study, forces, colours=colours,
                                                  what="each generalized force and the kinetic energy")))
    if bias:
        jobs.append(FigureJob("engines-h", "engines", "Figure G2: do the engines agree on the bias forces",
                              lambda: draw_forces(study, bias, colours=colours,
                                                  what="each bias force h = C(q, qd) qd + g(q)")))
    if mass:
        jobs.append(FigureJob("engines-M", "engines", "Figure G3: do the engines agree on the mass matrix",
                              lambda: draw_mass(study, mass)))
    if target:
        jobs.append(FigureJob("simulations", "engines",
                              "Figure G4: do the simulations follow the motion they were asked to",
                              lambda: draw_simulations(study, target)))
    return jobs


def _curves(study, rows: Sequence[Any]) -> list[ErrorCurve]:
    return [c for c in error_curves(study, rows=rows) if c.reproduced]


def _worst(curves: Sequence[ErrorCurve], scales: dict[str, float | None] | None = None) -> ErrorCurve:
    """The curve with the largest |error| (relative to its quantity's scale where ``scales`` gives one)."""
    def size(c: ErrorCurve) -> tuple[float, float]:
        if c.max_abs is None:
            return (-1.0, -1.0)
        scale = (scales or {}).get(c.row.quantity)
        return (c.max_abs / scale if scale else c.max_abs, c.max_abs)

    return max(curves, key=size)


# --- generalized forces and energy ---------------------------------------------------------------

def draw_forces(study, rows: Sequence[Any], *, colours: dict[tuple[str, str], str], what: str):
    """``engines-forces`` and ``engines-h`` (module docstring): one panel per quantity of ``rows``."""
    from matplotlib.lines import Line2D

    sampling = _pick_sampling(rows)
    curves = _curves(study, [r for r in rows if r.sampling == sampling])
    if not curves:
        raise SkipFigure("the series behind the engine rows are not in the study")
    quantities = sorted({c.row.quantity for c in curves}, key=lambda q: (q == "T", _natural(q)))
    pairs = sorted({(c.row.source, c.row.reference) for c in curves})
    coords = sorted({c.row.coordinates for c in curves})
    dash = {c: DASHES[i % len(DASHES)] for i, c in enumerate(coords)}
    index = _series_index(study)
    samplings = sorted({r.sampling for r in rows})
    names = list(getattr(study.robot, "joint_names", ()))
    nrows, ncols = _grid(len(quantities))
    n_keys = len(pairs) + (len(coords) if len(coords) > 1 else 0) + 1
    width, top_in, bottom_in = 3.6 * ncols + 0.6, _top_band(n_keys), 0.5
    height = top_in + bottom_in + 2.0 * nrows
    fig, axes = _panels("engines-forces", nrows, ncols, width=width, height=height, top_in=top_in,
                        bottom_in=bottom_in, hspace=0.85)
    k_all = np.concatenate([c.k for c in curves])
    pad = 0.03 * max(float(k_all.max() - k_all.min()), 1.0)
    scales: dict[str, float | None] = {}
    for n, q in enumerate(quantities):
        ax = axes[n]
        group = sorted((c for c in curves if c.row.quantity == q), key=lambda c: (c.row.source, c.row.coordinates))
        ys = [c.abs_error.astype(float) for c in group]
        log = _positive_log(ax, ys)
        undefined: set[int] = set()
        for c, y in zip(group, ys):
            keep = y > 0 if log else np.ones(len(y), bool)  # exact zeros have no place on a log axis: left out
            ax.plot(c.k[keep], y[keep], color=colours[(c.row.source, c.row.reference)],
                    linestyle=dash[c.row.coordinates], linewidth=1.1)
            undefined |= set(c.undefined_k)
        tol = max(c.row.tolerance for c in group)
        if log and tol:
            ax.axhline(tol, color="#222222", linestyle="--", linewidth=0.8)
        mark_undefined(ax, sorted(undefined))
        scale = max((s for s in (_scale(index, q, c.row.reference, samplings, c.row.coordinates) for c in group)
                     if s is not None), default=None)
        scales[q] = scale
        top = _worst(group)
        unit = group[0].row.unit
        ax.set_title(f"{quantity_label(q, names)}\nmax {_fmt(top.max_abs)} {unit}"
                     + (f"; largest |{q}| {_fmt(scale)} {unit}" if scale else ""), fontsize=7.8, loc="left")
        if not log:
            ax.text(0.5, 0.5, "|difference| = 0 at every sample", transform=ax.transAxes, ha="center",
                    va="center", fontsize=7.5, color="#444444")
        ax.set_xlim(float(k_all.min()) - pad, float(k_all.max()) + pad)
        if n % ncols == 0:
            ax.set_ylabel("|difference|", fontsize=7.5)
        if n >= len(quantities) - ncols:  # no panel below: the k axis is labelled here only
            ax.set_xlabel("sample k")
        else:
            ax.tick_params(labelbottom=False)
    for ax in axes[len(quantities):]:
        ax.set_axis_off()
    handles = [Line2D([], [], color=colours[p], linewidth=1.3, label=f"{p[0]} − {p[1]}") for p in pairs]
    if len(coords) > 1:
        handles += [Line2D([], [], color="#555555", linestyle=dash[c], linewidth=1.1, label=f"{c} coordinates")
                    for c in coords]
    handles.append(Line2D([], [], color="#222222", linestyle="--", linewidth=0.8, label="tolerance"))
    _top_legend(fig, handles, top_in=0.42, height=height)
    fig.suptitle(f"Do the engines agree? |difference| of {what}", fontsize=10, y=1.0 - 0.1 / height, va="top")
    failing = sorted({(r.quantity, _pair_label(r)) for r in rows if r.verdict == "fail"}, key=lambda x: _natural(x[0]))
    units = {c.row.quantity: c.row.unit for c in curves}
    family = {u: max((v for q, v in scales.items() if v and units[q] == u), default=None) for u in units.values()}
    family_of = {q: family[u] for q, u in units.items()}  # a quantity's scale: the largest |value| of its unit
    worst = _worst(curves, family_of)
    wq, wu = worst.row.quantity, worst.row.unit
    rel = (worst.max_abs / family_of[wq]) if worst.max_abs is not None and family_of.get(wq) else None
    if failing:
        see = (f"The engines disagree on {len(failing)} quantit{'y' if len(failing) == 1 else 'ies'} "
               f"({', '.join(f'{q} {p}' for q, p in failing[:4])}{', ...' if len(failing) > 4 else ''}): the "
               f"largest |difference| is {_fmt(worst.max_abs)} {wu} ({wq}, {_pair_label(worst.row)}, "
               f"k = {worst.row.k_at_max}), above the tolerance {_fmt(worst.row.tolerance)}.")
    else:
        see = (f"Every engine pair agrees to round-off: the largest |difference| is {_fmt(worst.max_abs)} {wu} "
               f"({wq}, {_pair_label(worst.row)}"
               + (f"; {_fmt(rel)} of the largest value in {wu}, {_fmt(family_of[wq])}" if rel is not None else "")
               + f"), under the tolerance {_fmt(worst.row.tolerance)}.")
    text = (f"|source − reference| of every engine row on the '{sampling}' samples (the engines are fed the same "
            "samples on every sampling; the other samplings' numbers are in the metrics table), against the "
            "sample k: one panel per quantity (joint order as in Conventions), one colour per engine pair"
            + (", one line style per coordinates" if len(coords) > 1 else "")
            + "; dashed: the tolerance of a 'pass'; each title gives the largest |difference| and the largest "
            "|value| of the quantity over the trajectory (its scale). Log axes: exact zeros are left out of the "
            "lines; x on the bottom edge: samples where a quantity does not exist.")
    return fig, Caption(see, text)


# --- the mass matrix -----------------------------------------------------------------------------

def draw_mass(study, rows: Sequence[Any]):
    """``engines-M`` (module docstring)."""
    from matplotlib.colors import Normalize
    from matplotlib.patches import Rectangle

    n = max(max(int(i), int(j)) for r in rows for i, j in [_MASS.fullmatch(r.quantity).groups()])
    pairs = sorted({(r.source, r.reference) for r in rows})
    index = _series_index(study)
    samplings = sorted({r.sampling for r in rows})
    unit_scale: dict[str, float] = {}
    for r in rows:
        s = _scale(index, r.quantity, r.reference, samplings, r.coordinates)
        if s is not None:
            unit_scale[r.unit] = max(unit_scale.get(r.unit, 0.0), s)
    lo_exp, hi_exp = -17.0, 0.0
    norm = Normalize(lo_exp, hi_exp)
    cell = 0.5 if n <= 8 else 0.34
    side = max(2.4, cell * n)
    width = (side + 0.55) * len(pairs) + 1.3
    height = side + 1.35
    adjust = {"left": 0.55 / width, "right": 1.0 - 1.15 / width, "bottom": 0.5 / height, "top": 1.0 - 0.75 / height,
              "wspace": 0.55 / (side + 0.55) * len(pairs)}

    def build(fig):
        fig.subplots_adjust(**adjust)
        return np.asarray(fig.subplots(1, len(pairs), squeeze=False)).ravel()

    fig, axes = layout_figure(("engines-M", n, len(pairs), tuple(sorted(adjust.items()))), width, height, build)
    image = None
    worst_row = None
    fails = 0
    for ax, pair in zip(axes, pairs):
        err = np.full((n, n), np.nan)
        rel = np.full((n, n), np.nan)
        bad = np.zeros((n, n), bool)
        for r in rows:
            if (r.source, r.reference) != pair or r.max_abs_error is None:
                continue
            i, j = (int(x) - 1 for x in _MASS.fullmatch(r.quantity).groups())
            for a, b in {(i, j), (j, i)}:
                if np.isnan(err[a, b]) or r.max_abs_error > err[a, b]:
                    err[a, b] = r.max_abs_error
                    scale = unit_scale.get(r.unit)
                    rel[a, b] = r.max_abs_error / scale if scale else np.nan
                bad[a, b] |= r.verdict == "fail"
            if worst_row is None or r.max_abs_error > worst_row.max_abs_error:
                worst_row = r
            fails += r.verdict == "fail"
        with np.errstate(divide="ignore"):
            shade = np.where(rel > 0, np.log10(np.where(rel > 0, rel, 1.0)), lo_exp)
        shade = np.where(np.isnan(rel), np.nan, np.clip(shade, lo_exp, hi_exp))
        image = ax.imshow(np.ma.masked_invalid(shade), cmap="YlOrRd", norm=norm, interpolation="nearest",
                          origin="upper", aspect="equal")
        ax.grid(False)
        ticks = np.arange(n)
        ax.set_xticks(ticks, [str(t + 1) for t in ticks], fontsize=7)
        ax.set_yticks(ticks, [str(t + 1) for t in ticks], fontsize=7)
        ax.set_xlabel("j")
        ax.set_ylabel("i")
        if n <= 10:
            for a in range(n):
                for b in range(n):
                    if np.isfinite(err[a, b]):
                        ax.text(b, a, "0" if err[a, b] == 0 else f"{err[a, b]:.0e}".replace("e-0", "e-"),
                                ha="center", va="center", fontsize=6.3 if n <= 8 else 5.5,
                                color="white" if shade[a, b] > -4 else "black")
        for a, b in zip(*np.nonzero(bad)):
            ax.add_patch(Rectangle((b - 0.5, a - 0.5), 1, 1, fill=False, edgecolor="#d00000", linewidth=1.5))
        ax.set_title(f"{pair[0]} − {pair[1]}", fontsize=8.5, loc="left")
    cax = fig.add_axes((1.0 - 0.95 / width, adjust["bottom"], 0.14 / width, adjust["top"] - adjust["bottom"]))
    bar = fig.colorbar(image, cax=cax)
    bar.set_label("log10(|ΔM_ij| / largest |M|)", fontsize=7.5)
    bar.ax.tick_params(labelsize=7)
    fig.suptitle("Do the engines agree on the mass matrix? Largest |difference| of each entry over the samples",
                 fontsize=10, y=1.0 - 0.1 / height, va="top")
    scales = ", ".join(f"{_fmt(v)} {u}" for u, v in sorted(unit_scale.items()))
    if worst_row is None:
        raise SkipFigure("no mass-matrix row has a value")
    if fails:
        see = (f"{fails} mass-matrix entries differ beyond the tolerance (framed red); the largest |difference| is "
               f"{_fmt(worst_row.max_abs_error)} {worst_row.unit} ({worst_row.quantity}, {_pair_label(worst_row)}).")
    else:
        see = (f"Every entry agrees to round-off: the largest |difference| is {_fmt(worst_row.max_abs_error)} "
               f"{worst_row.unit} ({worst_row.quantity}, {_pair_label(worst_row)}), against a largest |M| of {scales}.")
    text = (f"Entry (i, j) of the mass matrix M(q) ({n} x {n}, 1-based in the joint order of Conventions; the rows "
            "hold the upper triangle, mirrored here), one panel per engine pair: the cell's number is the largest "
            "|difference| over every sample and sampling, its colour that number relative to the largest |M_ij| of "
            f"the same unit over all entries and samples ({scales}), on a log scale from 1e-17 (or less, pale) to 1 (dark); "
            "entries outside the tolerance are framed red, entries without a value are blank.")
    return fig, Caption(see, text)


# --- simulations against their targets ----------------------------------------------------------

def _names(quantities: Sequence[str]) -> str:
    """``omega1 ... omega7`` -> ``ω1-ω7``; ``xC, yC`` as written."""
    bases: dict[str, list[int]] = {}
    for q in sorted(set(quantities), key=_natural):
        m = re.fullmatch(r"([A-Za-z]+?)(\d+)", q)
        if m:
            bases.setdefault(SYMBOLS.get(m.group(1), m.group(1)), []).append(int(m.group(2)))
        else:
            bases[q] = []
    parts = []
    for base, idx in bases.items():
        if not idx:
            parts.append(base)
        elif len(idx) > 2 and idx == list(range(idx[0], idx[0] + len(idx))):
            parts.append(f"{base}{idx[0]}-{base}{idx[-1]}")
        else:
            parts.append(", ".join(f"{base}{i}" for i in idx))
    return ", ".join(parts)


def _worst_at_k(curves: Sequence[ErrorCurve]) -> tuple[np.ndarray, np.ndarray]:
    """The largest |error| over the curves at each sample k they cover."""
    ks = np.unique(np.concatenate([c.k for c in curves]))
    out = np.full(len(ks), -np.inf)
    for c in curves:
        np.maximum.at(out, np.searchsorted(ks, c.k), c.abs_error)
    return ks, out


def _simulation_words(name: str, curves: Sequence[ErrorCurve]) -> str:
    """``aba-servo (path) holds on the 'exact' samples (worst ...); fed the 'paper-fd' samples it is off by ...``."""
    parts = []
    for smp in sorted({c.row.sampling for c in curves}, key=lambda s: (s != "exact", s)):
        cs = [c for c in curves if c.row.sampling == smp]
        failing = [c for c in cs if c.row.verdict == "fail"]
        if failing:
            w = _worst(failing)
            parts.append(f"fed the '{smp}' samples it drifts ({w.row.quantity} off by {_fmt(w.max_abs)} {w.row.unit} "
                         f"at k = {w.row.k_at_max}, tolerance {_fmt(w.row.tolerance)})")
        else:
            w = _worst(cs)
            parts.append(f"fed the '{smp}' samples it holds (worst {w.row.quantity} {_fmt(w.max_abs)} {w.row.unit})")
    return f"{name}: " + ", ".join(parts)


def draw_simulations(study, rows: Sequence[Any]):
    """``simulations`` (module docstring)."""
    from matplotlib.lines import Line2D

    curves = _curves(study, rows)
    if not curves:
        raise SkipFigure("the series behind the simulation rows are not in the study")
    groups: dict[tuple[str, str], list[ErrorCurve]] = defaultdict(list)
    for c in curves:
        groups[(c.row.reference, c.row.variant)].append(c)
    order = sorted(groups, key=lambda g: (-len({c.row.unit for c in groups[g]}), g))
    units = {g: sorted({c.row.unit for c in groups[g]}, key=lambda u: (list(UNIT_WORDS).index(u)
                                                                          if u in UNIT_WORDS else 99, u))
             for g in order}
    ncols = max(len(u) for u in units.values())
    nrows = len(order)
    samplings = sorted({c.row.sampling for c in curves}, key=lambda s: (s != "exact", s))
    dash = {s: ("-", "-.", ":")[i % 3] for i, s in enumerate(samplings)}  # not dashed: that is the tolerance
    width, top_in, bottom_in = 3.5 * ncols + 0.7, _top_band(len(samplings) + 1), 0.5
    height = top_in + bottom_in + 2.0 * nrows
    fig, axes = _panels("simulations", nrows, ncols, width=width, height=height, top_in=top_in, bottom_in=bottom_in,
                        hspace=0.8)
    axes = axes.reshape(nrows, ncols)
    marks = list(study.meta.marks)
    k_all = np.concatenate([c.k for c in curves])
    pad = 0.03 * max(float(k_all.max() - k_all.min()), 1.0)
    verdict_words = []
    for r_i, g in enumerate(order):
        ref, variant = g
        for c_i in range(ncols):
            ax = axes[r_i, c_i]
            if c_i >= len(units[g]):
                ax.set_axis_off()
                continue
            unit = units[g][c_i]
            group = [c for c in groups[g] if c.row.unit == unit]
            lines = []
            for s_i, smp in enumerate(samplings):
                cs = [c for c in group if c.row.sampling == smp]
                if cs:
                    lines.append((smp, *_worst_at_k(cs)))
            log = _positive_log(ax, [y for _, _, y in lines])
            for smp, ks, y in lines:
                keep = y > 0 if log else np.ones(len(y), bool)
                ax.plot(ks[keep], y[keep], color=PAIR_COLOURS[r_i % len(PAIR_COLOURS)], linestyle=dash[smp],
                        linewidth=1.2)
            tol = max(c.row.tolerance for c in group)
            if log and tol:
                ax.axhline(tol, color="#222222", linestyle="--", linewidth=0.8)
            undefined = sorted({k for c in group for k in c.undefined_k})
            mark_undefined(ax, undefined)
            for m in marks:
                ax.axvline(m["k"], color="#555555", linestyle=":", linewidth=1.0, zorder=1)
            top = max(group, key=lambda c: -1.0 if c.max_abs is None else c.max_abs)
            verdict = "/".join(sorted({c.row.verdict for c in group}))
            word = UNIT_WORDS.get(unit, unit)
            ax.set_title(f"{ref}" + (f" ({variant})" if variant else "") + f": {word} {_names([c.row.quantity for c in group])}"
                         f"\nworst {top.row.quantity} {_fmt(top.max_abs)} {unit}, {verdict}", fontsize=7.8, loc="left")
            ax.set_xlim(float(k_all.min()) - pad, float(k_all.max()) + pad)
            if c_i == 0:
                ax.set_ylabel(f"|difference|", fontsize=7.5)
            if r_i == nrows - 1 or c_i >= len(units[order[r_i + 1]]):  # no panel below this one
                ax.set_xlabel("sample k")
            else:
                ax.tick_params(labelbottom=False)
        verdict_words.append(_simulation_words(ref + (f" ({variant})" if variant else ""), groups[g]))
    handles = [Line2D([], [], color="#444444", linestyle=dash[s], linewidth=1.2, label=f"fed the '{s}' samples")
               for s in samplings]
    handles.append(Line2D([], [], color="#222222", linestyle="--", linewidth=0.8, label="tolerance (largest of the rows)"))
    _top_legend(fig, handles, top_in=0.42, height=height)
    fig.suptitle("Do the simulations follow the motion they were asked to? |simulation − plan|", fontsize=10,
                 y=1.0 - 0.1 / height, va="top")
    see = "; ".join(verdict_words) + "."
    text = ("Each forward-dynamics simulation against the motion it was asked to follow (rows with source 'plan'), "
            "one row of panels per simulation and one panel per unit: at each sample k the largest |simulation − "
            "plan| over the quantities of that unit (the title names the worst and its row verdicts), one line style "
            "per sampling; dashed: the tolerance of a 'pass' (a row's own error bar where it has one). Log axes: "
            "exact zeros are left out of the lines; x: samples where a quantity does not exist"
            + ("; dotted vertical line: " + ", ".join(f"{m.get('label', '')} (k = {m['k']})" for m in marks)
               if marks else "") + ".")
    return fig, Caption(see, text)


EVERY_REPORT.append(engine_jobs)
