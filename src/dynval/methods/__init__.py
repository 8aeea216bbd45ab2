"""The methods under test: the :class:`Method` protocol, the registry, and one module per method.

A method computes something about a robot along sampled motion that the references compute exactly. Its
``run(robot, samples, *, variant, settings) -> list[Series]`` is called once per variant (the names of one
implementation's parameters, as docs/report-schema.md spells them); ``sampling`` names the samples it is fed (the
paper's methods take the paper's backward differences ``paper-fd``, as printed; references then run on
every sampling so that formula and differencing errors come apart); ``outputs`` names the quantity
families it gives (:func:`dynval.metrics.family`), so that a study asks the references for them.

A method that lives outside the package (a user's own model) is any object with these attributes
(:class:`Method`), passed to a study request by object, or registered with :func:`register_method`.
The paper's 6R2T methods register themselves from :mod:`dynval.paper`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol, runtime_checkable

from ..errors import SettingsError
from . import kinetostatics, method1, method2


@dataclass(frozen=True)
class Generalization:
    """What a method written for particular arms is on another one (a method's optional ``generalization``).

    Attributes:
        name: the method as a reader knows it, e.g. ``the paper's Method 1``.
        native: the robot names (``Robot.name``) it was written for; on those it is the method as printed.
        computes: what it computes on any other arm, in a sentence or two (how its terms are read there).
        origin: what it is on its own arms (e.g. ``the paper's planar method for its 2R arm``).
    """

    name: str
    native: tuple[str, ...]
    computes: str
    origin: str = ""

    def applies(self, robot) -> bool:
        """Whether ``robot`` is another arm than the ones the method was written for."""
        return getattr(robot, "name", None) not in self.native


@runtime_checkable
class Method(Protocol):
    """What a study needs of a method (module docstring). A method may also carry ``generalization``
    (:class:`Generalization`, or None): what it is on arms it was not written for (the report then gives it
    a section of its own)."""

    id: str
    variants: tuple[str, ...]
    sampling: str
    title: str
    outputs: frozenset[str]

    def run(self, robot, samples, *, variant: str, settings) -> list:  # pragma: no cover - a protocol
        ...


@dataclass(frozen=True)
class MethodSpec:
    """A registered method: id (the ``source`` of its series), variants, entry point, input sampling,
    title, the quantity families it gives (``other``: nothing a reference gives by request only), and
    what it is on arms it was not written for (``generalization``, or None)."""

    id: str
    variants: tuple[str, ...]
    entry: Callable
    sampling: str = "paper-fd"
    title: str = ""
    outputs: frozenset[str] = frozenset({"tau", "T", "other"})
    generalization: Generalization | None = None

    def run(self, robot, samples, *, variant: str, settings) -> list:
        return self.entry(robot, samples, variant=variant, settings=settings)


#: id -> method, in the order studies run them (the package's own first, then registered ones)
METHODS: dict[str, Method] = {}


def register_method(method: Method) -> Method:
    """Register a method under its id (a second registration of an id replaces the first).

    Raises:
        SettingsError: the object lacks what :class:`Method` needs.
    """
    if not isinstance(method, Method) or not isinstance(method.id, str) or not method.id:
        raise SettingsError(f"not a method (it needs id, variants, sampling, title, outputs, run): {method!r}")
    METHODS[method.id] = method
    return method


def resolve_method(method: str | Method) -> Method:
    """A method id or a Method object -> the Method.

    Raises:
        SettingsError: an unknown id.
    """
    if isinstance(method, str):
        if method not in METHODS:
            raise SettingsError(f"unknown method {method!r}: choose from {', '.join(METHODS)}", method=method)
        return METHODS[method]
    if not isinstance(method, Method):
        raise SettingsError(f"not a method (it needs id, variants, sampling, title, outputs, run): {method!r}")
    return method


register_method(MethodSpec("kinetostatics", kinetostatics.VARIANTS, kinetostatics.run,
                           title="Kinetostatics (Appendix A step 6): motor moments M1, M2 and joint forces"))
register_method(MethodSpec("method1", method1.VARIANTS, method1.run,
                           title="Method 1, classical improved (section 2.1, eq. 1, Appendix step 7): J*, omega^D, "
                                 "eps^D",
                           generalization=Generalization(
                               "the paper's Method 1", ("paper-2r",), method1.GENERALIZATION_COMPUTES,
                               origin="the paper's planar method for its 2R arm (section 2.1 and Appendix A: elements "
                                      "are the two links, speeds their absolute angular speeds)")))
register_method(MethodSpec("method2", method2.VARIANTS, method2.run,
                           title="Method 2, finite differences (section 2.2, eqs. 2-5): omega^D, eps^D, and its RA = 0"))
