"""The methods under test: one module per method, one registry line each.

A method is ``run(robot, samples, *, variant, settings) -> list[Series]``; its variants are the
names of one implementation's parameters (REPORT-SCHEMA.md spells them). ``sampling`` names the
samples a method is fed: the paper's methods take the paper's backward differences (``paper-fd``),
as printed; references are then run on every sampling so that formula and differencing errors
come apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from . import kinetostatics, method1, method1_6r2t, method2


@dataclass(frozen=True)
class MethodSpec:
    """A registered method: id (the ``source`` of its series), variants, entry point, input sampling."""

    id: str
    variants: tuple[str, ...]
    run: Callable
    sampling: str = "paper-fd"
    title: str = ""


METHODS: dict[str, MethodSpec] = {
    "kinetostatics": MethodSpec("kinetostatics", kinetostatics.VARIANTS, kinetostatics.run,
                                title="Kinetostatics (Appendix A step 6): motor moments M1, M2 and joint forces"),
    "method1": MethodSpec("method1", method1.VARIANTS, method1.run,
                          title="Method 1, classical improved (section 2.1, eq. 1, Appendix step 7): J*, omega^D, eps^D"),
    "method2": MethodSpec("method2", method2.VARIANTS, method2.run,
                          title="Method 2, finite differences (section 2.2, eqs. 2-5): omega^D, eps^D, and its RA = 0"),
    # the 6R2T arm (section 4): the same 12 readings of Method 1, four elements or six bodies
    "method1-4": MethodSpec("method1-4", method1_6r2t.VARIANTS, method1_6r2t.run_four,
                            title="Method 1 on the 6R2T arm, four elements (eqs. 6-14): J_A*, J_B*, J_G*, J_E*"),
    "method1-6": MethodSpec("method1-6", method1_6r2t.VARIANTS, method1_6r2t.run_six,
                            title="Method 1 on the 6R2T arm, 2T over its six real bodies"),
}
