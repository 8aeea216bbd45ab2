"""Study settings: gravity, an external load, and the values the report prints.

Units: m/s^2 for gravity (world frame), N for forces (world frame, applied at a named frame's origin).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .errors import SettingsError
from .limits import MAX_FORCE, MAX_GRAVITY, MAX_SERVO_RATE, check_magnitude
from .metrics import Tolerance


@dataclass(frozen=True)
class Load:
    """A constant external force on the robot.

    Attributes:
        frame: name of the Pinocchio frame whose origin the force acts at.
        force: the force in N, world frame (x, y, z).
    """

    frame: str
    force: tuple[float, float, float]

    def __post_init__(self) -> None:
        check_magnitude(self.force, limit=MAX_FORCE, what=f"load force at {self.frame!r}", unit="N")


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
        if not (np.isfinite(self.omega_n) and self.omega_n > 0):
            raise SettingsError(f"servo natural frequency must be a positive number of rad/s, got {self.omega_n!r}",
                                omega_n=self.omega_n)
        if not (np.isfinite(self.zeta) and self.zeta >= 0):
            raise SettingsError(f"servo damping ratio must be a number >= 0, got {self.zeta!r}", zeta=self.zeta)
        rate = float(self.omega_n) * max(1.0, float(self.zeta))
        if rate > MAX_SERVO_RATE:  # the product as written when it overflows (20 * 1e308), never 'inf'
            shown = f"{rate:.6g}" if np.isfinite(rate) else f"{float(self.omega_n):g} * {float(self.zeta):g}"
            raise SettingsError(f"servo loop rate omega_n * max(1, zeta) = {shown} rad/s is beyond the "
                                f"{MAX_SERVO_RATE:g} rad/s dynval accepts (a stiffer loop makes the aba-servo "
                                "integration impractically long)", omega_n=self.omega_n, zeta=self.zeta)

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
        tolerance: the study's verdict tolerances; a reference that judges its own work (an integrator's
            error estimate, a closed loop's assembly) uses these, never defaults of its own.
        quantities: the quantity families (:func:`dynval.metrics.family`: ``tau``, ``F``, ``M``, ``h``,
            ``T``, ``other``) the study asks the references for; None: each reference's own defaults (what
            the methods are compared with). ``dynval compare`` asks for the engine families.
    """

    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    load: Load | None = None
    report: dict[str, Any] = field(default_factory=dict)
    servo: Servo = field(default_factory=Servo)
    tolerance: Tolerance = field(default_factory=Tolerance)
    quantities: frozenset[str] | None = None

    def wants(self, family: str, *, default: bool = True) -> bool:
        """Whether a reference should produce the quantity family ``family`` (``default``: when the study
        asks for no particular families)."""
        return default if self.quantities is None else family in self.quantities

    def __post_init__(self) -> None:
        check_magnitude(self.gravity, limit=MAX_GRAVITY, what="gravity", unit="m/s^2")

    @property
    def gravity_vector(self) -> np.ndarray:
        return np.asarray(self.gravity, dtype=float)

    @property
    def load_force(self) -> np.ndarray:
        """The load force (N, world), zero when there is none."""
        return np.zeros(3) if self.load is None else np.asarray(self.load.force, dtype=float)


def parse_load(text: str) -> Load:
    """``FRAME:FX,FY,FZ`` (N, world axes) -> :class:`Load`.

    Raises:
        SettingsError: not of that form or not finite numbers.
    """
    frame, sep, rest = str(text).rpartition(":")
    parts = [p.strip() for p in rest.split(",")]
    if not sep or not frame.strip() or len(parts) != 3:
        raise SettingsError(f"--load must be FRAME:FX,FY,FZ (N, world axes), got {text!r}", load=text)
    return Load(frame.strip(), _vector(parts, what="--load"))  # Load checks the force's size


def parse_gravity(value: str | Sequence[Any]) -> tuple[float, float, float]:
    """``GX,GY,GZ`` (m/s^2, world axes; text or three numbers) -> a 3-tuple.

    Raises:
        SettingsError: not three finite numbers.
    """
    parts = [p.strip() for p in value.split(",")] if isinstance(value, str) else list(value)
    if len(parts) != 3:
        raise SettingsError(f"--gravity must be GX,GY,GZ (m/s^2), got {value!r}", gravity=str(value))
    gravity = _vector(parts, what="--gravity")
    check_magnitude(gravity, limit=MAX_GRAVITY, what="gravity", unit="m/s^2")  # as Settings does, before any work
    return gravity


def _vector(parts: Sequence[Any], *, what: str) -> tuple[float, float, float]:
    out = []
    for p in parts:
        try:
            if isinstance(p, bool):
                raise ValueError
            x = float(p)
        except (TypeError, ValueError):
            raise SettingsError(f"{what}: {p!r} is not a number") from None
        if x != x or x in (float("inf"), float("-inf")):
            raise SettingsError(f"{what}: {p!r} is not finite")
        out.append(x)
    return (out[0], out[1], out[2])


def load_from_spec(value: Any) -> Load:
    """A trajectory spec's ``load`` field, ``{"frame": NAME, "force": [FX, FY, FZ]}`` (N) -> Load."""
    if isinstance(value, str):
        return parse_load(value)
    if not isinstance(value, Mapping) or set(value) - {"frame", "force"} or "frame" not in value:
        raise SettingsError(f"a trajectory's load is {{'frame': NAME, 'force': [FX, FY, FZ]}}, got {value!r}")
    force = value.get("force", (0.0, 0.0, 0.0))
    if not isinstance(force, (list, tuple)) or len(force) != 3:
        raise SettingsError(f"load force must be three numbers (N), got {force!r}")
    return Load(str(value["frame"]), _vector(force, what="load force"))
