"""A perturbed robot of a sweep case: its URDF rewritten with scaled masses and inertias.

:func:`perturb_urdf` rewrites the URDF with every listed link's ``<mass>`` scaled by its mass factor
and its ``<inertia>`` (ixx, ixy, ixz, iyy, iyz, izz, kg*m^2 about the centre of mass) by its inertia
factor; ``<visual>`` and ``<collision>`` are dropped (meshes are never loaded, and relative mesh paths
would not resolve from the temporary folder the case writes it to). The text is parsed with
defusedxml (no DTD, entities or external references).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any, Mapping

import defusedxml.ElementTree as DET

from ..errors import ModelError

INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


@dataclass(frozen=True)
class Factors:
    """Scale factors of one case, link by link (dimensionless, > 0): ``mass`` of ``<mass>``,
    ``inertia`` of the six ``<inertia>`` entries."""

    mass: Mapping[str, float] = field(default_factory=dict)
    inertia: Mapping[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (part of the case id and of ``sweep.json``)."""
        return {"mass": dict(self.mass), "inertia": dict(self.inertia)}


def _parse(data: bytes) -> ET.Element:
    return DET.fromstring(data, forbid_dtd=True, forbid_entities=True, forbid_external=True)


def massive_links(data: bytes) -> tuple[str, ...]:
    """Names of the URDF links whose ``<inertial>`` has a mass > 0, in document order."""
    root = _parse(data)
    out = []
    for link in root.findall("link"):
        mass = link.find("inertial/mass")
        try:
            if mass is not None and float(mass.get("value", "0")) > 0:
                out.append(str(link.get("name")))
        except ValueError:
            continue
    return tuple(out)


def perturb_urdf(data: bytes, factors: Factors) -> str:
    """The URDF text with masses and inertias scaled link by link (module docstring).

    Args:
        data: the URDF bytes (already checked by :func:`~dynval.robots.load_robot`).
        factors: the links' factors.

    Raises:
        ModelError: a factor names a link without ``<inertial>``.
    """
    root = _parse(data)
    links = {str(link.get("name")): link for link in root.findall("link")}
    for what, table in (("mass", factors.mass), ("inertia", factors.inertia)):
        for name, f in sorted(table.items()):
            link = links.get(name)
            inertial = None if link is None else link.find("inertial")
            if inertial is None:
                raise ModelError(f"perturbation: link {name!r} has no <inertial> to scale", element=name)
            if what == "mass":
                el = inertial.find("mass")
                el.set("value", repr(float(el.get("value")) * float(f)))
            else:
                el = inertial.find("inertia")
                if el is None:
                    raise ModelError(f"perturbation: link {name!r} has no <inertia> to scale", element=name)
                for key in INERTIA_KEYS:
                    if el.get(key) is not None:
                        el.set(key, repr(float(el.get(key)) * float(f)))
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
