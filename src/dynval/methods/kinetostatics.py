"""The paper's kinetostatics (Appendix A, steps 4-6), vectorized over all samples.

Inputs are the paper's absolute angles phi1, phi2 (rad) and their speeds omega (rad/s) and
accelerations eps (rad/s^2) - whatever sampling the samples carry (the paper uses eq. 17's backward
differences). World plane x-y, A = (0, 0), gravity -g*cg along y, RT (N) pointing -y at C.

Step 6 as printed (d'Alembert: inertia forces Fi = -m*a_S plus the weight, inertia moments
Mi = -JS*eps):

* M2 = FixS2*(YS2 - YB) + FiyS2*(XB - XS2) - Mi2 + RT*(XC - XB)   (moment on link 2 about B)
* RBX = -FixS2, RBY = RT - FiyS2                                 (force of link 1 on link 2 at B)
* M1 = F*(YS1 - YA) + FiyS1*(XA - XS1) - Mi1 + RBX*(YA - YB) + RBY*(XB - XA)
* RAX = RBX - FixS1, RAY = RBY - FiyS1                           (force of the ground on link 1)

where the first factor F of M1 is, by variant:

* ``printed``: the magnitude FiS1 = sqrt(FixS1^2 + FiyS1^2), as the Appendix prints it;
* ``x-component``: FixS1, the x-component, as the matching term of M2 uses FixS2.

M1 and M2 so defined are the generalized forces conjugate to the *absolute* angles (M1 balances
link 1 alone about A, without the reaction of motor 2): ``absolute`` coordinates. Their
``relative`` form (Pinocchio's joint torques) is tau1 = M1 + M2, tau2 = M2.
"""

from __future__ import annotations

import numpy as np

from ..blocks import blocks
from ..coordinates import forces_absolute_to_relative
from ..errors import NotApplicableError, SettingsError
from ..metrics import Series
from ..quantities import generalized_force_series, world_force_series
from ..robots import Robot
from ..settings import Settings
from ..trajectories import Samples
from .planar2r import Planar2R, planar_loads

VARIANTS = ("printed", "x-component")


def point_kinematics(p: Planar2R, phi: np.ndarray, omega: np.ndarray, eps: np.ndarray) -> dict[str, np.ndarray]:
    """Positions (m), velocities (m/s) and accelerations (m/s^2) of B, C, S1, S2 (Appendix steps 4-5).

    Returns a dict of (N, 2) arrays: ``B``, ``C``, ``S1``, ``S2`` (positions), ``vB`` ... and ``aB`` ....
    """
    n = len(phi)
    c1, s1 = np.cos(phi[:, 0]), np.sin(phi[:, 0])
    c2, s2 = np.cos(phi[:, 1]), np.sin(phi[:, 1])
    w1, w2 = omega[:, 0], omega[:, 1]
    e1, e2 = eps[:, 0], eps[:, 1]
    w1s, w2s = w1**2, w2**2

    def on_link(r: float, c, s, w, ws, e, base=None):
        # relative to the link's joint: r*(c, s), r*(-s, c)*w, r*(-c*w^2 - s*e, -s*w^2 + c*e); the arrays are
        # filled column by column (no stacking copies), the products r*c, r*s computed once
        pos, vel, acc = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
        rc, rs = r * c, r * s
        np.multiply(-rs, w, out=vel[:, 0])
        np.multiply(rc, w, out=vel[:, 1])
        np.subtract(-rc * ws, rs * e, out=acc[:, 0])
        np.add(-rs * ws, rc * e, out=acc[:, 1])
        if base is None:
            pos[:, 0], pos[:, 1] = rc, rs
        else:
            bpos, bvel, bacc = base
            np.add(bpos[:, 0], rc, out=pos[:, 0])
            np.add(bpos[:, 1], rs, out=pos[:, 1])
            vel += bvel
            acc += bacc
        return pos, vel, acc

    B, vB, aB = on_link(p.ab, c1, s1, w1, w1s, e1)
    S1, vS1, aS1 = on_link(p.as1, c1, s1, w1, w1s, e1)
    C, vC, aC = on_link(p.bc, c2, s2, w2, w2s, e2, (B, vB, aB))
    S2, vS2, aS2 = on_link(p.bs2, c2, s2, w2, w2s, e2, (B, vB, aB))
    return {"B": B, "C": C, "S1": S1, "S2": S2, "vB": vB, "vC": vC, "vS1": vS1, "vS2": vS2,
            "aB": aB, "aC": aC, "aS1": aS1, "aS2": aS2}


