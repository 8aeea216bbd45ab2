"""The paper's case, on top of the generic pipeline: "Advanced Dynamics Processes Applied to an Articulated
Robot" (its 2R arm, the 6R2T variant, its path, speed law, methods on the 6R2T arm, premises, figures and
study presets).

Nothing below this package knows the paper. Importing it (the package's ``__init__`` does) registers:

* the robot profiles of ``paper-2r`` and ``paper-6r2t`` (:mod:`dynval.profiles`): their settings (the
  vertical x-y plane, gravity -9.81*cg along y, RT pointing -y at C), the 6R2T actuator forces ``F3``,
  ``F4``, and the four elements the 6R2T samples carry once closed;
* the trajectories ``paper-path`` and ``paper-speed-law`` (:mod:`dynval.trajectories.spec`);
* the 6R2T methods ``method1-4`` and ``method1-6`` and their premise (:mod:`dynval.methods`,
  :mod:`dynval.references.premise`);
* the figure set ``paper`` (drawn from :mod:`dynval.paper.figures`, imported only when figures are drawn).
"""

from __future__ import annotations

from ..errors import NotApplicableError
from ..methods import MethodSpec, register_method
from ..profiles import RobotProfile, register_profile
from ..references import premise
from ..report.figures import FIGURE_SETS
from ..trajectories.spec import register_kind
from . import method1_6r2t, premise_6r2t
from .case import PAPER
from .sixr2t import ACTUATORS, element_samples
from .trajectory import PAPER_TRAJECTORIES, PaperSpec


def _with_elements(robot, samples):
    """The 6R2T arm's closed samples with its four elements' absolute angles and rates (what its Method 1
    variants and the ``crba`` reduced inertias read); a loop that is not the paper's arm as it is."""
    try:
        return element_samples(robot, samples)
    except NotApplicableError:
        return samples


register_profile(RobotProfile("paper-2r", settings=PAPER.settings))
register_profile(RobotProfile("paper-6r2t", settings=PAPER.settings, actuator_quantities=ACTUATORS,
                              complete_samples=_with_elements))
for _name in PAPER_TRAJECTORIES:
    register_kind(_name, PaperSpec, named=True)
register_method(MethodSpec("method1-4", method1_6r2t.VARIANTS, method1_6r2t.run_four,
                           title="Method 1 on the 6R2T arm, four elements (eqs. 6-14): J_A*, J_B*, J_G*, J_E*"))
register_method(MethodSpec("method1-6", method1_6r2t.VARIANTS, method1_6r2t.run_six,
                           title="Method 1 on the 6R2T arm, 2T over its six real bodies"))
premise.PREMISES["method1-4"] = premise_6r2t.run  # its series apply to method1-4 and method1-6
FIGURE_SETS["paper"] = "dynval.paper.figures:figure_jobs"  # a name: matplotlib only when figures are drawn
