"""Robot profiles: what a registered case knows about one of its robots, looked up by the robot's name.

The generic pipeline never knows a case's numbers; a case (the paper, under :mod:`dynval.paper`) registers
a :class:`RobotProfile` for each of its robots, and the pipeline asks :func:`profile_of` where a robot
may differ from a URDF arm's defaults: its study settings (the paper's arms work in the x-y plane with
gravity -9.81*cg along y and the load RT at C), the quantity names of a closed loop's actuator forces
(the 6R2T arm's ``F3``, ``F4``), and what its closed-loop samples carry besides the joints (the 6R2T
arm's four elements, :attr:`RobotProfile.complete_samples`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

#: robot name -> its profile (filled by the cases' own modules when the package is imported)
PROFILES: dict[str, "RobotProfile"] = {}


@dataclass(frozen=True)
class RobotProfile:
    """What a case knows about one of its robots.

    Attributes:
        name: the robot's name (``Robot.name``).
        settings: ``(cg=, rt=) -> Settings``: the robot's default study settings (gravity m/s^2 and load N,
            world axes), or None for a URDF arm's defaults.
        actuator_quantities: ``((quantity, joint), ...)``: the names of a closed loop's actuator forces (N or
            N*m, conjugate to the joint) when every actuated joint is listed; otherwise ``tau{i}``.
        complete_samples: ``(robot, samples) -> samples``: what a closed loop's samples carry besides the
            joints once closed (e.g. a case's own element angles and rates), or None.
    """

    name: str
    settings: Callable[..., Any] | None = None
    actuator_quantities: tuple[tuple[str, str], ...] = ()
    complete_samples: Callable[[Any, Any], Any] | None = None


def register_profile(profile: RobotProfile) -> RobotProfile:
    """Register (or replace) the profile of ``profile.name``."""
    PROFILES[profile.name] = profile
    return profile


def profile_of(robot: Any) -> RobotProfile | None:
    """The registered profile of a robot (by ``robot.name``), or None for a plain URDF arm."""
    return PROFILES.get(getattr(robot, "name", None))
