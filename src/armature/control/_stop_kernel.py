"""The safety gate's exact stop check, compiled: ``_stopping.plan_stop``'s numbers.

When the gate's cheap bound says a stop from a command may reach a position or velocity
limit (``_gate_kernel.check_command``'s code 8, a few cycles in a hundred near a limit),
the stop's closed-form plan decides. In Python that plan costs tens of µs, the cycles
that need it set the loop's p99; here it is ~1 µs. It computes what :func:`plan_stop`
computes — each joint's :class:`~armature.control._stopping.Stop1D` (duration, position
extremes, peak speed and acceleration), the joint-line test, the scaled or per-joint
extremes — with the same operations in the same order (Python's ``min``/``max`` kept as
compare-and-replace), so its verdict is the brake's own plan's, bit for bit
(``tests/control/test_stop_kernel.py`` compares the two).
"""

# numba's decorators are untyped for mypy; the kernels are typed by their signatures
# mypy: ignore-errors

from __future__ import annotations

import math
from typing import Any

from armature import _jit_cache

_jit_cache.refresh()  # before the kernel below loads from numba's cache

from numba import float64, int64, types  # noqa: E402

from armature.control._gate_kernel import REL  # noqa: E402
from armature.control._stopping import _PAR  # noqa: E402
from armature.kinematics._kernels._sig import lazy  # noqa: E402

__all__ = ["ROWS", "stop_violation"]

_A = types.Array(float64, 1, "C")
_opts = {"nogil": True, "error_model": "python"}

# rows of ``work`` (n each): per joint's own stop duration, lo, hi, v_peak, a_peak; the
# line ratio; the plan's lo, hi, v_peak (line-scaled or the joint's own)
ROWS = 9


