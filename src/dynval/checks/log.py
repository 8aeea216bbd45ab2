"""A recorded torque log against the exact inverse dynamics on its own states (``dynval check-log ROBOT LOG.csv``).

The log (CSV, read by :mod:`dynval.trajectories.csv_file`): a time column ``t`` (s), every actuated joint's
position by joint name (rad, or m for a prismatic joint), optionally ``qd:<joint>`` and ``qdd:<joint>``
(rad/s, rad/s^2), and ``tau:<joint>`` (N*m, or N): torques measured on a robot or computed by another
simulator. Another tool's column names are mapped with :class:`ColumnMap` (``--columns``): e.g. a ROS
``rostopic echo -p /joint_states`` export (``%time`` in ns, ``field.position0`` ...) or a MuJoCo script's
``qpos_0`` ... columns.

What is computed, per joint i with a ``tau:`` column:

* the residual r_i(k) = tau_log_i(k) - tau_ref_i(q, qd, qdd)(k) for each reference (``rnea``, ``lagrange``), on
  the log's own states with the study's gravity and load: the usual rows (``source`` ``log``, variant
  ``measured``, ``kind`` method; max |r| and where, RMS), and a per-joint residual figure;
* velocities and accelerations where the log gives none: by the scheme ``derivatives`` (``spline`` by default:
  the not-a-knot cubic spline through the positions, or ``central`` differences;
  :mod:`dynval.trajectories.derivatives`), piece by piece between gaps in time. Their error bound
  (:func:`~dynval.trajectories.derivatives.error_bound`, Richardson's rule on the log's own positions) is
  carried into torque, |dtau_i| <= max_k sum_j |M_ij| da_j + |dtau_i/dqd_j| dv_j (Pinocchio's RNEA
  derivatives), as each joint's error bar. A row passes when its worst |r| meets two conditions (as
  :func:`dynval.metrics.compare` judges every row): |r| <= the absolute tolerance, the larger of the study's
  (1e-6 N*m by default), that bar and :data:`~dynval.metrics.ROUNDOFF` times the scale; and |r| / scale <= the
  relative tolerance, the larger of the study's (1e-6 by default) and bar / scale, the scale being the joint's
  largest |torque| over the log (:mod:`dynval.scales`). So without ``--tolerance`` a small residual on a joint
  of small torques fails on the relative condition alone (5e-7 N*m on a joint of 2e-3 N*m is 2.5e-4 of its
  scale); ``--tolerance X`` (a measured log's noise level) is the whole criterion: |r| <= max(X, bar), no
  relative condition. The findings say which condition a joint breaks. The report also gives the scheme's true error and the bound on a noise-free test signal at the
  log's own time stamps (:func:`noise_free_check`);
* ``friction`` (``--friction viscous,coulomb``): the residual against rnea fitted by least squares per joint,
  r_i ~ fv_i qd_i + fc_i sign(qd_i), with standard errors from the fit's residual variance
  (s^2 (X^T X)^-1, s^2 = RSS / (n - p)); samples with |qd_i| below :data:`STICTION_RTOL` of its largest are left
  out of a Coulomb fit (friction at rest is set-valued). Rows of variant ``friction-removed`` then compare
  tau_log - friction with the references, and they are the ones judged.

Times: the log's steps may be unequal (the schemes take any strictly increasing times); a step longer than
:data:`GAP_FACTOR` times the median step is a gap, and the pieces on either side are differentiated apart
(each needs 5 samples); a repeated time is refused (a duplicated sample), as is time going back. Times are
taken relative to the first sample, exactly (``t`` in the report is seconds after it).

Verdict (:attr:`LogCheck.passed`): every judged row within its tolerances -> exit 0; some joint not -> 3 (the
findings say which joint, which condition - absolute or relative - by how much, where); also 3 when the references disagree among themselves (rnea
against lagrange: the check itself cannot be trusted then); bad input -> 2.
"""

from __future__ import annotations

import dataclasses
import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin

from ..errors import SettingsError, TrajectoryError
from ..metrics import ROUNDOFF, Row, Series, Tolerance
from ..quantities import generalized_force_series, joint_force_units
from ..references.rnea import joint_torques
from ..report.figures import FIGURE_SETS
from ..robots import LoadOptions, Robot, load_robot, tree_coordinates, tree_model, with_gravity
from ..settings import Load, Settings
from ..study import ReportMeta, Study, StudyRequest, study_from_samples, study_settings
from ..trajectories import Samples
from ..trajectories.csv_file import (CsvTable, csv_header, decimal_resolution, parse_csv, read_csv_file,
                                     samples_from_table, text_columns)
from ..trajectories.derivatives import error_bound, noise_gain, piecewise

