"""Compiled kernels: FK and Jacobians of a packed chain, FK of a whole tree.

This is the one module of ``armature.kinematics`` that imports numba. Kernels take only
arrays and scalars, write into caller-allocated outputs (returning a fresh array from numba
costs about 0.8 µs, more than the whole FK) and return a status code.

Packed chain layout (``model``, float64, 1-D), built by ``armature.model._compile``::

    model[0]             n: number of joint records on the chain
    model[1]             dof: length of q
    model[2 + REC*i ...] record i:
        0..11   T_fixed (3x4, row-major): pose of the joint frame in the previous frame
        12..14  unit axis in the joint frame
        15      joint code (see below)
        16      index into q of the driving (source) joint
        17, 18  multiplier, offset: joint value = multiplier * q[index] + offset
        19      1.0 when T_fixed's rotation is exactly the identity (translation only)
    model[2 + REC*n ...] T_tip (3x4): tip frame in the last joint frame; its slot 15 is 1.0
                         when every entry of q drives exactly one record (no mimic sharing)

Joint codes: 1 revolute about a general axis, 2 prismatic along a general axis,
3/4/5 revolute about x/y/z, 6/7/8 prismatic along x/y/z. A negative principal axis is
folded into the multiplier and offset at compile time.
"""

from __future__ import annotations

import numpy as np
from numba import float64, int64, njit, prange, types, void

from armature.kinematics._layout import HEAD, REC

__all__ = ["HEAD", "REC"]

# inputs are typed read-only so that the Robot's frozen arrays (and a caller's read-only q)
# pass without copies; writable arrays convert implicitly
_M = types.Array(float64, 1, "C", readonly=True)
_Q = types.Array(float64, 1, "A", readonly=True)
_QQ = types.Array(float64, 2, "A", readonly=True)
_I1 = types.Array(int64, 1, "C", readonly=True)
_F1 = types.Array(float64, 1, "C", readonly=True)
_F2 = types.Array(float64, 2, "C", readonly=True)
_F3 = types.Array(float64, 3, "C", readonly=True)

_opts = {"cache": True, "boundscheck": False, "error_model": "numpy"}


# fdlibm's Cody-Waite split of π/2 (33 + 33 + 53 bits) and its kernel polynomials: one
# range reduction gives both sine and cosine, with no libm call and no branch that stops
# the compiler from vectorising a batch loop. Accurate to ~1 ulp for |x| < 2^19·π/2.
_INVPIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_SINCOS_MAX = 8.0e5


_ROUND = 6755399441055744.0  # 1.5·2^52: adding and subtracting it rounds to nearest


@njit(inline="always")
def _sincos(x):
    """(cos x, sin x)."""
    if not (abs(x) < _SINCOS_MAX):  # huge or non-finite: libm
        return np.cos(x), np.sin(x)
    n = (x * _INVPIO2 + _ROUND) - _ROUND
    r = ((x - n * _PIO2_1) - n * _PIO2_2) - n * _PIO2_3
    z = r * r
    z2 = z * z
    # Estrin's scheme: shorter dependency chains than Horner, the same coefficients
    sp = (_S1 + z * _S2) + z2 * (_S3 + z * _S4) + z2 * z2 * (_S5 + z * _S6)
    cp = (_C1 + z * _C2) + z2 * (_C3 + z * _C4) + z2 * z2 * (_C5 + z * _C6)
    sr = r + r * z * sp
    hz = 0.5 * z
    w = 1.0 - hz
    cr = w + (((1.0 - w) - hz) + z2 * cp)
    quad = int(n) & 3
    c = sr if quad & 1 else cr
    s = cr if quad & 1 else sr
    if quad == 1 or quad == 2:
        c = -c
    if quad >= 2:
        s = -s
    return c, s


