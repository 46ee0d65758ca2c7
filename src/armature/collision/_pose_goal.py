"""Collision-free IK and planning to a tool pose (MoveIt's pose targets).

:func:`free_ik` returns the IK solutions of a tool pose that the scene finds free: every
closed-form solution where the robot has a closed form (2π-equivalents included), else
the numeric solver from ``q0`` and then from random starts inside the limits; each one
FK-verified by the solver and checked by the scene, nearest ``q0`` first. A redundant
arm (more than 6 joints) takes the numeric solver.
:func:`plan_to_pose` plans to them in that order within one time budget, and answers
with the first path found, as :func:`~armature.collision.plan_path` does.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._checks import as_pose
from armature._errors import ArmatureError, InputError
from armature.collision._result import PathResult

if TYPE_CHECKING:
    from armature.collision._scene import Scene

__all__ = ["free_ik", "plan_to_pose"]

_SAME = 1e-6  # [rad | m] solutions closer than this in every joint are one


def free_ik(
    scene: Scene,
    T_goal: ArrayLike,
    q0: ArrayLike | None = None,
    *,
    margin: float = 0.0,
    count: int = 8,
    attempts: int = 32,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Collision-free IK solutions of a tool pose, nearest ``q0`` first.

    Args:
        scene: The robot's scene.
        T_goal: Tool pose (4, 4) in the frame ``robot.fk`` reports (the scene's world).
        q0: The configuration (dof,) to be near [rad | m]; default the middle of the limits
            (0 for a joint without a finite bound, e.g. a continuous one).
        margin: [m] each solution keeps at least this distance from everything checked.
        count: At most this many solutions.
        attempts: Numeric IK starts (``q0``, then random ones inside the limits); unused
            where the robot has a closed form.
        seed: The random starts' seed (the same seed, the same solutions).

    Returns:
        Solutions (K, dof), K <= count, sorted by their largest joint distance from q0;
        K = 0 when none is free (or the pose is out of reach).

    Raises:
        InputError: Not a pose, a bad q0, margin, count or attempts.
    """
    robot = scene.robot
    T = as_pose(T_goal, "T_goal")
    ref = _middle(robot) if q0 is None else scene._q(q0, "q0")
    if ref.ndim != 1:
        raise InputError("q0", f"expected one configuration ({robot.dof},)")
    _positive_int(count, "count")
    _positive_int(attempts, "attempts")
    sols = _closed_form(robot, T, ref)
    if sols is None:
        sols = _numeric(robot, T, ref, int(attempts), seed)
    if len(sols) == 0:
        return np.zeros((0, robot.dof))
    sols = sols[~scene.in_collision(np.ascontiguousarray(sols), margin=margin)]
    order = np.argsort(np.abs(sols - ref).max(axis=1), kind="stable")
    return np.ascontiguousarray(sols[order][: int(count)])


def _positive_int(v: Any, name: str) -> None:
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
        raise InputError(name, f"expected a positive integer, got {v!r}")


def _middle(robot: Any) -> NDArray[np.float64]:
    # the limits' middle is inf - inf = nan for a continuous joint: 0 there, clipped into
    # a half-open range
    lo, hi = robot.lower, robot.upper
    finite = np.isfinite(lo) & np.isfinite(hi)
    mid = 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0))
    return np.where(finite, mid, np.clip(0.0, lo, hi))


def _closed_form(robot: Any, T: NDArray[np.float64], ref: NDArray[np.float64]) -> Any:
    """Every closed-form solution in the limits (K, dof), or None without a closed form.

    A redundant arm's closed form holds one joint at a value (``ik_all(locked=)``): a
    slice of its solutions that need not hold the nearest, so those go to the numeric
    solver, whose first start is ``ref`` itself.
    """
    if robot.dof > 6:
        return None
    try:
        sols = robot.ik_all(T, q0=ref)
    except ArmatureError:  # no closed form for this robot (or not without a locked joint)
        return None
    return np.array(sols.q, dtype=np.float64).reshape(-1, robot.dof)


def _numeric(
    robot: Any, T: NDArray[np.float64], ref: NDArray[np.float64], attempts: int, seed: int
) -> NDArray[np.float64]:
    starts = np.vstack([ref, robot.random_q(attempts - 1, seed=seed).reshape(-1, robot.dof)])
    found: list[NDArray[np.float64]] = []
    for q in starts:
        r = robot.ik(T, q0=q, max_restarts=0, seed=seed)
        if r.success and all(np.abs(r.q - f).max() > _SAME for f in found):
            found.append(np.array(r.q, dtype=np.float64))
    return np.array(found).reshape(-1, robot.dof)


def plan_to_pose(
    scene: Scene,
    q_start: ArrayLike,
    T_goal: ArrayLike,
    *,
    timeout: float = 1.0,
    seed: int = 0,
    margin: float = 0.0,
    goals: int = 8,
    **kw: Any,
) -> PathResult:
    """A collision-free joint path from ``q_start`` to some IK solution of a tool pose.

    The free IK solutions nearest ``q_start`` (:func:`free_ik`, up to ``goals``) are
    planned to in turn by :func:`~armature.collision.plan_path`, each with what is left of
    ``timeout``; the first path found is the answer (its last row the goal reached).

    Args:
        scene: The robot's scene.
        q_start: Start (dof,) [rad | m].
        T_goal: Tool pose (4, 4), as ``robot.fk`` reports it.
        timeout: [s] for the IK and all the plans together (loading the kernels aside).
        seed: The planner's and the numeric IK's seed.
        margin: [m] clearance of the goals and the path.
        goals: IK solutions tried at most.
        **kw: Passed to :func:`~armature.collision.plan_path` (resolution, shortcut, ...).

    Returns:
        A :class:`PathResult`; ``success`` False with ``reason`` when no solution is free
        (``"no collision-free IK solution"``) or no plan succeeded in time (the last
        planner's reason).
    """
    from armature.collision._planning import plan_path

    try:
        budget = float(timeout)
    except (TypeError, ValueError):
        budget = float("nan")
    if not budget > 0:
        raise InputError("timeout", f"expected a positive time [s], got {timeout!r}")
    _positive_int(goals, "goals")
    qs = scene._q(q_start, "q_start")
    T = as_pose(T_goal, "T_goal")
    # set-up, as plan_path's compile is: the first IK of a process loads its kernels
    # (seconds), which the budget must not lose
    scene.robot.ik(T, q0=qs, max_restarts=0)
    t0 = time.perf_counter()
    targets = free_ik(scene, T, qs, margin=margin, count=goals, seed=seed)
    empty = np.zeros((0, scene.robot.dof))
    if len(targets) == 0:
        return PathResult(False, empty, "no collision-free IK solution", time.perf_counter() - t0)
    res: PathResult | None = None
    for q_goal in targets:
        left = budget - (time.perf_counter() - t0)
        if left <= 0:
            break
        res = plan_path(scene, qs, q_goal, timeout=left, seed=seed, margin=margin, **kw)
        if res.success or res.reason.startswith("start"):
            break
    if res is None:
        return PathResult(False, empty, "timeout", time.perf_counter() - t0)
    return dataclasses.replace(res, time=time.perf_counter() - t0)