#: The schemes a log's missing velocities and accelerations may be estimated with (``paper-fd``'s v_0 = 0 is
#: no estimate of a log's first velocity).
LOG_SCHEMES = ("spline", "central")
#: A step longer than this many times the median step is a gap in the log.
GAP_FACTOR = 5.0
#: Friction terms ``--friction`` may name.
FRICTION_TERMS = ("viscous", "coulomb")
#: Samples with |qd| below this fraction of the joint's largest |qd| are left out of a Coulomb fit.
STICTION_RTOL = 1e-2
#: The references a log is checked against by default.
DEFAULT_REFERENCES = ("rnea", "lagrange")
#: The figure set of a log check's report.
FIGURE_SETS["check-log"] = "dynval.checks.figures:log_jobs"


@dataclass(frozen=True)
class ColumnMap:
    """Which columns of a CSV hold time, positions, velocities, accelerations and torques.

    Each pattern names a column of joint ``{joint}`` (its URDF name) or of index ``{i}`` (0-based, in the
    robot's joint order: ``Robot.joint_names``, as the report's conventions list them); ``time_scale``
    turns the time column into seconds (1e-9 for nanoseconds). The default is dynval's own format.

    ``name``: the pattern (with ``{i}``) of columns that name the file's joints, in the file's own order (a ROS
    ``JointState``'s ``field.name{i}``: a publisher lists its joints in its own order, often not the URDF's,
    and may list other joints). With it, ``{i}`` in the other patterns is the file's index of the joint of
    that name (read from the first row; every row must name the same joints in the same order).
    """

    t: str = "t"
    q: str = "{joint}"
    qd: str = "qd:{joint}"
    qdd: str = "qdd:{joint}"
    tau: str = "tau:{joint}"
    name: str = ""
    time_scale: float = 1.0

    @classmethod
    def parse(cls, text: str | None, *, time_scale: float | None = None) -> "ColumnMap":
        """``t=%time,q=field.position{i},qd=field.velocity{i},tau=field.effort{i}`` -> a map (keys not given
        keep dynval's names).

        Raises:
            SettingsError: a key other than t, q, qd, qdd, tau, name, a joint pattern without {joint} or {i},
                a name pattern without {i}.
        """
        values: dict[str, Any] = {}
        for item in [x.strip() for x in (text or "").split(",") if x.strip()]:
            key, sep, pattern = item.partition("=")
            key, pattern = key.strip(), pattern.strip()
            if not sep or key not in ("t", "q", "qd", "qdd", "tau", "name") or not pattern:
                raise SettingsError(f"--columns: {item!r} is not KEY=COLUMN with KEY one of t, q, qd, qdd, tau, "
                                    "name", columns=text)
            if key == "name" and ("{i}" not in pattern or "{joint}" in pattern):
                raise SettingsError(f"--columns: name={pattern!r} names the file's joints by their index: put {{i}} "
                                    "in it (e.g. name=field.name{i})", columns=text)
            if key not in ("t", "name") and "{joint}" not in pattern and "{i}" not in pattern:
                raise SettingsError(f"--columns: {key}={pattern!r} names one column for every joint: put {{joint}} "
                                    "(the joint's name) or {i} (its index) in it", columns=text)
            values[key] = pattern
        if time_scale is not None:
            if not (np.isfinite(time_scale) and time_scale > 0):
                raise SettingsError(f"--time-scale must be a positive number, got {time_scale!r}")
            values["time_scale"] = float(time_scale)
        return cls(**values)

    def column(self, key: str, joint: str, index: int) -> str:
        return getattr(self, key).replace("{joint}", joint).replace("{i}", str(index))

    def file_order(self, text: str, header: Sequence[str], robot: Robot, *, source: str) -> tuple[str, ...]:
        """The joints the file names (``name``), in the file's order; () without a ``name`` pattern.

        Raises:
            TrajectoryError: no name column, a joint named twice, names that change from one row to another,
                a joint of the robot the file does not name.
        """
        if not self.name:
            return ()
        cols = list(itertools.takewhile(lambda c: c in header, (self.name.replace("{i}", str(n))
                                                                 for n in itertools.count())))
        if not cols:
            raise TrajectoryError(f"{source}: no column {self.name.replace('{i}', '0')!r} (--columns name=...)",
                                  joint=self.name)
        cells = text_columns(text, cols)
        first = tuple(cells[c][0] if cells[c] else "" for c in cols)
        for c, name in zip(cols, first):
            changed = [k for k, x in enumerate(cells[c]) if x != name]
            if changed:
                k = changed[0]
                raise TrajectoryError(f"{source}: column {c!r} names {name!r} at k = 0 and {cells[c][k]!r} at "
                                      f"k = {k}: the file's joint order changes (dynval reads one order)",
                                      joint=c, k=k)
        twice = sorted({n for n in first if first.count(n) > 1})
        if twice:
            raise TrajectoryError(f"{source}: the name columns name {twice[0]!r} twice ({', '.join(first)})",
                                  joint=twice[0])
        missing = [j for j in robot.joint_names if j not in first]
        if missing:
            raise TrajectoryError(f"{source}: {robot.name}'s joint {missing[0]!r} is not among the joints the file "
                                  f"names ({', '.join(first)})", joint=missing[0])
        return first

    def describe(self) -> dict[str, Any]:
        return {k: v for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True)
