"""Drag-to-solve IK: a transform gizmo at the tool; moving it solves IK live.

Each drag event solves ``robot.ik(T, q0=current q)``; where the robot has a closed form,
``robot.ik_all(T)`` gives every solution and the ones not chosen are drawn as translucent
ghost robots. A failed solve keeps the last good q and says why in the status line.

A drag sends many events a second and viser delivers them from a thread pool: solves are
serialised, and events that arrive during a solve collapse into the latest target.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import ArmatureError
from armature.spatial import quat_to_rotation
from armature.viz._scene import RobotScene, pose_args, robot_reach

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["IKDrag", "describe"]

#: Ghost robots drawn at most (a 6R closed form has up to 8 solutions; one is the robot).
MAX_GHOSTS = 7
# two solutions closer than this [rad | m, max-norm] are the same configuration
_SAME_Q = 1e-6


def describe(result: Any, manipulability: float) -> str:
    """The status line for an IK result: status, residuals, configuration, manipulability."""
    pe = float(result.position_error)
    re = float(result.rotation_error)
    conf = getattr(result, "config", None)
    label = "" if not conf else f" · config **{' / '.join(conf)}**"
    return (
        f"IK **{result.status.value}** ({result.solver}){label}  \n"
        f"residual {pe * 1e3:.3g} mm, {np.degrees(re):.3g}°  \n"
        f"manipulability {manipulability:.4g}"
    )


class IKDrag:
    """The draggable target of one robot and its ghost solutions.

    Args:
        server: The viser server.
        scene: The robot's scene (the gizmo goes under its root, in the base frame).
        current_q: Returns the robot's current q, shape (dof,).
        apply_q: Called with a solved q to move the robot (sliders included).
        set_status: Writes the status line (Markdown).
    """

    def __init__(
        self,
        server: Any,
        scene: RobotScene,
        current_q: Callable[[], NDArray[np.float64]],
        apply_q: Callable[[NDArray[np.float64]], None],
        set_status: Callable[[str], None],
    ) -> None:
        self.server = server
        self.scene = scene
        self.robot: Robot = scene.robot
        self._current_q = current_q
        self._apply_q = apply_q
        self._set_status = set_status
        self._lock = threading.Lock()
        self._pending: NDArray[np.float64] | None = None
        self._pending_lock = threading.Lock()
        self._closed_form: bool | None = None  # unknown until the first solve
        self.ghosts: list[RobotScene] = []
        self._ghosts_shown = 0
        #: The configurations drawn as ghosts now, each shape (dof,).
        self.ghost_qs: list[NDArray[np.float64]] = []
        self.last: Any = None  # the last IKResult
        self.solutions: Any = None  # the last IKSolutions (closed form only)
        T = self.robot.fk(current_q())
        wxyz, pos = pose_args(T)
        #: Size of the gizmo [m].
        self.scale = float(np.clip(0.25 * robot_reach(self.robot), 0.1, 0.4))
        self.handle = server.scene.add_transform_controls(
            f"{scene.root}/ik_target", scale=self.scale, wxyz=wxyz, position=pos
        )
        self.handle.on_update(self._dragged)

    # ------------------------------------------------------------------ the gizmo
    def place_at(self, q: NDArray[np.float64]) -> None:
        """Put the gizmo at the tool pose FK(q) (after a slider, playback or follow)."""
        wxyz, pos = pose_args(self.robot.fk(q))
        self.handle.wxyz = wxyz
        self.handle.position = pos

    def target(self) -> NDArray[np.float64]:
        """The gizmo's pose in the robot's base frame, shape (4, 4)."""
        T = np.eye(4)
        T[:3, :3] = quat_to_rotation(np.asarray(self.handle.wxyz, dtype=np.float64))
        T[:3, 3] = np.asarray(self.handle.position, dtype=np.float64)
        return T

    def _dragged(self, _event: Any) -> None:
        self.solve(self.target())

    # ------------------------------------------------------------------ solving
    def solve(self, T_target: NDArray[np.float64]) -> Any:
        """Solve IK for a target (base frame, (4, 4)) and show the result.

        Returns:
            The IKResult of this target, or ``None`` when the target was handed to a
            solve already running (it solves the latest target next).
        """
        with self._pending_lock:
            self._pending = T_target
        if not self._lock.acquire(blocking=False):
            return None
        try:
            result = None
            while True:
                with self._pending_lock:
                    T, self._pending = self._pending, None
                if T is None:
                    return result
                result = self._solve_one(T)
        finally:
            self._lock.release()

    def _solve_one(self, T: NDArray[np.float64]) -> Any:
        robot = self.robot
        q0 = self._current_q()
        try:
            res = robot.ik(T, q0=q0)
        except ArmatureError as exc:
            self._set_status(f"IK **error**: {exc}  \nkept the last configuration")
            return None
        self.last = res
        solutions = self._all_solutions(T) if res.success else None
        self.solutions = solutions
        if res.success:
            self._apply_q(np.asarray(res.q, dtype=np.float64))
            q_show = np.asarray(res.q, dtype=np.float64)
        else:
            q_show = q0
        self._show_ghosts(solutions, q_show)
        w = float(robot.manipulability(q_show))
        text = describe(res, w)
        if not res.success:
            text += f"  \n{res.reason}: kept the last good configuration"
        if solutions is not None and len(solutions.q) > 1:
            labels = [" / ".join(c) for c in solutions.config]
            text += f"  \n{len(labels)} closed-form solutions: " + ", ".join(labels)
        self._set_status(text)
        return res

    def _all_solutions(self, T: NDArray[np.float64]) -> Any:
        if self._closed_form is False:
            return None
        try:
            sols = self.robot.ik_all(T)
        except ArmatureError:
            # no closed form for this robot: the numeric solver alone, no ghosts
            self._closed_form = False
            return None
        self._closed_form = True
        return sols

    def _show_ghosts(self, solutions: Any, q_chosen: NDArray[np.float64]) -> None:
        others: list[NDArray[np.float64]] = []
        if solutions is not None:
            for q in np.asarray(solutions.q, dtype=np.float64):
                if np.max(np.abs(q - q_chosen)) > _SAME_Q and len(others) < MAX_GHOSTS:
                    others.append(q)
        while len(self.ghosts) < len(others):
            k = len(self.ghosts)
            self.ghosts.append(
                RobotScene(
                    self.server,
                    self.robot,
                    f"{self.scene.root}/ghost_{k}",
                    np.eye(4),
                    others[k],
                    package_roots=self.scene.package_roots,
                    ghost=True,
                )
            )
        for k, g in enumerate(self.ghosts):
            if k < len(others):
                g.set_q(others[k])
                g.set_visible(True)
            elif k < self._ghosts_shown:
                g.set_visible(False)
        self._ghosts_shown = len(others)
        self.ghost_qs = others

    def hide_ghosts(self) -> None:
        """Hide every ghost (the robot was moved another way)."""
        for g in self.ghosts[: self._ghosts_shown]:
            g.set_visible(False)
        self._ghosts_shown = 0
        self.ghost_qs = []
