"""Compiled kernels of :mod:`armature.trajectory`: piece merging, exact peaks, sampling.

This is the one module of ``armature.trajectory`` that imports numba. Each kernel has one
explicit signature, compiled (or loaded from numba's on-disk cache, ``cache=True``) on its
first call rather than at import (:func:`compile_all` compiles them all now), takes only
arrays and scalars, writes into caller-allocated outputs and returns a count or nothing
(:func:`jerk_rest` returns its own arrays).

* :func:`merge_ruckig` — the joints' ruckig profiles (piecewise cubics: brake, seven
  segments, rest) onto one common set of breakpoints, each re-expanded about the new
  piece start (exact Taylor shift of a cubic).
* :func:`cubic_peaks` — largest and smallest position, velocity, acceleration and jerk of
  piecewise cubics in closed form (piece ends and the roots of the next derivative).
* :func:`poly_peaks` — the same for any degree (grid, then Newton on the next derivative).
* :func:`boundary_violation` — the first start or end state a trajectory misses.
* :func:`jerk_rest_plan` — ruckig's time-synchronised rest-to-rest profile in closed form,
  merged, ended exactly on the goal and checked.
* :func:`jerk_rest` — the same into fresh read-only arrays of the plan's size, returned.
* :func:`quintic_rest_plan` — a rest-to-rest quintic's duration and coefficients.
* :func:`eval_pp` — a piecewise polynomial and its derivatives at many times (binary
  search of the piece, Horner with derivatives), the sampler behind ``Trajectory.sample``.
"""

# numba's decorators are untyped for mypy; the kernels are typed by their signatures
# mypy: ignore-errors

from __future__ import annotations

import math

import numpy as np

from armature import _jit_cache

_jit_cache.refresh()  # before the kernels below load from numba's cache

import threading  # noqa: E402
from collections.abc import Callable  # noqa: E402
from typing import Any  # noqa: E402

from numba import float64, int64, njit, types, void  # noqa: E402

__all__ = [
    "RUCKIG_ROW",
    "compile_all",
    "boundary_violation",
    "cubic_peaks",
    "eval_pp",
    "jerk_rest",
    "jerk_rest_plan",
    "limit_violation",
    "merge_ruckig",
    "poly_peaks",
    "quintic_rest_plan",
    "state_violation",
]

_F1 = types.Array(float64, 1, "C", readonly=True)
_F2 = types.Array(float64, 2, "C", readonly=True)
_F3 = types.Array(float64, 3, "C", readonly=True)
_W1 = types.Array(float64, 1, "C")
_W2 = types.Array(float64, 2, "C")
_W3 = types.Array(float64, 3, "C")

_opts = {"cache": True, "boundscheck": False, "error_model": "numpy", "nogil": True}

_KERNELS: list[Any] = []  # every kernel of this module, in definition order
_LOCK = threading.RLock()


def _kernel(sig: Any, *, calls: tuple[Any, ...] = ()) -> Callable[[Callable[..., Any]], Any]:
    """``njit(sig, **_opts)``, compiled (or loaded from numba's cache) on its first call.

    A signature in the decorator compiles at import: every kernel of this module, 7-10 s
    on a cold cache, before a first plan that needs two or three of them. Here the first
    call compiles the one signature (then the dispatcher is frozen to it, as a kernel
    typed in its decorator is: other argument types convert or fail), after the kernels it
    ``calls`` (a caller's typing would otherwise compile a callee for the caller's own
    argument types, a second version of it). It relies on numba's ``_compile_for_args``
    and ``_can_compile`` (dispatcher internals, checked with numba 0.68), as
    ``armature.kinematics._kernels._sig.lazy`` does.
    """

    def wrap(fn: Callable[..., Any]) -> Any:
        d = njit(**_opts)(fn)

        def ready() -> None:
            with _LOCK:  # one thread compiles; the others wait for it
                if d._can_compile:
                    for callee in calls:
                        callee.ready()
                    d.compile(sig)
                    d.disable_compile()

        def first_call(*args: Any, **kws: Any) -> Any:
            # numba calls what this returns with the call's arguments: the frozen
            # dispatcher, which picks (or converts to) the one signature
            ready()
            return d

        d._compile_for_args = first_call  # numba calls it when no compiled version fits
        d.ready = ready
        _KERNELS.append(d)
        return d

    return wrap


def compile_all() -> tuple[str, ...]:
    """Compile (or load from numba's cache) every trajectory kernel now; their names."""
    for d in _KERNELS:
        d.ready()
    return tuple(d.py_func.__name__ for d in _KERNELS)


# layout of one joint's row of ``prof`` in merge_ruckig (what _jerk.ruckig_pieces reads)
RUCKIG_ROW = 48  # brake t, p, v, a, j (2 each); segments t, p, v, a, j (7 each); pf, vf, af


