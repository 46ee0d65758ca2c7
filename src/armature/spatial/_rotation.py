"""Elementary rotations, rotation checks and the input validation shared by ``spatial``.

Every function takes a leading batch axis: a rotation argument may be ``(3, 3)`` or
``(..., 3, 3)`` and the result carries the same leading shape. Angles are in radians.

The private ``_`` helpers here are the one place where ``spatial`` turns arguments into
float64 arrays and raises :class:`~armature._errors.InputError`; the other modules import them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError

__all__ = [
    "ORTHONORMAL_TOL",
    "is_rotation",
    "normalize_rotation",
    "rotx",
    "roty",
    "rotz",
]

#: Largest ``max |RᵀR - I|`` that functions which *need* a rotation accept. Loose enough for
#: float32 round trips and hand-typed matrices, tight enough to catch a scaled or sheared
#: matrix. Use :func:`normalize_rotation` to repair a drifting rotation first.
ORTHONORMAL_TOL = 1e-6

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------------------------
# validation helpers (private, shared by the spatial modules)
# --------------------------------------------------------------------------------------------


def _where(index: tuple[int, ...]) -> str:
    return f" at batch index {index}" if index else ""


def _as_array(x: ArrayLike, name: str, trailing: tuple[int, ...] = ()) -> FloatArray:
    """Convert ``x`` to a finite float64 array whose shape ends in ``trailing``.

    Raises:
        InputError: if ``x`` is not numeric, has the wrong trailing shape or is not finite.
    """
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(name, f"expected a numeric array, got {type(x).__name__}") from exc
    n = len(trailing)
    if a.ndim < n or a.shape[a.ndim - n :] != trailing:
        want = "(..., " + ", ".join(str(t) for t in trailing) + ")" if n else "any shape"
        raise InputError(name, f"expected shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise InputError(name, f"non-finite value at index {tuple(int(i) for i in bad)}")
    return a


def _orthonormality_error(R: FloatArray) -> FloatArray:
    """``max |RᵀR - I|`` over the last two axes, shape ``(...)``."""
    E = np.swapaxes(R, -1, -2) @ R - np.eye(3)
    return np.max(np.abs(E), axis=(-2, -1))


def _check_rotation(R: FloatArray, name: str, tol: float = ORTHONORMAL_TOL) -> None:
    """Raise if any matrix of the (already validated) batch ``R`` is not a proper rotation.

    Raises:
        InputError: naming the first offending batch index and the broken bound.
    """
    err = _orthonormality_error(R)
    bad = err > tol
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0]) if bad.ndim else ()
        raise InputError(
            name,
            f"not orthonormal{_where(idx)}: max |RᵀR - I| = {float(err[idx]):.3g} > {tol:g}"
            " (use normalize_rotation to repair drift)",
        )
    det = np.linalg.det(R)
    neg = det <= 0
    if np.any(neg):
        idx = tuple(int(i) for i in np.argwhere(neg)[0]) if neg.ndim else ()
        raise InputError(
            name, f"not a proper rotation{_where(idx)}: det = {float(det[idx]):.3g} (reflection)"
        )


def _as_rotation(R: ArrayLike, name: str, tol: float = ORTHONORMAL_TOL) -> FloatArray:
    """Validate a ``(..., 3, 3)`` rotation batch and return it as float64."""
    a = _as_array(R, name, (3, 3))
    _check_rotation(a, name, tol)
    return a


def _as_tol(tol: float, name: str = "tol") -> float:
    try:
        t = float(tol)
    except (TypeError, ValueError) as exc:
        raise InputError(name, f"expected a number, got {type(tol).__name__}") from exc
    if not np.isfinite(t) or t < 0:
        raise InputError(name, f"expected a finite value >= 0, got {t}")
    return t


# --------------------------------------------------------------------------------------------
# elementary rotations
# --------------------------------------------------------------------------------------------


def _axis_rotation(angle: ArrayLike, axis: int, name: str) -> FloatArray:
    a = _as_array(angle, name)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rotx(angle: ArrayLike) -> FloatArray:
    """Rotation about the x axis.

    Args:
        angle: Rotation angle [rad], a scalar or shape ``(...)``.

    Returns:
        ``R``, shape ``(..., 3, 3)``: ``[[1, 0, 0], [0, c, -s], [0, s, c]]``.

    Raises:
        InputError: if ``angle`` is not numeric or not finite.
    """
    return _axis_rotation(angle, 0, "angle")


def roty(angle: ArrayLike) -> FloatArray:
    """Rotation about the y axis.

    Args:
        angle: Rotation angle [rad], a scalar or shape ``(...)``.

    Returns:
        ``R``, shape ``(..., 3, 3)``: ``[[c, 0, s], [0, 1, 0], [-s, 0, c]]``.

    Raises:
        InputError: if ``angle`` is not numeric or not finite.
    """
    return _axis_rotation(angle, 1, "angle")


def rotz(angle: ArrayLike) -> FloatArray:
    """Rotation about the z axis.

    Args:
        angle: Rotation angle [rad], a scalar or shape ``(...)``.

    Returns:
        ``R``, shape ``(..., 3, 3)``: ``[[c, -s, 0], [s, c, 0], [0, 0, 1]]``.

    Raises:
        InputError: if ``angle`` is not numeric or not finite.
    """
    return _axis_rotation(angle, 2, "angle")


# --------------------------------------------------------------------------------------------
# checks and repair
# --------------------------------------------------------------------------------------------


def is_rotation(R: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
    """Whether ``R`` is a proper rotation matrix (orthonormal, determinant +1).

    A predicate: non-finite matrices give ``False`` rather than an error.

    Args:
        R: Candidate matrices, shape ``(..., 3, 3)``.
        tol: Largest accepted ``max |RᵀR - I|`` (dimensionless).

    Returns:
        Boolean array of shape ``(...)`` (a 0-d array for a single matrix).

    Raises:
        InputError: if ``R`` does not have shape ``(..., 3, 3)`` or ``tol`` is negative.
    """
    t = _as_tol(tol)
    try:
        a = np.asarray(R, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError("R", f"expected a numeric array, got {type(R).__name__}") from exc
    if a.ndim < 2 or a.shape[-2:] != (3, 3):
        raise InputError("R", f"expected shape (..., 3, 3), got {a.shape}")
    finite = np.all(np.isfinite(a), axis=(-2, -1))
    safe = np.where(finite[..., None, None], a, 0.0)
    with np.errstate(invalid="ignore"):
        ok = (_orthonormality_error(safe) <= t) & (np.linalg.det(safe) > 0)
    return np.asarray(ok & finite)


def normalize_rotation(R: ArrayLike) -> FloatArray:
    """The rotation nearest to ``R`` in the Frobenius norm (orthogonal Procrustes, via SVD).

    Use it to repair a rotation that drifted through repeated products. With
    ``R = U S Vᵀ`` the result is ``U diag(1, 1, det(U Vᵀ)) Vᵀ``, so a matrix with negative
    determinant maps to the nearest *proper* rotation, not to a reflection.

    Args:
        R: Matrices, shape ``(..., 3, 3)``; they need not be orthonormal.

    Returns:
        Rotation matrices, shape ``(..., 3, 3)``.

    Raises:
        InputError: if ``R`` has the wrong shape or is not finite.
    """
    a = _as_array(R, "R", (3, 3))
    U, _, Vt = np.linalg.svd(a)
    d = np.sign(np.linalg.det(U @ Vt))
    d = np.where(d == 0, 1.0, d)  # a rank-deficient input: any sign is as near
    U = U.copy()
    U[..., :, 2] *= d[..., None]
    return U @ Vt
