"""An arm's collision checks in the loop: before a segment starts, and every cycle.

An arm attached with a scene (``attach(..., scene=)`` or ``arm.scene = scene``; the
scene's world frame is the robot's base frame) is checked

* before a joint or Cartesian segment starts, along its planned path: the joint line, the
  planned profile sampled at the control period when it does not start at rest, or the
  Cartesian pre-check's own IK samples; joint steps of at most :data:`RESOLUTION` between
  checked configurations, within the arm's ``clearance``. A hit is a
  :class:`~armature.CollisionError` naming the pair and the path fraction, and the
  segment does not start (nothing moves);
* every cycle, on the command the safety gate accepted, within ``clearance``: a breach
  refuses the command and the arm brakes from the last accepted one, as for a refused
  limit (the brake itself is not checked: a stop must not be stopped).

Arms of one controller see each other: each arm's links (from its own scene) are
obstacles of the others at their last accepted command, placed by the bases given to
``attach``. An arm without a scene is neither checked nor seen.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import ruckig
from numpy.typing import NDArray

from armature._errors import CollisionError, InputError
from armature.trajectory._ruckig_safe import calculate_safe

if TYPE_CHECKING:
    from armature.collision import Scene
    from armature.control._arm import Arm
    from armature.model import Robot

__all__ = ["RESOLUTION", "ArmCollision", "check_scene"]

FloatArray = NDArray[np.float64]
RESOLUTION = 0.01  # [rad | m] largest joint step between configurations a pre-check checks
PLAN_PAD = 0.01  # [m] an avoid=True plan keeps this beyond the clearance (between samples)
_MAX_PATH_SAMPLES = 20000  # a profile sampled at the period, at most (longer: coarser)


def check_scene(robot: Robot, scene: Any, clearance: Any) -> tuple[Scene | None, float]:
    """Validate ``attach(..., scene=, clearance=)`` in the user's process.

    Raises:
        InputError: Not a Scene of this robot (joint names, base frame), or a clearance
            that is not a finite distance >= 0.
    """
    try:
        c = float(clearance)
    except (TypeError, ValueError):
        raise InputError("clearance", f"expected a distance [m], got {clearance!r}") from None
    if not (math.isfinite(c) and c >= 0):
        raise InputError("clearance", f"expected a finite distance >= 0 [m], got {clearance!r}")
    if scene is None:
        return None, c
    from armature.collision import Scene

    if not isinstance(scene, Scene):
        raise InputError("scene", f"expected an armature Scene, got {type(scene).__name__}")
    sr = scene.robot
    if tuple(sr.joint_names) != tuple(robot.joint_names):
        raise InputError(
            "scene",
            f"the scene is of robot {sr.name!r} (joints {list(sr.joint_names)}), not of "
            f"{robot.name!r} (joints {list(robot.joint_names)})",
        )
    q = np.clip(np.zeros(robot.dof), robot.lower, robot.upper)
    if np.abs(sr.fk(q) - robot.fk(q)).max() > 1e-9:
        raise InputError("scene", "the scene's robot has another base or tip than the arm's")
    warm_checks(scene, q)
    return scene, c


def warm_checks(scene: Scene, q: FloatArray) -> None:
    """Compile (or load from numba's cache) the checks the loop runs: here, without a timeout.

    As :func:`~armature.control._arm.warm_kernels` does for the kinematics: the first
    compile happens in the user's process, the loop's process then loads the cached code.
    """
    from armature.collision._others import CellChecker

    ck = CellChecker(scene, [("warm", scene, np.eye(4))])
    ck.set_other(0, q)
    qq = np.ascontiguousarray(q, np.float64)
    ck.first_hit(qq, 0.0)
    ck.path_hit(qq[None], RESOLUTION, 0.0)


class ArmCollision:
    """One arm's checks: its scene, the other arms' links, its clearance.

    Two checkers over the same geometry: one for the cycle, one for pre-checks (which run
    in the planner thread under the real clock).
    """

    def __init__(self, arm: Arm, scene: Scene, clearance: float, others: list[Arm]) -> None:
        from armature.collision._others import CellChecker

        self.arm = arm
        self.scene = scene
        self.clearance = clearance
        self.others = [o for o in others if o.collision_scene is not None]
        Zinv = np.linalg.inv(arm.Z)
        spec: list[tuple[str, Scene, FloatArray]] = []
        for o in self.others:
            assert o.collision_scene is not None
            spec.append((o.name, o.collision_scene, Zinv @ o.Z))
        self.cycle = CellChecker(scene, spec)
        self.prep = CellChecker(scene, spec)
        self._pose_others(self.cycle, [o.q for o in self.others])
        # load the compiled checks now (attach, a scene change), not in a cycle
        q = np.ascontiguousarray(arm.q, np.float64)
        self.cycle.first_hit(q, clearance)
        self._pose_others(self.prep, self.others_now())
        self.prep.path_hit(q[None], RESOLUTION, clearance)

    @staticmethod
    def _pose_others(checker: Any, qs: list[FloatArray]) -> None:
        for k, q in enumerate(qs):
            checker.set_other(k, q)

    def others_now(self) -> list[FloatArray]:
        """The other arms' last accepted commands (copies: a pre-check may run off-cycle)."""
        return [o.q.copy() for o in self.others]

    # ---------------------------------------------------------------- every cycle
    def breach(self, q: FloatArray) -> CollisionError | None:
        """The error when the command ``q`` comes within the clearance, else ``None``."""
        ck = self.cycle
        for k, o in enumerate(self.others):
            ck.set_other(k, o.q)
        pair = ck.first_hit(q, self.clearance)
        if pair is None:
            return None
        what = "in contact" if self.clearance == 0 else f"within the clearance {self.clearance:g} m"
        return CollisionError(
            f"{self.arm.name}: the commanded configuration is {what}; stopped under control",
            a=pair[0],
            b=pair[1],
            q=q.copy(),
        )

    # ---------------------------------------------------------------- before a segment
    def check_path(self, Q: FloatArray, what: str, others: list[FloatArray] | None = None) -> None:
        """Raise :class:`CollisionError` when the joint path Q (M, dof) comes too close.

        Raises:
            CollisionError: The pair, the path fraction and the configuration.
        """
        ck = self.prep
        self._pose_others(ck, self.others_now() if others is None else others)
        hit = ck.path_hit(Q, RESOLUTION, self.clearance)
        if hit is None:
            return
        near = "collide" if self.clearance == 0 else f"come within {self.clearance:g} m"
        raise CollisionError(
            f"{self.arm.name}: the motion {what} would {near}; not started",
            a=hit.a,
            b=hit.b,
            fraction=hit.fraction,
            q=hit.q,
        )

    def planning_scene(self, others: list[FloatArray]) -> Scene:
        """The scene with the other arms' links as fixed objects where they are now."""
        ck = self.prep
        self._pose_others(ck, others)
        return ck.planning_scene()


def sampled_profile(inp: Any, n: int, period: float, names: Any) -> FloatArray:
    """The positions of a Ruckig input's offline trajectory at the control period.

    Returns (K, n): the start, each cycle's sample, the end.
    """
    traj = ruckig.Trajectory(n)
    calculate_safe(ruckig.Ruckig(n), inp, traj, names=names)
    T = float(traj.duration)
    k = max(1, math.ceil(T / period - 1e-9))
    h = T / min(k, _MAX_PATH_SAMPLES)
    k = min(k, _MAX_PATH_SAMPLES)
    rows = [list(inp.current_position)]
    for i in range(1, k + 1):
        rows.append(list(traj.at_time(min(T, i * h))[0]))
    return np.array(rows)
