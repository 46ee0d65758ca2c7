"""Bundled URDF robots (copies of public files; sources and licences in ``data/SOURCES.md``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from armature._errors import InputError
from armature.model._robot import Robot

__all__ = [
    "BUNDLED",
    "abb_irb2400",
    "bundled_path",
    "iiwa14_urdf",
    "kuka_kr6",
    "load_bundled",
    "panda_urdf",
    "puma560_urdf",
    "ur5_urdf",
]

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


# the collision meshes and SRDFs that ship with two of them (example-robot-data 6.0.0)
_PACKAGES = "packages"
_SRDF = {
    "panda_urdf": "example-robot-data/robots/panda_description/srdf/panda.srdf",
    "ur5_urdf": "example-robot-data/robots/ur_description/srdf/ur5.srdf",
}


def load_bundled(name: str, tip: str | None = None) -> Robot:
    """Load a bundled URDF robot, to its usual tip unless ``tip`` is given.

    The Panda and the UR5 come with their collision meshes (``package://`` resolves to the
    bundled copies) and their SRDF's disabled collision pairs, so ``am.Scene`` checks them
    exactly out of the box.
    """
    path = bundled_path(name)
    packages = path.parent / _PACKAGES
    srdf = packages / _SRDF[name] if name in _SRDF else None
    return Robot.from_urdf(path, tip=tip or BUNDLED[name][1], package_roots=[packages],
                           srdf=srdf)  # fmt: skip


# One function per bundled file, named as in BUNDLED (``am.models.panda_urdf()`` is
# ``am.models.get("panda_urdf")``); each loads a fresh Robot.


def panda_urdf(tip: str | None = None) -> Robot:
    """Franka Emika Panda (7R + fingers) from the bundled URDF, to ``panda_link8``.

    Args:
        tip: Another tip link (e.g. ``"panda_hand_tcp"``), or ``None`` for the default.
    """
    return load_bundled("panda_urdf", tip)


def ur5_urdf(tip: str | None = None) -> Robot:
    """Universal Robots UR5 (6R) from the bundled URDF, to ``tool0``.

    Args:
        tip: Another tip link, or ``None`` for the default.
    """
    return load_bundled("ur5_urdf", tip)


def iiwa14_urdf(tip: str | None = None) -> Robot:
    """KUKA LBR iiwa 14 R820 (7R) from the bundled URDF, to ``tool0``.

    Args:
        tip: Another tip link, or ``None`` for the default.
    """
    return load_bundled("iiwa14_urdf", tip)


def puma560_urdf(tip: str | None = None) -> Robot:
    """Unimation PUMA 560 (6R) from the bundled URDF (rtb-data), to ``link7``.

    Args:
        tip: Another tip link, or ``None`` for the default.
    """
    return load_bundled("puma560_urdf", tip)


def abb_irb2400(tip: str | None = None) -> Robot:
    """ABB IRB 2400 (6R) from the bundled URDF (ROS-Industrial), to ``tool0``.

    Args:
        tip: Another tip link, or ``None`` for the default.
    """
    return load_bundled("abb_irb2400", tip)


def kuka_kr6(tip: str | None = None) -> Robot:
    """KUKA KR6 R900 sixx (6R) from the bundled URDF (ROS-Industrial), to ``tool0``.

    Args:
        tip: Another tip link, or ``None`` for the default.
    """
    return load_bundled("kuka_kr6", tip)
