"""Motion limits of one manipulator: joint and Cartesian, with defaults where a model has none."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError

__all__ = ["Limits", "default_following_error", "default_limits", "resolve_control_limits"]

FloatArray = NDArray[np.float64]

# Moderate defaults for models that give no velocity/acceleration/jerk limits (DH tables,
# most URDFs): revolute [rad/s, rad/s², rad/s³], prismatic [m/s, m/s², m/s³].
_REVOLUTE = (1.0, 4.0, 40.0)
_PRISMATIC = (0.25, 1.0, 10.0)


@dataclass(frozen=True, slots=True)
class Limits:
    """Limits the trajectory generator respects.

    Attributes:
        velocity: Joint velocity limits [rad/s | m/s], shape (dof,).
        acceleration: Joint acceleration limits [rad/s² | m/s²], shape (dof,).
        jerk: Joint jerk limits [rad/s³ | m/s³], shape (dof,).
        linear: Cartesian tool ``(speed [m/s], acceleration [m/s²], jerk [m/s³])``.
        angular: Cartesian tool ``(speed [rad/s], acceleration [rad/s²], jerk [rad/s³])``.
        tool_speed: Reduced-speed mode: the tool's speed bound [m/s] (ISO 10218: 0.25), or
            ``None`` when off.
        lower, upper: Position limits [rad | m], shape (dof,): the robot's, tightened by
            URDF soft limits and mimic joints (``trajectory.resolve_limits``); ``None``
            means the robot's own.
    """

    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    linear: tuple[float, float, float] = (0.25, 1.0, 10.0)
    angular: tuple[float, float, float] = (1.0, 4.0, 40.0)
    tool_speed: float | None = None
    lower: FloatArray | None = None
    upper: FloatArray | None = None

    def updated(self, **kw: Any) -> Limits:
        """A copy with some fields replaced (each checked: positive and finite).

        Raises:
            InputError: A value is not positive and finite, or has the wrong shape.
        """
        dof = self.velocity.size
        out: dict[str, Any] = {}
        for k, v in kw.items():
            if v is None and k != "tool_speed":
                continue
            if k in ("velocity", "acceleration", "jerk"):
                a = (
                    np.broadcast_to(np.asarray(v, np.float64), (dof,)).copy()
                    if np.ndim(v) == 0
                    else np.asarray(v, np.float64)
                )
                if a.shape != (dof,):
                    raise InputError(k, f"expected a scalar or shape ({dof},), got {a.shape}")
                _check_positive(a, k)
                out[k] = a
            elif k in ("linear", "angular"):
                t = tuple(float(x) for x in v)
                if len(t) != 3:
                    raise InputError(k, "expected (speed, acceleration, jerk)")
                _check_positive(np.array(t), k)
                out[k] = t
            elif k == "tool_speed":
                if v is not None:
                    _check_positive(np.array([float(v)]), k)
                out[k] = None if v is None else float(v)
            else:
                raise InputError(
                    k,
                    "unknown limit; valid: velocity, acceleration, jerk, linear, angular, "
                    "tool_speed",
                )
        return replace(self, **out)


def _check_positive(a: FloatArray, name: str) -> None:
    bad = ~(np.isfinite(a) & (a > 0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{name}[{i}]", f"must be positive and finite, not {a[i]!r}")


def default_limits(
    velocity: FloatArray, acceleration: FloatArray, jerk: FloatArray, prismatic: NDArray[np.bool_]
) -> Limits:
    """The model's limits, with the module's defaults where they are infinite or missing."""
    out = []
    for arr, k in ((velocity, 0), (acceleration, 1), (jerk, 2)):
        d = np.where(prismatic, _PRISMATIC[k], _REVOLUTE[k])
        a = np.asarray(arr, np.float64)
        out.append(np.where(np.isfinite(a) & (a > 0), a, d))
    return Limits(out[0], out[1], out[2])


def resolve_control_limits(robot: Any) -> Limits:
    """The limits a controller holds for ``robot``: the trajectory layer's, one set for both.

    Position, velocity and acceleration limits come from
    :func:`armature.trajectory.resolve_limits` (mimic joints' limits and URDF soft limits
    folded in, as ``plan_joint`` enforces them); a velocity, acceleration or jerk the
    model does not give takes the module's moderate default (a controller needs finite
    limits to brake).
    """
    from armature.trajectory._limits import resolve_limits

    lim, _ = resolve_limits(robot)
    out = default_limits(lim.velocity, lim.acceleration, lim.jerk, robot.is_prismatic)
    lo = np.array(lim.lower, np.float64)
    hi = np.array(lim.upper, np.float64)
    lo.setflags(write=False)
    hi.setflags(write=False)
    return replace(out, lower=lo, upper=hi)


def default_following_error(robot: Any, lim: Limits, value: Any) -> FloatArray:
    """The following-error bound per joint [rad | m]: ``value`` checked, or the default.

    The default is 0.25 s of travel at the velocity limit, at least 0.05 rad (0.01 m): a
    servo that lags more than that is not following.

    Raises:
        InputError: ``value`` is not positive, or has the wrong shape.
    """
    dof = robot.dof
    if value is None:
        floor = np.where(robot.is_prismatic, 0.01, 0.05)
        return np.maximum(0.25 * lim.velocity, floor)
    a = np.asarray(value, np.float64)
    a = np.broadcast_to(a, (dof,)).copy() if a.ndim == 0 else a
    if a.shape != (dof,):
        raise InputError("following_error", f"expected a scalar or shape ({dof},), got {a.shape}")
    bad = ~(a > 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"following_error[{i}]", f"must be positive, not {a[i]!r}")
    return a
