"""Compiled closed-form IK on a packed solver: every solution, the nearest one, batches.

The branches of each target are solved as SIMD lanes (:mod:`armature.ik._lanes`); this
module turns raw joint values into configurations (joint map, offsets, 2π-equivalents
inside the limits), verifies them by FK (a block FK kernel for all candidates at once;
Gauss–Newton polish only where FK disagrees by more than 1e-13) and sorts or picks them.
The solver layout is in :mod:`armature.ik._layout`.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import float64, int64, njit, prange, types, void

from armature.ik._kernels import _polish, _rel_rot, pose_status
from armature.ik._lanes import (
    LANES,
    MAX_DOF,
    R_CODE,
    R_DIST,
    R_ILL,
    R_LAB,
    R_NEAR,
    R_OK,
    R_Q,
    R_SING,
    R_TH,
    SOLVE_EXTERNS,
    TWO_PI,
    _wrap,
    bounded_equiv,
    solve_kind,
)
from armature.ik._layout import (
    CF_BAD_Q0,
    CF_LO,
    CF_NONFINITE_Q0,
    KIND_SW_INTERSECT,
    KIND_SW_PARALLEL,
    KIND_THREE_PARALLEL,
    NEAREST_EXTRA,
)
from armature.kinematics._kernels import _fk_block, entry, fk_into, ready
from armature.kinematics._kernels._frames import (
    REVOLUTE_X,
    REVOLUTE_Y,
    REVOLUTE_Z,
)
from armature.kinematics._kernels._sig import Extern, cached, helper, lazy, nested
from armature.kinematics._kernels._trig import SINCOS_MAX, _reduced, sincos
from armature.kinematics._layout import (
    CODE,
    HEAD,
    IDENTITY,
    MULT,
    N_RECORDS,
    OFFSET,
    QINDEX,
    REC,
    T_FIXED,
)

_opts = {"cache": True, "nogil": True, "error_model": "numpy"}
ALL_CONFIGS = 255  # every configuration bit pattern 0..7 allowed

_B = types.Array(float64, 1, "C", readonly=True)
_T = types.Array(float64, 2, "A", readonly=True)
_TT = types.Array(float64, 3, "A", readonly=True)
_V = types.Array(float64, 1, "A", readonly=True)
_VV = types.Array(float64, 2, "A", readonly=True)


@njit(**_opts)
def trig_solve(a, b, c, tol):
    """Solutions of a·cos θ + b·sin θ = c.

    Returns ``(n, θ_a, θ_b)`` with n = 0, 1, 2, or 3 for "every θ" (a = b = c = 0). A
    right-hand side just outside the reachable range (|c| ≤ (1 + tol)·√(a² + b²)) is
    treated as tangent: the single nearest solution.
    """
    r = np.hypot(a, b)
    if r <= tol:
        if abs(c) <= tol:
            return 3, 0.0, 0.0
        return 0, 0.0, 0.0
    phi = np.arctan2(b, a)
    x = c / r
    if x > 1.0:
        if x - 1.0 > tol:
            return 0, 0.0, 0.0
        return 1, phi, phi
    if x < -1.0:
        if -1.0 - x > tol:
            return 0, 0.0, 0.0
        return 1, phi + np.pi, phi + np.pi
    d = np.arccos(x)
    if d < 1e-12:
        return 1, phi, phi
    return 2, phi + d, phi - d


@njit(**_opts)
def _check_inputs(blob, Tt, q0):
    """0, or a CF_* status code for a bad target / q0."""
    st = pose_status(Tt)
    if st != 0:
        return st
    if q0.shape[0] != int(blob[2]):
        return CF_BAD_Q0
    for i in range(q0.shape[0]):
        if not np.isfinite(q0[i]):
            return CF_NONFINITE_Q0
    return 0


@nested(types.UniTuple(float64, 2)(_T, float64[:, ::1]), **_opts)
def _pose_err(Tt, T):
    """(|p_t − p|, angle of R_t Rᵀ) without a rotation-vector log (no arctan2 when small)."""
    dx = Tt[0, 3] - T[0, 3]
    dy = Tt[1, 3] - T[1, 3]
    dz = Tt[2, 3] - T[2, 3]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _rel_rot(Tt, T)
    vx = r21 - r12
    vy = r02 - r20
    vz = r10 - r01
    s2 = np.sqrt(vx * vx + vy * vy + vz * vz)  # 2 sin θ
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    if c > 0.0 and s2 < 1e-4:  # θ = asin(s2 / 2) to ~1e-20
        er = 0.5 * s2 * (1.0 + s2 * s2 * (1.0 / 24.0))
    else:
        er = np.arctan2(0.5 * s2, c)
    return np.sqrt(dx * dx + dy * dy + dz * dz), er


@nested(types.Tuple((types.boolean, float64, float64))(_B, float64[::1], _T, float64[:, ::1],
                                                        float64), **_opts)  # fmt: skip
def _polished(model, q, Tt, T, tol):
    """Q polished by Gauss–Newton (its FK was off by > 1e-13); returns (ok, ep, er)."""
    n = q.shape[0]
    _polish(model, q, Tt, T, n, 3)
    for i in range(n):
        q[i] = _wrap(q[i])
    fk_into(model, q, T)
    ep, er = _pose_err(Tt, T)
    return ep <= tol and er <= tol, ep, er


@nested(int64(_B, float64[:, ::1], int64), **_opts)
def _code(blob, W, lane):
    """Configuration bits of a lane: arm, elbow, wrist (θ5 ≥ 0); reversed chains: branch."""
    if int(blob[1]) == 1:  # reversed chains are labelled by branch
        return int(W[R_CODE, lane])
    return int(W[R_LAB, lane]) | (4 if _wrap(W[R_TH + 4, lane]) >= 0.0 else 0)


@njit(**_opts)
def _nearest_equiv(v, lo, hi, ref):
    """The 2π-equivalent of v inside [lo, hi] nearest ref, or NaN when none is inside.

    Unbounded joints keep v.
    """
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return v
    return bounded_equiv(v, lo, hi, ref)


@njit(**_opts)
def _one(Tt, q0):
    """One target and q0 as the (1, 4, 4), (1, dof) batch arrays of :func:`solve_block`."""
    n = q0.shape[0]
    S = np.empty(16 + n)
    T1 = S[:16].reshape((1, 4, 4))
    Q1 = S[16:].reshape((1, n))
    for i in range(4):
        for j in range(4):
            T1[0, i, j] = Tt[i, j]
    for i in range(q0.shape[0]):
        Q1[0, i] = q0[i]
    return T1, Q1


# typed in advance (and compiled by kernels() before the entry points that call it), so
# that a helper process can compile it while this one compiles a family's lanes
# (armature.ik._warmup): the verification is independent of the family
NEAREST_OF_SIG = void(_B, _B, _T, _V, float64, float64[:, ::1], int64, float64[::1],
                      float64[::1], float64[:, ::1], int64)  # fmt: skip


@lazy(NEAREST_OF_SIG, nogil=True)
def _nearest_of(blob, model, Tt, q0, tol, W, l0, out, q, T, allowed):  # noqa: PLR0913
    """The FK-verified solution of lanes l0..l0+7 nearest q0 into out (see cf_nearest).

    q (dof,), T (4, 4) are scratch. Verifies the nearest candidate, then the next on
    failure. Only lanes whose configuration bits c have bit c of ``allowed`` set count.
    """
    dof = int(blob[2])
    lo = blob[CF_LO : CF_LO + dof]
    hi = blob[CF_LO + dof : CF_LO + 2 * dof]
    rd = R_DIST
    n = 0
    nnear = 0
    sing = 0.0
    for s in range(8):
        sing = max(sing, W[R_SING, l0 + s])
        n += int(W[R_OK, l0 + s])
        nnear += int(W[R_NEAR, l0 + s])
        sing = max(sing, W[R_ILL, l0 + s])  # near a family: no proof either (below)
    done = 0  # bit s: lane tried
    found = 0
    for _k in range(8):
        best = -1
        for s in range(8):
            d = W[rd, l0 + s]
            if d < np.inf and not (done >> s) & 1 and (best < 0 or d < W[rd, l0 + best]):
                if allowed == ALL_CONFIGS or (allowed >> _code(blob, W, l0 + s)) & 1:
                    best = s
        if best < 0:
            break
        done |= 1 << best
        lane = l0 + best
        for i in range(dof):
            q[i] = W[R_Q + i, lane]
        fk_into(model, q, T)
        ep, er = _pose_err(Tt, T)
        if ep <= 1e-13 and er <= 1e-13:
            ok = ep <= tol and er <= tol  # q is as the lanes wrote it: in limits
        else:
            ok, ep, er = _polished(model, q, Tt, T, tol)
            if ok:
                # a scalar loop, not np.isfinite(q.sum()): the array sum makes loading this
                # cached kernel import numba's array-math registry (and scipy.linalg)
                for i in range(dof):
                    q[i] = _nearest_equiv(q[i], lo[i], hi[i], q0[i])
                    if not math.isfinite(q[i]):
                        ok = False
        if ok:
            for i in range(dof):
                out[i] = q[i]
            out[dof] = ep
            out[dof + 1] = er
            out[dof + 2] = _code(blob, W, lane)
            found = 1
            break
    if found == 0:
        for i in range(dof):
            out[i] = q0[i]
        out[dof] = np.inf
        out[dof + 1] = np.inf
        out[dof + 2] = -1
    out[dof + 3] = found
    out[dof + 4] = n
    # proven unreachable: no near miss beyond the valid lanes, none in the limits failed
    # FK, and no family (or lane near one) whose other members could lie elsewhere
    out[dof + 6] = 1.0 if (found == 0) & (nnear == n) & (done == 0) & (sing == 0.0) else 0.0
    sing = 0.0
    for s in range(8):
        sing = max(sing, W[R_SING, l0 + s])
    out[dof + 5] = sing


# the entry points call the verification by symbol (see Extern): compiled once
NEAREST_OF = Extern(_nearest_of, "armature_cf_nearest_of")
nearest_of = NEAREST_OF.call


@njit(**_opts)
def _pick(blob, W, l0, qrow, orow, allowed):
    """Lane (0..7, or -1) of lanes l0..l0+7 nearest q0; its q into qrow, info into orow.

    orow (dof + NEAREST_EXTRA,) gets the configuration bits, raw solution count, singular
    flag and (for no candidate) the proof flag of :func:`cf_nearest`; the lane is the
    first candidate of
    :func:`_nearest_of` (lowest |q − q0| among the ``allowed`` configurations, first on
    ties).
    """
    dof = int(blob[2])
    n = 0
    nnear = 0
    sing = 0.0
    ill = 0.0
    best = -1
    for s in range(8):
        sing = max(sing, W[R_SING, l0 + s])
        n += int(W[R_OK, l0 + s])
        nnear += int(W[R_NEAR, l0 + s])
        ill = max(ill, W[R_ILL, l0 + s])
        d = W[R_DIST, l0 + s]
        if d < np.inf and (best < 0 or d < W[R_DIST, l0 + best]):
            if allowed == ALL_CONFIGS or (allowed >> _code(blob, W, l0 + s)) & 1:
                best = s
    orow[dof + 4] = n
    orow[dof + 5] = sing
    orow[dof + 6] = 1.0 if (best < 0) & (nnear == n) & (sing == 0.0) & (ill == 0.0) else 0.0
    if best >= 0:
        for i in range(dof):
            qrow[i] = W[R_Q + i, l0 + best]
        orow[dof + 2] = _code(blob, W, l0 + best)
    return best


@helper
def _sincos_v(x):
    """(cos x, sin x), the bits of :func:`sincos` for |x| < SINCOS_MAX, vectorisable.

    The quadrant is taken in floating point (n − 4⌊n/4⌋): a float64 → int64 conversion
    has no AVX2 instruction, and left the lane loops of the block FK below scalar.
    """
    n, cr, sr = _reduced(x)
    q4 = n - 4.0 * np.floor(n * 0.25)
    odd = (q4 == 1.0) | (q4 == 3.0)
    c = sr if odd else cr
    s = cr if odd else sr
    return (-c if (q4 == 1.0) | (q4 == 2.0) else c), (-s if q4 >= 2.0 else s)


# rows of the verification block of _solutions_of: the running pose (12, row-major 3x4),
# the joint value, its cosine and sine, then the candidates' q (one row a joint)
_B_V = 12
_B_C = 13
_B_S = 14
_B_Q = 16


@njit
def _principal(model):
    """Whether every joint of the packed chain is revolute about a principal axis."""
    k = HEAD
    for _ in range(int(model[N_RECORDS])):
        code = model[k + CODE]
        if not (code == REVOLUTE_X or code == REVOLUTE_Y or code == REVOLUTE_Z):
            return False
        k += REC
    return True


@njit(inline="always")
def _fk_columns(model, B, m):
    """Tip poses of the candidate columns 0..m-1 of B (q in rows _B_Q..) into rows 0..11.

    For chains of principal-axis revolute joints only (:func:`_principal`; others take
    fk_into one candidate at a time: fewer loops to compile).
    :func:`armature.kinematics._kernels.fk_into`'s arithmetic, operation for operation,
    one joint at a time over all columns (SIMD), so every pose is bit for bit the one
    fk_into gives (the tests hold them to it). Inlined into its one caller, which
    allocates B with a constant shape: the compiler then sees that rows do not overlap.
    """
    n = int(model[N_RECORDS])
    for i in range(m):
        B[0, i] = 1.0
        B[1, i] = 0.0
        B[2, i] = 0.0
        B[3, i] = 0.0
        B[4, i] = 0.0
        B[5, i] = 1.0
        B[6, i] = 0.0
        B[7, i] = 0.0
        B[8, i] = 0.0
        B[9, i] = 0.0
        B[10, i] = 1.0
        B[11, i] = 0.0
    k = HEAD
    for j in range(n + 1):
        f = k + T_FIXED
        a00, a01, a02, a03 = model[f], model[f + 1], model[f + 2], model[f + 3]
        a10, a11, a12, a13 = model[f + 4], model[f + 5], model[f + 6], model[f + 7]
        a20, a21, a22, a23 = model[f + 8], model[f + 9], model[f + 10], model[f + 11]
        if model[k + IDENTITY] == 1.0:
            for i in range(m):
                B[3, i] = B[0, i] * a03 + B[1, i] * a13 + B[2, i] * a23 + B[3, i]
                B[7, i] = B[4, i] * a03 + B[5, i] * a13 + B[6, i] * a23 + B[7, i]
                B[11, i] = B[8, i] * a03 + B[9, i] * a13 + B[10, i] * a23 + B[11, i]
        else:
            for i in range(m):
                for r in range(0, 12, 4):
                    x0 = B[r, i]
                    x1 = B[r + 1, i]
                    x2 = B[r + 2, i]
                    B[r + 3, i] = x0 * a03 + x1 * a13 + x2 * a23 + B[r + 3, i]
                    B[r, i] = x0 * a00 + x1 * a10 + x2 * a20
                    B[r + 1, i] = x0 * a01 + x1 * a11 + x2 * a21
                    B[r + 2, i] = x0 * a02 + x1 * a12 + x2 * a22
        if j == n:
            break
        code = model[k + CODE]
        qr = _B_Q + int(model[k + QINDEX])
        mu = model[k + MULT]
        of = model[k + OFFSET]
        big = 0.0
        for i in range(m):
            v = mu * B[qr, i] + of
            B[_B_V, i] = v
            big = max(big, abs(v))
        if big < SINCOS_MAX:
            for i in range(m):
                B[_B_C, i], B[_B_S, i] = _sincos_v(B[_B_V, i])
        else:
            for i in range(m):
                B[_B_C, i], B[_B_S, i] = sincos(B[_B_V, i])
        if code == REVOLUTE_Z:
            for i in range(m):
                c, s = B[_B_C, i], B[_B_S, i]
                for r in range(0, 12, 4):
                    x0, x1 = B[r, i], B[r + 1, i]
                    B[r, i] = x0 * c + x1 * s
                    B[r + 1, i] = x1 * c - x0 * s
        elif code == REVOLUTE_X:
            for i in range(m):
                c, s = B[_B_C, i], B[_B_S, i]
                for r in range(0, 12, 4):
                    x1, x2 = B[r + 1, i], B[r + 2, i]
                    B[r + 1, i] = x1 * c + x2 * s
                    B[r + 2, i] = x2 * c - x1 * s
        else:  # REVOLUTE_Y
            for i in range(m):
                c, s = B[_B_C, i], B[_B_S, i]
                for r in range(0, 12, 4):
                    x0, x2 = B[r, i], B[r + 2, i]
                    B[r, i] = x0 * c - x2 * s
                    B[r + 2, i] = x0 * s + x2 * c
        k += REC


@njit(inline="always")
def _errors_of_columns(Tt, B, m):
    """:func:`_pose_err` of the poses in columns 0..m-1 of B, the same bits.

    |e_pos| into row _B_V, |e_rot| into row _B_C: the same operations in the same order.
    """
    t00, t01, t02, t03 = Tt[0, 0], Tt[0, 1], Tt[0, 2], Tt[0, 3]
    t10, t11, t12, t13 = Tt[1, 0], Tt[1, 1], Tt[1, 2], Tt[1, 3]
    t20, t21, t22, t23 = Tt[2, 0], Tt[2, 1], Tt[2, 2], Tt[2, 3]
    for i in range(m):
        dx = t03 - B[3, i]
        dy = t13 - B[7, i]
        dz = t23 - B[11, i]
        r00 = t00 * B[0, i] + t01 * B[1, i] + t02 * B[2, i]
        r01 = t00 * B[4, i] + t01 * B[5, i] + t02 * B[6, i]
        r02 = t00 * B[8, i] + t01 * B[9, i] + t02 * B[10, i]
        r10 = t10 * B[0, i] + t11 * B[1, i] + t12 * B[2, i]
        r11 = t10 * B[4, i] + t11 * B[5, i] + t12 * B[6, i]
        r12 = t10 * B[8, i] + t11 * B[9, i] + t12 * B[10, i]
        r20 = t20 * B[0, i] + t21 * B[1, i] + t22 * B[2, i]
        r21 = t20 * B[4, i] + t21 * B[5, i] + t22 * B[6, i]
        r22 = t20 * B[8, i] + t21 * B[9, i] + t22 * B[10, i]
        vx = r21 - r12
        vy = r02 - r20
        vz = r10 - r01
        B[_B_S, i] = np.sqrt(vx * vx + vy * vy + vz * vz)  # 2 sin θ
        B[_B_V + 3, i] = 0.5 * (r00 + r11 + r22 - 1.0)
        B[_B_V, i] = np.sqrt(dx * dx + dy * dy + dz * dz)
    for i in range(m):  # the angle: a libm call only where the series does not hold
        s2 = B[_B_S, i]
        c = B[_B_V + 3, i]
        if c > 0.0 and s2 < 1e-4:
            B[_B_C, i] = 0.5 * s2 * (1.0 + s2 * s2 * (1.0 / 24.0))
        else:
            B[_B_C, i] = np.arctan2(0.5 * s2, c)


@lazy(types.UniTuple(float64, 3)(_B, _T, _V, float64, float64[::1]), nogil=True)
def _polish_one(blob, Tt, q0, tol, q):
    """:func:`_polished` q, then each joint its in-limit equivalent nearest q0 (NaN: none).

    Returns (ok 1/0, |e_pos|, |e_rot|). The rare path of :func:`_solutions_of` (FK off
    by more than 1e-13), called by symbol, not inlined into its loop.
    """
    dof = int(blob[2])
    T = np.empty((4, 4))
    ok, ep, er = _polished(blob[int(blob[3]) :], q, Tt, T, tol)
    for i in range(dof):
        q[i] = _nearest_equiv(q[i], blob[CF_LO + i], blob[CF_LO + dof + i], q0[i])
    return (1.0 if ok else 0.0), ep, er


POLISH_ONE = Extern(_polish_one, "armature_cf_polish_one")
polish_one = POLISH_ONE.call


SOLUTIONS_OF_SIG = int64(_B, _T, _V, float64, int64, float64[:, ::1], float64[::1])


@lazy(SOLUTIONS_OF_SIG, calls=(POLISH_ONE,), nogil=True)
def _solutions_of(blob, Tt, q0, tol, equivalents, W, buf):  # noqa: PLR0912, PLR0915
    """The solutions of a target's lanes 0..7 of W (see cf_solve): verified, sorted, in buf.

    Every family's ``cf_solve`` calls this one kernel by symbol (compiled once). The FK
    of all candidates (lanes valid and inside the limits) is one block, SIMD over the
    candidates (:func:`_fk_columns`); only a candidate whose FK misses by more than 1e-13
    takes the scalar Gauss–Newton polish. Results are those of one fk_into and
    :func:`_pose_err` per candidate, bit for bit.
    """
    dof = int(blob[2])
    model = blob[int(blob[3]) :]
    lo = blob[CF_LO : CF_LO + dof]
    hi = blob[CF_LO + dof : CF_LO + 2 * dof]
    cap = (buf.shape[0] - 6) // (dof + 3)
    o_code = cap * dof
    o_ep = o_code + cap
    o_er = o_ep + cap
    o_info = buf.shape[0] - 6
    # the verification block (constant shape: SIMD, see _fk_columns) and the candidates'
    # lanes
    B = np.empty((_B_Q + MAX_DOF, 8))
    ints = np.empty(8 + cap, np.int64)  # the candidates' lanes, then the sort's order
    lane = ints[:8]
    n = 0
    n_lim = 0
    n_fk = 0
    sing = 0
    count = 0
    nnear = 0
    ill = 0.0
    m = 0
    for s in range(8):
        nnear += int(W[R_NEAR, s])
        ill = max(ill, W[R_ILL, s])
        if W[R_SING, s] != 0.0:
            sing = 1
        if W[R_OK, s] == 0.0:
            continue
        n += 1
        if not W[R_DIST, s] < np.inf:  # some joint has no equivalent inside its limits
            n_lim += 1
            continue
        for i in range(dof):  # each joint its in-limit equivalent nearest q0
            B[_B_Q + i, m] = W[R_Q + i, s]
        lane[m] = s
        m += 1
    if _principal(model):
        _fk_columns(model, B, m)
        _errors_of_columns(Tt, B, m)
    else:  # general axes, prismatic joints: fk_into a candidate at a time (same bits)
        qs = np.empty(dof)
        Ts = np.empty((4, 4))
        for c in range(m):
            for i in range(dof):
                qs[i] = B[_B_Q + i, c]
            fk_into(model, qs, Ts)
            B[_B_V, c], B[_B_C, c] = _pose_err(Tt, Ts)
    fast = equivalents == 0 and cap >= 8
    for c in range(m):
        if B[_B_V, c] > 1e-13 or B[_B_C, c] > 1e-13:
            fast = False  # a candidate to polish: the general path below
    if fast:
        # one value a joint and no polish: the candidates' columns are the solutions, their
        # |q − q0|² the lanes' own (the same sum, in the same order); a stable insertion
        # sort, and the rows written straight from the block
        keep = ints[8:16]
        for c in range(m):
            if B[_B_V, c] <= tol and B[_B_C, c] <= tol:
                keep[count] = c
                count += 1
            else:
                n_fk += 1
        for k in range(1, count):
            c = keep[k]
            d = W[R_DIST, lane[c]]
            j = k
            while j > 0 and W[R_DIST, lane[keep[j - 1]]] > d:
                keep[j] = keep[j - 1]
                j -= 1
            keep[j] = c
        for k in range(count):
            c = keep[k]
            for i in range(dof):
                buf[k * dof + i] = B[_B_Q + i, c]
            buf[o_code + k] = float(_code(blob, W, lane[c]))
            buf[o_ep + k] = B[_B_V, c]
            buf[o_er + k] = B[_B_C, c]
        buf[o_info] = n
        buf[o_info + 1] = sing
        buf[o_info + 2] = n_fk
        buf[o_info + 3] = n_lim
        buf[o_info + 4] = nnear
        buf[o_info + 5] = ill
        return count
    # scratch: q, the unsorted results q (cap, dof, row-major), code, ep, er, |q − q0|²
    # (cap each), 2π-equivalents (dof, 8, row-major) and their counts (dof); flat (a
    # reshape is a runtime call)
    u0 = dof
    u1 = u0 + cap * (dof + 4)
    S = np.empty(u1 + 9 * dof)
    q = S[:dof]
    outq = S[u0 : u0 + cap * dof]
    oc = S[u0 + cap * dof : u0 + cap * (dof + 1)]
    oep = S[u0 + cap * (dof + 1) : u0 + cap * (dof + 2)]
    oer = S[u0 + cap * (dof + 2) : u0 + cap * (dof + 3)]
    dist = S[u0 + cap * (dof + 3) : u1]
    cand = S[u1 : u1 + 8 * dof]
    ncand = S[u1 + 8 * dof : u1 + 9 * dof]
    for c in range(m):
        s = lane[c]
        for i in range(dof):
            q[i] = B[_B_Q + i, c]
        ep = B[_B_V, c]
        er = B[_B_C, c]
        if ep > 1e-13 or er > 1e-13:
            okf, ep, er = polish_one(blob, Tt, q0, tol, q)
            ok = okf != 0.0
        else:
            ok = ep <= tol and er <= tol
        if not ok:
            n_fk += 1
            continue
        code = float(_code(blob, W, s))
        total = 1
        for i in range(dof):
            k = 0
            if not (np.isfinite(lo[i]) and np.isfinite(hi[i])) or equivalents == 0:
                cand[8 * i] = q[i]
                k = 1 if q[i] == q[i] else 0  # NaN: polishing moved it across a limit
            else:
                for kk in range(-3, 4):
                    v = q[i] + TWO_PI * kk
                    if v >= lo[i] and v <= hi[i] and k < 8:
                        cand[8 * i + k] = v
                        k += 1
            ncand[i] = k
            total *= k
        if total == 0:
            n_lim += 1
            continue
        for c2 in range(total):
            if count >= cap:
                break
            r = c2
            d2 = 0.0
            if total == 1:  # one value a joint (no integer division)
                for i in range(dof):
                    v = cand[8 * i]
                    outq[count * dof + i] = v
                    d2 += (v - q0[i]) * (v - q0[i])
            else:
                for i in range(dof):
                    ni = int(ncand[i])
                    v = cand[8 * i + r % ni]
                    r //= ni
                    outq[count * dof + i] = v
                    d2 += (v - q0[i]) * (v - q0[i])
            dist[count] = d2
            oc[count] = code
            oep[count] = ep
            oer[count] = er
            count += 1
    order = ints[8 : 8 + count]
    if count <= 16:  # stable insertion sort
        for k in range(count):
            j = k
            while j > 0 and dist[order[j - 1]] > dist[k]:
                order[j] = order[j - 1]
                j -= 1
            order[j] = k
    else:  # stable bottom-up merge sort (np.argsort's mergesort: 7 s more to compile)
        tmp = np.empty(count, dtype=np.int64)
        for k in range(count):
            order[k] = k
        width = 1
        while width < count:
            for lo_ in range(0, count, 2 * width):
                mid = min(lo_ + width, count)
                end = min(lo_ + 2 * width, count)
                a, b, k = lo_, mid, lo_
                while a < mid and b < end:
                    if dist[order[b]] < dist[order[a]]:
                        tmp[k] = order[b]
                        b += 1
                    else:
                        tmp[k] = order[a]
                        a += 1
                    k += 1
                while a < mid:
                    tmp[k] = order[a]
                    a += 1
                    k += 1
                while b < end:
                    tmp[k] = order[b]
                    b += 1
                    k += 1
            order, tmp = tmp, order
            width *= 2
    for k in range(count):
        j = order[k]
        for i in range(dof):
            buf[k * dof + i] = outq[j * dof + i]
        buf[o_code + k] = oc[j]
        buf[o_ep + k] = oep[j]
        buf[o_er + k] = oer[j]
    buf[o_info] = n
    buf[o_info + 1] = sing
    buf[o_info + 2] = n_fk
    buf[o_info + 3] = n_lim
    buf[o_info + 4] = nnear
    buf[o_info + 5] = ill
    return count


# every family's cf_solve calls it by symbol (see Extern): compiled once
SOLUTIONS_OF = Extern(_solutions_of, "armature_cf_solutions_of")
solutions_of = SOLUTIONS_OF.call


NEAREST_SIG = types.UniTuple(float64, NEAREST_EXTRA)(_B, _T, _V, float64, float64[::1])
RAW_SIG = void(_B, _T, float64[:, ::1], int64[::1], int64[::1])
SOLVE_SIG = int64(_B, _T, _V, float64, int64, float64[::1])
CF_BATCH_SIG = void(_B, _TT, _VV, float64, int64, int64, float64[:, ::1])
_CHUNK = 64  # targets a parallel task: one block FK checks their nearest candidates


class Family(NamedTuple):
    """The closed-form entry points of one family (:mod:`armature.ik._lanes`' kinds).

    Each compiles (or loads from numba's cache) when first asked for, through
    :func:`kernels`: a PUMA never compiles the UR family's lanes, an ``ik`` call never the
    batch kernel.
    """

    nearest: Any
    batch: Any
    raw: Any
    solve: Any


def _family(kind: int) -> Family:  # noqa: PLR0915
    """The entry points of family ``kind`` (a closure constant: only its lanes compile)."""
    solve = SOLVE_EXTERNS[kind]

    @lazy(NEAREST_SIG, calls=(solve, NEAREST_OF), nogil=True)
    def cf_nearest(blob, Tt, q0, tol, out):
        """The FK-verified closed-form solution nearest q0 (2π-equivalents included).

        ``out`` (dof + NEAREST_EXTRA,): q, then |e_pos|, |e_rot|, configuration bits, found
        (1/0, or a negative CF_* status for bad inputs), raw solution count, singular family,
        proof (1: no solution exists, so a numeric solver need not be tried; see _nearest_of).
        Without a solution q is q0 and the errors are inf. Returns out[dof:] as a tuple (from
        Python, cheaper than reading them back from the array).
        """
        dof = int(blob[2])
        bad = _check_inputs(blob, Tt, q0)
        if bad != 0:
            out[dof + 3] = bad
            return (np.inf, np.inf, -1.0, float(bad), 0.0, 0.0, 0.0)
        W = solve_kind(kind, blob, Tt[None], q0[None], 0, 8)
        S = np.empty(16 + dof)
        nearest_of(blob, blob[int(blob[3]) :], Tt, q0, tol, W, 0, out, S[16:],
                    S[:16].reshape((4, 4)), ALL_CONFIGS)  # fmt: skip
        return (out[dof], out[dof + 1], out[dof + 2], out[dof + 3], out[dof + 4], out[dof + 5],
                out[dof + 6])  # fmt: skip

    @lazy(CF_BATCH_SIG, calls=(solve, NEAREST_OF), parallel=True, nogil=True)
    def cf_batch(blob, Ts, Q0, tol, threads, allowed, out):
        """:func:`cf_nearest` for every target Ts[i] from Q0[i]; out (N, dof + NEAREST_EXTRA).

        ``allowed``: bit c set for every configuration c (bits of :func:`_code`) that may be
        chosen (ALL_CONFIGS: any). ``threads``: numba's thread count (a chunk is smaller when
        that keeps them all busy; asked here, numba's count would make the kernel uncacheable).

        Blocks of LANES / 8 targets are solved together (one SIMD pass over their branches);
        the nearest candidate of every target of a chunk is checked by one block FK (SIMD over
        the chunk), and only a target whose candidate is off by more than 1e-13 goes through
        the scalar path of :func:`cf_nearest` (polish, next candidates). Chunks run in
        parallel. Results are those of :func:`cf_nearest`, bit for bit.
        """
        N = Ts.shape[0]
        dof = int(blob[2])
        model = blob[int(blob[3]) :]
        per = LANES // 8
        # chunks of up to _CHUNK targets, smaller when that leaves a thread idle
        ch = per * max(1, min(_CHUNK // per, -(-N // (per * max(1, threads)))))
        for c in prange((N + ch - 1) // ch):
            c0 = c * ch
            nc = min(ch, N - c0)
            Qc = np.zeros((_CHUNK, dof))  # zeros: a target without a candidate gets a finite FK
            Tc = np.empty((_CHUNK, 4, 4))
            lane = np.empty(_CHUNK, np.int64)
            for b0 in range(0, nc, per):
                nt = min(per, nc - b0)
                W = solve_kind(kind, blob, Ts, Q0, c0 + b0, 8 * nt)
                for k in range(nt):
                    t = b0 + k
                    lane[t] = _pick(blob, W, 8 * k, Qc[t], out[c0 + t], allowed)
            _fk_block(model, Qc, Tc, 0, nc)
            S = np.empty(16 + dof)
            T = S[:16].reshape((4, 4))
            q = S[16:]
            for t in range(nc):
                o = out[c0 + t]
                if lane[t] < 0:  # no candidate: as cf_nearest reports it
                    for i in range(dof):
                        o[i] = Q0[c0 + t, i]
                    o[dof] = np.inf
                    o[dof + 1] = np.inf
                    o[dof + 2] = -1
                    o[dof + 3] = 0
                    continue
                ep, er = _pose_err(Ts[c0 + t], Tc[t])
                if ep <= 1e-13 and er <= 1e-13 and ep <= tol and er <= tol:
                    for i in range(dof):
                        o[i] = Qc[t, i]
                    o[dof] = ep
                    o[dof + 1] = er
                    o[dof + 3] = 1
                    o[dof + 6] = 0.0
                else:  # the scalar path from the start: polish, then the next candidates
                    W = solve_kind(kind, blob, Ts, Q0, c0 + t, 8)
                    nearest_of(blob, model, Ts[c0 + t], Q0[c0 + t], tol, W, 0, o, q, T, allowed)

    @lazy(RAW_SIG, calls=(solve,), nogil=True)
    def cf_raw(blob, Tt, sols, branch, singular):
        """Raw joint values θ (up to 8 x 6) of the closed form of Tt, no checks (benchmarks).

        ``sols`` (8, 6) θ [rad] of the valid branches first, ``branch`` (8,) their branch
        codes, ``singular`` (2,): [number of valid branches, singular family met].
        """
        dof = int(blob[2])
        T1, Q1 = _one(Tt, np.zeros(dof))
        W = solve_kind(kind, blob, T1, Q1, 0, 8)
        n = 0
        sing = 0
        for s in range(8):
            if W[R_SING, s] != 0.0:
                sing = 1
            if W[R_OK, s] != 0.0:
                for i in range(6):
                    sols[n, i] = W[R_TH + i, s]
                branch[n] = int(W[R_CODE, s])
                n += 1
        singular[0] = n
        singular[1] = sing

    @lazy(SOLVE_SIG, calls=(solve, SOLUTIONS_OF), nogil=True)
    def cf_solve(blob, Tt, q0, tol, equivalents, buf):
        """Every closed-form solution of Tt, in limits, FK-verified, sorted by |q − q0|.

        ``equivalents`` 1 adds every 2π-equivalent inside the limits (joints whose range
        exceeds 2π); 0 keeps one value per joint, the in-limit equivalent nearest q0.
        ``buf`` holds, for a capacity K = (len − 6) // (dof + 3): q (K·dof, row-major),
        configuration bits (K), |e_pos| (K), |e_rot| (K), then [raw solutions, singular
        family, rejected by FK, outside limits, near misses (branches valid or missing by
        at most the proof margin of armature.ik._lanes), near a family (1/0)].
        Returns the number of solutions, or a negative CF_* status for bad inputs.
        The lanes are this family's; the verification, limits and sort are
        :func:`_solutions_of`, one kernel for every family.
        """
        bad = _check_inputs(blob, Tt, q0)
        if bad != 0:
            return bad
        # views as a batch of one (a new axis: no copy, no allocation)
        W = solve_kind(kind, blob, Tt[None], q0[None], 0, 8)
        return solutions_of(blob, Tt, q0, tol, equivalents, W, buf)

    return Family(cf_nearest, cf_batch, cf_raw, cf_solve)


FAMILIES = {k: _family(k) for k in (KIND_SW_PARALLEL, KIND_SW_INTERSECT, KIND_THREE_PARALLEL)}


def kernels(kind: int, which: str) -> Any:
    """Entry point ``which`` (a :class:`Family` field) of family ``kind``, compiled.

    The family's block solver (and for ``nearest``, ``batch`` the FK verification) are
    compiled once, first, and every entry point calls them by symbol (see
    :class:`~armature.kinematics._kernels._sig.Extern`; :func:`ready` sees to it).
    """
    return ready(getattr(FAMILIES[kind], which))


def entry_point(kind: int, which: str) -> Any:
    """:func:`kernels`' compiled entry point (no type dispatch)."""
    kernels(kind, which)
    return entry(getattr(FAMILIES[kind], which))


def is_cached(kind: int, which: str) -> bool:
    """Whether entry point ``which`` of family ``kind`` is in numba's on-disk cache."""
    return cached(getattr(FAMILIES[kind], which))
