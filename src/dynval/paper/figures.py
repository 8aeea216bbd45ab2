"""The paper's figures, rebuilt: Appendix A (A1-A14) and the text (3-19), the exact answer drawn over the
paper's computation and the difference in a panel below.

This is the paper-specific figure set (``study.meta.figure_set == "paper"``; see
:mod:`dynval.report.figures`). Every figure is built from what the study holds: its samples (``paper-fd``,
eq. 17's backward differences; ``exact``, the analytic derivatives of the path), its series (a method's
output, a reference's) and its rows (which references each output was compared with). A figure whose
series are not in the study is skipped with the reason, never drawn half.

What "the paper's computation" and "the exact answer" are, per figure (also said in each caption):

* A1-A3 (positions): the paper's route - B from a numerical solve started at (1, 1) for every k
  (Mathcad's Given/Find, here scipy), angles sign(s)*acos(c) - against the closed-form elbow-up
  inverse kinematics with atan2, and C by Pinocchio's forward kinematics.
* A4-A8 (speeds, accelerations, point kinematics): eq. 17 (``paper-fd``) against the exact derivatives
  of the path (``exact``), both through the rigid-body formulas of Appendix steps 4-5.
* A9 (forces, moments): the kinetostatics as printed (and its other reading) on ``paper-fd`` against
  the references the metrics compared them with, fed the ``exact`` samples (and, dotted, the same
  ``paper-fd`` samples: the gap between the two is the error of the finite differences alone).
* A10, 3-14 (Methods 1 and 2): each method's paper reading (Appendix reading of Method 1,
  ``med-midrange-inst``; eq. 5 of Method 2, ``omega-mean``) against every reference its rows name,
  fed the ``exact`` samples; the kinematic (planned) speed in grey where the paper compares with it.
* 15: the 6R2T arm's geometry, reconstructed (the paper's Figure 15 is not in its text).
* 16-19: Method 1 on the 6R2T arm (four elements), when a study of that arm holds those series.

Angles are in degrees where the paper uses degrees (A3); everything else in SI units.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
from matplotlib.ticker import MaxNLocator

from ..errors import NotApplicableError
from ..methods.kinetostatics import point_kinematics
from ..methods.planar2r import Planar2R
from ..report.figures import (MARK_LABEL, Caption, Curve, FigureJob, SkipFigure, clamp_to, draw_marks, focus_limits,
                              layout_figure, log_helps, mark_undefined, new_figure, plot_curves, set_log_y)
from ..robots import PAPER_ROBOTS, URDF_DIR
from .case import PAPER
from .path import ik_numeric, link_angle

#: The reading of each method that the paper itself computes (its figures show these).
PAPER_READING = {"kinetostatics": "printed", "method1": "med-midrange-inst", "method2": "omega-mean",
                 "method1-4": "med-midrange-inst", "method1-6": "med-midrange-inst"}

#: Which reference a figure draws as "the exact answer" when several are compared (the first present):
#: Pinocchio's inverse dynamics and CRBA before the independent Lagrangian that checks them.
PREFERRED_REFERENCES = ("rnea", "crba", "premise", "constraint", "lagrange")

OWN = "paper-fd"
EXACT = "exact"

#: (paper's computation, exact answer) colours per component: x / element 1, y / element 2, magnitude.
PAPER_COLOURS = ("#D55E00", "#0072B2", "#009E73", "#CC79A7")
EXACT_COLOURS = ("#6E2A00", "#00365C", "#004D38", "#6B2F57")
REF_STYLES = ({"color": "#000000", "linestyle": "--", "linewidth": 1.1},
              {"color": "#7B3294", "linestyle": "-.", "linewidth": 1.1},
              {"color": "#555555", "linestyle": ":", "linewidth": 1.3},
              {"color": "#1B7837", "linestyle": (0, (5, 2, 1, 2)), "linewidth": 1.1})
KINEMATIC = {"color": "#999999", "linestyle": "-", "linewidth": 2.2, "alpha": 0.6}

SUB = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")


def sub(text: str) -> str:
    """Digits as subscripts: ``ω1`` -> ``ω₁``."""
    return str(text).translate(SUB)


# --- the study's data, gathered once -----------------------------------------------------------

class PaperData:
    """The samples, point kinematics and series index a paper figure needs (built once per study)."""

    def __init__(self, study) -> None:


        self.study = study
        self.marks = list(study.meta.marks)
        self.fd = study.samples.get(OWN)
        self.ex = study.samples.get(EXACT)
        try:
            self.p = Planar2R.from_robot(study.robot)
        except NotApplicableError:  # the 6R2T arm: only its own figures (15-19) are drawn
            self.p = None
        self.gy = float(study.settings.gravity_vector[1])
        self.index: dict[tuple[str, str, str, str, str], Any] = {s.key: s for s in study.series}
        self.variants: dict[str, set[str]] = defaultdict(set)
        for s in study.series:
            self.variants[s.source].add(s.variant)
        self.refs: dict[tuple[str, str, str, str], set[str]] = defaultdict(set)
        for r in study.rows:
            self.refs[(r.quantity, r.source, r.variant, r.coordinates)].add(r.reference)
        self.kin = {}
        for label, s in ((OWN, self.fd), (EXACT, self.ex)):
            if self.p is not None and s is not None and s.phi is not None:
                self.kin[label] = point_kinematics(self.p, s.phi, s.omega, s.eps)
        self._paper_ik: dict[str, np.ndarray] | None = None

    # samples
    def samples(self, sampling: str):
        s = self.fd if sampling == OWN else self.ex
        if s is None or s.phi is None:
            raise SkipFigure(f"the study has no '{sampling}' samples of the paper's path")
        return s

    def a_defined(self, sampling: str) -> np.ndarray:
        return np.asarray(self.samples(sampling).a_defined, bool)

    def paper_ik(self) -> dict[str, np.ndarray]:
        """B and the angles by the paper's route: a numerical solve from (1, 1) at every k (scipy)."""
        if self._paper_ik is None:

            s = self.samples(OWN)
            xc, yc = s.case["xc"], s.case["yc"]
            xb, yb = ik_numeric(xc, yc, ab=self.p.ab, bc=self.p.bc, start=PAPER.ik_start, k=s.k)
            phi = np.stack([link_angle(0.0, 0.0, xb, yb, self.p.ab), link_angle(xb, yb, xc, yc, self.p.bc)], 1)
            self._paper_ik = {"xb": xb, "yb": yb, "phi": phi}
        return self._paper_ik

    # series
    def variant(self, source: str) -> str:
        have = self.variants.get(source)
        if not have:
            raise SkipFigure(f"no '{source}' series in this study")
        wanted = PAPER_READING.get(source)
        return wanted if wanted in have else sorted(have)[0]

    def method(self, quantity: str, source: str, variant: str | None = None, coordinates: str = "absolute"):
        variant = self.variant(source) if variant is None else variant
        for sampling in (OWN, EXACT):
            s = self.index.get((quantity, source, variant, sampling, coordinates))
            if s is not None:
                return s
        for key, s in sorted(self.index.items()):
            if key[0] == quantity and key[1] == source and key[2] == variant and key[4] == coordinates:
                return s
        raise SkipFigure(f"no {quantity} series from '{source}' ({variant}) in this study")

    def references(self, quantity: str, source: str, variant: str | None = None, coordinates: str = "absolute",
                   sampling: str = EXACT) -> list[tuple[str, Any]]:
        """(reference id, its series on ``sampling``) for every reference the rows compare this output with."""
        variant = self.variant(source) if variant is None else variant
        out = []
        order = {r: i for i, r in enumerate(PREFERRED_REFERENCES)}
        for ref in sorted(self.refs.get((quantity, source, variant, coordinates), ()),
                          key=lambda r: (order.get(r, len(order)), r)):
            # the reference's series for this source: a premise of one method is not another's (applies_to)
            cands = [v for k, v in sorted(self.index.items())
                     if k[0] == quantity and k[1] == ref and k[3] == sampling and k[4] == coordinates
                     and (v.applies_to is None or source in v.applies_to)]
            cands.sort(key=lambda v: (v.variant != "", v.variant))
            if cands:
                out.append((ref, cands[0]))
        return out


# --- layout ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Block:
    """One block of a paper figure: the values (``ax``), their differences below it (``axd``, same k range)
    and, for the single figures of a method, a row of small multiples below that (``small``: one panel per
    other reference)."""

    ax: Any
    axd: Any
    small: tuple[Any, ...] = ()


def blocks(fig, nblocks: int, ncols: int, *, left: float = 0.08, right: float = 0.985, top: float = 0.9,
           bottom: float = 0.07, ratio: float = 2.3, small: int = 0) -> list[list[Block]]:
    """``nblocks`` x ``ncols`` :class:`Block` s. With ``small`` (one block only), a row of that many small
    multiples under the block, across the whole width (they have no legends)."""
    split = bottom + (top - bottom) * 0.27 if small else bottom
    heights: list[float] = []
    for b in range(nblocks):
        heights += [ratio, 1.0] + ([0.62] if b < nblocks - 1 else [])
    gs = fig.add_gridspec(len(heights), ncols, height_ratios=heights, hspace=0.16, wspace=0.24, left=left,
                          right=right, top=top, bottom=split)
    cells = (fig.add_gridspec(1, small, wspace=0.3, left=left, right=0.975, top=split - (top - bottom) * 0.12,
                              bottom=bottom) if small else None)
    out = []
    for b in range(nblocks):
        row = []
        for c in range(ncols):
            ax = fig.add_subplot(gs[3 * b, c])
            axd = fig.add_subplot(gs[3 * b + 1, c])  # same k range as ax, set in finish() (cheaper than sharex)
            ax.tick_params(labelbottom=False)
            smalls = tuple(fig.add_subplot(cells[0, i]) for i in range(small)) if cells is not None else ()
            row.append(Block(ax, axd, smalls))
        out.append(row)
    return out


