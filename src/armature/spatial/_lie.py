"""Lie-group maps of SO(3) and SE(3): hat/vee, exp/log, adjoints, the SO(3) left Jacobian.

Conventions:

* A rotation vector ``w = θ a`` (axis ``a``, angle ``θ`` [rad]) has shape ``(..., 3)``.
* A twist ``xi = (v, w)`` has shape ``(..., 6)``: **linear part first**, then angular, the
  same order as Pinocchio's ``Motion`` and as the rows ``[v; w]`` of ``robot.jacobian``.
  ``se3_hat(xi) = [[hat(w), v], [0, 0]]``.
* ``adjoint(T_a_b)`` maps a twist in ``b`` coordinates to ``a`` coordinates:
  ``se3_hat(adjoint(T) @ xi) == T @ se3_hat(xi) @ inv(T)``.

Every function takes a leading batch axis and is vectorised. Near θ = 0 the coefficient
functions use Taylor series (the closed forms are 0/0 or lose digits to cancellation), and
``so3_log`` switches to the symmetric part of ``R`` near θ = π, where the antisymmetric
part (``2 sin θ [a]×``) carries no usable direction.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._rotation import _as_array, _as_rotation
from ._transform import _as_transform

__all__ = [
    "ad",
    "adjoint",
    "adjoint_inv",
    "hat",
    "se3_exp",
    "se3_hat",
    "se3_log",
    "se3_vee",
    "so3_exp",
    "so3_left_jacobian",
    "so3_left_jacobian_inv",
    "so3_log",
    "vee",
]

FloatArray = NDArray[np.float64]

# Below these angles the closed forms are replaced by their Taylor series. The series are
# truncated where the first dropped term is < 1e-18 at the threshold; above it the closed
# forms lose at most ~1e-11 relative to cancellation, on terms that are themselves O(θ²).
_SMALL_SINC = 1e-4
_SMALL_SERIES = 1e-2


# --------------------------------------------------------------------------------------------
# coefficient functions (arrays in, arrays out; NaN-safe: the unused branch of each
# np.where sees a harmless argument, so no warnings and no NaN leak into gradients/results)
# --------------------------------------------------------------------------------------------


def _sinc(x: FloatArray) -> FloatArray:
    """``sin(x) / x``."""
    small = np.abs(x) < _SMALL_SINC
    xs = np.where(small, 1.0, x)
    x2 = x * x
    return np.where(small, 1.0 - x2 / 6.0 + x2 * x2 / 120.0, np.sin(xs) / xs)


def _coef_b(theta: FloatArray) -> FloatArray:
    """``(1 - cos θ) / θ²``, written as ``½ sinc(θ/2)²`` to avoid the cancellation."""
    s = _sinc(0.5 * theta)
    return 0.5 * s * s


def _coef_c(theta: FloatArray) -> FloatArray:
    """``(θ - sin θ) / θ³``."""
    small = theta < _SMALL_SERIES
    t = np.where(small, 1.0, theta)
    t2 = theta * theta
    return np.where(small, 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0, (t - np.sin(t)) / t**3)


def _coef_d(theta: FloatArray) -> FloatArray:
    """``(1 - (θ/2) cot(θ/2)) / θ²``, the K² coefficient of the inverse left Jacobian."""
    small = theta < _SMALL_SERIES
    t = np.where(small, 1.0, theta)
    h = 0.5 * t
    t2 = theta * theta
    closed = (1.0 - h * np.cos(h) / np.sin(h)) / (t * t)
    return np.where(small, 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0, closed)


# --------------------------------------------------------------------------------------------
# hat / vee
# --------------------------------------------------------------------------------------------


def _hat(w: FloatArray) -> FloatArray:
    W = np.zeros(w.shape[:-1] + (3, 3))
    W[..., 0, 1] = -w[..., 2]
    W[..., 0, 2] = w[..., 1]
    W[..., 1, 0] = w[..., 2]
    W[..., 1, 2] = -w[..., 0]
    W[..., 2, 0] = -w[..., 1]
    W[..., 2, 1] = w[..., 0]
    return W


def _vee(W: FloatArray) -> FloatArray:
    return 0.5 * np.stack(
        [W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0], W[..., 1, 0] - W[..., 0, 1]],
        axis=-1,
    )


def hat(w: ArrayLike) -> FloatArray:
    """The skew-symmetric matrix ``[w]×`` with ``hat(w) @ u == np.cross(w, u)``.

    Args:
        w: Vectors, shape ``(..., 3)`` (e.g. an angular velocity [rad/s]).

    Returns:
        Skew-symmetric matrices, shape ``(..., 3, 3)``.

    Raises:
        InputError: if ``w`` has the wrong shape or is not finite.
    """
    return _hat(_as_array(w, "w", (3,)))


def vee(W: ArrayLike) -> FloatArray:
    """The vector of a skew-symmetric matrix; the inverse of :func:`hat`.

    Reads the antisymmetric part ``(W - Wᵀ) / 2``, so a matrix that is skew only up to
    rounding gives the nearest vector rather than one picked from three of its entries.

    Args:
        W: Matrices, shape ``(..., 3, 3)``.

    Returns:
        Vectors, shape ``(..., 3)``.

    Raises:
        InputError: if ``W`` has the wrong shape or is not finite.
    """
    return _vee(_as_array(W, "W", (3, 3)))


def se3_hat(xi: ArrayLike) -> FloatArray:
    """The 4x4 matrix of a twist: ``[[hat(w), v], [0, 0]]``.

    Args:
        xi: Twists ``(v, w)`` [m, rad] (or velocities [m/s, rad/s]), shape ``(..., 6)``.

    Returns:
        Matrices in se(3), shape ``(..., 4, 4)``.

    Raises:
        InputError: if ``xi`` has the wrong shape or is not finite.
    """
    x = _as_array(xi, "xi", (6,))
    X = np.zeros(x.shape[:-1] + (4, 4))
    X[..., :3, :3] = _hat(x[..., 3:])
    X[..., :3, 3] = x[..., :3]
    return X


def se3_vee(X: ArrayLike) -> FloatArray:
    """The twist ``(v, w)`` of a 4x4 se(3) matrix; the inverse of :func:`se3_hat`.

    Args:
        X: Matrices ``[[hat(w), v], [0, 0]]``, shape ``(..., 4, 4)``; the bottom row is
            ignored and the rotation block's antisymmetric part is read (see :func:`vee`).

    Returns:
        Twists ``(v, w)``, shape ``(..., 6)``.

    Raises:
        InputError: if ``X`` has the wrong shape or is not finite.
    """
    a = _as_array(X, "X", (4, 4))
    return np.concatenate([a[..., :3, 3], _vee(a[..., :3, :3])], axis=-1)


# --------------------------------------------------------------------------------------------
# SO(3)
# --------------------------------------------------------------------------------------------


def _so3_exp(w: FloatArray) -> FloatArray:
    theta = np.linalg.norm(w, axis=-1)[..., None, None]
    K = _hat(w)
    return np.eye(3) + _sinc(theta) * K + _coef_b(theta) * (K @ K)


def _so3_log_parts(R: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(w, axis, θ)`` of rotations: ``w = θ axis``, unit ``axis``, ``θ ∈ [0, π]``.

    ``axis`` is ``(1, 0, 0)`` where ``sin θ`` is exactly 0 away from π (the identity).
    """
    # sin θ · a from the antisymmetric part, cos θ from the trace; atan2 of the two is
    # accurate at every angle (arccos of the trace loses half the digits near 0 and π).
    s = _vee(R)
    sin_t = np.linalg.norm(s, axis=-1)
    cos_t = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    theta = np.arctan2(sin_t, cos_t)

    # Away from π: w = θ / sin θ · s, with the ratio's series near 0.
    small = theta < _SMALL_SINC
    zero = sin_t == 0.0
    safe_sin = np.where(small | zero, 1.0, sin_t)
    t2 = theta * theta
    ratio = np.where(small, 1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0, theta / safe_sin)
    w_generic = ratio[..., None] * s
    axis_generic = np.where(
        zero[..., None], np.array([1.0, 0.0, 0.0]), s / np.where(zero, 1.0, sin_t)[..., None]
    )

    # Near π: (R + Rᵀ)/2 - cos θ · I = (1 - cos θ) a aᵀ. Read a from its largest column
    # (a_k² >= 1/3 there), then take the sign that agrees with sin θ · a, which is still
    # reliable at θ = π - 1e-7; exactly at π both signs are the same rotation.
    near_pi = cos_t < -0.5
    one_minus_c = np.where(near_pi, 1.0 - cos_t, 1.0)[..., None, None]
    M = (0.5 * (R + np.swapaxes(R, -1, -2)) - cos_t[..., None, None] * np.eye(3)) / one_minus_c
    diag = np.diagonal(M, axis1=-2, axis2=-1)
    k = np.argmax(diag, axis=-1)
    col = np.take_along_axis(M, k[..., None, None], axis=-1)[..., 0]
    norm = np.linalg.norm(col, axis=-1, keepdims=True)
    a = col / np.where(near_pi[..., None], np.maximum(norm, 1e-300), 1.0)
    a = np.where(np.sum(a * s, axis=-1, keepdims=True) < 0.0, -a, a)

    near = near_pi[..., None]
    w = np.where(near, theta[..., None] * a, w_generic)
    return w, np.where(near, a, axis_generic), theta


