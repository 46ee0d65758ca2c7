"""Compiled numeric IK kernels: damped least squares, batches, closed-form polishing.

Levenberg–Marquardt / damped least squares for one target or a batch, and the
Gauss–Newton polish of closed-form solutions. Kernels take only arrays and scalars and
write into caller-allocated outputs. They call the FK/Jacobian kernels of
:mod:`armature.kinematics._kernels` (``fk_into``, ``jac_into``) on the packed chain. The
closed forms are in :mod:`armature.ik._lanes` (the subproblems, as SIMD lanes) and
:mod:`armature.ik._cf_kernels` (verification, selection, batches).
"""

from __future__ import annotations

import numpy as np
from numba import float64, get_num_threads, int64, njit, prange, set_num_threads, types, void

from armature._checks import LAST_ROW_TOL, ORTHONORMAL_TOL
from armature.ik._lanes import TWO_PI, _wrap
from armature.ik._layout import (
    CF_BAD_LAST_ROW,
    CF_BAD_Q0,
    CF_BAD_T,
    CF_NONFINITE_Q0,
    CF_NONFINITE_T,
    CF_NOT_RIGID,
)
from armature.kinematics._kernels import fk_into, jac_into
from armature.kinematics._kernels._sig import lazy, nested

_opts = {"cache": True, "nogil": True, "error_model": "numpy"}


def threads() -> int:
    """The threads numba's parallel kernels use (numba stays in the kernel modules)."""
    return int(get_num_threads())


def on_this_thread(kernel, *args):  # type: ignore[no-untyped-def]
    """``kernel(*args)``, a parallel kernel, run on the calling thread alone.

    numba's thread count is the calling thread's own setting: 1 for this call, then back.
    The pool is not woken (on a busy machine it waits for a thread whose core runs another
    process: milliseconds).
    """
    n = get_num_threads()
    set_num_threads(1)
    try:
        kernel(*args)
    finally:
        set_num_threads(n)


# ------------------------------------------------------------------ shared numeric pieces


@njit(inline="always")
def _rel_rot(Rt, T):
    """The 9 entries of Rt Rᵀ (row-major), R the rotation of the pose T."""
    return (
        Rt[0, 0] * T[0, 0] + Rt[0, 1] * T[0, 1] + Rt[0, 2] * T[0, 2],
        Rt[0, 0] * T[1, 0] + Rt[0, 1] * T[1, 1] + Rt[0, 2] * T[1, 2],
        Rt[0, 0] * T[2, 0] + Rt[0, 1] * T[2, 1] + Rt[0, 2] * T[2, 2],
        Rt[1, 0] * T[0, 0] + Rt[1, 1] * T[0, 1] + Rt[1, 2] * T[0, 2],
        Rt[1, 0] * T[1, 0] + Rt[1, 1] * T[1, 1] + Rt[1, 2] * T[1, 2],
        Rt[1, 0] * T[2, 0] + Rt[1, 1] * T[2, 1] + Rt[1, 2] * T[2, 2],
        Rt[2, 0] * T[0, 0] + Rt[2, 1] * T[0, 1] + Rt[2, 2] * T[0, 2],
        Rt[2, 0] * T[1, 0] + Rt[2, 1] * T[1, 1] + Rt[2, 2] * T[1, 2],
        Rt[2, 0] * T[2, 0] + Rt[2, 1] * T[2, 1] + Rt[2, 2] * T[2, 2],
    )


