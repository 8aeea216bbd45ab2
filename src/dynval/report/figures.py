"""The report's figures: a deterministic matplotlib setup, figure jobs, and the generic error plots.

Nothing here names a method or a reference. The code draws what it is given:

* :func:`error_jobs`: for every metrics row, |error| = |method - reference| against the sample k; one
  figure per (quantity, source), one panel per (reference, sampling of the reference), one line per
  (variant, coordinates). Marks (e.g. the corner of the paper's path) come from ``study.meta.marks``,
  a list of ``{"k": int, "label": str}``.
* figure sets: a study may name one in ``study.meta.figure_set``; :data:`FIGURE_SETS` maps that name
  to a function ``(study) -> list[FigureJob]`` in a study-specific module (e.g. the paper's figures).

A :class:`FigureJob` draws one figure or raises :class:`SkipFigure` with the reason (the series it needs
are not in the study): the report then shows a visible line instead of the figure, never a crash.

Which figures a report draws (:data:`FIGURE_CHOICES`, ``dynval ... --figures``): ``default`` the ones a
reader looks at first - the engines' agreement and the simulations (:mod:`dynval.report.engine_figures`)
and the study's figure set (the paper's figures for the paper's arms); ``all`` adds the error plot of every
(quantity, source) of the rows; ``none`` draws nothing. A figure's data are drawn once in a report: the
error plots, which repeat the difference panels of a figure set, are only in ``all``.

Determinism (same study, same bytes): figures are built on :class:`matplotlib.figure.Figure` (no pyplot
state), under a fixed rc context (:data:`STYLE`: DejaVu Sans, the font matplotlib ships; fixed sizes,
dpi, colours; ``svg.hashsalt``), and saved as PNG with ``metadata={"Software": None}`` (no software
tag, and matplotlib writes no timestamp into a PNG). Figures are drawn in a pool of forked worker
processes where the platform has ``fork``; each figure is drawn independently, so the bytes do not
depend on the number of workers. A command starts the first of them before it computes the study
(:func:`start_drawing`), so that matplotlib is imported meanwhile, once, and not in the command's process.
"""

from __future__ import annotations

import atexit
import importlib
import os
import re
import signal
from collections import defaultdict
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from ..errors import SettingsError

#: Dots per inch of every PNG.
DPI = 90

#: Colour cycle (colour-blind-safe, Okabe-Ito first, then the tab10 remainder), fixed.
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000",
           "#8c564b", "#7f7f7f", "#bcbd22", "#17becf", "#9467bd", "#ff9896", "#98df8a", "#c5b0d5",
           "#c49c94", "#f7b6d2", "#dbdb8d", "#9edae5")

#: The rc settings every figure is drawn under.
STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.titley": 1.0,
    "axes.titlepad": 9.0,  # a fixed title position: matplotlib then skips measuring the axes below it (slow)
    "axes.labelsize": 9.0,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.5,
    "lines.linewidth": 1.3,
    "lines.markersize": 3.0,
    "axes.formatter.use_mathtext": False,
    "axes.formatter.limits": (-3, 4),
    "axes.unicode_minus": True,
    "legend.frameon": True,
    "legend.framealpha": 0.7,
    "legend.borderpad": 0.3,
    "legend.handlelength": 1.8,
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "svg.hashsalt": "dynval",
    "svg.fonttype": "path",
    "pdf.compression": 6,
    "path.simplify": False,
    # glyphs unhinted, as matplotlib's own test images: the same text to the eye at these sizes, and FreeType
    # then runs no hinting program per glyph (matplotlib sets the font size before each glyph, which with
    # hinting re-runs the font's size program): the figures' drawing ~15 % less CPU (measured alternately)
    "text.hinting": "no_hinting",
}

#: Figure sets: ``study.meta.figure_set`` -> "module:function" returning the set's FigureJobs.
#: The job lists every report draws first, ``(study) -> [FigureJob]`` (:mod:`dynval.report.engine_figures`
#: adds the engines' agreement and the simulations when it is imported, as :mod:`dynval.report` does).
EVERY_REPORT: list[Callable[[Any], list["FigureJob"]]] = []
FIGURE_SETS: dict[str, str] = {}  # filled by the cases that have figure sets (the paper registers "paper")


#: The start of a skipped figure's reason when drawing it raised an unexpected error (a bug in dynval).
FAILED = "could not be drawn, a bug in dynval"

#: The figure choices of a report (module docstring): ``--figures default|all|none``.
FIGURE_CHOICES = ("default", "all", "none")


def figure_choice(value: str | bool | None) -> str:
    """``default``/``all``/``none`` from a choice or a flag (True: ``default``, False or None: ``none``).

    Raises:
        SettingsError: another word (it carries the value and the choices).
    """
    if value is True:
        return "default"
    if value is False or value is None:
        return "none"
    text = str(value).strip().lower()
    if text not in FIGURE_CHOICES:

        raise SettingsError(f"figures must be one of {', '.join(FIGURE_CHOICES)}, got {value!r}", figures=value,
                            choices=FIGURE_CHOICES)
    return text


class SkipFigure(Exception):
    """Raised by a figure job whose data are not in the study; the message is the reason shown."""


@dataclass(frozen=True)
class Caption:
    """A figure's caption: ``see``, one sentence saying what the reader should see (with the numbers), and
    ``text``, how the figure is drawn (what each curve and panel is)."""

    see: str
    text: str


@dataclass(frozen=True)
class FigureJob:
    """One figure to draw.

    Attributes:
        name: the file stem (``A1``, ``fig03``, ``error-M1-kinetostatics``) and the figure's label.
        section: the heading it is listed under in the pages (a key of :data:`SECTIONS`).
        title: a short title (shown also when the figure is skipped).
        make: ``() -> (Figure, caption)``, the caption a :class:`Caption` or a plain string; raises
            :class:`SkipFigure` when its data do not exist.
        all_only: when set, the figure is drawn with ``--figures all`` only and this is why (e.g. its panels are
            other figures'): the default report shows the reason in its place.
    """

    name: str
    section: str
    title: str
    make: Callable[[], tuple[Any, str]]
    all_only: str = ""


@dataclass(frozen=True)
class FigureFile:
    """A figure written to the report: ``file`` is relative to the report folder."""

    name: str
    section: str
    title: str
    caption: str
    file: str
    width: int
    height: int
    see: str = ""


@dataclass(frozen=True)
class SkippedFigure:
    """A figure that could not be drawn, and why."""

    name: str
    section: str
    title: str
    reason: str


#: The section headings, in page order.
SECTIONS = {"checks": "Your data against the model", "engines": "Figures: the engines and the simulations",
            "paper": "The paper's figures, rebuilt", "errors": "Error plots"}