class Log:
    """A log read from its CSV: times (s after the first sample), the samples of the robot's joints, the
    torques (N, nv) of the joints that have them, and how each part was obtained."""

    name: str
    source: str
    samples: Samples
    tau: np.ndarray
    has_tau: tuple[bool, ...]
    given: tuple[str, ...]
    scheme: str | None
    pieces: tuple[int, ...]
    steps: Mapping[str, float]
    file_joints: tuple[str, ...] = ()
    resolution: Mapping[str, float] = field(default_factory=dict)


def read_log(robot: Robot, path: str | Path, *, columns: ColumnMap | None = None, derivatives: str | None = None,
             allow_limits: bool = False) -> Log:
    """Read a log (module docstring) into samples of ``robot`` and its torques.

    Raises:
        TrajectoryError: a missing column, a number that is not, a repeated time, time going back, a piece
            between gaps too short to differentiate, no torque column.
        SettingsError: an unknown scheme.
    """
    path = Path(path)
    cmap = columns or ColumnMap()
    scheme = derivatives or LOG_SCHEMES[0]
    if scheme not in LOG_SCHEMES:
        raise SettingsError(f"check-log: derivatives must be one of {', '.join(LOG_SCHEMES)}, got {scheme!r}",
                            scheme=scheme)
    text = read_csv_file(path)
    header = set(csv_header(text))
    names = robot.joint_names
    order = cmap.file_order(text, list(header), robot, source=path.name)
    index = {joint: order.index(joint) if order else i for i, joint in enumerate(names)}  # {i} in the patterns
    wanted: dict[str, str] = {}  # dynval's column name -> the file's
    for joint in names:
        wanted[joint] = cmap.column("q", joint, index[joint])
        for key, prefix in (("qd", "qd:"), ("qdd", "qdd:"), ("tau", "tau:")):
            col = cmap.column(key, joint, index[joint])
            if col in header:
                wanted[prefix + joint] = col
    file_cols = list(dict.fromkeys(wanted.values()))
    if len(file_cols) != len(wanted):
        raise TrajectoryError(f"{path.name}: --columns maps two quantities to one column", path=str(path))
    table = parse_csv(text, source=path.name, time=cmap.t, columns=file_cols, relative_time=True,
                      time_scale=cmap.time_scale)
    by_name = {mine: table.columns[theirs] for mine, theirs in wanted.items()}
    cells = text_columns(text, [cmap.t, *file_cols])
    resolution = {mine: decimal_resolution(cells[theirs]) for mine, theirs in wanted.items()}
    resolution["t"] = decimal_resolution(cells[cmap.t], grid=True) * cmap.time_scale
    t = table.t
    if not any(k.startswith("tau:") for k in by_name):
        raise TrajectoryError(f"{path.name}: no torque column (tau:<joint>, or --columns tau=PATTERN; e.g. "
                              f"{cmap.column('tau', names[0], index[names[0]])!r})", path=str(path))
    steps = np.diff(t)
    median = float(np.median(steps))
    gaps = [int(k) + 1 for k in np.nonzero(steps > GAP_FACTOR * median)[0]]
    taus = {k[4:]: v for k, v in by_name.items() if k.startswith("tau:")}
    kinematic = CsvTable(t=t, columns={k: v for k, v in by_name.items() if not k.startswith("tau:")})
    given = tuple(sorted(k for k in kinematic.columns if ":" in k))
    needs = len(given) < 2 * len(names)
    if needs:
        bounds = [0, *gaps, len(t)]
        for k0, k1 in zip(bounds[:-1], bounds[1:]):
            if k1 - k0 < 5:
                raise TrajectoryError(f"{path.name}: the samples k = {k0}..{k1 - 1} between gaps in time (a step "
                                      f"over {GAP_FACTOR:g} x the median {median:.6g} s) are too few to estimate "
                                      "velocities and accelerations (5 needed): cut them, or give qd:/qdd: columns",
                                      k=k0, path=str(path))
    # rates the log gives have no pieces to differentiate (a one-sample piece between gaps is fine then)
    samples = samples_from_table(robot, kinematic, name=path.stem, derivatives=scheme, allow_limits=allow_limits,
                                 source=path.name, pieces=gaps if needs else ())
    s = next(iter(samples.values()))
    tau = np.zeros((len(t), robot.nv))
    has = []
    for i, joint in enumerate(names):
        has.append(joint in taus)
        if joint in taus:
            tau[:, i] = taus[joint]
    return Log(name=path.stem, source=path.name, samples=s, tau=tau, has_tau=tuple(has), given=given,
               scheme=scheme if needs else None, pieces=tuple(gaps),
               steps={"min": float(steps.min()), "median": median, "max": float(steps.max())}, file_joints=order,
               resolution=resolution)


