"""The ground truths: one module per reference, one registry line each.

A reference is ``run(robot, samples, *, settings) -> list[Series]``; it is run on every sampling of
a study (the method's own samples and the exact ones).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from . import aba, constraint, crba, premise, rnea
from . import lagrange, mujoco


def _always() -> bool:
    return True


@dataclass(frozen=True)
class ReferenceSpec:
    """A registered reference: id (the ``reference`` of its rows), entry point, title, and ``available()``:
    whether it can run in this process (False when its optional extra is not installed)."""

    id: str
    run: Callable
    title: str = ""
    available: Callable[[], bool] = _always


REFERENCES: dict[str, ReferenceSpec] = {
    "rnea": ReferenceSpec("rnea", rnea.run, title="Pinocchio RNEA with gravity and the load at its frame"),
    "crba": ReferenceSpec("crba", crba.run,
                          title="Pinocchio CRBA: kinetic energy 1/2 qd^T M qd and exact reduced inertia 2T/omega_i^2"),
    # one id for every method's premise: add a method's premise in premise.PREMISES, not here
    "premise": ReferenceSpec("premise", premise.run,
                             title="Each method's own premise solved exactly (applies only to that method)"),
    # forward dynamics: one implementation (references/aba.py), the scenario as its parameter
    "aba-replay": ReferenceSpec("aba-replay", aba.reference("replay"),
                                title="ABA: the exact path's RNEA torques replayed open loop (C must follow the path)"),
    "aba-shooting": ReferenceSpec("aba-shooting", aba.reference("shooting"),
                                  title="ABA: every sample interval shot from the exact motion under its RNEA torques "
                                        "(a local error the integrator bounds)"),
    "aba-paper-torques": ReferenceSpec("aba-paper-torques", aba.reference("paper-torques"),
                                       title="ABA: the paper's M1, M2 held over each sample interval, open loop"),
    "aba-free-coast": ReferenceSpec("aba-free-coast", aba.reference("free-coast"),
                                    title="ABA: no torque, cg = 0, RT = 0, through the planned state at k = 1"),
    "aba-servo": ReferenceSpec("aba-servo", aba.reference("servo"),
                               title="ABA: joint PD drives (optional RNEA feed-forward) tracking the plan"),
    "lagrange": ReferenceSpec("lagrange", lagrange.run,
                              title="Euler-Lagrange equations derived symbolically from the URDF (yourdfpy), not Pinocchio"),
    "mujoco": ReferenceSpec("mujoco", mujoco.run,
                            title="MuJoCo (optional extra): mj_inverse on the same URDF, quirks handled (see references/mujoco.py)",
                            available=mujoco.available),
    "constraint": ReferenceSpec("constraint", constraint.run,
                                title="Closed-loop arms: constrained inverse dynamics (KKT from CRBA, nonLinearEffects and "
                                      "the closure Jacobians) and its forward replay with constraintDynamics"),
}