@njit(inline="always")
def _mul_fixed(
    ident, a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23,
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
):  # fmt: skip
    """(R, p) @ A for a 3x4 transform A, with the identity-rotation shortcut.

    Helpers take scalars only: an array argument costs an atomic reference-count
    increment and decrement at every call, even inlined (more than the arithmetic).
    """
    npx = r00 * a03 + r01 * a13 + r02 * a23 + px
    npy = r10 * a03 + r11 * a13 + r12 * a23 + py
    npz = r20 * a03 + r21 * a13 + r22 * a23 + pz
    if ident == 1.0:
        return r00, r01, r02, npx, r10, r11, r12, npy, r20, r21, r22, npz
    return (
        r00 * a00 + r01 * a10 + r02 * a20,
        r00 * a01 + r01 * a11 + r02 * a21,
        r00 * a02 + r01 * a12 + r02 * a22,
        npx,
        r10 * a00 + r11 * a10 + r12 * a20,
        r10 * a01 + r11 * a11 + r12 * a21,
        r10 * a02 + r11 * a12 + r12 * a22,
        npy,
        r20 * a00 + r21 * a10 + r22 * a20,
        r20 * a01 + r21 * a11 + r22 * a21,
        r20 * a02 + r21 * a12 + r22 * a22,
        npz,
    )


@njit(inline="always")
def _apply_joint(
    code, ux, uy, uz, v, c, s, r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz
):  # fmt: skip
    """(R, p) @ the joint motion (code, axis u) with value v (cos c, sin s precomputed)."""
    if code == 5.0:  # about z: only columns 0 and 1 change
        return (
            r00 * c + r01 * s, r01 * c - r00 * s, r02, px,
            r10 * c + r11 * s, r11 * c - r10 * s, r12, py,
            r20 * c + r21 * s, r21 * c - r20 * s, r22, pz,
        )  # fmt: skip
    if code == 3.0:  # about x
        return (
            r00, r01 * c + r02 * s, r02 * c - r01 * s, px,
            r10, r11 * c + r12 * s, r12 * c - r11 * s, py,
            r20, r21 * c + r22 * s, r22 * c - r21 * s, pz,
        )  # fmt: skip
    if code == 4.0:  # about y
        return (
            r00 * c - r02 * s, r01, r00 * s + r02 * c, px,
            r10 * c - r12 * s, r11, r10 * s + r12 * c, py,
            r20 * c - r22 * s, r21, r20 * s + r22 * c, pz,
        )  # fmt: skip
    if code == 1.0:
        t = 1.0 - c
        c00 = t * ux * ux + c
        c01 = t * ux * uy - s * uz
        c02 = t * ux * uz + s * uy
        c10 = t * ux * uy + s * uz
        c11 = t * uy * uy + c
        c12 = t * uy * uz - s * ux
        c20 = t * ux * uz - s * uy
        c21 = t * uy * uz + s * ux
        c22 = t * uz * uz + c
        return (
            r00 * c00 + r01 * c10 + r02 * c20,
            r00 * c01 + r01 * c11 + r02 * c21,
            r00 * c02 + r01 * c12 + r02 * c22,
            px,
            r10 * c00 + r11 * c10 + r12 * c20,
            r10 * c01 + r11 * c11 + r12 * c21,
            r10 * c02 + r11 * c12 + r12 * c22,
            py,
            r20 * c00 + r21 * c10 + r22 * c20,
            r20 * c01 + r21 * c11 + r22 * c21,
            r20 * c02 + r21 * c12 + r22 * c22,
            pz,
        )
    # prismatic: translate along the axis expressed in the current frame
    if code == 8.0:
        return r00, r01, r02, px + v * r02, r10, r11, r12, py + v * r12, r20, r21, r22, pz + v * r22
    if code == 6.0:
        return r00, r01, r02, px + v * r00, r10, r11, r12, py + v * r10, r20, r21, r22, pz + v * r20
    if code == 7.0:
        return r00, r01, r02, px + v * r01, r10, r11, r12, py + v * r11, r20, r21, r22, pz + v * r21
    return (
        r00, r01, r02, px + v * (r00 * ux + r01 * uy + r02 * uz),
        r10, r11, r12, py + v * (r10 * ux + r11 * uy + r12 * uz),
        r20, r21, r22, pz + v * (r20 * ux + r21 * uy + r22 * uz),
    )  # fmt: skip


@njit(inline="always")
def _world_axis(code, ux, uy, uz, r00, r01, r02, r10, r11, r12, r20, r21, r22):
    """The joint axis u in world axes: R @ u."""
    if code == 5.0 or code == 8.0:
        return r02, r12, r22
    if code == 3.0 or code == 6.0:
        return r00, r10, r20
    if code == 4.0 or code == 7.0:
        return r01, r11, r21
    return (
        r00 * ux + r01 * uy + r02 * uz,
        r10 * ux + r11 * uy + r12 * uz,
        r20 * ux + r21 * uy + r22 * uz,
    )