def block_figure(width: float, height: float, nblocks: int, ncols: int, **layout: float):
    """A ``width`` x ``height`` figure and its :func:`blocks`; while figures are reused (see
    :func:`dynval.report.figures.layout_figure`) one Figure per layout serves every figure of it."""
    return layout_figure(("paper-blocks", nblocks, ncols, tuple(sorted(layout.items()))), width, height,
                         lambda fig: blocks(fig, nblocks, ncols, **layout))


#: The right edge of a one-column figure's axes: its legends stand to the right of the data.
SIDE = 0.70


def side_legends(block: Block) -> None:
    """The legends of a one-column block outside its data: on the right of the values and of the differences."""
    for ax, size in ((block.ax, 7.0), (block.axd, 6.6)):
        handles, labels = ax.get_legend_handles_labels()
        if handles:
            ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.015, 1.0), borderaxespad=0.0,
                      fontsize=size, frameon=False, handlelength=2.4)


def style_key(fig, entries: Sequence[tuple[str, dict[str, Any]]], *, top: float, ncol: int = 3) -> None:
    """One legend for a composite figure, under its title (``top``: its upper edge, a figure fraction), outside
    every panel: ``(label, line style)``."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], label=label, **{"linewidth": 1.3, **style}) for label, style in entries]
    fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, top), ncol=ncol, fontsize=7.2,
               frameon=False, borderaxespad=0.0, columnspacing=1.8, handlelength=2.6)


def finish(ax, axd, *, title: str, ylabel: str, dlabel: str, marks, undefined: Sequence[int] = (),
           xlabel: str = "sample k (t = k/FV)") -> None:
    ax.set_title(title, loc="left")
    ax.set_ylabel(ylabel)
    axd.set_ylabel(dlabel, fontsize=7.5)
    axd.set_xlabel(xlabel)
    for a in (ax, axd):
        draw_marks(a, marks, label=(a is ax))
    mark_undefined(ax, undefined)
    axd.axhline(0.0, color="#333333", linewidth=0.6)
    axd.set_xlim(ax.get_xlim())
    axd.yaxis.set_major_locator(MaxNLocator(nbins=3, steps=[1, 2, 2.5, 5, 10]))


def paper_style(i: int, **extra: Any) -> dict[str, Any]:
    """The paper's computation: solid, the component's colour."""
    return {"color": PAPER_COLOURS[i % len(PAPER_COLOURS)], "linewidth": 1.7, **extra}


def exact_style(i: int, **extra: Any) -> dict[str, Any]:
    """The exact answer: dashed, the component's colour darkened (each curve its own colour and style)."""
    return {"color": EXACT_COLOURS[i % len(EXACT_COLOURS)], "linestyle": (0, (4.5, 2.0)), "linewidth": 1.25,
            **extra}


def same_style(i: int, **extra: Any) -> dict[str, Any]:
    """The exact reference fed the paper's own samples: dotted, the component's colour."""
    return {"color": PAPER_COLOURS[i % len(PAPER_COLOURS)], "linestyle": (0, (0.8, 2.2)), "linewidth": 2.2,
            "zorder": 3, **extra}  # wide dots, on top: seen even where the exact answer's dashes lie under them


def diff_style(i: int, **extra: Any) -> dict[str, Any]:
    return {"color": PAPER_COLOURS[i % len(PAPER_COLOURS)], "linewidth": 1.1, **extra}


def undefined_k(curves: Sequence[Curve]) -> list[int]:
    ks: set[int] = set()
    for c in curves:
        ks |= {int(k) for k in np.asarray(c.k)[~c.mask()]}
    return sorted(ks)


def compare_panel(ax, axd, pairs: Sequence[tuple[Curve, Curve]], *, diffs: Sequence[Curve] = ()) -> list[Curve]:
    """Paper curves with their exact curves drawn over them (``pairs``), and the differences paper - exact below
    (then ``diffs``, more differences). Returns every curve drawn on top (for the undefined marks)."""
    tops: list[Curve] = []
    for paper, exact in pairs:
        tops += [paper, exact]
    plot_curves(ax, tops, legend=None)
    below = [paper.minus(exact, f"{paper.label.split(' ')[0]} paper − exact", **diff_style(i))
             for i, (paper, exact) in enumerate(pairs)]
    plot_curves(axd, below + list(diffs), legend=None)
    return tops


def magnitude(v: np.ndarray) -> np.ndarray:
    return np.hypot(v[:, 0], v[:, 1])


def largest(curve: Curve) -> tuple[float, int] | None:
    """max |values| of a curve where it is defined, and the sample k where (None when nowhere)."""
    v = np.where(curve.mask() & np.isfinite(curve.values), np.abs(curve.values), -1.0)
    if len(v) == 0 or v.max() < 0:
        return None
    i = int(np.argmax(v))
    return float(v[i]), int(curve.k[i])


def gap_words(curve: Curve, unit: str, *, median: bool = False) -> str:
    """``0.35 rad/s (k = 1)``: the largest |difference| of a difference curve, where (``median``: and its median
    over the samples, ``0.35 rad/s (k = 1; median 0.05)``)."""
    top = largest(curve)
    if top is None:
        return "undefined everywhere"
    mid = ""
    if median:
        v = np.abs(curve.values[curve.mask() & np.isfinite(curve.values)])
        mid = f"; median {fmt(float(np.median(v)))}"
    return f"{fmt(top[0])} {unit} (k = {top[1]}{mid})"


def fmt(x: float) -> str:
    return "0" if x == 0 else f"{x:.2g}"


# --- the figures -------------------------------------------------------------------------------