@_kernel(int64(float64, _F2, float64, _W1, _W3))
def merge_ruckig(T, prof, tol, out_b, out_c):  # pragma: no cover - compiled
    """Merge the joints' ruckig profiles (piecewise cubics) onto common breakpoints.

    Each joint has up to ten pieces: the two brake segments, the seven profile segments
    (those of zero duration are skipped) and a rest piece at its target state, used when
    the others end more than 1e-12 s before ``T`` (or when none has a positive duration:
    then at the start state). Every joint's last piece is made to end at ``T``.

    Args:
        T: Trajectory duration [s].
        prof: Per joint, ``RUCKIG_ROW`` values: brake ``t, p, v, a, j`` (2 each), segment
            ``t, p, v, a, j`` (7 each), then ``pf, vf, af``; shape (dof, 48).
        tol: Breakpoints closer than ``tol`` [s] to the previous kept one are merged.
        out_b: Output breakpoints, shape ≥ (10·dof + 1,).
        out_c: Output coefficients ``q, q̇, q̈/2, j/6``, shape ≥ (10·dof, 4, dof).

    Returns:
        K, the number of merged pieces (``out_b[:K + 1]``, ``out_c[:K]``).
    """
    dof = prof.shape[0]
    # per joint: each kept piece's number r (0, 1 brake; 2..8 segments; 9 rest), start, end
    # (two allocations, viewed: a plan answers in a few µs, each allocation counts)
    iw = np.zeros(11 * dof, dtype=np.int64)
    cnt = iw[:dof]
    idx = iw[dof:].reshape((dof, 10))
    fw = np.zeros(30 * dof)
    b0 = fw[: 10 * dof].reshape((dof, 10))
    b1 = fw[10 * dof : 20 * dof].reshape((dof, 10))
    allb = fw[20 * dof :]
    na = 0
    for i in range(dof):
        t = 0.0
        c = 0
        for r in range(9):
            d = prof[i, r] if r < 2 else prof[i, 8 + r]
            if d > 0.0:
                idx[i, c] = r
                b0[i, c] = t
                t += d
                b1[i, c] = t
                c += 1
        if T - t > 1e-12 or c == 0:
            idx[i, c] = 9
            b0[i, c] = t
            t += max(T - t, 1e-300) if c > 0 else T
            b1[i, c] = t
            c += 1
        b1[i, c - 1] = T
        cnt[i] = c
        for m in range(c):
            allb[na] = b1[i, m]
            na += 1
    # sort the ends (insertion sort: a few dozen entries)
    for m in range(1, na):
        x = allb[m]
        n = m - 1
        while n >= 0 and allb[n] > x:
            allb[n + 1] = allb[n]
            n -= 1
        allb[n + 1] = x
    out_b[0] = 0.0
    K = 0
    for m in range(na):
        x = allb[m]
        if x - out_b[K] > tol:
            K += 1
            out_b[K] = x
    if K == 0:
        K = 1
    out_b[K] = T
    for i in range(dof):
        c = cnt[i]
        p = -1
        q = 0
        c0 = c1 = c2 = c3 = t0 = 0.0
        for k in range(K):
            mid = 0.5 * (out_b[k] + out_b[k + 1])
            while q < c - 1 and b1[i, q] <= mid:
                q += 1
            if q != p:  # a new piece of the joint's own: its coefficients, once
                p = q
                r = idx[i, p]
                if r < 9:  # brake (columns 2 + r ...) or segment (columns 15 + r ...)
                    o = 2 + r if r < 2 else 15 + r
                    s = 2 if r < 2 else 7
                    c3 = prof[i, o + 3 * s] / 6.0
                else:  # rest at the target, or at the start state when nothing moves
                    o = 45 if c > 1 else 17
                    s = 1 if c > 1 else 7
                    c3 = 0.0
                c0 = prof[i, o]
                c1 = prof[i, o + s]
                c2 = 0.5 * prof[i, o + 2 * s]
                t0 = b0[i, p]
            h = out_b[k] - t0
            out_c[k, 0, i] = c0 + h * (c1 + h * (c2 + h * c3))
            out_c[k, 1, i] = c1 + h * (2.0 * c2 + 3.0 * h * c3)
            out_c[k, 2, i] = c2 + 3.0 * h * c3
            out_c[k, 3, i] = c3
    return K


