"""Checks of the user's arguments, shared by the controller and its manipulators.

Bad input is refused in the user's process, with the argument named, before anything
reaches the loop.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError, JointLimitError

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["check_duration", "check_q", "check_speed"]

FloatArray = NDArray[np.float64]


def check_q(
    robot: Robot,
    q: Any,
    argument: str,
    lower: FloatArray | None = None,
    upper: FloatArray | None = None,
) -> FloatArray:
    """``q`` as a float64 (dof,) array inside the joint limits, or an error naming it.

    Args:
        robot: The robot (its joint names, and its limits by default).
        q: The candidate, shape (dof,) [rad | m].
        argument: The argument's name, for the error.
        lower: Lower limits to hold it to (default the robot's): a controller's
            resolved ones, soft and mimic limits included.
        upper: Upper limits, likewise.

    Raises:
        InputError: Wrong shape, or NaN / infinite entries.
        JointLimitError: A joint outside its limits.
    """
    try:
        a = np.array(q, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(argument, f"expected joint positions, got {type(q).__name__}") from None
    if a.shape != (robot.dof,):
        raise InputError(argument, f"expected shape ({robot.dof},), got {a.shape}")
    if not np.isfinite(a).all():
        i = int(np.flatnonzero(~np.isfinite(a))[0])
        raise InputError(f"{argument}[{i}]", f"joint '{robot.joint_names[i]}' is {a[i]}")
    lo = robot.lower if lower is None else lower
    hi = robot.upper if upper is None else upper
    bad = np.flatnonzero((a < lo - 1e-12) | (a > hi + 1e-12))
    if bad.size:
        i = int(bad[0])
        raise JointLimitError(
            joint=robot.joint_names[i],
            value=float(a[i]),
            lower=float(lo[i]),
            upper=float(hi[i]),
            unit="m" if robot.is_prismatic[i] else "rad",
        )
    return a


def check_speed(speed: Any) -> float:
    """A speed fraction in (0, 1], or an :class:`InputError`."""
    try:
        s = float(speed)
    except (TypeError, ValueError):
        raise InputError("speed", f"must be a number in (0, 1], not {speed!r}") from None
    if not (np.isfinite(s) and 0 < s <= 1):
        raise InputError("speed", f"must be a fraction of the limits in (0, 1], not {speed!r}")
    return s


def check_duration(x: Any, argument: str) -> float:
    """A finite time >= 0 [s], or an :class:`InputError` naming ``argument``."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise InputError(argument, f"must be a time [s], not {x!r}") from None
    if not (np.isfinite(v) and v >= 0):
        raise InputError(argument, f"must be a finite time >= 0 [s], not {x!r}")
    return v