def _a1(d: PaperData):
    s = d.samples(EXACT if d.ex is not None else OWN)
    import pinocchio as pin

    model = d.study.robot.model
    data = model.createData()
    fid = model.getFrameId("C")
    c_fk = np.empty((s.n, 2))
    for i in range(s.n):
        pin.framesForwardKinematics(model, data, s.q[i])
        c_fk[i] = data.oMf[fid].translation[:2]
    xc, yc = s.case["xc"], s.case["yc"]
    fig = new_figure(7.2, 7.6)
    gs = fig.add_gridspec(2, 1, height_ratios=[3.0, 1.0], hspace=0.3, left=0.11, right=0.97, top=0.86, bottom=0.08)
    ax = fig.add_subplot(gs[0])
    axd = fig.add_subplot(gs[1])
    for k in (0, d.marks[0]["k"] if d.marks else s.n // 2, s.n - 1):
        b = (s.case["xb"][k], s.case["yb"][k])
        ax.plot([0, b[0], xc[k]], [0, b[1], yc[k]], color="#bbbbbb", linewidth=2.5, marker="o", markersize=3.5,
                zorder=1)
        ax.annotate(f"k = {k}", (xc[k], yc[k]), textcoords="offset points", xytext=(6, -10), fontsize=7,
                    color="#666666")
    ax.plot(xc, yc, linestyle="none", marker="o", markersize=3.2, color=PAPER_COLOURS[0],
            label="paper: commanded C_k (XC_k, YC_k), Appendix step 1")
    ax.plot(c_fk[:, 0], c_fk[:, 1], color=EXACT_COLOURS[1], linestyle="--", linewidth=1.0,
            label="exact: C by Pinocchio forward kinematics of the IK angles")
    ax.annotate("A", (0, 0), textcoords="offset points", xytext=(-10, -4), fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Path (hodograph) of the end effector C", loc="left", pad=24)
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=1, fontsize=7, frameon=False, borderaxespad=0.3)
    err = np.hypot(c_fk[:, 0] - xc, c_fk[:, 1] - yc)
    axd.plot(s.k, err, color=PAPER_COLOURS[0], linewidth=1.1)
    axd.set_ylabel("|C_FK - C_k| (m)", fontsize=7.5)
    axd.set_xlabel("sample k")
    draw_marks(axd, d.marks)
    fig.suptitle("Figure A1 - path of C", fontsize=10)
    see = (f"The commanded points C_k and Pinocchio's forward kinematics of the inverse-kinematics angles coincide to "
           f"{fmt(float(err.max()))} m (round-off): the arm follows the paper's path.")
    text = ("Path of the end effector C in the plane x-y (m), A = (0, 0). Markers: the paper's commanded "
            "points C_k (Appendix A step 1; 2.5 m left, then 2.5 m up, corner at k = 50); dashed: C computed "
            "by Pinocchio's forward kinematics of the arm at the inverse-kinematics angles (closed form, "
            "elbow up); grey: the arm at three samples. Below: the distance between the two (m).")
    return fig, Caption(see, text)


def _one_block(d: PaperData, *, small: int = 0, height: float = 5.0):
    """A one-column figure: one block, its legends on the right (``SIDE``)."""
    fig, grid = block_figure(9.2, height + (2.0 if small else 0.0), 1, 1, left=0.09, right=SIDE,
                             top=0.87 if not small else 0.9, bottom=0.09 if not small else 0.06, small=small)
    return fig, grid[0][0]


def pair_gaps(pairs: Sequence[tuple[Curve, Curve]], unit: str) -> str:
    """Per (paper, exact) pair, its name (the label's first word) and the largest |paper - exact|, where."""
    return ", ".join(f"{p.label.split(' ')[0]} {gap_words(p.minus(e, ''), unit)}" for p, e in pairs)


def _pairs_see(intro: str, pairs: Sequence[tuple[Curve, Curve]], unit: str) -> str:
    """``intro`` and, per pair, the largest |paper - exact| and where."""
    return f"{intro} {pair_gaps(pairs, unit)}."


def _a2(d: PaperData):
    s = d.samples(OWN)
    ik = d.paper_ik()
    fig, block = _one_block(d)
    pairs = [(Curve("XB paper (scipy solve from (1, 1))", s.k, ik["xb"], style=paper_style(0)),
              Curve("XB exact (closed form)", s.k, s.case["xb"], style=exact_style(0))),
             (Curve("YB paper (scipy solve from (1, 1))", s.k, ik["yb"], style=paper_style(1)),
              Curve("YB exact (closed form)", s.k, s.case["yb"], style=exact_style(1)))]
    compare_panel(block.ax, block.axd, pairs)
    finish(block.ax, block.axd, title="Scalar coordinates of the joint B", ylabel="m", dlabel="paper − exact (m)",
           marks=d.marks)
    side_legends(block)
    fig.suptitle("Figure A2 - coordinates of B", fontsize=10)
    see = _pairs_see("The paper's numerical solve finds the closed-form elbow-up B: largest |paper − exact|", pairs,
                     "m")
    text = ("Coordinates XB, YB of the elbow joint B (m) against the sample k. Solid: the paper's computation "
            "(Appendix A step 2: |AB| = 6, |BC| = 5 solved numerically from B = (1, 1) at every k, here with "
            "scipy); dashed (darker): the closed-form elbow-up solution (B above the line AC). Below: paper − exact.")
    return fig, Caption(see, text)


def _a3(d: PaperData):
    s = d.samples(OWN)
    ik = d.paper_ik()
    xb, yb, xc, yc = s.case["xb"], s.case["yb"], s.case["xc"], s.case["yc"]
    exact = np.degrees(np.stack([np.arctan2(yb, xb), np.arctan2(yc - yb, xc - xb)], 1))
    paper = np.degrees(ik["phi"])
    fig, block = _one_block(d)
    pairs = [(Curve(f"{sub('φ' + str(i + 1))} paper (sign(s)·acos(c))", s.k, paper[:, i], style=paper_style(i)),
              Curve(f"{sub('φ' + str(i + 1))} exact (atan2, closed-form IK)", s.k, exact[:, i], style=exact_style(i)))
             for i in range(2)]
    compare_panel(block.ax, block.axd, pairs)
    finish(block.ax, block.axd, title="Absolute link angles (against the x-axis)", ylabel="degrees",
           dlabel="paper − exact (deg)", marks=d.marks)
    side_legends(block)
    fig.suptitle("Figure A3 - angles φ₁, φ₂", fontsize=10)
    see = _pairs_see("The paper's sign(s)·acos(c) gives the atan2 angles: largest |paper − exact|", pairs, "deg")
    text = ("The paper's absolute angles φ1 (link 1) and φ2 (link 2, against the x-axis, not the relative "
            "joint angle) in degrees, as the paper plots φ10, φ20. Solid: Appendix A step 3, "
            "sign(s)·acos(c) on the numerically solved B; dashed (darker): atan2 on the closed-form B. Below: "
            "paper − exact (degrees). Pinocchio's relative joint angle is q2 = φ2 - φ1.")
    return fig, Caption(see, text)


def _speed_figure(d: PaperData, which: str, name: str):
    fd, ex = d.samples(OWN), d.samples(EXACT)
    attr, sym, unit = {"omega": ("omega", "ω", "rad/s"), "eps": ("eps", "ε", "rad/s²")}[which]
    fig, block = _one_block(d)
    ex_def = None if which == "omega" else d.a_defined(EXACT)
    pairs = [(Curve(f"{sub(sym + str(i + 1))} paper (eq. 17, backward differences)", fd.k, getattr(fd, attr)[:, i],
                    style=paper_style(i)),
              Curve(f"{sub(sym + str(i + 1))} exact (derivative of the path)", ex.k, getattr(ex, attr)[:, i], ex_def,
                    style=exact_style(i)))
             for i in range(2)]
    tops = compare_panel(block.ax, block.axd, pairs)
    what = "angular speeds" if which == "omega" else "angular accelerations"
    finish(block.ax, block.axd, title=f"Absolute {what} of links 1 and 2", ylabel=unit,
           dlabel=f"paper − exact ({unit})", marks=d.marks, undefined=undefined_k(tops))
    side_legends(block)
    fig.suptitle(f"Figure {name} - {what} {sub(sym + '1')}, {sub(sym + '2')}", fontsize=10)
    extra = ("" if which == "omega" else
             " The exact acceleration does not exist at the corner k = 50 (the velocity of C jumps: an impulse); "
             "x marks it. Eq. 17 sets ε_0 = 0 and gives ε_1 = FV·ω_1, a start-up spike the planned motion does "
             "not have.")
    see = _pairs_see(f"Eq. 17's backward differences lag the exact {what}: largest |paper − exact|", pairs, unit)
    text = (f"Absolute {what} of link 1 and link 2 ({unit}; the paper's 'hertz' is 1/s) against the sample "
            f"k. Solid: the paper's eq. 17 (FV = 50, zero at k = 0); dashed (darker): the exact derivatives of the "
            f"path (inverse Jacobian of the arm times the velocity of C). Below: paper − exact.{extra}")
    return fig, Caption(see, text)


#: The components drawn of a point's velocity and acceleration (x and y: the magnitude follows from them).
COMPONENTS = (("x", lambda v: v[:, 0]), ("y", lambda v: v[:, 1]))


def _two_column(width: float, height: float, nblocks: int, *, key_rows: int = 1):
    """A two-column composite: its style key under the suptitle, then the blocks; returns (fig, grid, the
    key's top as a figure fraction)."""
    top_in = 0.45 + 0.2 * key_rows + 0.42
    fig, grid = block_figure(width, height, nblocks, 2, left=0.07, top=1.0 - top_in / height, bottom=0.55 / height)
    return fig, grid, 1.0 - 0.42 / height


def tidy(grid: Sequence[Sequence[Block]]) -> None:
    """A composite's repeated words once: the k label under the bottom blocks only, the marks' labels in the
    first panel only (their dotted lines stay in every panel)."""
    for b, row in enumerate(grid):
        for c, block in enumerate(row):
            if b < len(grid) - 1:
                block.axd.set_xlabel("")
            if (b, c) != (0, 0):
                for text in [t for t in block.ax.texts if t.get_gid() == MARK_LABEL]:
                    text.remove()


def _paper_exact_key(names: Sequence[str], *, paper: str = "paper (eq. 17)", exact: str = "exact",
                     same: str | None = None) -> list[tuple[str, dict[str, Any]]]:
    entries = []
    for i, n in enumerate(names):
        entries += [(f"{n} {paper}", paper_style(i)), (f"{n} {exact}", exact_style(i))]
    if same:
        entries += [(same, {"color": "#555555", "linestyle": (0, (1.0, 1.6)), "linewidth": 1.4})]
    return entries


def _point_figure(d: PaperData, point: str, name: str):
    fig, grid, top = _two_column(11.0, 5.8, 1)
    fd, ex = d.samples(OWN), d.samples(EXACT)
    ex_def = d.a_defined(EXACT)
    kf, ke = d.kin[OWN], d.kin[EXACT]
    undefined: list[int] = []
    gaps = []
    for c, (prefix, unit, what) in enumerate((("v", "m/s", "velocity"), ("a", "m/s²", "acceleration"))):
        block = grid[0][c]
        pf, pe = kf[prefix + point], ke[prefix + point]
        mask = None if prefix == "v" else ex_def
        pairs = [(Curve(f"{lab} paper (eq. 17)", fd.k, fn(pf), style=paper_style(i)),
                  Curve(f"{lab} exact", ex.k, fn(pe), mask, style=exact_style(i)))
                 for i, (lab, fn) in enumerate(COMPONENTS)]
        tops = compare_panel(block.ax, block.axd, pairs)
        undefined = undefined_k(tops)
        finish(block.ax, block.axd, title=f"{what.capitalize()} of {point}: x, y components", ylabel=unit,
               dlabel=f"paper − exact ({unit})", marks=d.marks, undefined=undefined)
        gaps.append(f"{what} {pair_gaps(pairs, unit)}")
    tidy(grid)
    style_key(fig, _paper_exact_key(("x", "y")), top=top, ncol=4)
    fig.suptitle(f"Figure {name} - velocity and acceleration of {point}", fontsize=10)
    see = f"Eq. 17's speeds move {point} off the exact motion by up to: " + "; ".join(gaps) + "."
    text = (f"Velocity (left, m/s) and acceleration (right, m/s²) of the point {point}: x component (red), y "
            "component (blue), world axes, against the sample k. Solid: Appendix A steps 4-5 on the paper's eq. 17 "
            "speeds; dashed (darker): the same rigid-body formulas on the exact derivatives of the path. Below: paper "
            "− exact." + (" The exact acceleration is undefined at the corner k = 50 (x)." if undefined else ""))
    return fig, Caption(see, text)


def _a8(d: PaperData):
    fig, grid, top = _two_column(11.0, 5.8, 1)
    fd, ex = d.samples(OWN), d.samples(EXACT)
    ex_def = d.a_defined(EXACT)
    gaps = []
    for c, (prefix, unit, what) in enumerate((("v", "m/s", "speed"), ("a", "m/s²", "acceleration"))):
        block = grid[0][c]
        mask = None if prefix == "v" else ex_def
        pairs = [(Curve(f"|{prefix}_{pt}| paper (eq. 17)", fd.k, magnitude(d.kin[OWN][prefix + pt]), style=paper_style(i)),
                  Curve(f"|{prefix}_{pt}| exact", ex.k, magnitude(d.kin[EXACT][prefix + pt]), mask,
                        style=exact_style(i)))
                 for i, pt in enumerate(("S1", "S2"))]
        tops = compare_panel(block.ax, block.axd, pairs)
        finish(block.ax, block.axd, title=f"Absolute {what} of the centres of mass S1, S2", ylabel=unit,
               dlabel=f"paper − exact ({unit})", marks=d.marks, undefined=undefined_k(tops))
        gaps.append(f"{what} {pair_gaps(pairs, unit)}")
    tidy(grid)
    style_key(fig, _paper_exact_key(("S1", "S2")), top=top, ncol=4)
    fig.suptitle("Figure A8 - centres of mass S1 and S2", fontsize=10)
    see = "Eq. 17's speeds move the centres of mass off the exact motion by up to: " + "; ".join(gaps) + "."
    text = ("Magnitudes of the velocity (left, m/s) and acceleration (right, m/s²) of the centres of mass S1 "
            "(red) and S2 (blue), at mid-link. Solid: Appendix A step 5 on eq. 17's speeds; dashed (darker): the same "
            "formulas on the exact derivatives of the path. Below: paper − exact. The exact acceleration is "
            "undefined at the corner k = 50.")
    return fig, Caption(see, text)


def _inertia_loads(d: PaperData, sampling: str) -> dict[str, np.ndarray]:
    kin = d.kin[sampling]
    s = d.samples(sampling)
    p = d.p
    fi1 = np.stack([-p.m1 * kin["aS1"][:, 0], -p.m1 * kin["aS1"][:, 1] + p.m1 * d.gy], 1)
    fi2 = np.stack([-p.m2 * kin["aS2"][:, 0], -p.m2 * kin["aS2"][:, 1] + p.m2 * d.gy], 1)
    return {"Fi1": magnitude(fi1), "Fi2": magnitude(fi2), "Mi1": -p.js1 * s.eps[:, 0], "Mi2": -p.js2 * s.eps[:, 1]}


def _a9(d: PaperData):
    source = "kinetostatics"
    variant = d.variant(source)
    others = sorted(v for v in d.variants[source] if v != variant)
    fd = d.samples(OWN)
    ex_def = d.a_defined(EXACT)
    fig, grid, top = _two_column(11.0, 9.4, 2, key_rows=2)
    gaps = []
    # joint forces |RA|, |RB|
    block = grid[0][0]
    pairs = []
    refs_used: set[str] = set()
    for i, joint in enumerate(("RA", "RB")):
        mx, my = d.method(f"{joint}x", source, variant), d.method(f"{joint}y", source, variant)
        refs = d.references(f"{joint}x", source, variant)
        if not refs:
            raise SkipFigure(f"no reference series for {joint}x of '{source}' in this study")
        ref, rx = refs[0]
        refs_used.add(ref)
        ry = dict(d.references(f"{joint}y", source, variant)).get(ref)
        if ry is None:
            raise SkipFigure(f"no {joint}y series from '{ref}' on the exact samples")
        pairs.append((Curve(f"|{joint}| paper ({variant})", mx.k, np.hypot(mx.values, my.values),
                            mx.defined & my.defined, paper_style(i)),
                      Curve(f"|{joint}| exact ({ref})", rx.k, np.hypot(rx.values, ry.values), rx.defined & ry.defined,
                            exact_style(i))))
    tops = compare_panel(block.ax, block.axd, pairs)
    finish(block.ax, block.axd, title="Forces in the joints A (red) and B (blue)", ylabel="N",
           dlabel="paper − exact (N)", marks=d.marks, undefined=undefined_k(tops))
    gaps.append(f"joint forces {pair_gaps(pairs, 'N')}")
    # inertia forces |Fi1|, |Fi2|
    block = grid[1][0]
    lf, le = _inertia_loads(d, OWN), _inertia_loads(d, EXACT)
    pairs = [(Curve(f"|Fi{i + 1}| paper (eq. 17)", fd.k, lf[f"Fi{i + 1}"], style=paper_style(i)),
              Curve(f"|Fi{i + 1}| exact", fd.k, le[f"Fi{i + 1}"], ex_def, exact_style(i))) for i in range(2)]
    tops = compare_panel(block.ax, block.axd, pairs)
    finish(block.ax, block.axd, title="Inertia forces + weights on links 1 (red) and 2 (blue)", ylabel="N",
           dlabel="paper − exact (N)", marks=d.marks, undefined=undefined_k(tops))
    # motor moments M1, M2 (absolute): the paper, the exact answer; below, also the reference on the paper's samples
    block = grid[0][1]
    pairs, same_diffs = [], []
    for i in range(2):
        q = f"M{i + 1}"
        m = d.method(q, source, variant)
        refs = d.references(q, source, variant)
        if not refs:
            raise SkipFigure(f"no reference series for {q} of '{source}' in this study")
        ref, r = refs[0]
        refs_used.add(ref)
        pc = Curve(f"{sub(q)} paper ({variant})", m.k, m.values, m.defined, paper_style(i))
        pairs.append((pc, Curve(f"{sub(q)} exact ({ref})", r.k, r.values, r.defined, exact_style(i))))
        same = dict(d.references(q, source, variant, sampling=OWN)).get(ref)
        if same is not None:
            sc = Curve(f"{sub(q)} {ref} on the paper's samples", same.k, same.values, same.defined, same_style(i))
            same_diffs.append(pc.minus(sc, f"{sub(q)} paper − {ref} on the paper's samples", **same_style(i)))
    tops = compare_panel(block.ax, block.axd, pairs, diffs=same_diffs)
    finish(block.ax, block.axd, title="Motor moments M1 (red), M2 (blue), absolute coordinates", ylabel="N·m",
           dlabel="paper − exact (N·m)", marks=d.marks, undefined=undefined_k(tops))
    gaps.append(f"motor moments {pair_gaps(pairs, 'N·m')}")
    # inertia moments
    block = grid[1][1]
    pairs = [(Curve(f"Mi{i + 1} paper (eq. 17)", fd.k, lf[f"Mi{i + 1}"], style=paper_style(i)),
              Curve(f"Mi{i + 1} exact", fd.k, le[f"Mi{i + 1}"], ex_def, exact_style(i))) for i in range(2)]
    tops = compare_panel(block.ax, block.axd, pairs)
    finish(block.ax, block.axd, title="Inertia moments Mi1 = -JS1·ε1 (red), Mi2 = -JS2·ε2 (blue)", ylabel="N·m",
           dlabel="paper − exact (N·m)", marks=d.marks, undefined=undefined_k(tops))
    refs_text = ", ".join(f"'{r}'" for r in sorted(refs_used))
    key = [("element 1 / joint A: the paper", paper_style(0)), ("element 1: the exact answer", exact_style(0)),
           ("element 2 / joint B: the paper", paper_style(1)), ("element 2: the exact answer", exact_style(1))]
    if same_diffs:
        key.append((f"below M: paper − {refs_text} fed the paper's samples",
                    {"color": "#555555", "linestyle": (0, (1.0, 1.6)), "linewidth": 1.4}))
    tidy(grid)
    style_key(fig, key, top=top, ncol=3)
    fig.suptitle("Figure A9 - joint forces, inertia forces, motor moments, inertia moments", fontsize=10)
    see = (f"The paper's kinetostatics ('{variant}') on eq. 17's samples misses the exact answer by up to: "
           + "; ".join(gaps) + " - mostly at the start-up (k = 1) and the corner (k = 50-51).")
    text = (f"Kinetostatics (Appendix A step 6). Left: magnitudes of the joint forces RA (ground on link 1) and RB "
            f"(link 1 on link 2), N, and of the inertia forces plus weights Fi1, Fi2 (N). Right: the motor moments "
            f"M1, M2 in the paper's absolute coordinates (N·m; M1 balances link 1 alone about A) and the inertia "
            f"moments Mi1, Mi2 (N·m). Solid: the paper's computation on eq. 17's samples ('{variant}' reading"
            + (f"; the '{', '.join(others)}' reading is in the metrics table and the error plots" if others else "")
            + f"); dashed (darker): the exact answer, reference {refs_text} fed the exact derivatives of the path"
            + ("; dotted, below the motor moments: paper minus the same reference fed the paper's own samples (the "
               "formula's error alone; the rest of the solid difference is eq. 17's)" if same_diffs else "")
            + ". Below: paper − exact. Inertia forces and moments: -m·a_S + m·g and -JS·ε on each sampling. "
            "Isolated spikes (the start-up at k = 1, the corner at k = 50-51) are kept off scale and listed in "
            "the panel; the exact answer is undefined at the corner k = 50 (x).")
    return fig, Caption(see, text)


# --- Methods 1 and 2 ---------------------------------------------------------------------------

@dataclass
class MethodPlot:
    """What a method block draws: the values panel (at most four curves: the methods' values, each one's exact
    answer where one method is drawn, that answer fed the paper's own samples, the kinematic input), the
    differences, and the other references as small multiples (title, curves)."""

    main: list[Curve] = field(default_factory=list)
    anchor: list[Curve] = field(default_factory=list)
    diffs: list[Curve] = field(default_factory=list)
    small: list[tuple[str, list[Curve]]] = field(default_factory=list)
    refs: list[str] = field(default_factory=list)
    see: list[str] = field(default_factory=list)
    gaps: list[tuple[str, Curve]] = field(default_factory=list)  # (the output's name, method − its answer)


def gather_method(d: PaperData, quantity: str, source: str, *, sym: str, unit: str, kinematic: str | None,
                  kin_diff: bool = False, others: Sequence[str] = ()) -> MethodPlot:
    """The curves of one method output (paper reading) and the references its rows name (exact samples).

    One source: its value, its exact answer (the first of :data:`PREFERRED_REFERENCES` it is compared with), the
    same answer fed the paper's own samples (what is left of the gap is the formula's) and the kinematic input
    (grey); below: method − answer (solid) and method − answer on the paper's samples (dotted), or with
    ``kin_diff`` method − kinematic and answer − kinematic. Several sources (``others``): their values and the
    kinematic input; below: each method − its answer. Every other reference is a small multiple."""
    sources = [source, *others]
    single = len(sources) == 1
    plot = MethodPlot()
    fd = d.samples(OWN)
    kin = None
    if kinematic:
        idx = int(quantity[-1]) - 1
        kin = Curve(f"{sub(kinematic + quantity[-1])} kinematic (eq. 17)", fd.k,
                    getattr(fd, "omega" if kinematic == "ω" else "eps")[:, idx], style=dict(KINEMATIC))
        plot.main.append(kin)
        plot.anchor.append(kin)
    small: dict[int, tuple[str, str, Any, list[Curve]]] = {}  # a reference shared by several sources: one panel
    answers = [d.references(quantity, src, d.variant(src))[:1] for src in sources]
    # one exact answer for every source (e.g. the 6R2T premise of method1-4 and method1-6): drawn with them
    shared = not single and all(answers) and len({id(a[0][1]) for a in answers}) == 1
    for si, src in enumerate(sources):
        variant = d.variant(src)
        m = d.method(quantity, src, variant)
        mark = "" if not kinematic else "ᴰ" if src.startswith("method1") else "ᵈ" if src.startswith("method2") else ""
        name = f"{sub(sym + quantity[-1])}{mark}"
        # a later method thinner: where two coincide, the first still shows around it
        mc = Curve(f"{name} {src} ({variant})", m.k, m.values, m.defined,
                   paper_style(si, linewidth=1.7 if si == 0 else 1.1))
        plot.main.append(mc)
        plot.anchor.append(mc)
        refs = d.references(quantity, src, variant)
        if not refs and si == 0:
            raise SkipFigure(f"no reference series for {quantity} of '{src}' in this study")
        plot.refs += [ref for ref, _ in refs]
        rest = list(refs)
        if refs:
            ref, r = refs[0]
            ec = Curve(f"{ref}: the exact answer" + ("" if single else " of each" if shared else f" for {src}"),
                       r.k, r.values, r.defined, exact_style(0 if shared else si))
            same_r = dict(d.references(quantity, src, variant, sampling=OWN)).get(ref) if single else None
            sc = (Curve(f"{ref} fed the paper's samples", same_r.k, same_r.values, same_r.defined, same_style(si))
                  if same_r is not None else None)
            if single or shared:
                rest = refs[1:]
                if si == 0:
                    plot.main.append(ec)
                if sc is not None:
                    plot.main.append(sc)
            if kin_diff and kin is not None:
                plot.diffs.append(mc.minus(kin, f"{src} − kinematic", **diff_style(si)))
                if single:
                    plot.diffs.append(ec.minus(kin, f"{ref} − kinematic", **exact_style(si, linewidth=1.0)))
                gap = mc.minus(ec, "")
            else:
                gap = mc.minus(ec, f"{src} − {ref}", **diff_style(si))
                plot.diffs.append(gap)
                if sc is not None:
                    plot.diffs.append(mc.minus(sc, f"{src} − {ref} on the paper's samples",
                                               **diff_style(si, linestyle=(0, (1.0, 1.6)), linewidth=1.3)))
            plot.gaps.append((name, gap))
            words = (f"{name} ({src}, '{variant}') differs from {ref}, its exact answer, by up to "
                     f"{gap_words(gap, unit, median=True)}")
            if sc is not None:
                words += (f"; fed the same eq. 17 samples, {ref} differs from it by up to "
                          f"{gap_words(mc.minus(sc, ''), unit, median=True)}")
            plot.see.append(words)
        elif kin_diff and kin is not None:
            plot.diffs.append(mc.minus(kin, f"{src} − kinematic", **diff_style(si)))
        thin = {**paper_style(si), "linewidth": 1.0}
        for ref, r in rest:
            _, title, series, curves = small.setdefault(
                id(r), (ref, ref + (f" ({src}'s)" if r.applies_to and not shared else ""), r, []))
            curves.append(Curve(src, mc.k, mc.values, mc.defined, thin))
    order = {r: i for i, r in enumerate(PREFERRED_REFERENCES)}
    for _, title, r, curves in sorted(small.values(), key=lambda e: (order.get(e[0], len(order)), e[0], e[1])):
        rc = Curve(title, r.k, r.values, r.defined, {"color": "#222222", "linestyle": "--", "linewidth": 1.0})
        tops = [(c.label, largest(c.minus(rc, ""))) for c in curves]
        gaps = ", ".join(("" if len(tops) == 1 else f"{name} ") + ("-" if t is None else fmt(t[0])) for name, t in tops)
        plot.small.append((f"vs {title}\nmax |Δ| {gaps} {unit}", [*curves, rc]))
    return plot


def draw_method(block: Block, plot: MethodPlot, d: PaperData, *, title: str, unit: str, kin_diff: bool) -> list[int]:
    """Draw a :class:`MethodPlot` on a block; returns the samples where a value curve does not exist."""
    ax, axd = block.ax, block.axd
    values = np.concatenate([c.plotted() for c in plot.main]) if plot.main else np.zeros(0)
    values = values[np.isfinite(values)]
    positive_wide = len(values) > 0 and values.min() > 0 and log_helps(values)
    plot_curves(ax, plot.main, focus=not positive_wide, legend=None)
    if positive_wide:  # a positive quantity over decades (J* = 2T/omega^2 where omega crosses zero): log axis
        set_log_y(ax)
    else:  # an exact answer far away must not flatten the method's curve
        clamp_to(ax, plot.anchor, [c for c in plot.main if c not in plot.anchor])
    plot_curves(axd, plot.diffs, legend=None)
    dl = f"minus kinematic ({unit})" if kin_diff else f"method − ref. ({unit})"
    undefined = undefined_k(plot.main)
    finish(ax, axd, title=title, ylabel=unit, dlabel=dl, marks=d.marks, undefined=undefined)
    for sax, (stitle, curves) in zip(block.small, plot.small):
        for c in curves:
            sax.plot(c.k, c.plotted(), **c.style)
        focus_limits(sax, curves)
        sax.set_title(stitle, loc="left", fontsize=6.8, pad=3.0, linespacing=1.1)
        sax.tick_params(labelsize=6.5)
        sax.xaxis.set_major_locator(MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]))
        sax.yaxis.set_major_locator(MaxNLocator(nbins=3, steps=[1, 2, 2.5, 5, 10]))
        sax.set_xlim(ax.get_xlim())
        draw_marks(sax, d.marks, label=False)
    for sax in block.small[len(plot.small):]:
        sax.set_axis_off()
    return undefined


