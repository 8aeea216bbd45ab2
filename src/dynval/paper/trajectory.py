"""The paper's trajectories by name: ``paper-path`` and ``paper-speed-law`` (the paper's 2R arm only).

The samples themselves come from :mod:`dynval.paper.path` (the one place with the paper's path, its
inverse kinematics and its samplings); this module only checks that the robot is the paper's planar
2R arm with the paper's link lengths (the path of C and its inverse kinematics are written for them)
and returns every sampling the trajectory has. Coordinates ``relative`` (Pinocchio's q) with the
paper's absolute phi, omega, eps carried alongside.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import NotApplicableError, TrajectoryError
from ..methods.planar2r import Planar2R
from ..trajectories import Samples
from ..trajectories.common import check_fields
from .case import PAPER
from .path import SAMPLINGS, paper_path, speed_law_samplings
from .sixr2t import sixr2t_samplings

FIELDS = ("kind", "name")


def _paper_path_samplings(case) -> dict[str, Samples]:
    return {s: paper_path(case, sampling=s) for s in SAMPLINGS}


def _speed_law_samplings(case) -> dict[str, Samples]:
    return dict(speed_law_samplings(case))


#: name -> function(case) -> {sampling: Samples}
PAPER_TRAJECTORIES: dict[str, Callable[[Any], dict[str, Samples]]] = {
    "paper-path": _paper_path_samplings,
    "paper-speed-law": _speed_law_samplings,
}


def check_paper_arm(robot, case, *, trajectory: str) -> None:
    """Refuse a robot that is not a planar 2R arm with the paper's link lengths AB, BC.

    Raises:
        TrajectoryError: naming the trajectory and the reason.
    """
    try:
        p = Planar2R.from_robot(robot)
    except NotApplicableError as exc:
        raise TrajectoryError(f"{trajectory} is the paper's path of C for its planar 2R arm: {exc}",
                              trajectory=trajectory) from None
    if not (np.isclose(p.ab, case.ab) and np.isclose(p.bc, case.bc)):
        raise TrajectoryError(f"{trajectory} is written for the paper's link lengths AB = {case.ab:g} m, "
                              f"BC = {case.bc:g} m; {robot.name} has {p.ab:g} m, {p.bc:g} m",
                              trajectory=trajectory)


@dataclass(frozen=True)
class PaperSpec:
    """``paper-path`` or ``paper-speed-law`` (``kind`` is the name; the report name is the same)."""

    kind: str
    name: str
    #: it samples itself on any of the paper's arms, closed loops included (``build_trajectory`` hands it
    #: the case and does not close it again)
    own_samplings = True

    @classmethod
    def from_dict(cls, spec: Mapping[str, Any], *, base_dir: Path | None = None) -> "PaperSpec":
        check_fields(spec, FIELDS, kind=str(spec.get("kind")))
        kind = str(spec["kind"])
        name = spec.get("name", kind)
        if name != kind:
            raise TrajectoryError(f"{kind}: the paper's trajectories keep their names (got name {name!r})",
                                  field="name")
        return cls(kind=kind, name=kind)

    def sample(self, robot, *, allow_limits: bool = False, derivatives: str | None = None,
               case=None) -> dict[str, Samples]:
        """Every sampling of the paper's trajectory (``paper-fd`` and ``exact``).

        ``allow_limits`` and ``derivatives`` do not apply: the paper's arm has no joint limits and its
        samplings are the paper's own.
        """
        case = PAPER if case is None else case
        if getattr(robot, "closures", ()):  # the 6R2T arm: the same path, through its loop closures
            return sixr2t_samplings(robot, case, trajectory=self.kind)
        check_paper_arm(robot, case, trajectory=self.kind)
        return PAPER_TRAJECTORIES[self.kind](case)
