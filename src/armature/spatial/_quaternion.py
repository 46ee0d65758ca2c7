"""Unit quaternions in **(w, x, y, z)** order (scalar first), Hamilton convention.

``q = (cos(θ/2), sin(θ/2) a)`` rotates by θ about the unit axis ``a``; ``q`` and ``-q`` are
the same rotation. :func:`rotation_to_quat` returns the canonical one with ``w >= 0``.
``quat_multiply(q1, q2)`` composes like ``R1 @ R2``.

URDF 1.1, ROS messages, scipy and MuJoCo's ``xyzw`` users order the scalar last: convert at
the boundary with :func:`quat_from_xyzw` and :func:`quat_to_xyzw`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError

from ._rotation import _as_array, _as_rotation, _where

__all__ = [
    "QUAT_NORM_TOL",
    "quat_conjugate",
    "quat_from_xyzw",
    "quat_multiply",
    "quat_normalize",
    "quat_slerp",
    "quat_to_rotation",
    "quat_to_xyzw",
    "rotation_to_quat",
]

FloatArray = NDArray[np.float64]

#: Largest ``|‖q‖ - 1|`` accepted where a *unit* quaternion is required. Within it the
#: quaternion is renormalised; beyond it the caller most likely passed xyzw, a zero or a
#: non-rotation, so it is an error (use :func:`quat_normalize` to normalise on purpose).
QUAT_NORM_TOL = 1e-6


def _as_unit_quat(q: ArrayLike, name: str) -> FloatArray:
    a = _as_array(q, name, (4,))
    n = np.linalg.norm(a, axis=-1)
    bad = np.abs(n - 1.0) > QUAT_NORM_TOL
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0]) if bad.ndim else ()
        raise InputError(
            name,
            f"not a unit quaternion{_where(idx)}: norm = {float(n[idx]):.6g},"
            f" |norm - 1| > {QUAT_NORM_TOL:g} (use quat_normalize)",
        )
    return a / n[..., None]


def quat_normalize(q: ArrayLike) -> FloatArray:
    """Scale quaternions to unit length.

    Args:
        q: Quaternions ``(w, x, y, z)``, shape ``(..., 4)``, any non-zero length.

    Returns:
        Unit quaternions, shape ``(..., 4)``.

    Raises:
        InputError: if ``q`` has the wrong shape, is not finite or has zero length.
    """
    a = _as_array(q, "q", (4,))
    n = np.linalg.norm(a, axis=-1)
    if np.any(n < 1e-300):
        idx = tuple(int(i) for i in np.argwhere(n < 1e-300)[0]) if n.ndim else ()
        raise InputError("q", f"zero quaternion{_where(idx)} has no direction")
    return a / n[..., None]


def quat_to_rotation(q: ArrayLike) -> FloatArray:
    """Rotation matrix of a unit quaternion.

    Args:
        q: Unit quaternions ``(w, x, y, z)``, shape ``(..., 4)``.

    Returns:
        ``R``, shape ``(..., 3, 3)``.

    Raises:
        InputError: if ``q`` has the wrong shape, is not finite or is not unit
            (``|‖q‖ - 1| > 1e-6``).
    """
    a = _as_unit_quat(q, "q")
    w, x, y, z = (a[..., i] for i in range(4))
    R = np.empty(a.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[..., 0, 1] = 2.0 * (x * y - w * z)
    R[..., 0, 2] = 2.0 * (x * z + w * y)
    R[..., 1, 0] = 2.0 * (x * y + w * z)
    R[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[..., 1, 2] = 2.0 * (y * z - w * x)
    R[..., 2, 0] = 2.0 * (x * z - w * y)
    R[..., 2, 1] = 2.0 * (y * z + w * x)
    R[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


def rotation_to_quat(R: ArrayLike) -> FloatArray:
    """Unit quaternion of a rotation, by Shepperd's method; canonical ``w >= 0``.

    Shepperd's method takes the square root of the largest of ``4w², 4x², 4y², 4z²``
    (read from the trace and the diagonal) and the other components from off-diagonal
    sums and differences divided by it, so no division is by less than ``1/2``: accurate
    for every rotation, including half turns where ``w = 0``. The result is then flipped to
    ``w >= 0``; for exact half turns (``w`` exactly 0) the largest vector component comes out
    positive, while for ``w`` at rounding level the sign of the vector part follows ``w``'s.

    Args:
        R: Rotations, shape ``(..., 3, 3)``.

    Returns:
        ``q = (w, x, y, z)``, shape ``(..., 4)``, unit, ``w >= 0``.

    Raises:
        InputError: if ``R`` has the wrong shape, is not finite or is not a rotation
            (``max |RᵀR - I| > 1e-6`` or ``det R <= 0``).
    """
    M = _as_rotation(R, "R")
    r00, r01, r02 = M[..., 0, 0], M[..., 0, 1], M[..., 0, 2]
    r10, r11, r12 = M[..., 1, 0], M[..., 1, 1], M[..., 1, 2]
    r20, r21, r22 = M[..., 2, 0], M[..., 2, 1], M[..., 2, 2]
    tr = r00 + r11 + r22
    # The four squared magnitudes (times 4); the largest one is >= 1 for a rotation.
    big = np.stack(
        [1.0 + tr, 1.0 + r00 - r11 - r22, 1.0 - r00 + r11 - r22, 1.0 - r00 - r11 + r22],
        axis=-1,
    )
    k = np.argmax(big, axis=-1)
    s = np.sqrt(np.maximum(np.take_along_axis(big, k[..., None], axis=-1)[..., 0], 1e-300))
    inv4 = 0.5 / s  # 1 / (4 * component), as component = s / 2
    d21, d02, d10 = r21 - r12, r02 - r20, r10 - r01
    s01, s02, s12 = r01 + r10, r02 + r20, r12 + r21
    cand = np.stack(
        [
            np.stack([0.5 * s, d21 * inv4, d02 * inv4, d10 * inv4], axis=-1),
            np.stack([d21 * inv4, 0.5 * s, s01 * inv4, s02 * inv4], axis=-1),
            np.stack([d02 * inv4, s01 * inv4, 0.5 * s, s12 * inv4], axis=-1),
            np.stack([d10 * inv4, s02 * inv4, s12 * inv4, 0.5 * s], axis=-1),
        ],
        axis=-2,
    )
    q = np.take_along_axis(cand, k[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0.0, -q, q)


def quat_multiply(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Hamilton product ``q1 ⊗ q2``: the rotation ``R(q1) @ R(q2)``.

    Args:
        q1: Quaternions ``(w, x, y, z)``, shape ``(..., 4)``.
        q2: Quaternions ``(w, x, y, z)``, shape ``(..., 4)``; batch broadcasts with ``q1``.

    Returns:
        Products, shape ``(..., 4)`` (not re-normalised).

    Raises:
        InputError: if a shape is wrong, a value is not finite or the batches do not
            broadcast.
    """
    a = _as_array(q1, "q1", (4,))
    b = _as_array(q2, "q2", (4,))
    try:
        np.broadcast_shapes(a.shape, b.shape)
    except ValueError as exc:
        raise InputError(
            "q1, q2", f"batch shapes {a.shape[:-1]} and {b.shape[:-1]} do not broadcast"
        ) from exc
    w1, x1, y1, z1 = (a[..., i] for i in range(4))
    w2, x2, y2, z2 = (b[..., i] for i in range(4))
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )


def quat_conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``(w, -x, -y, -z)``: the inverse rotation for a unit quaternion.

    Args:
        q: Quaternions ``(w, x, y, z)``, shape ``(..., 4)``.

    Returns:
        Conjugates, shape ``(..., 4)``.

    Raises:
        InputError: if ``q`` has the wrong shape or is not finite.
    """
    a = _as_array(q, "q", (4,))
    return a * np.array([1.0, -1.0, -1.0, -1.0])


def quat_slerp(q0: ArrayLike, q1: ArrayLike, s: ArrayLike) -> FloatArray:
    """Spherical linear interpolation along the shortest arc.

    ``q1`` is replaced by ``-q1`` when ``q0 · q1 < 0`` (same rotation, shorter arc), so the
    half-angle ``Ω`` between them is in ``[0, π/2]``. It is computed as
    ``2 atan2(‖q1 - q0‖, ‖q1 + q0‖)``, accurate also for nearly equal quaternions, and the
    weights ``sin((1-s)Ω)/sin Ω`` and ``sin(sΩ)/sin Ω`` are evaluated as ratios of ``sinc``
    so that ``Ω → 0`` degrades smoothly to linear interpolation instead of 0/0.

    Args:
        q0: Start unit quaternions ``(w, x, y, z)``, shape ``(..., 4)``.
        q1: End unit quaternions, shape ``(..., 4)``; batch broadcasts with ``q0``.
        s: Interpolation parameter, a scalar or shape ``(...)`` broadcasting with the
            quaternion batch: 0 gives ``q0``, 1 gives ``±q1``; values outside ``[0, 1]``
            extrapolate along the same great circle.

    Returns:
        Unit quaternions, shape: the broadcast batch shape plus ``(4,)``.

    Raises:
        InputError: if a shape is wrong, a value is not finite, a quaternion is not unit
            (``|‖q‖ - 1| > 1e-6``) or the batches do not broadcast.
    """
    a = _as_unit_quat(q0, "q0")
    b = _as_unit_quat(q1, "q1")
    t = _as_array(s, "s")
    try:
        batch = np.broadcast_shapes(a.shape[:-1], b.shape[:-1], t.shape)
    except ValueError as exc:
        raise InputError(
            "q0, q1, s",
            f"batch shapes {a.shape[:-1]}, {b.shape[:-1]} and {t.shape} do not broadcast",
        ) from exc
    b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0.0, -b, b)
    omega = 2.0 * np.arctan2(
        np.linalg.norm(b - a, axis=-1), np.linalg.norm(b + a, axis=-1)
    )  # angle between the 4-vectors, in [0, π/2]
    # sin(k Ω) / sin(Ω) = k sinc(kΩ) / sinc(Ω), np.sinc(x) = sin(πx)/(πx); sinc(Ω) >= 2/π.
    den = np.sinc(omega / np.pi)
    w0 = (1.0 - t) * np.sinc((1.0 - t) * omega / np.pi) / den
    w1 = t * np.sinc(t * omega / np.pi) / den
    q = w0[..., None] * a + w1[..., None] * b
    q = np.broadcast_to(q, batch + (4,))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_from_xyzw(q_xyzw: ArrayLike) -> FloatArray:
    """Reorder scalar-last ``(x, y, z, w)`` quaternions (URDF 1.1, ROS, scipy) to ``(w, x, y, z)``.

    Args:
        q_xyzw: Quaternions ``(x, y, z, w)``, shape ``(..., 4)``.

    Returns:
        The same quaternions as ``(w, x, y, z)``, shape ``(..., 4)``.

    Raises:
        InputError: if the shape is wrong or a value is not finite.
    """
    a = _as_array(q_xyzw, "q_xyzw", (4,))
    return np.concatenate([a[..., 3:], a[..., :3]], axis=-1)


def quat_to_xyzw(q: ArrayLike) -> FloatArray:
    """Reorder ``(w, x, y, z)`` quaternions to scalar-last ``(x, y, z, w)``.

    Args:
        q: Quaternions ``(w, x, y, z)``, shape ``(..., 4)``.

    Returns:
        The same quaternions as ``(x, y, z, w)``, shape ``(..., 4)``.

    Raises:
        InputError: if the shape is wrong or a value is not finite.
    """
    a = _as_array(q, "q", (4,))
    return np.concatenate([a[..., 1:], a[..., :1]], axis=-1)
