"""The paper's case definition: the one place that knows the paper's numbers.

"Advanced Dynamics Processes Applied to an Articulated Robot", Appendix A (2R arm) and section 5
(speed laws). SI units: m, kg, kg*m^2, s, N, m/s^2. The inertial numbers themselves live in the
shipped URDF files (``urdf/paper_2r_*.urdf``); the tests check those files against the formulas here.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..settings import Load, Settings


@dataclass(frozen=True)
class PaperCase:
    """The paper's 2R arm, path and speed laws (Appendix A; eqs. 16-17).

    Attributes:
        ab, bc: link lengths AB, BC (m).
        mass_per_length: 3 kg/m (m1 = 3*AB, m2 = 3*BC).
        x0, y0: start of the path of C (m); c: the step of C per sample (m).
        k_corner: the sample where the path turns from "left" to "up"; k_max: last sample.
        fv: velocity factor FV (1/s): samples are 1/FV apart.
        g: gravity (m/s^2), along -y, switched by cg.
        rt: technological resistance RT at C (N), pointing -y.
        ik_start: the point B the paper's solver starts from, (m).
        speed_law: the constant moduli |omega1|, |omega2| of eq. 16 (rad/s).
        load_frame: the frame of the URDF at C, where RT acts.
    """

    ab: float = 6.0
    bc: float = 5.0
    mass_per_length: float = 3.0
    x0: float = 10.0
    y0: float = 3.0
    c: float = 0.05
    k_corner: int = 50
    k_max: int = 100
    fv: float = 50.0
    g: float = 9.81
    rt: float = 500.0
    ik_start: tuple[float, float] = (1.0, 1.0)
    speed_law: tuple[float, float] = (5.0, 3.0)
    load_frame: str = "C"

    @property
    def m1(self) -> float:
        return self.mass_per_length * self.ab

    @property
    def m2(self) -> float:
        return self.mass_per_length * self.bc

    def js(self, model: str) -> tuple[float, float]:
        """JS1, JS2 (kg*m^2): ``literal`` = the printed m*L/12, ``uniform`` = a slender rod's m*L^2/12."""
        if model == "literal":
            return self.m1 * self.ab / 12.0, self.m2 * self.bc / 12.0
        return self.m1 * self.ab**2 / 12.0, self.m2 * self.bc**2 / 12.0

    def settings(self, *, cg: int = 1, rt: float | None = None) -> Settings:
        """Study settings: gravity (0, -g*cg, 0) and RT (N) as a -y force at C."""
        rt = self.rt if rt is None else float(rt)
        return Settings(gravity=(0.0, -self.g * cg, 0.0), load=Load(self.load_frame, (0.0, -rt, 0.0)),
                        report={"cg": int(cg), "rt": float(rt), "fv": self.fv, "g": self.g})


PAPER = PaperCase()
