"""dynval: check dynamics methods against exact rigid-body dynamics (Pinocchio).

Public API:

* :func:`load_robot` - a URDF file or a known name -> :class:`Robot`; :func:`known_robots` lists the names;
* :func:`build_trajectory` - a trajectory (name, CSV/JSON/YAML file, spec dict) on a robot -> sampling
  label -> :class:`Samples`; :func:`load_trajectory` parses a spec without sampling it;
* :func:`validate` - robot + trajectory -> :class:`Study` in one call (what ``dynval validate`` runs);
* :func:`paper_path` - the paper's path of C sampled as ``paper-fd`` or ``exact`` -> :class:`Samples`;
* :class:`StudyRequest` and :func:`run_study` - the front door every command goes through: a typed
  request (robot, trajectory, samplings, methods, references, settings, tolerance) -> :class:`Study`;
  :func:`study_from_samples` runs methods and references on samples you built yourself;
* :func:`compare_engines` - Pinocchio and MuJoCo against the independent Lagrangian (``dynval compare``);
* :class:`Method`, :func:`register_method` - the protocol a method of your own follows (and
  :class:`Reference`, :func:`register_reference` for a reference);
* :func:`paper_study` - the paper's 2R study preset;
* :func:`write_report` - a study -> a report folder (metrics.json, series.csv, report.md);
* :func:`to_dataframe` - a study's rows or series as a pandas DataFrame (pandas optional).
"""

from ._version import __version__
from .errors import DynvalError, NotApplicableError, TrajectoryError
from .frames import to_dataframe
from .methods import Method, register_method
from .metrics import Row, Series, Tolerance, compare

# The top layer: the paper's case registers its robots, trajectories, methods and figures on import.
from .paper.path import paper_path  # noqa: E402
from .paper.study import paper_study  # noqa: E402
from .paper.trajectory import PaperSpec  # noqa: E402
from .references import Reference, register_reference
from .report import write_report
from .robots import Robot, known_robots, load_robot
from .settings import Load, Settings
from .study import ReportMeta, Study, StudyRequest, run_study, study_from_samples
from .trajectories import Samples
from .trajectories.common import JointLimitWarning
from .trajectories.csv_file import CsvSpec
from .trajectories.fourier import FourierSpec
from .trajectories.quintic import QuinticSpec
from .trajectories.spec import build_trajectory
from .trajectories.spec import resolve_trajectory as load_trajectory
from .validate import compare_engines, validate

__all__ = ["CsvSpec", "DynvalError", "FourierSpec", "JointLimitWarning", "Load", "Method", "NotApplicableError",
           "PaperSpec", "QuinticSpec", "Reference", "ReportMeta", "Robot", "Row", "Samples", "Series", "Settings",
           "Study", "StudyRequest", "Tolerance", "TrajectoryError", "build_trajectory", "compare", "compare_engines",
           "known_robots", "load_robot", "load_trajectory", "paper_path", "paper_study", "register_method",
           "register_reference", "run_study", "study_from_samples", "to_dataframe", "validate", "write_report",
           "__version__"]
