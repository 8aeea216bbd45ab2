"""yourdfpy's reading of a URDF as plain data (:class:`Reading`), kept on disk by the bytes' sha256.

dynval reads a URDF with a second parser, *yourdfpy*, for two things: :func:`dynval.robots.load_robot`
cross-checks the file with it, and the ``lagrange`` reference derives its equations from yourdfpy's tree
(:mod:`dynval.references.lagrange.tree`), independently of Pinocchio's. Importing yourdfpy costs more than a
dynamics check (it imports trimesh, scipy.spatial and networkx: about half of a ``dynval validate``'s
start-up). What it reads from given bytes depends only on those bytes and on yourdfpy's and trimesh's
versions, so it is kept as data: a JSON entry in the disk store (:mod:`dynval.store`) keyed by the bytes'
sha256, both versions and this module's source. A second run on the same file never imports yourdfpy.

The entry is data, never code: it is read back by ``json.loads`` into the dataclasses below. It is signed and
owned like every entry of the store (a planted entry could change what the reference computes), and one that
is refused or does not hold a reading is ignored: the file is read again by yourdfpy and the entry replaced.
Nothing is said then (a refused entry costs only the import; a warning here would reach every command that
loads a robot, ``python -W error`` runs included); the lagrange cache, whose entries are executed, says why it
refuses one. Floats are written as the shortest repr that reads back to the same float64
bits, so a cached reading and a fresh one are equal to the bit: the reports do not depend on which was used.

Units as the URDF gives them: lengths m, angles rad (already turned into 4x4 matrices by yourdfpy: an origin
maps the child frame to the parent frame, R = Rz(yaw) Ry(pitch) Rx(roll)), masses kg, inertias kg*m^2 about
the centre of mass in the inertial frame's axes.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from .errors import ModelError
from .store import CacheUnavailable, Lookup, cache_dir, read_signed, signing_key, write_signed

#: The signed first line's tag of a reading's entry, and the entries' format (part of every key).
TAG = "dynval-urdf-reading"
FORMAT = "json/1"
#: The packages whose code decides what yourdfpy reads (their versions are part of the key).
READERS = ("yourdfpy", "trimesh")
#: Largest reading entry read or written (bytes; a URDF at the joint limit gives well under this).
MAX_READING_BYTES = 16 * 1024 * 1024

Matrix = tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class JointReading:
    """A ``<joint>`` as yourdfpy gave it: ``origin`` (4x4, parent link frame <- joint frame) and ``axis``
    (joint frame) or None when the file has none; ``mimic``: (leader joint, multiplier or None, offset or None)."""

    name: str
    type: str
    parent: str
    child: str
    origin: Matrix | None
    axis: tuple[float, ...] | None
    mimic: tuple[str, float | None, float | None] | None = None


@dataclass(frozen=True)
class InertialReading:
    """A link's ``<inertial>``: mass (kg), origin (4x4, link frame <- inertial frame), inertia (3x3, kg*m^2
    about the centre of mass in the inertial frame's axes); None where the file has none."""

    mass: float | None
    origin: Matrix | None
    inertia: Matrix | None


@dataclass(frozen=True)
class LinkReading:
    name: str
    inertial: InertialReading | None


@dataclass(frozen=True)
class Reading:
    """yourdfpy's reading of one URDF: the robot's name, its joints and links in file order."""

    name: str
    joints: tuple[JointReading, ...]
    links: tuple[LinkReading, ...]


_MEMORY: dict[str, Reading] = {}


def read_urdf(data: bytes, *, label: str = "URDF", path: str | None = None) -> Reading:
    """yourdfpy's reading of the URDF ``data`` (meshes never loaded), from this process's memory, the disk
    store, or yourdfpy now (then stored). The caller has checked the bytes as XML
    (:func:`dynval.robots.check_xml_safe`).

    Raises:
        ModelError: yourdfpy cannot read the file (``label`` names it; ``path`` is carried, default ``label``).
    """
    sha = hashlib.sha256(data).hexdigest()
    hit = _MEMORY.get(sha)
    if hit is not None:
        return hit
    key = reading_key(sha)
    folder: Path | None = None
    secret = b""
    try:
        folder, secret = cache_dir(), signing_key()
        found = read_signed(folder, entry_name(key), key, secret=secret, tag=TAG, limit=MAX_READING_BYTES)
    except CacheUnavailable:  # computed without the store (the lagrange reference says why when it runs)
        folder, found = None, Lookup(None)
    reading = _decode(found.body) if found.body is not None else None
    if reading is None:  # a miss, a refused entry (found.refused says why) or one that holds no reading
        reading = _read_with_yourdfpy(data, label=label, path=label if path is None else path)
        if folder is not None:
            write_signed(folder, entry_name(key), key, _encode(reading), secret=secret, tag=TAG,
                         limit=MAX_READING_BYTES)  # a failed write only costs the next run the import
    _MEMORY[sha] = reading
    return reading