def _refs_phrase(refs: Sequence[str]) -> str:
    return ", ".join(f"'{r}'" for r in refs) if refs else "none"


QUANTITY_TEXT = {"Jred": ("J*", "kg·m²", None), "omega": ("ω", "rad/s", "ω"), "eps": ("ε", "rad/s²", "ε")}


def _single_method(d: PaperData, name: str, source: str, quantity: str, *, kin_diff: bool = False,
                   others: Sequence[str] = (), title: str, caption: str, small_in: str = ""):
    """One method output as a figure; ``small_in``: the figure that draws its other references (not drawn twice:
    this one then has no small multiples and says where they are)."""
    base = quantity.rstrip("0123456789")
    sym, unit, kinematic = QUANTITY_TEXT[base]
    plot = gather_method(d, quantity, source, sym=sym, unit=unit, kinematic=kinematic, kin_diff=kin_diff,
                         others=others)
    shown_elsewhere = [t.split("\n")[0].removeprefix("vs ") for t, _ in plot.small] if small_in else []
    if small_in:
        plot.small = []
    n_small = max(3, len(plot.small)) if plot.small else 0
    fig, block = _one_block(d, small=n_small)
    undefined = draw_method(block, plot, d, title=title, unit=unit, kin_diff=kin_diff)
    side_legends(block)
    fig.suptitle(f"Figure {name[3:].lstrip('0') if name.startswith('fig') else name}", fontsize=10, x=0.09, ha="left")
    refs = sorted(set(plot.refs))
    text = caption.format(variant=d.variant(source), refs=_refs_phrase(refs),
                          others=", ".join(f"'{o}' ({d.variant(o)})" for o in others))
    if plot.small:
        text += (" Small panels: each other reference (black dashed, fed the exact samples) with the method "
                 "(coloured), and the largest |method − reference|.")
    if shown_elsewhere:
        text += f" The other references ({', '.join(shown_elsewhere)}) are drawn with the method in {small_in}."
    if undefined:
        text += f" x: samples where a curve does not exist (k = {', '.join(map(str, undefined[:8]))}" + \
                (", ..." if len(undefined) > 8 else "") + ")."
    return fig, Caption("; ".join(plot.see) + "." if plot.see else "", text)


