"""The paper's Method 2, "finite differences" (section 2.2, eqs. 2-5), vectorized over samples.

Conventions: the paper's *absolute* link angles phi1, phi2 (rad, against the world x-axis), their
speeds omega (rad/s) and accelerations eps (rad/s^2); plane x-y, A = (0, 0), gravity -g*cg along y,
RT (N) a -y force at C. Lengths m, masses kg, forces N. FV = 1/dt of the samples (1/s; the paper's 50).

The premise (eqs. 2-3)
----------------------
Eq. 2 balances the inertia forces of both links (F^i = -m*a_S, the weight -m*g*cg included in y, as
in Appendix step 6) against RT, for the *whole* mechanism, with no force at the base joint A:

    sum Fx:  F^ix_S1 + F^ix_S2 = 0,        sum Fy:  F^iy_S1 + F^iy_S2 - RT = 0.

With a_S1 = AS1*(..), a_S2 = a_B + BS2*(..) this is eq. 3 (checked symbolically in
tests/test_method2.py), written E(phi) * eps = r(phi, omega):

    [ A1*s1   B2*s2] [eps1]   [ -A1*c1*w1^2 - B2*c2*w2^2     ]
    [-A1*c1  -B2*c2] [eps2] = [ G - A1*s1*w1^2 - B2*s2*w2^2  ]

with A1 = m1*AS1 + m2*AB (kg*m), B2 = m2*BS2 (kg*m), G = (m1 + m2)*g*cg + RT (N), s_i = sin phi_i,
c_i = cos phi_i. Eq. 3 as printed has (m1 + m2)*g without cg (it is the cg = 1 case; eq. 5 has
g*cg). det E = A1*B2*sin(phi2 - phi1): eq. 3 is singular where the arm is stretched or folded.
Physically eq. 2 says the reaction at A is zero: the centre of mass would then fall freely with
acceleration -(g*cg + RT/(m1 + m2)) along y, which a pinned arm cannot do. This method emits that
assumption as ``RAx = RAy = 0`` so that the rows against ``rnea`` say how far it is from the truth.

Eq. 5 and its brackets
----------------------
Eq. 4 sets omega_d = omega + d_omega and eps_d = (d_omega/d_phi)*omega ~= FV*d_omega. Substituting
omega -> omega + d_omega in eq. 3 (dropping d_omega^2) and eps -> FV*d_omega gives a linear 2x2
system in (d_omega1, d_omega2); Cramer's rule gives d_omega_i = N_i/n_i with (our reading of the
printed eq. 5):

    N1 = w1^2*A1*[c1*(2*w2*s2 - FV*c2) - s1*(2*w2*c2 + FV*s2)]
         + m2*S2*w2^2*[c2*(2*w2*s2 - FV*c2) - s2*(2*w2*c2 + FV*s2)]
         + G*(2*w2*c2 + FV*s2)
    n1 = A1*[(2*w1*c1 + FV*s1)*(FV*c2 - 2*w2*s2) + (2*w1*s1 - FV*c1)*(2*w2*c2 + FV*s2)]
    N2 = w1^2*A1*[c1*(2*w1*s1 - FV*c1) - s1*(2*w1*c1 + FV*s1)]
         + m2*S2*w2^2*[c2*(2*w1*s1 - FV*c1) - s2*(2*w1*c1 + FV*s1)]
         + G*(2*w1*c1 + FV*s1)
    n2 = m2*S2*[(2*w2*c2 + FV*s2)*(FV*c1 - 2*w1*s1) + (2*w2*s2 - FV*c2)*(2*w1*c1 + FV*s1)]

Readings of the print: the bracket of the second term of N1 (resp. N2) opens "[c2*(2*w2*s2 - FV*c2"
and never closes; we close it right after FV*c2 (resp. FV*c1), the only place that makes eq. 5 agree
with the derivation. "(m1*s1 + m2*AB)" has s1 = the distance S1 = AS1 (elsewhere s1 = sin phi1),
and "m2*s2" in N2 and n2 is m2*S2 with S2 = BS2. Eq. 3's "l1" is AB. The speeds inside N and n are
the samples' omega (the linearization point of eq. 4), in every variant, as printed. n1 = -det/B2
and n2 = det/A1 for the system's determinant det, so both vanish together.

The variants (``Method2Variant``; its ``str`` is the schema's variant name)
---------------------------------------------------------------------------
* ``omega``: omega^D = omega + d_omega (eq. 4);
* ``omega-mean``: omega^D = omega_m + d_omega (eq. 5) with omega_m the paper's "average speed",
  read as the Appendix's med() of Method 1: the midrange (max + min)/2 over all samples, k = 0
  included (eq. 5 and eq. 1 use the same symbol omega_1m);
* ``omega-mean-no-k0``: the same midrange without the first sample (on the paper's backward
  differences all speeds are 0 at k = 0);
* ``omega-mean-time``: omega_m = the time mean, the arithmetic mean of the uniformly spaced samples
  (k = 0 included), as Method 1's ``mean``.

eps^D is the backward difference of omega^D, eps^D_0 = 0 (as the paper does for Method 1 and
eq. 17), not eq. 4's FV*d_omega (kept internally as ``eps_eq4``).

Undefined samples (never NaN): where n1 = 0, n2 = 0, or the system's condition number exceeds
:data:`COND_MAX`, d_omega does not exist; omega^D is undefined there and eps^D there and at the next
sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..blocks import blocks
from ..coordinates import relative_to_absolute
from ..errors import NotApplicableError, SettingsError, TrajectoryError
from ..metrics import Series
from ..quantities import world_force_series
from ..robots import Robot
from ..settings import Settings
from ..trajectories import Samples
from .planar2r import Planar2R, planar_loads

#: A linear 2x2 system with a larger condition number counts as singular.
COND_MAX = 1e10

BASES = ("mean", "inst")
AVGS = ("midrange", "midrange-no-k0", "mean")
_NAMES = {("mean", "midrange"): "omega-mean", ("mean", "midrange-no-k0"): "omega-mean-no-k0",
          ("mean", "mean"): "omega-mean-time", ("inst", "midrange"): "omega"}


@dataclass(frozen=True)
class Method2Variant:
    """One reading: ``base`` ``mean`` (omega_m + d_omega, eq. 5) or ``inst`` (omega + d_omega, eq. 4);
    ``avg`` how omega_m is taken (``midrange``, ``midrange-no-k0``, ``mean``; unused for ``inst``)."""

    base: str
    avg: str = "midrange"

    def __post_init__(self) -> None:
        if self.base not in BASES:
            raise SettingsError(f"method2: unknown base {self.base!r} (choose {', '.join(BASES)})", base=self.base)
        if self.avg not in AVGS:
            raise SettingsError(f"method2: unknown average {self.avg!r} (choose {', '.join(AVGS)})", avg=self.avg)
        if self.base == "inst" and self.avg != "midrange":
            raise SettingsError("method2: the `omega` variant takes no average", avg=self.avg)

    def __str__(self) -> str:
        return _NAMES[(self.base, self.avg)]

    @classmethod
    def parse(cls, name: str) -> "Method2Variant":
        for (base, avg), label in _NAMES.items():
            if label == name:
                return cls(base, avg)
        raise SettingsError(f"method2: unknown variant {name!r} (choose {', '.join(VARIANTS)})", variant=name)


VARIANTS = tuple(_NAMES.values())

#: The readings and findings the report states (the paper preset adds them to its conventions).
REPORT_NOTES = (
    "Method 2 (eq. 5) as read here: the unclosed bracket of the second term of N1 (N2) closes right after "
    "FV*c2 (FV*c1); in (m1*s1 + m2*AB) s1 is the distance AS1, and m2*s2 in N2, n2 is m2*BS2. With this "
    "reading eq. 5 is exactly Cramer's rule on eq. 3 linearized (omega -> omega + d_omega, d_omega^2 "
    "dropped, eps -> FV*d_omega), as the tests check with sympy; closing the bracket at the end of the "
    "term, or s1 = sin(phi1), does not give Cramer's rule. N and n take the samples' omega.",
    "Method 2 variants: `omega` = omega + d_omega (eq. 4); `omega-mean` = omega_m + d_omega (eq. 5) with "
    "omega_m the Appendix's med(), the midrange (max + min)/2 over all samples; `omega-mean-no-k0` the "
    "midrange without k = 0; `omega-mean-time` the time mean of the samples. eps^D = backward difference "
    "of omega^D (eps^D_0 = 0), not eq. 4's FV*d_omega.",
    "Eq. 3 is eq. 2 written out (checked symbolically), except that it prints (m1 + m2)*g where eq. 5 "
    "has (m1 + m2)*g*cg: eq. 3 is the cg = 1 case. Eq. 2 balances inertia forces, weights and RT without "
    "the reaction at A, i.e. it assumes RA = 0 (method2's RAx, RAy rows against `rnea` measure that), "
    "while the paper's own Appendix step 6 computes a non-zero RA. Taken at its word (the `premise` "
    "reference) eq. 2 makes the centre of mass fall freely at g*cg + RT/(m1 + m2).",
    f"Method 2 marks a sample undefined where its 2x2 system's condition number exceeds {COND_MAX:g}.",
)


def eq3_coefficients(p: Planar2R, *, gy: float, rt: float) -> tuple[float, float, float]:
    """(A1, B2, G): A1 = m1*AS1 + m2*AB, B2 = m2*BS2 (kg*m); G = (m1 + m2)*g*cg + RT (N), g*cg = -gy."""
    return p.m1 * p.as1 + p.m2 * p.ab, p.m2 * p.bs2, -(p.m1 + p.m2) * gy + rt


def eq3_system(phi: np.ndarray, omega: np.ndarray, coeffs: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 3 as E(phi) @ eps = r(phi, omega): E (N, 2, 2) in kg*m, r (N, 2) in N."""
    a1, b2, g = coeffs
    c1, s1 = np.cos(phi[:, 0]), np.sin(phi[:, 0])
    c2, s2 = np.cos(phi[:, 1]), np.sin(phi[:, 1])
    w1s, w2s = omega[:, 0] ** 2, omega[:, 1] ** 2
    E = np.empty((len(phi), 2, 2))
    E[:, 0, 0], E[:, 0, 1] = a1 * s1, b2 * s2
    E[:, 1, 0], E[:, 1, 1] = -a1 * c1, -b2 * c2
    r = np.stack([-a1 * c1 * w1s - b2 * c2 * w2s, g - a1 * s1 * w1s - b2 * s2 * w2s], axis=1)
    return E, r


