"""A joint planner that resolves its limits once and plans many motions with them.

``plan_joint`` resolves the limits (overrides, speed scale, soft and mimic limits) on every
call; a program that plans many moves with the same limits — a pick-and-place cycle, a
sampling-based planner's steering, a benchmark — pays that each time. :class:`JointPlanner`
is ruckig's reused calculator for armature: limits resolved and packed at construction,
then :meth:`JointPlanner.plan` per motion::

    planner = JointPlanner(robot, "jerk", j_max=200.0)
    traj = planner.plan(q_start, q_goal)      # the same Trajectory as plan_joint's

A rest-to-rest ``"jerk"`` or ``"quintic"`` plan goes straight to its compiled kernel; every
other case, and every input the kernel refuses, goes through :func:`plan_joint` with the
planner's settings, which plans or raises as it always does.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from armature._errors import InputError
from armature.trajectory._joint import PROFILES, _passes, _rest_pack, plan_joint
from armature.trajectory._kernels import jerk_rest, quintic_rest_plan
from armature.trajectory._limits import resolve_limits
from armature.trajectory._trajectory import Limits, Trajectory, assembled, planned

__all__ = ["JointPlanner"]

_NO_ATOL = np.zeros(3)
_NO_ATOL.setflags(write=False)


class JointPlanner:
    """Joint motions of one robot under limits resolved once (see :func:`plan_joint`).

    Args:
        robot: The :class:`~armature.Robot`.
        profile: ``"jerk"`` (default), ``"quintic"``, ``"cubic"`` or ``"trapezoid"``.
        v_max: Velocity limits [rad/s | m/s], scalar or shape (dof,), replacing the robot's.
        a_max: Acceleration limits [/s²], scalar or shape (dof,), replacing the robot's.
        j_max: Jerk limits [/s³], scalar or shape (dof,), replacing the robot's.
        speed_scale: Global speed override in (0, ∞), as :func:`plan_joint`'s.
        sync: ``"time"`` or ``"phase"`` synchronisation (trapezoid, jerk).
        soft_limits: Honour URDF ``safety_controller`` soft limits (default True).

    Raises:
        InputError: An unknown profile or sync, a limit that is not positive or has the
            wrong shape, a non-positive speed scale (at construction, not per plan).

    The planner is immutable and holds no scratch state: one planner may serve several
    threads.
    """

    __slots__ = ("_robot", "_profile", "_kw", "_limits", "_pack", "_names")
    _robot: Any
    _profile: str
    _kw: dict[str, Any]
    _limits: Limits
    _pack: Any
    _names: tuple[str, ...]

    def __init__(
        self,
        robot: Any,
        profile: str = "jerk",
        *,
        v_max: ArrayLike | None = None,
        a_max: ArrayLike | None = None,
        j_max: ArrayLike | None = None,
        speed_scale: float = 1.0,
        sync: str = "time",
        soft_limits: bool = True,
    ) -> None:
        if profile not in PROFILES:
            raise InputError("profile", f"unknown {profile!r}; valid: {', '.join(PROFILES)}")
        if sync not in ("time", "phase"):
            raise InputError("sync", f"unknown {sync!r}; valid: 'time', 'phase'")
        kw: dict[str, Any] = {"v_max": v_max, "a_max": a_max, "j_max": j_max,
                              "speed_scale": speed_scale, "soft_limits": soft_limits}  # fmt: skip
        lim, mim = resolve_limits(robot, **kw)  # raises on bad limits, now rather than later
        pack, finite, names = _rest_pack(robot, lim, mim)
        fast = (profile == "jerk" and sync == "time" and finite) or profile == "quintic"
        put = object.__setattr__
        put(self, "_robot", robot)
        put(self, "_profile", profile)
        put(self, "_kw", {**kw, "sync": sync})
        put(self, "_limits", lim)
        put(self, "_pack", pack if fast else None)
        put(self, "_names", names)

    def __setattr__(self, name: str, value: Any) -> None:
        raise InputError(name, "a JointPlanner is immutable: make a new one to change it")

    @property
    def robot(self) -> Any:
        """The robot planned for."""
        return self._robot

    @property
    def profile(self) -> str:
        """The time scaling (see :func:`plan_joint`)."""
        return self._profile

    @property
    def limits(self) -> Limits:
        """The resolved limits every plan is checked against."""
        return self._limits

    def plan(self, q_start: ArrayLike, q_goal: ArrayLike) -> Trajectory:
        """The motion from ``q_start`` to ``q_goal`` (rest to rest), shape (dof,) each.

        The same :class:`Trajectory` as ``plan_joint(robot, q_start, q_goal, profile,
        **settings)``, checked against every limit and the goal state; raises what
        :func:`plan_joint` raises for the same input. Every plan is a new trajectory: no
        two share data (the planner keeps no buffers).
        """
        pack = self._pack
        if pack is not None:
            if self._profile == "jerk":
                # float64 (dof,) arrays go to the kernel as they are: the conversions
                # cost a tenth of the plan; anything else is converted first
                got = None
                if type(q_start) is np.ndarray and type(q_goal) is np.ndarray:
                    try:
                        got = jerk_rest(q_start, q_goal, pack)
                    except TypeError:  # another dtype, layout or dimension
                        pass
                if got is None:
                    got = self._jerk_converted(q_start, q_goal)
                K, b, c = got
                if K > 0:
                    return assembled(b, c, self._names, self._limits, self._robot, "jerk")
            else:
                q0 = np.ascontiguousarray(q_start, dtype=np.float64)
                q1 = np.ascontiguousarray(q_goal, dtype=np.float64)
                if q0.ndim == 1 and q1.ndim == 1:
                    out_b = np.empty(2)
                    out_c = np.empty((1, 6, q0.size))
                    T = quintic_rest_plan(q0, q1, pack, 0.0, out_b, out_c)
                    if T > 0.0 and _passes(out_b, out_c, q0, q1, self._limits, _NO_ATOL):
                        return planned(out_b, out_c, self._names, self._limits, self._robot,
                                       "quintic")  # fmt: skip
        return plan_joint(self._robot, q_start, q_goal, self._profile, **self._kw)

    def _jerk_converted(self, q_start: ArrayLike, q_goal: ArrayLike) -> tuple[int, Any, Any]:
        """:func:`jerk_rest` on the inputs as ``plan_joint`` converts them; K ≤ 0 else."""
        try:
            q0 = np.ascontiguousarray(q_start, dtype=np.float64)
            q1 = np.ascontiguousarray(q_goal, dtype=np.float64)
        except (TypeError, ValueError):  # plan_joint reports it
            return -1, None, None
        if q0.ndim != 1 or q1.ndim != 1:
            return -1, None, None
        return jerk_rest(q0, q1, self._pack)  # type: ignore[no-any-return]

    def __repr__(self) -> str:
        return f"JointPlanner({self._robot.name!r}, {self._profile!r})"