@_kernel(void(_F1, _F3, _W2, _W2))
def cubic_peaks(breaks, coefs, hi, lo):  # pragma: no cover - compiled
    """Extremes of position, velocity, acceleration and jerk of piecewise cubics.

    Args:
        breaks: Breakpoints, shape (K + 1,).
        coefs: Ascending coefficients, shape (K, 4, dof) (degree ≤ 3; pad with zeros).
        hi: Output maxima, shape (4, dof): rows position, velocity, acceleration, jerk.
        lo: Output minima, shape (4, dof).
    """
    K = coefs.shape[0]
    dof = coefs.shape[2]
    for i in range(dof):
        for r in range(4):
            hi[r, i] = -math.inf
            lo[r, i] = math.inf
    # piece by piece, the joints innermost (their coefficients are adjacent in memory):
    # each extreme is still taken over the pieces in order, so the result is the same as
    # joint by joint (~15% faster than that order, extremes in locals)
    for k in range(K):
        h = breaks[k + 1] - breaks[k]
        for i in range(dof):
            c0 = coefs[k, 0, i]
            c1 = coefs[k, 1, i]
            c2 = coefs[k, 2, i]
            c3 = coefs[k, 3, i]
            # velocity: ends and the vertex of the parabola (when inside the piece)
            ve = c1 + h * (2.0 * c2 + 3.0 * h * c3)
            vmax = max(c1, ve)
            vmin = min(c1, ve)
            if c3 * c2 < 0.0 and abs(c2) < 3.0 * abs(c3) * h:
                r = -c2 / (3.0 * c3)
                x = c1 + r * (2.0 * c2 + 3.0 * r * c3)
                vmax = max(vmax, x)
                vmin = min(vmin, x)
            hi[1, i] = max(hi[1, i], vmax)
            lo[1, i] = min(lo[1, i], vmin)
            # position: ends, and the roots of c1 + 2 c2 τ + 3 c3 τ² in [0, h] where the
            # velocity changes sign inside the piece (elsewhere it is monotone there)
            e = c0 + h * (c1 + h * (c2 + h * c3))
            pmax = max(c0, e)
            pmin = min(c0, e)
            b0, b1, b2 = c1, 2.0 * c2, 3.0 * c3
            if vmin < 0.0 and vmax > 0.0:
                if b2 != 0.0:
                    disc = b1 * b1 - 4.0 * b0 * b2
                    sq = math.sqrt(disc) if disc > 0.0 else 0.0
                    qq = -0.5 * (b1 + sq) if b1 >= 0.0 else -0.5 * (b1 - sq)
                    for j in range(2):
                        if j == 0:
                            r = qq / b2
                        elif qq != 0.0:
                            r = b0 / qq
                        else:
                            r = 0.0
                        if r > 0.0 and r < h:
                            x = c0 + r * (c1 + r * (c2 + r * c3))
                            pmax = max(pmax, x)
                            pmin = min(pmin, x)
                elif b1 != 0.0:
                    r = -b0 / b1
                    if r > 0.0 and r < h:
                        x = c0 + r * (c1 + r * c2)
                        pmax = max(pmax, x)
                        pmin = min(pmin, x)
            hi[0, i] = max(hi[0, i], pmax)
            lo[0, i] = min(lo[0, i], pmin)
            # acceleration: linear, its ends
            a0 = 2.0 * c2
            ae = 2.0 * c2 + 6.0 * c3 * h
            hi[2, i] = max(hi[2, i], max(a0, ae))
            lo[2, i] = min(lo[2, i], min(a0, ae))
            j6 = 6.0 * c3
            hi[3, i] = max(hi[3, i], j6)
            lo[3, i] = min(lo[3, i], j6)


@_kernel(void(_F1, _F3, _F1, int64, _W3))
def eval_pp(breaks, coefs, t, first, out):  # pragma: no cover - compiled
    """Evaluate a piecewise polynomial and derivatives at times t.

    Times are clamped to ``[breaks[0], breaks[-1]]``; a time on a breakpoint takes the
    later piece (the last breakpoint the last piece).

    Args:
        breaks: Breakpoints, shape (K + 1,), increasing.
        coefs: Ascending coefficients, shape (K, n + 1, dof).
        t: Times, shape (N,).
        first: Lowest derivative order wanted (0 position ... 3 jerk).
        out: Output, shape (R, N, dof): orders ``first … first + R - 1``.
    """
    K = coefs.shape[0]
    n1 = coefs.shape[1]
    dof = coefs.shape[2]
    R = out.shape[0]
    N = t.shape[0]
    T0 = breaks[0]
    T1 = breaks[K]
    top = min(first + R - 1, 3)
    for s in range(N):
        x = t[s]
        if x < T0:
            x = T0
        elif x > T1:
            x = T1
        # largest k with breaks[k] <= x, clipped to [0, K - 1]
        lo_ = 0
        hi_ = K
        while hi_ - lo_ > 1:
            m = (lo_ + hi_) >> 1
            if breaks[m] <= x:
                lo_ = m
            else:
                hi_ = m
        k = lo_
        tau = x - breaks[k]
        for i in range(dof):
            # Horner with derivatives: the value and its derivatives over 1!, 2!, 3!; only
            # up to the highest order asked for (positions alone skip three quarters)
            p = 0.0
            d1 = 0.0
            d2 = 0.0
            d3 = 0.0
            if top == 0:
                for m in range(n1 - 1, -1, -1):
                    p = p * tau + coefs[k, m, i]
            elif top == 1:
                for m in range(n1 - 1, -1, -1):
                    d1 = d1 * tau + p
                    p = p * tau + coefs[k, m, i]
            elif top == 2:
                for m in range(n1 - 1, -1, -1):
                    d2 = d2 * tau + d1
                    d1 = d1 * tau + p
                    p = p * tau + coefs[k, m, i]
            else:
                for m in range(n1 - 1, -1, -1):
                    d3 = d3 * tau + d2
                    d2 = d2 * tau + d1
                    d1 = d1 * tau + p
                    p = p * tau + coefs[k, m, i]
            r = 0
            if first == 0:
                out[r, s, i] = p
                r += 1
            if first <= 1 and r < R:
                out[r, s, i] = d1
                r += 1
            if first <= 2 and r < R:
                out[r, s, i] = 2.0 * d2
                r += 1
            if r < R:
                out[r, s, i] = 6.0 * d3


