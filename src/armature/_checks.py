"""Argument checks shared across packages: the one rule for what a pose is.

A pose (rigid transform) is a ``(4, 4)`` array of finite numbers whose rotation block R
satisfies ``max |RᵀR − I| ≤ ORTHONORMAL_TOL`` and ``det R > 0``, and whose last row is
``[0, 0, 0, 1]`` to within ``LAST_ROW_TOL`` (each entry, max-abs). Both tolerances are
``1e-6``, the one of :mod:`armature.spatial` (``am.spatial.ORTHONORMAL_TOL``).

Why 1e-6. A pose computed in float64 — FK, products, inverses, exp — is orthonormal to
about ``1e-16 · n`` after ``n`` products (a thousand random rotations multiplied: 1e-14),
and its last row is exact (``0·x + 1·1`` rounds to nothing), so computed poses pass with
eight orders of margin. A pose stored as float32 (errors ~6e-8) passes, and so does any
pose typed or pasted to 7 decimals (error ≤ 1.7e-7). The bound is no looser because the
IK's default rotation tolerance is also 1e-6 rad: no rotation is closer than about half
the orthonormality error to a matrix that is not one, so a looser rule would accept
targets the solvers then report as unreachable. A pose rounded to 6 decimals (error up to
1.7e-6; about one in five random rotations over 1e-6) is refused with the measured error;
:func:`armature.spatial.normalize_rotation` repairs it (the nearest rotation). A 1 %
scale, a reflection, a transposed pose or a NaN are refused, each with its own reason.

Every function that takes a pose applies this rule, through :func:`pose_problem` (the
reason, or ``None``), :func:`as_pose` / :func:`as_poses` / :func:`check_pose` (an
:class:`~armature._errors.InputError` naming the argument): ``Robot.with_tool`` /
``with_base``, ``ik``, ``ik_all``, the Cartesian planners, the control layer's
``Transform`` values and ``attach(base=, tool=)`` (``control._scalar.pose_problem``
delegates here), and the viewer's ``add_robot(base=)`` and ``solve_ik``. The closed-form
IK kernel applies its compiled twin (:func:`armature.ik._kernels.pose_status`), held to
the same verdicts by the tests.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError
from armature.spatial._rotation import ORTHONORMAL_TOL

__all__ = [
    "LAST_ROW_TOL",
    "ORTHONORMAL_TOL",
    "as_pose",
    "as_poses",
    "check_pose",
    "pose_problem",
]

#: Largest deviation of the last row from ``[0, 0, 0, 1]`` accepted (as spatial's).
LAST_ROW_TOL = ORTHONORMAL_TOL

_ndarray = np.ndarray
_F64 = np.dtype(np.float64)
_EYE3 = np.eye(3)
_LAST = np.array([0.0, 0.0, 0.0, 1.0])
_FEW = 8  # up to this many poses, the scalar check per pose beats the vectorised one


def as_pose(T: ArrayLike, argument: str) -> NDArray[np.float64]:
    """A float64 copy of one pose, shape (4, 4), checked by the module's rule.

    Args:
        T: The pose, shape (4, 4) [m for the translation].
        argument: The caller's argument name, for the error message.

    Returns:
        ``T`` as a new C-contiguous float64 array.

    Raises:
        InputError: Naming ``argument``: not numbers, wrong shape, non-finite entries,
            rotation block not orthonormal with det +1, or last row not [0, 0, 0, 1].
    """
    if T.__class__ is _ndarray and T.dtype is _F64:  # type: ignore[union-attr]
        arr = T.copy()  # type: ignore[union-attr]
    else:
        try:
            arr = np.array(T, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InputError(argument, f"not an array of numbers ({exc})") from None
    check_pose(arr, argument)
    return arr


def check_pose(arr: NDArray[np.float64], argument: str) -> None:
    """:func:`as_pose`'s rule on a float64 array, without a copy (for hot paths).

    Raises:
        InputError: As :func:`as_pose`.
    """
    if arr.shape != (4, 4):
        raise InputError(argument, f"expected a (4, 4) homogeneous transform, got {arr.shape}")
    if not _is_pose(arr):
        _diagnose(arr[None], argument, 0)


def pose_problem(T: ArrayLike) -> str | None:
    """Why ``T`` is not a pose by the module's rule (a message), or ``None`` when it is one.

    For callers that raise their own error type or report the reason elsewhere (the
    control loop's functional transforms); the others use :func:`as_pose`.

    Args:
        T: Candidate pose: anything array-like (only a (4, 4) array of numbers can pass).

    Returns:
        ``None`` for a pose; else the reason, the text of :func:`as_pose`'s error.
    """
    if T.__class__ is not _ndarray:
        try:
            T = np.asarray(T, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            return f"not an array of numbers ({exc})"
    if T.shape != (4, 4):  # type: ignore[union-attr]
        return f"expected a (4, 4) homogeneous transform, got {T.shape}"  # type: ignore[union-attr]
    try:
        if _is_pose(T):  # type: ignore[arg-type]
            return None
        arr = np.asarray(T, dtype=np.float64)
    except (TypeError, ValueError) as exc:  # an object or string array
        return f"not an array of numbers ({exc})"
    return _reason(arr, "")


def _is_pose(arr: NDArray[np.float64]) -> bool:
    """The rule on one (4, 4) float64 array."""
    # on Python floats: ~10x faster than the numpy expression for one 4x4 (measured)
    (a, b, c, x), (d, e, f, y), (g, h, i, z), (l0, l1, l2, l3) = arr.tolist()
    err = max(abs(a * a + d * d + g * g - 1.0), abs(b * b + e * e + h * h - 1.0),
              abs(c * c + f * f + i * i - 1.0), abs(a * b + d * e + g * h),
              abs(a * c + d * f + g * i), abs(b * c + e * f + h * i))  # fmt: skip
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    # a NaN or inf anywhere makes ``fin`` NaN, and every comparison with NaN fails
    fin = 0.0 * (a + b + c + d + e + f + g + h + i + x + y + z + l0 + l1 + l2 + l3)
    dev = max(abs(l0), abs(l1), abs(l2), abs(l3 - 1.0)) + fin
    return err <= ORTHONORMAL_TOL and dev <= LAST_ROW_TOL and det > 0.0


def as_poses(T: ArrayLike, argument: str) -> NDArray[np.float64]:
    """A float64 C-contiguous batch of poses, shape (N, 4, 4), each checked as :func:`as_pose`.

    Args:
        T: The poses, shape (N, 4, 4).
        argument: The caller's argument name, for the error message.

    Returns:
        ``T`` as float64 (a copy only when the input was not float64 C-contiguous).

    Raises:
        InputError: Naming ``argument`` and the first bad index.
    """
    try:
        arr = np.ascontiguousarray(T, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(argument, f"not an array of numbers ({exc})") from None
    if arr.ndim != 3 or arr.shape[1:] != (4, 4):
        raise InputError(argument, f"expected shape (N, 4, 4), got {arr.shape}")
    if arr.shape[0] == 0:
        return arr
    if arr.shape[0] <= _FEW:
        for i in range(arr.shape[0]):
            if not _is_pose(arr[i]):
                _diagnose(arr, argument, i, batch=True)
        return arr
    R = arr[:, :3, :3]
    err = np.abs(np.einsum("nki,nkj->nij", R, R) - _EYE3).max(axis=(1, 2))
    last = np.abs(arr[:, 3] - _LAST).max(axis=1)
    good = (err <= ORTHONORMAL_TOL) & (np.linalg.det(R) > 0.0) & (last <= LAST_ROW_TOL)
    bad = ~(good & np.isfinite(arr[:, :3, 3]).all(axis=1))
    if bad.any():
        _diagnose(arr, argument, int(np.flatnonzero(bad)[0]), batch=True)
    return arr


def _diagnose(arr: NDArray[np.float64], argument: str, i: int, batch: bool = False) -> None:
    """Raise the InputError for pose ``arr[i]``, saying which part breaks the rule."""
    reason = _reason(arr[i], f" at index {i}" if batch else "")
    if reason is not None:
        raise InputError(argument, reason)


def _reason(T: NDArray[np.float64], where: str) -> str | None:
    """Which part of the (4, 4) ``T`` breaks the rule (``where`` names it in a batch)."""
    if not np.isfinite(T).all():
        return f"non-finite entries{where}"
    R = T[:3, :3]
    err = float(np.abs(R.T @ R - _EYE3).max())
    if err > ORTHONORMAL_TOL:
        return (
            f"rotation part{where} is not orthonormal: max |RᵀR - I| = {err:.3g} > "
            f"{ORTHONORMAL_TOL:g} (armature.spatial.normalize_rotation gives the nearest "
            "rotation)"
        )
    det = float(np.linalg.det(R))
    if det <= 0.0:
        return (
            f"rotation part{where} is orthonormal but not a rotation: det = {det:.3g} "
            "(a reflection)"
        )
    dev = float(np.abs(T[3] - _LAST).max())
    if dev > LAST_ROW_TOL:
        return f"last row{where} must be [0, 0, 0, 1] (to {LAST_ROW_TOL:g}), got {T[3].tolist()}"
    return None
