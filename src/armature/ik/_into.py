"""One closed-form IK into the caller's array: the control loop's per-cycle form of ``ik``.

``robot.ik(T, q0=q)`` on its fast path (one float64 pose, a 6R closed form, default
tolerances) calls the family's ``nearest`` kernel and wraps its answer in an
:class:`~armature.ik.IKResult` (a fresh array made read-only, the status and reason looked
up): about half of a ~10 µs call, every Cartesian cycle. :func:`ik_into` calls the same
kernel with the same arguments into a buffer the caller keeps, and answers only where
``ik`` would have succeeded; every other case (no closed form, bad input, a pose above
tolerance, one the closed form gives up on, which ``ik`` hands to the numeric solver) is
the caller's to send through ``robot.ik``, whose result is then the same as always.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armature.ik._closed import entry_of
from armature.ik._layout import NEAREST_EXTRA
from armature.model._robot import Robot

__all__ = ["ik_buffer", "ik_into"]

_TOL = 1e-6  # [m], [rad]: ik's default tol_pos and tol_rot
_EPS = 1e-9  # the tolerance ik passes the kernel
_NEAREST: dict[int, object] = {}  # a family's nearest kernel entry, by kind


def ik_buffer(robot: Robot) -> NDArray[np.float64]:
    """A buffer for :func:`ik_into`: shape (dof + the kernel's extra outputs,)."""
    return np.empty(robot.dof + NEAREST_EXTRA)


def ik_into(
    robot: Robot, T: NDArray[np.float64], q0: NDArray[np.float64], out: NDArray[np.float64]
) -> bool:
    """The closed-form solution nearest ``q0`` into ``out[:dof]``, where ``ik`` succeeds.

    True exactly when ``robot.ik(T, q0=q0)`` would return a successful closed-form result
    (status solved or singular), its ``q`` then equal to ``out[:dof]`` bit for bit (the
    same kernel, the same arguments). False: ask ``robot.ik`` (``out`` holds nothing).

    Args:
        robot: A robot.
        T: Target pose ``T_world_tool``, float64 (4, 4), C-contiguous.
        q0: Reference joints [rad | m], float64 (dof,).
        out: A buffer from :func:`ik_buffer`, written.
    """
    from armature.ik._numeric import _fast

    if not (
        T.__class__ is np.ndarray
        and T.dtype == np.float64
        and T.shape == (4, 4)
        and q0.__class__ is np.ndarray
        and q0.dtype == np.float64
        and q0.shape == robot._qshape
    ):
        return False  # what ik's fast path would not take either
    got = robot._derived.get("ik.fast")
    sv, _ = _fast(robot) if got is None else got
    if sv is None:
        return False
    f = _NEAREST.get(sv.kind)
    if f is None:
        f = _NEAREST[sv.kind] = entry_of(sv.kind, "nearest")
    ep, er, _code, found, _nraw, _sing, _proof = f(sv.blob, T, q0, _EPS, out)  # type: ignore[operator]
    return bool(found > 0 and ep <= _TOL and er <= _TOL)
