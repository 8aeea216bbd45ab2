"""One study: a robot, one trajectory in one or more samplings, methods and references -> rows.

The flow is one way: samples -> (method series, reference series) -> rows. Methods run on their own
input sampling (the paper's methods on ``paper-fd``); every reference runs on every sampling, so a
row with ``sampling: paper-fd`` measures the formula alone and a row with ``sampling: exact`` the
formula plus the finite differences.

A method that does not apply to the robot (``NotApplicableError``) gives a ``not-applicable`` note
in the study instead of rows; it never crashes the study.

Targets. A reference that simulates a motion (the ``aba-*`` forward-dynamics references) may also
return *target* series: series whose ``source`` is :data:`TARGET_SOURCE` (``plan``), holding what its
own series should equal if the motion did what was asked (the planned path's C, speeds and energy;
for a free coast the constant kinetic energy). Each target is compared with that reference's own
series of the same quantity, coordinates and sampling only, giving rows such as
``{"quantity": "xC", "source": "plan", "variant": "path", "reference": "aba-paper-torques", ...}``
whose ``max_abs_error`` is how far the simulated C drifts from the path. Targets are not references
for the methods; they are written to series.csv once per key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from .errors import NotApplicableError, SettingsError
from .metrics import Row, Series, Tolerance, compare_all
from .robots import Robot
from .settings import Settings
from .trajectories import Samples

#: ``source`` of a reference's target series (module docstring): the motion it was asked to follow.
TARGET_SOURCE = "plan"


@dataclass(frozen=True, eq=False)
class Study:
    """What a study produced.

    Attributes:
        robot: the robot. trajectory: the trajectory's name.
        samples: sampling label -> Samples.
        settings: the study settings. tolerance: the tolerances of the verdicts.
        series: every method and reference series (sorted by the series.csv key).
        rows: every comparison row (sorted by the metrics.json key).
        notes: method/reference ids -> why they did not run (not applicable...).
        command: the canonical command line that reproduces the study.
    """

    robot: Robot
    trajectory: str
    samples: Mapping[str, Samples]
    settings: Settings
    tolerance: Tolerance
    series: tuple[Series, ...]
    rows: tuple[Row, ...]
    notes: Mapping[str, str] = field(default_factory=dict)
    command: str = ""
    meta: Mapping[str, Any] = field(default_factory=dict)

    def dataframe(self):  # pragma: no cover - needs pandas, an optional dependency
        """The rows as a pandas DataFrame (pandas is imported only here)."""
        import pandas as pd

        return pd.DataFrame([r.to_dict() for r in self.rows])


def run_study(robot: Robot, samples: Mapping[str, Samples], *, settings: Settings,
              methods: Sequence[str] | None = None, references: Sequence[str] | None = None,
              tolerance: Tolerance | None = None, command: str = "",
              meta: Mapping[str, Any] | None = None, cross: Sequence[tuple[str, str]] = ()) -> Study:
    """Run methods and references on the samples and compare them.

    Args:
        robot: the loaded robot.
        samples: sampling label -> Samples of one trajectory (e.g. ``paper-fd`` and ``exact``).
        settings: gravity, load, report settings.
        methods: method ids (default: all registered). references: reference ids (default: all).
        tolerance: verdict tolerances (default: :class:`Tolerance`'s).
        command: the canonical command, recorded in the report.
        cross: reference-vs-reference comparisons, pairs ``(a, b)`` of reference ids: rows with
            ``source = a`` and ``reference = b`` (see :func:`cross_rows`); a pair whose references
            did not run gives no rows.

    Raises:
        SettingsError: an unknown method or reference id.
    """
    from .methods import METHODS
    from .references import REFERENCES

    tolerance = tolerance or Tolerance()
    method_ids = list(METHODS) if methods is None else list(methods)
    reference_ids = list(REFERENCES) if references is None else list(references)
    for mid in method_ids:
        if mid not in METHODS:
            raise SettingsError(f"unknown method {mid!r}: choose from {', '.join(METHODS)}", method=mid)
    for rid in reference_ids:
        if rid not in REFERENCES:
            raise SettingsError(f"unknown reference {rid!r}: choose from {', '.join(REFERENCES)}", reference=rid)
    for rid in (r for pair in cross for r in pair):
        if rid not in REFERENCES:
            raise SettingsError(f"unknown reference {rid!r} in cross: choose from {', '.join(REFERENCES)}",
                                reference=rid)
    if not samples:
        raise SettingsError("a study needs at least one sampling of the trajectory")
    names = {s.name for s in samples.values()}
    if len(names) != 1:
        raise SettingsError(f"a study runs one trajectory, got {sorted(names)}")
    notes: dict[str, str] = {}
    method_series: list[Series] = []
    for mid in method_ids:
        spec = METHODS[mid]
        input_samples = samples.get(spec.sampling) or next(iter(samples.values()))
        try:
            for variant in spec.variants:
                method_series += spec.run(robot, input_samples, variant=variant, settings=settings)
        except NotApplicableError as exc:
            notes[mid] = f"not applicable: {exc}"
    reference_series: list[Series] = []
    targets: dict[tuple, Series] = {}
    target_rows: list[Row] = []
    for rid in reference_ids:
        spec = REFERENCES[rid]
        try:
            for label in sorted(samples):
                out = spec.run(robot, samples[label], settings=settings)
                own = [s for s in out if s.source != TARGET_SOURCE]
                mine = [s for s in out if s.source == TARGET_SOURCE]
                reference_series += own
                target_rows += compare_all(mine, own, tolerance)
                for s in mine:
                    targets.setdefault(s.key, s)
        except NotApplicableError as exc:
            notes[rid] = f"not applicable: {exc}"
    rows = sorted(compare_all(method_series, reference_series, tolerance) + target_rows, key=lambda r: r.sort_key)
    rows = sorted(rows + cross_rows(reference_series, cross, tolerance), key=lambda r: r.sort_key)
    all_series = sorted(method_series + reference_series + list(targets.values()), key=lambda s: s.key)
    return Study(robot=robot, trajectory=next(iter(names)), samples=dict(samples), settings=settings,
                 tolerance=tolerance, series=tuple(all_series), rows=tuple(rows), notes=notes, command=command,
                 meta=dict(meta or {}))


def cross_rows(series: Sequence[Series], pairs: Sequence[tuple[str, str]],
               tolerance: Tolerance | None = None) -> list[Row]:
    """Reference-vs-reference rows: for each pair ``(a, b)``, every series of source ``a`` against
    the series of source ``b`` with the same quantity, coordinates and sampling (``source = a``,
    ``reference = b``; a ``b`` series with ``applies_to`` is used only if it applies to ``a``)."""
    from .metrics import compare

    out: list[Row] = []
    for a, b in pairs:
        right = {(s.quantity, s.coordinates, s.sampling): s for s in series if s.source == b
                 and (s.applies_to is None or a in s.applies_to)}
        for s in series:
            if s.source == a and (s.quantity, s.coordinates, s.sampling) in right:
                out.append(compare(s, right[(s.quantity, s.coordinates, s.sampling)], tolerance))
    return sorted(out, key=lambda r: r.sort_key)
