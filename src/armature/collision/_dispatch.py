"""``armature.plan_path``: one name for timing a path and for planning one around obstacles."""

from __future__ import annotations

from typing import Any

__all__ = ["plan_path"]


def plan_path(first: Any, *args: Any, **kw: Any) -> Any:
    """``plan_path(scene, q_start, q_goal, ...)`` or ``plan_path(robot, waypoints, ...)``.

    With a :class:`~armature.Scene` first, a collision-free joint path from ``q_start`` to
    ``q_goal`` (:func:`armature.collision.plan_path`, a ``PathResult``). With a
    :class:`~armature.Robot` first, the time-optimal trajectory through ``waypoints``
    (:func:`armature.trajectory.plan_path`, TOPP-RA, a ``Trajectory``).
    """
    from armature.collision import Scene

    if isinstance(first, Scene):
        from armature.collision import plan_path as plan

        return plan(first, *args, **kw)
    from armature.trajectory import plan_path as timed

    return timed(first, *args, **kw)