@_kernel(int64(_F2, _F1, _F1, _F2, _F2, _F1, _F1))
def state_violation(Q, lower, upper, V, A, vel, acc):  # pragma: no cover - compiled
    """Index of the first boundary / via state outside the limits, or -1.

    The tests are those of ``_limits.check_state`` (positions within 1e-12 relative,
    velocities and accelerations within 1e-12 relative of their limits), which then
    reports the state found here.

    Args:
        Q: Positions of the states, shape (M, dof).
        lower: Lower position limits, shape (dof,).
        upper: Upper position limits, shape (dof,).
        V: Velocities at the first and last state, shape (2, dof).
        A: Accelerations at the first and last state, shape (2, dof).
        vel: Velocity limits, shape (dof,).
        acc: Acceleration limits, shape (dof,).
    """
    M, dof = Q.shape
    for k in range(M):
        for i in range(dof):
            q = Q[k, i]
            tol = 1e-12 * max(1.0, abs(q))
            if q < lower[i] - tol or q > upper[i] + tol:
                return k
        if k == 0 or k == M - 1:
            e = 0 if k == 0 else 1
            for i in range(dof):
                if abs(V[e, i]) > vel[i] * (1 + 1e-12) or abs(A[e, i]) > acc[i] * (1 + 1e-12):
                    return k
    return -1


@_kernel(int64(_F2, _F2, _F1, _F1, _F1, _F1, _F1, float64))
def limit_violation(hi, lo, lower, upper, vel, acc, jerk, rtol):  # pragma: no cover - compiled
    """1 when trajectory extremes break a limit (the tests of ``check_trajectory``), else 0.

    Args:
        hi: Maxima of the derivatives 0 … R - 1, shape (R, dof), R ≤ 4.
        lo: Minima, shape (R, dof).
        lower: Lower position limits, shape (dof,).
        upper: Upper position limits, shape (dof,).
        vel: Velocity limits, shape (dof,).
        acc: Acceleration limits, shape (dof,).
        jerk: Jerk limits, shape (dof,) (used when R = 4).
        rtol: Relative tolerance.
    """
    R, dof = hi.shape
    for i in range(dof):
        a = abs(lower[i]) if math.isfinite(lower[i]) else 1.0
        b = abs(upper[i]) if math.isfinite(upper[i]) else 1.0
        tol = rtol * max(1.0, max(a, b))
        if lo[0, i] < lower[i] - tol or hi[0, i] > upper[i] + tol:
            return 1
        for o in range(1, R):
            lim = vel[i] if o == 1 else (acc[i] if o == 2 else jerk[i])
            m = max(abs(hi[o, i]), abs(lo[o, i]))
            if m > lim * (1 + rtol) + rtol * 1e-3:
                return 1
    return 0


@_kernel(void(_F1, _F3, int64, int64, _W2, _W2))
def poly_peaks(breaks, coefs, grid, orders, hi, lo):  # pragma: no cover - compiled
    """Extremes of a piecewise polynomial's derivatives 0 … orders - 1, any degree.

    On each piece, each derivative is evaluated on ``grid`` points; its largest and its
    smallest grid value are refined by up to eight Newton steps on the next derivative (kept
    inside the piece), so a peak that touches a limit is found to rounding.

    Args:
        breaks: Breakpoints, shape (K + 1,).
        coefs: Ascending coefficients, shape (K, n + 1, dof), n ≤ 11.
        grid: Grid points per piece, ≥ 2.
        orders: Number of derivative orders, ≤ 4.
        hi: Output maxima, shape (≥ orders, dof).
        lo: Output minima, shape (≥ orders, dof).
    """
    K = coefs.shape[0]
    n1 = coefs.shape[1]
    dof = coefs.shape[2]
    d = np.zeros(n1 + 2)  # coefficients of the derivative of order o (then o + 1, o + 2)
    for i in range(dof):
        for o in range(orders):
            hi[o, i] = -math.inf
            lo[o, i] = math.inf
    for k in range(K):
        h = breaks[k + 1] - breaks[k]
        for i in range(dof):
            for o in range(orders):
                m1 = n1 - o  # number of coefficients of the derivative of order o
                if m1 <= 0:
                    hi[o, i] = max(hi[o, i], 0.0)
                    lo[o, i] = min(lo[o, i], 0.0)
                    continue
                for m in range(m1):
                    f = 1.0
                    for q in range(m + 1, m + o + 1):
                        f *= q
                    d[m] = coefs[k, m + o, i] * f
                bmax = -math.inf
                bmin = math.inf
                tmax = 0.0
                tmin = 0.0
                for g in range(grid):
                    tau = h * g / (grid - 1)
                    x = 0.0
                    for m in range(m1 - 1, -1, -1):
                        x = x * tau + d[m]
                    if x > bmax:
                        bmax = x
                        tmax = tau
                    if x < bmin:
                        bmin = x
                        tmin = tau
                if m1 >= 3:  # Newton on the zero of the next derivative
                    for side in range(2):
                        tau = tmax if side == 0 else tmin
                        for _ in range(8):
                            x1 = 0.0
                            x2 = 0.0
                            for m in range(m1 - 1, 0, -1):
                                x2 = x2 * tau + x1
                                x1 = x1 * tau + m * d[m]
                            if x2 == 0.0:
                                break
                            nxt = min(max(tau - x1 / x2, 0.0), h)
                            if nxt == tau:
                                break
                            tau = nxt
                        x = 0.0
                        for m in range(m1 - 1, -1, -1):
                            x = x * tau + d[m]
                        bmax = max(bmax, x)
                        bmin = min(bmin, x)
                hi[o, i] = max(hi[o, i], bmax)
                lo[o, i] = min(lo[o, i], bmin)