def _a10(d: PaperData):
    source = "method1"
    fig, grid, top = _two_column(12.0, 12.4, 3)
    refs: set[str] = set()
    others: set[str] = set()
    see = []
    for i in range(2):
        for b, (q, title) in enumerate((("Jred", "reduced moment of inertia J*"), ("omega", "dynamic speed ωᴰ"),
                                        ("eps", "dynamic acceleration εᴰ"))):
            sym, unit, kinematic = QUANTITY_TEXT[q]
            plot = gather_method(d, f"{q}{i + 1}", source, sym=sym, unit=unit, kinematic=kinematic)
            draw_method(grid[b][i], plot, d, title=f"Element {i + 1}: {title}", unit=unit, kin_diff=False)
            refs |= set(plot.refs[:1])
            others |= set(plot.refs[1:])
            see += [f"{n} {gap_words(g, unit)}" for n, g in plot.gaps]
    tidy(grid)
    style_key(fig, [("Method 1 on eq. 17's samples", paper_style(0)), ("the exact answer (exact samples)", exact_style(0)),
                    ("the exact answer fed eq. 17's samples", same_style(0)),
                    ("the kinematic input (eq. 17)", KINEMATIC)], top=top, ncol=4)
    fig.suptitle(f"Figure A10 - Method 1 ({d.variant(source)}): reduced inertias, ωᴰ and εᴰ", fontsize=10)
    text = (f"Method 1 ('classical improved', Appendix A step 7) in the Appendix reading '{d.variant(source)}', for "
            "element 1 (left, reduced to the joint A) and element 2 (right, reduced to B). Top: the reduced moment "
            "of inertia of the whole arm J* (kg·m²); middle: the dynamic speed ωᴰ (rad/s); bottom: the dynamic "
            "acceleration εᴰ (rad/s²), absolute coordinates. Solid: the method on eq. 17's samples; dashed: its "
            f"exact answer {_refs_phrase(sorted(refs))} "
            "fed the exact derivatives of the path, dotted: the same fed eq. 17's samples; grey: the kinematic "
            "(planned) speed or acceleration of eq. 17. Below each: method − reference. "
            + (f"The other references ({_refs_phrase(sorted(others))}) are drawn in Figures 3-8. " if others else "")
            + "Spikes of a few samples are kept off scale and listed (J* = 2T/ω² grows without bound where ω crosses "
            "zero).")
    return fig, Caption("Method 1 against its exact answer, largest |method − answer|: " + "; ".join(see) + ".", text)


