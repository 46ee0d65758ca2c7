"""The PNG renderer behind :func:`armature.viz._export.render_png`: matplotlib, Agg."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature._extras import require
from armature.viz._export import grid_step
from armature.viz._geometry import link_poses, robot_parts

if TYPE_CHECKING:
    from armature.model._robot import Robot

__all__ = ["render", "shade"]

_BACKGROUND = "white"
_AMBIENT = 0.38
_PATH_RGB = (0.85, 0.12, 0.45)
_DPI = 100
_SUPERSAMPLE = 2


def _matplotlib() -> tuple[Any, Any, Any]:
    Figure = require("matplotlib.figure", "viz", "rendering a PNG").Figure
    FigureCanvasAgg = require("matplotlib.backends.backend_agg", "viz", "rendering a PNG")
    art3d = require("mpl_toolkits.mplot3d.art3d", "viz", "rendering a PNG")
    return Figure, FigureCanvasAgg.FigureCanvasAgg, art3d.Poly3DCollection


def _eye(elev: float, azim: float) -> NDArray[np.float64]:
    """Unit vector from the scene towards matplotlib's camera."""
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def shade(
    tris: NDArray[np.float64], rgba: NDArray[np.float64], light: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Lambert-shaded face colours.

    Args:
        tris: Triangles [m], shape (F, 3, 3).
        rgba: Base colour per face, shape (F, 4).
        light: Unit vector towards the light, shape (3,).

    Returns:
        RGBA per face, shape (F, 4), alpha kept.
    """
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
    # two-sided: mesh files often mix windings, and a face seen from behind is still lit
    lam = np.abs(n @ light)
    k = _AMBIENT + (1.0 - _AMBIENT) * lam
    out = rgba.copy()
    out[:, :3] = np.clip(rgba[:, :3] * k[:, None], 0.0, 1.0)
    return out


def render(
    robot: Robot,
    q: NDArray[np.float64],
    path: Path,
    width: int,
    height: int,
    kind: str,
    frames: bool,
    path_xyz: NDArray[np.float64] | None,
    elev: float,
    azim: float,
    package_roots: tuple[Any, ...],
) -> None:
    """Draw and save; arguments already checked by ``render_png``."""
    Figure, FigureCanvasAgg, Poly3DCollection = _matplotlib()
    parts = robot_parts(robot, kind, package_roots=package_roots)
    poses = link_poses(robot, q, links=sorted({p.link for p in parts}))
    tris_l, cols_l = [], []
    span = _span(parts, poses)
    for p in parts:
        W, F = _fine(p.world_vertices(poses[p.link]), p.faces, 0.06 * span)
        tris_l.append(W[F])
        cols_l.append(np.broadcast_to(np.asarray(p.rgba, dtype=np.float64), (len(F), 4)))
    tris = np.concatenate(tris_l) if tris_l else np.zeros((0, 3, 3))
    cols = np.concatenate(cols_l) if cols_l else np.zeros((0, 4))

    points = [tris.reshape(-1, 3)]
    if path_xyz is not None:
        points.append(path_xyz)
    all_links = robot.fk_all(q)
    origins = np.array([T[:3, 3] for T in all_links.values()])
    points.append(origins)
    pts = np.concatenate(points)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    floor = min(float(lo[2]), 0.0)
    lo[2] = floor
    centre = 0.5 * (lo + hi)
    half = 0.5 * float(np.max(hi - lo)) * 1.04 + 1e-3

    # drawn at _SUPERSAMPLE times the size without antialiasing (antialiased triangles
    # leave hairline seams between neighbours), then averaged down: smooth edges, no seams
    dpi = _DPI * _SUPERSAMPLE
    fig = Figure(figsize=(width / _DPI, height / _DPI), dpi=dpi, facecolor=_BACKGROUND)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0), projection="3d", facecolor=_BACKGROUND)
    ax.view_init(elev=elev, azim=azim)
    ax.set_proj_type("persp", focal_length=1.6)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0), zoom=1.25)
    ax.set_axis_off()
    # one painter's order for the whole picture: floor, robot (its triangles depth-sorted
    # among themselves), then path and frames as an overlay that the robot cannot hide
    ax.computed_zorder = False

    _floor_grid(ax, centre, half, floor)
    eye = _eye(elev, azim)
    # the light sits above and a little to the left of the camera
    light = eye + np.array([0.0, 0.0, 0.9]) + 0.6 * np.cross([0.0, 0.0, 1.0], eye)
    light /= np.linalg.norm(light)
    if len(tris):
        # edges in the face colour close the pixel gaps between unsmoothed triangles
        shaded = shade(tris, cols, light)
        coll = Poly3DCollection(
            tris,
            facecolors=shaded,
            edgecolors=shaded,
            linewidths=0.5,
            antialiased=False,
        )
        coll.set_zsort("average")
        coll.set_zorder(1)
        ax.add_collection3d(coll)
    if frames:
        _frames(ax, all_links, 0.09 * half)
    if path_xyz is not None and len(path_xyz):
        ax.plot(*path_xyz.T, color=_PATH_RGB, linewidth=2.2, zorder=10)
        ax.scatter(*path_xyz[0], color=_PATH_RGB, s=28, marker="o", zorder=11, depthshade=False)
        ax.scatter(*path_xyz[-1], color=_PATH_RGB, s=40, marker="D", zorder=11,
                   depthshade=False)  # fmt: skip
    canvas.draw()
    big = np.asarray(canvas.buffer_rgba(), dtype=np.float64)[..., :3] / 255.0
    k = _SUPERSAMPLE
    big = big[: height * k, : width * k]
    small = big.reshape(height, k, width, k, 3).mean(axis=(1, 3))
    _write_png(path, small)


def _write_png(path: Path, rgb: NDArray[np.float64]) -> None:
    import matplotlib.image as mpimg

    mpimg.imsave(path, np.clip(rgb, 0.0, 1.0), format="png")


def _span(parts: list[Any], poses: dict[str, NDArray[np.float64]]) -> float:
    """Largest side of the parts' world bounding box [m] (1 for no parts)."""
    if not parts:
        return 1.0
    pts = np.concatenate([p.world_vertices(poses[p.link]) for p in parts])
    return float(np.max(pts.max(axis=0) - pts.min(axis=0))) or 1.0


def _fine(
    V: NDArray[np.float64], F: NDArray[np.uint32], max_edge: float
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Triangles split until no edge exceeds ``max_edge``.

    matplotlib paints whole triangles in depth order (no z-buffer): a box face of two
    large triangles would be drawn over or under its neighbours wholesale.
    """
    from trimesh.remesh import subdivide_to_size

    Fi = np.asarray(F, dtype=np.int64)
    edges = V[Fi[:, [1, 2, 0]]] - V[Fi]
    if not len(Fi) or float(np.linalg.norm(edges, axis=2).max()) <= max_edge:
        return V, Fi
    V2, F2 = subdivide_to_size(V, Fi, max_edge=max_edge, max_iter=8)
    return np.asarray(V2, dtype=np.float64), np.asarray(F2, dtype=np.int64)


def _floor_grid(ax: Any, centre: NDArray[np.float64], half: float, z: float) -> None:
    step = grid_step(2.0 * half / 8.0)
    lo_x, hi_x = centre[0] - half, centre[0] + half
    lo_y, hi_y = centre[1] - half, centre[1] + half
    for x in np.arange(np.ceil(lo_x / step) * step, hi_x + 1e-9, step):
        ax.plot([x, x], [lo_y, hi_y], [z, z], color="0.88", linewidth=0.7, zorder=0)
    for y in np.arange(np.ceil(lo_y / step) * step, hi_y + 1e-9, step):
        ax.plot([lo_x, hi_x], [y, y], [z, z], color="0.88", linewidth=0.7, zorder=0)


def _frames(ax: Any, poses: dict[str, NDArray[np.float64]], length: float) -> None:
    for T in poses.values():
        o = T[:3, 3]
        for i, c in enumerate(("#d62728", "#2ca02c", "#1f77b4")):
            e = o + length * T[:3, i]
            ax.plot([o[0], e[0]], [o[1], e[1]], [o[2], e[2]], color=c, linewidth=1.6, zorder=9)
