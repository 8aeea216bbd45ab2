"""``--trajectory`` -> a typed spec -> Samples: the one entry point for every trajectory kind.

A trajectory is given (docs/trajectory-spec.md) as

* a name registered by a case (:func:`register_kind` with ``named=True``: the paper's ``paper-path`` and
  ``paper-speed-law``);
* a CSV file (``*.csv``): time and joint positions by joint name;
* a JSON or YAML spec file (``*.json``, ``*.yaml``, ``*.yml``) with a ``kind``: ``quintic``,
  ``fourier``, ``csv`` (a path relative to the spec file), or a registered kind;
* from Python, also a spec ``dict`` or one of the spec dataclasses.

Kinds (one module each): :mod:`.quintic`, :mod:`.fourier`, :mod:`.csv_file`; a case registers its own
(the paper's: :mod:`dynval.paper.trajectory`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..documents import SUFFIXES, check_name_length, read_document
from ..errors import TrajectoryError
from . import Samples
from .csv_file import CsvSpec
from .fourier import FourierSpec
from .quintic import QuinticSpec

#: A typed trajectory spec: a class with ``from_dict(spec, *, base_dir)`` and ``sample(robot, ...)``.
TrajectorySpec = Any
#: kind -> spec class (its ``from_dict`` checks the fields).
KINDS: dict[str, type] = {"quintic": QuinticSpec, "fourier": FourierSpec, "csv": CsvSpec}
#: names a ``--trajectory`` may be given as (a case's trajectories: kind = name)
NAMED: dict[str, type] = {}


def register_kind(kind: str, spec_class: type, *, named: bool = False) -> None:
    """Register a trajectory kind (``named``: ``--trajectory KIND`` alone is a complete trajectory)."""
    KINDS[kind] = spec_class
    if named:
        NAMED[kind] = spec_class

SPEC_SUFFIXES = SUFFIXES


def parse_spec(spec: Mapping[str, Any], *, base_dir: str | os.PathLike[str] | None = None) -> TrajectorySpec:
    """A spec dict (as in a JSON/YAML file) -> its typed spec.

    Raises:
        TrajectoryError: no or an unknown ``kind``, an unknown or missing field, a bad value.
    """
    if not isinstance(spec, Mapping):
        raise TrajectoryError(f"a trajectory spec must be a mapping with a 'kind', got {type(spec).__name__}")
    kind = spec.get("kind")
    if kind not in KINDS:
        raise TrajectoryError(f"trajectory spec: unknown kind {kind!r} (choose {', '.join(KINDS)})", field="kind")
    return KINDS[kind].from_dict(spec, base_dir=None if base_dir is None else Path(base_dir))


def load_spec(path: str | os.PathLike[str]) -> TrajectorySpec:
    """Read a JSON/YAML spec file (or take a CSV file as a ``csv`` spec).

    Raises:
        TrajectoryError: unreadable, not JSON/YAML, or a bad spec.
    """
    path = Path(path)
    if path.suffix.lower() == ".csv":
        return CsvSpec.from_file(path)
    if path.suffix.lower() not in SPEC_SUFFIXES:
        raise TrajectoryError(f"{path.name}: a trajectory file is .csv, .json, .yaml or .yml", path=str(path))
    doc = read_document(path, error=TrajectoryError, what="a trajectory spec")
    if not isinstance(doc, Mapping):
        raise TrajectoryError(f"{path.name}: a trajectory spec is a mapping with a 'kind'", path=str(path))
    return parse_spec(doc, base_dir=path.parent)


def resolve_trajectory(trajectory: str | os.PathLike[str] | Mapping[str, Any] | TrajectorySpec) -> TrajectorySpec:
    """Whatever ``--trajectory`` (or the Python API) was given -> a typed spec.

    Raises:
        TrajectoryError: an unknown name or a file that does not exist.
    """
    if isinstance(trajectory, tuple(set(KINDS.values()))):
        return trajectory
    if isinstance(trajectory, Mapping):
        return parse_spec(trajectory)
    text = os.fspath(trajectory)
    if text in NAMED:
        return NAMED[text].from_dict({"kind": text})
    path = Path(text)
    check_name_length(path, error=TrajectoryError, what="trajectory")
    if path.is_file():
        return load_spec(path)
    if path.exists():  # a FIFO, a device or a folder: not read (it could block or never end)
        kind = "a folder" if path.is_dir() else "not a regular file"
        raise TrajectoryError(f"trajectory {text!r} is {kind}: give a .csv, .json or .yaml file", path=text)
    if path.suffix.lower() in (".csv", *SPEC_SUFFIXES):
        raise TrajectoryError(f"trajectory file {text!r} does not exist", path=text)
    raise TrajectoryError(f"trajectory {text!r} is neither a name ({', '.join(NAMED)}) nor a "
                          ".csv/.json/.yaml file", trajectory=text)


def build_trajectory(robot, trajectory: str | os.PathLike[str] | Mapping[str, Any] | TrajectorySpec, *,
                     derivatives: str | None = None, allow_limits: bool = False, case=None) -> dict[str, Samples]:
    """Sample a trajectory on a robot: sampling label -> :class:`Samples` (what ``run_study`` takes).

    Args:
        robot: a loaded :class:`~dynval.robots.Robot`.
        trajectory: a name, a file path, a spec dict or a spec object (module docstring).
        derivatives: for CSV trajectories, the scheme for missing velocity/acceleration columns
            (``central``, ``spline``, ``paper-fd``); overrides the spec's. Ignored by analytic kinds.
        allow_limits: turn a URDF joint-limit violation into a warning (``JointLimitWarning``, also
            kept in ``Samples.warnings``) instead of an error.
        case: a case's own data for its named trajectories (the paper's ``PaperCase``).

    A closed-loop arm (closures) takes a spec of its actuated joints and closes every sampling through
    the loops (:mod:`dynval.trajectories.closed_loop`).

    Raises:
        TrajectoryError: a bad spec, a joint missing or unknown, a limit violation, ...
    """
    spec = resolve_trajectory(trajectory)
    if getattr(spec, "own_samplings", False):  # a case's named trajectory samples itself on its arms
        return spec.sample(robot, case=case)
    if getattr(robot, "closures", ()):  # a closed loop: the spec gives the actuated joints, the loops the rest
        from .closed_loop import actuated_view, close_samplings

        view, actuated = actuated_view(robot)
        with _overflow_checked():
            samplings = spec.sample(view, allow_limits=allow_limits, derivatives=derivatives)
        return close_samplings(robot, view, actuated, samplings, allow_limits=allow_limits)
    with _overflow_checked():
        return spec.sample(robot, allow_limits=allow_limits, derivatives=derivatives)


def _overflow_checked():
    """numpy's floating-point warnings off while a spec is sampled: a user's numbers may overflow there
    (a tiny duration, a huge amplitude), and every sample is then checked and refused by name instead
    (:func:`dynval.trajectories.common.joint_samples`: finite and within range)."""
    return np.errstate(over="ignore", invalid="ignore", divide="ignore")