def reader_versions() -> str:
    """The versions of the packages whose code decides what yourdfpy reads (:data:`READERS`), as one string."""
    return "\0".join(f"{name}={_version(name)}" for name in READERS)


def reading_key(urdf_sha256: str) -> str:
    """The key of one URDF's reading: its sha256, the readers' versions, this module's source, the format."""
    versions = reader_versions()
    source = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:16]
    return hashlib.sha256(f"{TAG}\0{FORMAT}\0{versions}\0{source}\0{urdf_sha256}".encode()).hexdigest()


def entry_name(key: str) -> str:
    """The file name of ``key``'s entry in the cache folder."""
    return f"urdf-reading-{key[:32]}.json"


def clear_memory_cache() -> None:
    """Forget the readings of this process (the disk entries stay)."""
    _MEMORY.clear()


#: The versions read in this process (package name -> version; importlib.metadata takes ~7 ms a package, and
#: every lagrange call makes its cache key: what this process imported does not change while it runs).
_VERSIONS: dict[str, str] = {}


def _version(name: str) -> str:
    if name not in _VERSIONS:
        try:
            _VERSIONS[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            _VERSIONS[name] = "absent"
    return _VERSIONS[name]


def _read_with_yourdfpy(data: bytes, *, label: str, path: str) -> Reading:
    import yourdfpy  # start-up time: it imports trimesh and scipy.spatial; only on a first reading

    logging.getLogger("yourdfpy").setLevel(logging.CRITICAL)  # its log lines would break one-line errors
    try:  # the bytes already checked, not the file again (it could have changed since)
        urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False, load_meshes=False,
                                  load_collision_meshes=False)
    except Exception as exc:
        raise ModelError(f"{label}: yourdfpy cannot read it: {' '.join(str(exc).split())}", path=path) from None
    robot = urdf.robot
    joints = tuple(JointReading(name=str(j.name), type=str(j.type), parent=str(j.parent), child=str(j.child),
                                origin=_matrix(j.origin), axis=_vector(j.axis),
                                mimic=None if j.mimic is None else (str(j.mimic.joint), _number(j.mimic.multiplier),
                                                                    _number(j.mimic.offset)))
                   for j in robot.joints)
    links = tuple(LinkReading(name=str(link.name), inertial=None if link.inertial is None else InertialReading(
        mass=_number(link.inertial.mass), origin=_matrix(link.inertial.origin), inertia=_matrix(link.inertial.inertia)))
        for link in robot.links)
    return Reading(name=str(robot.name), joints=joints, links=links)


def _number(x: Any) -> float | None:
    return None if x is None else float(x)


def _vector(x: Any) -> tuple[float, ...] | None:
    return None if x is None else tuple(float(v) for v in list(x))


def _matrix(x: Any) -> Matrix | None:
    return None if x is None else tuple(tuple(float(v) for v in row) for row in list(x))


def _encode(reading: Reading) -> str:
    return json.dumps({"name": reading.name,
                       "joints": [[j.name, j.type, j.parent, j.child, j.origin, j.axis,
                                   None if j.mimic is None else list(j.mimic)] for j in reading.joints],
                       "links": [[link.name, None if link.inertial is None else
                                  [link.inertial.mass, link.inertial.origin, link.inertial.inertia]]
                                 for link in reading.links]}, separators=(",", ":"))


def _decode(body: str) -> Reading | None:
    """The :class:`Reading` an entry holds, or None when it holds something else (never executed)."""
    try:
        doc = json.loads(body)
        joints = tuple(JointReading(name=_text(n), type=_text(t), parent=_text(p), child=_text(c),
                                    origin=_grid(o, 4), axis=_row(a),
                                    mimic=None if m is None else (_text(m[0]), _maybe(m[1]), _maybe(m[2])))
                       for n, t, p, c, o, a, m in doc["joints"])
        links = tuple(LinkReading(name=_text(n), inertial=None if i is None else InertialReading(
            mass=_maybe(i[0]), origin=_grid(i[1], 4), inertia=_grid(i[2], 3))) for n, i in doc["links"])
        return Reading(name=_text(doc["name"]), joints=joints, links=links)
    except (ValueError, TypeError, KeyError, IndexError):
        return None


def _text(x: Any) -> str:
    if not isinstance(x, str):
        raise TypeError("not a string")
    return x


def _maybe(x: Any) -> float | None:
    if x is None:
        return None
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError("not a number")
    return float(x)


def _row(x: Any) -> tuple[float, ...] | None:
    if x is None:
        return None
    out = tuple(_maybe(v) for v in x)
    if None in out:
        raise TypeError("not a vector")
    return out  # type: ignore[return-value]


def _grid(x: Any, size: int) -> Matrix | None:
    if x is None:
        return None
    rows = tuple(_row(r) for r in x)
    if len(rows) != size or any(r is None or len(r) != size for r in rows):
        raise TypeError("not a square matrix")
    return rows  # type: ignore[return-value]
