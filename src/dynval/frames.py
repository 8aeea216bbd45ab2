"""A study as pandas DataFrames (pandas is optional: ``pip install dynval[pandas]``; imported lazily).

* ``rows``: one row per comparison, the columns of metrics.json's rows (``quantity``, ``source``,
  ``variant``, ``reference``, ``sampling``, ``coordinates``, ``max_abs_error``, ``k_at_max``,
  ``rms_error``, ``max_rel_error``, ``tolerance``, ``verdict``, ...), sorted as metrics.json.
* ``series``: the tidy series.csv table, ``k, t, quantity, unit, source, variant, sampling,
  coordinates, value, defined``; ``value`` is NaN exactly where ``defined`` is False (the only place a
  NaN ever appears: pandas' own marker for a missing value, with the mask beside it).
"""

from __future__ import annotations

from typing import Any

from .errors import SettingsError

KINDS = ("rows", "series")


def _pandas() -> Any:
    try:
        import pandas as pd
    except ImportError:
        raise SettingsError("a DataFrame needs pandas, which is not installed: pip install 'dynval[pandas]'") from None
    return pd


def to_dataframe(study, what: str = "rows"):
    """The study's ``rows`` (metrics) or ``series`` (time series) as a :class:`pandas.DataFrame`.

    Raises:
        SettingsError: ``what`` is neither ``rows`` nor ``series``, or pandas is not installed.
    """
    if what not in KINDS:
        raise SettingsError(f"to_dataframe: what must be one of {', '.join(KINDS)}, got {what!r}", what=what)
    pd = _pandas()
    if what == "rows":
        records = [r.to_dict() for r in study.rows]
        return pd.DataFrame.from_records(records) if records else pd.DataFrame(
            columns=["quantity", "unit", "source", "variant", "reference", "sampling", "coordinates",
                     "max_abs_error", "k_at_max", "rms_error", "max_rel_error", "tolerance", "verdict"])
    import numpy as np

    frames = []
    for s in sorted(study.series, key=lambda s: s.key):
        frames.append(pd.DataFrame({
            "k": s.k, "t": s.t, "quantity": s.quantity, "unit": s.unit, "source": s.source, "variant": s.variant,
            "sampling": s.sampling, "coordinates": s.coordinates,
            "value": np.where(s.defined, s.values, np.nan), "defined": s.defined}))
    if not frames:
        return pd.DataFrame(columns=["k", "t", "quantity", "unit", "source", "variant", "sampling", "coordinates",
                                     "value", "defined"])
    return pd.concat(frames, ignore_index=True)
