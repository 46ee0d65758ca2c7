"""Per-cycle maths of one pose on Python floats: rotation maps, pose check, unwrapping.

These run every Cartesian cycle on 3-vectors and 3×3 matrices, where each NumPy call costs
more in dispatch (1–10 µs on a loaded machine) than the arithmetic itself. Plain floats
from one ``tolist()`` are several times cheaper and, unlike a numba kernel, do not join the
kernel sources whose change recompiles every cached kernel (``armature._jit_cache``).
Each function is exact to the same rounding as its array form (the tests compare them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from armature._checks import pose_problem as _pose_problem
from armature.spatial import so3_log

__all__ = ["exp_pose", "log_rel", "pose_problem", "unwrap"]

FloatArray = NDArray[np.float64]
Mat3 = list[list[float]]
_TWO_PI = 2.0 * math.pi


def pose_problem(A: FloatArray) -> str | None:
    """Why ``A`` is not a pose (a message), or ``None`` when it is one.

    The one pose rule of :func:`armature._checks.pose_problem` (its tolerances, its
    messages), which runs on Python floats from one ``tolist()`` as this module does.

    Args:
        A: Candidate pose, any shape (only (4, 4) passes).
    """
    return _pose_problem(A)


def exp3(x: float, y: float, z: float) -> Mat3:
    """Rodrigues' formula: the rotation of rotation vector ``(x, y, z)`` [rad], rows."""
    th2 = x * x + y * y + z * z
    if th2 < 1e-12:  # second-order series: exact to rounding below 1e-6 rad
        a, b = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0
    else:
        th = math.sqrt(th2)
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    return [
        [1.0 - b * (y * y + z * z), b * x * y - a * z, b * x * z + a * y],
        [b * x * y + a * z, 1.0 - b * (x * x + z * z), b * y * z - a * x],
        [b * x * z - a * y, b * y * z + a * x, 1.0 - b * (x * x + y * y)],
    ]


def exp_pose(R0: Mat3, x: Sequence[float], out: FloatArray) -> FloatArray:
    """Write ``[R0·exp(x[3:]) | x[:3]]`` into the (4, 4) buffer ``out`` and return it.

    Args:
        R0: Start orientation, rows of a 3×3 rotation.
        x: Tool position [m] and rotation vector relative to ``R0`` [rad], length 6.
        out: A (4, 4) pose buffer whose last row is already ``[0, 0, 0, 1]``.
    """
    E = exp3(x[3], x[4], x[5])
    e0, e1, e2 = E
    rows = []
    for k, (a, b, c) in enumerate(R0):
        rows.append(
            [
                a * e0[0] + b * e1[0] + c * e2[0],
                a * e0[1] + b * e1[1] + c * e2[1],
                a * e0[2] + b * e1[2] + c * e2[2],
                x[k],
            ]
        )
    out[:3] = rows
    return out


def log3(R: Mat3) -> list[float]:
    """Rotation vector of rotation ``R`` (rows) [rad]; the careful formula near π."""
    c = 0.5 * (R[0][0] + R[1][1] + R[2][2] - 1.0)
    if c < -0.99:  # near π the antisymmetric part vanishes: the general, careful formula
        return [float(v) for v in so3_log(np.array(R))]
    sx = (R[2][1] - R[1][2]) * 0.5
    sy = (R[0][2] - R[2][0]) * 0.5
    sz = (R[1][0] - R[0][1]) * 0.5
    sn = math.sqrt(sx * sx + sy * sy + sz * sz)
    th = math.atan2(sn, min(1.0, c))
    k = 1.0 + th * th / 6.0 if sn < 1e-8 else th / sn
    return [sx * k, sy * k, sz * k]


def log_rel(R0: Mat3, G: FloatArray) -> list[float]:
    """``[p, log(R0ᵀ·R)]`` of pose ``G = [R | p]``: the Cartesian coordinates of a goal.

    Args:
        R0: Start orientation, rows of a 3×3 rotation.
        G: Goal pose, shape (4, 4).

    Returns:
        Position [m] and rotation vector relative to ``R0`` [rad], length 6.
    """
    g0, g1, g2, _ = G.tolist()
    (a, b, c), (d, e, f), (g, h, i) = R0
    # R0ᵀ·R: column k of R0 against the rows of R
    M = [
        [a * g0[0] + d * g1[0] + g * g2[0], a * g0[1] + d * g1[1] + g * g2[1],
         a * g0[2] + d * g1[2] + g * g2[2]],
        [b * g0[0] + e * g1[0] + h * g2[0], b * g0[1] + e * g1[1] + h * g2[1],
         b * g0[2] + e * g1[2] + h * g2[2]],
        [c * g0[0] + f * g1[0] + i * g2[0], c * g0[1] + f * g1[1] + i * g2[1],
         c * g0[2] + f * g1[2] + i * g2[2]],
    ]  # fmt: skip
    return [g0[3], g1[3], g2[3], *log3(M)]


def unwrap(
    q: list[float], q0: list[float], revolute: Sequence[bool], lower: Sequence[float],
    upper: Sequence[float],
) -> list[float]:  # fmt: skip
    """The same configuration as ``q`` nearest ``q0`` (revolute joints moved by 2πk).

    IK reports revolute angles wrapped; unwrapping keeps a motion from jumping by 2π when a
    joint crosses ±π. A joint is moved only where the result stays inside its limits.

    Args:
        q: Joint positions from IK [rad | m] (modified in place and returned).
        q0: Reference joint positions [rad | m].
        revolute: Which joints are revolute.
        lower: Lower joint limits [rad | m].
        upper: Upper joint limits [rad | m].
    """
    pi = math.pi
    for j, (a, b) in enumerate(zip(q, q0, strict=True)):
        d = a - b
        if -pi <= d <= pi:  # the usual case: nothing to unwrap
            continue
        near = b + (d + pi) % _TWO_PI - pi
        if revolute[j] and lower[j] <= near <= upper[j]:
            q[j] = near
    return q
