"""One exception hierarchy for everything a user can get wrong.

Every error a user can cause is a :class:`DynvalError` subclass that carries the offending data
(file, element, joint, sample index ``k``) as attributes, so a program can react to it and the CLI
can print it as one line (exit code 2). Anything else that escapes is a bug in dynval.
"""

from __future__ import annotations

import re
from typing import Any

#: ``np.float64(0.02)`` (numpy >= 2's repr of a scalar) -> ``0.02`` in a message.
_NUMPY_REPR = re.compile(r"\bnp\.(?:float|int|uint|bool|complex|str)_?\d*\(([^()]*)\)")


class DynvalError(Exception):
    """Base class of every error dynval raises on bad input.

    ``str(error)`` is one line that names the problem; ``error.data`` holds the offending data.
    """

    def __init__(self, message: str, **data: Any) -> None:
        super().__init__(message)
        self.message = message
        self.data = data
        for key, value in data.items():
            setattr(self, key, value)

    def __str__(self) -> str:  # one line, always; a numpy scalar's repr said as its number
        return _NUMPY_REPR.sub(r"\1", " ".join(self.message.split()))


class ModelError(DynvalError):
    """A robot description (URDF, closure file, robot name) cannot be used.

    Carries ``path`` and, where known, ``element`` (a link or joint name).
    """


class UnknownRobotError(ModelError):
    """A robot name that is neither a file nor a known example-robot-data name."""


class UnsafeFileError(ModelError):
    """A file was refused before any parser saw it (XML entities, escaping mesh paths...)."""


class TrajectoryError(DynvalError):
    """A trajectory spec or its samples cannot be used (carries ``k`` or ``joint`` where known)."""


class UnreachableError(TrajectoryError):
    """A path point that the arm cannot reach; ``k`` is the sample index, ``point`` the target (m)."""


class SettingsError(DynvalError):
    """An option or setting out of its domain (unknown model, cg not 0/1, unknown method...)."""


class OutputError(DynvalError):
    """The output folder cannot be written safely (``path``)."""


class NotApplicableError(DynvalError):
    """A method that does not apply to the given robot (e.g. the paper's planar 2R formulas)."""


class MethodError(DynvalError):
    """A user's own method (a model function, :mod:`dynval.methods.user`) failed on some or all of what it
    was asked: it raised, or returned a quantity of the wrong shape, not numbers, or not finite numbers.

    A study keeps going without what failed (the other methods and the quantities that did not fail are
    compared as usual). Carries ``method`` (the method's id: the function's name), ``problems`` (one line
    each, naming the function, the quantity and the shape it gave) and ``series`` (what it did give, to be
    compared).
    """


class DiffError(ModelError):
    """Two robot descriptions that ``dynval diff`` cannot put side by side: their joints' names, order or types
    differ (carries the index or joint and both lists)."""


class URDFError(ModelError):
    """A URDF that is well-formed XML but not a usable robot description.

    Carries ``path`` (the file), ``tag`` (``link`` or ``joint``, or None) and ``element`` (that link's or
    joint's name, or None when the problem is the whole file).
    """


class MalformedURDFError(URDFError):
    """Not UTF-8, not well-formed XML, not a ``<robot>``, or a required element/attribute/number missing or bad."""


class KinematicTreeError(URDFError):
    """The joints do not form one tree: a cycle, two roots, a link with two parents, an unknown link, a duplicate."""


class JointError(URDFError):
    """A joint that cannot be used: unknown type, zero axis, missing or inverted limits."""


class FloatingBaseError(JointError):
    """A floating or planar joint where dynval needs a fixed-base arm of 1-dof joints."""


class InertialError(URDFError):
    """Mass or inertia that no rigid body has (mass <= 0, inertia not positive definite or violating the
    triangle inequality) or a moving body without any mass."""


class DynvalWarning(UserWarning):
    """Something a user should know that does not stop the run; the CLI prints it as one
    ``dynval: warning:`` line on stderr (also under ``python -W error``)."""


class MethodWarning(DynvalWarning):
    """A method failed on some of what it was asked (:class:`MethodError`) and the study went on without
    it: one line per problem, also in the report's notes."""


class EngineWarning(DynvalWarning):
    """A warning of another engine (MuJoCo's compiler or runtime, e.g. "joint 'j1' has equal lower and upper
    limits, limit ignored"), said as dynval's own: one line per distinct message, never MuJoCo's default of
    a line on stdout and a MUJOCO_LOG.TXT file in the working folder."""


class CacheWarning(DynvalWarning):
    """The lagrange reference's disk cache was not used as it could have been (an entry refused, the cache
    off): the code was derived again. The message says why."""


class URDFSizeError(URDFError):
    """A URDF beyond a stated size limit (e.g. more joints than ``max_joints``); the message names the
    limit and the option that raises it."""


class XacroError(ModelError):
    """A xacro file that cannot be expanded (the optional extra is missing, a package is not found, or
    xacro itself refuses it)."""


class ClusterLostError(DynvalError):
    """A sweep lost its Dask cluster before its end: the scheduler went away, or no worker was left.

    Carries ``scheduler`` (its address), ``done`` and ``missing`` (case counts) and ``out`` (the sweep
    folder, whose finished cases are kept and whose tables and summary are written for what finished).
    """


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by Ctrl-C or SIGTERM after writing what finished (``outcome``: its SweepOutcome)."""

    def __init__(self, outcome: Any) -> None:
        super().__init__("interrupted")
        self.outcome = outcome
