"""The ``premise`` reference: each method's own assumption solved exactly, one entry per method.

Several methods have a premise (Method 1: motion with constant kinetic energy; Method 2: its eq. 3 as an
ODE). They share the reference id ``premise``; each premise's Series set ``applies_to`` to its method, so
a method is only compared with its own premise. Add a premise by one line in :data:`PREMISES`
(method id -> ``run(robot, samples, *, settings) -> list[Series]``).

A premise that does not apply to the robot (``NotApplicableError``) is skipped and said (a
:class:`~dynval.metrics.Partial`'s ``notes``: the study notes ``premise (METHOD)`` when that method ran); when none
applies the reference as a whole is not applicable.
"""

from __future__ import annotations

from typing import Callable

from ..errors import NotApplicableError
from ..metrics import Partial, Series
from ..robots import Robot
from ..settings import Settings
from ..trajectories import Samples
from . import premise_method1, premise_method2

PREMISES: dict[str, Callable] = {
    "method1": premise_method1.run,
    "method2": premise_method2.run,
}  # a case adds its methods' premises here (the paper: method1-4, whose series apply to method1-4 and method1-6)


def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """Every registered premise's series (each with ``applies_to`` its method)."""
    out: list[Series] = []
    reasons: dict[str, str] = {}
    for method_id in sorted(PREMISES):
        try:
            out += PREMISES[method_id](robot, samples, settings=settings)
        except NotApplicableError as exc:
            reasons[method_id] = str(exc)
    if reasons and not out:
        raise NotApplicableError("no premise applies (" + "; ".join(f"{m}: {r}" for m, r in reasons.items()) + ")")
    return Partial(out, reasons)  # the study says each premise that did not apply, where its method ran