@_kernel(int64(_F1, _F3, _F2, _F2, _F2, _F1, _F1, _F1, _F1, _F1, float64, _F1))
def boundary_violation(
    breaks, coefs, hi, lo, want, lower, upper, vel, acc, jerk, rtol, atol
):  # pragma: no cover - compiled
    """First boundary state a trajectory misses (the test of ``check_boundary``), or -1.

    The states at ``t = 0`` (piece 0 at τ = 0) and at the end (the last piece at its
    length) are compared with ``want`` to ``rtol`` times the per-joint scales of
    ``armature.trajectory._limits.state_scales``. A velocity is not compared where the
    acceleration and jerk limits are infinite, nor an acceleration where the jerk limit is
    (it may step at the ends).

    Args:
        breaks: Breakpoints, shape (K + 1,).
        coefs: Ascending coefficients, shape (K, n + 1, dof).
        hi: Maxima of the derivatives 0 … R - 1, shape (R, dof), R = 3 or 4.
        lo: Minima, shape (R, dof).
        want: Wanted ``q, q̇, q̈`` at the start (rows 0-2) and at the end (rows 3-5), shape
            (6, dof); ``nan`` where not checked.
        lower: Lower position limits, shape (dof,).
        upper: Upper position limits, shape (dof,).
        vel: Velocity limits, shape (dof,).
        acc: Acceleration limits, shape (dof,).
        jerk: Jerk limits, shape (dof,).
        rtol: Relative tolerance.
        atol: Absolute floors of the position, velocity and acceleration tolerances,
            shape (3,).

    Returns:
        ``row · dof + joint`` of the first state missed (row as in ``want``), or -1.
    """
    K = coefs.shape[0]
    n = coefs.shape[1]
    dof = coefs.shape[2]
    R = hi.shape[0]
    T = breaks[K]
    tau = breaks[K] - breaks[K - 1]
    tiny = 2.2250738585072014e-308
    for i in range(dof):
        # magnitudes per order: the larger of the trajectory's peak and the finite limit
        m0 = max(abs(hi[0, i]), abs(lo[0, i]))
        if math.isfinite(lower[i]):
            m0 = max(m0, abs(lower[i]))
        if math.isfinite(upper[i]):
            m0 = max(m0, abs(upper[i]))
        m1 = max(abs(hi[1, i]), abs(lo[1, i]))
        if math.isfinite(vel[i]):
            m1 = max(m1, vel[i])
        m2 = max(abs(hi[2, i]), abs(lo[2, i]))
        if math.isfinite(acc[i]):
            m2 = max(m2, acc[i])
        m3 = max(abs(hi[3, i]), abs(lo[3, i])) if R > 3 else 0.0
        if math.isfinite(jerk[i]):
            m3 = max(m3, jerk[i])
        sc0 = m0 + m1 * T + m2 * T * T + m3 * T * T * T
        sc1 = m1 + m2 * T + m3 * T * T
        sc2 = m2 + m3 * T
        for row in range(6):
            w = want[row, i]
            if math.isnan(w):
                continue
            o = row % 3
            if o == 1 and not math.isfinite(acc[i]) and not math.isfinite(jerk[i]):
                continue
            if o == 2 and not math.isfinite(jerk[i]):
                continue
            if row < 3:
                # derivative o at τ = 0 of piece 0: o! · c_o
                got = coefs[0, o, i] * (1.0 if o < 2 else 2.0) if o < n else 0.0
            else:
                # Horner on the o-th derivative of the last piece at τ
                got = 0.0
                for m in range(n - 1, o - 1, -1):
                    f = 1.0
                    for r in range(o):
                        f *= m - r
                    got = got * tau + f * coefs[K - 1, m, i]
            sc = sc0 if o == 0 else (sc1 if o == 1 else sc2)
            tol = max(rtol * sc, atol[o], tiny)
            if not (abs(got - w) <= tol):  # a nan state never passes
                return row * dof + i
    return -1