def cond_2x2(M: np.ndarray) -> np.ndarray:
    """2-norm condition numbers of a stack of 2x2 matrices (N, 2, 2), closed form; inf where singular.

    sigma_max^2 + sigma_min^2 = |M|_F^2 and sigma_max*sigma_min = |det M| give
    cond = (F + sqrt(F^2 - 4 D^2)) / (2 D) with F = |M|_F^2, D = |det M|.
    """
    F = np.sum(M**2, axis=(1, 2))
    D = np.abs(M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0])
    num = F + np.sqrt(np.maximum(F**2 - 4.0 * D**2, 0.0))
    out = np.full(len(M), np.inf)
    np.divide(num, 2.0 * D, out=out, where=D > 0)
    return out


def _average(x: np.ndarray, avg: str) -> float:
    if avg == "midrange-no-k0":
        x = x[1:]
    if len(x) == 0:
        return 0.0
    if avg == "mean":
        return float(np.mean(x))
    return float((np.max(x) + np.min(x)) / 2.0)


def _eq5_per_sample(phi: np.ndarray, omega: np.ndarray, *, fv: float,
                    coeffs: tuple[float, float, float]) -> dict[str, np.ndarray]:
    """The per-sample part of :func:`method2_arrays` (row k needs only row k of phi and omega)."""
    a1, b2, g = coeffs
    c1, s1 = np.cos(phi[:, 0]), np.sin(phi[:, 0])
    c2, s2 = np.cos(phi[:, 1]), np.sin(phi[:, 1])
    w1, w2 = omega[:, 0], omega[:, 1]
    # The bracket factors of eq. 5 (u: the coefficient of d_omega in the x row, v: in the y row).
    u1, v1 = 2 * w1 * c1 + fv * s1, 2 * w1 * s1 - fv * c1
    u2, v2 = 2 * w2 * c2 + fv * s2, 2 * w2 * s2 - fv * c2
    N1 = w1**2 * a1 * (c1 * v2 - s1 * u2) + b2 * w2**2 * (c2 * v2 - s2 * u2) + g * u2
    n1 = a1 * (u1 * (fv * c2 - 2 * w2 * s2) + v1 * u2)
    N2 = w1**2 * a1 * (c1 * v1 - s1 * u1) + b2 * w2**2 * (c2 * v1 - s2 * u1) + g * u1
    n2 = b2 * (u2 * (fv * c1 - 2 * w1 * s1) + v2 * u1)
    system = np.empty((len(phi), 2, 2))
    system[:, 0, 0], system[:, 0, 1] = a1 * u1, b2 * u2
    system[:, 1, 0], system[:, 1, 1] = a1 * v1, b2 * v2
    rhs = np.stack([-a1 * c1 * w1**2 - b2 * c2 * w2**2, g - a1 * s1 * w1**2 - b2 * s2 * w2**2], axis=1)
    cond = cond_2x2(system)
    inputs_ok = np.all(np.isfinite(phi), axis=1) & np.all(np.isfinite(omega), axis=1)
    defined = inputs_ok & (n1 != 0) & (n2 != 0) & (cond <= COND_MAX)
    domega = np.zeros_like(omega, dtype=float)
    np.divide(N1, n1, out=domega[:, 0], where=defined)
    np.divide(N2, n2, out=domega[:, 1], where=defined)
    eq3_E, _ = eq3_system(phi, omega, coeffs)
    return {"N1": N1, "n1": n1, "N2": N2, "n2": n2, "system": system, "rhs": rhs, "cond": cond,
            "eq3_cond": cond_2x2(eq3_E), "inputs_ok": inputs_ok, "defined": defined, "domega": domega}


