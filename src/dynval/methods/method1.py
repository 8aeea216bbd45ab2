"""The paper's Method 1, "classical improved" (section 2.1, eq. 1; Appendix A step 7; eqs. 6-15).

Every element i of the machine gets the moment of inertia of the *whole* machine reduced to it,
J*_i, from the conservation of kinetic energy; its "dynamic" speed is then

    omega_i^D(k) = sqrt(J*_med,i) * num_i(k) / sqrt(J*_i(k))          (eq. 1, eqs. 11-14, eq. 15)

and its acceleration eps_i^D the backward difference of omega_i^D (eps_i^D(0) = 0, as the Appendix).

The identity behind J* (derived here, checked in tests/test_method1.py)
---------------------------------------------------------------------
Write twice the kinetic energy of the whole machine (all bodies b, planar motion):

    2T = sum_b ( m_b * |v_Sb|^2 + JS_b * omega_b^2 ).

Eq. 1 (Appendix step 7) for element i keeps i's own rotational term JS_i outside the fraction and
divides *every other term* of 2T by a squared speed den_i:

    J*_i = JS_i + ( sum_b m_b |v_Sb|^2 + sum_{b != i} JS_b omega_b^2 ) / den_i^2.

The bracket is 2T minus i's own rotational term, so

    J*_i = JS_i + (2T - JS_i * omega_i^2) / den_i^2.                    (*)

With den_i = omega_i(k) (eqs. 7-10, reading ``inst``) this is J*_i = 2T / omega_i^2 exactly: the
exact inertia of the whole machine reduced to element i (the ``crba`` reference's ``Jred_i``). With
den_i = med(omega_i) (the Appendix and eq. 1, reading ``med``) it is an approximation of it that does
not blow up where omega_i crosses zero, and equals JS_i (all speeds zero) at a standstill.

The readings (``Method1Variant``; its ``str`` is the schema's variant name ``DEN-AVG-NUM``)
----------------------------------------------------------------------------------------
* DEN ``med``: den_i = AVG(omega_i) over the samples (Appendix, eq. 1); ``inst``: den_i = omega_i(k).
* AVG (how every "med"/"m" of a series is taken: med(omega_i), J*_med,i, omega_im):
  ``midrange`` = (max + min)/2 over all samples, k = 0 included (the Appendix's med(); on the
  paper's backward differences all speeds are 0 at k = 0, which pulls the midrange towards 0 and
  makes J*_i(0) = JS_i the minimum of J*); ``midrange-no-k0`` = the same without the first sample;
  ``mean`` = the time mean, taken as the arithmetic mean of the (uniformly spaced) samples, k = 0 included.
* NUM ``inst``: num_i = omega_i(k) (Appendix, eqs. 11-14); ``mean``: num_i = omega_im = AVG(omega_i)
  (eq. 1, eq. 15), a constant.

Undefined values (never NaN): a denominator with |den| <= ZERO_SPEED_RTOL * max_k |omega_i(k)| is
zero; J*_i does not exist there, nor omega_i^D, nor the eps_i^D that needs it. J*_med,i does not exist
when no J*_i does. Averages are taken over the samples whose inputs exist (``defined``) and, for
``inst``, J*_med,i over the samples where J*_i exists.

Units: kg*m^2, rad/s, rad/s^2, J; speeds are whatever element speeds the caller passes (the paper's
*absolute* link speeds for its arms).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np

from ..blocks import blocks
from ..errors import NotApplicableError, SettingsError, TrajectoryError
from ..metrics import Series
from ..robots import tree_coordinates, tree_model
from .bodies import own_inertias, rotating_joints, twice_kinetic_energy
from .kinetostatics import point_kinematics
from .planar2r import Planar2R

DENS = ("med", "inst")
AVGS = ("midrange", "midrange-no-k0", "mean")
NUMS = ("inst", "mean")

#: What Method 1 is on an arm other than the paper's (the report's section on it; its words are the
#: conventions' "Method 1 on a general arm").
GENERALIZATION_COMPUTES = (
    "Method 1 on a general arm: element i is joint i's own body, rotating at joint i's speed; 2T is summed body "
    "by body (m*|v_S|^2 + omega^T*I_S*omega) from Pinocchio's forward velocities; JS_i is that body's inertia "
    "about the joint axis through its centre of mass. Prismatic joints are not elements.")

#: A speed with |omega| <= ZERO_SPEED_RTOL * max|omega| (of that element over the run) counts as zero.
ZERO_SPEED_RTOL = 1e-12


@dataclass(frozen=True)
class Method1Variant:
    """One reading of Method 1: ``den`` in DENS, ``avg`` in AVGS, ``num`` in NUMS (see the module doc)."""

    den: str
    avg: str
    num: str

    def __post_init__(self) -> None:
        for label, value, allowed in (("den", self.den, DENS), ("avg", self.avg, AVGS), ("num", self.num, NUMS)):
            if value not in allowed:
                raise SettingsError(f"method1: unknown {label} {value!r} (choose {', '.join(allowed)})",
                                    **{label: value})

    def __str__(self) -> str:
        return f"{self.den}-{self.avg}-{self.num}"

    @classmethod
    def parse(cls, name: str) -> "Method1Variant":
        """``"med-midrange-inst"`` -> Method1Variant("med", "midrange", "inst"); SettingsError otherwise."""
        if isinstance(name, Method1Variant):
            return name
        text = str(name)
        den, sep, rest = text.partition("-")
        num_sep = rest.rfind("-")
        if not sep or num_sep < 0:
            raise SettingsError(f"method1: bad variant {text!r}: expected DEN-AVG-NUM, e.g. med-midrange-inst",
                                variant=text)
        avg, num = rest[:num_sep], rest[num_sep + 1:]
        if den not in DENS or avg not in AVGS or num not in NUMS:
            raise SettingsError(f"method1: bad variant {text!r}: DEN in {'/'.join(DENS)}, AVG in "
                                f"{'/'.join(AVGS)}, NUM in {'/'.join(NUMS)}", variant=text)
        return cls(den, avg, num)


def _all_variants() -> tuple[str, ...]:
    first = "med-midrange-inst"
    names = [str(Method1Variant(d, a, n)) for d, a, n in product(DENS, AVGS, NUMS)]
    return (first,) + tuple(sorted(n for n in names if n != first))


#: The 12 readings, the Appendix reading ``med-midrange-inst`` first.
VARIANTS: tuple[str, ...] = _all_variants()


def average(x: np.ndarray, avg: str, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The AVG reading of each column of ``x`` (N, n) over the rows where ``mask`` (N, n) is True.

    Returns (value (n,), exists (n,) bool). ``midrange-no-k0`` also drops row 0.
    """
    x = np.asarray(x, dtype=float)
    mask = np.array(mask, dtype=bool, copy=True)
    if avg == "midrange-no-k0":
        mask[0] = False
    elif avg not in AVGS:
        raise SettingsError(f"method1: unknown average {avg!r}", avg=avg)
    exists = mask.any(axis=0)
    if avg == "mean":
        count = np.maximum(mask.sum(axis=0), 1)
        value = np.where(mask, x, 0.0).sum(axis=0) / count
    else:
        hi = np.where(mask, x, -np.inf).max(axis=0)
        lo = np.where(mask, x, np.inf).min(axis=0)
        value = np.where(exists, 0.5 * (np.where(exists, hi, 0.0) + np.where(exists, lo, 0.0)), 0.0)
    return np.where(exists, value, 0.0), exists