# --------------------------------------------------------------------------------------------------
# The derivative estimate's error, in torque
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class DerivativeBound:
    """The error bound of the velocities (rad/s or m/s) and accelerations per joint - estimated: the scheme's
    own error plus the file's rounding of the positions passed on by the scheme; given: the column's rounding -
    and the torque bound they give per joint (N*m or N), with the positions' and the torques' own rounding.

    Attributes:
        resolution: per joint, the rounding of its position column as written (rad or m,
            :func:`~dynval.trajectories.csv_file.decimal_resolution`). gain: the scheme's noise gain
            (:func:`~dynval.trajectories.derivatives.noise_gain`; 1/s, 1/s^2), (0, 0) when nothing is estimated.
    """

    velocity: np.ndarray
    acceleration: np.ndarray
    torque: np.ndarray
    resolution: np.ndarray
    gain: tuple[float, float] = (0.0, 0.0)


def derivative_bound(robot: Robot, log: Log, *, settings: Settings) -> DerivativeBound:
    """The bound of the log's derivatives and, through the RNEA derivatives at every sample, the torque error
    they can make: max_k sum_j |M_ij| da_j + |dtau_i/dqd_j| dv_j + |dtau_i/dq_j| dq_j, plus the torque column's
    own rounding. da, dv: where estimated, Richardson's bound (:func:`error_bound`) plus the noise gain times
    the position column's rounding dq and the time column's rounding times max |qd|; where given, that
    column's rounding."""
    nv = robot.nv
    s = log.samples
    names = robot.joint_names
    res = log.resolution
    dq = np.array([res.get(j, 0.0) for j in names])
    dtau = np.array([res.get(f"tau:{j}", 0.0) for j in names])
    dv, da = np.zeros(nv), np.zeros(nv)
    gain = (0.0, 0.0)
    if log.scheme is not None:
        dv, da = error_bound(s.t, s.theta, log.scheme, starts=log.pieces)
        gain = noise_gain(s.t, log.scheme, starts=log.pieces)
        # a time stamp off by dt puts its position off the curve by qd dt: a position error like the rounding's
        moved = dq + res.get("t", 0.0) * np.abs(s.v).max(axis=0)
        dv, da = dv + gain[0] * moved, da + gain[1] * moved
    for i, joint in enumerate(names):
        if f"qd:{joint}" in log.given:
            dv[i] = res.get(f"qd:{joint}", 0.0)
        if f"qdd:{joint}" in log.given:
            da[i] = res.get(f"qdd:{joint}", 0.0)
    if not (dv.any() or da.any() or dq.any()):
        return DerivativeBound(dv, da, dtau, dq, gain)
    tree = tree_model(robot)  # Pinocchio's RNEA derivatives do not take mimic joints: through the tree, S^T (.) S
    q, v, a, select = tree_coordinates(robot, tree, s.q, s.v, s.a)
    model = with_gravity(tree, settings.gravity_vector)
    data = model.createData()
    rotor = np.diag(np.asarray(robot.model.armature, dtype=float)) if robot.mimics else 0.0
    bound = np.zeros(nv)
    for k in range(s.n):
        pin.computeRNEADerivatives(model, data, q[k], v[k], a[k])
        mass = np.triu(data.M) + np.triu(data.M, 1).T
        mass, dtau_dv, dtau_dq = (mass, data.dtau_dv, data.dtau_dq) if not robot.mimics else \
            (select.T @ mass @ select + rotor, select.T @ data.dtau_dv @ select, select.T @ data.dtau_dq @ select)
        bound = np.maximum(bound, np.abs(mass) @ da + np.abs(dtau_dv) @ dv + np.abs(dtau_dq) @ dq)
    return DerivativeBound(dv, da, bound + dtau, dq, gain)