#: The sections shown right after the summary (what a reader looks at first); the others follow the metrics.
LEAD_SECTIONS = ("checks", "engines")


# --- drawing helpers ------------------------------------------------------------------------------

@contextmanager
def figure_style() -> Iterator[None]:
    """The fixed rc context of every figure (Agg backend, DejaVu Sans)."""
    import matplotlib

    # not get_backend(): without MPLBACKEND it resolves the default backend by importing pyplot (~1 s); use()
    # does nothing when Agg is set, sets the rcParam when pyplot is not imported, else switches pyplot to Agg
    matplotlib.use("Agg", force=True)
    from cycler import cycler

    with matplotlib.rc_context({**STYLE, "axes.prop_cycle": cycler(color=list(PALETTE))}):
        yield


def new_figure(width: float, height: float):
    """A Figure of width x height inches (no pyplot: nothing global)."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=DPI)


# --- reusing a layout's figure ---------------------------------------------------------------------
#
# Making a Figure's Axes and, at its first draw, their ticks is about a third of a figure's cost. Inside
# :func:`reusing_figures` (as :func:`render` draws), :func:`layout_figure` makes each layout (size and
# axes grid) once per process and, when the layout is asked for again, gives the same Figure back with
# every artist of the last figure removed and each Axes returned to the state its layout left it in
# (scales, limits, titles, labels, colour cycle). The next figure is then drawn on Axes whose ticks
# already exist. A figure drawn this way has the same bytes as one drawn on a new Figure (tested in
# tests/test_figures_speed.py), so the bytes do not depend on the order or the worker a figure is
# drawn in. Outside the context every call makes a new Figure.

_REUSE: dict[Any, tuple[Any, Any, list[tuple[Any, dict[str, Any]]]]] | None = None


@contextmanager
def reusing_figures() -> Iterator[None]:
    """Let :func:`layout_figure` hand back the figure of a layout already made (within this context)."""
    global _REUSE
    previous, _REUSE = _REUSE, {}
    try:
        yield
    finally:
        _REUSE = previous


def _axes_state(ax) -> dict[str, Any]:
    """What a layout sets on an Axes and a figure may change: restored before the Axes is reused."""
    return {"labelsize": (ax.xaxis.label.get_fontsize(), ax.yaxis.label.get_fontsize()),
            "axison": ax.axison, "aspect": (ax.get_aspect(), ax.get_adjustable()), "ticklabels": _tick_labels(ax),
            "autolabelpos": tuple(getattr(axis, _AUTO_LABEL, None) for axis in (ax.xaxis, ax.yaxis))}


def _tick_labels(ax) -> dict[str, bool]:
    """Whether an Axes shows its bottom and left tick labels (a figure may hide them)."""
    return {"labelbottom": ax.xaxis.get_tick_params()["labelbottom"],
            "labelleft": ax.yaxis.get_tick_params()["labelleft"]}


def _reset_axes(ax, state: Mapping[str, Any]) -> None:
    for artists in (ax.lines, ax.collections, ax.patches, ax.texts, ax.images, ax.artists, ax.tables):
        for artist in list(artists):
            artist.remove()
    if ax.legend_ is not None:
        ax.legend_.remove()
    for loc in ("center", "left", "right"):
        ax.set_title("", loc=loc)
    for axis, size, auto in zip((ax.xaxis, ax.yaxis), state["labelsize"], state["autolabelpos"]):
        axis.label.set_text("")
        axis.label.set_fontsize(size)
        if auto is not None:
            setattr(axis, _AUTO_LABEL, auto)
    ax.set_xscale("linear")  # also the default locators and formatters again
    ax.set_yscale("linear")
    ax.set_prop_cycle(None)
    ax.relim()
    ax.set_autoscale_on(True)
    ax.set_xlim(0, 1, auto=True)
    ax.set_ylim(0, 1, auto=True)
    ax.set_aspect(*state["aspect"])
    if _tick_labels(ax) != state["ticklabels"]:  # (applying tick parameters touches every tick: only if changed)
        ax.tick_params(**state["ticklabels"])
    ax.axison = state["axison"]
    ax.stale = True


def _reset_figure(fig, axes_states: Sequence[tuple[Any, Mapping[str, Any]]]) -> None:
    for ax, state in axes_states:
        _reset_axes(ax, state)
    if fig.get_suptitle():
        fig.suptitle("")
    for legend in list(fig.legends):
        legend.remove()
    for text in list(fig.texts):
        text.remove()
    fig.stale = True


def layout_figure(key: Any, width: float, height: float, build: Callable[[Any], Any]) -> tuple[Any, Any]:
    """A Figure of width x height inches and the Axes ``build(fig)`` makes on it (returned as ``build``
    returns them); ``key`` names the layout (everything ``build`` depends on). Inside
    :func:`reusing_figures` a layout's Figure is made once and cleared for the next figure, which
    therefore must be saved before the same layout is asked for again."""
    if _REUSE is None:
        fig = new_figure(width, height)
        return fig, build(fig)
    full = (key, float(width), float(height))
    hit = _REUSE.get(full)
    if hit is not None:
        fig, made, states = hit
        _reset_figure(fig, states)
        return fig, made
    fig = new_figure(width, height)
    made = build(fig)
    _REUSE[full] = (fig, made, [(ax, _axes_state(ax)) for ax in fig.axes])
    return fig, made


def thin_ticks(fig, nbins: int = 5) -> None:
    """At most ``nbins`` intervals on every linear axis still on matplotlib's automatic locator (ticks,
    their labels and grid lines are most of a figure's drawing time; five per axis read well)."""
    from matplotlib.ticker import AutoLocator, MaxNLocator

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if type(axis.get_major_locator()) is AutoLocator:
                axis.set_major_locator(MaxNLocator(nbins=nbins, steps=[1, 2, 2.5, 5, 10]))


#: matplotlib's Axis attribute that says the axis label is placed by the tick labels' extents (at every
#: draw: the tick labels of the axis and its siblings measured again); False after ``set_label_coords``.
_AUTO_LABEL = "_autolabelpos"


