"""The human report: report.md / report.html with figures, checked from the page a browser renders.

The browser test renders report.html in headless Chromium (installed by .ci/run; this test installs
nothing and is skipped, saying why, where no browser exists) and reads back the DOM after the page's
load event: every <img> must have decoded (natural size > 0, equal to the PNG's own header) and the
metrics table must hold exactly one line per row of metrics.json.
"""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
import struct
import subprocess
import tempfile
import zlib
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from dynval.paper.study import paper_study
from dynval.report import write_report

METHODS = ["kinetostatics", "method1"]
REFERENCES = ["rnea", "crba"]


def _study():
    return paper_study(methods=METHODS, references=REFERENCES)


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """The same study written twice, each from a fresh computation (for the byte-identity test)."""
    base = tmp_path_factory.mktemp("pages")
    study = _study()
    a = write_report(study, base / "a", figures="all")
    b = write_report(_study(), base / "b", figures="all")
    return study, a, b


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk (read here, independently of matplotlib)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    return struct.unpack(">II", data[16:24])


def png_chunks(data: bytes) -> list[bytes]:
    out, i = [], 8
    while i < len(data):
        length, kind = struct.unpack(">I4s", data[i:i + 8])
        crc = struct.unpack(">I", data[i + 8 + length:i + 12 + length])[0]
        assert zlib.crc32(data[i + 4:i + 8 + length]) & 0xFFFFFFFF == crc
        out.append(kind)
        i += 12 + length
    return out


def key(row: dict) -> tuple[str, ...]:
    return tuple(row[f] if row[f] else "-" for f in ("quantity", "source", "variant", "reference", "sampling",
                                                      "coordinates"))


# --- the rendered page ---------------------------------------------------------------------------

def find_browser() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