def kinetostatics_arrays(p: Planar2R, phi: np.ndarray, omega: np.ndarray, eps: np.ndarray, *, gy: float,
                         rt: float, variant: str) -> dict[str, np.ndarray]:
    """Appendix step 6 on arrays. ``gy`` = gravity along y (m/s^2, -g*cg), ``rt`` = RT (N).

    Returns the point kinematics plus ``Fi1``, ``Fi2`` (inertia force + weight, N, (N, 2)),
    ``Mi1``, ``Mi2`` (inertia moments, N*m), ``M1``, ``M2`` (absolute coordinates, N*m),
    ``RB`` and ``RA`` (N, (N, 2)).
    """
    if variant not in VARIANTS:
        raise SettingsError(f"kinetostatics: unknown variant {variant!r} ({', '.join(VARIANTS)})", variant=variant)
    kin = point_kinematics(p, phi, omega, eps)
    fix1 = -p.m1 * kin["aS1"][:, 0]
    fiy1 = -p.m1 * kin["aS1"][:, 1] + p.m1 * gy
    fix2 = -p.m2 * kin["aS2"][:, 0]
    fiy2 = -p.m2 * kin["aS2"][:, 1] + p.m2 * gy
    mi1 = -p.js1 * eps[:, 0]
    mi2 = -p.js2 * eps[:, 1]
    xb, yb = kin["B"][:, 0], kin["B"][:, 1]
    xc = kin["C"][:, 0]
    xs1, ys1 = kin["S1"][:, 0], kin["S1"][:, 1]
    xs2, ys2 = kin["S2"][:, 0], kin["S2"][:, 1]
    xa = ya = 0.0
    m2 = fix2 * (ys2 - yb) + fiy2 * (xb - xs2) - mi2 + rt * (xc - xb)
    rbx = -fix2
    rby = rt - fiy2
    first = np.sqrt(fix1**2 + fiy1**2) if variant == "printed" else fix1
    m1 = first * (ys1 - ya) + fiy1 * (xa - xs1) - mi1 + rbx * (ya - yb) + rby * (xb - xa)
    rax = rbx - fix1
    ray = rby - fiy1
    return {**kin, "Fi1": np.stack([fix1, fiy1], axis=1), "Fi2": np.stack([fix2, fiy2], axis=1),
            "Mi1": mi1, "Mi2": mi2, "M1": m1, "M2": m2, "RB": np.stack([rbx, rby], axis=1),
            "RA": np.stack([rax, ray], axis=1)}


def run(robot: Robot, samples: Samples, *, variant: str, settings: Settings) -> list[Series]:
    """The kinetostatics method: M1, M2 (both coordinate sets), RAx, RAy, RBx, RBy."""

    p = Planar2R.from_robot(robot)
    gy, rt = planar_loads(settings, robot.name)
    if samples.phi is None:
        raise NotApplicableError("kinetostatics needs the paper's absolute angles (a paper trajectory)")
    n = samples.n
    moments, ra, rb = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    for sl in blocks(n):  # per-sample formulas, evaluated on cache-sized blocks (dynval.blocks)
        out = kinetostatics_arrays(p, samples.phi[sl], samples.omega[sl], samples.eps[sl], gy=gy, rt=rt,
                                   variant=variant)
        moments[sl, 0], moments[sl, 1] = out["M1"], out["M2"]
        ra[sl], rb[sl] = out["RA"], out["RB"]
    tau = forces_absolute_to_relative(moments)
    series = generalized_force_series(samples, tau, source="kinetostatics", variant=variant)
    series += world_force_series(samples, ra, name="RA", source="kinetostatics", variant=variant)
    series += world_force_series(samples, rb, name="RB", source="kinetostatics", variant=variant)
    return series
