"""An independent Lagrangian reference (``lagrange``) for fixed-base arms read from URDF.

Nothing here comes from Pinocchio's model: the URDF is parsed again with *yourdfpy* and the
dynamics are derived from the links' kinetic and potential energy:

* kinematics: world rotation ``R_i`` and origin ``p_i`` of every link, from the joints' origins
  (xyz, rpy: yourdfpy's 4x4 matrices, rpy = fixed-axis roll-pitch-yaw, R = Rz(y) Ry(p) Rx(r)) and unit
  joint axes in any direction (an axis is normalized; it is given in the joint frame). A revolute or
  continuous joint of angle theta turns by ``Rot(a, theta) = I + sin(theta) [a]x + (1 - cos(theta)) [a]x^2``;
  a prismatic joint of displacement x (m) slides by ``x * a``; a fixed joint only places its child.
* centre of mass ``c_i = p_i + R_i r_i`` and inertia about it in world axes ``R_i I_i R_i^T``, where
  ``r_i`` and ``I_i`` are the link's ``<inertial>`` (origin xyz/rpy: the inertia is rotated by its own
  rpy into the link frame first, then into the world).
* kinetic energy ``T = 1/2 qd^T M(q) qd`` with ``M`` the bilinear form of the links' Jacobians:
  ``M = sum_i m_i Jv_i^T Jv_i + Jw_i^T (R_i I_i R_i^T) Jw_i`` (Jv_i: velocity of c_i, Jw_i: angular
  velocity of link i, columns ``a_j x (c_i - o_j)``, ``a_j`` for a revolute ancestor joint j, ``a_j``,
  ``0`` for a prismatic one); potential energy ``V = -sum_i m_i g . c_i`` (g: gravity, m/s^2, world).
* the Euler-Lagrange equations ``d/dt(dT/dqd) - dT/dq + dV/dq = tau + Q_load``:
  ``tau = M(q) qdd + C(q, qd) qd + g(q) - J_p(q)^T F`` with ``C qd = Mdot qd - dT/dq``
  (``Mdot qd = sum_k dM/dq_k qd_k qd``), ``g = dV/dq``, and the load F (N, world) at the origin of a
  named frame entering by virtual work through the point Jacobian of this module's own kinematics,
  ``J_p`` with columns ``a_j x (p - o_j)`` (rotational ancestor j) or ``a_j`` (prismatic).

The derivation is symbolic (sympy) and exact: every quantity is a node of one expression graph (a
straight-line program in which each node is a small sympy expression of earlier nodes; identical
expressions are shared, which is common-subexpression elimination by construction), and the
derivatives are taken symbolically node by node with the chain rule, no finite differences:
``Mdot qd`` by one forward sweep along the motion (d/dt at fixed qd), ``dT/dq`` and ``dV/dq`` by one
reverse (adjoint) sweep each.
Revolute joints enter through ``cos(theta)``, ``sin(theta)`` (inputs ``c``, ``s`` with
``d c/d theta = -s``, ``d s/d theta = c``), so the graph is polynomial and Pinocchio's continuous-joint
coordinates ``(cos theta, sin theta)`` feed it directly. The graph is printed as numpy code,
vectorized over samples, and cached on disk (see :func:`cache_dir`) by the URDF's sha256 and the
version of this generator.

Coordinates and units: the generalized coordinates are the URDF's moving joints (revolute,
continuous: rad, torques N*m; prismatic: m, forces N); results are returned in Pinocchio's joint
order (``Robot.joint_names``, the layout of ``Samples.q``/``v``), mapped by joint name, with the
``(cos, sin)`` pair of a continuous joint (nq = 2, nv = 1) read where Pinocchio stores it.
Conventions shared with Pinocchio's URDF reader (so the two model the same machine): a ``<mimic>``
joint (q_m = multiplier * q_leader + offset, read here by yourdfpy) is a coordinate of the generated
code but not of the robot: :class:`~dynval.references.lagrange.model.Bound` maps the robot's coordinates
to the URDF's, q_full = S q + offset, and back by virtual work, tau = S^T tau_full, M = S^T M_full S;
a rotor (reflected) inertia the URDF gives (``Robot.rotors``) is added to M's diagonal and to T;
``<dynamics>`` damping/friction and joint
limits do not enter the dynamics; massless links carry nothing, except that a link of mass 0 with a
non-zero inertia keeps that inertia in its welded body (moved to a link of that body with mass, by
rotation only: a massless inertia is the same about every point). Rotation entries below
1e-14 (the round-off of rpy = +-pi/2) are taken as exact zeros.

Not supported (``ModelError``): floating and planar joints. Closed-loop arms (a URDF spanning tree and
a closure file, the 6R2T arm): this module gives the tree's Lagrangian and the pinned frames'
kinematics (``points``); :mod:`dynval.references.lagrange.loops` adds the closures as multipliers.
"""

