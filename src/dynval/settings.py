"""Study settings: gravity, an external load, and the values the report prints.

Units: m/s^2 for gravity (world frame), N for forces (world frame, applied at a named frame's origin).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Load:
    """A constant external force on the robot.

    Attributes:
        frame: name of the Pinocchio frame whose origin the force acts at.
        force: the force in N, world frame (x, y, z).
    """

    frame: str
    force: tuple[float, float, float]


@dataclass(frozen=True)
class Settings:
    """Everything a study needs besides robot and samples.

    Attributes:
        gravity: gravity acceleration in the world frame, m/s^2.
        load: an optional external force (the paper's technological resistance RT at C).
        report: the settings block written to metrics.json (e.g. ``{"cg": 1, "rt": 500.0, "fv": 50}``).
    """

    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    load: Load | None = None
    report: dict[str, Any] = field(default_factory=dict)

    @property
    def gravity_vector(self) -> np.ndarray:
        return np.asarray(self.gravity, dtype=float)

    @property
    def load_force(self) -> np.ndarray:
        """The load force (N, world), zero when there is none."""
        return np.zeros(3) if self.load is None else np.asarray(self.load.force, dtype=float)
