"""``kind: csv``: time and joint positions by joint name from a CSV file (docs/trajectory-spec.md).

::

    t,shoulder_pan_joint,shoulder_lift_joint,...     positions (rad, or m for prismatic joints)
    t,j1,j2,qd:j1,qd:j2,qdd:j1,qdd:j2                 velocities/accelerations given

Rules: a ``t`` column (s, strictly increasing, finite); every actuated joint exactly once, columns in
any order; an unknown or repeated column is an error; at least three rows. Blank lines and lines
starting with ``#`` are skipped. Where ``qd:``/``qdd:`` columns are absent they are computed from the
positions by the scheme ``derivatives`` names (:mod:`dynval.trajectories.derivatives`; ``central`` by
default); given columns are used as they are. The sampling label is the scheme's name, or ``given``
when every velocity and acceleration column is given. ``k`` in error messages is the 0-based data row.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any, Collection, Iterator, Mapping, Sequence

import numpy as np

from ..documents import read_regular_file
from ..errors import SettingsError, TrajectoryError
from ..limits import MAX_TIME, MIN_STEP, SAMPLES, beyond
from . import Samples
from .common import check_fields, check_limits, joint_samples, load_field, name_field, require
from .derivatives import SCHEMES, piecewise
from .joints import JointMap

KIND = "csv"
FIELDS = ("kind", "name", "path", "derivatives", "load")
#: Largest CSV read (bytes): a trajectory, not a data dump.
MAX_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True)
class CsvTable:
    """A parsed trajectory CSV: times (N,), and columns by header name (N,) each."""

    t: np.ndarray
    columns: Mapping[str, np.ndarray]


def _rows(text: str, *, source: str = "the CSV") -> Iterator[list[str]]:
    """The CSV's rows, without blank lines and lines starting with ``#``; any line ending (``\\n``, ``\\r\\n``,
    an old Mac's ``\\r``). What the csv module cannot read (a NUL byte) is a TrajectoryError naming ``source``."""
    reader = csv.reader(io.StringIO(text, newline=None))  # universal newlines: a lone \r ends a line too
    try:
        for r in reader:
            if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#"):
                yield r
    except csv.Error as exc:
        raise TrajectoryError(f"{source}: not a CSV file dynval can read (line {reader.line_num}: {exc})",
                              k=reader.line_num) from None


_NAME_LIKE = re.compile(r"[A-Za-z_][A-Za-z0-9_.:/-]{0,63}")


def column_label(header: Sequence[str], c: int) -> str:
    """How an error names column ``c``: its header name quoted when it looks like a name, else its number.

    A CSV may be a file a spec points at, not one the user wrote: its cells are never echoed in an error,
    and a header cell only when it is a short name (a joint, ``t``, ``qd:...``), not arbitrary text.
    """
    name = header[c]
    return repr(name) if _NAME_LIKE.fullmatch(name) else f"{c + 1} (its header is not a name)"


def _check_row_count(text: str, *, source: str) -> None:
    """Refuse more data lines than :data:`~dynval.limits.SAMPLES` allows, counted before any is parsed (line by
    line without copying the text, stopping past the limit)."""
    limit = SAMPLES.value()
    if text.count("\n") <= limit + 1:
        return
    lines, start = 0, 0
    while start < len(text):
        end = text.find("\n", start)
        end = len(text) if end < 0 else end
        line = text[start:end].strip()
        start = end + 1
        if line and not line.startswith("#"):
            lines += 1
            if lines > limit + 1:
                raise TrajectoryError(f"{source}: more than {limit:,} rows, the limit of samples ({SAMPLES.how()})",
                                      limit=limit)


def csv_header(text: str) -> list[str]:
    """The column names of a CSV text (its first row that is not blank or a comment; [] when empty)."""
    return [c.strip() for c in next(_rows(text), [])]