@_kernel(
    int64(_F1, _F1, _F2, _W1, _W3),
    calls=(merge_ruckig, cubic_peaks, limit_violation, boundary_violation),
)
def jerk_rest_plan(q0, q1, lim, out_b, out_c):  # pragma: no cover - compiled
    """A time-synchronised jerk-limited motion from rest to rest, as ruckig plans it.

    The profile ruckig plans for the same input (``Synchronization.Time``), computed in
    closed form: the slowest joint takes its time-optimal seven-segment profile (what
    :func:`armature.trajectory.min_time_jerk` times); every other joint the first profile
    of ruckig's ``PositionThirdOrderStep2::get_profile`` that fits that duration from
    rest to rest — full acceleration and jerk with a lowered cruise speed
    (``time_acc0_acc1_vel``), else full jerk with neither acceleration phase reaching its
    limit (``time_vel``). The pieces are merged as :func:`merge_ruckig`, and each
    joint scaled about ``q0`` to end at ``q1`` exactly (as ``_joint._exact_rest_ends``; only
    by factors up to 1: every moving joint runs at its full jerk). The caller checks the
    result as ``plan_joint`` checks a jerk plan: every limit (:func:`cubic_peaks`,
    :func:`limit_violation`, relative tolerance 1e-9, jerk included) and both states at
    rest (:func:`boundary_violation`).

    Every limit must be finite and positive (an infinite jerk or acceleration limit plans
    steps that this profile family does not have: the caller takes ruckig's path).

    Args:
        q0: Start positions, shape (dof,) (velocity and acceleration zero).
        q1: Goal positions, shape (dof,) (velocity and acceleration zero).
        lim: Rows lower, upper, velocity, acceleration, jerk limits, shape (5, dof).
        out_b: Output breakpoints, shape ≥ (10·dof + 1,).
        out_c: Output coefficients ``q, q̇, q̈/2, j/6``, shape ≥ (10·dof, 4, dof).

    Returns:
        K > 0, the number of pieces (``out_b[:K + 1]``, ``out_c[:K]``), or a code ≤ 0 for
        the caller's general path, which plans again and reports: 0 nothing moves, -1 bad
        shapes, -2 a state outside the position limits or not finite, -3 a limit not
        finite, -4 no profile of the family fits, -5 a limit check failed, -6 a boundary
        state missed.
    """
    dof = q0.shape[0]
    if q1.shape[0] != dof or lim.shape[0] != 5 or lim.shape[1] != dof:
        return -1
    if out_b.shape[0] < 10 * dof + 1 or out_c.shape[0] < 10 * dof or out_c.shape[2] != dof:
        return -1
    if out_c.shape[1] != 4:
        return -1
    # the scratch, one allocation viewed: Ti, prof (merge_ruckig's rows, no brake), the
    # scale factors, the peaks, the wanted boundary states, their absolute tolerances
    w = np.zeros(3 + (1 + RUCKIG_ROW + 1 + 4 + 4 + 6) * dof)
    Ti = w[:dof]
    o = dof
    prof = w[o : o + RUCKIG_ROW * dof].reshape((dof, RUCKIG_ROW))
    o += RUCKIG_ROW * dof
    fs = w[o : o + dof]
    o += dof
    hi = w[o : o + 4 * dof].reshape((4, dof))
    o += 4 * dof
    lo = w[o : o + 4 * dof].reshape((4, dof))
    o += 4 * dof
    want = w[o : o + 6 * dof].reshape((6, dof))
    o += 6 * dof
    atol = w[o : o + 3]
    # the duration: the slowest joint's time-optimal one (min_time_jerk's closed form)
    T = 0.0
    for i in range(dof):
        v = lim[2, i]
        a = lim[3, i]
        j = lim[4, i]
        if not (v > 0.0 and a > 0.0 and j > 0.0 and v < math.inf and a < math.inf
                and j < math.inf):  # fmt: skip
            return -3
        for q in (q0[i], q1[i]):
            tol = 1e-12 * max(1.0, abs(q))
            if not (q >= lim[0, i] - tol and q <= lim[1, i] + tol):  # nan fails too
                return -2
        d = abs(q1[i] - q0[i])
        if v * j >= a * a:
            tv = v / a + a / j
        else:
            tv = 2.0 * math.sqrt(v / j)
        if d == 0.0:
            t = 0.0
        elif d >= v * tv:
            t = d / v + tv
        elif d >= 2.0 * a * a * a / (j * j):
            r = a * a / j
            t = 2.0 * (0.5 * (-r + math.sqrt(r * r + 4.0 * a * d)) / a + a / j)
        else:
            t = 4.0 * np.cbrt(d / (2.0 * j))
        Ti[i] = t
        T = max(T, t)
    if T == 0.0:
        return 0
    # the slowest joint: its time-optimal profile (ruckig's step 1), whose durations add up
    # to T; every other joint: the first profile of ruckig's step 2 that lasts T
    slack = 1e-12 * T  # rounding of a joint whose own optimum is (nearly) T
    for i in range(dof):
        D = q1[i] - q0[i]
        if D == 0.0:
            continue
        d = abs(D)
        v = lim[2, i]
        a = lim[3, i]
        j = lim[4, i]
        ta = a / j
        ok = False
        if Ti[i] == T:
            t3 = 0.0
            if v * j >= a * a:
                t0 = ta
                t1 = v / a - ta
                if d >= v * (v / a + ta):
                    t3 = d / v - (v / a + ta)
                elif d >= 2.0 * a * a * a / (j * j):
                    r = a * a / j
                    t1 = 0.5 * (-r + math.sqrt(r * r + 4.0 * a * d)) / a - ta
                else:
                    t0 = np.cbrt(d / (2.0 * j))
                    t1 = 0.0
            else:
                t0 = math.sqrt(v / j)
                t1 = 0.0
                if d >= v * 2.0 * t0:
                    t3 = d / v - 2.0 * t0
                else:
                    t0 = np.cbrt(d / (2.0 * j))
            ok = True
        else:
            # time_acc0_acc1_vel: cruise at v with v (T - v/a - a/j) = d, the smaller root
            B = T - ta
            disc = B * B - 4.0 * d / a
            vc = 2.0 * d / (B + math.sqrt(disc)) if B > 0.0 and disc >= 0.0 else 0.0
            t0 = ta
            t1 = vc / a - ta
            t3 = T - 2.0 * (t1 + 2.0 * t0)
            if vc > 0.0 and t1 > -slack and t3 > -slack:
                # a bound touched to rounding: the other duration keeps the total at T
                if t1 < 0.0:
                    t1 = 0.0
                    t3 = T - 4.0 * t0
                if t3 < 0.0:
                    t3 = 0.0
                    t1 = max(0.5 * (T - 4.0 * t0), 0.0)
                ok = True
        if not ok:
            # time_vel: j t² (T - 2 t) = d on (0, T/4], where it increases. Bracketed
            # Newton from below: √(d / (j T)) is under the root (there f = -2 j t³), one
            # fixed-point step √(d / (j (T - 2 t))) still is and lands near it
            hi_ = 0.25 * T
            lo_ = min(math.sqrt(d / (j * T)), hi_)
            x = min(math.sqrt(d / (j * (T - 2.0 * lo_))), hi_)
            for _ in range(100):
                f = j * x * x * (T - 2.0 * x) - d
                if f > 0.0:
                    hi_ = x
                elif f < 0.0:
                    lo_ = x
                else:
                    break
                df = 2.0 * j * x * (T - 3.0 * x)
                xn = x - f / df if df > 0.0 else 0.5 * (lo_ + hi_)
                # converged (relative: x may be tiny) before the bracket test: a step that
                # rounds to nothing lands on the bracket's end and must not bisect away
                if abs(xn - x) <= 4e-16 * x:
                    if xn > lo_ and xn < hi_:
                        x = xn
                    break
                if not (xn > lo_ and xn < hi_):
                    xn = 0.5 * (lo_ + hi_)
                x = xn
            t0 = x
            t1 = 0.0
            t3 = T - 4.0 * x
            # the root must reach d (not stop at T/4 short of it) within the acceleration
            if not (j * x * x * (T - 2.0 * x) >= d * (1.0 - 1e-9) and j * x <= a):
                return -4
        s = 1.0 if D > 0.0 else -1.0
        # the segments' durations and jerks; their start states integrated as ruckig's
        # Profile::set does (same operations, same order), from rest at q0
        p = q0[i]
        vv = 0.0
        aa = 0.0
        for g in range(7):
            t = t0 if g % 2 == 0 else (max(t1, 0.0) if g != 3 else max(t3, 0.0))
            jj = s * j if g == 0 or g == 6 else (-s * j if g == 2 or g == 4 else 0.0)
            prof[i, 10 + g] = t
            prof[i, 17 + g] = p
            prof[i, 24 + g] = vv
            prof[i, 31 + g] = aa
            prof[i, 38 + g] = jj
            p = p + t * (vv + t * (aa / 2 + t * jj / 6))
            vv = vv + t * (aa + t * jj / 2)
            aa = aa + t * jj
    for i in range(dof):
        prof[i, 45] = q1[i]  # the rest at the goal (velocity, acceleration zero)
        if q1[i] == q0[i]:
            prof[i, 17] = q0[i]  # a joint that does not move rests at its start
    K = merge_ruckig(T, prof, 1e-13 * T, out_b, out_c)
    br = out_b[: K + 1]
    cf = out_c[:K]
    # each joint scaled about q0 to end at q1 exactly (as _joint._exact_rest_ends); only by
    # a factor up to 1: every moving joint runs at its full jerk, which a factor above 1
    # would break
    tau = br[K] - br[K - 1]
    fs[:] = 1.0
    scaled = False
    for i in range(dof):
        end = ((cf[K - 1, 3, i] * tau + cf[K - 1, 2, i]) * tau + cf[K - 1, 1, i]) * tau
        end += cf[K - 1, 0, i]
        moved = end - q0[i]
        if end == q1[i] or moved == 0.0:
            continue
        f = (q1[i] - q0[i]) / moved
        if f > 0.0 and f < 1.0:
            fs[i] = f
            scaled = True
    if scaled:
        for k in range(K):
            for i in range(dof):
                f = fs[i]
                if f != 1.0:
                    cf[k, 0, i] = q0[i] + f * (cf[k, 0, i] - q0[i])
                    cf[k, 1, i] *= f
                    cf[k, 2, i] *= f
                    cf[k, 3, i] *= f
    # checked as plan_joint checks a jerk plan, here rather than by three more calls from
    # Python: every limit (jerk included, relative tolerance 1e-9) and both states at rest
    # (1e-8 relative, ruckig's absolute precision: _ruckig_safe.PRECISION)
    cubic_peaks(br, cf, hi, lo)
    if limit_violation(hi, lo, lim[0], lim[1], lim[2], lim[3], lim[4], 1e-9):
        return -5
    for i in range(dof):
        want[0, i] = q0[i]
        want[3, i] = q1[i]
    atol[0] = 1e-8
    atol[1] = 1e-8
    atol[2] = 1e-10
    if boundary_violation(br, cf, hi, lo, want, lim[0], lim[1], lim[2], lim[3], lim[4],
                          1e-8, atol) >= 0:  # fmt: skip
        return -6
    return K


