"""Time scaling of a :class:`CartesianPath`'s arc length: ``s(t)`` under Cartesian limits.

``"trapezoid"`` (LSPB) and ``"quintic"`` in closed form; ``"jerk"`` by ruckig on the path
parameter (one degree of freedom): the time-optimal seven-segment s(t), piecewise cubic.
On circular pieces the total acceleration ``√(s̈² + (ṡ²/r)²)`` is kept within ``a_max``
by capping the cruise speed at ``√(a_max·r/√2)`` and the tangential acceleration at
``a_max/√2``; with angular limits, the speed and acceleration are capped by the path's
largest orientation change per metre.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armature._errors import LimitError
from armature.trajectory._cartesian_path import CartesianPath
from armature.trajectory._jerk import ruckig_pieces, ruckig_plan
from armature.trajectory._profiles import (
    lspb_coefficients,
    min_time_jerk,
    min_time_quintic,
    min_time_trapezoid,
    quintic_coefficients,
)

__all__ = ["eval_scalar", "path_timing"]

FloatArray = NDArray[np.float64]


def path_timing(
    geo: CartesianPath,
    v_max: float,
    a_max: float,
    j_max: float,
    omega_max: float | None,
    alpha_max: float | None,
    profile: str,
    duration: float | None,
) -> tuple[FloatArray, FloatArray]:
    """Time scaling of arc length.

    Args:
        geo: The path.
        v_max: Tool speed limit [m/s].
        a_max: Tool acceleration limit [m/s²].
        j_max: Tool jerk limit [m/s³] (``"jerk"``).
        omega_max: Tool angular speed limit [rad/s], or ``None``.
        alpha_max: Tool angular acceleration limit [rad/s²], or ``None``.
        profile: ``"trapezoid"``, ``"quintic"`` or ``"jerk"``.
        duration: Duration [s], or ``None`` for the minimum.

    Returns:
        ``(breaks, coefs)`` of s(t): shapes (P + 1,) and (P, n + 1), ascending powers.

    Raises:
        LimitError: ``duration`` is shorter than the limits allow.
    """
    L = geo.length
    v, a, j = v_max, a_max, j_max
    if np.isfinite(geo.min_radius):
        v = min(v, float(np.sqrt(a_max * geo.min_radius / np.sqrt(2.0))))
        a = a_max / np.sqrt(2.0)
    rate = float(geo.angle_rates.max()) if geo.angle_rates.size else 0.0
    if rate > 0:
        if omega_max is not None:
            v = min(v, omega_max / rate)
        if alpha_max is not None:
            a = min(a, alpha_max / rate)
    if profile == "trapezoid":
        T = float(min_time_trapezoid(L, v, a))
    elif profile == "jerk":
        T = float(min_time_jerk(L, v, a, j))
    else:
        T = float(min_time_quintic(L, v, a))
    if duration is not None:
        if duration < T * (1 - 1e-12):
            raise LimitError(
                f"duration {duration:.6g} s is shorter than the Cartesian limits allow ({T:.6g} s)",
                quantity="duration",
                value=float(duration),
                limit=T,
            )
        T = float(duration)
    if profile == "trapezoid":
        return lspb_coefficients(0.0, L, v, a, T)
    if profile == "jerk":
        z = np.zeros(1)
        rt = ruckig_plan(z, np.array([L]), z, z, z, z, np.array([v]), np.array([a]),
                         np.array([j]), min_duration=None if duration is None else T,
                         names=("path",))  # fmt: skip
        br, cf = ruckig_pieces(rt, (np.array([L]), z, z), from_rest=True)
        return br, np.ascontiguousarray(cf[:, :, 0])
    c = quintic_coefficients([0.0], [L], [0.0], [0.0], [0.0], [0.0], T)[:, 0]
    return np.array([0.0, T]), c[None, :]


def eval_scalar(br: FloatArray, cf: FloatArray, t: FloatArray) -> tuple[FloatArray, ...]:
    """``s, ṡ, s̈`` of a scalar piecewise polynomial at times t, each shape (N,)."""
    idx = np.clip(np.searchsorted(br, t, side="right") - 1, 0, len(br) - 2)
    tau = t - br[idx]
    c = cf[idx]
    n = c.shape[1]
    s = np.zeros_like(tau)
    sd = np.zeros_like(tau)
    sdd = np.zeros_like(tau)
    for m in range(n - 1, -1, -1):  # Horner, with the first two derivatives
        sdd = sdd * tau + 2.0 * sd
        sd = sd * tau + s
        s = s * tau + c[:, m]
    return s, sd, sdd