def parse_csv(text: str, *, source: str, time: str = "t", columns: Collection[str] | None = None,
              relative_time: bool = False, time_scale: float = 1.0) -> CsvTable:
    """Parse the CSV text; checks the shape (the time column present, numbers, >= 3 rows and at most
    :data:`~dynval.limits.SAMPLES`, times strictly increasing (a repeated time is named a duplicated sample)
    and within :data:`~dynval.limits.MAX_TIME`). No cell's content is repeated in an error (:func:`column_label`).

    Args:
        time: the time column's name (s; ``t`` in dynval's own files).
        columns: read only these columns besides the time (another tool's export may hold text columns
            dynval does not need); None: every column, each a number.
        relative_time: times as seconds after the first row, each difference taken exactly from the decimal
            text (an integer timestamp in ns since 1970 keeps its resolution, which a double does not).
        time_scale: seconds per unit of the time column (1e-9 for ns); the limits and the strict increase are
            checked on the scaled times (a scale of 1e308 overflows them, one of 1e-308 merges their steps).

    Raises:
        TrajectoryError: naming the column (``joint``) and/or the data row ``k``.
    """
    _check_row_count(text, source=source)
    rows = list(_rows(text, source=source))
    if not rows:
        raise TrajectoryError(f"{source}: the CSV is empty")
    header = [c.strip() for c in rows[0]]
    seen: set[str] = set()
    for c, name in enumerate(header):
        if not name:
            raise TrajectoryError(f"{source}: the header has an empty column name (column {c + 1})")
        if name in seen:
            raise TrajectoryError(f"{source}: column {column_label(header, c)} appears twice", joint=name, column=c)
        seen.add(name)
    if time not in header:
        raise TrajectoryError(f"{source}: no {time!r} column (time in s)")
    wanted = list(header) if columns is None else [time] + [c for c in columns if c != time]
    missing = [c for c in wanted if c not in seen]
    if missing:
        shown = ", ".join(column_label(header, c) for c in range(len(header)))
        raise TrajectoryError(f"{source}: no column {missing[0]!r} (the header has {shown})", joint=missing[0])
    index = [header.index(c) for c in wanted]
    data = rows[1:]
    if len(data) < 3:
        raise TrajectoryError(f"{source}: needs at least three samples, got {len(data)}")
    values = np.empty((len(data), len(wanted)))
    first: Decimal | None = None
    for k, row in enumerate(data):
        if len(row) != len(header):
            raise TrajectoryError(f"{source}: row k = {k} has {len(row)} cells, the header {len(header)}", k=k)
        for c, h in enumerate(index):
            cell = row[h].strip()
            try:
                if relative_time and c == 0:
                    exact = Decimal(cell)
                    first = exact if first is None else first
                    values[k, c] = float(exact - first) if exact.is_finite() else float("nan")
                else:
                    values[k, c] = float(cell)
            except (ValueError, InvalidOperation):
                raise TrajectoryError(f"{source}: column {column_label(header, h)} at k = {k} is not a number",
                                      joint=wanted[c], column=h, k=k) from None
            if not np.isfinite(values[k, c]):
                raise TrajectoryError(f"{source}: column {column_label(header, h)} is not finite at k = {k}",
                                      joint=wanted[c], column=h, k=k)
    table = {name: values[:, c] for c, name in enumerate(wanted)}
    raw = table.pop(time)
    scaled = f" (the {time!r} column times the time scale {time_scale:g})" if time_scale != 1.0 else ""
    with np.errstate(over="ignore", under="ignore"):  # checked just below
        t = raw * time_scale
    late = ~(np.abs(t) <= MAX_TIME)
    if np.any(late):
        k = int(np.argmax(late))
        raise TrajectoryError(f"{source}: t = {beyond(float(t[k]), MAX_TIME)} s at k = {k}{scaled} is beyond the "
                              f"{MAX_TIME:g} s dynval accepts", k=k)
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        what = ("a duplicated sample" if raw[k] == raw[k - 1] else "time goes back" if raw[k] < raw[k - 1]
                else f"a step too small for float64 once scaled{scaled}")
        raise TrajectoryError(f"{source}: t is not strictly increasing at k = {k} (t = {float(t[k - 1])!r} then "
                              f"{float(t[k])!r}: {what})", k=k)
    if np.any(steps < MIN_STEP):
        k = int(np.argmax(steps < MIN_STEP)) + 1
        raise TrajectoryError(f"{source}: the step from k = {k - 1} to k = {k} is {float(steps[k - 1]):.3g} s{scaled}, "
                              f"shorter than the {MIN_STEP:g} s dynval accepts", k=k)
    return CsvTable(t=t, columns=table)