# (K, breaks, coefs), the arrays typed read-only: numba hands them to Python non-writeable
_PLAN = types.Tuple((int64, _F1, _F3))


@_kernel(_PLAN(_F1, _F1, _F2), calls=(jerk_rest_plan,))
def jerk_rest(q0, q1, lim):  # pragma: no cover - compiled
    """:func:`jerk_rest_plan` into fresh read-only arrays of the plan's own size.

    The whole plan in one call from Python, for the planners that answer in a few
    microseconds, where allocating, slicing and freezing the outputs there cost a third of
    the plan: the arrays are new on every call (no two plans share data) and come back
    read-only (typed so), ready to be a :class:`~armature.trajectory.Trajectory`'s.

    Args:
        q0: Start positions, shape (dof,) (velocity and acceleration zero).
        q1: Goal positions, shape (dof,) (velocity and acceleration zero).
        lim: Rows lower, upper, velocity, acceleration, jerk limits, shape (5, dof).

    Returns:
        ``(K, breaks, coefs)``: K > 0 pieces, shapes (K + 1,) and (K, 4, dof); or
        :func:`jerk_rest_plan`'s code ≤ 0 and two empty arrays.
    """
    dof = q0.shape[0]
    nb = 10 * dof + 1
    w = np.empty(nb + 40 * dof * dof)  # the scratch outputs, one allocation viewed
    out_b = w[:nb]
    out_c = w[nb:].reshape((10 * dof, 4, dof))
    K = jerk_rest_plan(q0, q1, lim, out_b, out_c)
    if K <= 0:
        return K, out_b[:0], out_c[:0]
    # copies of the plan's own size: a view would keep the whole scratch alive
    return K, out_b[: K + 1].copy(), out_c[:K].copy()


