"""A user's own dynamics function as a method: ``dynval validate ROBOT --trajectory SPEC --method FILE.py:NAME``.

The function (any Python callable) is called ONCE per study with keyword arrays of all the samples, in the
robot's joint order (``Robot.joint_names``: Pinocchio's depth-first order, the order the report's
conventions list), SI units:

* ``q`` (N, nq): joint positions, rad or m (a continuous joint as the pair (cos, sin), as Pinocchio stores it);
* ``theta`` (N, nv): the same positions one coordinate per joint (a continuous joint as its angle, rad): what a
  hand-derived model takes on an arm with continuous joints (the Kinova's three: nq = 9, nv = 6);
* ``v`` (N, nv): velocities, rad/s or m/s; ``a`` (N, nv): accelerations, rad/s^2 or m/s^2;
* ``t`` (N,): times, s;
* ``tau`` (N, nv): the torque that drives the samples' motion (Pinocchio's RNEA with the study's gravity and
  load, :func:`dynval.references.forward.driving_torque`), for a forward-dynamics function: under it the
  exact ``ddq`` is the samples' own acceleration.

Each keyword is passed only when the function's signature names it (or takes ``**kwargs``): ``def M(q)`` is
called with q alone. It returns a mapping of what it computes, any of:

* ``tau`` (N, nv): inverse dynamics, N*m or N (with the study's gravity and load: the references' torques
  include both);
* ``M`` (N, nv, nv): the mass matrix (its upper triangle is compared; an asymmetric one is said so);
* ``h`` (N, nv): bias forces C(q, v) v + g(q) (gravity included, no load);
* ``ddq`` (N, nv): forward dynamics under ``tau``;
* ``T`` (N,): kinetic energy, J.

Every quantity it returns is compared with every reference that gives it, in the usual rows (``source`` = the
method's id, by default the function's name; ``variant`` ``function``; ``kind`` ``method``): tau with rnea and
lagrange (and mujoco), M with crba and lagrange, h with nle and lagrange, ddq with aba and lagrange, T with crba
and lagrange (:meth:`UserModel.run` names the series as the references do).

Samples: a user's model takes the trajectory's ``exact`` sampling (analytic derivatives) when it has one, so
that every difference is the model's and none is a finite difference's; a CSV trajectory's own sampling
otherwise (:class:`UserModel` ``sampling``). Where an acceleration does not exist (an impulse), ``a`` is passed
as 0 and ``tau``/``ddq`` are undefined there.

A function that raises, returns something that is not a mapping, a quantity of the wrong shape, not numbers or
not finite numbers gets one line naming the function, the quantity and the shape it gave
(:class:`~dynval.errors.MethodError`); the study goes on with the other quantities and methods.

Loading (:func:`load_method`): ``FILE.py:NAME`` executes that file (its top-level code runs: the user asked for
it, by naming the file; dynval never loads a file implicitly); ``package.module:NAME`` imports an installed or
importable module; a bare ``NAME`` is an entry point of the group :data:`ENTRY_POINT_GROUP` (``dynval.methods``)
of an installed package. ``NAME`` may be dotted (``Class.method``). The loaded object is either a callable (it
becomes a :class:`UserModel`) or already a :class:`~dynval.methods.Method` (used as it is).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import inspect
import re
import sys
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import MethodError, SettingsError
from ..metrics import Series
from ..quantities import (acceleration_series, bias_series, energy_coordinates, generalized_force_series,
                          joint_force_units, matrix_series)
from ..references.forward import UNDEFINED, driving_torque
from . import Method

#: The entry-point group of methods that installed packages provide (``NAME = "package.module:function"``).
ENTRY_POINT_GROUP = "dynval.methods"
#: What a user's function may return, in the order the problems are listed.
QUANTITIES = ("tau", "M", "h", "ddq", "T")
#: The keywords a user's function may take.
KEYWORDS = ("q", "theta", "v", "a", "t", "tau")
#: The variant of every series a user's function gives.
VARIANT = "function"
#: The longest exception message a problem line quotes (characters).
MAX_MESSAGE = 200
_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]*")


def _one_line(text: str) -> str:
    """The text on one line, at most :data:`MAX_MESSAGE` characters: a longer one keeps its start and its end
    (where Python's and C++ libraries' messages give the cause: Pinocchio's 'wrong argument size: expected 9,
    got 8' comes after its file and function signature)."""
    text = " ".join(str(text).split())
    if len(text) <= MAX_MESSAGE:
        return text
    head = MAX_MESSAGE // 4
    return text[:head] + " ... " + text[len(text) - (MAX_MESSAGE - head - 5):]


def _raised_where(exc: BaseException) -> str:
    """'FILE, line L, in NAME' of the innermost Python frame that raised (a C++ library's error: the Python
    line that called it), or ""."""
    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return ""
    f = frames[-1]
    return f"{Path(f.filename).name}, line {f.lineno}, in {f.name}"


def _keywords(function: Callable) -> frozenset[str]:
    """The keywords of :data:`KEYWORDS` the function's signature takes (all of q, v, a, t when it cannot be
    read; tau only when named or under ``**kwargs``)."""
    try:
        params = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):
        return frozenset({"q", "v", "a", "t"})
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return frozenset(KEYWORDS)
    names = {p.name for p in params if p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                                   inspect.Parameter.KEYWORD_ONLY)}
    return frozenset(names & set(KEYWORDS))