def noise_free_check(log: Log) -> list[dict[str, Any]]:
    """The scheme and its bound on a noise-free test signal at the log's own time stamps, per joint whose
    derivatives are estimated: x(t) = A sin(w t + 0.3) with A half the joint's range in the log and w its
    typical frequency, sqrt(rms(qdd) / rms(q - mean q)) of the estimates (at most a quarter of the Nyquist
    frequency of the median step). Returns per joint: A, w, the scheme's true largest error of qd and qdd
    there, and the bound :func:`error_bound` gives for it (it should not be smaller)."""
    if log.scheme is None:
        return []
    s = log.samples
    theta = s.theta
    out = []
    for i, joint in enumerate(s.joint_names):
        x = theta[:, i]
        spread = float(np.sqrt(np.mean((x - x.mean()) ** 2)))
        if spread == 0.0:
            continue
        amp = max(float(x.max() - x.min()) / 2.0, spread)
        omega = float(np.sqrt(np.sqrt(np.mean(s.a[:, i] ** 2)) / spread))
        omega = min(omega, np.pi / (4.0 * log.steps["median"])) or 1.0
        signal = amp * np.sin(omega * s.t + 0.3)
        v_true = amp * omega * np.cos(omega * s.t + 0.3)
        a_true = -amp * omega**2 * np.sin(omega * s.t + 0.3)
        v_est, a_est = piecewise(s.t, signal, log.scheme, starts=log.pieces)
        bv, ba = error_bound(s.t, signal[:, None], log.scheme, starts=log.pieces)
        out.append({"joint": joint, "amplitude": amp, "omega": omega,
                    "qd_error": float(np.abs(v_est - v_true).max()), "qd_bound": float(bv[0]),
                    "qdd_error": float(np.abs(a_est - a_true).max()), "qdd_bound": float(ba[0])})
    return out


# --------------------------------------------------------------------------------------------------
# Friction
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class FrictionFit:
    """The least-squares fit of one joint's residual r ~ fv qd + fc sign(qd).

    Attributes:
        joint: the joint's name. terms: the terms fitted (``viscous``, ``coulomb``).
        coefficients, standard_errors: per term (viscous N*m*s/rad or N*s/m; Coulomb N*m or N).
        used: the samples the fit used (bool, (N,)). rms_before, rms_after: RMS residual over them.
    """

    joint: str
    terms: tuple[str, ...]
    coefficients: tuple[float, ...]
    standard_errors: tuple[float, ...]
    used: np.ndarray = field(repr=False)
    rms_before: float = 0.0
    rms_after: float = 0.0

    def friction(self, qd: np.ndarray) -> np.ndarray:
        """The fitted friction torque at velocities qd."""
        out = np.zeros_like(np.asarray(qd, dtype=float))
        for term, c in zip(self.terms, self.coefficients):
            out += c * (qd if term == "viscous" else np.sign(qd))
        return out

    def describe(self, unit: str) -> dict[str, Any]:
        per = "N*s/m" if unit == "N" else "N*m*s/rad"
        return {"joint": self.joint, "samples": int(self.used.sum()), "rms_before": self.rms_before,
                "rms_after": self.rms_after,
                **{f"{term}": {"value": c, "standard_error": se, "unit": per if term == "viscous" else unit}
                   for term, c, se in zip(self.terms, self.coefficients, self.standard_errors)}}


def fit_friction(joint: str, residual: np.ndarray, qd: np.ndarray, terms: Sequence[str]) -> FrictionFit:
    """Fit r ~ sum of the terms (module docstring) by least squares, with standard errors.

    Raises:
        TrajectoryError: fewer samples than terms + 1 where the joint moves.
    """
    qd = np.asarray(qd, dtype=float)
    residual = np.asarray(residual, dtype=float)
    top = float(np.abs(qd).max()) if len(qd) else 0.0
    used = np.abs(qd) > STICTION_RTOL * top if "coulomb" in terms else np.ones(len(qd), dtype=bool)
    used &= top > 0
    p = len(terms)
    if int(used.sum()) <= p:
        raise TrajectoryError(f"check-log: joint {joint!r} moves at {int(used.sum())} samples, too few to fit "
                              f"{', '.join(terms)} friction", joint=joint)
    X = np.stack([qd[used] if t == "viscous" else np.sign(qd[used]) for t in terms], axis=1)
    y = residual[used]
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    rss = float(np.sum((y - X @ coef) ** 2))
    cov = rss / (len(y) - p) * np.linalg.inv(X.T @ X)
    return FrictionFit(joint=joint, terms=tuple(terms), coefficients=tuple(float(c) for c in coef),
                       standard_errors=tuple(float(np.sqrt(max(c, 0.0))) for c in np.diag(cov)), used=used,
                       rms_before=float(np.sqrt(np.mean(y**2))), rms_after=float(np.sqrt(rss / len(y))))


# --------------------------------------------------------------------------------------------------
# The log as a method of a study
# --------------------------------------------------------------------------------------------------

#: The log's method id (the ``source`` of its rows).
LOG_SOURCE = "log"


