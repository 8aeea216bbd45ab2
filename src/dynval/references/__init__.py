"""The ground truths: the :class:`Reference` protocol, the registry, and one module per reference.

A reference's ``run(robot, samples, *, settings) -> list[Series]`` is called on every sampling of a study
(the methods' own samples and the exact ones); the study stamps its series with the registry id. It may
also return *target* series (``source`` :data:`~dynval.metrics.TARGET_SOURCE`): what its own series should
equal if a simulated motion did what was asked. ``settings.quantities`` says which quantity families the
study asks for (:meth:`~dynval.settings.Settings.wants`); ``settings.tolerance`` is the study's.
A reference with ``default=False`` runs only when a study names it (``nle``: ``dynval compare``), or, in a
study that names no references, when a method gives a quantity family the reference ``serves``
(:func:`on_request`: ``nle`` for a user's model that returns bias forces ``h``, ``aba`` for one that returns
forward dynamics ``ddq``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol, runtime_checkable

from . import aba, constraint, crba, forward, lagrange, mujoco, nle, premise, rnea


@runtime_checkable
class Reference(Protocol):
    """What a study needs of a reference (module docstring)."""

    id: str
    title: str
    default: bool

    def run(self, robot, samples, *, settings) -> list:  # pragma: no cover - a protocol
        ...

    def available(self) -> bool:  # pragma: no cover - a protocol
        """Whether it can run in this process (False when its optional extra is not installed)."""
        ...


def _always() -> bool:
    return True


@dataclass(frozen=True)
class ReferenceSpec:
    """A registered reference: id (the ``reference`` of its rows), entry point, title, run by default,
    ``installed()``: whether it can run in this process (False when its optional extra is not installed), and
    ``serves``: the quantity families for which a reference that does not run by default runs on request
    (a method of the study gives one of them: module docstring)."""

    id: str
    entry: Callable
    title: str = ""
    default: bool = True
    installed: Callable[[], bool] = lambda: True
    serves: frozenset[str] = frozenset()

    def run(self, robot, samples, *, settings) -> list:
        return self.entry(robot, samples, settings=settings)

    def available(self) -> bool:
        return bool(self.installed())


#: id -> reference, in the order studies run them
REFERENCES: dict[str, Reference] = {}


def register_reference(reference: Reference) -> Reference:
    """Register a reference under its id (a second registration of an id replaces the first)."""
    REFERENCES[reference.id] = reference
    return reference


def default_references() -> list[str]:
    """The ids a study runs when it names none."""
    return [rid for rid, ref in REFERENCES.items() if ref.default]


def on_request(families: frozenset[str] | set[str]) -> list[str]:
    """The ids of the references that do not run by default but serve one of ``families`` (the quantity
    families the methods of a study gave), in registry order."""
    return [rid for rid, ref in REFERENCES.items()
            if not ref.default and set(getattr(ref, "serves", frozenset())) & set(families)]


for _spec in (
    ReferenceSpec("rnea", rnea.run, title="Pinocchio RNEA with gravity and the load at its frame"),
    ReferenceSpec("crba", crba.run,
                  title="Pinocchio CRBA: kinetic energy 1/2 qd^T M qd and exact reduced inertia 2T/omega_i^2"),
    # one id for every method's premise: a method's premise is added in premise.PREMISES, not here
    ReferenceSpec("premise", premise.run, title="Each method's own premise solved exactly (applies only to that method)"),
    # forward dynamics: one implementation (references/aba.py), the scenario as its parameter
    ReferenceSpec("aba-replay", aba.reference("replay"),
                  title="ABA: the exact path's RNEA torques replayed open loop (C must follow the path)"),
    ReferenceSpec("aba-shooting", aba.reference("shooting"),
                  title="ABA: every sample interval shot from the exact motion under its RNEA torques "
                        "(a local error the integrator bounds)"),
    ReferenceSpec("aba-paper-torques", aba.reference("paper-torques"),
                  title="ABA: the paper's M1, M2 held over each sample interval, open loop"),
    ReferenceSpec("aba-free-coast", aba.reference("free-coast"),
                  title="ABA: no torque, cg = 0, RT = 0, through the planned state at k = 1"),
    ReferenceSpec("aba-servo", aba.reference("servo"),
                  title="ABA: joint PD drives (optional RNEA feed-forward) tracking the plan"),
    ReferenceSpec("lagrange", lagrange.run,
                  title="Euler-Lagrange equations derived symbolically from the URDF (yourdfpy), not Pinocchio"),
    ReferenceSpec("mujoco", mujoco.run,
                  title="MuJoCo (optional extra): mj_inverse on the same URDF, quirks handled (see references/mujoco.py)",
                  installed=mujoco.available),
    ReferenceSpec("constraint", constraint.run,
                  title="Closed-loop arms: constrained inverse dynamics (KKT from CRBA, nonLinearEffects and "
                        "the closure Jacobians) and its forward replay with constraintDynamics"),
    ReferenceSpec("nle", nle.run, title="Pinocchio nonLinearEffects: the bias forces h = C qd + g", default=False,
                  serves=frozenset({"h"})),
    ReferenceSpec("aba", forward.run, title="Pinocchio ABA: the accelerations under the torque that drives the "
                                            "samples' motion (forward dynamics, family ddq)",
                  default=False, serves=frozenset({"ddq"})),
):
    register_reference(_spec)
