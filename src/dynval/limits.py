"""The stated limits of what dynval takes from a user, checked before any work starts.

Two kinds:

* **Sizes** (:data:`SAMPLES`, :data:`HARMONICS`, :data:`SWEEP_CASES`): how much work one input may ask
  for. Each has a default that a laptop runs in minutes, and can be raised where raising is sane, by a
  command-line option or an environment variable of the same name (the option sets the variable for the
  run, so that a sweep's worker processes see it too). A refusal says the limit and how to raise it.
* **Ranges** of physical numbers given outside the URDF (:data:`MAX_GRAVITY`, :data:`MAX_FORCE`,
  :data:`MAX_TIME`, :data:`MAX_SERVO_RATE`): finite is not enough, since products of such numbers overflow
  float64 (``--gravity 1e308,0,0`` times a mass) or make an integration endless (a servo loop at 1e8 rad/s).
  The bounds are far beyond any machine dynval is for, and below where float64 arithmetic on them fails.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Iterable

from .errors import DynvalError, SettingsError

#: Largest gravity magnitude, m/s^2 (1000 g: centrifuge tests; the paper's arm uses 9.81).
MAX_GRAVITY = 1e4
#: Largest force magnitude given as a load or the paper's RT, N.
MAX_FORCE = 1e12
#: Longest duration or latest time of a trajectory, s (~317 years: a log's Unix timestamps, 1.7e9 s in
#: 2024, fit; their float64 resolution there is 2.4e-7 s).
MAX_TIME = 1e10
#: Shortest step between two samples, s (a picosecond: no controller or simulator logs faster; a CSV's times
#: multiplied by a time scale of 1e-308 give steps whose velocities overflow float64).
MIN_STEP = 1e-12
#: Largest joint coordinate (rad or m), speed (per s) and acceleration (per s^2) of a trajectory's samples:
#: far beyond any arm, and small enough that the dynamics' products of them stay finite in float64.
MAX_COORDINATE = 1e9
MAX_SPEED = 1e6
MAX_ACCELERATION = 1e12
#: Largest servo loop rate omega_n * max(1, zeta), rad/s: beyond it the PD loop is stiffer than the
#: aba-servo integration finishes in reasonable time (measured on the paper's arm: 20 rad/s 14 s,
#: 1e4 rad/s 41 s, 1e5 rad/s > 300 s).
MAX_SERVO_RATE = 1e4


@dataclass(frozen=True)
class SizeLimit:
    """A size limit: ``default``, raised by ``option`` (CLI) or ``env`` (environment), ``unit`` as said."""

    name: str
    default: int
    option: str
    env: str
    unit: str

    def value(self) -> int:
        """The limit in force: ``$env`` when it holds a whole number >= 1, else the default."""
        value = whole_number(os.environ.get(self.env, ""))
        return value if value is not None and value >= 1 else self.default

    def check(self, count: int, *, what: str, error: type[DynvalError] = SettingsError, **data: Any) -> int:
        """``count`` if it is within the limit, else ``error`` saying the limit and how to raise it."""
        limit = self.value()
        if count > limit:
            said = f"{count:,}" if count < 10 ** 30 else f"{float(count):.3g}" if count < 1e308 else "over 1e308"
            raise error(f"{what}: {said} {self.unit} is more than the limit of {limit:,} ({self.how()})",
                        limit=limit, count=count, **data)
        return count

    def how(self) -> str:
        """How to raise the limit, for a message."""
        return f"raise it with {self.option} N or ${self.env}"

    def raise_to(self, value: int) -> None:
        """Set the limit for this process and the processes it starts (what ``option`` does)."""
        os.environ[self.env] = str(int(value))


#: Samples of one trajectory (a spec's ``samples``, a CSV's rows): every reference and method holds a few
#: arrays of this length per quantity, and series.csv one line per sample and series.
SAMPLES = SizeLimit("samples", 1_000_000, "--max-samples", "DYNVAL_MAX_SAMPLES", "samples")
#: Fourier harmonics of one joint (a spec's ``a``/``b`` lists, a random-fourier ``harmonics``): the series
#: is evaluated as (samples x harmonics) arrays.
HARMONICS = SizeLimit("harmonics", 1_000, "--max-harmonics", "DYNVAL_MAX_HARMONICS", "harmonics")
#: Cases of one sweep (the product of its grids and draws), counted before any case is built.
SWEEP_CASES = SizeLimit("sweep cases", 100_000, "--max-cases", "DYNVAL_MAX_CASES", "cases")

#: Evaluations of the dynamics by one forward-dynamics simulation (the ``aba-*`` references' solve_ivp runs, all
#: pieces together), counted as they happen: an integration that needs more (an open-loop arm diverging over a
#: long trajectory, which takes ever smaller steps) stops there and its later samples are undefined. The paper's
#: studies and the ur5/panda reaches need at most ~3,000 per simulation; one costs ~50-70 us (2R arm, Panda).
EVALUATIONS = SizeLimit("dynamics evaluations", 500_000, "--max-evaluations", "DYNVAL_MAX_EVALUATIONS",
                        "evaluations")

SIZE_LIMITS = (SAMPLES, HARMONICS, SWEEP_CASES, EVALUATIONS)


def grid_size(lengths: Iterable[int]) -> int:
    """The number of points of a grid with these axis lengths (exact integer product, no allocation)."""
    return math.prod(int(n) for n in lengths)


def beyond(value: float, limit: float) -> str:
    """``value`` (of size greater than ``limit``) with as few significant digits as show it greater:
    1.00000000000001e10 beside a limit of 1e10 is not "1e+10"."""
    for digits in (6, 10, 17):
        text = f"{float(value):.{digits}g}"
        if abs(float(text)) > limit:
            return text
    return repr(float(value))


def check_magnitude(values: Iterable[float], *, limit: float, what: str, unit: str,
                    error: type[DynvalError] = SettingsError, **data: Any) -> None:
    """Refuse a vector (or a number) whose size exceeds ``limit`` (``unit``), computed without overflow."""
    values = [float(v) for v in values]
    if not all(math.isfinite(v) for v in values):
        raise error(f"{what} must be finite numbers, got {', '.join(repr(v) for v in values)}", **data)
    size = math.hypot(*values)  # exact scaling: no overflow for any finite components
    if size > limit:
        raise error(f"{what}: {beyond(size, limit)} {unit} is beyond the {limit:g} {unit} dynval accepts", **data)


def add_options(parser, *limits: SizeLimit) -> None:
    """Add ``--max-samples N`` (etc.) for ``limits`` to an argparse parser (applied by :func:`apply_options`)."""
    for limit in limits:
        parser.add_argument(limit.option, default=None, metavar="N", dest=_dest(limit),
                            help=f"the most {limit.unit} one input may ask for (default {limit.default:,}; "
                                 f"also ${limit.env})")


def snapshot() -> dict[str, str | None]:
    """The limits' environment entries as they are now (for :func:`restore`)."""
    return {limit.env: os.environ.get(limit.env) for limit in SIZE_LIMITS}


def apply_options(args) -> None:
    """Raise the limits the parsed ``args`` give (:func:`add_options`).

    Raises:
        SettingsError: a value that is not a whole number >= 1.
    """
    for limit in SIZE_LIMITS:
        text = getattr(args, _dest(limit), None)
        if text is None:
            continue
        value = whole_number(str(text))
        if value is None or value < 1:
            raise SettingsError(f"{limit.option} must be a whole number >= 1, got {text!r}", option=limit.option)
        limit.raise_to(value)


def whole_number(text: str) -> int | None:
    """``text`` as a whole number: ``10000000``, ``10_000_000`` or ``1e7`` (a float written without a fraction:
    what a user types for a large count); None for anything else (``1.5``, ``inf``, ``ten``)."""
    text = text.strip().replace("_", "")
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        return None
    return int(value) if math.isfinite(value) and value.is_integer() else None


def restore(before: dict[str, str | None]) -> None:
    """Put the limits' environment entries back as :func:`snapshot` found them."""
    for env, value in before.items():
        if value is None:
            os.environ.pop(env, None)
        else:
            os.environ[env] = value


def _dest(limit: SizeLimit) -> str:
    return limit.option.lstrip("-").replace("-", "_")