def _point_dynamic(d: PaperData, point: str, name: str):
    """A11-A13: velocities/accelerations of a point with Method 1's ωᴰ, εᴰ (left) and eq. 17's (right)."""

    source = "method1"
    variant = d.variant(source)
    fd, ex = d.samples(OWN), d.samples(EXACT)
    w = [d.method(f"omega{i}", source, variant) for i in (1, 2)]
    e = [d.method(f"eps{i}", source, variant) for i in (1, 2)]
    omega_d = np.stack([s.values for s in w], 1)
    eps_d = np.stack([s.values for s in e], 1)
    defined_w = w[0].defined & w[1].defined
    defined_e = defined_w & e[0].defined & e[1].defined
    kin_d = point_kinematics(d.p, fd.phi, omega_d, eps_d)
    kin_f, kin_e = d.kin[OWN], d.kin[EXACT]
    ex_def = d.a_defined(EXACT)
    points = ("S1", "S2") if point == "S" else (point,)
    fig, grid, top = _two_column(11.0, 9.4, 2, key_rows=2)
    undefined: set[int] = set()
    gaps: dict[str, list[str]] = defaultdict(list)
    for b, (prefix, unit, what, mdef, edef) in enumerate((("v", "m/s", "velocity", defined_w, None),
                                                          ("a", "m/s²", "acceleration", defined_e, ex_def))):
        for c, (label, kin, kdef) in enumerate(((f"dynamic (Method 1, {variant})", kin_d, mdef),
                                                ("kinematic (eq. 17)", kin_f, None))):
            block = grid[b][c]
            pairs = []
            for pt_i, pt in enumerate(points):
                comps = [(f"|{prefix}_{pt}|", magnitude)] if point == "S" else list(COMPONENTS)
                for ci, (lab, fn) in enumerate(comps):
                    i = pt_i if point == "S" else ci
                    pairs.append((Curve(f"{lab} {'dynamic' if c == 0 else 'paper'}", fd.k, fn(kin[prefix + pt]), kdef,
                                        paper_style(i)),
                                  Curve(f"{lab} exact", ex.k, fn(kin_e[prefix + pt]), edef, exact_style(i))))
            tops = compare_panel(block.ax, block.axd, pairs)
            undefined |= set(undefined_k(tops))
            finish(block.ax, block.axd, title=f"{what.capitalize()} of {' and '.join(points)}: {label}", ylabel=unit,
                   dlabel=f"minus exact ({unit})", marks=d.marks, undefined=undefined_k(tops))
            gaps[("dynamic" if c == 0 else "kinematic")].append(
                f"{what} {pair_gaps(pairs, unit)}")
    what_pt = "the centres of mass S1 and S2" if point == "S" else f"the point {point}"
    names = ("|·| S1", "|·| S2") if point == "S" else ("x", "y")
    tidy(grid)
    style_key(fig, _paper_exact_key(names, paper="computed (left: Method 1's ωᴰ, εᴰ; right: eq. 17's)"),
              top=top, ncol=2)
    fig.suptitle(f"Figure {name} - {what_pt}: dynamic (Method 1) and kinematic", fontsize=10)
    comps_text = ("magnitudes for S1 (red) and S2 (blue)" if point == "S" else "x (red) and y (blue) components")
    see = (f"With Method 1's ωᴰ, εᴰ {what_pt} {'move' if point == 'S' else 'moves'} off the planned motion by up to: "
           + "; ".join(gaps["dynamic"])
           + f" (with eq. 17's: " + "; ".join(gaps["kinematic"]) + ").")
    text = (f"Velocity (top, m/s) and acceleration (bottom, m/s²) of {what_pt}, {comps_text}, world axes. Left: "
            f"'dynamic', the rigid-body formulas of Appendix A step 7 with Method 1's ωᴰ, εᴰ ('{variant}') at the "
            "planned angles; right: 'kinematic', the same with eq. 17's ω, ε. Dashed (darker) on both sides: the "
            "exact velocities and accelerations of the planned motion (exact derivatives of the path), what the "
            "drives are commanded to do. Below: minus exact.")
    return fig, Caption(see, text)


def _a14(d: PaperData):
    fig, grid, top = _two_column(11.0, 9.4, 2, key_rows=2)
    refs: set[str] = set()
    others = ["method1"] if "method1" in d.variants else []
    see = []
    for i in range(2):
        q = f"omega{i + 1}"
        plot = gather_method(d, q, "method2", sym="ω", unit="rad/s", kinematic="ω", kin_diff=True)
        draw_method(grid[0][i], plot, d, title=f"Element {i + 1}: ωᵈ (Method 2) and the kinematic speed",
                    unit="rad/s", kin_diff=True)
        refs |= set(plot.refs)
        see += plot.see[:1]
        plot = gather_method(d, q, "method2", sym="ω", unit="rad/s", kinematic="ω", others=others)
        draw_method(grid[1][i], plot, d, title=f"Element {i + 1}: ωᵈ (Method 2), ωᴰ (Method 1), kinematic",
                    unit="rad/s", kin_diff=False)
        refs |= set(plot.refs)
    tidy(grid)
    style_key(fig, [("Method 2 (eq. 17's samples)", paper_style(0)), ("Method 1 (bottom)", paper_style(1)),
                    ("exact answer of Method 2 (top)", exact_style(0)), ("exact answer fed eq. 17's samples (top)",
                                                                       same_style(0)),
                    ("the kinematic speed (eq. 17)", KINEMATIC)], top=top, ncol=3)
    fig.suptitle(f"Figure A14 - Method 2 ({d.variant('method2')}) compared", fontsize=10)
    text = (f"Method 2 ('finite differences', eq. 5, reading '{d.variant('method2')}') for element 1 (left) and "
            "element 2 (right), absolute speeds in rad/s. Top: ωᵈ, its exact answer fed the exact derivatives of the "
            "path (dashed) and eq. 17's samples (dotted), and the kinematic speed of eq. 17 (grey); below it, each "
            "minus the kinematic speed. Bottom: the speeds the paper compares, ωᵈ, Method 1's ωᴰ"
            + (f" ('{d.variant('method1')}')" if "method1" in d.variants else " (not in this study)")
            + " and the kinematic one; below it, each method minus its own exact answer. The other references "
            f"({_refs_phrase(sorted(refs))}) are drawn in Figures 9-14.")
    return fig, Caption("; ".join(see) + "." if see else "", text)


# --- Figure 15: the 6R2T arm -----------------------------------------------------------------

def _right_legend(ax) -> None:
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=7, frameon=False)