def _so3_log(R: FloatArray) -> FloatArray:
    return _so3_log_parts(R)[0]


def so3_exp(w: ArrayLike) -> FloatArray:
    """Rotation of a rotation vector (Rodrigues' formula).

    Args:
        w: Rotation vectors ``θ a`` [rad], shape ``(..., 3)``; any length (θ > π wraps).

    Returns:
        ``R = exp([w]×)``, shape ``(..., 3, 3)``.

    Raises:
        InputError: if ``w`` has the wrong shape or is not finite.
    """
    return _so3_exp(_as_array(w, "w", (3,)))


def so3_log(R: ArrayLike) -> FloatArray:
    """Rotation vector of a rotation: the inverse of :func:`so3_exp` with θ in ``[0, π]``.

    Stable at every angle: a Taylor branch near θ = 0 and the symmetric part of ``R``
    near θ = π. At exactly θ = π, ``w`` and ``-w`` are the same rotation; the sign then
    follows the (rounding-level) antisymmetric part, or is positive on the largest axis
    component when that is exactly zero.

    Args:
        R: Rotations, shape ``(..., 3, 3)``.

    Returns:
        ``w = θ a`` [rad] with ``‖w‖ = θ ∈ [0, π]``, shape ``(..., 3)``.

    Raises:
        InputError: if ``R`` has the wrong shape, is not finite, or is not a rotation
            (``max |RᵀR - I| > 1e-6`` or ``det R <= 0``).
    """
    return _so3_log(_as_rotation(R, "R"))