@njit(inline="always")
def pose_status(Tt):
    """0 when Tt is a pose by :func:`armature._checks.as_pose`'s rule, else its CF_* code.

    The compiled twin of that rule (shape, finite, max |RᵀR − I| ≤ ORTHONORMAL_TOL,
    det R > 0, last row [0, 0, 0, 1] to LAST_ROW_TOL), for the hot paths of the closed
    form and of the numeric solver; the tests hold the two to the same verdicts. Inlined
    by numba (a few lines: a compiled function of its own cost the numeric solver's cold
    start ~0.5 s).
    """
    if Tt.shape[0] != 4 or Tt.shape[1] != 4:
        return CF_BAD_T
    for i in range(4):
        for j in range(4):
            if not np.isfinite(Tt[i, j]):
                return CF_NONFINITE_T
    err = 0.0
    for i in range(3):
        for j in range(i, 3):
            d = Tt[0, i] * Tt[0, j] + Tt[1, i] * Tt[1, j] + Tt[2, i] * Tt[2, j]
            err = max(err, abs(d - 1.0) if i == j else abs(d))
    det = (Tt[0, 0] * (Tt[1, 1] * Tt[2, 2] - Tt[1, 2] * Tt[2, 1])
           - Tt[0, 1] * (Tt[1, 0] * Tt[2, 2] - Tt[1, 2] * Tt[2, 0])
           + Tt[0, 2] * (Tt[1, 0] * Tt[2, 1] - Tt[1, 1] * Tt[2, 0]))  # fmt: skip
    if not (err <= ORTHONORMAL_TOL and det > 0.0):
        return CF_NOT_RIGID
    if not (abs(Tt[3, 0]) <= LAST_ROW_TOL and abs(Tt[3, 1]) <= LAST_ROW_TOL
            and abs(Tt[3, 2]) <= LAST_ROW_TOL and abs(Tt[3, 3] - 1.0) <= LAST_ROW_TOL):  # fmt: skip
        return CF_BAD_LAST_ROW
    return 0


# the helpers several kernels call, one signature each (see nested): read-only inputs of
# any layout where callers differ, C-contiguous scratch and outputs
_RO2 = types.Array(float64, 2, "A", readonly=True)
_RO1C = types.Array(float64, 1, "C", readonly=True)


