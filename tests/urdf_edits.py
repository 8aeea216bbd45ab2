"""Edits of a robot's URDF for the tests: a second description of the same machine that differs on purpose."""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path


def perturbed(robot, tmp_path: Path, old: str, new: str):
    """The same robot (Pinocchio's model untouched) whose URDF file, read by the Lagrangian only, differs."""
    text = Path(robot.path).read_text(encoding="utf-8")
    assert text.count(old) == 1
    data = text.replace(old, new).encode("utf-8")
    path = tmp_path / Path(robot.path).name
    path.write_bytes(data)
    return dataclasses.replace(robot, path=path, sha256=hashlib.sha256(data).hexdigest(), urdf=data)