def method2_arrays(p: Planar2R, phi: np.ndarray, omega: np.ndarray, *, fv: float, gy: float, rt: float,
                   variant: Method2Variant | str) -> dict[str, np.ndarray]:
    """Eq. 5 on arrays (phi, omega: (N, 2) absolute, rad and rad/s; fv in 1/s; gy m/s^2; rt N).

    Returns a dict: ``N1``, ``n1``, ``N2``, ``n2`` (eq. 5's numerators and denominators),
    ``system`` (N, 2, 2) and ``rhs`` (N, 2): the linear system in d_omega that eq. 5 solves;
    ``cond`` its condition numbers; ``eq3_cond`` the condition numbers of eq. 3's matrix E(phi);
    ``defined`` (N,) where d_omega exists; ``domega`` (N, 2, 0 where undefined); ``omega_m`` (2,);
    ``omegaD``, ``epsD`` (N, 2) with masks ``omegaD_defined``, ``epsD_defined`` (N,);
    ``eps_eq4`` = FV*d_omega (eq. 4's eps_d, not emitted).

    The per-sample part (eq. 5 at each sample) is evaluated on cache-sized blocks (:mod:`dynval.blocks`),
    the averages and the backward difference over all samples.
    """

    if isinstance(variant, str):
        variant = Method2Variant.parse(variant)
    coeffs = eq3_coefficients(p, gy=gy, rt=rt)
    phi, omega = np.asarray(phi, dtype=float), np.asarray(omega, dtype=float)
    n = len(phi)
    out: dict[str, np.ndarray] = {}
    for sl in blocks(n):
        part = _eq5_per_sample(phi[sl], omega[sl], fv=fv, coeffs=coeffs)
        if not out:
            out = {key: np.empty((n,) + value.shape[1:], dtype=value.dtype) for key, value in part.items()}
        for key, value in part.items():
            out[key][sl] = value
    inputs_ok, defined, domega = out.pop("inputs_ok"), out["defined"], out["domega"]
    if variant.base == "inst":
        omega_m = np.full(2, np.nan)
        base = np.where(inputs_ok[:, None], omega, 0.0)
    else:
        omega_m = np.array([_average(omega[inputs_ok, i], variant.avg) for i in (0, 1)])
        base = np.broadcast_to(omega_m, omega.shape)
    omega_d = base + domega
    eps_d = np.zeros_like(omega_d)
    eps_d[1:] = fv * (omega_d[1:] - omega_d[:-1])
    eps_defined = defined.copy()
    eps_defined[1:] &= defined[:-1]
    return {**out, "omega_m": omega_m, "omegaD": omega_d, "omegaD_defined": defined, "epsD": eps_d,
            "epsD_defined": eps_defined, "eps_eq4": fv * domega}


