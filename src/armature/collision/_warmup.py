"""Compile ahead the collision kernels a robot's scenes use (``armature warmup --collision``).

The collision kernels compile for the argument types of their one call site, so the way to
compile them is to make those calls: a scene of the robot's own geometry with one of each
obstacle family, its checks, and a short plan with each edge check.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["warm"]


def warm(robot: Any) -> list[str]:
    """Make the first call of every collision kernel ``robot``'s scenes use; the parts done.

    Args:
        robot: The robot (its URDF collision geometry, or the stick-capsule fallback).

    Returns:
        The names of the parts exercised, for the command's report.
    """
    import warnings

    from armature._errors import GeometryWarning
    from armature.collision import Scene, plan_path

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GeometryWarning)  # stick models: said at real use
        scene = Scene(robot)
    lo, hi = robot.lower, robot.upper
    # a far obstacle of each family: every pair kind packed, nothing in contact
    far = np.eye(4)
    far[:3, 3] = (0.0, 0.0, -50.0)
    scene.add_box("_warm_box", (0.1, 0.1, 0.1), far)
    scene.add_sphere("_warm_sphere", 0.05, far)
    scene.add_cylinder("_warm_cylinder", 0.05, 0.1, far)
    scene.add_points("_warm_points", far[:3, 3][None, :] + np.zeros((4, 3)), radius=0.01)
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
    span = np.where(np.isfinite(lo) & np.isfinite(hi), hi - lo, 2.0)
    q0 = np.clip(robot.q_zero, lo, hi)
    q1 = np.clip(mid + 0.1 * span, lo, hi)
    scene.in_collision(q0)
    scene.in_collision(np.vstack([q0, q1]))
    scene.distance(q0)
    scene.contacts(q0, margin=0.01)
    scene.check_path(np.vstack([q0, q1]), resolution=0.05)
    for continuous in (False, True):
        plan_path(scene, q0, q1, timeout=0.05, seed=0, continuous=continuous)
    return ["collision checks", "distances", "planner (sampled and certified edges)"]