@_kernel(float64(_F1, _F1, _F2, float64, _W1, _W3))
def quintic_rest_plan(q0, q1, lim, T_req, out_b, out_c):  # pragma: no cover - compiled
    """A rest-to-rest quintic time scaling, timed and built as ``plan_joint`` does.

    Its duration is ``T_req`` when positive, else the shortest within the limits
    (``min_time_quintic``: ``15/8·D/v``, ``√(10/√3·D/a)``, ``∛(60·D/j)``, the slowest
    joint's, at least 1 ns); the coefficients are ``q0 + D·(10τ³ - 15τ⁴ + 6τ⁵)`` in powers of
    the time. The caller checks it as ``check_trajectory`` checks a quintic.

    Args:
        q0: Start positions, shape (dof,).
        q1: Goal positions, shape (dof,).
        lim: Rows lower, upper, velocity, acceleration, jerk limits, shape (5, dof) (rate
            limits may be infinite).
        T_req: The duration [s], or ≤ 0 for the shortest.
        out_b: Output breakpoints, shape (2,).
        out_c: Output coefficients, shape (1, 6, dof).

    Returns:
        The duration T > 0, or a code ≤ 0 for the caller's general path, which plans again
        and reports: 0 nothing moves, -1 bad shapes, -2 a state outside the position limits
        or not finite, -3 a moving joint without any rate limit and no duration, -4 the
        duration is shorter than the limits allow.
    """
    dof = q0.shape[0]
    if q1.shape[0] != dof or lim.shape[0] != 5 or lim.shape[1] != dof:
        return -1.0
    if out_b.shape[0] != 2 or out_c.shape[0] != 1 or out_c.shape[1] != 6:
        return -1.0
    if out_c.shape[2] != dof:
        return -1.0
    T_min = 0.0
    moving = False
    for i in range(dof):
        for e in range(2):
            q = q0[i] if e == 0 else q1[i]
            if not math.isfinite(q):
                return -2.0
            tol = 1e-12 * max(1.0, abs(q))
            if q < lim[0, i] - tol or q > lim[1, i] + tol:
                return -2.0
        d = abs(q1[i] - q0[i])
        if d == 0.0:
            continue
        moving = True
        v = lim[2, i]
        a = lim[3, i]
        j = lim[4, i]
        if not (math.isfinite(v) or math.isfinite(a) or math.isfinite(j)) and T_req <= 0.0:
            return -3.0
        # d / inf = 0: an infinite limit sets no bound (min_time_quintic's _safe_div)
        t = 15.0 / 8.0 * (d / v)
        t = max(t, math.sqrt(10.0 / math.sqrt(3.0) * (d / a)))
        t = max(t, np.cbrt(60.0 * (d / j)))
        T_min = max(T_min, t)
    if not moving:
        return 0.0
    if T_req > 0.0:
        if T_req < max(T_min, 1e-9) * (1 - 1e-12):
            return -4.0
        T = T_req
    else:
        T = max(T_min, 1e-9)
    out_b[0] = 0.0
    out_b[1] = T
    t3 = math.pow(T, 3.0)
    t4 = math.pow(T, 4.0)
    t5 = math.pow(T, 5.0)
    for i in range(dof):
        d = q1[i] - q0[i]
        out_c[0, 0, i] = q0[i]
        out_c[0, 1, i] = 0.0
        out_c[0, 2, i] = 0.0
        out_c[0, 3, i] = d * (10.0 / t3)
        out_c[0, 4, i] = d * (-15.0 / t4)
        out_c[0, 5, i] = d * (6.0 / t5)
    return T
