"""Time scalings: cubic and quintic polynomials, LSPB (trapezoid), and analytic minimum times.

All functions are vectorised over joints: distances, limits and boundary values are arrays of
shape (dof,). Polynomial coefficients are in ascending powers of the local time.

Minimum times of rest-to-rest motions over a distance ``D ≥ 0`` (closed forms):

* cubic ``3τ² - 2τ³``: peaks ``1.5 D/T`` (velocity), ``6 D/T²`` (acceleration),
  ``12 D/T³`` (jerk, constant);
* quintic ``10τ³ - 15τ⁴ + 6τ⁵``: ``15 D/(8T)``, ``10 D/(√3 T²)``, ``60 D/T³``;
* trapezoid (LSPB): ``D/v + v/a`` when the cruise speed is reached (``D ≥ v²/a``), else
  ``2 √(D/a)``;
* jerk-limited (seven segments): with ``t_v(v) = v/a + a/j`` if ``v ≥ a²/j`` else
  ``2 √(v/j)`` (time to reach ``v`` from rest) and ``D(v) = v · t_v(v)`` (distance of an
  accelerate-decelerate pair peaking at ``v``): ``T = D/v + t_v(v)`` when ``D ≥ D(v)``;
  otherwise the peak velocity ``v_p`` solves ``D(v_p) = D``: ``T = 2 t_v(v_p)`` with
  ``v_p = (-a²/j + √(a⁴/j² + 4aD))/2`` when ``D ≥ 2a³/j²`` and ``T = 4 (D/(2j))^(1/3)``
  otherwise.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "cubic_coefficients",
    "lspb_coefficients",
    "min_time_cubic",
    "min_time_jerk",
    "min_time_quintic",
    "min_time_trapezoid",
    "quintic_coefficients",
]

FloatArray = NDArray[np.float64]


def _f(x: ArrayLike) -> FloatArray:
    return np.asarray(x, dtype=np.float64)


def _safe_div(num: FloatArray, den: FloatArray) -> FloatArray:
    """Divide, giving 0 where the numerator is 0 (so 0/0 and 0/inf are 0)."""
    # divide only where the numerator is non-zero; nan_to_num (which costs more than the
    # division on a few joints) only when something overflowed (inf/inf, x/0 inside a plan)
    num, den = np.broadcast_arrays(num, den)
    out = np.zeros(num.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(num, den, out=out, where=num != 0)
    if not np.isfinite(out).all():
        out = np.nan_to_num(out, nan=0.0)
    return out


def min_time_cubic(distance: ArrayLike, v_max: ArrayLike, a_max: ArrayLike) -> FloatArray:
    """Shortest rest-to-rest cubic over ``|distance|`` under velocity and acceleration limits.

    Args:
        distance: Displacements [rad | m], shape (dof,).
        v_max: Velocity limits [/s], shape (dof,) (``inf`` allowed).
        a_max: Acceleration limits [/s²], shape (dof,) (``inf`` allowed).

    Returns:
        Minimum durations [s], shape (dof,) (0 where the distance is 0).
    """
    D = np.abs(_f(distance))
    return np.maximum(1.5 * _safe_div(D, _f(v_max)), np.sqrt(6.0 * _safe_div(D, _f(a_max))))


def min_time_quintic(
    distance: ArrayLike, v_max: ArrayLike, a_max: ArrayLike, j_max: ArrayLike | None = None
) -> FloatArray:
    """Shortest rest-to-rest quintic under velocity, acceleration and (optional) jerk limits.

    Args:
        distance: Displacements [rad | m], shape (dof,).
        v_max: Velocity limits [/s], shape (dof,).
        a_max: Acceleration limits [/s²], shape (dof,).
        j_max: Jerk limits [/s³], shape (dof,), or ``None``.

    Returns:
        Minimum durations [s], shape (dof,).
    """
    D = np.abs(_f(distance))
    T = np.maximum(
        15.0 / 8.0 * _safe_div(D, _f(v_max)),
        np.sqrt(10.0 / np.sqrt(3.0) * _safe_div(D, _f(a_max))),
    )
    if j_max is not None:
        T = np.maximum(T, np.cbrt(60.0 * _safe_div(D, _f(j_max))))
    return T


def min_time_trapezoid(distance: ArrayLike, v_max: ArrayLike, a_max: ArrayLike) -> FloatArray:
    """Time-optimal rest-to-rest duration under velocity and acceleration limits (LSPB).

    Args:
        distance: Displacements [rad | m], shape (dof,).
        v_max: Velocity limits [/s], shape (dof,), > 0.
        a_max: Acceleration limits [/s²], shape (dof,), > 0.

    Returns:
        Minimum durations [s], shape (dof,).
    """
    D = np.abs(_f(distance))
    v = _f(v_max) * np.ones_like(D)
    a = _f(a_max) * np.ones_like(D)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        cruise = _safe_div(D, v) + _safe_div(v, a)
        tri = 2.0 * np.sqrt(_safe_div(D, a))
        reach = D * a >= v * v
    return np.where(D == 0, 0.0, np.where(reach, cruise, tri))


def _t_reach(v: FloatArray, a: FloatArray, j: FloatArray) -> FloatArray:
    """Time to go from rest to velocity v (and acceleration 0) under a and j limits."""
    with np.errstate(divide="ignore", invalid="ignore"):
        full = _safe_div(v, a) + _safe_div(a, j)
        short = 2.0 * np.sqrt(_safe_div(v, j))
        return np.where(v * j >= a * a, full, short)


def min_time_jerk(
    distance: ArrayLike, v_max: ArrayLike, a_max: ArrayLike, j_max: ArrayLike
) -> FloatArray:
    """Time-optimal rest-to-rest duration under velocity, acceleration and jerk limits.

    The closed form of the seven-segment profile (module docstring); what ruckig computes
    for each joint on its own (``Trajectory.independent_min_durations``).

    Args:
        distance: Displacements [rad | m], shape (dof,).
        v_max: Velocity limits [/s], shape (dof,), > 0 (``inf``: no cruise phase).
        a_max: Acceleration limits [/s²], shape (dof,), > 0 (``inf`` allowed).
        j_max: Jerk limits [/s³], shape (dof,), > 0 (``inf``: the LSPB time).

    Returns:
        Minimum durations [s], shape (dof,).
    """
    D = np.abs(_f(distance))
    v = _f(v_max) * np.ones_like(D)
    a = _f(a_max) * np.ones_like(D)
    j = _f(j_max) * np.ones_like(D)
    tv = _t_reach(v, a, j)
    # Infinite limits give the limiting cases of the same formulas (j = inf: a² / j = 0, the
    # LSPB times; a = inf: the threshold 2a³/j² is inf, the jerk-only branch; both: D / v).
    # The branches not taken may hold inf/inf = nan: computed silently, never selected.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        cruise = _safe_div(D, v) + tv
        r = _safe_div(a * a, j)
        vp = 0.5 * (-r + np.sqrt(r * r + 4.0 * a * D))
        b = 2.0 * (_safe_div(vp, a) + _safe_div(a, j))
        c = 4.0 * np.cbrt(_safe_div(D, 2.0 * j))
        T = np.where(D >= v * tv, cruise, np.where(D >= 2.0 * a**3 / j**2, b, c))
    return np.where(D == 0, 0.0, T)


def cubic_coefficients(
    q0: ArrayLike, q1: ArrayLike, v0: ArrayLike, v1: ArrayLike, duration: float
) -> FloatArray:
    """Cubic with given end positions and velocities over ``duration``.

    Args:
        q0: Start positions, shape (dof,).
        q1: End positions, shape (dof,).
        v0: Start velocities, shape (dof,).
        v1: End velocities, shape (dof,).
        duration: ``T`` [s], > 0.

    Returns:
        Coefficients of ``τ⁰ … τ³``, shape (4, dof).
    """
    q0, q1, v0, v1 = (_f(x) for x in (q0, q1, v0, v1))
    T = float(duration)
    d = q1 - q0
    c2 = (3.0 * d - (2.0 * v0 + v1) * T) / T**2
    c3 = (-2.0 * d + (v0 + v1) * T) / T**3
    return np.stack([q0, v0, c2, c3])


def quintic_coefficients(
    q0: ArrayLike,
    q1: ArrayLike,
    v0: ArrayLike,
    v1: ArrayLike,
    a0: ArrayLike,
    a1: ArrayLike,
    duration: ArrayLike,
) -> FloatArray:
    """Quintic with given end positions, velocities and accelerations over ``duration``.

    Args:
        q0: Start positions, shape (dof,) (or (K, dof) with ``duration`` shape (K,)).
        q1: End positions, same shape.
        v0: Start velocities, same shape.
        v1: End velocities, same shape.
        a0: Start accelerations, same shape.
        a1: End accelerations, same shape.
        duration: ``T`` [s], > 0, a scalar or shape (K,).

    Returns:
        Coefficients of ``τ⁰ … τ⁵``, shape (6, ...) matching ``q0``.
    """
    q0, q1, v0, v1, a0, a1 = (_f(x) for x in (q0, q1, v0, v1, a0, a1))
    T = _f(duration)
    if T.ndim:
        T = T[..., None]
    elif q0.ndim == 1 and not any(np.concatenate([v0, v1, a0, a1]).tolist()):
        # one rest-to-rest segment (the common plan): 10, -15, 6 over T³, T⁴, T⁵, with the
        # powers in Python floats (numpy's per-call cost dominates on a few joints)
        t = float(T)
        d = q1 - q0
        z = np.zeros_like(q0)
        return np.stack([q0, z, z, d * (10.0 / t**3), d * (-15.0 / t**4), d * (6.0 / t**5)])
    d = q1 - q0
    c3 = (20 * d - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
    c4 = (-30 * d + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
    c5 = (12 * d - 6 * (v1 + v0) * T + (a1 - a0) * T**2) / (2 * T**5)
    return np.stack([q0, v0, 0.5 * a0 * np.ones_like(q0), c3, c4, c5])


def lspb_coefficients(
    q0: float, q1: float, v: float, a: float, duration: float
) -> tuple[FloatArray, FloatArray]:
    """One joint's LSPB (trapezoid) from rest to rest over ``duration``, accelerating at ``a``.

    The cruise velocity is the smaller root of ``D = v_c (T - v_c / a)``: the joint uses its
    full acceleration and just the cruise speed needed to arrive at ``T`` (time
    synchronisation). ``T`` must be at least this joint's minimum time.

    Args:
        q0: Start position.
        q1: End position.
        v: Velocity limit (> 0), used only to check ``v_c ≤ v``.
        a: Acceleration used in the blends (> 0).
        duration: ``T`` [s].

    Returns:
        ``(breaks, coefs)``: piece boundaries shape (P + 1,) and coefficients shape (P, 3)
        of ``τ⁰, τ¹, τ²`` (P is 1 for a zero move, else 2 or 3).
    """
    T = float(duration)
    D = q1 - q0
    if D == 0.0:
        return np.array([0.0, T]), np.array([[q0, 0.0, 0.0]])
    s = np.sign(D)
    D = abs(D)
    # smaller root of a·tb² - a·T·tb + D = 0 in the cancellation-free form
    if np.isfinite(a):
        vc = 2.0 * D / (T + np.sqrt(max(T * T - 4.0 * D / a, 0.0)))
        tb = vc / a
    else:
        vc = D / T
        tb = 0.0
    # blends too short to be represented next to T (T - tb == T: a move of subnormal size
    # over the 1 ns duration floor) would leave a velocity step: the triangle instead,
    # whose acceleration 4D/T² is within a (T is at least the minimum 2·√(D/a))
    if tb * 2.0 >= T * (1 - 1e-15) or (tb > 0.0 and T - tb == T and 2.0 * D / T <= v):
        tb = 0.5 * T
        a_eff = D / (tb * tb)
        vc = a_eff * tb
        br = np.array([0.0, tb, T])
        cf = np.array([[q0, 0.0, 0.5 * s * a_eff], [q0 + s * D / 2.0, s * vc, -0.5 * s * a_eff]])
        return br, cf
    if tb == 0.0:
        return np.array([0.0, T]), np.array([[q0, s * vc, 0.0]])
    p1 = q0 + s * 0.5 * a * tb * tb
    p2 = q1 - s * 0.5 * a * tb * tb
    br = np.array([0.0, tb, T - tb, T])
    cf = np.array([[q0, 0.0, 0.5 * s * a], [p1, s * vc, 0.0], [p2, s * vc, -0.5 * s * a]])
    keep = np.diff(br) > 0  # blends below the resolution of T (huge accelerations)
    if not np.all(keep):
        return np.concatenate([[0.0], br[1:][keep]]), cf[keep]
    return br, cf