def _fig15(d: PaperData):
    import pinocchio as pin


    label = d.study.robot.model_label if d.study.robot.model_label in PAPER_ROBOTS["paper-6r2t"] else "literal"
    path = URDF_DIR / PAPER_ROBOTS["paper-6r2t"][label]
    if not path.is_file():
        raise SkipFigure(f"the 6R2T model {path.name} is not shipped")
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    s = d.samples(OWN)
    need = ("D", "F", "rod3_tip", "rod4_tip", "C", "link2")
    for f in need:
        if not model.existFrame(f):
            raise SkipFigure(f"the 6R2T model has no frame {f!r}")
    jid = {n: model.getJointId(n) for n in ("joint_A", "joint_B", "joint_G", "joint_L3", "joint_E", "joint_L4")}
    if any(j >= model.njoints for j in jid.values()):
        raise SkipFigure("the 6R2T model lacks one of the joints A, B, G, L3, E, L4")
    g = model.jointPlacements[jid["joint_G"]].translation[:2]
    fid = {f: model.getFrameId(f) for f in need}
    n = s.n
    pts = {name: np.zeros((n, 2)) for name in ("A", "B", "C", "D", "E", "F", "G", "tip3", "tip4")}
    lengths = np.zeros((n, 2))
    residual = np.zeros((n, 2))
    for i in range(n):
        phi1, phi2 = s.phi[i][:2]
        q = pin.neutral(model)

        def setq(name: str, value: float) -> None:
            q[model.joints[jid[name]].idx_q] = value

        setq("joint_A", phi1)
        setq("joint_B", phi2 - phi1)
        pin.framesForwardKinematics(model, data, q)
        dpt = data.oMf[fid["D"]].translation[:2].copy()
        fpt = data.oMf[fid["F"]].translation[:2].copy()
        # E: the placement of joint_E on link 1
        e_pt = (data.oMi[jid["joint_A"]] * model.jointPlacements[jid["joint_E"]]).translation[:2].copy()
        setq("joint_G", np.arctan2(dpt[1] - g[1], dpt[0] - g[0]))
        setq("joint_L3", float(np.hypot(*(dpt - g))))
        setq("joint_E", np.arctan2(fpt[1] - e_pt[1], fpt[0] - e_pt[0]) - phi1)
        setq("joint_L4", float(np.hypot(*(fpt - e_pt))))
        pin.framesForwardKinematics(model, data, q)
        pts["A"][i] = data.oMi[jid["joint_A"]].translation[:2]
        pts["B"][i] = data.oMi[jid["joint_B"]].translation[:2]
        pts["C"][i] = data.oMf[fid["C"]].translation[:2]
        pts["D"][i], pts["F"][i], pts["E"][i], pts["G"][i] = dpt, fpt, e_pt, g
        pts["tip3"][i] = data.oMf[fid["rod3_tip"]].translation[:2]
        pts["tip4"][i] = data.oMf[fid["rod4_tip"]].translation[:2]
        lengths[i] = q[model.joints[jid["joint_L3"]].idx_q], q[model.joints[jid["joint_L4"]].idx_q]
        residual[i] = np.hypot(*(pts["tip3"][i] - dpt)), np.hypot(*(pts["tip4"][i] - fpt))
    fig = new_figure(12.6, 6.8)
    gs = fig.add_gridspec(3, 2, width_ratios=[1.5, 1.0], height_ratios=[1.0, 1.0, 1.0], hspace=0.5, wspace=0.2,
                          left=0.05, right=0.86, top=0.9, bottom=0.2)
    ax = fig.add_subplot(gs[:, 0])
    axl = fig.add_subplot(gs[0, 1])
    axm = fig.add_subplot(gs[1, 1])
    axr = fig.add_subplot(gs[2, 1])
    corner = d.marks[0]["k"] if d.marks else n // 2
    ax.plot(s.case["xc"], s.case["yc"], color="#999999", linestyle="--", linewidth=0.9, label="path of C")
    for k, alpha in ((0, 0.3), (corner, 1.0), (n - 1, 0.3)):
        P = {key: v[k] for key, v in pts.items()}
        ax.plot(*zip(P["A"], P["B"]), color=PAPER_COLOURS[0], linewidth=5, alpha=alpha, solid_capstyle="round",
                label="link 1 (AB = 6 m)" if k == corner else None)
        ax.plot(*zip(P["B"], P["C"]), color=PAPER_COLOURS[1], linewidth=4, alpha=alpha, solid_capstyle="round",
                label="link 2 (BC = 5 m)" if k == corner else None)
        for (p0, p1, lab, col) in ((P["G"], P["D"], "actuator 3 (G to D)", "#009E73"),
                                   (P["E"], P["F"], "actuator 4 (E to F)", "#CC79A7")):
            u = (p1 - p0) / max(np.hypot(*(p1 - p0)), 1e-12)
            ax.plot(*zip(p0, p0 + 1.2 * u), color=col, linewidth=7, alpha=0.55 * alpha, solid_capstyle="butt")
            ax.plot(*zip(p0, p1), color=col, linewidth=2.2, alpha=alpha, label=lab if k == corner else None)
        if k == corner:
            for key, off in (("A", (-12, -10)), ("B", (4, 6)), ("C", (5, -2)), ("D", (-4, 7)), ("E", (4, -12)),
                             ("F", (4, 6)), ("G", (4, -12))):
                ax.plot(*P[key], marker="o", color="#222222", markersize=3.5)
                ax.annotate(key, P[key], textcoords="offset points", xytext=off, fontsize=8, weight="bold")
        ax.annotate(f"k = {k}", P["C"], textcoords="offset points", xytext=(6, -12), fontsize=7, color="#666666")
    ax.axhline(0.0, color="#555555", linewidth=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("6R2T arm at k = 0, corner and end (reconstructed geometry)", loc="left")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=7, frameon=False)
    lim = {}
    for j, jn in enumerate(("joint_L3", "joint_L4")):
        axl.plot(s.k, lengths[:, j], color=("#009E73", "#CC79A7")[j], label=f"L{3 + j} = |{'GD' if j == 0 else 'EF'}|")
        jj = jid[jn]
        lo, hi = model.lowerPositionLimit[model.joints[jj].idx_q], model.upperPositionLimit[model.joints[jj].idx_q]
        lim[jn] = (lo, hi)
        for v in (lo, hi):
            axl.axhline(v, color=("#009E73", "#CC79A7")[j], linestyle=":", linewidth=0.8)
    axl.set_ylabel("length (m)")
    axl.set_title("Actuator lengths along the path (dotted: URDF travel)", loc="left")
    _right_legend(axl)
    draw_marks(axl, d.marks)
    axl.tick_params(labelbottom=False)

    def angle(u: np.ndarray, w: np.ndarray) -> np.ndarray:  # unsigned angle between two directions, degrees
        return np.degrees(np.arccos(np.clip(np.sum(u * w, 1) / (np.hypot(*u.T) * np.hypot(*w.T)), -1.0, 1.0)))

    mu = np.stack([angle(pts["D"] - pts["G"], pts["B"] - pts["A"]), angle(pts["F"] - pts["E"], pts["C"] - pts["B"])], 1)
    for j in range(2):
        axm.plot(s.k, mu[:, j], color=("#009E73", "#CC79A7")[j],
                 label=f"actuator {3 + j} against link {1 + j}")
    axm.set_ylabel("degrees")
    axm.set_title("Transmission angles (0 or 180 deg: a dead point)", loc="left")
    _right_legend(axm)
    draw_marks(axm, d.marks)
    axm.tick_params(labelbottom=False)
    for j in range(2):
        axr.plot(s.k, residual[:, j], color=("#009E73", "#CC79A7")[j], label=f"|rod {3 + j} tip - {'D' if j == 0 else 'F'}|")
    for a in (axm, axr):
        a.set_xlim(axl.get_xlim())
    axr.set_ylabel("closure gap (m)")
    axr.set_xlabel("sample k")
    axr.set_title("Loop-closure check by Pinocchio's forward kinematics", loc="left")
    _right_legend(axr)
    draw_marks(axr, d.marks)
    fig.suptitle("Figure 15 - the 6R2T arm (reconstructed: the paper's Figure 15 is not in its text)", fontsize=10)
    see = (f"The reconstructed 6R2T arm closes its loops (rod tips within {residual.max():.2g} m of their pins), "
           f"keeps its actuators inside their travel (L3 {lengths[:, 0].min():.3g}..{lengths[:, 0].max():.3g} m, "
           f"L4 {lengths[:, 1].min():.3g}..{lengths[:, 1].max():.3g} m) and away from dead points (transmission "
           f"angles {mu.min():.3g} to {mu.max():.3g} deg) along the whole path.")
    caption = ("RECONSTRUCTED, not read from the paper: the paper's Figure 15 is not in its text, so this is the "
               "project's geometry (docs/paper-6r2t.md, shipped as "
               f"urdf/{path.name} with its closure file): the 2R arm (A = (0, 0), AB = 6 m, BC = 5 m) driven by "
               "actuator 3 from G = (2, 0) on the ground to D on link 1 (AD = 3 m) and actuator 4 from E on link 1 "
               "(AE = 4 m) to F on link 2 (BF = 1.5 m); thick: cylinders (drawn 1.2 m long), thin: rods. The arm is "
               "drawn at k = 0, at the corner and at the end of the paper's path (x-y plane, m). Right: the actuator "
               f"lengths L3, L4 (m) along the path with the URDF's travel limits (dotted); L3 in "
               f"{lengths[:, 0].min():.3g}..{lengths[:, 0].max():.3g} m, L4 in {lengths[:, 1].min():.3g}.."
               f"{lengths[:, 1].max():.3g} m; the transmission angles between each actuator and the link it drives "
               f"(deg; {mu.min():.3g} to {mu.max():.3g}, away from the dead points 0 and 180); and the gap between each "
               "rod tip and its pin after Pinocchio's forward "
               f"kinematics of the tree (max {residual.max():.2g} m: the closures hold).")
    return fig, Caption(see, caption)


