"""Figures a person can read at a glance, checked on the drawn figures (issue 20's rules, not the drawing code):

* at most four data curves in a panel (the value, the exact answer it should equal, what explains the gap);
* every data curve of a panel its own colour and line style;
* no legend over any panel's data (legends stand outside every axes);
* a caption whose first sentence says what to see, with a number.
"""

from __future__ import annotations

import re

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba

from dynval.paper.study import paper_study
from dynval.report import figures as F

#: The paper's figures that had 5-8 curves per panel, legends over the data or two curves in the same style, the
#: composites, and two error plots (--figures all) of 12 readings and of 4 readings on two samplings.
NAMES = ("A4", "A6", "A9", "A10", "A13", "fig05", "fig07", "fig13", "fig15", "engines-forces", "simulations",
         "error-omega1-method1", "error-M1-kinetostatics")


@pytest.fixture(scope="module")
def drawn():
    study = paper_study()
    jobs = {j.name: j for j in F.figure_jobs(study, which="all")}
    out = {}
    with F.figure_style():
        for name in NAMES:
            fig, caption = jobs[name].make()
            F.thin_ticks(fig)
            canvas = FigureCanvasAgg(fig)
            canvas.draw()  # legends and texts placed
            out[name] = (fig, caption, canvas.get_renderer())
    return out


def _data_lines(ax):
    """Curves over k: lines with more than two points and a visible line (marks, zero and tolerance lines have
    two points; the undefined markers no line)."""
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2 and ln.get_linestyle() not in ("None", "", " ")]


@pytest.mark.parametrize("name", NAMES)
def test_at_most_four_curves_each_its_own_style(drawn, name):
    fig, _, _ = drawn[name]
    panels = 0
    for ax in fig.axes:
        lines = _data_lines(ax)
        if not lines:
            continue
        panels += 1
        assert len(lines) <= 4, (name, ax.get_title(loc="left"), [ln.get_label() for ln in lines])
        styles = [(tuple(round(c, 3) for c in to_rgba(ln.get_color(), ln.get_alpha())), str(ln.get_linestyle()),
                   round(ln.get_linewidth(), 2)) for ln in lines]
        assert len(set(styles)) == len(styles), (name, ax.get_title(loc="left"), styles)
    assert panels >= 1


@pytest.mark.parametrize("name", NAMES)
def test_no_legend_over_a_panel(drawn, name):
    fig, _, renderer = drawn[name]
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    panels = [ax.get_window_extent(renderer) for ax in fig.axes if ax.axison]
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for p in panels:
            overlap_w = min(box.x1, p.x1) - max(box.x0, p.x0)
            overlap_h = min(box.y1, p.y1) - max(box.y0, p.y0)
            assert overlap_w <= 1.0 or overlap_h <= 1.0, (name, [t.get_text() for t in legend.get_texts()][:3])


@pytest.mark.parametrize("name", NAMES)
def test_caption_says_what_to_see_with_its_numbers(drawn, name):
    _, caption, _ = drawn[name]
    assert isinstance(caption, F.Caption)
    assert caption.see and caption.see.endswith(".") and re.search(r"\d", caption.see), caption.see
    assert caption.text and caption.see not in caption.text