@dataclass(frozen=True, eq=False)
class UserModel:
    """A user's dynamics function as a :class:`~dynval.methods.Method` (module docstring).

    Attributes:
        function: the callable.
        id: the ``source`` of its rows (default: the function's ``__name__``).
        spec: how it was named (``FILE.py:NAME``, ``module:NAME``, an entry point's name): the recorded command
            line gives it as ``--method SPEC``; "" for a function passed from Python that cannot be named so.
        sampling: the samples it is fed (``exact``; a trajectory without them: its own sampling).
        title: a line for the report.
        variants: ``("function",)``. outputs: every family a user's function may give (the study asks the
            references for those it did give).
    """

    function: Callable[..., Any]
    id: str = ""
    spec: str = ""
    sampling: str = "exact"
    title: str = ""
    variants: tuple[str, ...] = (VARIANT,)
    outputs: frozenset[str] = frozenset(QUANTITIES)
    keywords: frozenset[str] = field(default=frozenset(), repr=False)

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise SettingsError(f"a user's model must be callable, got {type(self.function).__name__}")
        name = self.id or str(getattr(self.function, "__name__", ""))
        if not _ID.fullmatch(name):
            raise SettingsError(f"a user's model needs a name for its rows (got {name!r}: a lambda has none); "
                                "give one: UserModel(function, id='my_model')", method=name)
        object.__setattr__(self, "id", name)
        if not self.spec:
            object.__setattr__(self, "spec", _importable_spec(self.function))
        if not self.title:
            object.__setattr__(self, "title", "a user's model" + (f": {self.spec}" if self.spec else ""))
        object.__setattr__(self, "keywords", _keywords(self.function))

    def run(self, robot, samples, *, variant: str, settings) -> list[Series]:
        """Call the function on the samples and name what it returned as the references name theirs.

        Raises:
            MethodError: it raised, or some quantity has the wrong shape or is not finite (the good ones are
                in ``series``, the problems one line each in ``problems``).
        """
        n, nv, nq = samples.n, robot.nv, robot.nq
        ok = np.asarray(samples.a_defined, dtype=bool)
        theta = samples.theta if samples.theta is not None else (samples.q if nq == nv else None)
        given = {"q": np.array(samples.q, dtype=float), "v": np.array(samples.v, dtype=float),
                 "a": np.where(ok[:, None], samples.a, 0.0), "t": np.array(samples.t, dtype=float)}
        if theta is not None:
            given["theta"] = np.array(theta, dtype=float)
        if "tau" in self.keywords:
            given["tau"] = driving_torque(robot, samples, settings=settings)[0]
        # copies: the function may change them; theta only where the samples keep it (else a named TypeError)
        kwargs = {k: given[k] for k in KEYWORDS if k in self.keywords and k in given}
        who = f"method {self.id}" + (f" ({self.spec})" if self.spec else "")
        try:
            out = self.function(**kwargs)
        except (Exception, SystemExit) as exc:  # the user's code: any failure is a line, never a crash
            given_shapes = ", ".join(f"{k} {kwargs[k].shape}" for k in kwargs)
            where = _raised_where(exc)
            couplings = "".join(f"; {m.follower} follows {m.leader} (a <mimic> joint: no coordinate of its own)"
                                for m in robot.mimics)
            line = (f"{who} raised {type(exc).__name__}: {_one_line(str(exc)) or '(no message)'} ("
                    + (f"{where}; " if where else "") + f"called with {given_shapes or 'no arguments'}: "
                    f"nq = {nq}, nv = {nv}{couplings})")
            raise MethodError(line, method=self.id, problems=[line], series=[]) from None
        if not isinstance(out, Mapping):
            line = (f"{who} returned a {type(out).__name__}, not a mapping of quantities "
                    f"({', '.join(QUANTITIES)})")
            raise MethodError(line, method=self.id, problems=[line], series=[])
        try:  # the user's mapping, read once: its keys and values may run the user's code too
            out = {key: out[key] for key in list(out)}
        except Exception as exc:  # noqa: BLE001 - the user's code: any failure is a line, never a crash
            line = f"{who}'s result could not be read: {type(exc).__name__}: {_one_line(str(exc)) or '(no message)'}"
            raise MethodError(line, method=self.id, problems=[line], series=[]) from None
        units = joint_force_units(robot.model)
        shapes = {"tau": (n, nv), "M": (n, nv, nv), "h": (n, nv), "ddq": (n, nv), "T": (n,)}
        meaning = {"tau": "(N, nv)", "M": "(N, nv, nv)", "h": "(N, nv)", "ddq": "(N, nv)", "T": "(N,)"}
        problems: list[str] = []
        for key in out:
            if key not in shapes:
                problems.append(f"{who} returned {key!r}, which dynval does not compare (it compares "
                                f"{', '.join(QUANTITIES)}); left out")
        series: list[Series] = []
        why = "" if ok.all() else UNDEFINED
        for key in QUANTITIES:
            if key not in out:
                continue
            try:
                arr = np.asarray(out[key], dtype=float)
            except Exception as exc:  # noqa: BLE001 - the value's own __array__ (a torch tensor that requires grad)
                problems.append(f"{who}: {key} is not an array of numbers ({type(out[key]).__name__}: "
                                f"{_one_line(str(exc))}); no rows for {key}")
                continue
            if arr.shape != shapes[key]:
                problems.append(f"{who}: {key} has shape {arr.shape}, expected {meaning[key]} = {shapes[key]} "
                                f"(N = {n} samples, nv = {nv}, nq = {nq}); no rows for {key}")
                continue
            where = ok if key in ("tau", "ddq") else np.ones(n, dtype=bool)
            flat = arr.reshape(n, -1)
            bad = where & ~np.isfinite(flat).all(axis=1)
            if bad.any():
                k = int(np.argmax(bad))
                col = int(np.argmax(~np.isfinite(flat[k])))
                entry = np.unravel_index(col, shapes[key][1:]) if len(shapes[key]) > 1 else ()
                problems.append(f"{who}: {key} of shape {arr.shape} is not finite at k = {int(samples.k[k])}"
                                + (f", entry {tuple(int(i) for i in entry)}" if entry else "")
                                + f" ({float(flat[k, col])!r}; {int(bad.sum())} sample"
                                + ("s" if int(bad.sum()) > 1 else "") + f" in all); no rows for {key}")
                continue
            if key == "ddq" and "tau" not in self.keywords:
                problems.append(f"{who} returned ddq of shape {arr.shape} but takes no tau: forward dynamics is "
                                "compared under the torque it is given (add a tau parameter); no rows for ddq")
                continue
            if key == "tau":
                series += generalized_force_series(samples, np.where(ok[:, None], arr, 0.0), source=self.id,
                                                   variant=variant, defined=ok, why_undefined=why, units=units)
            elif key == "ddq":
                series += acceleration_series(samples, np.where(ok[:, None], arr, 0.0), source=self.id,
                                              variant=variant, units=units, defined=ok, why_undefined=why)
            elif key == "M":
                skew = np.abs(arr - np.swapaxes(arr, 1, 2))
                if skew.size and float(skew.max()) > settings.tolerance.inertia:
                    k, i, j = (int(x) for x in np.unravel_index(int(np.argmax(skew)), skew.shape))
                    problems.append(f"{who}: M of shape {arr.shape} is not symmetric: |M[{i}, {j}] - M[{j}, {i}]| "
                                    f"= {float(skew[k, i, j]):.3g} at k = {int(samples.k[k])}; its upper triangle "
                                    "is compared")
                series += matrix_series(samples, arr, source=self.id, units=units, variant=variant)
            elif key == "h":
                series += bias_series(samples, arr, source=self.id, units=units, variant=variant)
            else:
                series.append(Series(quantity="T", unit="J", source=self.id, variant=variant,
                                     sampling=samples.sampling, coordinates=energy_coordinates(samples),
                                     k=samples.k, t=samples.t, values=arr))
        if problems:
            raise MethodError(problems[0], method=self.id, problems=problems, series=series)
        return series