def _fig16_19(d: PaperData, i: int):
    """Figures 16-19: Method 1 on the 6R2T arm (four elements), element i."""
    source = "method1-4"
    if source not in d.variants:
        raise SkipFigure("a figure of the 6R2T arm: it is drawn in that arm's report (`dynval paper --robot 6r2t`), "
                         f"this study is of '{d.study.robot.name}'")
    element = ("link 1 (about A)", "link 2 (about B)", "actuator 3 (about G)", "actuator 4 (about E)")[i - 1]
    others = tuple(o for o in ("method1-6",) if o in d.variants)
    return _single_method(d, f"fig{15 + i}", source, f"omega{i}", others=others,
                          title=f"element {i}, {element}: dynamic speed ω{i}ᴰ vs kinematic (6R2T)",
                          caption=f"Method 1 on the 6R2T arm with four elements (eqs. 6-14; each actuator one body of "
                                  f"variable length), element {i}, {element}: the dynamic speed ωᴰ ('{{variant}}', "
                                  "absolute, rad/s) against the kinematic input speed of the paper's path (grey, eq. 17)"
                                  + (", the same method with the six real bodies ({others})" if others else "")
                                  + " and the references {refs} fed the exact derivatives of the path. Below: method "
                                  "− reference. The geometry is this project's reconstruction (Figure 15).")


# --- the job list ------------------------------------------------------------------------------

def _m1_caption(what: str) -> str:
    return ("Method 1 ('classical improved', eq. 1 / Appendix A step 7), reading '{variant}': " + what +
            " Solid: the method on the paper's eq. 17 samples; dashed: its exact answer, fed the exact derivatives of "
            "the path; dotted: the same answer fed eq. 17's samples (the gap between solid and dotted is the formula's "
            "alone); grey: the kinematic (planned) speed of eq. 17. References compared: {refs}. Below: the "
            "differences.")


def _m2_caption(what: str) -> str:
    return ("Method 2 ('finite differences', eq. 5), reading '{variant}': " + what +
            " Solid: the method on the paper's eq. 17 samples; dashed: its exact answer, fed the exact derivatives of "
            "the path; dotted: the same answer fed eq. 17's samples; grey: the kinematic speed of eq. 17. References "
            "compared: {refs}. Below: the differences.")


def _definitions() -> list[tuple[str, str, Callable[[PaperData], tuple[Any, str]]]]:
    defs: list[tuple[str, str, Callable[[PaperData], tuple[Any, str]]]] = [
        ("A1", "path of the end effector C", _a1),
        ("A2", "coordinates of the joint B", _a2),
        ("A3", "angles φ1, φ2 (degrees)", _a3),
        ("A4", "angular speeds ω1, ω2", lambda d: _speed_figure(d, "omega", "A4")),
        ("A5", "angular accelerations ε1, ε2", lambda d: _speed_figure(d, "eps", "A5")),
        ("A6", "velocity and acceleration of B", lambda d: _point_figure(d, "B", "A6")),
        ("A7", "velocity and acceleration of C", lambda d: _point_figure(d, "C", "A7")),
        ("A8", "speeds and accelerations of S1, S2", _a8),
        ("A9", "joint forces, inertia forces, motor and inertia moments", _a9),
        ("A10", "Method 1: reduced inertias, ωᴰ, εᴰ", _a10),
        ("A11", "point B with Method 1's ωᴰ, εᴰ", lambda d: _point_dynamic(d, "B", "A11")),
        ("A12", "point C with Method 1's ωᴰ, εᴰ", lambda d: _point_dynamic(d, "C", "A12")),
        ("A13", "S1, S2 with Method 1's ωᴰ, εᴰ", lambda d: _point_dynamic(d, "S", "A13")),
        ("A14", "Method 2's ωᵈ compared with the kinematic speed and Method 1's ωᴰ", _a14),
    ]
    for i in (1, 2):
        defs.append((f"fig0{2 + i}", f"reduced moment of inertia J* to element {i} (Method 1)",
                     lambda d, i=i: _single_method(
                         d, f"fig0{2 + i}", "method1", f"Jred{i}",
                         title=f"reduced inertia J* to element {i} ({'A' if i == 1 else 'B'})",
                         caption=_m1_caption(f"the moment of inertia of the whole arm reduced to element {i} at the "
                                             f"joint {'A' if i == 1 else 'B'} (kg·m²) against the sample k."))))
    for i in (1, 2):
        defs.append((f"fig0{4 + i}", f"dynamic angular speed ω{i}ᴰ (Method 1)",
                     lambda d, i=i: _single_method(
                         d, f"fig0{4 + i}", "method1", f"omega{i}", title=f"dynamic angular speed ω{i}ᴰ",
                         caption=_m1_caption(f"the dynamic angular speed of element {i} (rad/s, absolute)."))))
    for i in (1, 2):
        defs.append((f"fig0{6 + i}", f"kinematic vs Method 1's dynamic speed of element {i}",
                     lambda d, i=i: _single_method(
                         d, f"fig0{6 + i}", "method1", f"omega{i}", kin_diff=True, small_in=f"Figure {4 + i}",
                         title=f"kinematic speed ω{i} and dynamic speed ω{i}ᴰ",
                         caption=_m1_caption(f"the kinematic speed ω{i} and the dynamic speed ω{i}ᴰ of element {i} "
                                             "(rad/s); below, each minus the kinematic speed: the paper's "
                                             "difference and the references' one."))))
    for n, i, kd in ((9, 1, False), (10, 1, True), (11, 2, False), (12, 2, True)):
        what = (f"the dynamic angular speed ω{i}ᵈ of element {i} (rad/s, absolute)." if not kd else
                f"the dynamic speed ω{i}ᵈ against the kinematic speed ω{i} of element {i} (rad/s); below, each minus "
                "the kinematic speed.")
        defs.append((f"fig{n:02d}", f"Method 2's ω{i}ᵈ" + (" minus the kinematic speed" if kd else ""),
                     lambda d, n=n, i=i, kd=kd, what=what: _single_method(
                         d, f"fig{n:02d}", "method2", f"omega{i}", kin_diff=kd,
                         small_in=f"Figure {n - 1}" if kd else "",
                         title=f"dynamic speed ω{i}ᵈ (Method 2)" + (" vs kinematic ω" + str(i) if kd else ""),
                         caption=_m2_caption(what))))
    for n, i in ((13, 1), (14, 2)):
        defs.append((f"fig{n}", f"ω{i}ᵈ (Method 2) compared with ω{i}ᴰ (Method 1)",
                     lambda d, n=n, i=i: _single_method(
                         d, f"fig{n}", "method2", f"omega{i}", others=("method1",) if "method1" in d.variants else (),
                         small_in=f"Figures {7 + 2 * i} and {4 + i}",
                         title=f"ω{i}ᵈ (Method 2) and ω{i}ᴰ (Method 1)",
                         caption=("Element " + str(i) + ": Method 2's ωᵈ ('{variant}') and Method 1's ωᴰ ({others}) "
                                  "with the kinematic speed (grey), rad/s, the speeds the paper compares. Below: each "
                                  "method minus its own exact answer (its premise, fed the exact derivatives of the "
                                  "path). References compared: {refs}."))))
    defs.append(("fig15", "the 6R2T arm (reconstructed geometry)", _fig15))
    for i in (1, 2, 3, 4):
        defs.append((f"fig{15 + i}", f"6R2T: dynamic speed of element {i} vs kinematic",
                     lambda d, i=i: _fig16_19(d, i)))
    return defs


#: Figures drawn with ``--figures all`` only, and why (each panel of theirs is in another figure).
ALL_ONLY = {"A14": "its panels are Figures 10 and 12 (top) and 13 and 14 (bottom)"}


def figure_jobs(study) -> list[FigureJob]:
    """The paper's figures as jobs, in the paper's order (A1-A14, then 3-19; on the 6R2T arm 15-19 only)."""
    try:
        data = PaperData(study)
    except Exception as exc:  # not a paper arm: every figure says why
        reason = f"not the paper's 2R arm ({' '.join(str(exc).split())})"
        return [FigureJob(name, "paper", title, _skipper(reason)) for name, title, _ in _definitions()]
    jobs = []
    for name, title, fn in _definitions():
        if data.p is None and name not in SIXR2T_FIGURES:
            continue  # the 6R2T arm: its own figures only (the 2R arm's are in its report)
        jobs.append(FigureJob(name, "paper", f"Figure {_label(name)}: {title}", _binder(fn, data),
                              all_only=ALL_ONLY.get(name, "")))
    return jobs


#: The figures of section 4 (the 6R2T arm); the others need the 2R arm's study.
SIXR2T_FIGURES = ("fig15", "fig16", "fig17", "fig18", "fig19")


def _label(name: str) -> str:
    return name[3:].lstrip("0") if name.startswith("fig") else name


def _binder(fn, data):
    def make():
        return fn(data)

    return make


def _skipper(reason: str):
    def make(*_args):
        raise SkipFigure(reason)

    return make
