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
        voxel: Edge of the voxels used for the dexterous estimate [m].
        dexterous: Centres of voxels reached with orientations covering every probed
            direction [m], shape (m, 3).
        coverage: For each dexterous-candidate voxel centre, the fraction of probed tool
            directions reached, shape (k,), aligned with ``voxel_centres``.
        voxel_centres: Occupied voxel centres [m], shape (k, 3).
    """

    points: NDArray[np.float64]
    voxel: float
    dexterous: NDArray[np.float64]
    coverage: NDArray[np.float64]
    voxel_centres: NDArray[np.float64]


def _fibonacci(n: int) -> NDArray[np.float64]:
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    th = np.pi * (1 + 5**0.5) * i
    return np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], 1)


def workspace(
    robot: Robot,
    n: int = 100_000,
    *,
    seed: int = 0,
    voxel: float | None = None,
    directions: int = 14,
    threshold: float = 1.0,
) -> Workspace:
    """Sample the reachable workspace and estimate the dexterous one.

    The reachable set is FK of ``n`` uniform random configurations inside the limits. A
    voxel counts as dexterous when the tool z axes of the samples that land in it cover at
    least ``threshold`` of ``directions`` probe directions (each within the probe's cone):
    a sampling estimate of "reachable in every orientation".

    Args:
        robot: A serial robot.
        n: Number of samples.
        seed: Seed of the samples.
        voxel: Voxel edge [m]; default 1/25 of the reachable extent.
        directions: Number of probe directions (Fibonacci sphere).
        threshold: Fraction of probe directions a voxel must reach to be dexterous.

    Returns:
        A :class:`Workspace`.

    Raises:
        InputError: ``n`` < 1 or bad ``threshold``.
    """
    from armature.kinematics import fk

    if n < 1:
        raise InputError("n", "need at least one sample")
    if not 0 < threshold <= 1:
        raise InputError("threshold", "must be in (0, 1]")
    Q = robot.random_q(n, seed=seed)
    Ts = fk(robot, Q)
    pts = Ts[:, :3, 3].copy()
    zs = Ts[:, :3, 2]
    ext = float(np.ptp(pts, axis=0).max()) or 1.0
    h = voxel if voxel is not None else ext / 25.0
    keys = np.floor(pts / h).astype(np.int64)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.ravel()
    D = _fibonacci(directions)
    cone = np.cos(np.arccos(np.clip(1 - 2.0 / directions, -1, 1)) * 1.5)
    hit = (zs @ D.T) >= cone  # (n, directions)
    cover = np.zeros((uniq.shape[0], directions), dtype=bool)
    np.logical_or.at(cover, inv, hit)
    frac = cover.mean(1).astype(np.float64)
    centres = np.asarray((uniq + 0.5) * h, dtype=np.float64)
    return Workspace(pts, h, centres[frac >= threshold], frac, centres)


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
        raise InputError("matplotlib", "install armature[viz] to plot") from exc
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