@njit(inline="always")
def _store(out, r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz):  # noqa: PLR0913
    out[0, 0] = r00
    out[0, 1] = r01
    out[0, 2] = r02
    out[0, 3] = px
    out[1, 0] = r10
    out[1, 1] = r11
    out[1, 2] = r12
    out[1, 3] = py
    out[2, 0] = r20
    out[2, 1] = r21
    out[2, 2] = r22
    out[2, 3] = pz
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@njit(int64(_M, _Q), **_opts)
def check_finite(model, q):
    """Index of the first non-finite entry of q, or -1."""
    for i in range(q.shape[0]):
        if not np.isfinite(q[i]):
            return i
    return -1


@njit(**_opts)
def fk_into(model, q, out):
    """Tip pose of the chain at q into out (4, 4); callable from other kernels."""
    n = int(model[0])
    r00, r01, r02, px = 1.0, 0.0, 0.0, 0.0
    r10, r11, r12, py = 0.0, 1.0, 0.0, 0.0
    r20, r21, r22, pz = 0.0, 0.0, 1.0, 0.0
    k = HEAD
    for _ in range(n):
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = _mul_fixed(
            model[k + 19], model[k], model[k + 1], model[k + 2], model[k + 3],
            model[k + 4], model[k + 5], model[k + 6], model[k + 7],
            model[k + 8], model[k + 9], model[k + 10], model[k + 11],
            r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
        )  # fmt: skip
        v = model[k + 17] * q[int(model[k + 16])] + model[k + 18]
        cv, sv = _sincos(v)
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = _apply_joint(
            model[k + 15], model[k + 12], model[k + 13], model[k + 14], v, cv, sv,
            r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
        )  # fmt: skip
        k += REC
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = _mul_fixed(
        model[k + 19], model[k], model[k + 1], model[k + 2], model[k + 3],
        model[k + 4], model[k + 5], model[k + 6], model[k + 7],
        model[k + 8], model[k + 9], model[k + 10], model[k + 11],
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
    )  # fmt: skip
    _store(out, r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz)


@njit(int64(_M, _Q, float64[:, ::1]), **_opts)
def fk_single(model, q, out):
    """Tip pose at q (dof,) into out (4, 4).

    Returns -1; -2 when q is not of length dof; or the index of a non-finite entry of q.
    """
    if q.shape[0] != int(model[1]):
        return -2
    for i in range(q.shape[0]):
        if not np.isfinite(q[i]):
            return i
    fk_into(model, q, out)
    return -1


@njit(inline="always")
def _jac_core(model, q, J):
    """Fill J (6, dof) with the base-frame geometric Jacobian; return the tip pose (12-tuple).

    Uses J_v = Σ m·z_i × (p_tip − p_i) = (Σ m·z_i) × p_tip − Σ m·z_i × p_i, so a single
    forward pass suffices and mimic joints add into their source's column.
    """
    n = int(model[0])
    # every column written exactly once (no mimic sharing): store instead of accumulating
    once = model[HEAD + REC * n + 15] == 1.0
    if not once:
        J[:, :] = 0.0
    r00, r01, r02, px = 1.0, 0.0, 0.0, 0.0
    r10, r11, r12, py = 0.0, 1.0, 0.0, 0.0
    r20, r21, r22, pz = 0.0, 0.0, 1.0, 0.0
    k = HEAD
    for _ in range(n):
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = _mul_fixed(
            model[k + 19], model[k], model[k + 1], model[k + 2], model[k + 3],
            model[k + 4], model[k + 5], model[k + 6], model[k + 7],
            model[k + 8], model[k + 9], model[k + 10], model[k + 11],
            r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
        )  # fmt: skip
        col = int(model[k + 16])
        m = model[k + 17]
        zx, zy, zz = _world_axis(
            model[k + 15], model[k + 12], model[k + 13], model[k + 14],
            r00, r01, r02, r10, r11, r12, r20, r21, r22,
        )  # fmt: skip
        zx *= m
        zy *= m
        zz *= m
        code = model[k + 15]
        rev = code == 1.0 or code == 3.0 or code == 4.0 or code == 5.0
        if once and rev:
            J[0, col] = 0.0 - (zy * pz - zz * py)
            J[1, col] = 0.0 - (zz * px - zx * pz)
            J[2, col] = 0.0 - (zx * py - zy * px)
            J[3, col] = zx
            J[4, col] = zy
            J[5, col] = zz
        elif once:
            J[0, col] = zx
            J[1, col] = zy
            J[2, col] = zz
            J[3, col] = 0.0
            J[4, col] = 0.0
            J[5, col] = 0.0
        elif rev:
            J[0, col] -= zy * pz - zz * py
            J[1, col] -= zz * px - zx * pz
            J[2, col] -= zx * py - zy * px
            J[3, col] += zx
            J[4, col] += zy
            J[5, col] += zz
        else:
            J[0, col] += zx
            J[1, col] += zy
            J[2, col] += zz
        v = m * q[col] + model[k + 18]
        cv, sv = _sincos(v)
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = _apply_joint(
            model[k + 15], model[k + 12], model[k + 13], model[k + 14], v, cv, sv,
            r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
        )  # fmt: skip
        k += REC
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = _mul_fixed(
        model[k + 19], model[k], model[k + 1], model[k + 2], model[k + 3],
        model[k + 4], model[k + 5], model[k + 6], model[k + 7],
        model[k + 8], model[k + 9], model[k + 10], model[k + 11],
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz,
    )  # fmt: skip
    for c in range(J.shape[1]):
        wx = J[3, c]
        wy = J[4, c]
        wz = J[5, c]
        J[0, c] += wy * pz - wz * py
        J[1, c] += wz * px - wx * pz
        J[2, c] += wx * py - wy * px
    return r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz


@njit(**_opts)
def jac_into(model, q, T, J):
    """Tip pose into T (4, 4) and the base-frame geometric Jacobian into J (6, dof)."""
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = _jac_core(model, q, J)
    _store(T, r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz)


@njit(int64(_M, _Q, float64[:, ::1], float64[:, ::1]), **_opts)
def jac_single(model, q, T, J):
    """Jacobian (6, dof) and tip pose (4, 4) at q. Returns -1 or the index of a non-finite q."""
    if q.shape[0] != int(model[1]):
        return -2
    for i in range(q.shape[0]):
        if not np.isfinite(q[i]):
            return i
    jac_into(model, q, T, J)
    return -1


@njit(int64(_M, _Q, float64[:, ::1]), **_opts)
def jac_only(model, q, J):
    """Jacobian (6, dof) at q, without the pose. Returns -1 or the index of a non-finite q."""
    if q.shape[0] != int(model[1]):
        return -2
    for i in range(q.shape[0]):
        if not np.isfinite(q[i]):
            return i
    _jac_core(model, q, J)
    return -1


_BLOCK = 128  # poses per block of the batch kernel


@njit(inline="always")
def _sincos_in_range(x):
    """:func:`_sincos` without the libm fallback: branch-free, so batch loops vectorise."""
    n = (x * _INVPIO2 + _ROUND) - _ROUND
    r = ((x - n * _PIO2_1) - n * _PIO2_2) - n * _PIO2_3
    z = r * r
    z2 = z * z
    sp = (_S1 + z * _S2) + z2 * (_S3 + z * _S4) + z2 * z2 * (_S5 + z * _S6)
    cp = (_C1 + z * _C2) + z2 * (_C3 + z * _C4) + z2 * z2 * (_C5 + z * _C6)
    sr = r + r * z * sp
    hz = 0.5 * z
    w = 1.0 - hz
    cr = w + (((1.0 - w) - hz) + z2 * cp)
    quad = np.int64(n) & 3
    odd = (quad & 1) == 1
    c = sr if odd else cr
    s = cr if odd else sr
    return (-c if (quad == 1 or quad == 2) else c), (-s if quad >= 2 else s)


