"""dynval: check dynamics methods against exact rigid-body dynamics (Pinocchio).

Public API:

* :func:`load_robot` - a URDF file or a known name -> :class:`Robot`; :func:`known_robots` lists the names;
* :func:`build_trajectory` - a trajectory (name, CSV/JSON/YAML file, spec dict) on a robot -> sampling
  label -> :class:`Samples`; :func:`load_trajectory` parses a spec without sampling it;
* :func:`validate` - robot + trajectory -> :class:`Study` in one call (what ``dynval validate`` runs);
* :func:`paper_path` - the paper's path of C sampled as ``paper-fd`` or ``exact`` -> :class:`Samples`;
* :func:`run_study` - methods and references on samples -> :class:`Study` (series and rows);
* :func:`paper_study` - the paper's 2R study preset;
* :func:`write_report` - a study -> a report folder (metrics.json, series.csv, report.md);
* :func:`to_dataframe` - a study's rows or series as a pandas DataFrame (pandas optional).
"""

from ._version import __version__  # noqa: E402

from .errors import DynvalError, NotApplicableError, TrajectoryError  # noqa: E402
from .frames import to_dataframe  # noqa: E402
from .metrics import Row, Series, Tolerance, compare  # noqa: E402
from .paper.path import paper_path  # noqa: E402
from .paper.study import paper_study  # noqa: E402
from .report import write_report  # noqa: E402
from .robots import Robot, known_robots, load_robot  # noqa: E402
from .settings import Load, Settings  # noqa: E402
from .study import Study, run_study  # noqa: E402
from .trajectories import Samples  # noqa: E402
from .trajectories.common import JointLimitWarning  # noqa: E402
from .trajectories.csv_file import CsvSpec  # noqa: E402
from .trajectories.fourier import FourierSpec  # noqa: E402
from .trajectories.paper import PaperSpec  # noqa: E402
from .trajectories.quintic import QuinticSpec  # noqa: E402
from .trajectories.spec import build_trajectory, resolve_trajectory as load_trajectory  # noqa: E402
from .validate import validate  # noqa: E402

__all__ = ["CsvSpec", "DynvalError", "FourierSpec", "JointLimitWarning", "Load", "NotApplicableError", "PaperSpec",
           "QuinticSpec", "Robot", "Row", "Samples", "Series", "Settings", "Study", "Tolerance", "TrajectoryError",
           "build_trajectory", "compare", "known_robots", "load_robot", "load_trajectory", "paper_path",
           "paper_study", "run_study", "to_dataframe", "validate", "write_report", "__version__"]