def fix_empty_labels(fig) -> None:
    """Stop matplotlib from placing the axis labels that have no text: placing one measures the tick labels
    of its axis and their siblings at every draw (~7 % of the figures' drawing), for a label not drawn. The
    pixels are the same (tested); a reused layout gets the attribute back (:func:`_reset_axes`)."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if getattr(axis, _AUTO_LABEL, False) and not axis.label.get_text():
                setattr(axis, _AUTO_LABEL, False)


# --- drawing with Agg: one renderer per pixel size -----------------------------------------------
#
# matplotlib's ``savefig`` makes a new Agg renderer for every file, so its text-size cache starts cold
# each time. Here one renderer per pixel size serves every figure of that size (its cache stays warm).
# The pixels are those of matplotlib's own ``savefig`` (tested). Only public matplotlib API is used:
# a glyph-bitmap cache reimplementing Agg's private text drawing (~10 % faster, measured alternately)
# and a font-metrics cache on a private renderer hook (no measurable gain) were left out.

_CANVAS_CLASS: Any = None
_RENDERERS: dict[tuple[float, float, float], Any] = {}


def _canvas_class():
    """FigureCanvasAgg whose renderer is shared by size (made on first use)."""
    global _CANVAS_CLASS
    if _CANVAS_CLASS is not None:
        return _CANVAS_CLASS
    from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg

    class Canvas(FigureCanvasAgg):
        def get_renderer(self):
            w, h = self.get_width_height(physical=True)
            key = (w, h, self.figure.dpi)
            renderer = _RENDERERS.get(key)
            if renderer is None:
                renderer = _RENDERERS[key] = RendererAgg(w, h, self.figure.dpi)
            self._lastKey = key
            self.renderer = renderer
            return renderer

    _CANVAS_CLASS = Canvas
    return Canvas


#: zlib level of the PNGs: 1 writes them twice as fast as PIL's default 6, and (anti-aliased plots have
#: thousands of colours) the files are no bigger.
PNG_COMPRESS_LEVEL = 1


def save_png(fig, path: Path) -> tuple[int, int]:
    """Write ``fig`` as a PNG without metadata; returns its size in pixels (width, height).

    Drawn by Agg at :data:`DPI` as ``savefig`` would, written by PIL as 8-bit RGB (the figures are opaque:
    the alpha channel would be 255 everywhere; kept where it is not) with the resolution in the pHYs chunk
    and no text chunks.
    """
    from PIL import Image

    thin_ticks(fig)
    fix_empty_labels(fig)
    canvas_class = _canvas_class()
    canvas = fig.canvas if isinstance(fig.canvas, canvas_class) else canvas_class(fig)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    image = Image.fromarray(rgba[..., :3] if rgba[..., 3].min() == 255 else rgba)
    image.save(path, format="png", dpi=(DPI, DPI), compress_level=PNG_COMPRESS_LEVEL)
    w, h = fig.get_size_inches() * DPI
    return int(round(w)), int(round(h))


#: The gid of a mark's label (:func:`draw_marks`), so that a composite figure can keep one of them.
MARK_LABEL = "mark-label"


def draw_marks(ax, marks: Sequence[Mapping[str, Any]], *, label: bool = True) -> None:
    """Dotted vertical lines at the marked samples k, with their labels at the top of the axes."""
    from matplotlib.transforms import blended_transform_factory

    trans = blended_transform_factory(ax.transData, ax.transAxes)
    for m in marks:
        ax.axvline(m["k"], color="#555555", linestyle=":", linewidth=1.0, zorder=1)
        if label:
            ax.text(m["k"], 0.985, f" {m.get('label', '')}", transform=trans, ha="left", va="top",
                    fontsize=7, color="#444444", clip_on=True, gid=MARK_LABEL)


def mark_undefined(ax, ks: Sequence[int], *, color: str = "#444444") -> None:
    """Small x markers on the bottom edge of the axes at samples k where a value does not exist."""
    if len(ks) == 0:
        return
    from matplotlib.transforms import blended_transform_factory

    trans = blended_transform_factory(ax.transData, ax.transAxes)
    ax.plot(np.asarray(ks), np.full(len(ks), 0.02), linestyle="none", marker="x", markersize=4,
            color=color, transform=trans, clip_on=False, zorder=5)


def log_helps(values: np.ndarray) -> bool:
    """A log scale helps when the positive values span more than two decades."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    return len(v) > 1 and float(v.max()) / float(v.min()) > 100.0


def _decade_label(x: float, _pos: int | None = None) -> str:
    if x <= 0 or not np.isfinite(x):
        return ""
    e = int(round(np.log10(x)))
    return f"1e{e}" if abs(np.log10(x) - e) < 1e-9 else ""


