"""Static export of a robot picture: a PNG without a browser, a self-contained HTML page.

:func:`render_png` draws the robot's parts with matplotlib (Agg): no display, no browser,
no GPU, so it runs in CI and makes the documentation's pictures. :func:`export_html`
writes one HTML file holding viser's three.js client and the serialized scene (viser's
own embedding format); it opens from ``file://`` with no network, and a trajectory
becomes a playback of the motion.

Both take the robot at ``q``; left out, q is all zeros clipped into the joint limits (the
zero configuration where the limits allow it).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError

if TYPE_CHECKING:
    from armature.model._robot import Robot

__all__ = ["Motion", "default_q", "export_html", "render_png", "tool_path"]


class Motion(Protocol):
    """What the exports take as a motion: an ``am.Trajectory`` or ``viz.Samples``."""

    @property
    def joint_names(self) -> tuple[str, ...] | None:
        """The joints it drives, in q order."""

    @property
    def duration(self) -> float:
        """Length [s]."""

    def position(self, t: ArrayLike) -> NDArray[np.float64]:
        """Joint positions at times t [s] from the start, shape ``shape(t) + (dof,)``."""


def default_q(robot: Robot) -> NDArray[np.float64]:
    """All zeros clipped into the joint limits [rad | m], shape (dof,)."""
    return np.clip(np.zeros(robot.dof), robot.lower, robot.upper)


def check_q(robot: Robot, q: ArrayLike | None) -> NDArray[np.float64]:
    """One configuration (dof,), finite, or :func:`default_q` for ``None``.

    Raises:
        InputError: q is not numbers, has the wrong shape or a non-finite entry.
    """
    from armature.kinematics._fk import as_q

    if q is None:
        return default_q(robot)
    arr = as_q(robot, q)
    if arr.ndim != 1:
        raise InputError("q", f"expected one configuration, shape ({robot.dof},), got {arr.shape}")
    return arr


def tool_path(robot: Robot, traj: Motion, samples: int = 200) -> NDArray[np.float64]:
    """Tool positions [m] along a trajectory, shape (samples, 3), evenly spaced in time.

    Raises:
        InputError: The trajectory's joints are not the robot's.
    """
    check_traj(robot, traj)
    ts = np.linspace(0.0, traj.duration, samples)
    Q = traj.position(ts)
    return np.asarray(robot.fk(Q))[:, :3, 3]


def check_traj(robot: Robot, traj: Motion) -> None:
    """Raise InputError unless ``traj`` is a motion of exactly this robot's joints."""
    if not (hasattr(traj, "position") and hasattr(traj, "duration")):
        raise InputError(
            "traj", f"expected an am.Trajectory or viz.Samples, got {type(traj).__name__}"
        )
    names = getattr(traj, "joint_names", None)
    if names is not None and tuple(names) != robot.joint_names:
        raise InputError(
            "traj",
            f"its joints {list(names)} are not the robot's {list(robot.joint_names)}",
        )
    duration = float(traj.duration)
    if not (np.isfinite(duration) and duration >= 0.0):
        raise InputError("traj", f"duration must be finite and >= 0, got {duration!r}")
    shape = np.shape(traj.position(0.0))
    if shape != (robot.dof,):
        raise InputError("traj", f"gives {shape} joint values, the robot has {robot.dof}")


def grid_step(raw: float) -> float:
    """A floor grid's cell [m]: 1, 2 or 5 times a power of ten, at least ``raw`` [m] > 0."""
    mag = 10.0 ** np.floor(np.log10(raw))
    for m in (1.0, 2.0, 5.0):
        if m * mag >= raw:
            return float(m * mag)
    return float(10.0 * mag)


def writable_path(path: str | Path, suffix: str) -> Path:
    """The output path, its folder checked to exist.

    Raises:
        InputError: The folder does not exist.
    """
    p = Path(path)
    if not p.parent.is_dir():
        raise InputError("path", f"folder {str(p.parent)!r} does not exist (for {suffix} output)")
    return p