@njit(**_opts)
def _fk_block(model, Q, out, i0, m):
    """Tip poses of rows i0 .. i0+m-1 of Q into out, structure of arrays.

    The pose of every row of the block lives in R (12, block) and each joint is one pass
    over the block with the joint type decided outside the loop, so the compiler turns the
    passes into SIMD code. The arithmetic is that of :func:`fk_into`, operation for
    operation, so batch and single results are bit-identical.
    """
    n = int(model[0])
    R = np.zeros((12, _BLOCK))
    V = np.empty(_BLOCK)
    C = np.empty(_BLOCK)
    S = np.empty(_BLOCK)
    for i in range(m):
        R[0, i] = 1.0
        R[5, i] = 1.0
        R[10, i] = 1.0
    k = HEAD
    for j in range(n + 1):
        a00, a01, a02, a03 = model[k], model[k + 1], model[k + 2], model[k + 3]
        a10, a11, a12, a13 = model[k + 4], model[k + 5], model[k + 6], model[k + 7]
        a20, a21, a22, a23 = model[k + 8], model[k + 9], model[k + 10], model[k + 11]
        if model[k + 19] == 1.0:
            for i in range(m):
                R[3, i] = R[0, i] * a03 + R[1, i] * a13 + R[2, i] * a23 + R[3, i]
                R[7, i] = R[4, i] * a03 + R[5, i] * a13 + R[6, i] * a23 + R[7, i]
                R[11, i] = R[8, i] * a03 + R[9, i] * a13 + R[10, i] * a23 + R[11, i]
        else:
            for i in range(m):
                for r in range(0, 12, 4):
                    x0 = R[r, i]
                    x1 = R[r + 1, i]
                    x2 = R[r + 2, i]
                    R[r + 3, i] = x0 * a03 + x1 * a13 + x2 * a23 + R[r + 3, i]
                    R[r, i] = x0 * a00 + x1 * a10 + x2 * a20
                    R[r + 1, i] = x0 * a01 + x1 * a11 + x2 * a21
                    R[r + 2, i] = x0 * a02 + x1 * a12 + x2 * a22
        if j == n:
            break
        code = model[k + 15]
        qi = int(model[k + 16])
        mu = model[k + 17]
        of = model[k + 18]
        ux, uy, uz = model[k + 12], model[k + 13], model[k + 14]
        big = 0.0
        for i in range(m):
            V[i] = mu * Q[i0 + i, qi] + of
            big = max(big, abs(V[i]))
        if code <= 5.0:  # revolute: cosines and sines of the block
            if big < _SINCOS_MAX:
                for i in range(m):
                    C[i], S[i] = _sincos_in_range(V[i])
            else:
                for i in range(m):
                    C[i], S[i] = _sincos(V[i])
        if code == 5.0:
            for i in range(m):
                c, s = C[i], S[i]
                for r in range(0, 12, 4):
                    x0, x1 = R[r, i], R[r + 1, i]
                    R[r, i] = x0 * c + x1 * s
                    R[r + 1, i] = x1 * c - x0 * s
        elif code == 3.0:
            for i in range(m):
                c, s = C[i], S[i]
                for r in range(0, 12, 4):
                    x1, x2 = R[r + 1, i], R[r + 2, i]
                    R[r + 1, i] = x1 * c + x2 * s
                    R[r + 2, i] = x2 * c - x1 * s
        elif code == 4.0:
            for i in range(m):
                c, s = C[i], S[i]
                for r in range(0, 12, 4):
                    x0, x2 = R[r, i], R[r + 2, i]
                    R[r, i] = x0 * c - x2 * s
                    R[r + 2, i] = x0 * s + x2 * c
        elif code == 1.0:
            for i in range(m):
                c, s = C[i], S[i]
                t = 1.0 - c
                c00 = t * ux * ux + c
                c01 = t * ux * uy - s * uz
                c02 = t * ux * uz + s * uy
                c10 = t * ux * uy + s * uz
                c11 = t * uy * uy + c
                c12 = t * uy * uz - s * ux
                c20 = t * ux * uz - s * uy
                c21 = t * uy * uz + s * ux
                c22 = t * uz * uz + c
                for r in range(0, 12, 4):
                    x0, x1, x2 = R[r, i], R[r + 1, i], R[r + 2, i]
                    R[r, i] = x0 * c00 + x1 * c10 + x2 * c20
                    R[r + 1, i] = x0 * c01 + x1 * c11 + x2 * c21
                    R[r + 2, i] = x0 * c02 + x1 * c12 + x2 * c22
        else:  # prismatic: along column (6: x, 7: y, 8: z) or a general axis (2)
            col = 0 if code == 6.0 else (1 if code == 7.0 else 2)
            for i in range(m):
                v = V[i]
                for r in range(0, 12, 4):
                    if code == 2.0:
                        d = R[r, i] * ux + R[r + 1, i] * uy + R[r + 2, i] * uz
                    else:
                        d = R[r + col, i]
                    R[r + 3, i] = R[r + 3, i] + v * d
        k += REC
    for i in range(m):
        o = out[i0 + i]
        for r in range(3):
            o[r, 0] = R[4 * r, i]
            o[r, 1] = R[4 * r + 1, i]
            o[r, 2] = R[4 * r + 2, i]
            o[r, 3] = R[4 * r + 3, i]
        o[3, 0] = 0.0
        o[3, 1] = 0.0
        o[3, 2] = 0.0
        o[3, 3] = 1.0


