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
    /puma/__scene__/table_0    a collision scene's obstacle (Viewer.show_scene), in the
                               frame robot.fk reports poses in, as the scene checks it

Links and obstacles in contact are drawn in :data:`CONTACT_RGB` (:meth:`RobotScene.highlight`,
:meth:`ObstacleNodes.highlight`): only the meshes whose state changed are sent.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature.spatial import rotation_to_quat

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = [
    "CONTACT_RGB",
    "GHOST_RGBA",
    "OBSTACLE_RGB",
    "ObstacleNodes",
    "RobotScene",
    "pose_args",
    "robot_reach",
]

#: Colour and opacity of a ghost robot (another IK solution): a faint cold tint, far from
#: the chosen robot's own solid colours, so seven overlapping ghosts still read as ghosts.
GHOST_RGBA = (0.45, 0.62, 0.95, 0.10)
_JOINT_AXIS_RGB = (0.95, 0.25, 0.60)
#: Colour of a link or an obstacle in contact (0-255).
CONTACT_RGB = (230, 30, 30)
#: Colour of a collision scene's obstacles (0-255): a cool grey, apart from the robot's.
OBSTACLE_RGB = (140, 155, 175)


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
        self._by_link: dict[str, list[Any]] = {}  # link -> its mesh handles (both kinds)
        self._colour: dict[int, Any] = {}  # id(handle) -> its own colour
        self.highlighted: frozenset[str] = frozenset()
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
            h = self.server.scene.add_mesh_simple(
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
            handles.append(h)
            self._by_link.setdefault(part.link, []).append(h)
            self._colour[id(h)] = h.color
            if part.link in self.highlighted:
                h.color = CONTACT_RGB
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

    def highlight(self, links: Iterable[str]) -> None:
        """Draw ``links`` in :data:`CONTACT_RGB`, the others in their own colours.

        Visual and collision meshes alike; only the links whose state changes are sent.
        """
        new = frozenset(links)
        if new == self.highlighted:
            return
        old, self.highlighted = self.highlighted, new
        with self.server.atomic():
            for link in old ^ new:
                for h in self._by_link.get(link, ()):
                    h.color = CONTACT_RGB if link in new else self._colour[id(h)]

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


class ObstacleNodes:
    """The obstacles of a collision scene, drawn under a robot's root node.

    One mesh per shape (boxes, spheres, cylinders, capsules, meshes: a non-convex mesh as
    its triangles, a convex one as its hull), one point cloud per point-cloud object, all
    placed once: a scene's objects do not move with q. An object the robot holds
    (``Scene.attach``) is drawn under its link's node instead, and moves with it.

    Args:
        server: The viser server.
        scene: The :class:`armature.collision.Scene`.
        root: The robot's root node name, e.g. ``"/panda"``.
    """

    def __init__(self, server: Any, scene: Any, root: str) -> None:
        self.server = server
        self.root = f"{root}/__scene__"
        self.handles: dict[str, list[Any]] = {}
        self._colour: dict[int, Any] = {}
        self.highlighted: frozenset[str] = frozenset()
        # one state of the scene (another thread may edit it meanwhile); drawn unlocked
        with scene._lock:
            parts = [(name, scene.shapes(name), self.root) for name in scene.objects]
            parts += [  # a held object's shapes are in its link's frame
                (name, scene.shapes(name), f"{root}/{link}/__held__")
                for name, link in scene.held.items()
            ]
        with server.atomic():
            for name, shapes, parent in parts:
                self.handles[name] = self._add(name, shapes, parent)

    def _add(self, name: str, shapes: Sequence[Any], parent: str) -> list[Any]:
        from armature.collision._kernels._gjk import POINT

        safe = parent + "/" + "".join(c if c.isalnum() or c in "_.-" else "_" for c in name)
        if len(shapes) > 1 and all(sh.kind == POINT for sh in shapes):
            pts = np.array([sh.T[:3, 3] for sh in shapes], dtype=np.float32)
            h = self.server.scene.add_point_cloud(
                safe, points=pts, colors=OBSTACLE_RGB,
                point_size=2.0 * float(shapes[0].radius), point_shape="circle",
            )  # fmt: skip
            self._colour[id(h)] = OBSTACLE_RGB
            return [h]
        out = []
        for k, sh in enumerate(shapes):
            v, f = shape_mesh(sh)
            h = self.server.scene.add_mesh_simple(
                f"{safe}_{k}", vertices=v, faces=f, color=OBSTACLE_RGB,
                side="double", cast_shadow=False, receive_shadow=False,
            )  # fmt: skip
            self._colour[id(h)] = h.color
            out.append(h)
        return out

    def highlight(self, names: Iterable[str]) -> None:
        """Draw the objects ``names`` in :data:`CONTACT_RGB` (others in their colour)."""
        new = frozenset(n for n in names if n in self.handles)
        if new == self.highlighted:
            return
        old, self.highlighted = self.highlighted, new
        with self.server.atomic():
            for name in old ^ new:
                for h in self.handles[name]:
                    rgb = CONTACT_RGB if name in new else self._colour[id(h)]
                    if hasattr(h, "point_size"):  # a point cloud: one colour per point
                        h.colors = np.tile(np.array(rgb, dtype=np.uint8), (len(h.points), 1))
                    else:
                        h.color = rgb

    def remove(self) -> None:
        """Remove the obstacles' nodes."""
        with self.server.atomic():
            for hs in self.handles.values():
                for h in hs:
                    h.remove()
        self.handles.clear()


def shape_mesh(shape: Any) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """A triangle mesh of one collision :class:`~armature.collision.Shape`, world frame.

    Returns:
        ``(vertices (V, 3), faces (F, 3))``: the shape at its pose ``shape.T``. A swept
        radius on a box, cylinder or hull is drawn as the core grown by it (no rounding).
    """
    from armature.collision._kernels._gjk import BOX, CYLINDER, POINT, SEGMENT

    tm = _trimesh()
    p0, p1, p2 = shape.params
    r = float(shape.radius)
    if shape.kind == POINT:
        m = tm.creation.icosphere(subdivisions=2, radius=r)
    elif shape.kind == SEGMENT:
        m = tm.creation.capsule(height=2 * p0, radius=r, count=[24, 12])
    elif shape.kind == BOX:
        m = tm.creation.box(extents=2 * (np.array([p0, p1, p2]) + r))
    elif shape.kind == CYLINDER:
        m = tm.creation.cylinder(radius=p0 + r, height=2 * (p1 + r), sections=32)
    elif shape.mesh is not None:
        m = tm.Trimesh(vertices=shape.mesh[0], faces=shape.mesh[1], process=False)
    else:
        m = tm.convex.convex_hull(np.asarray(shape.hull, dtype=np.float64))
    v = np.asarray(m.vertices, dtype=np.float64) @ shape.T[:3, :3].T + shape.T[:3, 3]
    return v.astype(np.float32), np.asarray(m.faces, dtype=np.uint32)


def _trimesh() -> Any:
    from armature._extras import require

    return require("trimesh", "viz", "drawing collision scenes")