def so3_left_jacobian(w: ArrayLike) -> FloatArray:
    """Left Jacobian of SO(3): ``exp([w + δ]×) ≈ exp([J_l(w) δ]×) exp([w]×)`` for small δ.

    ``J_l = I + (1 - cos θ)/θ² K + (θ - sin θ)/θ³ K²`` with ``K = hat(w)``; it is also the
    ``V`` matrix of :func:`se3_exp` (``p = J_l(w) v``). The right Jacobian is ``J_l(-w)``.

    Args:
        w: Rotation vectors [rad], shape ``(..., 3)``.

    Returns:
        ``J_l(w)``, shape ``(..., 3, 3)``.

    Raises:
        InputError: if ``w`` has the wrong shape or is not finite.
    """
    a = _as_array(w, "w", (3,))
    theta = np.linalg.norm(a, axis=-1)[..., None, None]
    K = _hat(a)
    return np.eye(3) + _coef_b(theta) * K + _coef_c(theta) * (K @ K)


def _so3_left_jacobian_inv(w: FloatArray) -> FloatArray:
    theta = np.linalg.norm(w, axis=-1)[..., None, None]
    K = _hat(w)
    return np.eye(3) - 0.5 * K + _coef_d(theta) * (K @ K)


def so3_left_jacobian_inv(w: ArrayLike) -> FloatArray:
    """Inverse of :func:`so3_left_jacobian`: ``I - K/2 + (1 - (θ/2)cot(θ/2))/θ² K²``.

    Args:
        w: Rotation vectors [rad], shape ``(..., 3)``, with ``‖w‖ < 2π`` (at 2π the left
            Jacobian is singular).

    Returns:
        ``J_l(w)⁻¹``, shape ``(..., 3, 3)``.

    Raises:
        InputError: if ``w`` has the wrong shape or is not finite.
    """
    return _so3_left_jacobian_inv(_as_array(w, "w", (3,)))


# --------------------------------------------------------------------------------------------
# SE(3)
# --------------------------------------------------------------------------------------------