def set_log_y(ax, *, numticks: int = 8) -> None:
    """A log y axis with plain decade labels (1e-3, ...), at most about ``numticks`` of them, no minor labels
    (fast, no mathtext)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, NullLocator

    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10.0, numticks=numticks))
    ax.yaxis.set_major_formatter(FuncFormatter(_decade_label))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_minor_formatter(NullFormatter())


# --- errors of the rows ---------------------------------------------------------------------------

@dataclass(frozen=True)
class ErrorCurve:
    """|method - reference| of one row over the samples k where both exist.

    ``undefined_k`` are the samples where either side does not exist (the row's ``undefined_at``).
    """

    row: Any
    k: np.ndarray
    abs_error: np.ndarray
    undefined_k: tuple[int, ...]
    method_sampling: str = ""
    reproduced: bool = True

    @property
    def max_abs(self) -> float | None:
        return float(self.abs_error.max()) if len(self.abs_error) else None


def _difference(m, r) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    common, im, ir = np.intersect1d(m.k, r.k, return_indices=True)
    both = m.defined[im] & r.defined[ir]
    err = np.abs(m.values[im][both] - r.values[ir][both])
    return common[both], err, tuple(int(k) for k in common[~both])


def error_curves(study, *, rows: Sequence[Any] | None = None) -> list[ErrorCurve]:
    """The error curve behind every row of the study (or of ``rows``), in row order.

    A row names its method series by (quantity, source, variant, coordinates) and its reference series
    by (quantity, reference, sampling, coordinates); where several series fit (a source with several
    samplings), the pair whose errors reproduce the row's numbers is taken.
    """
    index: dict[tuple[str, str, str], list[Any]] = defaultdict(list)
    for s in study.series:
        index[(s.quantity, s.source, s.coordinates)].append(s)
    out = []
    for row in (study.rows if rows is None else rows):
        methods = [s for s in index[(row.quantity, row.source, row.coordinates)] if s.variant == row.variant]
        refs = [s for s in index[(row.quantity, row.reference, row.coordinates)] if s.sampling == row.sampling]
        methods.sort(key=lambda s: (s.sampling != row.sampling, s.sampling))
        refs.sort(key=lambda s: (s.variant != "", s.variant))
        chosen = None
        for m in methods:
            for r in refs:
                if r.applies_to is not None and m.source not in r.applies_to:
                    continue
                k, err, undefined = _difference(m, r)
                curve = ErrorCurve(row, k, err, undefined, m.sampling)
                if _matches(curve, row):
                    chosen = curve
                    break
            else:
                continue
            break
        if chosen is None:  # the row's series are not all in the study: nothing to draw, and say so
            chosen = ErrorCurve(row, np.zeros(0, int), np.zeros(0), tuple(row.undefined_at), "", False)
        out.append(chosen)
    return out


def _matches(curve: ErrorCurve, row) -> bool:
    if tuple(curve.undefined_k) != tuple(row.undefined_at):
        return False
    if row.max_abs_error is None:
        return curve.max_abs is None
    return curve.max_abs is not None and bool(np.isclose(curve.max_abs, row.max_abs_error, rtol=1e-12, atol=0.0))


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_") or "x"


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    return "0" if x == 0 else f"{x:.3g}"


def error_jobs(study, *, marks: Sequence[Mapping[str, Any]] | None = None) -> list[FigureJob]:
    """One error figure per (quantity, source) of the rows (see the module docstring)."""
    marks = list(study.meta.marks) if marks is None else list(marks)
    groups: dict[tuple[str, str], list[ErrorCurve]] = defaultdict(list)
    for curve in error_curves(study):
        groups[(curve.row.quantity, curve.row.source)].append(curve)
    jobs = []
    for i, ((quantity, source), curves) in enumerate(sorted(groups.items()), 1):
        name = f"error-{_slug(quantity)}-{_slug(source)}"
        title = f"Figure E{i}: |error| of {quantity} from {source}"
        jobs.append(FigureJob(name, "errors", title, _error_maker(quantity, source, curves, marks)))
    return jobs


def _error_maker(quantity: str, source: str, curves: list[ErrorCurve], marks) -> Callable[[], tuple[Any, str]]:
    def make() -> tuple[Any, str]:
        return draw_error_figure(quantity, source, curves, marks)

    return make


def _key_label(key: tuple[str, str], coords: Sequence[str]) -> str:
    return (key[0] or "(reference)") + (f" [{key[1]}]" if len(coords) > 1 else "")


def _worst_max(curves: Sequence[ErrorCurve]) -> float:
    return max((c.max_abs for c in curves if c.max_abs is not None), default=-1.0)


def draw_error_figure(quantity: str, source: str, curves: Sequence[ErrorCurve],
                      marks: Sequence[Mapping[str, Any]]) -> tuple[Any, Caption]:
    """|error| against k, at most four curves a panel.

    One line per (variant, coordinates) - with more than four of them, the best, the median and the worst (by
    their largest |error|) and a grey band spanning the others. With at most four lines in all, one panel per
    reference holds every sampling (solid: the reference fed the method's own samples; dashed: the others);
    otherwise one panel per (reference, sampling). One legend, on the right of the panels.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    missing = [c for c in curves if not c.reproduced]
    curves = [c for c in curves if c.reproduced]
    if not curves:
        raise SkipFigure(f"the series behind the {len(missing)} rows of {quantity} from {source} are not in the study")
    references = sorted({c.row.reference for c in curves})
    own = {c.method_sampling for c in curves}
    samplings = sorted({c.row.sampling for c in curves}, key=lambda s: (s not in own, s))  # own samples first
    line_keys = sorted({(c.row.variant, c.row.coordinates) for c in curves})
    coords = sorted({c for _, c in line_keys})
    by_key = {key: [c for c in curves if (c.row.variant, c.row.coordinates) == key] for key in line_keys}
    ranked = sorted(line_keys, key=lambda key: (_worst_max(by_key[key]), key))
    shown = ranked if len(ranked) <= 4 else sorted({ranked[0], ranked[len(ranked) // 2], ranked[-1]})
    banded = [key for key in line_keys if key not in shown]
    colours = {key: PALETTE[i % len(PALETTE)] for i, key in enumerate(shown)}
    merged = len(samplings) > 1 and len(line_keys) * len(samplings) <= 4
    dash = {s: ("-", "--", "-.", ":")[i % 4] for i, s in enumerate(samplings)}
    coord_dash = {c: ("-", "--", "-.", ":")[i % 4] for i, c in enumerate(coords)}
    if merged:
        panels = [((ref, None), [c for c in curves if c.row.reference == ref]) for ref in references]
        ncols = min(2, len(panels))
    else:
        panels = [((ref, s), [c for c in curves if c.row.reference == ref and c.row.sampling == s])
                  for ref in references for s in samplings]
        ncols = len(samplings)
    nrows = -(-len(panels) // ncols)
    width = 5.2 * ncols + 2.6
    height = 0.9 + 2.45 * nrows
    right = 1.0 - 2.7 / width
    adjust = {"left": 0.75 / width, "right": right, "bottom": 0.5 / height, "top": 1.0 - 0.85 / height,
              "hspace": 0.5, "wspace": 0.25}

    def build(fig):
        fig.subplots_adjust(**adjust)
        return np.asarray(fig.subplots(nrows, ncols, squeeze=False)).ravel()  # one k range, set below (no sharex)

    fig, axes = layout_figure(("error-grid", nrows, ncols, tuple(sorted(adjust.items()))), width, height, build)
    k_all = np.concatenate([c.k for c in curves])
    k_lo, k_hi = float(k_all.min()), float(k_all.max())
    k_pad = 0.03 * max(k_hi - k_lo, 1.0)
    unit = curves[0].row.unit
    ks = np.unique(k_all)
    for n, ((ref, sampling), group) in enumerate(panels):
        ax = axes[n]
        if not group:
            ax.set_axis_off()
            continue
        group = sorted(group, key=lambda c: (samplings.index(c.row.sampling), c.row.variant, c.row.coordinates))
        values = np.concatenate([c.abs_error for c in group])
        positive = values[values > 0]
        use_log = log_helps(values) or (len(positive) > 0 and positive.max() < 1e-6)
        undefined: set[int] = set()
        band = [c for c in group if (c.row.variant, c.row.coordinates) in banded]
        if band:  # the variants not drawn as lines: their range at each k
            stack = np.full((len(band), len(ks)), np.nan)
            for i, c in enumerate(band):
                stack[i, np.searchsorted(ks, c.k)] = c.abs_error
            ok = np.isfinite(stack).any(axis=0)
            lo, hi = np.nanmin(stack[:, ok], axis=0), np.nanmax(stack[:, ok], axis=0)
            if use_log:
                lo = np.where(lo > 0, lo, np.nan)
            ax.fill_between(ks[ok], lo, hi, color="#9a9a9a", alpha=0.35, linewidth=0.0, zorder=1)
        for c in group:
            key = (c.row.variant, c.row.coordinates)
            undefined |= set(c.undefined_k)
            if key in banded:
                continue
            y = c.abs_error.astype(float).copy()
            if use_log:
                y[y <= 0] = np.nan  # exact zeros have no place on a log axis
            style = dash[c.row.sampling] if merged else coord_dash[key[1]]
            ax.plot(c.k, y, color=colours[key], linestyle=style, linewidth=1.2, marker="." if len(c.k) < 30 else None,
                    zorder=3)
        tol = group[0].row.tolerance
        if use_log:
            set_log_y(ax)
        if tol and (not use_log or (len(positive) and positive.min() <= tol * 1e3)):
            ax.axhline(tol, color="#222222", linestyle=(0, (6, 3)), linewidth=0.8)
        draw_marks(ax, marks, label=(n < ncols))
        mark_undefined(ax, sorted(undefined))
        verdicts = "/".join(sorted({c.row.verdict for c in group}))
        if merged:
            parts = [f"{'solid' if i == 0 else 'dashed'}: '{s}'" for i, s in enumerate(samplings)]
            ax.set_title(f"vs {ref} ({verdicts}); {', '.join(parts)} samples")
        else:
            what = "the method's own" if sampling in own else "the"
            ax.set_title(f"vs {ref}, fed {what} '{sampling}' samples: {verdicts}")
        ax.set_xlim(k_lo - k_pad, k_hi + k_pad)
        ax.set_ylabel(f"|error| ({unit})")
        if n >= len(panels) - ncols:
            ax.set_xlabel("sample k")
    for ax in axes[len(panels):]:
        ax.set_axis_off()
    handles: list[Any] = []
    for smp in (samplings if merged else [None]):
        for key in shown:
            label = _key_label(key, coords) + (f", '{smp}'" if smp else "")
            if banded:
                label += {ranked[0]: " (best)", ranked[-1]: " (worst)"}.get(key, " (median)")
            handles.append(Line2D([], [], color=colours[key], linewidth=1.2,
                                  linestyle=dash[smp] if smp else coord_dash[key[1]], label=label))
    if banded:
        handles.append(Patch(color="#9a9a9a", alpha=0.35, label=f"the other {len(banded)} variants (their range)"))
    handles.append(Line2D([], [], color="#222222", linestyle=(0, (6, 3)), linewidth=0.8, label="tolerance"))
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(right + 0.01, 1.0 - 0.85 / height),
               fontsize=6.5, borderaxespad=0.0, frameon=False)
    fig.suptitle(f"|error| of {quantity} ({unit}) computed by {source}, against each reference", fontsize=10,
                 y=1.0 - 0.12 / height, va="top")
    kinds = ", ".join(f"'{s}'" for s in samplings)
    mark_text = "; ".join(f"dotted vertical line: {m.get('label', '')} (k = {m['k']})" for m in marks)
    layout = (f"One panel per reference ({', '.join(references)}); in each, solid lines: the reference fed the "
              f"method's own '{samplings[0]}' samples (the formula's error alone), dashed: fed "
              + ", ".join(f"'{s}'" for s in samplings[1:]) + " samples (formula plus the input's differencing)"
              if merged else
              f"One panel per reference (rows: {', '.join(references)}) and per samples the reference was fed "
              f"(columns: {kinds}, the method's own first)")
    lines_text = (f"one colour per {'variant' if len(coords) == 1 else 'variant and coordinate set'}"
                  if not banded else
                  f"of the {len(line_keys)} variants, the best, the median and the worst by their largest |error| as "
                  f"lines and the other {len(banded)} as a grey band spanning them")
    text = (f"Absolute error |{source} - reference| of {quantity} in {unit}, against the sample index k, in "
            f"{'/'.join(coords)} coordinates. {layout}; {lines_text}; every row's numbers are in the metrics table. "
            f"Dashed horizontal line: the tolerance of a 'pass'. "
            + (f"{mark_text}. " if mark_text else "")
            + "x on the bottom edge: samples where the comparison does not exist (undefined). On log axes, exact "
            "zeros are not drawn."
            + (f" {len(missing)} rows are not drawn: their series are not all in the study." if missing else ""))
    rows = [c for c in curves if c.max_abs is not None]
    if rows:
        worst = max(rows, key=lambda c: c.max_abs)
        best = min(rows, key=lambda c: c.max_abs)
        w_name, b_name = (_key_label((c.row.variant, c.row.coordinates), coords) for c in (worst, best))
        see = (f"The largest |error| is {_fmt(worst.max_abs)} {unit} ({w_name} vs {worst.row.reference}, "
               f"'{worst.row.sampling}' samples, k = {worst.row.k_at_max}: {worst.row.verdict}); the smallest "
               f"{_fmt(best.max_abs)} ({b_name} vs {best.row.reference}, '{best.row.sampling}').")
    else:
        see = f"No sample has both the {source} value and a reference: every row is undefined."
    return fig, Caption(see, text)


# --- running the jobs -----------------------------------------------------------------------------

def figure_jobs(study, *, which: str | bool = "default") -> list[FigureJob]:
    """The figures of a report (``which``: see :data:`FIGURE_CHOICES`): the engines and simulations, the
    study's figure set (``meta`` ``figure_set``) and, for ``all``, the error plots."""
    which = figure_choice(which)
    if which == "none":
        return []
    jobs: list[FigureJob] = [job for make in EVERY_REPORT for job in make(study)]
    name = study.meta.figure_set
    if name:
        target = FIGURE_SETS.get(str(name))
        if target is None:
            raise KeyError(f"unknown figure set {name!r}")
        module, _, func = target.partition(":")
        jobs += getattr(importlib.import_module(module), func)(study)
    if which == "all":
        return jobs + error_jobs(study)
    return [FigureJob(j.name, j.section, j.title, _skip_with(f"{j.all_only}; drawn with `--figures all`"))
            if j.all_only else j for j in jobs]


def _skip_with(reason: str) -> Callable[[], tuple[Any, str]]:
    def make() -> tuple[Any, str]:
        raise SkipFigure(reason)

    return make


_JOBS: list[FigureJob] = []


def _run_one(index: int, folder: str) -> FigureFile | SkippedFigure:
    job = _JOBS[index]
    with figure_style():
        try:
            fig, caption = job.make()
        except SkipFigure as exc:
            return SkippedFigure(job.name, job.section, job.title, str(exc))
        except Exception as exc:  # a bug in one figure must not cost the whole report: say it, visibly
            return SkippedFigure(job.name, job.section, job.title,
                                 f"{FAILED} ({type(exc).__name__}: {' '.join(str(exc).split())[:200]})")
        file = f"{job.name}.png"
        width, height = save_png(fig, Path(folder) / file)
    see, text = (caption.see, caption.text) if isinstance(caption, Caption) else ("", str(caption))
    return FigureFile(job.name, job.section, job.title, text, f"figures/{file}", width, height, see)


def _prepare_fork() -> None:
    """Import the drawing code before the workers are forked: once here, not once in each of them."""
    import matplotlib.figure  # noqa: F401
    import PIL.PngImagePlugin  # noqa: F401

    with figure_style():
        _canvas_class()


#: The signals that stop a run: a drawing process leaves them to its parent (:func:`_lane`).
_STOP_SIGNALS = tuple(name for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


def _die_with(parent: int) -> None:
    """End this process when ``parent`` (the pid it was forked from) dies, however it dies: Linux's
    ``PR_SET_PDEATHSIG`` (SIGKILL when the parent thread ends), else a thread that polls the parent's pid.
    If the parent is already gone, end now."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        armed = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        armed = False
    if os.getppid() != parent:  # died before the death signal was armed
        os._exit(1)
    if not armed:
        import threading
        import time

        def watch() -> None:
            while os.getppid() == parent:
                time.sleep(0.2)
            os._exit(1)

        threading.Thread(target=watch, daemon=True).start()


_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def _become_drawing_process(parent: int) -> None:
    """Set up a process forked to draw: it dies with ``parent`` and leaves the stop signals to it."""
    _die_with(parent)
    # Ctrl-C, a closed terminal (SIGHUP) or a kill of the process group reach this process too: the parent
    # stops the drawing (and ends this process), so this process ignores them (started with them blocked,
    # see _draw_in_lanes: none is lost); if the parent dies in any way, SIGKILL included, so does this one
    for name in _STOP_SIGNALS:
        signal.signal(getattr(signal, name), signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {getattr(signal, name) for name in _STOP_SIGNALS})


def _lane(lane: int, folder: str, bounds, lock, conn, parent: int) -> None:
    """A drawing process (forked from ``parent``): :func:`_take_jobs` of its lane."""
    _become_drawing_process(parent)
    _take_jobs(lane, folder, bounds, lock, conn)


def _take_jobs(lane: int, folder: str, bounds, lock, conn) -> None:
    """Draw the jobs of lane ``lane`` in order, then one at a time from the far end of the lane with the
    most jobs left; sends ``(index, result)`` per figure, then ``(None, None)`` (or ``(None, error)``)."""
    global _REUSE
    _REUSE = {}  # each layout's figure is reused for the life of the process
    lanes = len(bounds) // 2
    try:
        while True:
            with lock:
                if bounds[2 * lane] < bounds[2 * lane + 1]:
                    i = bounds[2 * lane]
                    bounds[2 * lane] += 1
                else:
                    left, other = max((bounds[2 * v + 1] - bounds[2 * v], v) for v in range(lanes))
                    if left <= 0:
                        break
                    bounds[2 * other + 1] -= 1
                    i = bounds[2 * other + 1]
            conn.send((i, _run_one(i, folder)))
        conn.send((None, None))
    except BaseException as exc:  # say it to the parent, which raises it
        _send_error(conn, exc)
    finally:
        conn.close()


def _send_error(conn, exc: BaseException) -> None:
    try:
        conn.send((None, exc))
    except Exception:
        conn.send((None, RuntimeError(f"{type(exc).__name__}: {exc}")))


def _set_lanes(bounds, total: int, lanes: int) -> None:
    """Cut jobs 0..total into ``lanes`` contiguous lanes in ``bounds`` (start, end per lane; the rest empty)."""
    cuts = [round(total * w / lanes) for w in range(lanes + 1)]
    for w in range(len(bounds) // 2):
        bounds[2 * w], bounds[2 * w + 1] = (cuts[w], cuts[w + 1]) if w < lanes else (0, 0)


def _draw_in_lanes(folder: str, workers: int) -> Iterator[tuple[int, FigureFile | SkippedFigure]]:
    """Draw ``_JOBS`` in ``workers`` forked processes, yielding ``(index, result)`` as figures finish.

    The jobs are cut into one contiguous lane per process (neighbouring jobs mostly share a layout, so
    a process reuses its figures and renderers instead of every process making every layout); a process
    whose lane is done takes jobs from the end of the longest lane left.
    """
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    _prepare_fork()
    bounds = ctx.RawArray("l", 2 * workers)
    _set_lanes(bounds, len(_JOBS), workers)
    lock = ctx.Lock()
    procs, readers = [], {}
    try:
        for w in range(workers):
            reader, writer = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_lane, args=(w, folder, bounds, lock, writer, os.getpid()), daemon=True)
            _start_blocked(proc)
            writer.close()
            procs.append(proc)
            readers[reader] = proc
        yield from _collect(readers)
    finally:
        for proc in procs:
            if proc.is_alive():
                proc.kill()  # they ignore the stop signals (see _lane)
            proc.join()


def _start_blocked(proc) -> None:
    """Start ``proc`` forked with the stop signals blocked, so that one before the child ignores them
    cannot end the child with a traceback; here it is delivered (e.g. as KeyboardInterrupt) once unblocked."""
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {getattr(signal, name) for name in _STOP_SIGNALS})
    try:
        proc.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


def _collect(readers: dict) -> Iterator[tuple[int, FigureFile | SkippedFigure]]:
    """Yield ``(index, result)`` from the drawing processes' pipes (``readers``: pipe -> its process, joined
    when it is done, or None for one that is not this process's child) until each says it is done; raise
    an error a process sent, or a RuntimeError when one ended without saying it was done."""
    from multiprocessing.connection import wait

    while readers:
        for reader in wait(list(readers)):
            try:
                i, result = reader.recv()
            except EOFError:  # the process ended without saying it was done
                proc = readers.pop(reader)
                if proc is None:
                    raise RuntimeError("a figure-drawing process died") from None
                proc.join()
                raise RuntimeError(f"a figure-drawing process died (exit code {proc.exitcode})") from None
            if i is not None:
                yield i, result
                continue
            proc = readers.pop(reader)
            if proc is not None:
                proc.join()
            if result is not None:
                raise result


def default_workers() -> int:
    """Worker processes for drawing: the CPUs this process may use (at most 4), 1 without ``fork``."""
    import multiprocessing

    if "fork" not in multiprocessing.get_all_start_methods():
        return 1
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return max(1, min(4, cpus))


def render(jobs: Sequence[FigureJob], folder: Path, *, workers: int | None = None,
           progress: Callable[[str, int, int], None] | None = None) -> list[FigureFile | SkippedFigure]:
    """Draw every job into ``folder`` (PNG files); results in job order.

    ``progress(label, done, total)`` is called after each figure.
    """
    global _JOBS
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    workers = default_workers() if workers is None else max(1, int(workers))
    _JOBS = list(jobs)
    total = len(_JOBS)
    results: list[FigureFile | SkippedFigure | None] = [None] * total
    try:
        if workers == 1 or total < 2:
            with reusing_figures():
                for i in range(total):
                    results[i] = _run_one(i, str(folder))
                    if progress:
                        progress(_JOBS[i].name, i + 1, total)
        else:
            done = 0
            for i, result in _draw_in_lanes(str(folder), min(workers, total)):
                results[i] = result
                done += 1
                if progress:
                    progress(_JOBS[i].name, done, total)
    finally:
        _JOBS = []
    return [r for r in results if r is not None]


def write_figures(study, folder: Path, *, workers: int | None = None, which: str | bool = "default",
                  progress: Callable[[str, int, int], None] | None = None,
                  drawing: "Drawing | None" = None) -> list[FigureFile | SkippedFigure]:
    """Build the study's figure jobs (``which``: :data:`FIGURE_CHOICES`) and draw them into ``folder``: in the
    processes of ``drawing`` (started before the study, :func:`start_drawing`) when given, else in
    ``workers`` processes forked now."""
    if drawing is not None:
        return drawing.draw(study, folder, which=which, progress=progress)
    return render(figure_jobs(study, which=which), folder, workers=workers, progress=progress)


# --- drawing processes started before the study -----------------------------------------------------
#
# A command that will draw figures starts its first drawing process before it computes the study
# (:func:`start_drawing`): that process imports matplotlib and loads the font on the CPU the study leaves
# idle. When the study is done it is sent there (pickled, ~0.6 MB and ~30 ms for the paper's), the process
# builds the figure jobs from it and forks the other lanes, which inherit matplotlib and the jobs: the
# command's own process imports no matplotlib, and matplotlib is imported once. The figures are those of
# :func:`render` (the same jobs from the same data, drawn by the same lanes: tested).

class Drawing:
    """Figure-drawing processes started before the study exists (:func:`start_drawing`); a context manager
    that ends them. It draws one study (:meth:`draw`, or :meth:`start` and later :meth:`results`)."""

    def __init__(self, workers: int) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        self.workers = workers
        self._bounds = ctx.RawArray("l", 2 * workers)
        self._lock = ctx.Lock()
        pipes = [ctx.Pipe(duplex=False) for _ in range(workers)]
        self._readers = [r for r, _ in pipes]
        writers = [w for _, w in pipes]
        self._inbox, outbox = ctx.Pipe(duplex=False)
        self._outbox = outbox
        self._proc = ctx.Process(target=_first_lane, args=(self._inbox, outbox, self._readers, writers, self._bounds,
                                                            self._lock, os.getpid()), daemon=True)
        _start_blocked(self._proc)
        atexit.register(self.close)  # a Drawing never closed must not hang the interpreter's exit (multiprocessing
        # joins its daemon children at exit; this one ignores SIGTERM and waits for a study): killed first
        self._inbox.close()
        for w in writers:
            w.close()
        self._started = False
        self._fallback: tuple[list[FigureJob], Path] | None = None

    def draw(self, study, folder: Path, *, which: str | bool = "default",
             progress: Callable[[str, int, int], None] | None = None) -> list[FigureFile | SkippedFigure]:
        """Draw the study's figure jobs into ``folder`` (as :func:`write_figures`); results in job order."""
        self.start(study, folder, which=which)
        return self.results(progress)

    def start(self, study, folder: Path, *, which: str | bool = "default") -> None:
        """Send the study: the figures are drawn from now on, while the caller does other work
        (:meth:`results` waits for them)."""
        import pickle

        if self._started:
            raise RuntimeError("a Drawing draws one study")
        self._started = True
        which = figure_choice(which)
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        try:  # the figure sets' registry too: a set registered after the fork (by a module the study imported)
            payload = pickle.dumps((study, which, str(folder), dict(FIGURE_SETS), list(EVERY_REPORT)),
                                   protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # e.g. a user's own method object that does not pickle: drawn as without this
            self.close()
            self._fallback = (figure_jobs(study, which=which), folder)
            return
        try:
            self._outbox.send_bytes(payload)
        except OSError:  # the process is gone: results() says so
            pass
        self._outbox.close()

    def results(self, progress: Callable[[str, int, int], None] | None = None) -> list[FigureFile | SkippedFigure]:
        """Wait for the figures :meth:`start` asked for; results in job order. ``progress(label, done, total)``
        after each figure."""
        if self._fallback is not None:
            jobs, folder = self._fallback
            return render(jobs, folder, workers=self.workers, progress=progress)
        first = self._readers[0]
        try:
            names = first.recv()
        except EOFError:
            self._proc.join()
            raise RuntimeError(f"a figure-drawing process died (exit code {self._proc.exitcode})") from None
        if isinstance(names, BaseException):
            raise names
        total = len(names)
        results: list[FigureFile | SkippedFigure | None] = [None] * total
        readers = {r: None for r in self._readers[:max(1, min(self.workers, total))]}
        for r in self._readers[len(readers):]:
            r.close()
        done = 0
        for i, result in _collect(readers):
            results[i] = result
            done += 1
            if progress:
                progress(names[i], done, total)
        self._proc.join()
        return [r for r in results if r is not None]

    def close(self) -> None:
        """End the drawing processes (those forked by the first end with it)."""
        atexit.unregister(self.close)
        if self._proc.is_alive():
            self._proc.kill()  # it ignores the stop signals (see _lane); its lanes die with it
        self._proc.join()
        for conn in (self._outbox, *self._readers):
            conn.close()

    def __enter__(self) -> "Drawing":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def start_drawing(*, workers: int | None = None) -> Drawing | None:
    """Start the figure-drawing processes of a report now, before its study is computed (see above); None
    where the platform has no ``fork``."""
    import multiprocessing

    if "fork" not in multiprocessing.get_all_start_methods():
        return None
    return Drawing(default_workers() if workers is None else max(1, int(workers)))


def _first_lane(inbox, outbox, readers, writers, bounds, lock, parent: int) -> None:
    """The process :class:`Drawing` starts: import the drawing code, wait for the study, build its jobs, say
    their names, fork the other lanes, draw lane 0 and wait for the lanes it forked."""
    import pickle

    global _JOBS
    _become_drawing_process(parent)
    outbox.close()
    for r in readers:
        r.close()
    _prepare_fork()
    try:
        payload = inbox.recv_bytes()
    except (EOFError, OSError):  # the command ended before its report (an error, no figures)
        return
    inbox.close()
    first = writers[0]
    try:
        study, which, folder, sets, every = pickle.loads(payload)
        FIGURE_SETS.update(sets)
        EVERY_REPORT[:] = every
        _JOBS = figure_jobs(study, which=which)
    except BaseException as exc:  # e.g. an unknown figure set: raised by the command's process
        first.send(exc)
        return
    first.send([job.name for job in _JOBS])
    lanes = max(1, min(len(writers), len(_JOBS)))
    _set_lanes(bounds, len(_JOBS), lanes)
    me = os.getpid()
    forked = []
    for w in range(1, lanes):
        pid = os.fork()
        if pid == 0:  # a lane: its own pipe only (a copy of another's would hide that one's end)
            try:
                for v, conn in enumerate(writers):
                    if v != w:
                        conn.close()
                _die_with(me)
                _take_jobs(w, folder, bounds, lock, writers[w])
            finally:
                os._exit(0)
        forked.append(pid)
    for conn in writers[1:]:
        conn.close()
    _take_jobs(0, folder, bounds, lock, first)
    for pid in forked:
        os.waitpid(pid, 0)


@dataclass(frozen=True)
class Curve:
    """One line of a figure: values over k with a mask, and how to draw it.

    ``values`` entries where ``defined`` is False are not drawn (a gap) and never used.
    """

    label: str
    k: np.ndarray
    values: np.ndarray
    defined: np.ndarray | None = None
    style: dict[str, Any] = field(default_factory=dict)

    def mask(self) -> np.ndarray:
        return np.ones(len(self.k), bool) if self.defined is None else np.asarray(self.defined, bool)

    def plotted(self) -> np.ndarray:
        return np.where(self.mask() & np.isfinite(self.values), self.values, np.nan)

    def minus(self, other: "Curve", label: str, **style: Any) -> "Curve":
        """self - other on the samples k they share where both exist."""
        common, i, j = np.intersect1d(self.k, other.k, return_indices=True)
        ok = self.mask()[i] & other.mask()[j]
        return Curve(label, common, np.where(ok, self.values[i] - other.values[j], 0.0), ok, style)


def plot_curves(ax, curves: Sequence[Curve], *, focus: bool = True, legend: str | None = "best") -> None:
    """Draw curves; with ``focus``, keep a few isolated spikes off scale (noted in the axes) so the
    rest stays readable."""
    for c in curves:
        ax.plot(c.k, c.plotted(), label=c.label, **c.style)
    if focus:
        focus_limits(ax, curves)
    if legend and any(c.label for c in curves):
        ax.legend(loc=legend)


def focus_limits(ax, curves: Sequence[Curve], *, max_out: int | None = None) -> None:
    """Limit the y range so that at most ``max_out`` isolated samples (spikes) fall outside; name them.

    The range is chosen from the values that remain after dropping, one at a time, the sample
    farthest from the median when it lies more than 6 times the remaining spread away. Spikes off
    scale are listed in a note in the upper-left corner of the axes with their k and value.
    """
    ks, vs = [], []
    for c in curves:
        p = c.plotted()
        ok = np.isfinite(p)
        ks.append(np.asarray(c.k)[ok])
        vs.append(p[ok])
    if not vs:
        return
    k = np.concatenate(ks)
    v = np.concatenate(vs)
    if len(v) < 8:
        return
    if max_out is None:  # a few isolated samples: at most a tenth of the distinct k, at least 4
        max_out = max(4, len(np.unique(k)) // 10)
    keep = np.ones(len(v), bool)
    dropped_k: list[int] = []
    for _ in range(4 * max_out + 8):
        kv = v[keep]
        med = np.median(kv)
        spread = np.percentile(kv, 95) - np.percentile(kv, 5)
        dev = np.abs(v - med)
        dev[~keep] = -1.0
        i = int(np.argmax(dev))
        scale = max(spread, 1e-12 * max(1.0, abs(med)))
        if dev[i] > 6.0 * scale:
            keep[i] = False
            if int(k[i]) not in dropped_k:
                dropped_k.append(int(k[i]))
            if len(dropped_k) > max_out:
                return  # not a few spikes: leave the full range
        else:
            break
    if not dropped_k:
        return
    lo, hi = float(v[keep].min()), float(v[keep].max())
    pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.1
    ax.set_ylim(lo - pad, hi + pad)
    out = []
    for kk in sorted(dropped_k):
        vals = v[(k == kk) & ~keep]
        worst = vals[np.argmax(np.abs(vals))]
        out.append(f"k={kk}: {worst:.3g}")
    if len(out) > 5:
        ext = v[~keep][np.argmax(np.abs(v[~keep]))]
        out = out[:3] + [f"... {len(out) - 3} more, up to {ext:.3g}"]
    ax.text(0.01, 0.97, "off scale " + ", ".join(out), transform=ax.transAxes, ha="left", va="top", fontsize=6.5,
            color="#8b0000", bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": "#dddddd",
                                   "alpha": 0.85})


def clamp_to(ax, anchor: Sequence[Curve], others: Sequence[Curve], *, factor: float = 1.5) -> list[Curve]:
    """Keep the y range within ``factor`` spans of the ``anchor`` curves' range (e.g. the method under test),
    so that a diverging curve among ``others`` does not flatten the rest; returns the curves that leave
    the range, and names them in a note in the upper-right corner (the bottom edge holds the undefined marks)."""
    vals = [c.plotted() for c in anchor]
    vals = [v[np.isfinite(v)] for v in vals]
    vals = [v for v in vals if len(v)]
    if not vals:
        return []
    lo_a = min(float(np.percentile(v, 2)) for v in vals)
    hi_a = max(float(np.percentile(v, 98)) for v in vals)
    span = max(hi_a - lo_a, 1e-9 * max(1.0, abs(hi_a)))
    allowed = (lo_a - factor * span, hi_a + factor * span)
    lo, hi = ax.get_ylim()
    new = (max(lo, allowed[0]), min(hi, allowed[1]))
    out = []
    for c in others:
        v = c.plotted()
        v = v[np.isfinite(v)]
        if len(v) and (v.min() < new[0] or v.max() > new[1]):
            out.append(c)
    if out:
        ax.set_ylim(*new)
        names = ", ".join(sorted({c.label.split(" (")[0] for c in out}))
        ax.text(0.99, 0.97, f"partly off scale: {names}", transform=ax.transAxes, ha="right", va="top",
                fontsize=6.5, color="#8b0000", bbox={"boxstyle": "round,pad=0.2", "facecolor": "white",
                                                      "edgecolor": "#dddddd", "alpha": 0.85})
    return out