def _importable_spec(function: Callable) -> str:
    """``module:qualname`` when the function can be imported back by that name (a module other than
    ``__main__``, no ``<locals>``), else ""."""
    module = getattr(function, "__module__", None)
    qualname = getattr(function, "__qualname__", "")
    if not module or module == "__main__" or "<" in qualname or not qualname:
        return ""
    return f"{module}:{qualname}"


def _attribute(obj: Any, dotted: str, *, where: str) -> Any:
    for part in dotted.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise SettingsError(f"--method: {where} has no {dotted!r}", method=dotted) from None
    return obj


def _as_method(obj: Any, *, name: str, spec: str):
    """A loaded object as a method: a Method as it is, a callable as a :class:`UserModel`."""
    if isinstance(obj, Method):
        return obj
    if not callable(obj):
        raise SettingsError(f"--method {spec}: {name!r} is a {type(obj).__name__}, not a function", method=spec)
    return UserModel(obj, id=name.rpartition(".")[2], spec=spec)


def load_method(spec: str):
    """``FILE.py:NAME``, ``module:NAME`` or an entry point's ``NAME`` -> a method (module docstring).

    Loading a file runs its top-level code: only ever on the user's request (this call).

    Raises:
        SettingsError: no such file, module, attribute or entry point, or loading it raised (one line).
    """
    text = str(spec).strip()
    source, sep, name = text.rpartition(":")
    if not sep:
        return _entry_point(text)
    if not source or not name:
        raise SettingsError(f"--method must be FILE.py:NAME, module:NAME or an entry point's NAME, got {spec!r}",
                            method=spec)
    if source.endswith(".py") or Path(source).is_file():
        path = Path(source)
        if not path.is_file():
            raise SettingsError(f"--method {text}: no file {source!r}", method=text, path=source)
        module_name = "dynval_user_" + hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:16]
        loader_spec = importlib.util.spec_from_file_location(module_name, path)
        if loader_spec is None or loader_spec.loader is None:
            raise SettingsError(f"--method {text}: {source!r} cannot be loaded as Python", method=text)
        module = importlib.util.module_from_spec(loader_spec)
        sys.modules[module_name] = module  # so that dataclasses and pickling inside the file work
        try:
            loader_spec.loader.exec_module(module)
        except (Exception, SystemExit) as exc:  # the user's file: say what it raised, in one line
            sys.modules.pop(module_name, None)
            raise SettingsError(f"--method {text}: loading {path.name} raised {type(exc).__name__}: "
                                f"{_one_line(str(exc))}", method=text) from None
        return _as_method(_attribute(module, name, where=path.name), name=name, spec=text)
    try:
        module = importlib.import_module(source)
    except (Exception, SystemExit) as exc:
        raise SettingsError(f"--method {text}: cannot import {source!r} ({type(exc).__name__}: "
                            f"{_one_line(str(exc))})", method=text) from None
    return _as_method(_attribute(module, name, where=f"module {source!r}"), name=name, spec=text)


def entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    """The installed packages' methods: entry-point name -> entry point, group :data:`ENTRY_POINT_GROUP`."""
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _entry_point(name: str):
    found = entry_points()
    if name not in found:
        known = ", ".join(sorted(found)) or "none is installed"
        raise SettingsError(f"--method {name!r}: not FILE.py:NAME or module:NAME, and no installed package "
                            f"provides a method of that name in the entry-point group {ENTRY_POINT_GROUP!r} "
                            f"({known})", method=name)
    ep = found[name]
    try:
        obj = ep.load()
    except (Exception, SystemExit) as exc:
        raise SettingsError(f"--method {name}: loading the entry point {ep.value!r} raised {type(exc).__name__}: "
                            f"{_one_line(str(exc))}", method=name) from None
    return _as_method(obj, name=name, spec=name)


def as_method(method: Any):
    """What a study request takes as a method: an id (a str, as it is), a Method (as it is), or a plain
    callable (a :class:`UserModel` of it)."""
    if isinstance(method, str) or isinstance(method, Method):
        return method
    if callable(method):
        return UserModel(method)
    raise SettingsError(f"not a method: {method!r} (a method id, a Method, or a function)")
