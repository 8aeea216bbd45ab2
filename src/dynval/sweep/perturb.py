"""A perturbed robot of a sweep case: its URDF rewritten with scaled masses and inertias, moved centres of mass.

:func:`perturb_urdf` rewrites the URDF link by link: ``<mass>`` times its mass factor; the
``<inertia>`` (ixx, ixy, ixz, iyy, iyz, izz, kg*m^2 about the centre of mass, in the ``<inertial>``
frame) times its inertia factor (all six entries: a positive factor keeps it positive definite and
within the triangle inequality), then ixx, iyy, izz times their per-axis factors (products of inertia
unchanged; a result that is not a physical inertia is refused when the robot is loaded, by
:mod:`dynval.urdf_checks`); the ``<inertial><origin xyz>`` (the centre of mass, m, in the link frame)
plus its shift (the inertia about the centre of mass is unchanged by the move). ``<visual>`` and ``<collision>`` are dropped (meshes are never loaded, and relative mesh paths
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
    """One case's changes, link by link (module docstring): ``mass`` factors of ``<mass>``, ``inertia``
    factors of the six ``<inertia>`` entries, ``inertia_axes`` factors (fx, fy, fz) of ixx, iyy, izz
    (dimensionless, > 0), ``com`` shifts (dx, dy, dz) of the centre of mass (m, link frame)."""

    mass: Mapping[str, float] = field(default_factory=dict)
    inertia: Mapping[str, float] = field(default_factory=dict)
    inertia_axes: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)
    com: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (part of the case key and of ``sweep.json``); empty parts left out (so a mass and
        inertia scaling keeps the form it had before per-axis and centre-of-mass changes existed)."""
        out: dict[str, Any] = {"mass": dict(self.mass), "inertia": dict(self.inertia)}
        if self.inertia_axes:
            out["inertia_axes"] = {k: list(v) for k, v in self.inertia_axes.items()}
        if self.com:
            out["com"] = {k: list(v) for k, v in self.com.items()}
        return out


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

    def part(name: str, tag: str) -> ET.Element:
        link = links.get(name)
        inertial = None if link is None else link.find("inertial")
        if inertial is None:
            raise ModelError(f"perturbation: link {name!r} has no <inertial> to change", element=name)
        if tag == "inertial":
            return inertial
        el = inertial.find(tag)
        if el is None:
            raise ModelError(f"perturbation: link {name!r} has no <{tag}> to scale", element=name)
        return el

    def scale(el: ET.Element, keys: tuple[str, ...], f: float) -> None:
        for key in keys:
            if el.get(key) is not None:
                el.set(key, repr(float(el.get(key)) * float(f)))

    for name, f in sorted(factors.mass.items()):
        scale(part(name, "mass"), ("value",), f)
    for name, f in sorted(factors.inertia.items()):
        scale(part(name, "inertia"), INERTIA_KEYS, f)
    for name, fs in sorted(factors.inertia_axes.items()):
        el = part(name, "inertia")
        for key, f in zip(("ixx", "iyy", "izz"), fs):
            scale(el, (key,), f)
    for name, shift in sorted(factors.com.items()):
        inertial = part(name, "inertial")
        origin = inertial.find("origin")
        if origin is None:
            origin = ET.SubElement(inertial, "origin")
        xyz = [float(x) for x in (origin.get("xyz") or "0 0 0").split()]
        origin.set("xyz", " ".join(repr(a + float(d)) for a, d in zip(xyz, shift)))
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
