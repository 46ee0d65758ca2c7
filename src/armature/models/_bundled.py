"""Bundled URDF robots (copies of public files; sources and licences in ``data/SOURCES.md``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from armature._errors import InputError
from armature.model._robot import Robot

__all__ = ["BUNDLED", "bundled_path", "load_bundled"]

# name -> (file, default tip)
BUNDLED: dict[str, tuple[str, str]] = {
    "panda_urdf": ("franka_panda.urdf", "panda_link8"),
    "ur5_urdf": ("ur5.urdf", "tool0"),
    "iiwa14_urdf": ("kuka_lbr_iiwa_14_r820.urdf", "tool0"),
    "puma560_urdf": ("puma560.urdf", "link7"),
    "abb_irb2400": ("abb_irb2400.urdf", "tool0"),
    "kuka_kr6": ("kuka_kr6r900sixx.urdf", "tool0"),
}


def bundled_path(name: str) -> Path:
    """Path of a bundled URDF by model name (see :data:`BUNDLED`)."""
    if name not in BUNDLED:
        raise InputError("model", f"unknown bundled model {name!r}; valid: {', '.join(BUNDLED)}")
    return Path(str(resources.files("armature.models") / "data" / BUNDLED[name][0]))


def load_bundled(name: str, tip: str | None = None) -> Robot:
    """Load a bundled URDF robot, to its usual tip unless ``tip`` is given."""
    path = bundled_path(name)
    return Robot.from_urdf(path, tip=tip or BUNDLED[name][1])
