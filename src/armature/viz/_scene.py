"""One robot in a viser scene: a frame node per link, its parts as children.

Updating the robot's configuration sets one pose per link node (the parts move with it),
all in one ``server.atomic()`` batch, so a browser never draws half an update.

Node layout, for a robot shown under the root ``/puma``::

    /puma                      T_world_base (the manipulator's base in the world)
    /puma/link3                T_base_link3 from FK
    /puma/link3/visual_0       mesh in the link frame (from _geometry.robot_parts)
    /puma/link3/collision_0    collision mesh (hidden until the toggle)
    /puma/link3/axes           link frame axes (toggle)
    /puma/link3/joint_axis     the axis of the joint that moves link3 (toggle)
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature.spatial import rotation_to_quat

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["GHOST_RGBA", "RobotScene", "pose_args", "robot_reach"]

#: Colour and opacity of a ghost robot (another IK solution): a faint cold tint, far from
#: the chosen robot's own solid colours, so seven overlapping ghosts still read as ghosts.
GHOST_RGBA = (0.45, 0.62, 0.95, 0.10)
_JOINT_AXIS_RGB = (0.95, 0.25, 0.60)


def pose_args(T: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(wxyz, position)`` of a (4, 4) pose, as viser's nodes take them."""
    return rotation_to_quat(T[:3, :3]), np.array(T[:3, 3], dtype=np.float64)


def robot_reach(robot: Robot) -> float:
    """Sum of the joint offsets [m]: a length scale for axes and markers (at least 0.1 m)."""
    total = sum(float(np.linalg.norm(j.origin[:3, 3])) for j in robot.description.joints)
    return max(total, 0.1)