def zero_speed(speed: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """True where |speed| <= ZERO_SPEED_RTOL * scale (broadcast per element); scale = max|omega_i|."""
    return np.abs(speed) <= ZERO_SPEED_RTOL * np.asarray(scale)


def method1_core(two_t: np.ndarray, j_own: np.ndarray, omega: np.ndarray, *, variant: Method1Variant | str,
                 dt: float, defined: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Method 1 on arrays, for any number of elements (2R arm, 6R2T with four or six bodies, ...).

    Args:
        two_t: (N,) twice the kinetic energy of the whole machine per sample (J), computed from the
            method's own kinematics (the sum over ALL bodies of m*|v_S|^2 + JS*omega^2).
        j_own: (n_el,) each element's own centroidal inertia JS_i (kg*m^2), the term eq. 1 keeps
            outside the fraction; or (N, n_el) for elements whose own inertia changes along the
            motion (the 6R2T arm's actuators taken as one body of variable length).
        omega: (N, n_el) element speeds (rad/s).
        variant: a Method1Variant or its name ``DEN-AVG-NUM``.
        dt: sample spacing (s, = 1/FV).
        defined: (N,) or (N, n_el) bool, where the inputs exist (default: everywhere).

    Identity (derivation in the module docstring), with den_i the DEN reading's speed:

        J*_i = JS_i + (2T - JS_i * omega_i^2) / den_i^2,  so with DEN = inst, J*_i = 2T / omega_i^2.

    Returns:
        ``Jred`` (N, n_el) J*_i (kg*m^2), ``omega_D`` (N, n_el) (rad/s), ``eps_D`` (N, n_el) (rad/s^2,
        backward difference, eps_D[0] = 0 as the paper) and the masks ``Jred_defined``,
        ``omega_D_defined``, ``eps_D_defined`` (False where the value does not exist: a zero
        denominator, an undefined input; the values there are 0, never NaN). Also ``den`` (N, n_el),
        ``Jmed`` (n_el,), ``Jmed_defined`` (n_el,), ``num`` (N, n_el) and ``den_zero`` (N, n_el):
        where the denominator counted as zero.
    """
    v = Method1Variant.parse(variant) if not isinstance(variant, Method1Variant) else variant
    two_t = np.asarray(two_t, dtype=float)
    omega = np.asarray(omega, dtype=float)
    if omega.ndim != 2 or two_t.shape != (omega.shape[0],):
        raise SettingsError(f"method1: two_t {two_t.shape} and omega {omega.shape} do not match (N,), (N, n_el)")
    n, n_el = omega.shape
    j_own = np.asarray(j_own, dtype=float)
    j_own = np.broadcast_to(j_own, (n, n_el) if j_own.ndim == 2 else (n_el,))
    if not dt > 0:
        raise SettingsError(f"method1: sample spacing dt must be positive, got {dt!r}", dt=dt)
    if defined is None:
        inputs = np.ones((n, n_el), dtype=bool)
    else:
        d = np.asarray(defined, dtype=bool)
        inputs = np.broadcast_to(d[:, None] if d.ndim == 1 else d, (n, n_el)).copy()
    inputs &= np.isfinite(omega) & np.isfinite(two_t)[:, None]
    om = np.where(inputs, omega, 0.0)
    tt = np.where(inputs[:, 0], two_t, 0.0) if n_el else two_t
    scale = np.where(inputs, np.abs(om), 0.0).max(axis=0) if n else np.zeros(n_el)

    omega_avg, omega_avg_exists = average(om, v.avg, inputs)
    if v.den == "med":
        den = np.broadcast_to(omega_avg, (n, n_el)).copy()
        den_ok = np.broadcast_to(omega_avg_exists, (n, n_el)) & inputs
    else:
        den = om.copy()
        den_ok = inputs.copy()
    den_zero = zero_speed(den, scale) | (scale == 0)
    jred_ok = den_ok & ~den_zero
    safe = np.where(jred_ok, den, 1.0)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):  # a non-finite quotient is undefined
        jred = j_own + (tt[:, None] - j_own * om**2) / safe**2
    jred_ok = jred_ok & np.isfinite(jred)
    jred = np.where(jred_ok, jred, 0.0)

    jmed, jmed_ok = average(jred, v.avg, jred_ok)
    if v.num == "inst":
        num = om
        num_ok = inputs
    else:
        num = np.broadcast_to(omega_avg, (n, n_el)).copy()
        num_ok = np.broadcast_to(omega_avg_exists, (n, n_el)) & inputs
    w_ok = jred_ok & num_ok & jmed_ok[None, :] & (jred > 0)
    ratio = np.where(w_ok, np.maximum(jmed, 0.0) / np.where(w_ok, jred, 1.0), 0.0)
    omega_d = np.where(w_ok, np.sqrt(ratio) * num, 0.0)

    eps_d = np.zeros_like(omega_d)
    e_ok = w_ok.copy()
    if n > 1:
        eps_d[1:] = (omega_d[1:] - omega_d[:-1]) / dt
        e_ok[1:] = w_ok[1:] & w_ok[:-1]
    eps_d = np.where(e_ok, eps_d, 0.0)
    return {"Jred": jred, "omega_D": omega_d, "eps_D": eps_d, "Jred_defined": jred_ok,
            "omega_D_defined": w_ok, "eps_D_defined": e_ok, "den": den, "den_zero": den_zero & den_ok,
            "Jmed": np.where(jmed_ok, jmed, 0.0), "Jmed_defined": jmed_ok, "num": num}


# --- the paper's planar 2R arm ------------------------------------------------------------------

QUANTITIES = ("Jred", "omega", "eps")


def planar2r_two_t(p, phi: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Twice the kinetic energy (J) of a planar 2R arm from the paper's point velocities (Appendix step 5).

    2T = m1*|v_S1|^2 + JS1*omega1^2 + m2*|v_S2|^2 + JS2*omega2^2, with v_S1, v_S2 from
    :func:`dynval.methods.kinetostatics.point_kinematics` (absolute angles phi, rad; speeds, rad/s).
    """

    out = np.empty(len(phi))
    for sl in blocks(len(phi)):  # per-sample formulas, evaluated on cache-sized blocks (dynval.blocks)
        w = omega[sl]
        kin = point_kinematics(p, phi[sl], w, np.zeros_like(w))
        out[sl] = (p.m1 * np.sum(kin["vS1"] ** 2, axis=1) + p.js1 * w[:, 0] ** 2
                   + p.m2 * np.sum(kin["vS2"] ** 2, axis=1) + p.js2 * w[:, 1] ** 2)
    return out


def _why(out: dict[str, np.ndarray], i: int, v: Method1Variant, key: str, number: int | None = None) -> str:
    """A short reason for the undefined samples of one output of element i (column i; named ``number``,
    default i + 1)."""
    number = i + 1 if number is None else number
    mask = out[f"{key}_defined"][:, i]
    if mask.all():
        return ""
    if not out["Jmed_defined"][i] and key != "Jred":
        return f"J*_med of element {number} does not exist (J* undefined at every sample)"
    speed = "omega_i(k)" if v.den == "inst" else f"the {v.avg} of omega_{number}"
    text = f"the denominator {speed} is zero (|omega| <= {ZERO_SPEED_RTOL:g}*max|omega|)"
    if key == "eps":
        text += "; eps^D is a backward difference and needs omega^D at k and k-1"
    return text


#: The last (robot, samples) Method 1 ran on and its energy terms: the 12 readings of one study are 12 calls
#: on the same samples, and their 2T, element speeds and own inertias do not depend on the reading.
_LAST: tuple = (None, None, None)


def _energy(robot, samples) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[int], str]:
    """(omega (N, n_el), 2T (N,), j_own (n_el,), element numbers, coordinates) of :func:`run` (its doc).

    Computed once per (robot, samples) pair (the same objects: a one-entry memo, :data:`_LAST`).

    Raises:
        NotApplicableError: an arm without a rotating joint (joint coordinates).
    """

    global _LAST
    last = _LAST  # read once: another thread may replace it
    if last[0] is robot and last[1] is samples:
        return last[2]
    if samples.phi is not None:

        p = Planar2R.from_robot(robot)
        omega = samples.omega
        two_t = planar2r_two_t(p, samples.phi, omega)
        out = (omega, two_t, np.array([p.js1, p.js2]), [1, 2], "absolute")
    else:

        joints = rotating_joints(robot.model)
        if not joints:
            raise NotApplicableError(f"{robot.name}: no revolute joint; Method 1 reduces the machine to a "
                                     "rotating element")
        columns = [iv for _, iv in joints]
        omega = np.asarray(samples.v, dtype=float)[:, columns]
        # on the model with every mimic follower a coordinate of its own (the same bodies moving the same way:
        # v_f = multiplier v_l), whose joints the array kinematics of bodies.forward all take
        tree = tree_model(robot)
        q_tree, v_tree, _, _ = tree_coordinates(robot, tree, samples.q, samples.v, samples.a)
        two_t = twice_kinetic_energy(tree, q_tree, v_tree)
        out = (omega, two_t, own_inertias(robot.model, joints), [iv + 1 for iv in columns], "joint")
    _LAST = (robot, samples, out)
    return out


def run(robot, samples, *, variant: str, settings) -> list:
    """Method 1 on any fixed-base arm: Jred_i (kg*m^2), omega_i (rad/s), eps_i (rad/s^2) per element, and T (J).

    One implementation, two sources of element speeds, picked from the samples' coordinates:

    * the paper's arms (samples with the paper's absolute angles ``phi``): elements are the links,
      their speeds the paper's ABSOLUTE link speeds (coordinates ``absolute``), and 2T the method's own
      kinetic energy from the paper's point velocities (:func:`planar2r_two_t`);
    * any other arm (coordinates ``joint``): element i is joint i's own body turning at joint i's speed
      v_i (revolute and continuous joints; prismatic joints are not elements), 2T is summed body by body
      from Pinocchio's forward velocities and JS_i is that body's inertia about the joint axis through its
      centre of mass (:mod:`dynval.methods.bodies`). Quantity index i is the joint's index in v (+1).

    2T is computed on the samples the method is given (the paper's backward differences in the paper
    study). ``settings`` is not used (Method 1 has no loads).

    Raises:
        NotApplicableError: a paper-style trajectory on an arm that is not a planar 2R, an arm without a
            rotating joint, or samples that are not uniformly spaced in time (eps^D is a backward
            difference over the constant step 1/FV).
        SettingsError: an unknown variant.
    """

    v = Method1Variant.parse(variant)
    try:
        dt = samples.dt
    except TrajectoryError:
        raise NotApplicableError(f"{robot.name}: Method 1's eps^D is a backward difference over a constant step "
                                 f"1/FV, and the samples of {samples.name!r} are not uniformly spaced in time") from None
    omega, two_t, j_own, numbers, coordinates = _energy(robot, samples)
    out = method1_core(two_t, j_own, omega, variant=v, dt=dt)
    common = dict(source="method1", variant=str(v), sampling=samples.sampling, coordinates=coordinates,
                  k=samples.k, t=samples.t)
    series = [Series(quantity="T", unit="J", values=0.5 * two_t, **common)]
    for col, number in enumerate(numbers):
        for quantity, key, unit in (("Jred", "Jred", "kg*m^2"), ("omega", "omega_D", "rad/s"),
                                    ("eps", "eps_D", "rad/s^2")):
            why = _why(out, col, v, key, number)
            series.append(Series(quantity=f"{quantity}{number}", unit=unit, values=out[key][:, col],
                                 defined=out[f"{key}_defined"][:, col], why_undefined=why, **common))
    return series
