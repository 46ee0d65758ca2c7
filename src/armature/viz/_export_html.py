"""The HTML writer behind :func:`armature.viz._export.export_html`: viser's embed format.

viser 1.1 serializes a scene (``ViserServer.get_scene_serializer()``) and inlines it, with
its single-file three.js client, into one HTML document (``StateSerializer.as_html``): the
page needs no server and no network. The serializer records every scene message sent
after it was made, with ``insert_sleep`` marking time, so a trajectory becomes a playback:
one pose update of every link per frame.

A throwaway server on a free 127.0.0.1 port builds the scene; nothing connects to it.
"""

from __future__ import annotations

import contextlib
import io
import socket
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._extras import require
from armature.viz._export import grid_step
from armature.viz._geometry import link_poses, robot_parts

if TYPE_CHECKING:
    from armature.model._robot import Robot
    from armature.viz._export import Motion

__all__ = ["MAX_FRAMES", "write_html"]

#: Most playback frames written for a trajectory (the rate drops to fit).
MAX_FRAMES = 600
_PATH_RGB = (217, 31, 115)


def _viser() -> Any:
    return require("viser", "viz", "writing an HTML page")


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _node(link: str) -> str:
    """A scene-tree name for a link ('/' separates tree levels in viser)."""
    return "/robot/" + link.replace("/", "_")


def _wxyz(R: NDArray[np.float64]) -> NDArray[np.float64]:
    from viser import transforms as tf

    return np.asarray(tf.SO3.from_matrix(R).wxyz, dtype=np.float64)


def write_html(
    robot: Robot,
    q: NDArray[np.float64],
    path: Path,
    kind: str,
    traj: Motion | None,
    frames: bool,
    package_roots: tuple[Any, ...],
    fps: float,
) -> None:
    """Build the scene, serialize it, write the page; arguments checked by the caller."""
    viser = _viser()
    parts = robot_parts(robot, kind, package_roots=package_roots)
    links = sorted({p.link for p in parts} | (set(robot.links) if frames else set()))
    poses = link_poses(robot, q, links=links)
    # viser prints a banner with rich whatever ``verbose`` says; it is noise for an export
    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host="127.0.0.1", port=_free_port(), verbose=False)
    try:
        html = _scene_html(server, robot, parts, poses, traj, frames, fps)
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
    path.write_text(html, encoding="utf-8")


def _scene_html(
    server: Any,
    robot: Robot,
    parts: list[Any],
    poses: dict[str, NDArray[np.float64]],
    traj: Motion | None,
    frames: bool,
    fps: float,
) -> str:
    scene = server.scene
    scene.set_up_direction("+z")
    pts = [p.world_vertices(poses[p.link]) for p in parts] or [np.zeros((1, 3))]
    cloud = np.concatenate(pts)
    path_xyz = None
    if traj is not None:
        from armature.viz._export import tool_path

        path_xyz = tool_path(robot, traj)
        cloud = np.concatenate([cloud, path_xyz])
    lo, hi = cloud.min(axis=0), cloud.max(axis=0)
    span = float(np.max(hi - lo)) or 1.0
    centre = 0.5 * (lo + hi)

    handles: dict[str, Any] = {}
    for link, T in poses.items():
        handles[link] = scene.add_frame(
            _node(link),
            show_axes=frames,
            axes_length=0.08 * span,
            axes_radius=0.004 * span,
            wxyz=_wxyz(T[:3, :3]),
            position=T[:3, 3],
        )
    for i, p in enumerate(parts):
        rgb = tuple(int(round(255 * c)) for c in p.rgba[:3])
        scene.add_mesh_simple(
            f"{_node(p.link)}/part{i}",
            p.vertices,
            p.faces,
            color=rgb,
            opacity=None if p.rgba[3] >= 1.0 else float(p.rgba[3]),
            side="double",
        )
    floor = min(float(lo[2]), 0.0)
    cell = grid_step(span / 8.0)
    scene.add_grid(
        "/floor",
        width=2.0 * span,
        height=2.0 * span,
        cell_size=cell,
        section_size=5.0 * cell,
        position=(float(centre[0]), float(centre[1]), floor),
    )
    if path_xyz is not None and len(path_xyz) > 1:
        seg = np.stack([path_xyz[:-1], path_xyz[1:]], axis=1).astype(np.float32)
        scene.add_line_segments("/tool_path", seg, _PATH_RGB, thickness=0.006 * span)

    cam = server.initial_camera
    cam.look_at = tuple(float(c) for c in centre)
    # the same view as render_png's default (elevation 20 deg, azimuth -60 deg)
    e, a = np.radians(20.0), np.radians(-60.0)
    eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    cam.fov = float(np.radians(45.0))
    cam.position = tuple(float(c) for c in centre + 1.7 * span * eye)

    serializer = server.get_scene_serializer()
    if traj is not None:
        _record_motion(serializer, robot, traj, handles, fps)
    return str(serializer.as_html())


def _record_motion(
    serializer: Any, robot: Robot, traj: Motion, handles: dict[str, Any], fps: float
) -> None:
    """Append one pose update of every link per frame, ``1/fps`` s of playback apart."""
    n = max(2, min(MAX_FRAMES, int(np.ceil(traj.duration * fps)) + 1))
    ts = np.linspace(0.0, traj.duration, n)
    Q = traj.position(ts)
    dt = traj.duration / (n - 1) if n > 1 else 0.0
    names = list(handles)
    # The start poses equal the snapshot's, and a handle sends nothing for an unchanged
    # value, so the recording would not hold them and a looping playback would start
    # from the end pose. Each is sent at t = 0 through a same-time detour: the opposite
    # quaternion (the same rotation) and a shifted position put back at once.
    for h in handles.values():
        wxyz, position = np.array(h.wxyz), np.array(h.position)
        h.wxyz, h.position = -wxyz, position + 1.0
        h.wxyz, h.position = wxyz, position
    for k in range(n):
        poses = link_poses(robot, Q[k], links=names)
        for link, h in handles.items():
            T = poses[link]
            h.wxyz = _wxyz(T[:3, :3])
            h.position = T[:3, 3]
        if k + 1 < n:
            serializer.insert_sleep(dt)
