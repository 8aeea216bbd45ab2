"""The paper's full study as a whole, with and without figures (:func:`bench_paper_study`)."""

from __future__ import annotations

import statistics
import time
from pathlib import Path
from typing import Any

from ..paper.study import TRAJECTORIES, paper_study
from ..report import write_report
from .measure import _error_text, _spread, _timed

# --- the paper study -------------------------------------------------------------------------------

def bench_paper_study(*, repeats: int, figures: bool = True, figure_repeats: int = 1) -> dict[str, Any]:
    """Wall and CPU time of the full paper study (every method, variant and reference, both trajectories)
    without report files (medians of ``repeats``), and wall time with ``write_report`` (figures included;
    ``figure_repeats`` runs), literal model."""
    import tempfile


    doc: dict[str, Any] = {"trajectories": list(TRAJECTORIES), "model": "literal", "repeats": repeats,
                           "figure_repeats": figure_repeats if figures else 0}
    cold = {}
    for trajectory in TRAJECTORIES:
        t0 = time.perf_counter()
        paper_study(trajectory=trajectory)
        cold[trajectory] = time.perf_counter() - t0
    doc["first_call_s"] = cold
    warm = {tr: [_timed(lambda tr=tr: paper_study(trajectory=tr)) for _ in range(repeats)] for tr in TRAJECTORIES}
    doc["study_s"] = {tr: _spread([w for w, _ in v]) for tr, v in warm.items()}
    doc["study_cpu_s"] = {tr: _spread([c for _, c in v]) for tr, v in warm.items()}
    doc["study_total_s"] = sum(statistics.median([w for w, _ in v]) for v in warm.values())
    doc["study_total_cpu_s"] = sum(statistics.median([c for _, c in v]) for v in warm.values())
    if figures:
        runs = []
        try:
            with tempfile.TemporaryDirectory() as tmp:
                for r in range(figure_repeats):
                    total = 0.0
                    for tr in TRAJECTORIES:
                        t0 = time.perf_counter()
                        study = paper_study(trajectory=tr)
                        write_report(study, Path(tmp) / f"{tr}-{r}", figures=True)
                        total += time.perf_counter() - t0
                    runs.append(total)
            doc["with_figures_total_s"] = _spread(runs)
        except Exception as exc:  # the report code is another module's; its failure is a result here
            doc["with_figures_error"] = _error_text(exc)
    return doc
