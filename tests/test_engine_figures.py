"""The figures every report shows first (engines, mass matrix, simulations) and the --figures choice.

Each drawn value is checked against the study's series, recomputed here (|a - b| where both exist, the
largest |M_ij| of the reference), not against the drawing code's own helpers.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import warnings

import numpy as np
import pytest

from dynval.validate import compare_engines as crosscheck
from dynval.errors import SettingsError
from dynval.report import figures as F
from dynval.report.engine_figures import draw_forces, draw_mass, draw_simulations, engine_jobs, row_kind
from dynval.robots import load_robot
from dynval.validate import validate

ROBOT = "double_pendulum"


def _spec(samples: int = 21) -> dict:
    names = load_robot(ROBOT).joint_names
    return {"kind": "quintic", "name": "t", "duration": 1.0, "samples": samples,
            "start": {n: 0.1 for n in names}, "goal": {n: 0.7 for n in names}}


@pytest.fixture(scope="module")
def compare_study():
    return crosscheck(ROBOT, _spec())


@pytest.fixture(scope="module")
def replay_study():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return validate(ROBOT, _spec(), methods=[], references=["rnea", "lagrange", "aba-replay"])


def _series(study, quantity, source, sampling, coordinates):
    (s,) = [s for s in study.series if (s.quantity, s.source, s.sampling, s.coordinates) ==
            (quantity, source, sampling, coordinates) and not s.variant]
    return s


def _abs_diff(a, b):
    ok = a.defined & b.defined
    return a.k[ok], np.abs(a.values - b.values)[ok]


def test_figure_choice_words_and_flags():
    assert [F.figure_choice(v) for v in (True, False, None, "ALL", " none ", "default")] == \
        ["default", "none", "none", "all", "none", "default"]
    with pytest.raises(SettingsError) as err:
        F.figure_choice("some")
    assert err.value.figures == "some" and err.value.choices == F.FIGURE_CHOICES


def test_cli_figures_option_and_no_figures_alias():
    from dynval.cli import build_parser, main

    parse = build_parser().parse_args
    base = ["validate", "ur5", "--trajectory", "t.json", "--out", "o"]
    assert parse(base).figures == "default"
    assert parse(base + ["--figures", "all"]).figures == "all"
    assert parse(base + ["--no-figures"]).figures == "none"
    assert parse(["paper", "--out", "o", "--no-figures"]).figures == "none"
    assert main(["paper", "--out", "o", "--figures", "most"]) == 2  # one line, exit 2, before any work


def test_default_draws_no_error_plot_all_adds_one_per_quantity_and_source(replay_study):
    study = replay_study
    default = [j.name for j in F.figure_jobs(study)]
    everything = [j.name for j in F.figure_jobs(study, which="all")]
    assert F.figure_jobs(study, which="none") == []
    assert default == ["engines-forces", "simulations"]  # rnea-lagrange rows; aba-replay against its plan
    extra = set(everything) - set(default)
    assert everything[:len(default)] == default
    assert extra == {f"error-{r.quantity}-{r.source}" for r in study.rows}


def test_row_kinds_of_a_study(replay_study):
    kinds = {(r.source, r.reference): row_kind(r) for r in replay_study.rows}
    assert kinds == {("rnea", "lagrange"): "engine", ("plan", "aba-replay"): "target"}


def test_forces_panels_hold_the_engines_differences(compare_study):
    study = compare_study
    rows = [r for r in study.rows if r.quantity in ("tau1", "tau2", "T")]
    colours = {("rnea", "lagrange"): "#000001", ("mujoco", "lagrange"): "#000002", ("crba", "lagrange"): "#000003"}
    with F.figure_style():
        fig, caption = draw_forces(study, rows, colours=colours, what="test")
    sampling = sorted({r.sampling for r in rows})[0] if "exact" not in {r.sampling for r in rows} else "exact"
    drawn = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            if line.get_color() in colours.values():
                drawn[(ax.get_title(loc="left").split("\n")[0], line.get_color())] = line
    checked = 0
    for r in rows:
        if r.sampling != sampling:
            continue
        k, d = _abs_diff(_series(study, r.quantity, r.source, sampling, r.coordinates),
                         _series(study, r.quantity, r.reference, sampling, r.coordinates))
        title = [t for t, c in drawn if c == colours[(r.source, r.reference)] and t.split(" ")[0] in
                 (r.quantity.replace("tau", "τ"), r.quantity)]
        assert len(title) == 1, (r.quantity, r.source)
        line = drawn[(title[0], colours[(r.source, r.reference)])]
        assert np.array_equal(line.get_xdata(), k[d > 0]) and np.array_equal(line.get_ydata(), d[d > 0])
        checked += 1
    # rnea tau1, tau2 and crba T; mujoco's tau1, tau2 and T too where the optional engine is installed
    engines = 6 if importlib.util.find_spec("mujoco") else 3
    assert checked == len([r for r in rows if r.sampling == sampling]) == engines
    assert caption.see.startswith("Every engine pair agrees")


def test_mass_heat_map_colours_each_entry_by_its_largest_relative_difference(compare_study):
    study = compare_study
    rows = [r for r in study.rows if r.quantity.startswith("M_")]
    with F.figure_style():
        fig, caption = draw_mass(study, rows)
    pairs = sorted({(r.source, r.reference) for r in rows})
    panels = [ax for ax in fig.axes if ax.images and ax.get_title(loc="left")]
    assert [ax.get_title(loc="left") for ax in panels] == [f"{a} − {b}" for a, b in pairs]
    samplings = sorted({r.sampling for r in rows})
    scale = max(np.abs(_series(study, q, "lagrange", s, rows[0].coordinates).values).max()
                for q in ("M_1_1", "M_1_2", "M_2_2") for s in samplings)
    for ax, (src, ref) in zip(panels, pairs):
        shade = np.ma.filled(ax.images[0].get_array(), np.nan)
        for i, j in ((1, 1), (1, 2), (2, 2)):
            q = f"M_{i}_{j}"
            err = max(_abs_diff(_series(study, q, src, s, rows[0].coordinates),
                                _series(study, q, ref, s, rows[0].coordinates))[1].max() for s in samplings)
            want = -17.0 if err == 0 else float(np.clip(np.log10(err / scale), -17.0, 0.0))
            assert shade[i - 1, j - 1] == pytest.approx(want, abs=1e-12) and shade[j - 1, i - 1] == shade[i - 1, j - 1]
    assert caption.see.startswith("Every entry agrees")
    # one entry outside the tolerance: framed red, and the sentence says so
    bad = [dataclasses.replace(r, verdict="fail", max_abs_error=0.5) if (r.quantity, r.source) == ("M_1_2", "crba")
           else r for r in rows]
    with F.figure_style():
        fig, caption = draw_mass(study, bad)
    frames = [p for ax in fig.axes for p in ax.patches if p.get_edgecolor()[:3] == pytest.approx((0.8157, 0, 0), abs=1e-3)]
    assert sorted(p.get_xy() for p in frames) == [(-0.5, 0.5), (0.5, -0.5)]  # (1, 2) and its mirror (2, 1)
    assert caption.see.startswith("1 mass-matrix entries differ") and "0.5 kg*m^2 (M_1_2, crba − lagrange)" in caption.see


def test_simulation_panels_show_the_worst_quantity_at_each_sample(replay_study):
    study = replay_study
    rows = [r for r in study.rows if row_kind(r) == "target"]
    with F.figure_style():
        fig, caption = draw_simulations(study, rows)
    by_unit: dict[str, list] = {}
    for r in rows:
        by_unit.setdefault(r.unit, []).append(r)
    titled = {ax.get_title(loc="left"): ax for ax in fig.axes if ax.get_title(loc="left")}
    assert len(titled) == len(by_unit)
    for unit, rs in by_unit.items():
        sampling = rs[0].sampling
        worst: dict[int, float] = {}
        for r in rs:
            k, d = _abs_diff(_series(study, r.quantity, "aba-replay", sampling, r.coordinates),
                             [s for s in study.series if (s.quantity, s.source, s.sampling, s.coordinates) ==
                              (r.quantity, "plan", sampling, r.coordinates)][0])
            for kk, dd in zip(k, d):
                worst[int(kk)] = max(worst.get(int(kk), 0.0), float(dd))
        (ax,) = [a for t, a in titled.items() if f" {unit}," in t]
        (line,) = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]
        ks = sorted(k for k, v in worst.items() if v > 0)
        assert list(line.get_xdata()) == ks and np.allclose(line.get_ydata(), [worst[k] for k in ks], rtol=0, atol=0)
    assert caption.see.startswith("aba-replay (path): fed the 'exact' samples it holds")


def test_the_engine_figures_come_right_after_the_summary(replay_study, tmp_path):
    from dynval.report import write_report

    out = write_report(replay_study, tmp_path / "r")
    heads = [ln for ln in (out / "report.md").read_text().splitlines() if ln.startswith("## ")]
    section = "## " + F.SECTIONS["engines"]
    assert heads.index("## Summary") < heads.index(section) < heads.index("## Metrics")
    html = (out / "report.html").read_text()
    assert html.index('id="summary"') < html.index('id="engines"') < html.index('id="metrics"')
    assert html.count("<img") == len(list((out / "figures").glob("*.png"))) == 2
    for name in ("engines-forces", "simulations"):
        assert f"](figures/{name}.png)" in (out / "report.md").read_text()
    again = write_report(replay_study, tmp_path / "again", workers=1)  # one process instead of two lanes
    for name in ("report.md", "report.html", "figures/engines-forces.png", "figures/simulations.png"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