class RobotScene:
    """The scene nodes of one robot (or one ghost of it) under a root node.

    Args:
        server: The viser server.
        robot: The robot.
        root: Root node name, e.g. ``"/puma"``.
        T_world_base: Pose of the root in the world, shape (4, 4) [m].
        q: Initial joint positions [rad | m], shape (dof,).
        package_roots: Folders for ``package://`` mesh URIs.
        ghost: Draw a translucent single-colour copy without frames (an IK solution).
    """

    def __init__(
        self,
        server: Any,
        robot: Robot,
        root: str,
        T_world_base: NDArray[np.float64],
        q: NDArray[np.float64],
        *,
        package_roots: Sequence[str] = (),
        ghost: bool = False,
    ) -> None:
        from armature.viz._geometry import robot_parts

        self.server = server
        self.robot = robot
        self.root = root
        self.ghost = ghost
        self.package_roots = tuple(package_roots)
        self.links: tuple[str, ...] = tuple(robot.links)
        wxyz, pos = pose_args(T_world_base)
        self.root_node = server.scene.add_frame(root, show_axes=False, wxyz=wxyz, position=pos)
        self.nodes: dict[str, Any] = {}
        poses = self._poses(q)
        for link in self.links:
            wxyz, pos = pose_args(poses[link])
            self.nodes[link] = server.scene.add_frame(
                f"{root}/{link}", show_axes=False, wxyz=wxyz, position=pos
            )
        self.visual = self._add_parts(robot_parts(robot, "visual", package_roots=package_roots),
                                      "visual")  # fmt: skip
        self.collision: list[Any] | None = None
        self.axes: list[Any] | None = None
        self.joint_axes: list[Any] | None = None

    # ------------------------------------------------------------------ building
    def _poses(self, q: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        from armature.viz._geometry import link_poses

        return link_poses(self.robot, q, links=self.links)

    def _add_parts(self, parts: list[Any], kind: str, visible: bool = True) -> list[Any]:
        handles = []
        counts: dict[str, int] = {}
        for part in parts:
            if part.link not in self.nodes:  # a link beyond the chain's tip: not moved by q
                continue
            k = counts.get(part.link, 0)
            counts[part.link] = k + 1
            rgba = GHOST_RGBA if self.ghost else part.rgba
            handles.append(
                self.server.scene.add_mesh_simple(
                    f"{self.root}/{part.link}/{kind}_{k}",
                    vertices=part.vertices,
                    faces=part.faces,
                    color=tuple(float(c) for c in rgba[:3]),
                    opacity=None if rgba[3] >= 1.0 else float(rgba[3]),
                    # a ghost shows its front faces only (its inner faces would double
                    # its density) and is flat-lit in two tones: no highlights, no depth
                    # cues to compete with the chosen robot's shading
                    side="front" if self.ghost or rgba[3] >= 1.0 else "double",
                    material="toon3" if self.ghost else "standard",
                    # no light casts shadows in the viewer (see Viewer._light): a shadow
                    # pass would render the scene again per cascade, every frame
                    cast_shadow=False,
                    receive_shadow=False,
                    visible=visible,
                )
            )
        return handles

    def _add_axes(self) -> list[Any]:
        length = float(np.clip(0.12 * robot_reach(self.robot), 0.04, 0.3))
        return [
            self.server.scene.add_frame(
                f"{self.root}/{link}/axes", axes_length=length, axes_radius=0.06 * length
            )
            for link in self.links
        ]

    def _add_joint_axes(self) -> list[Any]:
        half = float(np.clip(0.06 * robot_reach(self.robot), 0.03, 0.2))
        handles = []
        for j in self.robot.description.joints:
            if j.child not in self.nodes or j.type in ("fixed", "floating", "planar"):
                continue
            axis = np.asarray(j.axis, dtype=np.float64)
            n = float(np.linalg.norm(axis))
            if n < 1e-12:
                continue
            # a URDF joint axis is expressed in the joint frame, which is the child's frame
            a = axis / n * half
            pts = np.array([[-a, a]], dtype=np.float32)
            handles.append(
                self.server.scene.add_line_segments(
                    f"{self.root}/{j.child}/joint_axis",
                    points=pts,
                    colors=_JOINT_AXIS_RGB,
                    thickness=0.008 * robot_reach(self.robot) + 0.002,
                )
            )
        return handles

    # ------------------------------------------------------------------ toggles
    def show_collision(self, on: bool) -> None:
        """Show or hide the collision geometry (read on first use)."""
        if self.collision is None:
            if not on:
                return
            from armature.viz._geometry import robot_parts

            with warnings.catch_warnings():
                # the visuals' warnings already named the files; collision parts that
                # fall back to the stick model say nothing new
                warnings.simplefilter("default")
                parts = robot_parts(self.robot, "collision", package_roots=self.package_roots)
            self.collision = self._add_parts(parts, "collision")
        for h in self.collision:
            h.visible = on
        for h in self.visual:
            # collision geometry is drawn over the visuals, which fade to let it show
            h.opacity = 0.35 if on else None

    def show_frames(self, on: bool) -> None:
        """Show or hide every link's frame axes."""
        if self.axes is None:
            if not on:
                return
            self.axes = self._add_axes()
        for h in self.axes:
            h.visible = on

    def show_joint_axes(self, on: bool) -> None:
        """Show or hide each movable joint's axis as a line through its frame."""
        if self.joint_axes is None:
            if not on:
                return
            self.joint_axes = self._add_joint_axes()
        for h in self.joint_axes:
            h.visible = on

    def set_visible(self, on: bool) -> None:
        """Show or hide the whole robot (its root node)."""
        self.root_node.visible = on

    # ------------------------------------------------------------------ motion
    def set_q(self, q: ArrayLike) -> None:
        """Move every link node to its FK pose for q [rad | m], shape (dof,)."""
        poses = self._poses(np.asarray(q, dtype=np.float64))
        with self.server.atomic():
            for link, node in self.nodes.items():
                wxyz, pos = pose_args(poses[link])
                node.wxyz = wxyz
                node.position = pos

    def set_base(self, T_world_base: NDArray[np.float64]) -> None:
        """Place the root node (the robot's base) in the world, shape (4, 4) [m]."""
        wxyz, pos = pose_args(T_world_base)
        self.root_node.wxyz = wxyz
        self.root_node.position = pos

    def remove(self) -> None:
        """Remove the robot's nodes from the scene."""
        self.root_node.remove()
