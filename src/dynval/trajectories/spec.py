"""``--trajectory`` -> a typed spec -> Samples: the one entry point for every trajectory kind.

A trajectory is given (TRAJECTORY-SPEC.md) as

* a name: ``paper-path``, ``paper-speed-law`` (the paper's 2R arm);
* a CSV file (``*.csv``): time and joint positions by joint name;
* a JSON or YAML spec file (``*.json``, ``*.yaml``, ``*.yml``) with a ``kind``: ``quintic``,
  ``fourier``, ``csv`` (a path relative to the spec file), ``paper-path`` or ``paper-speed-law``;
* from Python, also a spec ``dict`` or one of the spec dataclasses.

Kinds (one module each): :mod:`.quintic`, :mod:`.fourier`, :mod:`.csv_file`, :mod:`.paper`.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping, Union

from ..errors import TrajectoryError
from . import Samples
from .csv_file import CsvSpec
from .fourier import FourierSpec
from .paper import PAPER_TRAJECTORIES, PaperSpec
from .quintic import QuinticSpec

TrajectorySpec = Union[QuinticSpec, FourierSpec, CsvSpec, PaperSpec]

#: kind -> spec class (its ``from_dict`` checks the fields).
KINDS: dict[str, type] = {"quintic": QuinticSpec, "fourier": FourierSpec, "csv": CsvSpec,
                          **{name: PaperSpec for name in PAPER_TRAJECTORIES}}

SPEC_SUFFIXES = (".json", ".yaml", ".yml")
#: Largest spec file read (bytes).
MAX_SPEC_BYTES = 4 * 1024 * 1024
#: Most values a spec may hold with its YAML aliases expanded (an alias bomb is small on disk).
MAX_SPEC_VALUES = 100_000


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


def _no_constant(name: str) -> Any:
    raise TrajectoryError(f"trajectory spec: {name} is not a number JSON allows")


def _check_expanded_size(doc: Any, path: Path) -> None:
    """Refuse a document that holds itself (a recursive YAML alias) or too many values once aliases are
    expanded (a YAML "billion laughs"); shared nodes are counted once per reference, each computed once."""
    sizes: dict[int, int] = {}
    busy: set[int] = set()

    def size(node: Any) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if not isinstance(node, (Mapping, list, tuple)):
            return 1
        if key in busy:
            raise TrajectoryError(f"{path.name}: refused: a YAML alias refers to itself", path=str(path))
        busy.add(key)
        items = [x for kv in node.items() for x in kv] if isinstance(node, Mapping) else list(node)
        total = 1 + sum(size(x) for x in items)
        busy.discard(key)
        sizes[key] = total
        return total

    total = size(doc)
    if total > MAX_SPEC_VALUES:
        raise TrajectoryError(f"{path.name}: refused: {total} values once YAML aliases are expanded "
                              f"(at most {MAX_SPEC_VALUES})", path=str(path))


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
    try:
        if path.stat().st_size > MAX_SPEC_BYTES:
            raise TrajectoryError(f"{path.name}: larger than {MAX_SPEC_BYTES} bytes", path=str(path))
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise TrajectoryError(f"{path}: cannot read: {exc.strerror}", path=str(path)) from None
    except UnicodeDecodeError:
        raise TrajectoryError(f"{path.name}: not UTF-8 text", path=str(path)) from None
    if path.suffix.lower() == ".json":
        try:
            doc = json.loads(text, parse_constant=_no_constant)
        except ValueError as exc:
            raise TrajectoryError(f"{path.name}: not valid JSON: {exc}", path=str(path)) from None
        except RecursionError:
            raise TrajectoryError(f"{path.name}: refused: nested too deeply", path=str(path)) from None
    else:
        import yaml

        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise TrajectoryError(f"{path.name}: not valid YAML: {' '.join(str(exc).split())}",
                                  path=str(path)) from None
        except RecursionError:
            raise TrajectoryError(f"{path.name}: refused: nested too deeply", path=str(path)) from None
        try:
            _check_expanded_size(doc, path)
        except RecursionError:
            raise TrajectoryError(f"{path.name}: refused: nested too deeply", path=str(path)) from None
    if not isinstance(doc, Mapping):
        raise TrajectoryError(f"{path.name}: a trajectory spec is a mapping with a 'kind'", path=str(path))
    return parse_spec(doc, base_dir=path.parent)


def resolve_trajectory(trajectory: str | os.PathLike[str] | Mapping[str, Any] | TrajectorySpec) -> TrajectorySpec:
    """Whatever ``--trajectory`` (or the Python API) was given -> a typed spec.

    Raises:
        TrajectoryError: an unknown name or a file that does not exist.
    """
    if isinstance(trajectory, (QuinticSpec, FourierSpec, CsvSpec, PaperSpec)):
        return trajectory
    if isinstance(trajectory, Mapping):
        return parse_spec(trajectory)
    text = os.fspath(trajectory)
    if text in PAPER_TRAJECTORIES:
        return PaperSpec(kind=text, name=text)
    path = Path(text)
    if path.is_file():
        return load_spec(path)
    if path.suffix.lower() in (".csv", *SPEC_SUFFIXES):
        raise TrajectoryError(f"trajectory file {text!r} does not exist", path=text)
    raise TrajectoryError(f"trajectory {text!r} is neither a name ({', '.join(PAPER_TRAJECTORIES)}) nor a "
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
            kept in ``Samples.extra["warnings"]``) instead of an error.
        case: the paper's case (:class:`~dynval.paper.case.PaperCase`) for its trajectories.

    Raises:
        TrajectoryError: a bad spec, a joint missing or unknown, a limit violation, ...
    """
    spec = resolve_trajectory(trajectory)
    if isinstance(spec, PaperSpec):
        return spec.sample(robot, case=case)
    return spec.sample(robot, allow_limits=allow_limits, derivatives=derivatives)
