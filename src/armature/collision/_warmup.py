"""Compile ahead the collision kernels a robot's scenes use (``armature warmup --collision``).

The collision kernels compile for the argument types of their one call site, so the way to
compile them is to make those calls: a scene of the robot's own geometry with one of each
obstacle family, its checks, and a short plan with each edge check.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["beside", "warm"]

_started = False


def warm(robot: Any) -> list[str]:
    """Make the first call of every collision kernel ``robot``'s scenes use; the parts done.

    Args:
        robot: The robot (its URDF collision geometry, or the stick-capsule fallback).

    Returns:
        The names of the parts exercised, for the command's report.
    """
    from armature.collision import plan_path

    scene = _scene_of(robot)
    lo, hi = robot.lower, robot.upper
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
    span = np.where(np.isfinite(lo) & np.isfinite(hi), hi - lo, 2.0)
    q0 = np.clip(robot.q_zero, lo, hi)
    q1 = np.clip(mid + 0.1 * span, lo, hi)
    scene.in_collision(q0)
    # both single checks: the scene takes one (convex-only where no mesh needs its
    # triangles), and a later scene with a non-convex mesh the other
    from armature.collision._compile import first_call
    from armature.collision._kernels import _single

    handle = scene._handled()[1]
    for check in (_single.check_convex, _single.check_one):
        first_call(check, handle, np.array(q0, dtype=np.float64), robot.dof, 0.0)
    scene.in_collision(np.vstack([q0, q1]))
    scene.distance(q0)
    scene.contacts(q0, margin=0.01)
    scene.check_path(np.vstack([q0, q1]), resolution=0.05)
    for continuous in (False, True):
        plan_path(scene, q0, q1, timeout=0.05, seed=0, continuous=continuous)
    return ["collision checks", "distances", "planner (sampled and certified edges)"]


def _scene_of(robot: Any) -> Any:
    # a scene of the robot's own geometry and a far obstacle of each family: every pair
    # kind packed, nothing in contact
    import warnings

    from armature._errors import GeometryWarning
    from armature.collision import Scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GeometryWarning)  # stick models: said at real use
        scene = Scene(robot)
    far = np.eye(4)
    far[:3, 3] = (0.0, 0.0, -50.0)
    scene.add_box("_warm_box", (0.1, 0.1, 0.1), far)
    scene.add_sphere("_warm_sphere", 0.05, far)
    scene.add_cylinder("_warm_cylinder", 0.05, 0.1, far)
    scene.add_points("_warm_points", far[:3, 3][None, :] + np.zeros((4, 3)), radius=0.01)
    return scene


def beside() -> bool:
    """On a cold cache: compile the planner's and the batch check's kernels in a helper.

    Called by the first collision kernel of a process that finds it uncached (a new
    user's first ``in_collision``): the helper (``python -m armature.collision._warmup``)
    plans and checks on a scene of a built-in model (the kernels' types do not depend on
    the robot) while this process compiles its own kernel, the planner first (the
    longest); a kernel this process needs while the helper compiles it is waited for on
    its lock and loaded (:class:`armature.kinematics._kernels._sig.compiling`). Once per
    process; under the conditions of armature's other compile helpers (two CPUs, a free
    core, not inside a helper, ``ARMATURE_JIT_BACKGROUND`` not ``0``), and only while the
    planner is not cached. Returns whether a helper started.
    """
    global _started
    import os

    from armature.collision._kernels import _plan
    from armature.kinematics._kernels._sig import _busy, cached, spawn

    if (
        _started
        or os.environ.get("ARMATURE_JIT_BACKGROUND", "1") == "0"
        or (os.cpu_count() or 1) < 2
        or cached(_plan.drive)
        or _busy()
    ):
        return False
    _started = True
    return spawn(["-m", "armature.collision._warmup"])


def ahead() -> None:
    """The helper's work: the planner's kernels first, then the batch check and distance.

    The planner's kernels in reverse order: the edge checks before the tree search (see
    ``_planning.HELPER_ORDER``).
    """
    from armature import models
    from armature.collision import _planning, plan_path

    _planning.HELPER_ORDER = True
    robot = models.puma560()
    scene = _scene_of(robot)
    lo, hi = robot.lower, robot.upper
    q0 = np.clip(robot.q_zero, lo, hi)
    q1 = np.clip(q0 + 0.1, lo, hi)
    for continuous in (True, False):
        plan_path(scene, q0, q1, timeout=0.05, seed=0, continuous=continuous)
    scene.in_collision(np.vstack([q0, q1]))
    scene.distance(q0)
    scene.check_path(np.vstack([q0, q1]), resolution=0.05, continuous=True)


if __name__ == "__main__":
    ahead()
