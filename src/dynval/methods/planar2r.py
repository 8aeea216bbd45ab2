"""The geometry and inertia of a planar 2R arm, read from its Pinocchio model.

The paper's formulas (kinetostatics, Method 1, Method 2) are written for a planar 2R arm. Rather
than hard-coding the paper's numbers, they read them here from the loaded URDF, so they also run on a
user's planar 2R arm and refuse (``NotApplicableError``) anything else.

Conventions: plane x-y, both joint axes along +z, link i's x-axis pointing along the link
(joint B on link 1's x-axis at distance AB, the frame ``C`` on link 2's x-axis at distance BC).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import NotApplicableError
from ..robots import Robot


@dataclass(frozen=True)
class Planar2R:
    """Lengths (m), masses (kg) and centroidal inertias about z (kg*m^2) of a planar 2R arm.

    Attributes:
        ab, bc: link lengths AB (A to B) and BC (B to the frame C).
        as1, bs2: distances of the centres of mass S1 from A and S2 from B, along the links.
        m1, m2: masses. js1, js2: moments of inertia about the centres of mass, axis z.
    """

    ab: float
    bc: float
    as1: float
    bs2: float
    m1: float
    m2: float
    js1: float
    js2: float

    @classmethod
    def from_robot(cls, robot: Robot, *, tip_frame: str = "C") -> "Planar2R":
        """Read the parameters, or raise NotApplicableError saying why the robot is not one."""
        import pinocchio as pin

        model = robot.model
        if model.njoints != 3 or model.nv != 2:
            raise NotApplicableError(f"{robot.name}: not a planar 2R arm ({model.nv} degrees of freedom); "
                                     "the paper's formulas apply to its 2R arm only")
        continuous = [str(model.names[j]) for j in (1, 2) if model.joints[j].shortname().startswith("JointModelRUB")]
        if continuous:
            raise NotApplicableError(f"{robot.name}: a 2-degree-of-freedom arm whose joint{'s' if len(continuous) > 1 else ''} "
                                     f"{' and '.join(continuous)} {'are' if len(continuous) > 1 else 'is'} continuous "
                                     "(unbounded: Pinocchio stores cos and sin); the paper's formulas are written for "
                                     "its 2R arm's revolute joints about z")
        for j in (1, 2):
            if model.joints[j].shortname() != "JointModelRZ":
                raise NotApplicableError(f"{robot.name}: joint {model.names[j]} is not revolute about z "
                                         f"({model.joints[j].shortname()})")
        if not model.existFrame(tip_frame):
            raise NotApplicableError(f"{robot.name}: no frame {tip_frame!r} at the end effector")
        pb = model.jointPlacements[2]
        pc = model.frames[model.getFrameId(tip_frame)].placement
        if model.frames[model.getFrameId(tip_frame)].parentJoint != 2:
            raise NotApplicableError(f"{robot.name}: frame {tip_frame!r} is not on link 2")
        if not (np.allclose(pb.rotation, np.eye(3)) and np.allclose(pb.translation[1:], 0)
                and np.allclose(pc.translation[1:], 0) and np.allclose(model.jointPlacements[1].translation, 0)):
            raise NotApplicableError(f"{robot.name}: links not along their x-axes as the paper's formulas need")
        inertias = []
        for j in (1, 2):
            inertia: pin.Inertia = model.inertias[j]
            if not np.allclose(inertia.lever[1:], 0):
                raise NotApplicableError(f"{robot.name}: centre of mass of link {j} is off the link axis")
            inertias.append((float(inertia.mass), float(inertia.lever[0]), float(inertia.inertia[2, 2])))
        (m1, as1, js1), (m2, bs2, js2) = inertias
        return cls(ab=float(pb.translation[0]), bc=float(pc.translation[0]), as1=as1, bs2=bs2, m1=m1, m2=m2,
                   js1=js1, js2=js2)


def planar_loads(settings, robot_name: str) -> tuple[float, float]:
    """(gy, RT): gravity along y (m/s^2, = -g*cg) and the paper's RT (N, a -y force at C).

    Raises NotApplicableError for gravity or a load with an x or z component (the printed formulas
    have neither).
    """
    g = settings.gravity_vector
    f = settings.load_force
    if abs(g[0]) > 0 or abs(g[2]) > 0:
        raise NotApplicableError(f"{robot_name}: the paper's formulas take gravity along y only")
    if abs(f[0]) > 0 or abs(f[2]) > 0:
        raise NotApplicableError(f"{robot_name}: the paper's formulas take the load RT along y only")
    if settings.load is not None and settings.load.frame != "C":
        raise NotApplicableError(f"{robot_name}: the paper's formulas take the load at C")
    return float(g[1]), float(-f[1])