@njit(void(_M, _QQ, float64[:, :, ::1]), parallel=True, **_opts)
def fk_batch(model, Q, out):
    """Tip poses for every row of Q (N, dof) into out (N, 4, 4), blocks in parallel."""
    N = Q.shape[0]
    for blk in prange((N + _BLOCK - 1) // _BLOCK):
        i0 = blk * _BLOCK
        _fk_block(model, Q, out, i0, min(_BLOCK, N - i0))


@njit(void(_M, _QQ, float64[:, :, ::1]), **_opts)
def fk_batch_serial(model, Q, out):
    """Serial twin of :func:`fk_batch` for small batches (no thread-pool wake-up)."""
    N = Q.shape[0]
    for i0 in range(0, N, _BLOCK):
        _fk_block(model, Q, out, i0, min(_BLOCK, N - i0))


@njit(void(_M, _QQ, float64[:, :, ::1], float64[:, :, ::1]), parallel=True, **_opts)
def jac_batch(model, Q, Ts, Js):
    """Jacobians (N, 6, dof) and tip poses (N, 4, 4) for every row of Q (N, dof)."""
    for i in prange(Q.shape[0]):
        jac_into(model, Q[i], Ts[i], Js[i])


@njit(
    void(_I1, _F3, _I1, _F2, _I1, _F1, _F1, _Q, float64[:, :, ::1]),
    **_opts,
)
def tree_fk(parent, T_fixed, code, axis, qidx, mult, offset, q, out):
    """World pose of every segment of a tree (topological order) into out (n, 4, 4).

    Segment i: ``T_world_i = T_world_parent @ T_fixed[i] @ motion(code[i], axis[i], v)`` with
    ``v = mult[i] * q[qidx[i]] + offset[i]`` (``qidx[i] < 0``: the joint is held at ``offset``;
    ``code[i] == 0``: fixed). ``parent[i] < 0`` means the root frame (identity).
    """
    for i in range(parent.shape[0]):
        p = parent[i]
        if p < 0:
            for a in range(4):
                for b in range(4):
                    out[i, a, b] = T_fixed[i, a, b]
        else:
            for a in range(3):
                for b in range(4):
                    acc = 0.0
                    for c in range(4):
                        acc += out[p, a, c] * T_fixed[i, c, b]
                    out[i, a, b] = acc
            out[i, 3, 0] = 0.0
            out[i, 3, 1] = 0.0
            out[i, 3, 2] = 0.0
            out[i, 3, 3] = 1.0
        cd = code[i]
        if cd == 0:
            continue
        v = offset[i]
        if qidx[i] >= 0:
            v += mult[i] * q[qidx[i]]
        ux = axis[i, 0]
        uy = axis[i, 1]
        uz = axis[i, 2]
        if cd == 1:
            c = np.cos(v)
            s = np.sin(v)
            t = 1.0 - c
            m00 = t * ux * ux + c
            m01 = t * ux * uy - s * uz
            m02 = t * ux * uz + s * uy
            m10 = t * ux * uy + s * uz
            m11 = t * uy * uy + c
            m12 = t * uy * uz - s * ux
            m20 = t * ux * uz - s * uy
            m21 = t * uy * uz + s * ux
            m22 = t * uz * uz + c
            for a in range(3):
                x0 = out[i, a, 0]
                x1 = out[i, a, 1]
                x2 = out[i, a, 2]
                out[i, a, 0] = x0 * m00 + x1 * m10 + x2 * m20
                out[i, a, 1] = x0 * m01 + x1 * m11 + x2 * m21
                out[i, a, 2] = x0 * m02 + x1 * m12 + x2 * m22
        else:
            for a in range(3):
                out[i, a, 3] += v * (out[i, a, 0] * ux + out[i, a, 1] * uy + out[i, a, 2] * uz)


@njit(void(_M, _QQ, float64[:, :, ::1], float64[:, :, ::1]), **_opts)
def jac_batch_serial(model, Q, Ts, Js):
    """Serial twin of :func:`jac_batch` for small batches."""
    for i in range(Q.shape[0]):
        jac_into(model, Q[i], Ts[i], Js[i])