@dataclass(frozen=True, eq=False)
class LogTorques:
    """The log's torques as a method (``source`` ``log``): variant ``measured``, and ``friction-removed``
    (tau_log minus the fitted friction; undefined where a Coulomb fit left the sample out) when fitted. Each
    joint's series carries the derivative estimate's torque bound as its error bar."""

    log: Log
    bar: np.ndarray
    fits: tuple[FrictionFit | None, ...] = ()
    id: str = LOG_SOURCE
    title: str = "the log's torques"
    outputs: frozenset[str] = frozenset({"tau"})

    @property
    def sampling(self) -> str:
        return self.log.samples.sampling

    @property
    def variants(self) -> tuple[str, ...]:
        return ("measured", "friction-removed") if self.fits else ("measured",)

    def run(self, robot: Robot, samples: Samples, *, variant: str, settings: Settings) -> list[Series]:
        units = joint_force_units(robot.model)
        tau = self.log.tau.copy()
        defined = np.ones((samples.n, robot.nv), dtype=bool)
        if variant == "friction-removed":
            for i, fit in enumerate(self.fits):
                if fit is not None:
                    tau[:, i] -= fit.friction(samples.v[:, i])
                    if "coulomb" in fit.terms:
                        defined[:, i] = fit.used
        out = []
        for i, series in enumerate(generalized_force_series(samples, tau, source=self.id, variant=variant,
                                                            units=units)):
            if not self.log.has_tau[i]:
                continue
            note = ""
            if self.bar[i] > 0:
                note = (f"error bar {self.bar[i]:.3g} {units[i]}: the torque the {self.log.scheme} estimate of "
                        "velocities and accelerations can make (the log block's derivative bound)")
            why = ("" if defined[:, i].all() else
                   f"Coulomb friction is set-valued where |qd| < {STICTION_RTOL:g} x its largest: not compared")
            out.append(dataclasses.replace(series, defined=defined[:, i], why_undefined=why,
                                           tolerance=float(self.bar[i]) if self.bar[i] > 0 else None, row_note=note))
        return out


@dataclass(frozen=True, eq=False)
class LogCheck:
    """What ``dynval check-log`` found: the study (rows, series, the report's meta) and whether every joint's
    judged residual is within its tolerance."""

    study: Study
    log: Log
    bound: DerivativeBound
    fits: tuple[FrictionFit | None, ...]
    judged: tuple[Row, ...]

    @property
    def passed(self) -> bool:
        return all((r.verdict_where_defined or r.verdict) == "pass" for r in self.judged)


def check_log(robot: str | Path | Robot, log_path: str | Path, *, columns: ColumnMap | None = None,
              derivatives: str | None = None, tolerance: float | None = None, friction: Sequence[str] = (),
              references: Sequence[str] | None = None, gravity: Sequence[float] | str | None = None,
              load: Load | str | None = None, allow_limits: bool = False, load_options: LoadOptions | None = None,
              argv: Sequence[str] | None = None) -> LogCheck:
    """Check a torque log against the references on its own states (module docstring).

    Args:
        robot: a robot name, URDF path or loaded Robot. log_path: the CSV.
        columns: another tool's column names (:class:`ColumnMap`). derivatives: ``spline`` or ``central``.
        tolerance: the residual a joint may have (N*m, or N for a prismatic joint); default the study's torque
            tolerance (:class:`~dynval.metrics.Tolerance`). A measured log needs its noise level.
        friction: terms to fit (``viscous``, ``coulomb``). references: default ``rnea``, ``lagrange``.
        gravity, load, load_options: as ``dynval validate`` takes them. argv: the command's words for the report.

    Raises:
        DynvalError: a bad robot, log or option (one line naming it).
    """
    friction = tuple(friction)
    bad = [t for t in friction if t not in FRICTION_TERMS]
    if bad or len(set(friction)) != len(friction):
        raise SettingsError(f"--friction takes {', '.join(FRICTION_TERMS)} (each once), got {', '.join(friction)}",
                            friction=friction)
    if tolerance is not None and not (np.isfinite(tolerance) and tolerance >= 0):
        raise SettingsError(f"--tolerance must be a number >= 0 (N*m), got {tolerance!r}")
    robot = robot if isinstance(robot, Robot) else load_robot(robot, **(load_options or LoadOptions()).kwargs())
    if robot.closures:
        raise SettingsError(f"check-log: {robot.name} has loop closures; a log of a closed-loop arm is not supported "
                            "yet (its actuator forces need the constraint reference)")
    base = Tolerance()
    # a stated residual (the log's noise, N*m or N) is the whole criterion: no relative condition on top
    tol = Tolerance(torque=tolerance, force=tolerance, relative=None) if tolerance is not None else base
    request = StudyRequest(robot=robot, trajectory=None, gravity=gravity, load=load, tolerance=tol)
    settings = study_settings(robot, request)
    log = read_log(robot, log_path, columns=columns, derivatives=derivatives, allow_limits=allow_limits)
    samples = log.samples
    bound = derivative_bound(robot, log, settings=settings)
    fits: list[FrictionFit | None] = []
    if friction:
        ok = samples.a_defined
        tau_rnea = joint_torques(robot, samples.q, samples.v, np.where(ok[:, None], samples.a, 0.0),
                                 settings=settings)
        for i, joint in enumerate(robot.joint_names):
            fits.append(fit_friction(joint, log.tau[:, i] - tau_rnea[:, i], samples.v[:, i], friction)
                        if log.has_tau[i] else None)
    method = LogTorques(log=log, bar=bound.torque, fits=tuple(fits))
    words = list(argv) if argv is not None else ["check-log", robot.source, log.source]
    study = study_from_samples(robot, {samples.sampling: samples}, settings=settings, methods=[method],
                               references=list(references or DEFAULT_REFERENCES), tolerance=tol,
                               command=" ".join(["dynval", *words]))
    judged_variant = method.variants[-1]
    judged = tuple(r for r in study.rows if r.kind == "method" and r.source == LOG_SOURCE
                   and r.variant == judged_variant)
    rows = tuple(_with_time(r, samples) for r in study.rows)
    meta = _meta(robot, log, bound, tuple(fits), judged, settings=settings, tol=tol, columns=columns or ColumnMap(),
                 friction=friction)
    study = dataclasses.replace(study, rows=rows, meta=meta)
    judged = tuple(r for r in rows if r.kind == "method" and r.source == LOG_SOURCE and r.variant == judged_variant)
    return LogCheck(study=study, log=log, bound=bound, fits=tuple(fits), judged=judged)