class DomReader(HTMLParser):
    """Images (with their data attributes) and the metrics table's lines, from serialized DOM."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[dict[str, str]] = []
        self.body: dict[str, str] = {}
        self.links: list[str] = []
        self.metric_rows: list[list[str]] = []
        self._row: list[str] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        a = {k: v or "" for k, v in attrs}
        if tag == "img":
            self.images.append(a)
        if tag == "body":
            self.body = a
        for attr in ("src", "href"):
            if attr in a and not a[attr].startswith(("data:", "#")):
                self.links.append(a[attr])
        if tag == "tr" and "metric" in a.get("class", "").split():  # a line of the metrics tables
            self._row = []
        if self._row is not None and tag == "td":
            self._cell = []

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None and self._row is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        if tag == "tr" and self._row is not None:
            self.metric_rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def render_dom(browser: str, page: Path) -> str:
    profile = tempfile.mkdtemp(prefix="dynval-chromium-")
    try:
        proc = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                               "--disable-background-networking", "--disable-component-update", "--disable-sync",
                               "--disable-extensions", f"--user-data-dir={profile}", "--virtual-time-budget=20000",
                               "--dump-dom", page.resolve().as_uri()],
                              capture_output=True, text=True, timeout=180)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def test_rendered_page_shows_every_figure_and_one_line_per_metrics_row(reports):
    browser = find_browser()
    if browser is None:
        pytest.skip("no headless browser: install Debian's `chromium` (.ci/run does) to render report.html")
    _, out, _ = reports
    dom = DomReader()
    dom.feed(render_dom(browser, out / "report.html"))
    assert dom.body.get("data-loaded") == "yes", "the page's load event did not run"
    pngs = sorted((out / "figures").glob("*.png"))
    assert len(pngs) >= 20
    assert len(dom.images) == len(pngs)  # every figure written is on the page, inlined
    for img in dom.images:
        assert img["src"].startswith("data:image/png;base64,")
        width, height = int(img["data-natural-width"]), int(img["data-natural-height"])
        assert width > 0 and height > 0, img.get("alt")
    # the decoded sizes are the PNG files' own sizes (header read independently)
    decoded = sorted((int(i["data-natural-width"]), int(i["data-natural-height"])) for i in dom.images)
    assert decoded == sorted(png_size(p.read_bytes()) for p in pngs)
    assert dom.links == [], f"the page loads something from outside itself: {dom.links[:3]}"
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    assert len(dom.metric_rows) == len(rows)
    columns = (0, 2, 3, 4, 5, 6)  # quantity, source, variant, reference, sampling, coordinates
    assert sorted(tuple(r[c] for c in columns) for r in dom.metric_rows) == sorted(key(r) for r in rows)
    verdicts = {tuple(r[c] for c in columns): r[-1] for r in dom.metric_rows}
    for r in rows:  # the verdict is shown in words as well as by colour
        assert verdicts[key(r)].startswith(r["verdict"])


# --- files ---------------------------------------------------------------------------------------

def test_rerun_gives_byte_identical_pages_and_figures(reports):
    _, a, b = reports
    names_a = sorted(p.relative_to(a).as_posix() for p in a.rglob("*") if p.is_file())
    names_b = sorted(p.relative_to(b).as_posix() for p in b.rglob("*") if p.is_file())
    assert names_a == names_b
    for name in names_a:
        if name in ("report.md", "report.html") or name.endswith(".png"):
            assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_pngs_carry_no_software_tag_or_timestamp(reports):
    _, out, _ = reports
    for p in (out / "figures").glob("*.png"):
        data = p.read_bytes()
        chunks = png_chunks(data)
        assert b"tIME" not in chunks, p.name
        assert b"Software" not in data and b"matplotlib" not in data.lower(), p.name


def test_markdown_order_summary_metrics_figures_conventions(reports):
    _, out, _ = reports
    text = (out / "report.md").read_text()
    heads = [line for line in text.splitlines() if line.startswith("## ")]
    order = [h for h in heads if h in ("## Summary", "## Metrics", "## Figures: the engines and the simulations",
                                       "## The paper's figures, rebuilt", "## Error plots", "## Conventions",
                                       "## Settings", "## Versions", "## Command")]
    assert order == ["## Summary", "## Metrics", "## The paper's figures, rebuilt", "## Error plots",
                     "## Conventions", "## Settings", "## Versions", "## Command"]  # no engine rows in this study
    linked = re.findall(r"!\[[^\]]*\]\((figures/[^)]+\.png)\)", text)
    assert sorted(linked) == sorted(f"figures/{p.name}" for p in (out / "figures").glob("*.png"))
    for target in linked:  # each image is followed by its caption
        assert re.search(re.escape(f"]({target})") + r"\n\n\*\*Figure .+?\.\*\* \S", text), target


def test_a_figure_without_its_series_is_skipped_with_a_visible_line(reports):
    _, out, _ = reports
    text = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    # Method 2 is not in this study: its figures (9-14, A14) are skipped, saying so, and not written
    for name in ("fig09", "fig13", "A14"):
        assert not (out / "figures" / f"{name}.png").exists()
    line = next(line for line in text.splitlines() if line.startswith("- **Figure 9"))
    assert "skipped" in line and "method2" in line
    assert "Figure 9:" in html and "no &#39;method2&#39; series" in html
    # the paper's kinetostatics figure is there, with the 6R2T drawing that says it is reconstructed
    assert (out / "figures" / "A9.png").is_file() and (out / "figures" / "fig15.png").is_file()
    assert "RECONSTRUCTED" in text


def test_every_row_is_in_one_error_plot_with_its_numbers(reports):
    from dynval.report.figures import error_curves

    study, out, _ = reports
    curves = error_curves(study)
    assert len(curves) == len(study.rows)
    index = {s.key: s for s in study.series}
    for c in curves:
        r = c.row
        assert c.reproduced, r
        # recompute the row's error from the series directly (method - reference, where both exist)
        ref = index[(r.quantity, r.reference, "", r.sampling, r.coordinates)]
        (m,) = [s for k, s in index.items() if k[:3] == (r.quantity, r.source, r.variant) and k[4] == r.coordinates]
        ok = m.defined & ref.defined
        err = np.abs(m.values - ref.values)[ok]
        if r.max_abs_error is None:
            assert len(c.abs_error) == 0
            continue
        assert c.max_abs == pytest.approx(err.max(), rel=1e-12, abs=0)
        assert int(m.k[ok][np.argmax(err)]) == r.k_at_max
    groups = {(r.quantity, r.source) for r in study.rows}
    for q, s in groups:
        assert (out / "figures" / f"error-{q}-{s}.png").is_file()


def test_the_marked_sample_comes_from_the_study(tmp_path):
    from dynval.report.figures import error_jobs, figure_style

    study = paper_study(methods=["kinetostatics"], references=["rnea"])
    assert list(study.meta.marks) == [{"k": 50, "label": "corner k = 50"}]  # the paper's corner, k_corner
    moved = dataclasses.replace(study, meta=dataclasses.replace(study.meta, marks=({"k": 30, "label": "a test mark"},)))
    job = next(j for j in error_jobs(moved) if j.name == "error-M1-kinetostatics")
    with figure_style():
        fig, caption = job.make()
    assert "a test mark (k = 30)" in caption.text and "k = 50" not in caption.text + caption.see
    lines = [ln for ax in fig.axes for ln in ax.get_lines() if list(ln.get_xdata()) == [30, 30]]
    assert lines, "no vertical line at the marked sample"


def test_metrics_only_path_writes_pages_without_figures(tmp_path):
    study = paper_study(methods=["kinetostatics"], references=["rnea"])
    out = write_report(study, tmp_path / "r", figures=False)
    assert not (out / "figures").exists()
    html = (out / "report.html").read_text()
    assert "<img" not in html and html.count('<tr class="metric ') == len(study.rows)
    assert "## Error plots" not in (out / "report.md").read_text()


def test_headline_states_the_disagreement_with_the_numbers(reports):
    study, out, _ = reports
    index = {s.key: s for s in study.series}
    printed = index[("M1", "kinetostatics", "printed", "paper-fd", "absolute")]
    ref = index[("M1", "rnea", "", "paper-fd", "absolute")]
    err = np.abs(printed.values - ref.values)
    top = (out / "report.md").read_text().split("## Summary", 1)[1].split("\n## ", 1)[0]
    (line,) = [ln for ln in top.splitlines() if ln.startswith("- `kinetostatics` `printed`")]
    assert f"{err.max():.3g} N*m" in line and f"k = {int(np.argmax(err))}" in line
    rel = err.max() / np.abs(ref.values).max()
    assert f"{100 * rel:.3g} %" in line and "largest relative error" in line
    (agree,) = [ln for ln in top.splitlines() if ln.startswith("- Exact on the very samples")]
    assert "`kinetostatics` `x-component`" in agree and "`kinetostatics` `printed`" not in agree


def test_terminal_summary_has_one_line_per_source(capsys):
    from dynval.report.terminal import print_summary

    study = paper_study(methods=["kinetostatics"], references=["rnea"])
    print_summary(study, Path("some/report"))
    out = capsys.readouterr().out
    assert "kinetostatics" in out and "report: some/report/report.md" in out
    assert f"{len(study.rows)} rows" in out
    assert "\x1b[" not in out  # no colour codes when not a terminal


def test_html_escapes_text():
    from dynval.report.pages import _code_spans

    assert str(_code_spans("a <b> `c&d` e")) == "a &lt;b&gt; <code>c&amp;d</code> e"
