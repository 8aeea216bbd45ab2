"""The figures of ``dynval check-log`` and ``dynval diff`` (registered as figure sets by :mod:`.log`, :mod:`.diff`).

* ``log-residuals``: one panel per joint with a torque column: the residual tau_log - tau_ref against time for
  each reference, the fitted friction (dashed, when fitted), and the band a joint may have (+- the larger of the
  tolerance and its error bar, dotted).
* ``diff-torques``: one panel per joint: tau_B - tau_A along the trajectory (measured, solid) and what the
  inertial-parameter differences predict through the regressor (dashed).
"""

from __future__ import annotations

import re

import numpy as np

from ..report.figures import PALETTE, Caption, FigureJob, SkipFigure, _fmt, layout_figure

_TAU = re.compile(r"tau(\d+)")


def _panels(n: int, name: str):
    width, height = 7.2, 1.0 + 1.45 * n

    def build(fig):
        fig.subplots_adjust(left=0.12, right=0.97, top=1.0 - 0.75 / height, bottom=0.45 / height, hspace=0.55)
        return np.asarray(fig.subplots(n, 1, squeeze=False, sharex=True)).ravel()

    return layout_figure((name, n), width, height, build)


def _finish(fig, axes, title: str, xlabel: str) -> None:
    """The x label under the last panel, the title top left and the legend of the first panel top right,
    outside the data."""
    axes[-1].set_xlabel(xlabel)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper right", fontsize=6.5, ncol=min(3, len(labels)),
               bbox_to_anchor=(0.97, 1.0 - 0.3 / fig.get_figheight()))
    fig.suptitle(title, fontsize=10, x=0.12, ha="left", y=1.0 - 0.08 / fig.get_figheight(), va="top")


def log_jobs(study) -> list[FigureJob]:
    """The log check's figures (module docstring)."""
    return [FigureJob("log-residuals", "checks", "Figure L1: the log's torque residual per joint",
                      lambda: draw_log_residuals(study))]


def draw_log_residuals(study):
    """``log-residuals`` (module docstring)."""
    block = study.meta.blocks.get("log", {})
    judged = block.get("judged", "measured")
    log = {s.quantity: s for s in study.series if s.source == "log" and s.variant == judged}
    measured = {s.quantity: s for s in study.series if s.source == "log" and s.variant == "measured"}
    refs = sorted({s.source for s in study.series if s.source != "log" and s.variant == "" and s.quantity in log})
    quantities = sorted(log, key=lambda q: int(_TAU.fullmatch(q).group(1)) if _TAU.fullmatch(q) else 0)
    if not quantities or not refs:
        raise SkipFigure("the study has no log torque and reference to compare")
    rows = {(r.quantity, r.reference): r for r in study.rows if r.source == "log" and r.variant == judged}
    ref_series = {(s.source, s.quantity): s for s in study.series if s.variant == "" and s.source in refs}
    fig, axes = _panels(len(quantities), "log-residuals")
    names = study.samples[next(iter(study.samples))].joint_names
    beyond = []
    for ax, q in zip(axes, quantities):
        m = log[q]
        if judged != "measured":
            first = ref_series[(refs[0], q)]
            ax.plot(m.t, measured[q].values - first.values, color="#bbbbbb", linewidth=0.9,
                    label=f"log − {refs[0]} as measured")
            ax.plot(m.t, measured[q].values - m.values, color="#222222", linestyle="--", linewidth=0.9,
                    label="fitted friction")
        for c, ref in enumerate(refs):
            r = ref_series.get((ref, q))
            if r is not None:
                ax.plot(m.t, np.where(m.defined, m.values - r.values, np.nan), color=PALETTE[c % len(PALETTE)],
                        linewidth=1.0, linestyle="-" if c == 0 else "--",
                        label=f"log − {ref}" + (" − friction" if judged != "measured" else ""))
        row = rows.get((q, refs[0]))
        if row is not None:
            for sign in (1, -1):
                ax.axhline(sign * row.tolerance, color="#666666", linestyle=":", linewidth=0.8)
            if (row.verdict_where_defined or row.verdict) == "fail":
                beyond.append(f"{q} by {_fmt(row.max_abs_error)} {row.unit} at t = {_fmt(row.extra.get('t_at_max'))} s")
        i = int(_TAU.fullmatch(q).group(1)) - 1 if _TAU.fullmatch(q) else 0
        ax.set_title(f"{q} ({names[i]})" if i < len(names) else q, loc="left", fontsize=8.5)
        ax.set_ylabel(m.unit)
    _finish(fig, axes, "The log's torque minus the exact torque on its own states", "t (s after the log's first sample)")
    see = ("Every joint's residual stays inside its dotted band." if not beyond else
           "Beyond the dotted band: " + "; ".join(beyond) + ".")
    text = ("One panel per joint with a torque column: the residual tau_log - tau_ref (the log's torque minus the "
            "reference's on the log's q, qd, qdd) against time, one line per reference (" + ", ".join(refs) + ")"
            + ("; the fitted friction is taken off it (grey: the residual as measured, dashed black: the fitted "
               "friction)" if judged != "measured" else "")
            + "; dotted: +- the residual a joint may have (the larger of the tolerance and the derivative "
              "estimate's error bar).")
    return fig, Caption(see, text)


def diff_jobs(study) -> list[FigureJob]:
    """The URDF diff's figures (module docstring)."""
    return [FigureJob("diff-torques", "checks", "Figure D1: the torque difference per joint, measured and predicted",
                      lambda: draw_diff_torques(study))]


def draw_diff_torques(study):
    """``diff-torques`` (module docstring)."""
    a_src, b_src = study.meta.blocks.get("diff", {}).get("sources", ("a", "b"))
    series = {(s.source, s.variant, s.quantity): s for s in study.series}
    quantities = sorted({s.quantity for s in study.series if _TAU.fullmatch(s.quantity)},
                        key=lambda q: int(_TAU.fullmatch(q).group(1)))
    if not quantities:
        raise SkipFigure("the study has no torques")
    fig, axes = _panels(len(quantities), "diff-torques")
    names = study.robot.joint_names
    worst: tuple[float, str] = (-1.0, "")
    for ax, q in zip(axes, quantities):
        a, b = series.get((a_src, "", q)), series.get((b_src, "measured", q))
        pred = series.get((b_src, "predicted", q))
        if a is None or b is None:
            continue
        diff = b.values - a.values
        ax.plot(a.t, diff, color=PALETTE[0], linewidth=1.1, label="τ_B − τ_A")
        if pred is not None:
            ax.plot(a.t, pred.values - a.values, color=PALETTE[1], linestyle="--", linewidth=1.0,
                    label="Y (π_B − π_A)")
        big = float(np.max(np.abs(diff))) if len(diff) else 0.0
        if big > worst[0]:
            worst = (big, q)
        i = int(_TAU.fullmatch(q).group(1)) - 1
        ax.set_title(f"{q} ({names[i]})" if i < len(names) else q, loc="left", fontsize=8.5)
        ax.set_ylabel(a.unit)
    _finish(fig, axes, "How much the two descriptions' torques differ along the trajectory", "t (s)")
    see = (f"The largest torque difference is {_fmt(worst[0])} in {worst[1]}; the dashed prediction from the "
           "inertial parameters lies on it where only inertial parameters differ.")
    return fig, Caption(see, "One panel per joint: the torque of description B minus that of A on the same samples "
                             "(solid) and the regressor's prediction Y(q, qd, qdd) (π_B − π_A) (dashed).")