def _with_time(row: Row, samples: Samples) -> Row:
    """The row with ``t_at_max`` (s after the log's first sample) beside ``k_at_max``."""
    if row.k_at_max is None:
        return row
    return dataclasses.replace(row, extra={**row.extra, "t_at_max": float(samples.t[int(row.k_at_max)])})


_JOINT = re.compile(r"tau(\d+)")


def _verdict_convention(tol: Tolerance) -> str:
    """The report's sentence on when a joint's row passes (the conditions :func:`dynval.metrics.compare` applies)."""
    if tol.relative is None:
        return (f"A joint passes when its worst |residual| <= its tolerance: the larger of {tol.torque:.3g} N*m "
                f"({tol.force:.3g} N for a prismatic joint; --tolerance) and its error bar; no relative condition.")
    return (f"A joint passes when its worst |residual| meets both conditions: <= its absolute tolerance, the largest "
            f"of {tol.torque:.3g} N*m ({tol.force:.3g} N for a prismatic joint), its error bar and {ROUNDOFF:g} of "
            f"its scale; and <= {tol.relative:.3g} of its scale (or its error bar / scale, if larger), the scale being "
            "the joint's largest |torque| over the log (a row's `scale`, floored as dynval.scales says). A joint "
            "of small torques can fail on the relative condition alone; --tolerance N*m judges on the absolute "
            "one only.")


def _residual_finding(r: Row, *, where: str, own: float, bar: float) -> str:
    """What a judged row's verdict rests on, in words: a row passes when its worst |residual| is within both its
    absolute tolerance ``r.tolerance`` (unit of the row) and, when it has one, its relative tolerance
    ``r.rel_tolerance`` (a fraction of ``r.scale``: the joint's largest |torque| over the log, floored as
    :mod:`dynval.scales` says; see :func:`dynval.metrics.compare`). A failing row names the condition(s) it breaks and by how much (never a
    negative overshoot: a row may fail on the relative condition alone). ``own``: the study's absolute
    tolerance of the unit; ``bar``: the joint's error bar (derivative estimates and the file's rounding), which
    with :data:`~dynval.metrics.ROUNDOFF` times the scale may have raised the absolute tolerance above ``own``."""
    unit, worst = r.unit, float(r.max_abs_error)
    absolute = f"{r.tolerance:.3g} {unit}"
    if r.tolerance > own:  # raised: say by what
        floor = ROUNDOFF * r.scale if r.scale is not None and r.rel_tolerance is not None else 0.0
        why = ("its error bar from the derivative estimates and the file's rounding" if bar >= floor else
               f"{ROUNDOFF:g} of its scale, float64's round-off at this size")
        absolute += f" ({why}; the study's is {own:.3g} {unit})"
    relative = (None if r.rel_tolerance is None or r.scale is None or r.max_rel_error is None else
                f"{r.rel_tolerance:.3g} of its scale {r.scale:.3g} {unit}")
    tail = f" at {where}, RMS {r.rms_error:.3g} {unit}"
    if (r.verdict_where_defined or r.verdict) == "pass":
        allowed = f"its tolerance {absolute}" + (f" and {relative}" if relative else "")
        return f"within {allowed}: worst |residual| {worst:.3g} {unit}" + tail
    over_abs = worst > r.tolerance
    over_rel = relative is not None and float(r.max_rel_error) > float(r.rel_tolerance)
    if over_abs and not over_rel:
        return (f"BEYOND its tolerance {absolute}: worst |residual| {worst:.3g} {unit}{tail}, "
                f"{worst - r.tolerance:.3g} {unit} over" + (f" (within {relative})" if relative else ""))
    if over_rel and not over_abs:
        return (f"BEYOND its relative tolerance {relative}: worst |residual| {worst:.3g} {unit} is "
                f"{r.max_rel_error:.3g} of the scale{tail} (within its absolute tolerance {absolute})")
    if over_abs:  # both
        return (f"BEYOND its tolerance {absolute} and its relative tolerance {relative}: worst |residual| "
                f"{worst:.3g} {unit} ({r.max_rel_error:.3g} of the scale){tail}, {worst - r.tolerance:.3g} {unit} "
                "over the absolute one")
    return f"BEYOND its tolerance ({r.note or 'some samples undefined'}): worst |residual| {worst:.3g} {unit}" + tail


