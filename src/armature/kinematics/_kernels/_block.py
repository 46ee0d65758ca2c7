"""Batch FK of a packed chain: blocks of poses as structure of arrays, SIMD per joint.

The pose of every row of a block lives in R (12, block) and each joint is one pass over
the block with the joint type decided outside the loop, so the compiler turns the passes
into SIMD code (cosines and sines through the branch-free :func:`._trig.sincos_in_range`).
The arithmetic is that of :func:`._chain.fk_into`, operation for operation, so batch and
single results are bit-identical.
"""

import numpy as np
from numba import float64, int64, prange, void

from armature.kinematics._kernels._chain import fk_into
from armature.kinematics._kernels._frames import (
    PRISMATIC,
    PRISMATIC_X,
    PRISMATIC_Y,
    REVOLUTE,
    REVOLUTE_X,
    REVOLUTE_Y,
    REVOLUTE_Z,
    is_revolute,
    rodrigues,
)
from armature.kinematics._kernels._sig import MODEL_T, QQ_T, lazy, nested
from armature.kinematics._kernels._trig import SINCOS_MAX, sincos, sincos_in_range
from armature.kinematics._layout import (
    AXIS,
    CODE,
    DOF,
    HEAD,
    IDENTITY,
    MULT,
    N_RECORDS,
    OFFSET,
    QINDEX,
    REC,
    T_FIXED,
)

__all__ = ["BLOCK", "first_bad_row", "fk_batch", "fk_batch_serial", "fk_block", "fk_rows"]

BLOCK = 128  # poses per block
_FEW = 8  # below this many rows a block's set-up costs more than its SIMD saves


# one signature for every caller (see nested): the batch FK's read-only Q of any layout
@nested(void(MODEL_T, QQ_T, float64[:, :, ::1], int64, int64))
def fk_block(model, Q, out, i0, m):
    """Tip poses of rows i0 .. i0+m-1 of Q (N, dof) into out (N, 4, 4); m <= BLOCK."""
    n = int(model[N_RECORDS])
    R = np.zeros((12, BLOCK))
    V = np.empty(BLOCK)
    C = np.empty(BLOCK)
    S = np.empty(BLOCK)
    for i in range(m):
        R[0, i] = 1.0
        R[5, i] = 1.0
        R[10, i] = 1.0
    k = HEAD
    for j in range(n + 1):
        f = k + T_FIXED
        a00, a01, a02, a03 = model[f], model[f + 1], model[f + 2], model[f + 3]
        a10, a11, a12, a13 = model[f + 4], model[f + 5], model[f + 6], model[f + 7]
        a20, a21, a22, a23 = model[f + 8], model[f + 9], model[f + 10], model[f + 11]
        if model[k + IDENTITY] == 1.0:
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
        code = model[k + CODE]
        qi = int(model[k + QINDEX])
        mu = model[k + MULT]
        of = model[k + OFFSET]
        ux, uy, uz = model[k + AXIS], model[k + AXIS + 1], model[k + AXIS + 2]
        big = 0.0
        for i in range(m):
            V[i] = mu * Q[i0 + i, qi] + of
            big = max(big, abs(V[i]))
        if is_revolute(code):  # cosines and sines of the whole block
            if big < SINCOS_MAX:
                for i in range(m):
                    C[i], S[i] = sincos_in_range(V[i])
            else:
                for i in range(m):
                    C[i], S[i] = sincos(V[i])
        if code == REVOLUTE_Z:
            for i in range(m):
                c, s = C[i], S[i]
                for r in range(0, 12, 4):
                    x0, x1 = R[r, i], R[r + 1, i]
                    R[r, i] = x0 * c + x1 * s
                    R[r + 1, i] = x1 * c - x0 * s
        elif code == REVOLUTE_X:
            for i in range(m):
                c, s = C[i], S[i]
                for r in range(0, 12, 4):
                    x1, x2 = R[r + 1, i], R[r + 2, i]
                    R[r + 1, i] = x1 * c + x2 * s
                    R[r + 2, i] = x2 * c - x1 * s
        elif code == REVOLUTE_Y:
            for i in range(m):
                c, s = C[i], S[i]
                for r in range(0, 12, 4):
                    x0, x2 = R[r, i], R[r + 2, i]
                    R[r, i] = x0 * c - x2 * s
                    R[r + 2, i] = x0 * s + x2 * c
        elif code == REVOLUTE:
            for i in range(m):
                c00, c01, c02, c10, c11, c12, c20, c21, c22 = rodrigues(ux, uy, uz, C[i], S[i])
                for r in range(0, 12, 4):
                    x0, x1, x2 = R[r, i], R[r + 1, i], R[r + 2, i]
                    R[r, i] = x0 * c00 + x1 * c10 + x2 * c20
                    R[r + 1, i] = x0 * c01 + x1 * c11 + x2 * c21
                    R[r + 2, i] = x0 * c02 + x1 * c12 + x2 * c22
        else:  # prismatic: along a column of R (principal axis) or a general axis
            col = 0 if code == PRISMATIC_X else (1 if code == PRISMATIC_Y else 2)
            for i in range(m):
                v = V[i]
                for r in range(0, 12, 4):
                    if code == PRISMATIC:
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


@lazy(void(MODEL_T, QQ_T, float64[:, :, ::1]), parallel=True)
def fk_batch(model, Q, out):
    """Tip poses for every row of Q (N, dof) into out (N, 4, 4), blocks in parallel."""
    N = Q.shape[0]
    for blk in prange((N + BLOCK - 1) // BLOCK):
        i0 = blk * BLOCK
        fk_block(model, Q, out, i0, min(BLOCK, N - i0))


@lazy(void(MODEL_T, QQ_T, float64[:, :, ::1]))
def fk_batch_serial(model, Q, out):
    """Serial twin of :func:`fk_batch` for small batches (no thread-pool wake-up)."""
    N = Q.shape[0]
    for i0 in range(0, N, BLOCK):
        fk_block(model, Q, out, i0, min(BLOCK, N - i0))


@lazy(int64(MODEL_T, QQ_T))
def first_bad_row(model, Q):
    """-2 when Q is not (N, dof); the index of the first row with a non-finite entry; or -1."""
    if Q.shape[1] != int(model[DOF]):
        return -2
    for i in range(Q.shape[0]):
        for j in range(Q.shape[1]):
            if not np.isfinite(Q[i, j]):
                return i
    return -1


@lazy(int64(MODEL_T, QQ_T, float64[:, :, ::1]))
def fk_rows(model, Q, out):
    """Checked serial batch FK: :func:`first_bad_row`'s code, and the poses when it is -1.

    One compiled call for a small batch, so that a batch of N costs about N single calls
    (the Python-side checks of a general batch cost several single calls). With numba's
    reference counting, unlike the single-pose kernels (``_chain._BARE``): a kernel
    compiled without it types its callees without it too, and the block kernel allocates
    its scratch.
    """
    bad = first_bad_row(model, Q)
    if bad != -1:
        return bad
    if Q.shape[0] < _FEW:
        # too few rows to fill a block's SIMD lanes: the scalar kernel, same bits
        for i in range(Q.shape[0]):
            fk_into(model, Q[i], out[i])
    else:
        fk_batch_serial(model, Q, out)
    return -1
