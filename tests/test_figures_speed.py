"""The fast figure path draws exactly what matplotlib draws.

Three shortcuts make the report's figures fast (dynval.report.figures): one Figure per layout reused
for the next figure of that layout, one Agg renderer per pixel size (font metrics kept), and
figures drawn in lanes of forked processes. Each test compares with the plain way, done independently
here: a new Figure per figure, matplotlib's own ``savefig``, one process.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import pytest

from dynval.paper.study import paper_study
from dynval.report import figures as F

#: Figures whose layouts repeat, chosen so that a reused Figure changes state in between: fig04 (log y
#: axis) and fig05 (linear) share a layout; error-T-plan uses all four panels of the layout where
#: error-M1-kinetostatics turns the fourth off; error-RAx-method2 (log) and error-RAy-method2 (linear)
#: share a one-panel layout; A1 has a layout of its own (equal aspect), A4 and A9 others.
NAMES = ("A1", "A4", "fig04", "fig05", "A9", "error-T-plan", "error-M1-kinetostatics", "error-RAx-method2",
         "error-RAy-method2", "error-yC-plan")


@pytest.fixture(scope="module")
def jobs():
    study = paper_study()
    by_name = {j.name: j for j in F.figure_jobs(study, which="all")}
    missing = [n for n in NAMES if n not in by_name]
    assert not missing, missing
    return [by_name[n] for n in NAMES]


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def _fresh_bytes(job, tmp: Path) -> bytes:
    """A new Figure (no reuse: outside reusing_figures), saved by save_png."""
    with F.figure_style():
        fig, _ = job.make()
        F.save_png(fig, tmp / "fresh.png")
    return (tmp / "fresh.png").read_bytes()


def test_reused_layouts_give_the_same_bytes_as_new_figures(jobs, tmp_path):
    fresh = {j.name: _fresh_bytes(j, tmp_path) for j in jobs}
    # twice through, in an order where each layout comes back after others were drawn on it
    order = list(jobs) + list(reversed(jobs))
    with F.figure_style(), F.reusing_figures():
        reused_figs = set()
        for job in order:
            fig, _ = job.make()
            reused_figs.add(id(fig))
            F.save_png(fig, tmp_path / "reused.png")
            assert (tmp_path / "reused.png").read_bytes() == fresh[job.name], job.name
    assert len(reused_figs) < len(jobs)  # layouts were in fact reused


def test_shared_renderers_give_matplotlibs_own_pixels(jobs, tmp_path):
    # matplotlib's savefig (its FigureCanvasAgg and RendererAgg, no dynval cache) against save_png,
    # drawing text over several figures so that the shared renderer and its caches are reused
    with F.figure_style():
        for job in jobs[:6]:
            fig, _ = job.make()
            F.thin_ticks(fig)
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=F.DPI)
            own = _pixels(buf.getvalue())
            F.save_png(fig, tmp_path / "fast.png")
            fast = _pixels((tmp_path / "fast.png").read_bytes())
            assert fast.shape == own.shape, job.name
            assert np.array_equal(fast, own), f"{job.name}: {(fast != own).any(-1).sum()} pixels differ"


def test_fast_path_gives_matplotlibs_pixels_on_figures_of_their_own(jobs, tmp_path):
    # each side on a Figure of its own (the labels without text are not placed on the fast side: a first
    # draw by savefig must not place them for it)
    with F.figure_style():
        for job in jobs:
            fig, _ = job.make()
            F.thin_ticks(fig)
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=F.DPI)
            own = _pixels(buf.getvalue())
            fig, _ = job.make()
            F.save_png(fig, tmp_path / "fast.png")
            fast = _pixels((tmp_path / "fast.png").read_bytes())
            assert fast.shape == own.shape, job.name
            assert np.array_equal(fast, own), f"{job.name}: {(fast != own).any(-1).sum()} pixels differ"


def test_png_is_opaque_rgb_with_resolution_and_no_text_chunks(jobs, tmp_path):
    from PIL import Image

    with F.figure_style():
        fig, _ = jobs[1].make()
        w, h = F.save_png(fig, tmp_path / "a.png")
    data = (tmp_path / "a.png").read_bytes()
    image = Image.open(io.BytesIO(data))
    assert image.mode == "RGB" and image.size == (w, h)
    assert (w, h) == (round(fig.get_figwidth() * F.DPI), round(fig.get_figheight() * F.DPI))
    chunks, pos = [], 8
    while pos < len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        chunks.append(data[pos + 4:pos + 8])
        pos += 12 + length
    assert b"pHYs" in chunks
    assert not {b"tEXt", b"iTXt", b"zTXt", b"tIME"} & set(chunks)


def _render(jobs, folder: Path, workers: int):
    results = F.render(jobs, folder, workers=workers)
    return results, {p.name: p.read_bytes() for p in sorted(folder.glob("*.png"))}


def test_lanes_of_processes_give_the_serial_results(jobs, tmp_path):
    def skip():
        raise F.SkipFigure("not in this study")

    def broken():
        raise ValueError("a bug")

    extra = [F.FigureJob("skipped", "paper", "skipped", skip), F.FigureJob("broken", "paper", "broken", broken)]
    mixed = list(jobs[:5]) + extra + list(jobs[5:])
    serial, files_serial = _render(mixed, tmp_path / "one", 1)
    seen = []
    parallel = F.render(mixed, tmp_path / "two", workers=3, progress=lambda name, done, total: seen.append(
        (name, done, total)))
    files_parallel = {p.name: p.read_bytes() for p in sorted((tmp_path / "two").glob("*.png"))}
    assert parallel == serial  # same results, in job order
    assert files_parallel == files_serial and len(files_serial) == len(jobs)
    assert sorted(n for n, _, _ in seen) == sorted(j.name for j in mixed)
    assert [d for _, d, _ in seen] == list(range(1, len(mixed) + 1))
    kinds = {r.name: type(r).__name__ for r in serial}
    assert kinds["skipped"] == kinds["broken"] == "SkippedFigure"
    assert next(r for r in serial if r.name == "broken").reason.startswith(F.FAILED)


def test_an_error_outside_a_figure_reaches_the_caller(jobs, tmp_path):
    def not_a_figure():
        return object(), "caption"  # save_png fails on it: an error of dynval's, not of one figure

    bad = list(jobs[:3]) + [F.FigureJob("bad", "paper", "bad", not_a_figure)] + list(jobs[3:5])
    for workers in (1, 2):
        with pytest.raises(AttributeError):
            F.render(bad, tmp_path / f"w{workers}", workers=workers)


def test_a_drawing_process_that_dies_is_an_error_not_a_hang(jobs, tmp_path):
    def die():
        os._exit(3)

    bad = list(jobs[:2]) + [F.FigureJob("dies", "paper", "dies", die)] + list(jobs[2:4])
    with pytest.raises(RuntimeError, match="exit code 3"):
        F.render(bad, tmp_path / "dead", workers=2)


def test_a_reused_layout_gets_its_tick_labels_back(tmp_path):
    """A figure that hides an Axes' tick labels (a panel with another below it) must not hide them in the next
    figure drawn on the same layout: same bytes as on a new Figure."""
    def job(hidden: int):
        def make():
            fig, axes = F.layout_figure(("test-grid",), 6.0, 4.0, lambda f: np.asarray(f.subplots(2, 2)).ravel())
            for n, ax in enumerate(axes):
                ax.plot(np.arange(10), np.arange(10) * (n + 1))
                if n == hidden:
                    ax.tick_params(labelbottom=False, labelleft=False)
            return fig, "caption"
        return make

    first, second = job(0), job(3)
    with F.figure_style():
        fig, _ = second()
        F.save_png(fig, tmp_path / "fresh.png")
        with F.reusing_figures():
            fig1, _ = first()
            F.save_png(fig1, tmp_path / "first.png")
            fig2, _ = second()
            assert fig2 is fig1  # the layout was reused
            F.save_png(fig2, tmp_path / "reused.png")
    assert (tmp_path / "reused.png").read_bytes() == (tmp_path / "fresh.png").read_bytes()


# --- drawing processes started before the study (Drawing) -----------------------------------------

#: The figure set of the Drawing tests' study: registered only after its drawing processes started.
EARLY_SET = "drawing-test"
#: Its paper figures (drawn with the study's one method and one reference; A2 and A4 share a layout).
EARLY_NAMES = ("A1", "A2", "A4", "A6", "A9")


def _early_jobs(study) -> list[F.FigureJob]:
    """Five paper figures of ``study`` and one skipped, one broken and, when the study's title says so, one
    that ends its drawing process."""
    from dynval.paper.figures import figure_jobs as paper_jobs

    def skip():
        raise F.SkipFigure("not in this study")

    def broken():
        raise ValueError("a bug")

    def die():
        os._exit(3)

    chosen = [j for j in paper_jobs(study) if j.name in EARLY_NAMES]
    extra = [F.FigureJob("skipped", "paper", "skipped", skip), F.FigureJob("broken", "paper", "broken", broken)]
    if study.meta.title == "dies":
        extra.append(F.FigureJob("dies", "paper", "dies", die))
    return chosen[:2] + extra + chosen[2:]


@pytest.fixture(scope="module")
def small_study():
    from dataclasses import replace

    study = paper_study(methods=("kinetostatics",), references=("rnea",))
    return replace(study, meta=replace(study.meta, figure_set=EARLY_SET))


@pytest.fixture
def early_set():
    F.FIGURE_SETS[EARLY_SET] = f"{__name__}:_early_jobs"
    yield
    del F.FIGURE_SETS[EARLY_SET]


def _pngs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("*.png"))}


def test_processes_started_before_the_study_draw_what_one_process_draws(small_study, tmp_path, request):
    drawing = F.start_drawing(workers=2)  # before the figure set is registered: the registry goes with the study
    request.getfixturevalue("early_set")
    seen = []
    with drawing:
        early = F.write_figures(small_study, tmp_path / "early", drawing=drawing,
                                progress=lambda name, done, total: seen.append((name, done, total)))
    serial = F.render(F.figure_jobs(small_study), tmp_path / "serial", workers=1)
    assert early == serial  # same results, in job order
    assert _pngs(tmp_path / "early") == _pngs(tmp_path / "serial")
    drawn = [r for r in serial if isinstance(r, F.FigureFile)]
    assert sorted(r.name for r in drawn) == sorted(EARLY_NAMES)
    assert sorted(n for n, _, _ in seen) == sorted(r.name for r in serial)
    assert [d for _, d, _ in seen] == list(range(1, len(serial) + 1))
    assert next(r for r in early if r.name == "broken").reason.startswith(F.FAILED)
    assert not drawing._proc.is_alive()


def test_a_study_that_does_not_pickle_is_drawn_by_processes_forked_then(small_study, tmp_path, early_set):
    from dataclasses import replace

    study = replace(small_study, notes={**small_study.notes, "own": lambda: "not picklable"})
    with F.start_drawing(workers=2) as drawing:
        early = F.write_figures(study, tmp_path / "early", drawing=drawing)
        assert not drawing._proc.is_alive()  # ended before the others were forked
    assert early == F.render(F.figure_jobs(small_study), tmp_path / "serial", workers=1)


def test_drawing_processes_end_when_no_study_comes(tmp_path):
    drawing = F.start_drawing(workers=2)
    drawing.close()
    assert not drawing._proc.is_alive()


def test_drawing_errors_reach_the_caller(small_study, tmp_path, early_set):
    from dataclasses import replace

    unknown = replace(small_study, meta=replace(small_study.meta, figure_set="no-such-set"))
    with F.start_drawing(workers=2) as drawing, pytest.raises(KeyError, match="no-such-set"):
        F.write_figures(unknown, tmp_path / "unknown", drawing=drawing)
    dies = replace(small_study, meta=replace(small_study.meta, title="dies"))
    with F.start_drawing(workers=2) as drawing, pytest.raises(RuntimeError, match="figure-drawing process died"):
        F.write_figures(dies, tmp_path / "dies", drawing=drawing)


def test_a_drawing_never_closed_does_not_hang_the_exit():
    """A Drawing left open (a library caller's, or one a Ctrl-C interrupted) is ended at interpreter exit."""
    import subprocess
    import sys

    code = "from dynval.report.figures import start_drawing; d = start_drawing(workers=2)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-500:]