def _meta(robot: Robot, log: Log, bound: DerivativeBound, fits: tuple[FrictionFit | None, ...],
          judged: Sequence[Row], *, settings: Settings, tol: Tolerance, columns: ColumnMap,
          friction: Sequence[str]) -> ReportMeta:
    names = robot.joint_names
    units = joint_force_units(robot.model)
    s = log.samples
    findings = []
    for r in sorted(judged, key=lambda r: (int(_JOINT.fullmatch(r.quantity).group(1)), r.reference)):
        i = int(_JOINT.fullmatch(r.quantity).group(1)) - 1
        if r.max_abs_error is None:
            findings.append(f"{names[i]} ({r.quantity}) against {r.reference}: no sample compared ({r.note})")
            continue
        where = f"k = {r.k_at_max} (t = {float(s.t[r.k_at_max]):.6g} s)"
        findings.append(f"{names[i]} ({r.quantity}) against {r.reference}: "
                        + _residual_finding(r, where=where, own=tol.for_unit(r.unit), bar=float(bound.torque[i])))
    block: dict[str, Any] = {
        "file": log.source, "columns": columns.describe(), "joints_with_torque":
            [n for n, has in zip(names, log.has_tau) if has],
        "given": list(log.given), "time_steps": dict(log.steps), "gaps_after_k": [k - 1 for k in log.pieces],
        **({"file_joint_order": list(log.file_joints)} if log.file_joints else {}),
        "derivatives": {"scheme": log.scheme or "given", "bound": [
            {"joint": n, "qd": float(bound.velocity[i]), "qdd": float(bound.acceleration[i]),
             "torque": float(bound.torque[i]), "torque_unit": units[i], "q_resolution": float(bound.resolution[i]),
             "tau_resolution": float(log.resolution.get(f"tau:{n}", 0.0))} for i, n in enumerate(names)],
            "noise_gain": {"qd": bound.gain[0], "qdd": bound.gain[1]},
            "t_resolution": float(log.resolution.get("t", 0.0)),
            "test_signal": noise_free_check(log)},
        "tolerance": {"torque": tol.torque, "force": tol.force},
        "judged": "friction-removed" if friction else "measured",
        "passed": all((r.verdict_where_defined or r.verdict) == "pass" for r in judged),
    }
    if friction:
        block["friction"] = [f.describe(units[i]) for i, f in enumerate(fits) if f is not None]
    q_res = [log.resolution.get(n, 0.0) for n in names]
    tau_res = [log.resolution.get(f"tau:{n}", 0.0) for n in names]
    conventions = (
        "Residual = the log's torque - the reference's torque on the log's own states (q, qd, qdd), with the "
        "settings' gravity and load; `log` `measured`: the log as written"
        + ("; `log` `friction-removed`: minus the fitted friction (the rows judged)." if friction else "."),
        "Times: s after the log's first sample. Velocities and accelerations: "
        + ("given by the log." if log.scheme is None else
           f"`{log.scheme}` (dynval.trajectories.derivatives) where the log gives none"
           + (f", piece by piece between the gaps after k = {', '.join(str(k - 1) for k in log.pieces)}"
              if log.pieces else "")
           + "; a joint's error bar is the torque their error bound can make (Richardson's rule, plus the "
             "file's rounding of the positions as the scheme magnifies it; the log block's derivatives.bound).")
        + (f" The file's rounding (half a unit in the last digit written) enters each joint's error bar: positions "
           f"up to {max(q_res):.3g} rad or m, times {log.resolution.get('t', 0.0):.3g} s, torques up to "
           f"{max(tau_res):.3g} N*m or N." if max(q_res + tau_res) > 0 else ""),
        _verdict_convention(tol),
    ) + ((f"The file names its joints in its own order ({', '.join(log.file_joints)}): each joint's columns are "
          "read by its name there.",) if log.file_joints else ())
    return ReportMeta(title=f"dynval check-log: {robot.name}, {log.source}", conventions=conventions,
                      figure_set="check-log", findings=tuple(findings), blocks={"log": block})
