"""Homogeneous transforms: building, splitting, inverting and applying ``(4, 4)`` poses.

``T_a_b`` is the pose of frame ``b`` in frame ``a``: its rotation columns are ``b``'s axes in
``a``'s coordinates and its translation is ``b``'s origin in ``a``. Then
``T_a_b @ T_b_c == T_a_c`` and ``T_a_b @ p_b == p_a`` for homogeneous points. All functions
accept a leading batch axis. Lengths are in metres, angles in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError

from ._rotation import (
    ORTHONORMAL_TOL,
    _as_array,
    _as_tol,
    _axis_rotation,
    _check_rotation,
    _where,
    is_rotation,
    normalize_rotation,
)

__all__ = [
    "inv",
    "is_transform",
    "normalize_transform",
    "pos_of",
    "rot_of",
    "transform",
    "transform_points",
    "transl",
    "trotx",
    "troty",
    "trotz",
]

FloatArray = NDArray[np.float64]

_BOTTOM = np.array([0.0, 0.0, 0.0, 1.0])


def _check_bottom_row(T: FloatArray, name: str, tol: float = ORTHONORMAL_TOL) -> None:
    err = np.max(np.abs(T[..., 3, :] - _BOTTOM), axis=-1)
    bad = err > tol
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0]) if bad.ndim else ()
        raise InputError(
            name,
            f"bottom row is not [0, 0, 0, 1]{_where(idx)}: got {T[idx][3].tolist()}",
        )


def _as_transform(T: ArrayLike, name: str, tol: float = ORTHONORMAL_TOL) -> FloatArray:
    """Validate a ``(..., 4, 4)`` rigid-transform batch and return it as float64."""
    a = _as_array(T, name, (4, 4))
    _check_bottom_row(a, name, tol)
    _check_rotation(a[..., :3, :3], name, tol)
    return a


def _embed(R: FloatArray) -> FloatArray:
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., 3, 3] = 1.0
    return T


def _inv_rigid(T: FloatArray) -> FloatArray:
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros_like(T)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -(Rt @ T[..., :3, 3, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def trotx(angle: ArrayLike) -> FloatArray:
    """Pure rotation about x as a homogeneous transform.

    Args:
        angle: Rotation angle [rad], a scalar or shape ``(...)``.

    Returns:
        ``T``, shape ``(..., 4, 4)``, with ``rotx(angle)`` as rotation and zero translation.

    Raises:
        InputError: if ``angle`` is not numeric or not finite.
    """
    return _embed(_axis_rotation(angle, 0, "angle"))


def troty(angle: ArrayLike) -> FloatArray:
    """Pure rotation about y as a homogeneous transform.

    Args:
        angle: Rotation angle [rad], a scalar or shape ``(...)``.

    Returns:
        ``T``, shape ``(..., 4, 4)``, with ``roty(angle)`` as rotation and zero translation.

    Raises:
        InputError: if ``angle`` is not numeric or not finite.
    """
    return _embed(_axis_rotation(angle, 1, "angle"))


def trotz(angle: ArrayLike) -> FloatArray:
    """Pure rotation about z as a homogeneous transform.

    Args:
        angle: Rotation angle [rad], a scalar or shape ``(...)``.

    Returns:
        ``T``, shape ``(..., 4, 4)``, with ``rotz(angle)`` as rotation and zero translation.

    Raises:
        InputError: if ``angle`` is not numeric or not finite.
    """
    return _embed(_axis_rotation(angle, 2, "angle"))


def transl(x: ArrayLike, y: ArrayLike, z: ArrayLike) -> FloatArray:
    """Pure translation by ``(x, y, z)``.

    One meaning only: three coordinates in, a transform out. To read the translation of a
    transform use :func:`pos_of`; to build from a vector ``p`` use ``transform(np.eye(3), p)``.

    Args:
        x: Translation along x [m], a scalar or an array.
        y: Translation along y [m]; broadcast against ``x`` and ``z``.
        z: Translation along z [m]; broadcast against ``x`` and ``y``.

    Returns:
        ``T``, shape ``(..., 4, 4)`` where ``...`` is the broadcast shape of the arguments.

    Raises:
        InputError: if an argument is not numeric or not finite, or they do not broadcast.
    """
    xs = [_as_array(v, n) for v, n in ((x, "x"), (y, "y"), (z, "z"))]
    try:
        xs = list(np.broadcast_arrays(*xs))
    except ValueError as exc:
        shapes = ", ".join(str(v.shape) for v in xs)
        raise InputError("x, y, z", f"shapes {shapes} do not broadcast") from exc
    T = _embed(np.broadcast_to(np.eye(3), xs[0].shape + (3, 3)))
    for k, v in enumerate(xs):
        T[..., k, 3] = v
    return T


def transform(R: ArrayLike, p: ArrayLike) -> FloatArray:
    """Build the homogeneous transform ``[[R, p], [0, 1]]``.

    Args:
        R: Rotation ``R_a_b``, shape ``(..., 3, 3)``.
        p: Translation ``p_a_b`` (origin of ``b`` in ``a``) [m], shape ``(..., 3)``; the
            batch shapes of ``R`` and ``p`` broadcast.

    Returns:
        ``T_a_b``, shape ``(..., 4, 4)``.

    Raises:
        InputError: if a shape is wrong, a value is not finite, ``R`` is not a rotation
            (``max |RᵀR - I| > 1e-6`` or ``det R <= 0``) or the batch shapes do not broadcast.
    """
    Ra = _as_array(R, "R", (3, 3))
    _check_rotation(Ra, "R")
    pa = _as_array(p, "p", (3,))
    try:
        batch = np.broadcast_shapes(Ra.shape[:-2], pa.shape[:-1])
    except ValueError as exc:
        raise InputError(
            "R, p", f"batch shapes {Ra.shape[:-2]} and {pa.shape[:-1]} do not broadcast"
        ) from exc
    T = np.zeros(batch + (4, 4))
    T[..., :3, :3] = Ra
    T[..., :3, 3] = pa
    T[..., 3, 3] = 1.0
    return T


def rot_of(T: ArrayLike) -> FloatArray:
    """The rotation block of a transform.

    Args:
        T: ``T_a_b``, shape ``(..., 4, 4)``.

    Returns:
        ``R_a_b``, shape ``(..., 3, 3)`` (a copy).

    Raises:
        InputError: if ``T`` has the wrong shape or is not finite.
    """
    return _as_array(T, "T", (4, 4))[..., :3, :3].copy()


def pos_of(T: ArrayLike) -> FloatArray:
    """The translation of a transform.

    Args:
        T: ``T_a_b``, shape ``(..., 4, 4)``.

    Returns:
        ``p_a_b`` [m], shape ``(..., 3)`` (a copy).

    Raises:
        InputError: if ``T`` has the wrong shape or is not finite.
    """
    return _as_array(T, "T", (4, 4))[..., :3, 3].copy()


def inv(T: ArrayLike) -> FloatArray:
    """Rigid inverse ``[[Rᵀ, -Rᵀp], [0, 1]]``; exact and cheaper than a general inverse.

    Args:
        T: ``T_a_b``, shape ``(..., 4, 4)``.

    Returns:
        ``T_b_a``, shape ``(..., 4, 4)``.

    Raises:
        InputError: if ``T`` has the wrong shape, is not finite, or is not rigid (bottom row
            not ``[0, 0, 0, 1]`` or rotation block off by more than ``1e-6``): the rigid
            formula would silently give a wrong answer for a general matrix.
    """
    return _inv_rigid(_as_transform(T, "T"))


def is_transform(T: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
    """Whether ``T`` is a rigid homogeneous transform.

    A predicate: non-finite matrices give ``False`` rather than an error.

    Args:
        T: Candidate matrices, shape ``(..., 4, 4)``.
        tol: Largest accepted deviation of the bottom row from ``[0, 0, 0, 1]`` and of
            ``RᵀR`` from ``I``.

    Returns:
        Boolean array of shape ``(...)``.

    Raises:
        InputError: if ``T`` does not have shape ``(..., 4, 4)`` or ``tol`` is negative.
    """
    t = _as_tol(tol)
    try:
        a = np.asarray(T, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError("T", f"expected a numeric array, got {type(T).__name__}") from exc
    if a.ndim < 2 or a.shape[-2:] != (4, 4):
        raise InputError("T", f"expected shape (..., 4, 4), got {a.shape}")
    finite = np.all(np.isfinite(a), axis=(-2, -1))
    safe = np.where(finite[..., None, None], a, 0.0)
    bottom = np.max(np.abs(safe[..., 3, :] - _BOTTOM), axis=-1) <= t
    return np.asarray(bottom & is_rotation(safe[..., :3, :3], t) & finite)


def normalize_transform(T: ArrayLike) -> FloatArray:
    """Repair a drifting transform: nearest rotation block, exact ``[0, 0, 0, 1]`` bottom row.

    Args:
        T: Matrices, shape ``(..., 4, 4)``; the rotation block need not be orthonormal.

    Returns:
        Rigid transforms, shape ``(..., 4, 4)``, with the same translation.

    Raises:
        InputError: if ``T`` has the wrong shape or is not finite.
    """
    a = _as_array(T, "T", (4, 4))
    out = _embed(normalize_rotation(a[..., :3, :3]))
    out[..., :3, 3] = a[..., :3, 3]
    return out


def transform_points(T: ArrayLike, points: ArrayLike) -> FloatArray:
    """Apply ``T_a_b`` to points given in frame ``b``: ``p_a = R p_b + t``.

    Args:
        T: ``T_a_b``, shape ``(..., 4, 4)``.
        points: ``p_b`` [m], shape ``(..., 3)``; the batch shapes of ``T`` and ``points``
            broadcast (e.g. one ``(4, 4)`` with ``(N, 3)`` points).

    Returns:
        ``p_a`` [m], shape: the broadcast batch shape plus ``(3,)``.

    Raises:
        InputError: if a shape is wrong, a value is not finite or the batches do not
            broadcast.
    """
    a = _as_array(T, "T", (4, 4))
    p = _as_array(points, "points", (3,))
    try:
        np.broadcast_shapes(a.shape[:-2], p.shape[:-1])
    except ValueError as exc:
        raise InputError(
            "T, points", f"batch shapes {a.shape[:-2]} and {p.shape[:-1]} do not broadcast"
        ) from exc
    return (a[..., :3, :3] @ p[..., None])[..., 0] + a[..., :3, 3]