def se3_exp(xi: ArrayLike) -> FloatArray:
    """Transform of a twist: ``exp(se3_hat(xi))``.

    Args:
        xi: Twists ``(v, w)`` (linear [m] first, then angular [rad]), shape ``(..., 6)``.

    Returns:
        ``T = [[so3_exp(w), J_l(w) v], [0, 1]]``, shape ``(..., 4, 4)``.

    Raises:
        InputError: if ``xi`` has the wrong shape or is not finite.
    """
    x = _as_array(xi, "xi", (6,))
    v, w = x[..., :3], x[..., 3:]
    theta = np.linalg.norm(w, axis=-1)[..., None, None]
    K = _hat(w)
    K2 = K @ K
    I3 = np.eye(3)
    T = np.zeros(x.shape[:-1] + (4, 4))
    T[..., :3, :3] = I3 + _sinc(theta) * K + _coef_b(theta) * K2
    V = I3 + _coef_b(theta) * K + _coef_c(theta) * K2
    T[..., :3, 3] = (V @ v[..., None])[..., 0]
    T[..., 3, 3] = 1.0
    return T


def se3_log(T: ArrayLike) -> FloatArray:
    """Twist of a transform: the inverse of :func:`se3_exp`, with rotation angle in ``[0, π]``.

    Args:
        T: Rigid transforms, shape ``(..., 4, 4)``.

    Returns:
        ``xi = (v, w)`` [m, rad], shape ``(..., 6)``, with ``v = J_l(w)⁻¹ p``.

    Raises:
        InputError: if ``T`` has the wrong shape, is not finite, or is not rigid (bottom row
            not ``[0, 0, 0, 1]``, rotation block off by more than ``1e-6``).
    """
    a = _as_transform(T, "T")
    w = _so3_log(a[..., :3, :3])
    v = (_so3_left_jacobian_inv(w) @ a[..., :3, 3, None])[..., 0]
    return np.concatenate([v, w], axis=-1)


def adjoint(T: ArrayLike) -> FloatArray:
    """Adjoint of a transform, acting on twists ordered ``[v; w]``.

    ``Ad(T_a_b) = [[R, hat(p) R], [0, R]]`` maps a twist (or a spatial velocity) in ``b``
    coordinates to ``a`` coordinates: ``se3_hat(Ad(T) @ xi) == T @ se3_hat(xi) @ inv(T)``.
    It equals Pinocchio's ``SE3.action``.

    Args:
        T: ``T_a_b``, shape ``(..., 4, 4)``.

    Returns:
        ``Ad(T_a_b)``, shape ``(..., 6, 6)``.

    Raises:
        InputError: if ``T`` has the wrong shape, is not finite, or is not rigid.
    """
    a = _as_transform(T, "T")
    R, p = a[..., :3, :3], a[..., :3, 3]
    A = np.zeros(a.shape[:-2] + (6, 6))
    A[..., :3, :3] = R
    A[..., :3, 3:] = _hat(p) @ R
    A[..., 3:, 3:] = R
    return A


def adjoint_inv(T: ArrayLike) -> FloatArray:
    """Inverse adjoint ``Ad(T)⁻¹ = Ad(T⁻¹) = [[Rᵀ, -Rᵀ hat(p)], [0, Rᵀ]]``, without inverting.

    Args:
        T: ``T_a_b``, shape ``(..., 4, 4)``.

    Returns:
        ``Ad(T_b_a)``, shape ``(..., 6, 6)``: maps twists in ``a`` coordinates to ``b``.

    Raises:
        InputError: if ``T`` has the wrong shape, is not finite, or is not rigid.
    """
    a = _as_transform(T, "T")
    Rt = np.swapaxes(a[..., :3, :3], -1, -2)
    p = a[..., :3, 3]
    A = np.zeros(a.shape[:-2] + (6, 6))
    A[..., :3, :3] = Rt
    A[..., :3, 3:] = -Rt @ _hat(p)
    A[..., 3:, 3:] = Rt
    return A


def ad(xi: ArrayLike) -> FloatArray:
    """Small adjoint (Lie bracket matrix) of a twist: ``ad(xi) @ eta == [xi, eta]``.

    ``ad((v, w)) = [[hat(w), hat(v)], [0, hat(w)]]``, so that
    ``se3_hat(ad(xi) @ eta) == X @ E - E @ X`` with ``X, E`` the se(3) matrices.

    Args:
        xi: Twists ``(v, w)``, shape ``(..., 6)``.

    Returns:
        Matrices, shape ``(..., 6, 6)``.

    Raises:
        InputError: if ``xi`` has the wrong shape or is not finite.
    """
    x = _as_array(xi, "xi", (6,))
    Wh = _hat(x[..., 3:])
    A = np.zeros(x.shape[:-1] + (6, 6))
    A[..., :3, :3] = Wh
    A[..., :3, 3:] = _hat(x[..., :3])
    A[..., 3:, 3:] = Wh
    return A
