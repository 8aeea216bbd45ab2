"""Sweeps: many robots x trajectories x parameter perturbations x settings, one Dask task per case.

The parts, in the order the imports run (each imports only those before it):

* :mod:`~dynval.sweep.spec` - the sweep spec (docs/sweep-spec.md) parsed into a typed :class:`SweepSpec`;
* :mod:`~dynval.sweep.perturb` - a perturbed URDF (masses, inertias);
* :mod:`~dynval.sweep.case` - :func:`expand`: the spec's typed :class:`Case` objects and their ids;
* :mod:`~dynval.sweep.task` - :func:`run_case`: one case on a worker -> its result document;
* :mod:`~dynval.sweep.folder` - the sweep folder: results written atomically, resumable;
* :mod:`~dynval.sweep.report` - the tables (Parquet, CSV) and the summary pages;
* :mod:`~dynval.sweep.run` - :func:`run_sweep` on a Dask cluster.
"""

from .case import Case, code_versions, expand
from .folder import SweepOutcome
from .run import main_summary, run_sweep
from .spec import SweepSpec, load_sweep, parse_sweep
from .task import run_case

__all__ = ["Case", "SweepOutcome", "SweepSpec", "code_versions", "expand", "load_sweep", "main_summary",
           "parse_sweep", "run_case", "run_sweep"]
