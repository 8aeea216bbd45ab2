"""dynval: check dynamics methods against exact rigid-body dynamics (Pinocchio).

Public API:

* :func:`load_robot` - a URDF file or a known name -> :class:`Robot`;
* :func:`paper_path` - the paper's path of C sampled as ``paper-fd`` or ``exact`` -> :class:`Samples`;
* :func:`run_study` - methods and references on samples -> :class:`Study` (series and rows);
* :func:`paper_study` - the paper's 2R study preset;
* :func:`write_report` - a study -> a report folder (metrics.json, series.csv, report.md).
"""

__version__ = "0.1.0"

from .errors import DynvalError  # noqa: E402
from .metrics import Row, Series, Tolerance, compare  # noqa: E402
from .paper.path import paper_path  # noqa: E402
from .paper.study import paper_study  # noqa: E402
from .report import write_report  # noqa: E402
from .robots import Robot, load_robot  # noqa: E402
from .settings import Load, Settings  # noqa: E402
from .study import Study, run_study  # noqa: E402
from .trajectories import Samples  # noqa: E402

__all__ = ["DynvalError", "Load", "Robot", "Row", "Samples", "Series", "Settings", "Study", "Tolerance",
           "compare", "load_robot", "paper_path", "paper_study", "run_study", "write_report", "__version__"]