from __future__ import annotations

import numpy as np

from ...metrics import Series
from ...quantities import (acceleration_series, bias_series, energy_coordinates, generalized_force_series,
                           joint_force_units, matrix_series)
from ...robots import Robot
from ...settings import Settings
from ...trajectories import Samples
from ..forward import UNDEFINED, driving_torque
from .codegen import generate_source
from .loops import run as run_closed
from .model import Bound, LagrangeModel, bind, clear_memory_cache, closure_frames, inverse_dynamics, load_model
from .tree import Tree, link_of, parse_urdf

__all__ = ["Bound", "LagrangeModel", "Tree", "bind", "clear_memory_cache", "closure_frames", "energy_coordinates",
           "generate_source", "inverse_dynamics", "link_of", "load_model", "parse_urdf", "run"]

def run(robot: Robot, samples: Samples, *, settings: Settings) -> list[Series]:
    """The ``lagrange`` reference: generalized forces (as :func:`generalized_force_series` names them) and T (J);
    the mass-matrix entries M_i_j and bias forces h_i too when the study asks for families ``M``, ``h``.

    A closed-loop arm (closures): the actuator forces and T of the closed loop, from the tree's
    Lagrangian with the closures as multipliers (:func:`dynval.references.lagrange.loops.run`); its M and h
    are the spanning tree's at the samples' closed states.
    """
    units = joint_force_units(robot.model)
    if robot.closures:
        series = run_closed(robot, samples, settings=settings)
        terms = None
    else:
        tau, terms = inverse_dynamics(robot, samples.q, samples.v, samples.a, settings=settings,
                                      defined=samples.a_defined)
        why = "" if samples.a_defined.all() else "the acceleration is an impulse there (no finite torque)"
        series = generalized_force_series(samples, tau, source="lagrange", defined=samples.a_defined,
                                          why_undefined=why, units=units)
        series.append(Series(quantity="T", unit="J", source="lagrange", variant="", sampling=samples.sampling,
                             coordinates=energy_coordinates(samples), k=samples.k, t=samples.t, values=terms["T"]))
    want_m, want_h = settings.wants("M", default=False), settings.wants("h", default=False)
    want_ddq = settings.wants("ddq", default=False) and not robot.closures
    if (want_m or want_h or want_ddq) and terms is None:
        terms = bind(robot).terms(samples.q, samples.v, settings.gravity_vector)
    if want_m:
        series += matrix_series(samples, terms["M"], source="lagrange", units=units)
    if want_h:
        series += bias_series(samples, terms["Cqd"] + terms["g"], source="lagrange", units=units)
    if want_ddq:
        series += _forward_dynamics(robot, samples, terms, settings=settings, units=units)
    return series


def _forward_dynamics(robot: Robot, samples: Samples, terms: dict, *, settings: Settings,
                      units: tuple[str, ...]) -> list[Series]:
    """ddq = M^-1 (tau - C qd - g + J^T F) from the Lagrangian's own terms, under Pinocchio's driving torque
    (:func:`dynval.references.forward.driving_torque`: the torque a user's forward dynamics is given)."""
    tau, ok = driving_torque(robot, samples, settings=settings)
    rhs = tau - terms["Cqd"] - terms["g"]
    if settings.load is not None:
        rhs = rhs + bind(robot).load_torque(samples.q, settings.load.frame, settings.load_force)
    ddq = np.where(ok[:, None], np.linalg.solve(terms["M"], rhs[:, :, None])[:, :, 0], 0.0)
    return acceleration_series(samples, ddq, source="lagrange", units=units, defined=ok,
                               why_undefined="" if ok.all() else UNDEFINED)