def text_columns(text: str, columns: Sequence[str]) -> dict[str, list[str]]:
    """The cells of the named columns as text (stripped), data row by data row: an export's name columns
    (a ROS ``JointState``'s ``field.name0`` ...). Columns the header lacks are left out; a short row gives ""."""
    rows = _rows(text)
    header = [c.strip() for c in next(rows, [])]
    index = {c: header.index(c) for c in columns if c in header}
    out: dict[str, list[str]] = {c: [] for c in index}
    for row in rows:
        for c, i in index.items():
            out[c].append(row[i].strip() if i < len(row) else "")
    return out


def decimal_resolution(cells: Sequence[str], *, grid: bool = False) -> float:
    """The largest rounding error of a column's values as written: half a unit in the last digit its writer
    kept. A column whose cells are all the same (a joint at rest) is taken as exact (0), as is, with ``grid``,
    one of exactly equal decimal steps (sample times t0 + k dt). Otherwise a writer keeps either a fixed
    number of decimals d (every cell with as many, e.g. ``%.6f``): 0.5 * 10^-d; or a number of significant
    digits s (``%.9g``, ``%e``, Python's repr; trailing zeros may be dropped): 0.5 * 10^(e - s + 1) for a value
    of decimal exponent e, with s the most digits any cell has and an exact zero exact; the largest over the
    column. A cell that is no decimal number is left out (the column's reader names it).
    """
    values = []
    for cell in cells:
        try:
            d = Decimal(cell.strip())
        except InvalidOperation:
            continue
        if d.is_finite():
            values.append(d)
    if len(set(values)) <= 1 or (grid and len({b - a for a, b in zip(values, values[1:])}) == 1):
        return 0.0
    if len({d.as_tuple().exponent for d in values}) == 1:
        return 0.5 * 10.0 ** int(values[0].as_tuple().exponent)
    nonzero = [d for d in values if d != 0]
    digits = max(len(d.as_tuple().digits) for d in nonzero)
    return 0.5 * 10.0 ** (max(d.adjusted() for d in nonzero) - digits + 1)


def read_csv_file(path: Path) -> str:
    """The text of a CSV file (a regular file of at most :data:`MAX_BYTES`, UTF-8), its line endings made
    ``\\n`` (``\\r\\n`` and an old Mac's lone ``\\r``: the row count and the reader then see the same lines)."""
    try:
        text = read_regular_file(path, limit=MAX_BYTES, error=TrajectoryError).decode("utf-8-sig")
        return text.replace("\r\n", "\n").replace("\r", "\n") if "\r" in text else text
    except UnicodeDecodeError:
        raise TrajectoryError(f"{path.name}: not UTF-8 text", path=str(path)) from None


@dataclass(frozen=True)
class CsvSpec:
    """A CSV trajectory: ``path`` (a file; relative to the spec file when given in one), ``derivatives``
    (``central``, ``spline`` or ``paper-fd``: how missing ``qd:``/``qdd:`` columns are computed)."""

    name: str
    path: Path
    derivatives: str | None = None
    kind: str = KIND
    load: Any = None

    @classmethod
    def from_dict(cls, spec: Mapping[str, Any], *, base_dir: Path | None = None) -> "CsvSpec":
        check_fields(spec, FIELDS, kind=KIND)
        raw = require(spec, "path", kind=KIND)
        if not isinstance(raw, str) or not raw:
            raise TrajectoryError(f"{KIND} trajectory: path must be a file name", field="path")
        path = Path(raw)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        if not path.name or raw.rstrip().endswith(("/", "\\")) or path.name in (".", ".."):
            raise TrajectoryError(f"{KIND} trajectory: path {raw!r} names a folder, not a CSV file", field="path")
        scheme = spec.get("derivatives")
        if scheme is not None and scheme not in SCHEMES:
            raise TrajectoryError(f"{KIND} trajectory: unknown derivatives {scheme!r} (choose {', '.join(SCHEMES)})",
                                  field="derivatives")
        return cls(name=name_field(spec, kind=KIND, default=path.stem), path=path, derivatives=scheme,
                   load=load_field(spec))

    @classmethod
    def from_file(cls, path: Path) -> "CsvSpec":
        return cls(name=name_field({}, kind=KIND, default=Path(path).stem), path=Path(path))

    def sample(self, robot, *, allow_limits: bool = False, derivatives: str | None = None) -> dict[str, Samples]:
        """Samples from the file; ``derivatives`` (the CLI's ``--derivatives``) overrides the spec's."""
        table = parse_csv(read_csv_file(self.path), source=self.path.name)
        return samples_from_table(robot, table, name=self.name, derivatives=derivatives or self.derivatives,
                                  allow_limits=allow_limits, source=self.path.name)