def link_motion(samples: Samples) -> tuple[np.ndarray, np.ndarray]:
    """The absolute phi (rad) and omega (rad/s) of a 2R arm's samples (from q, v when phi is absent)."""

    if samples.phi is not None:
        return np.asarray(samples.phi, float), np.asarray(samples.omega, float)
    return relative_to_absolute(samples.q), relative_to_absolute(samples.v)


def sample_rate(samples: Samples, what: str) -> float:
    """FV = 1/dt (1/s) of uniformly spaced samples, or NotApplicableError."""
    try:
        return 1.0 / samples.dt
    except TrajectoryError:
        raise NotApplicableError(f"{what} needs uniformly spaced samples (FV = 1/dt)") from None


def run(robot: Robot, samples: Samples, *, variant: str, settings: Settings) -> list[Series]:
    """Method 2: omega1, omega2 (rad/s), eps1, eps2 (rad/s^2), absolute; and its premise RAx = RAy = 0 (N)."""
    v = Method2Variant.parse(variant)
    p = Planar2R.from_robot(robot)
    gy, rt = planar_loads(settings, robot.name)
    phi, omega = link_motion(samples)
    fv = sample_rate(samples, "method2")
    out = method2_arrays(p, phi, omega, fv=fv, gy=gy, rt=rt, variant=v)
    why = ""
    if not out["defined"].all():
        why = (f"eq. 5's linear system in d_omega is singular there (n1 = 0, n2 = 0 or condition number > "
               f"{COND_MAX:g})")
    name = str(v)
    common = dict(source="method2", variant=name, sampling=samples.sampling, coordinates="absolute", k=samples.k,
                  t=samples.t, why_undefined=why)
    series = []
    for i in (0, 1):
        series.append(Series(quantity=f"omega{i + 1}", unit="rad/s", values=out["omegaD"][:, i],
                             defined=out["omegaD_defined"], **common))
        series.append(Series(quantity=f"eps{i + 1}", unit="rad/s^2", values=out["epsD"][:, i],
                             defined=out["epsD_defined"], **common))
    series += world_force_series(samples, np.zeros((samples.n, 2)), name="RA", source="method2", variant=name)
    return series
