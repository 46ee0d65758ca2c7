"""Argument checks shared across packages."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._errors import InputError

__all__ = ["as_pose"]


def as_pose(T: ArrayLike, argument: str) -> NDArray[np.float64]:
    """A float64 copy of a rigid transform, shape (4, 4), or an InputError naming ``argument``.

    The rotation part must be orthonormal with det +1 (to 1e-9) and the last row exactly
    ``[0, 0, 0, 1]``.
    """
    try:
        arr = np.array(T, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(argument, f"not an array of numbers ({exc})") from None
    if arr.shape != (4, 4):
        raise InputError(argument, f"expected a (4, 4) homogeneous transform, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(argument, "non-finite entries")
    R = arr[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
        raise InputError(argument, "rotation part is not orthonormal with det +1")
    if np.abs(arr[3] - [0, 0, 0, 1]).max() > 0:
        raise InputError(argument, "last row must be [0, 0, 0, 1]")
    return arr
