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
class Servo:
    """The joint PD drives of the ``aba-servo`` reference (see :mod:`dynval.references.aba`).

    Gains per joint i, from a natural frequency and a damping ratio scaled by the arm's own inertia at
    the plan's first sample q0 (Pinocchio's relative joint coordinates):
    Kp_i = M_ii(q0) * omega_n^2 (N*m/rad), Kd_i = 2 * zeta * omega_n * M_ii(q0) (N*m*s/rad).

    Attributes:
        omega_n: natural frequency of each joint loop, rad/s (> 0).
        zeta: damping ratio (>= 0; 1 = critically damped).
        feedforward: add the plan's RNEA torque (inverse dynamics with gravity and the load) to the PD
            torque; without it the PD alone carries gravity, the load and the inertia forces.
    """

    omega_n: float = 20.0
    zeta: float = 1.0
    feedforward: bool = True

    def __post_init__(self) -> None:
        from .errors import SettingsError

        if not (np.isfinite(self.omega_n) and self.omega_n > 0):
            raise SettingsError(f"servo natural frequency must be a positive number of rad/s, got {self.omega_n!r}",
                                omega_n=self.omega_n)
        if not (np.isfinite(self.zeta) and self.zeta >= 0):
            raise SettingsError(f"servo damping ratio must be a number >= 0, got {self.zeta!r}", zeta=self.zeta)

    def describe(self) -> dict[str, Any]:
        """The servo's entries of the metrics.json ``settings`` block."""
        return {"servo_omega_n": float(self.omega_n), "servo_zeta": float(self.zeta),
                "servo_feedforward": bool(self.feedforward)}


@dataclass(frozen=True)
class Settings:
    """Everything a study needs besides robot and samples.

    Attributes:
        gravity: gravity acceleration in the world frame, m/s^2.
        load: an optional external force (the paper's technological resistance RT at C).
        report: the settings block written to metrics.json (e.g. ``{"cg": 1, "rt": 500.0, "fv": 50}``).
        servo: the PD drives of the ``aba-servo`` reference.
    """

    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    load: Load | None = None
    report: dict[str, Any] = field(default_factory=dict)
    servo: Servo = field(default_factory=Servo)

    @property
    def gravity_vector(self) -> np.ndarray:
        return np.asarray(self.gravity, dtype=float)

    @property
    def load_force(self) -> np.ndarray:
        """The load force (N, world), zero when there is none."""
        return np.zeros(3) if self.load is None else np.asarray(self.load.force, dtype=float)