def samples_from_table(robot, table: CsvTable, *, name: str, derivatives: str | None = None,
                       allow_limits: bool = False, source: str = "csv", pieces: Sequence[int] = ()
                       ) -> dict[str, Samples]:
    """One sampling of a parsed CSV on ``robot`` (module docstring); ``pieces``: the rows where a new piece
    starts (after a gap in time), each differentiated on its own (:func:`~dynval.trajectories.derivatives.piecewise`)."""
    scheme = derivatives or "central"
    if scheme not in SCHEMES:
        raise SettingsError(f"unknown derivatives scheme {scheme!r}: choose {', '.join(SCHEMES)}", scheme=scheme)
    jmap = JointMap.from_model(robot.model, robot_name=robot.name)
    header = list(table.columns)
    for c, col in enumerate(header):
        joint = col.partition(":")[2] if ":" in col else col
        if joint not in jmap.names and jmap.follower(joint) is None and (
                ":" not in col or col.partition(":")[0] in ("qd", "qdd")):
            shown = repr(joint) if _NAME_LIKE.fullmatch(joint) else f"in column {column_label(header, c)}"
            raise TrajectoryError(f"{source}: unknown joint {shown} (the robot {robot.name!r} has "
                                  f"{', '.join(jmap.names)})", joint=joint, column=c)
    positions = [c for c in header if ":" not in c]
    jmap.check_names(positions, what=f"{source}: position columns")
    given: dict[str, dict[str, np.ndarray]] = {"qd": {}, "qdd": {}}
    for col, values in table.columns.items():
        if ":" not in col:
            continue
        prefix, _, joint = col.partition(":")
        if prefix not in given:
            raise TrajectoryError(f"{source}: column {column_label(header, header.index(col))}: unknown prefix "
                                  "(qd: or qdd:)", joint=col, column=header.index(col))
        given[prefix][joint] = values
    n = len(table.t)
    theta = np.empty((n, jmap.nv))
    for j in jmap.joints:
        theta[:, j.index] = table.columns[j.name]
    k = np.arange(n)
    jmap.check_coupling(theta, {c: table.columns[c] for c in positions}, what=source, k=k)
    v, a = piecewise(table.t, theta, scheme, starts=pieces)
    for prefix, rates in (("qd", v), ("qdd", a)):
        for j in jmap.joints:
            if j.name in given[prefix]:
                rates[:, j.index] = given[prefix][j.name]
        jmap.check_coupling(rates, given[prefix], what=f"{source}: {prefix}: columns", k=k, rate=True)
    for prefix in given:  # a mimic joint's rates, once checked, are not samples of their own
        given[prefix] = {j: col for j, col in given[prefix].items() if j in jmap.names}
    all_given = len(given["qd"]) == jmap.nv and len(given["qdd"]) == jmap.nv
    sampling = "given" if all_given else scheme
    warn = check_limits(jmap, theta, v, name=name, allow=allow_limits, sampling=sampling)
    return {sampling: joint_samples(jmap, name=name, sampling=sampling, t=table.t, theta=theta, v=v, a=a,
                                    kind=KIND, derivatives="given" if all_given else scheme, warnings=tuple(warn))}


def write_csv(path: Path, t: np.ndarray, columns: Mapping[str, np.ndarray]) -> None:
    """Write a trajectory CSV (``t`` first, then the columns in the given order; floats with repr)."""
    names = ["t", *columns]
    lines = [",".join(names)]
    for k in range(len(t)):
        lines.append(",".join([repr(float(t[k]))] + [repr(float(columns[c][k])) for c in columns]))
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
