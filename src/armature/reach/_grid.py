"""The voxel grid of a reachability map and its orientation set.

A map's targets are every voxel centre of a :class:`Grid` combined with every rotation of
one orientation set, the same for every voxel: a quasi-uniform set on SO(3) (the
super-Fibonacci spiral), or for a planar arm the planar angles of its plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError
from armature.model import JointCode
from armature.model._robot import Robot

__all__ = [
    "Grid",
    "PlaneInfo",
    "default_bounds",
    "grid_from_bounds",
    "planar_orientations",
    "plane_of",
    "so3_orientations",
]

# the FK cloud that bounds the default box, and the seed that makes it the same every run
_CLOUD = 20000
_CLOUD_SEED = 12345
# the default box is the cloud's box grown by this fraction of its extent (plus one voxel):
# a sampled cloud reaches slightly less far than the arm does
_MARGIN = 0.05
# the constants of the super-Fibonacci spiral (Alexa, CVPR 2022): phi = sqrt(2), psi the
# real root of x^4 = x + 4
_PHI = math.sqrt(2.0)
_PSI = 1.533751168755204288118041


@dataclass(frozen=True, slots=True)
class Grid:
    """A regular grid of voxel centres ``origin + (i, j, k) * voxel``.

    Attributes:
        origin: Centre of voxel (0, 0, 0) [m], shape (3,), read-only.
        voxel: Edge length of a voxel [m].
        shape: (nx, ny, nz).
    """

    origin: NDArray[np.float64]
    voxel: float
    shape: tuple[int, int, int]

    @property
    def size(self) -> int:
        """Number of voxels."""
        return int(np.prod(self.shape))

    def centres(self, start: int = 0, stop: int | None = None) -> NDArray[np.float64]:
        """Centres [m] of the voxels with flat (C-order) indices start..stop, shape (n, 3)."""
        stop = self.size if stop is None else stop
        ijk = np.stack(np.unravel_index(np.arange(start, stop), self.shape), axis=-1)
        return self.origin + ijk * self.voxel


@dataclass(frozen=True, slots=True)
class PlaneInfo:
    """The plane of a planar arm: every tool pose is ``Rz(phi) @ R0`` at height ``z``.

    Attributes:
        z: Height of the plane in the base frame [m].
        R0: The tool rotation at q = 0, shape (3, 3).
    """

    z: float
    R0: NDArray[np.float64]


def plane_of(robot: Robot) -> PlaneInfo | None:
    """The plane of an arm whose tool moves in a plane z = const, turning about z; else None.

    Judged on a sampled FK cloud: every tool position at one height (to 1e-9 of the cloud's
    size) and every tool rotation a rotation about z of the rotation at q = 0.
    """
    Ts = robot.fk(robot.random_q(512, seed=_CLOUD_SEED))
    p = Ts[:, :3, 3]
    scale = max(float(np.ptp(p, axis=0).max()), 1e-12)
    if np.ptp(p[:, 2]) > 1e-9 * scale:
        return None
    R0 = robot.fk(np.zeros(robot.dof))[:3, :3]
    rel = Ts[:, :3, :3] @ R0.T  # must be Rz(phi): its z row and column are e_z
    if not (np.allclose(rel[:, 2, :], [0, 0, 1], atol=1e-9) and
            np.allclose(rel[:, :, 2], [0, 0, 1], atol=1e-9)):  # fmt: skip
        return None
    return PlaneInfo(float(np.mean(p[:, 2])), R0)


def so3_orientations(n: int) -> NDArray[np.float64]:
    """Rotations spread quasi-uniformly over SO(3) (super-Fibonacci spiral), shape (n, 3, 3).

    Deterministic: the same n gives the same set on every machine.
    """
    s = np.arange(n) + 0.5
    r = np.sqrt(s / n)
    R = np.sqrt(1.0 - s / n)
    a = 2.0 * np.pi * s / _PHI
    b = 2.0 * np.pi * s / _PSI
    w, x, y, z = r * np.sin(a), r * np.cos(a), R * np.sin(b), R * np.cos(b)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def planar_orientations(n: int, R0: NDArray[np.float64]) -> NDArray[np.float64]:
    """The planar tool rotations ``Rz(2 pi k / n) @ R0``, k = 0..n-1, shape (n, 3, 3)."""
    phi = 2.0 * np.pi * np.arange(n) / n
    c, s = np.cos(phi), np.sin(phi)
    Rz = np.zeros((n, 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s, s, c, 1.0
    return Rz @ R0


def default_bounds(robot: Robot, voxel: float, plane: PlaneInfo | None) -> NDArray[np.float64]:
    """The default box [[x0, y0, z0], [x1, y1, z1]] [m]: a sampled FK cloud's box, grown.

    Grown by 5 % of its extent plus one voxel on every side; a planar arm's box is flat, at
    the height of its plane.
    """
    p = robot.fk(robot.random_q(_CLOUD, seed=_CLOUD_SEED))[:, :3, 3]
    lo, hi = p.min(axis=0), p.max(axis=0)
    grow = _MARGIN * (hi - lo).max() + voxel
    lo, hi = lo - grow, hi + grow
    if plane is not None:
        lo[2] = hi[2] = plane.z
    return np.stack([lo, hi])


def grid_from_bounds(bounds: ArrayLike, voxel: float) -> Grid:
    """The grid whose first centre is the box's low corner, covering the box.

    Args:
        bounds: [[x0, y0, z0], [x1, y1, z1]] [m], shape (2, 3), x1 >= x0 etc.
        voxel: Voxel edge [m], > 0.

    Raises:
        InputError: A bad shape, non-finite bounds, a high corner below the low one.
    """
    b = np.asarray(bounds, dtype=np.float64)
    if b.shape != (2, 3):
        raise InputError("bounds", f"expected [[x0, y0, z0], [x1, y1, z1]], shape (2, 3), "
                                   f"got shape {b.shape}")  # fmt: skip
    if not np.isfinite(b).all() or (b[1] < b[0]).any():
        raise InputError("bounds", f"need finite corners with high >= low, got {b.tolist()}")
    n = np.floor((b[1] - b[0]) / voxel + 1e-9).astype(np.int64) + 1
    origin = b[0].copy()
    origin.setflags(write=False)
    return Grid(origin, float(voxel), (int(n[0]), int(n[1]), int(n[2])))


def reach_ball(robot: Robot) -> tuple[NDArray[np.float64], float] | None:
    """A ball (centre [m], radius [m]) that holds the tool position for every q; None if unbounded.

    Exact, not sampled: the centre is the frame where the first moving joint acts; a
    revolute joint turns about an axis through its frame's origin and every fixed transform
    after it is a rigid motion, so the tool's distance from the centre is at most the sum of
    the translations that follow (fixed transforms, the tool) plus the largest travel of each
    prismatic joint. A target farther than radius + tol_pos from the centre is out of reach.
    """
    if robot.tip_link is None:
        return None
    segs = robot.segments
    lower, upper = robot.lower, robot.upper
    acc = robot.base
    centre = None
    radius = 0.0
    for s in robot.chain_segments:
        seg = segs[s]
        if centre is None:
            acc = acc @ seg.T_fixed
        else:
            radius += float(np.linalg.norm(seg.T_fixed[:3, 3]))
        if seg.code == JointCode.FIXED:
            continue
        if seg.code == JointCode.PRISMATIC:
            if not seg.moves:
                travel = abs(seg.offset)
            else:
                i, m, o = seg.q_index, seg.multiplier, seg.offset
                travel = max(abs(m * lower[i] + o), abs(m * upper[i] + o))
            if not np.isfinite(travel):
                return None
            if centre is None:
                centre = acc[:3, 3].copy()
            radius += travel * float(np.linalg.norm(seg.axis))
        elif centre is None:
            centre = acc[:3, 3].copy()
    if centre is None:
        return None
    radius += float(np.linalg.norm(robot.tool[:3, 3]))
    return centre, radius
