"""One study: a robot, one trajectory in one or more samplings, methods and references -> rows.

The flow is one way: samples -> (method series, reference series) -> rows. Methods run on their own
input sampling (the paper's methods on ``paper-fd``); every reference runs on every sampling, so a
row with ``sampling: paper-fd`` measures the formula alone and a row with ``sampling: exact`` the
formula plus the finite differences.

A method that does not apply to the robot (``NotApplicableError``) gives a ``not-applicable`` note
in the study instead of rows; it never crashes the study.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from .errors import NotApplicableError, SettingsError
from .metrics import Row, Series, Tolerance, compare_all
from .robots import Robot
from .settings import Settings
from .trajectories import Samples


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
              meta: Mapping[str, Any] | None = None) -> Study:
    """Run methods and references on the samples and compare them.

    Args:
        robot: the loaded robot.
        samples: sampling label -> Samples of one trajectory (e.g. ``paper-fd`` and ``exact``).
        settings: gravity, load, report settings.
        methods: method ids (default: all registered). references: reference ids (default: all).
        tolerance: verdict tolerances (default: :class:`Tolerance`'s).
        command: the canonical command, recorded in the report.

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
    for rid in reference_ids:
        spec = REFERENCES[rid]
        try:
            for label in sorted(samples):
                reference_series += spec.run(robot, samples[label], settings=settings)
        except NotApplicableError as exc:
            notes[rid] = f"not applicable: {exc}"
    rows = compare_all(method_series, reference_series, tolerance)
    all_series = sorted(method_series + reference_series, key=lambda s: s.key)
    return Study(robot=robot, trajectory=next(iter(names)), samples=dict(samples), settings=settings,
                 tolerance=tolerance, series=tuple(all_series), rows=tuple(rows), notes=notes, command=command,
                 meta=dict(meta or {}))