def render_png(
    robot: Robot,
    q: ArrayLike | None = None,
    path: str | Path = "out.png",
    *,
    size: tuple[int, int] = (960, 720),
    kind: str = "visual",
    frames: bool = False,
    traj: Motion | None = None,
    elev: float = 20.0,
    azim: float = -60.0,
    package_roots: Sequence[str | Path] = (),
) -> Path:
    """Render the robot at q to a PNG, without a browser (matplotlib, Agg).

    Faces are Lambert-shaded from their normals under a light above the camera, the axes
    are equally scaled, and a faint floor grid sits under the robot.

    Args:
        robot: The robot.
        q: Joint positions [rad | m], shape (dof,); default :func:`default_q`.
        path: Output file.
        size: Picture size (width, height) [px], each 16 to 8192.
        kind: ``"visual"`` or ``"collision"`` geometry (see :func:`robot_parts`).
        frames: Draw each link's frame as RGB (x, y, z) axes.
        traj: A motion of this robot (an ``am.Trajectory``, or ``viz.Samples``): its tool
            path is drawn, the start a dot and the end a diamond.
        elev: Camera elevation [deg].
        azim: Camera azimuth [deg].
        package_roots: Folders for ``package://`` mesh URIs.

    Returns:
        The path written.

    Raises:
        InputError: Bad q, size, kind, trajectory or output folder.
        ArmatureError: matplotlib or trimesh is missing (names the extra to install).

    Warns:
        GeometryWarning: A mesh could not be drawn (see :func:`robot_parts`).
    """
    from armature.viz._export_png import render

    qv = check_q(robot, q)
    w, h = _check_size(size)
    for name, v in (("elev", elev), ("azim", azim)):
        if not np.isfinite(float(v)):
            raise InputError(name, f"must be a finite angle in degrees, got {v!r}")
    out = writable_path(path, "PNG")
    path_xyz = None if traj is None else tool_path(robot, traj)
    render(robot, qv, out, w, h, kind, frames, path_xyz, float(elev), float(azim),
           tuple(package_roots))  # fmt: skip
    return out


def export_html(
    robot: Robot,
    q: ArrayLike | None = None,
    path: str | Path = "out.html",
    *,
    kind: str = "visual",
    traj: Motion | None = None,
    frames: bool = False,
    package_roots: Sequence[str | Path] = (),
    fps: float = 30.0,
) -> Path:
    """Write a self-contained HTML page showing the robot in 3D (viser's embed format).

    The file holds viser's client (three.js) and the serialized scene, so it opens from
    ``file://`` with no network and no server; drag to orbit, scroll to zoom. With a
    trajectory the page plays the motion (at ``fps`` frames per second of trajectory
    time, at most 600 frames) and shows the tool path.

    Args:
        robot: The robot.
        q: Joint positions [rad | m], shape (dof,); default :func:`default_q` (the start
            of ``traj`` when one is given).
        path: Output file.
        kind: ``"visual"`` or ``"collision"`` geometry.
        traj: A motion of this robot to play back (an ``am.Trajectory`` or
            ``viz.Samples``).
        frames: Show each link's frame as axes.
        package_roots: Folders for ``package://`` mesh URIs.
        fps: Playback frames per second of trajectory time, > 0.

    Returns:
        The path written.

    Raises:
        InputError: Bad q, kind, trajectory, fps or output folder.
        ArmatureError: viser or trimesh is missing (names the extra to install).

    Warns:
        GeometryWarning: A mesh could not be drawn (see :func:`robot_parts`).
    """
    from armature.viz._export_html import write_html

    if traj is not None:
        check_traj(robot, traj)
    if q is None and traj is not None:
        qv = np.asarray(traj.position(0.0), dtype=np.float64)
    else:
        qv = check_q(robot, q)
    if not (np.isfinite(fps) and fps > 0):
        raise InputError("fps", f"must be a positive rate, got {fps!r}")
    out = writable_path(path, "HTML")
    write_html(robot, qv, out, kind, traj, frames, tuple(package_roots), float(fps))
    return out


def _check_size(size: Any) -> tuple[int, int]:
    try:
        w, h = (int(s) for s in size)
    except (TypeError, ValueError):
        raise InputError("size", f"expected (width, height) in pixels, got {size!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise InputError("size", f"each side must be 16 to 8192 px, got {(w, h)}")
    return w, h
