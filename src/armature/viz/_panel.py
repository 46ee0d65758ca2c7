"""The viewer's side panel: one slider per joint, display toggles, an IK status line.

Sliders written by the viewer itself (``show``, playback, following, an IK drag) must not
loop back as user input; :meth:`JointPanel.set_q` raises a flag while it writes, and the
slider callbacks ignore writes made under it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["JointPanel", "Toggles", "slider_range"]

# a revolute joint without limits (continuous) gets a full turn either way
_REVOLUTE_SPAN = np.pi
# a prismatic joint without limits: a metre either way is a sensible range for an arm
_PRISMATIC_SPAN = 1.0


def slider_range(robot: Robot) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Slider bounds per joint [rad | m]: the model's limits, infinite ones clamped.

    Returns:
        ``(lower, upper)``, each shape (dof,), finite, lower < upper.
    """
    span = np.where(robot.is_prismatic, _PRISMATIC_SPAN, _REVOLUTE_SPAN)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -span)
    hi = np.where(np.isfinite(robot.upper), robot.upper, span)
    # a joint fixed by equal limits still gets a slider that can be drawn
    hi = np.where(hi > lo, hi, lo + 1e-6)
    return lo.astype(np.float64), hi.astype(np.float64)


class JointPanel:
    """A folder of joint sliders for one robot.

    Args:
        server: The viser server.
        title: Folder title (the robot's name in the viewer).
        robot: The robot.
        q: Initial joint positions [rad | m], shape (dof,).
        on_change: Called with the new q (shape (dof,)) when a slider is moved.
    """

    def __init__(
        self,
        server: Any,
        title: str,
        robot: Robot,
        q: NDArray[np.float64],
        on_change: Callable[[NDArray[np.float64]], None],
    ) -> None:
        self.robot = robot
        self._on_change = on_change
        self._writing = threading.local()
        self.lower, self.upper = slider_range(robot)
        self.folder = server.gui.add_folder(title)
        self.sliders: list[Any] = []
        with self.folder:
            for i, name in enumerate(robot.joint_names):
                lo, hi = float(self.lower[i]), float(self.upper[i])
                step = 1e-4 if robot.is_prismatic[i] else 1e-3
                s = server.gui.add_slider(
                    name,
                    min=lo,
                    max=hi,
                    step=step,
                    initial_value=float(np.clip(q[i], lo, hi)),
                    hint=f"{name} [{'m' if robot.is_prismatic[i] else 'rad'}]",
                )
                s.on_update(self._moved)
                self.sliders.append(s)
            self.status = server.gui.add_markdown("")

    def _moved(self, _event: Any) -> None:
        if getattr(self._writing, "on", False):
            return
        self._on_change(self.q())

    def q(self) -> NDArray[np.float64]:
        """The sliders' joint positions [rad | m], shape (dof,)."""
        return np.array([float(s.value) for s in self.sliders], dtype=np.float64)

    def set_q(self, q: NDArray[np.float64]) -> None:
        """Move the sliders to q (clipped to their range) without calling ``on_change``."""
        self._writing.on = True
        try:
            for s, v, lo, hi in zip(self.sliders, q, self.lower, self.upper, strict=True):
                s.value = float(np.clip(v, lo, hi))
        finally:
            self._writing.on = False

    def set_status(self, text: str) -> None:
        """Replace the status line under the sliders (Markdown)."""
        self.status.content = text


class Toggles:
    """The display toggles shared by every robot: collision, link frames, joint axes.

    Args:
        server: The viser server.
        collision: Initial state of the collision toggle.
        frames: Initial state of the link frames and joint axes toggles.
        on_change: Called as ``on_change(collision, frames, joint_axes)``.
    """

    def __init__(
        self,
        server: Any,
        *,
        collision: bool,
        frames: bool,
        on_change: Callable[[bool, bool, bool], None],
    ) -> None:
        self._on_change = on_change
        with server.gui.add_folder("Display"):
            self.collision = server.gui.add_checkbox("Collision geometry", collision)
            self.frames = server.gui.add_checkbox("Link frames", frames)
            self.joint_axes = server.gui.add_checkbox("Joint axes", frames)
        for box in (self.collision, self.frames, self.joint_axes):
            box.on_update(self._changed)

    def _changed(self, _event: Any) -> None:
        self._on_change(
            bool(self.collision.value), bool(self.frames.value), bool(self.joint_axes.value)
        )