@lazy(int64(_A, _A, _A, _A, _A, _A, _A, _A, _A, _A), **_opts)
def stop_violation(q, qd, qdd, lower, upper, V, A, J, work, out):  # noqa: PLR0912, PLR0915
    """The first limit a stop from ``(q, qd, qdd)`` at the full limits breaks (a code).

    The gate's test of ``plan_stop(q, qd, qdd, V, A, J)``: per joint in order, its peak
    speed above ``V·(1 + REL) + 1e-12`` (code 1), its lowest position below
    ``lower − REL·(1 + |q|)`` (2), its highest above ``upper + REL·(1 + |q|)`` (3); 0 when
    none. ``out`` gets the joint, the value and the bound; ``work`` (``ROWS·n``) the plan.
    """
    n = q.shape[0]
    for i in range(n):
        p0 = q[i]
        v0 = qd[i]
        a0 = qdd[i]
        Ai = A[i]
        Ji = J[i]
        # Stop1D: its phases (a, j, T), at most three
        vr = v0 + a0 * abs(a0) / (2.0 * Ji)
        if vr == 0.0:
            m = 1
            pa0 = a0
            pj0 = -math.copysign(Ji, a0) if a0 else 0.0
            pt0 = abs(a0) / Ji
            pa1 = pj1 = pt1 = pa2 = pj2 = pt2 = 0.0
        else:
            d = -1.0 if vr > 0.0 else 1.0
            w = -d * v0
            # Python's max(x, 0.0): x unless 0.0 > x (the signs of zeros kept as there)
            x = Ji * w + 0.5 * a0 * a0
            alpha = math.sqrt(0.0 if x < 0.0 else x)
            t2 = 0.0
            if alpha > Ai:
                alpha = Ai
                x = (w - (2.0 * Ai * Ai - a0 * a0) / (2.0 * Ji)) / Ai
                t2 = 0.0 if x < 0.0 else x
            m = 3
            x = (alpha - d * a0) / Ji
            pa0, pj0, pt0 = a0, d * Ji, 0.0 if x < 0.0 else x
            pa1, pj1, pt1 = d * alpha, 0.0, t2
            pa2, pj2, pt2 = d * alpha, -d * Ji, alpha / Ji
        lo = p0
        hi = p0
        p = p0
        v = v0
        vpk = abs(v0)
        apk = abs(a0)
        t0 = 0.0
        for ph in range(m):
            if ph == 0:
                a, j, T = pa0, pj0, pt0
            elif ph == 1:
                a, j, T = pa1, pj1, pt1
            else:
                a, j, T = pa2, pj2, pt2
            if T <= 0.0:
                continue
            # _roots(v, a, j/2, T): the joint turns back inside the phase
            c0 = v
            c1 = a
            c2 = 0.5 * j
            nr = 0
            r0 = 0.0
            r1 = 0.0
            if c2 == 0.0:
                if c1 != 0.0:
                    t = -c0 / c1
                    if 0.0 < t < T:
                        r0 = t
                        nr = 1
            else:
                disc = c1 * c1 - 4.0 * c2 * c0
                if not (disc < 0.0):
                    s = math.sqrt(disc)
                    qq = -0.5 * (c1 + math.copysign(s, c1))
                    t = qq / c2
                    if 0.0 < t < T:
                        r0 = t
                        nr = 1
                    t = c0 / qq if qq != 0.0 else math.inf
                    if 0.0 < t < T:
                        if nr == 0:
                            r0 = t
                        else:
                            r1 = t
                        nr += 1
            for k in range(nr):
                t = r0 if k == 0 else r1
                x = p + t * (v + t * (0.5 * a + t * j / 6.0))
                if x < lo:
                    lo = x
                if x > hi:
                    hi = x
            if j != 0.0 and (a > 0.0) != (a + j * T > 0.0):
                tv = -a / j  # the acceleration crosses zero: a speed peak
                x = abs(v + tv * (a + 0.5 * j * tv))
                if x > vpk:
                    vpk = x
            p += T * (v + T * (0.5 * a + T * j / 6.0))
            v += T * (a + 0.5 * j * T)
            x = abs(a + j * T)
            if x > apk:
                apk = x
            if p < lo:
                lo = p
            if p > hi:
                hi = p
            t0 += T
        work[i] = t0
        work[n + i] = lo
        work[2 * n + i] = hi
        work[3 * n + i] = vpk
        work[4 * n + i] = apk
    # plan_stop: the longest stop's joint (the first of equals), then the line test
    k = 0
    for i in range(1, n):
        if work[i] > work[k]:
            k = i
    line = n > 0
    if line:
        # _line_ratio(qd, qdd, k)
        use_qd = qd[k] != 0.0
        rk = qd[k] if use_qd else qdd[k]
        if rk == 0.0:
            line = False
        else:
            for i in range(n):
                work[5 * n + i] = (qd[i] if use_qd else qdd[i]) / rk
            for vec in range(2):
                scale = abs(qd[0]) if vec == 0 else abs(qdd[0])
                for i in range(1, n):
                    x = abs(qd[i]) if vec == 0 else abs(qdd[i])
                    if x > scale:
                        scale = x
                vk = qd[k] if vec == 0 else qdd[k]
                for i in range(n):
                    x = qd[i] if vec == 0 else qdd[i]
                    if abs(x - work[5 * n + i] * vk) > _PAR * scale:
                        line = False
                        break
                if not line:
                    break
    if line:
        vk_pk = work[3 * n + k]
        ak_pk = work[4 * n + k]
        for i in range(n):
            r = abs(work[5 * n + i])
            if (
                r * vk_pk > V[i] * (1 + 1e-12)
                or r * ak_pk > A[i] * (1 + 1e-12)
                or r * J[k] > J[i] * (1 + 1e-12)
            ):
                line = False  # the scaled stop would exceed joint i: each on its own
                break
    if line:
        pk = q[k]
        slo = work[n + k] - pk
        shi = work[2 * n + k] - pk
        vk_pk = work[3 * n + k]
        for i in range(n):
            r = work[5 * n + i]
            x = r * slo
            y = r * shi
            work[6 * n + i] = q[i] + (y if y < x else x)  # min(x, y)
            work[7 * n + i] = q[i] + (y if y > x else x)  # max(x, y)
            work[8 * n + i] = abs(r) * vk_pk
    else:
        for i in range(n):
            work[6 * n + i] = work[n + i]
            work[7 * n + i] = work[2 * n + i]
            work[8 * n + i] = work[3 * n + i]
    # Gate.check's verdict, joint by joint
    for i in range(n):
        span = 1.0 + abs(q[i])
        out[0] = i
        x = work[8 * n + i]
        if x > V[i] * (1 + REL) + 1e-12:
            out[1], out[2] = x, V[i]
            return 1
        x = work[6 * n + i]
        if x < lower[i] - REL * span:
            out[1], out[2] = x, lower[i]
            return 2
        x = work[7 * n + i]
        if x > upper[i] + REL * span:
            out[1], out[2] = x, upper[i]
            return 3
    return 0


def kernel() -> Any:
    """:func:`stop_violation`'s compiled entry point, ready (compiled or loaded now)."""
    from armature.kinematics._kernels._sig import entry

    return entry(stop_violation)


def cached() -> bool:
    """Whether :func:`stop_violation` is compiled here or in numba's on-disk cache."""
    from armature.kinematics._kernels._sig import cached as _cached

    return bool(_cached(stop_violation))


def compile_beside() -> None:
    """Not cached yet: compile it in a helper process, off every critical path.

    Its compile (1-2 s) is not worth a first run's start-up (the demo's cold start), and
    the gate needs it only near a limit: until a later controller finds it cached, the
    gate checks stops on Python floats (the same verdicts). The helper starts only on a
    free core (``_sig.beside``'s rules).
    """
    if not cached():
        from armature.kinematics._kernels._sig import beside

        beside(__name__, "stop_violation")
