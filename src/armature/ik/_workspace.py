"""Reachable and dexterous workspace by sampling (the lecture's definitions)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError
from armature.model._robot import Robot

__all__ = ["Workspace", "plot_workspace", "workspace"]


@dataclass(frozen=True, slots=True)
class Workspace:
    """Samples of a robot's workspace.

    Attributes:
        points: Reachable tip positions [m], shape (n, 3) (FK of random q in limits).
        voxel: Edge of the voxels the reachable points are binned into [m].
        dexterous: Probed voxel centres reached in every probe orientation (at least
            ``threshold`` of them) [m], shape (m, 3).
        coverage: Fraction of the probe orientations that IK reaches at each probed
            centre, shape (k,), aligned with ``voxel_centres``.
        voxel_centres: The probed centres of occupied voxels [m], shape (k, 3).
        orientations: The probe rotations, shape (r, 3, 3).
    """

    points: NDArray[np.float64]
    voxel: float
    dexterous: NDArray[np.float64]
    coverage: NDArray[np.float64]
    voxel_centres: NDArray[np.float64]
    orientations: NDArray[np.float64]


def _so3_spread(n: int) -> NDArray[np.float64]:
    """Rotations, (n, 3, 3), spread evenly over SO(3) (Alexa's super-Fibonacci spiral)."""
    s = np.arange(n) + 0.5
    r, R = np.sqrt(s / n), np.sqrt(1.0 - s / n)
    a = 2.0 * np.pi * s / np.sqrt(2.0)
    b = 2.0 * np.pi * s / 1.533751168755204288118041
    x, y, z, w = r * np.sin(a), r * np.cos(a), R * np.sin(b), R * np.cos(b)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], 1)  # fmt: skip


_Plane = tuple[NDArray[np.float64], NDArray[np.float64]]


def _plane(pts: NDArray[np.float64]) -> _Plane | None:
    """(a point, the unit normal) of the plane that holds every point, or None."""
    m = pts.mean(0)
    c = pts - m
    normal = np.linalg.svd(c[:: max(1, len(c) // 5000)], full_matrices=False)[2][-1]
    ext = float(np.ptp(pts, axis=0).max()) or 1.0
    return (m, normal) if np.abs(c @ normal).max() <= 1e-9 * ext else None


def _probes(Ts: NDArray[np.float64], plane: _Plane | None, n: int) -> NDArray[np.float64]:
    """Probe rotations: spread over SO(3), or about the normal of a planar arm's plane."""
    if plane is None:
        return _so3_spread(n)
    normal = plane[1]
    # a planar arm turns its tool only about the plane's normal: every orientation it can
    # have is its sampled tool frame turned about that normal
    if np.abs(Ts[:, :3, :3].transpose(0, 2, 1) @ normal).max(axis=1).min() < 1.0 - 1e-9:
        return _so3_spread(n)
    from armature.spatial import axis_angle_to_rotation

    ang = 2.0 * np.pi * np.arange(n) / n
    return axis_angle_to_rotation(np.broadcast_to(normal, (n, 3)), ang) @ Ts[0, :3, :3]


def workspace(  # noqa: PLR0913
    robot: Robot,
    n: int = 100_000,
    *,
    seed: int = 0,
    voxel: float | None = None,
    orientations: int = 24,
    threshold: float = 1.0,
    max_centres: int = 1500,
) -> Workspace:
    """Sample the reachable workspace and estimate the dexterous one.

    The reachable set is FK of ``n`` uniform random configurations inside the limits,
    binned into voxels. The dexterous set (points reachable in every orientation) is
    estimated at the occupied voxels' centres: a centre counts when IK reaches it in at
    least ``threshold`` of ``orientations`` probe rotations, spread evenly over SO(3) (for
    a planar arm: every in-plane orientation). Closed-form robots probe in milliseconds;
    numeric IK (a few restarts a probe, so an estimate from below) takes seconds.

    Args:
        robot: A serial robot.
        n: Number of samples.
        seed: Seed of the samples.
        voxel: Voxel edge [m]; default 1/25 of the reachable extent.
        orientations: Number of probe rotations.
        threshold: Fraction of probe rotations a centre must reach to be dexterous.
        max_centres: Most voxel centres probed (an even subsample beyond that).

    Returns:
        A :class:`Workspace`.

    Raises:
        InputError: ``n``, ``orientations`` or ``max_centres`` < 1, or bad ``threshold``.
    """
    from armature.ik._numeric import ik
    from armature.kinematics import fk

    if n < 1 or orientations < 1 or max_centres < 1:
        raise InputError("n, orientations, max_centres", "need at least 1")
    if not 0 < threshold <= 1:
        raise InputError("threshold", "must be in (0, 1]")
    Q = robot.random_q(n, seed=seed)
    Ts = fk(robot, Q)
    pts = Ts[:, :3, 3].copy()
    ext = float(np.ptp(pts, axis=0).max()) or 1.0
    h = voxel if voxel is not None else ext / 25.0
    uniq = np.unique(np.floor(pts / h).astype(np.int64), axis=0)
    uniq = uniq[:: -(-uniq.shape[0] // max_centres)]
    centres = np.asarray((uniq + 0.5) * h, dtype=np.float64)
    plane = _plane(pts)
    if plane is not None:  # a planar arm: its centres in its plane
        m, normal = plane
        centres = centres - np.outer((centres - m) @ normal, normal)
    R = _probes(Ts, plane, orientations)
    k, r = centres.shape[0], R.shape[0]
    T = np.zeros((k, r, 4, 4))
    T[:, :, :3, :3] = R[None]
    T[:, :, :3, 3] = centres[:, None]
    T[:, :, 3, 3] = 1.0
    res = ik(robot, T.reshape(-1, 4, 4), max_restarts=3, max_iter=40, seed=seed)
    frac = np.asarray(res.success, dtype=bool).reshape(k, r).mean(1).astype(np.float64)
    return Workspace(pts, h, centres[frac >= threshold - 1e-12], frac, centres, R)


def plot_workspace(ws: Workspace, ax: Any = None, *, max_points: int = 20_000) -> Any:
    """Scatter the reachable points and the dexterous voxels (needs matplotlib).

    Args:
        ws: A :class:`Workspace`.
        ax: A matplotlib 3-D axes, or ``None`` to make a figure.
        max_points: Largest number of reachable points drawn.

    Returns:
        The axes.

    Raises:
        InputError: matplotlib is not installed (the ``viz`` extra).
    """
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # optional extra
        raise InputError("matplotlib", "install armature[plot] to plot") from exc
    if ax is None:
        fig = plt.figure()
        ax = fig.add_subplot(projection="3d")
    p = ws.points[:: max(1, ws.points.shape[0] // max_points)]
    ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=1, alpha=0.2, label="reachable")
    if ws.dexterous.size:
        d = ws.dexterous
        ax.scatter(d[:, 0], d[:, 1], d[:, 2], s=8, c="red", label="dexterous")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend()
    return ax