@nested(float64(_RO2, float64[:, ::1], float64[::1]), **_opts)
def _rot_error(Rt, T, w):
    """Write log(Rt Rᵀ) (rotation vector, world axes) into w (3,); return its angle."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _rel_rot(Rt, T)
    vx = r21 - r12
    vy = r02 - r20
    vz = r10 - r01
    s2 = np.sqrt(vx * vx + vy * vy + vz * vz)  # 2 sin θ
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    th = np.arctan2(0.5 * s2, c)
    if c > -0.99 or s2 > 1e-3:
        f = 0.5 if s2 < 1e-12 else th / s2
        w[0] = f * vx
        w[1] = f * vy
        w[2] = f * vz
        return th
    # near π: the axis from the symmetric part (diagonal), signs from the skew part
    ax = np.sqrt(max(0.0, (r00 - c) / (1.0 - c)))
    ay = np.sqrt(max(0.0, (r11 - c) / (1.0 - c)))
    az = np.sqrt(max(0.0, (r22 - c) / (1.0 - c)))
    if ax >= ay and ax >= az:
        ay = ay if (r01 + r10) >= 0 else -ay
        az = az if (r02 + r20) >= 0 else -az
        if vx < 0:
            ax, ay, az = -ax, -ay, -az
    elif ay >= az:
        ax = ax if (r01 + r10) >= 0 else -ax
        az = az if (r12 + r21) >= 0 else -az
        if vy < 0:
            ax, ay, az = -ax, -ay, -az
    else:
        ax = ax if (r02 + r20) >= 0 else -ax
        ay = ay if (r12 + r21) >= 0 else -ay
        if vz < 0:
            ax, ay, az = -ax, -ay, -az
    n = np.sqrt(ax * ax + ay * ay + az * az)
    w[0] = th * ax / n
    w[1] = th * ay / n
    w[2] = th * az / n
    return th


@nested(types.UniTuple(float64, 3)(_RO2, float64[:, ::1], _RO1C, float64[::1]), **_opts)
def _pose_error(Tt, T, mask, e):
    """Masked error e (6,) = [p_t − p; log(R_t Rᵀ)]; returns (|e_pos|, |e_rot|, ½ eᵀe)."""
    e[0] = (Tt[0, 3] - T[0, 3]) * mask[0]
    e[1] = (Tt[1, 3] - T[1, 3]) * mask[1]
    e[2] = (Tt[2, 3] - T[2, 3]) * mask[2]
    w = e[3:6]
    if mask[3] == 0.0 and mask[4] == 0.0 and mask[5] == 0.0:
        w[0] = 0.0
        w[1] = 0.0
        w[2] = 0.0
    else:
        _rot_error(Tt, T, w)
        w[0] *= mask[3]
        w[1] *= mask[4]
        w[2] *= mask[5]
    ep = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    er = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    return ep, er, 0.5 * (ep * ep + er * er)


@nested(types.boolean(float64[:, ::1], float64[::1], int64), **_opts)
def _chol_solve(A, b, n):
    """Solve A x = b in place (b becomes x) for symmetric positive definite A (n x n).

    Returns False when A is not numerically positive definite.
    """
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if s <= 0.0:
            return False
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * b[k]
        b[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= A[k, i] * b[k]
        b[i] = s / A[i, i]
    return True


@njit(**_opts)
def _rand(state):
    """splitmix64: (new state, uniform in [0, 1))."""
    state = state + np.uint64(0x9E3779B97F4A7C15)
    z = state
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return state, float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


# ------------------------------------------------------------------ numeric IK (LM / DLS)

# info columns of the numeric solver
INFO_SUCCESS = 0
INFO_POS = 1
INFO_ROT = 2
INFO_ITERS = 3
INFO_ATTEMPTS = 4
INFO_REASON = 5
INFO_WIDTH = 6
# reason codes
REASON_OK = 0
REASON_BUDGET = 1  # iterations/restarts spent
REASON_LIMITS = 2  # best attempt ended pressed against joint limits


_LB = types.Array(float64, 1, "C", readonly=True)
_LT = types.Array(float64, 2, "A", readonly=True)
_LQ = types.Array(float64, 1, "A", readonly=True)
_LTT = types.Array(float64, 3, "A", readonly=True)
_LQQ = types.Array(float64, 2, "A", readonly=True)
_LI = types.Array(int64, 1, "C", readonly=True)
# option record of the numeric kernels: one float64 array, a value per named slot (as the
# outputs use INFO_*), so that an option is added in one place, not in every signature
OPT_TOL_POS = 0  # position tolerance [m]
OPT_TOL_ROT = 1  # rotation tolerance [rad]
OPT_MAX_ITER = 2  # iterations per attempt
OPT_FROM = 3  # first attempt index to run
OPT_TO = 4  # one past the last attempt index
OPT_SEED = 5  # seed of the restarts (an integer below 2**53, exact in a float64)
OPT_NULLSPACE = 6  # gain of the self-motion after convergence (0 disables)
OPT_NS_LIMITS = 7  # 0: the self-motion goes toward q0; 1: away from the limits
OPT_MAX_STEP = 8  # bound on max |Δq_i| per iteration [rad | m]
OPT_WIDTH = 9
# rows of the bounds block (3, dof)
BOUND_LO = 0  # strict lower bounds (already inside the limits)
BOUND_HI = 1  # strict upper bounds
BOUND_WRAP = 2  # 1.0 for continuous joints (wrapped to [−π, π))
BOUND_PERIOD = 3  # the pose's period in the joint (2π / |mult| for a revolute joint), or 0
BOUND_ROWS = 4

_LBB = types.Array(float64, 2, "C", readonly=True)
# (status, |e_pos|, |e_rot|, iterations, attempts, reason): see lm_solve
LM_RETURN = types.Tuple((int64, float64, float64, int64, int64, int64))
_LM_SIG = LM_RETURN(_LB, _LBB, _LT, _LQ, _LB, _LB, float64[::1], float64[::1])
_LM_BATCH_SIG = void(_LB, _LBB, _LTT, _LQQ, _LI, _LB, _LB, float64[:, ::1], float64[:, ::1])


@njit(**_opts)
def _dls(J, e, mask, q, lo, hi, mu, A, g, dq, free, Jm, n):
    """Damped least-squares step dq (n,) for the masked error e, limits as an active set.

    Solves (Jᵀ W J + μ I) dq = Jᵀ W e (W: the mask, squared); joints that the step would
    push through a limit they are pressed against leave the system (free[i] = 0) and the
    step is solved again for the others. Jm (6, n) is scratch: J with its rows weighted
    once, so that the products below are plain dot products (no branch, no mask factor
    in the inner loops: about a third of the step's time). Returns False when the system
    is not positive definite.
    """
    for r in range(6):
        w = mask[r]
        for i in range(n):
            Jm[r, i] = J[r, i] * w
    for i in range(n):
        free[i] = 1.0
    for _pass in range(3):
        for i in range(n):
            fi = free[i]
            s = 0.0
            for r in range(6):
                s += Jm[r, i] * e[r]
            g[i] = s * fi
            for j in range(i + 1):
                s = 0.0
                for r in range(6):
                    s += Jm[r, i] * Jm[r, j]
                A[i, j] = s * (fi * free[j])
            A[i, i] += mu if fi != 0.0 else 1.0
        for i in range(n):
            dq[i] = g[i]
        if not _chol_solve(A, dq, n):
            return False
        changed = False
        for i in range(n):
            if free[i] != 0.0 and (
                (q[i] <= lo[i] + 1e-12 and dq[i] < 0.0) or (q[i] >= hi[i] - 1e-12 and dq[i] > 0.0)
            ):
                free[i] = 0.0
                changed = True
        if not changed:
            break
    return True


@njit(**_opts)
def _ns_goal(lo, hi, q0, ns_limits, i):
    """(goal, weight) of joint i for the self-motion: q0, or the middle of its range."""
    if ns_limits == 0:
        return q0[i], 1.0
    r = hi[i] - lo[i]
    return 0.5 * (lo[i] + hi[i]), ((TWO_PI / r) ** 2 if r < np.inf else 0.0)


@njit(**_opts)
def _ns_cost(lo, hi, q0, ns_limits, q, n):
    f = 0.0
    for i in range(n):
        c, w = _ns_goal(lo, hi, q0, ns_limits, i)
        f += w * (q[i] - c) * (q[i] - c)
    return f


_NS_ITERS = 20  # self-motion steps after convergence
# the damping schedule: μ = λ E, λ from _LAM0, times _LAM_DOWN after a kept step and
# _LAM_UP after a refused one; a start whose E fell by less than 1 − _STALL_F over the
# last 4 iterations is abandoned for the next (chosen on 1,000 random targets
# each of the Panda, the iiwa 14 and the UR5: success unchanged, the 95th percentile of
# iterations 159 -> 56, 18 -> 16, 199 -> 72; bench_tracik.py)
_LAM0 = 0.3
_LAM_DOWN = 0.5
_LAM_UP = 4.0
_STALL_F = 0.8


@njit(**_opts)
def _self_motion(  # noqa: PLR0913, PLR0912
    model, lo, hi, wrapmask, Tt, q0, mask, tol_pos, tol_rot, gain, ns_limits, max_step, q,
    T, J, e, A, g, dq, free, qn, Jm,
):  # fmt: skip
    """Move a converged q (J, T at q) along the self-motion toward the null-space goal.

    Each step takes gain · (I − J⁺J) ∇ toward the goal (q0, or the middle of the ranges
    weighted by (2π / range)², Liégeois' joint-range criterion), pulls the pose back by
    two damped Gauss–Newton steps, and is kept only if the pose is still within the
    tolerances, inside the limits, and the goal is nearer; a refused step quarters the
    gain. So redundancy resolution never costs a solution. Returns (iterations, ep, er).
    """
    n = q.shape[0]
    z = np.empty(n)  # scratch of the projection (a solve makes one self-motion)
    y = np.empty(6)
    JJ = np.empty((6, 6))
    f = _ns_cost(lo, hi, q0, ns_limits, q, n)
    it = 0
    fk_into(model, q, T)
    ep, er, _ = _pose_error(Tt, T, mask, e)
    for _k in range(_NS_ITERS):
        if gain < 1e-3 or f < 1e-14:  # a few refusals, or at the goal
            break
        jac_into(model, q, T, J)
        for i in range(n):
            c, w = _ns_goal(lo, hi, q0, ns_limits, i)
            z[i] = w * (c - q[i])
        # (I − J⁺J) z with J⁺ = Jᵀ (J Jᵀ + εI)⁻¹, the masked rows of J
        for r in range(6):
            s = 0.0
            for i in range(n):
                s += J[r, i] * mask[r] * z[i]
            y[r] = s
            for c2 in range(r + 1):
                s = 0.0
                for i in range(n):
                    s += J[r, i] * J[c2, i] * mask[r] * mask[c2]
                JJ[r, c2] = s
            JJ[r, r] += 1e-9
        if not _chol_solve(JJ, y, 6):
            break
        big = 0.0
        for i in range(n):
            s = z[i]
            for r in range(6):
                s -= J[r, i] * mask[r] * y[r]
            dq[i] = gain * s
            big = max(big, abs(dq[i]))
        if big < 1e-9:  # the goal's gradient is (nearly) normal to the self-motion
            break
        sc = 1.0 if big <= max_step else max_step / big
        for i in range(n):
            v = q[i] + sc * dq[i]
            qn[i] = min(max(_wrap(v) if wrapmask[i] != 0.0 else v, lo[i]), hi[i])
        ok = False
        epn = np.inf
        ern = np.inf
        for _c in range(3):  # pull back onto the target (up to two corrections)
            jac_into(model, qn, T, J)
            epn, ern, _ = _pose_error(Tt, T, mask, e)
            if epn <= tol_pos and ern <= tol_rot:
                ok = True
                break
            if _c == 2 or not _dls(J, e, mask, qn, lo, hi, 1e-12, A, g, dq, free, Jm, n):
                break
            for i in range(n):
                v = qn[i] + dq[i]
                qn[i] = min(max(_wrap(v) if wrapmask[i] != 0.0 else v, lo[i]), hi[i])
        it += 1
        fn = _ns_cost(lo, hi, q0, ns_limits, qn, n) if ok else np.inf
        if fn < f:
            for i in range(n):
                q[i] = qn[i]
            done = fn > f * (1.0 - 1e-4)  # converged: less than 0.01 % gained
            f = fn
            ep = epn
            er = ern
            if done:
                break
        else:
            gain *= 0.25
    return it, ep, er


def _lm_of(with_ns: bool):  # type: ignore[no-untyped-def]
    """:func:`_lm`, with (``with_ns``) or without the self-motion compiled in.

    ``with_ns`` is a constant of the closure, so numba prunes the self-motion's branch
    before typing: the default solve (no null-space gain) does not compile
    :func:`_self_motion`, nearly half of the numeric solver's compile time.
    """

    @njit(**_opts)
    def _lm(  # noqa: PLR0913, PLR0912, PLR0915
        model, lo, hi, wrapmask, period, Tt, q0, mask, tol_pos, tol_rot, max_iter,
        attempts_from, attempts_to, seed, nullspace, ns_limits, max_step, q_out, info,
    ):  # fmt: skip
        """:func:`lm_solve`'s body, on the unpacked options (kernels only).

        Attempt 0 starts from q0 (moved strictly inside the limits); attempt k > 0 from a
        random q inside the limits drawn from a generator seeded by (seed, k), so that results
        do not depend on threads or call order. A joint whose range is wider than the pose's
        period in it is drawn from the one period centred in its range: that covers every
        pose the joint gives and keeps the start half a period from both limits (the UR5's
        ±2π joints: iterations p95 72-79 -> 35-43 on 1,000 random targets, 3 sets).
        Writes the converged q, or the best q found, into ``q_out`` (dof,) and
        ``[success, |e_pos|, |e_rot|, iterations, attempts, reason]`` into ``info`` (6,).

        Args:
            model: packed chain.
            lo: (dof,) strict lower bounds (already inside the limits).
            hi: (dof,) strict upper bounds.
            wrapmask: (dof,) 1.0 for continuous joints (wrapped to [−π, π)).
            period: (dof,) the pose's period in each joint [rad], 0 where none is known.
            Tt: (4, 4) target.
            q0: (dof,) start, and the null-space goal unless ns_limits.
            mask: (6,) error row weights.
            tol_pos: position tolerance [m].
            tol_rot: rotation tolerance [rad].
            max_iter: iterations per attempt.
            attempts_from: first attempt index to run.
            attempts_to: one past the last attempt index.
            seed: seed of the restarts.
            nullspace: gain of the self-motion after convergence (0 disables; see
                :func:`_self_motion`).
            ns_limits: 0, the self-motion goes toward q0; 1, away from the limits.
            max_step: bound on max |Δq_i| per iteration [rad | m].
            q_out: (dof,) output q.
            info: (6,) output info.
        """
        n = q0.shape[0]
        T = np.empty((4, 4))
        J = np.empty((6, n))
        Tn = np.empty((4, 4))  # the trial's pose and Jacobian (swapped with T, J if kept)
        Jn = np.empty((6, n))
        Jm = np.empty((6, n))
        A = np.empty((n, n))
        g = np.empty(n)
        dq = np.empty(n)
        q = np.empty(n)
        qn = np.empty(n)
        e = np.empty(6)
        en = np.empty(6)
        best_q = np.empty(n)
        best_E = np.inf
        best_ep = np.inf
        best_er = np.inf
        free = np.empty(n)
        total = 0
        rows = 0
        for r in range(6):
            rows += 1 if mask[r] != 0.0 else 0
        use_ns = nullspace > 0.0 and n > rows  # redundant for this (masked) task
        for ai in range(attempts_from, attempts_to):
            state = np.uint64(seed) * np.uint64(0x100000001B3) + np.uint64(ai) * np.uint64(
                0x9E3779B1
            )
            if ai == 0:
                for i in range(n):
                    q[i] = min(max(q0[i], lo[i]), hi[i])
            else:
                for i in range(n):
                    state, u = _rand(state)
                    a = lo[i] if np.isfinite(lo[i]) else -np.pi
                    b = hi[i] if np.isfinite(hi[i]) else np.pi
                    p = period[i]
                    if p > 0.0 and b - a > p:
                        c = 0.5 * (a + b)
                        a = c - 0.5 * p
                        b = c + 0.5 * p
                    q[i] = a + (b - a) * u
            jac_into(model, q, T, J)
            ep, er, E = _pose_error(Tt, T, mask, e)
            lam = _LAM0
            it = 0
            E1 = E2 = E3 = E4 = np.inf
            # a stalled start gives way to the next one; the last runs its whole budget
            stall = ai + 1 < attempts_to
            while True:
                if E < best_E:
                    best_E = E
                    best_ep = ep
                    best_er = er
                    for i in range(n):
                        best_q[i] = q[i]
                if ep <= tol_pos and er <= tol_rot:
                    if with_ns and use_ns:  # with_ns False: not compiled at all
                        k, ep, er = _self_motion(
                            model, lo, hi, wrapmask, Tt, q0, mask, tol_pos, tol_rot, nullspace,
                            ns_limits, max_step, q, T, J, en, A, g, dq, free, qn, Jm,
                        )  # fmt: skip
                        total += k
                    for i in range(n):
                        q_out[i] = q[i]
                    info[INFO_SUCCESS] = 1.0
                    info[INFO_POS] = ep
                    info[INFO_ROT] = er
                    info[INFO_ITERS] = total
                    info[INFO_ATTEMPTS] = ai + 1
                    info[INFO_REASON] = REASON_OK
                    return
                if it >= max_iter or lam > 1e8:
                    break
                if stall and it >= 4 and E > _STALL_F * E4:
                    break  # under 1/5 of E gained in 4 iterations: a local minimum
                E4, E3, E2, E1 = E3, E2, E1, E  # E of the last 4 iterations, in scalars
                mu = lam * E + 1e-12
                solved = _dls(J, e, mask, q, lo, hi, mu, A, g, dq, free, Jm, n)
                if not solved:
                    lam *= 10.0
                    it += 1
                    total += 1
                    continue
                big = 0.0
                for i in range(n):
                    big = max(big, abs(dq[i]))
                sc = 1.0 if big <= max_step else max_step / big
                for i in range(n):
                    v = q[i] + sc * dq[i]
                    if wrapmask[i] != 0.0:
                        v = _wrap(v)
                    qn[i] = min(max(v, lo[i]), hi[i])
                # the trial's Jacobian with its pose: one pass costs what FK alone does, and
                # a kept step (most of them) then needs no second pass
                jac_into(model, qn, Tn, Jn)
                epn, ern, En = _pose_error(Tt, Tn, mask, en)
                it += 1
                total += 1
                if En < E:
                    for i in range(n):
                        q[i] = qn[i]
                    T, Tn = Tn, T
                    J, Jn = Jn, J
                    e, en = en, e
                    ep, er, E = epn, ern, En
                    lam = max(lam * _LAM_DOWN, 1e-9)
                else:
                    lam *= _LAM_UP
        for i in range(n):
            q_out[i] = best_q[i]
        info[INFO_SUCCESS] = 0.0
        info[INFO_POS] = best_ep
        info[INFO_ROT] = best_er
        info[INFO_ITERS] = total
        info[INFO_ATTEMPTS] = attempts_to
        pressed = False
        for i in range(n):
            if best_q[i] <= lo[i] + 1e-9 or best_q[i] >= hi[i] - 1e-9:
                pressed = True
        info[INFO_REASON] = REASON_LIMITS if pressed else REASON_BUDGET

    return _lm


_lm = _lm_of(True)
_lm_plain = _lm_of(False)


@njit(inline="always")
def _check_start(bounds, Tt, q0):
    """0, or the CF_* code of a target that is not a pose or a q0 not finite of length dof."""
    st = pose_status(Tt)
    if st != 0:
        return st
    if q0.shape[0] != bounds.shape[1]:
        return CF_BAD_Q0
    for i in range(q0.shape[0]):
        if not np.isfinite(q0[i]):
            return CF_NONFINITE_Q0
    return 0


@njit(inline="always")
def _info_tuple(info):
    """lm_solve's return tuple from a filled info row."""
    return (0, info[INFO_POS], info[INFO_ROT], np.int64(info[INFO_ITERS]),
            np.int64(info[INFO_ATTEMPTS]), np.int64(info[INFO_REASON]))  # fmt: skip


@lazy(_LM_SIG, nogil=True)
def lm_solve(model, bounds, Tt, q0, mask, opts, q_out, info):  # noqa: PLR0913
    """Damped least squares with adaptive damping, limits and random restarts.

    Attempt 0 starts from q0 (moved strictly inside the limits); attempt k > 0 from a
    random q inside the limits drawn from a generator seeded by (seed, k), so that results
    do not depend on threads or call order.

    Args:
        model: packed chain.
        bounds: (BOUND_ROWS, dof): rows BOUND_LO, BOUND_HI, BOUND_WRAP, BOUND_PERIOD.
        Tt: (4, 4) target.
        q0: (dof,) start, and the null-space goal unless OPT_NS_LIMITS.
        mask: (6,) error row weights.
        opts: (OPT_WIDTH,) the option record (OPT_*).
        q_out: (dof,) output: the converged q, or the best q found.
        info: (INFO_WIDTH,) output: [success, |e_pos|, |e_rot|, iterations, attempts,
            reason]; or an empty array, for a caller that reads the returned tuple only
            (the kernel then keeps the row itself).

    Returns:
        ``(status, |e_pos|, |e_rot|, iterations, attempts, reason)`` (success is reason
        REASON_OK): status 0; or, solving nothing, the CF_* code
        (:mod:`armature.ik._layout`) of a target that is not a pose by
        :func:`pose_status`, or of a q0 that is not (dof,) or not finite (the caller
        raises its error). A tuple, so that a single call needs no info array and no
        Python conversion of it (measured right after another library's call: ~3 µs).
    """
    st = _check_start(bounds, Tt, q0)
    if st != 0:
        return st, 0.0, 0.0, 0, 0, 0
    if info.shape[0] < INFO_WIDTH:
        info = np.empty(INFO_WIDTH)
    _lm_plain(model, bounds[BOUND_LO], bounds[BOUND_HI], bounds[BOUND_WRAP],
        bounds[BOUND_PERIOD], Tt, q0, mask,
        opts[OPT_TOL_POS], opts[OPT_TOL_ROT], np.int64(opts[OPT_MAX_ITER]),
        np.int64(opts[OPT_FROM]), np.int64(opts[OPT_TO]), np.int64(opts[OPT_SEED]),
        opts[OPT_NULLSPACE], np.int64(opts[OPT_NS_LIMITS]), opts[OPT_MAX_STEP], q_out,
        info)  # fmt: skip
    return _info_tuple(info)


@lazy(_LM_SIG, nogil=True)
def lm_solve_ns(model, bounds, Tt, q0, mask, opts, q_out, info):  # noqa: PLR0913
    """As :func:`lm_solve`, with the self-motion toward the null-space goal compiled in."""
    st = _check_start(bounds, Tt, q0)
    if st != 0:
        return st, 0.0, 0.0, 0, 0, 0
    if info.shape[0] < INFO_WIDTH:
        info = np.empty(INFO_WIDTH)
    _lm(model, bounds[BOUND_LO], bounds[BOUND_HI], bounds[BOUND_WRAP],
        bounds[BOUND_PERIOD], Tt, q0, mask,
        opts[OPT_TOL_POS], opts[OPT_TOL_ROT], np.int64(opts[OPT_MAX_ITER]),
        np.int64(opts[OPT_FROM]), np.int64(opts[OPT_TO]), np.int64(opts[OPT_SEED]),
        opts[OPT_NULLSPACE], np.int64(opts[OPT_NS_LIMITS]), opts[OPT_MAX_STEP], q_out,
        info)  # fmt: skip
    return _info_tuple(info)


@lazy(_LM_BATCH_SIG, parallel=True, nogil=True)
def lm_batch(model, bounds, Tts, Q0, todo, mask, opts, Q_out, infos):  # noqa: PLR0913
    """:func:`lm_solve` for the targets ``Tts[todo[k]]`` (prange), seeded by (seed, index)."""
    lo, hi, wrapmask = bounds[BOUND_LO], bounds[BOUND_HI], bounds[BOUND_WRAP]
    period = bounds[BOUND_PERIOD]
    tol_pos, tol_rot = opts[OPT_TOL_POS], opts[OPT_TOL_ROT]
    max_iter, seed = np.int64(opts[OPT_MAX_ITER]), np.int64(opts[OPT_SEED])
    attempts_from, attempts_to = np.int64(opts[OPT_FROM]), np.int64(opts[OPT_TO])
    nullspace, ns_limits = opts[OPT_NULLSPACE], np.int64(opts[OPT_NS_LIMITS])
    max_step = opts[OPT_MAX_STEP]
    for k in prange(todo.shape[0]):
        i = todo[k]
        _lm(
            model, lo, hi, wrapmask, period, Tts[i], Q0[i], mask, tol_pos, tol_rot, max_iter,
            attempts_from, attempts_to, seed + 7919 * i, nullspace, ns_limits, max_step, Q_out[i],
            infos[i],
        )  # fmt: skip


# ------------------------------------------------------------------ polishing closed forms


@njit(**_opts)
def _polish(model, q, Tt, T, n, iters):
    """A few Gauss–Newton steps on an analytic solution (recovers digits lost near tangency)."""
    J = np.empty((6, n))
    A = np.empty((n, n))
    g = np.empty(n)
    e = np.empty(6)
    ones = np.ones(6)
    for _ in range(iters):
        jac_into(model, q, T, J)
        ep, er, _ = _pose_error(Tt, T, ones, e)
        if ep < 1e-13 and er < 1e-13:
            return
        for i in range(n):
            s = 0.0
            for r in range(6):
                s += J[r, i] * e[r]
            g[i] = s
            for j in range(i + 1):
                s = 0.0
                for r in range(6):
                    s += J[r, i] * J[r, j]
                A[i, j] = s
            A[i, i] += 1e-14
        if not _chol_solve(A, g, n):
            return
        for i in range(n):
            q[i] += g[i]
