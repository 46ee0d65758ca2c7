"""Joint rates of a Cartesian state, compiled: the per-cycle linear algebra of tracking.

NumPy's ``linalg.solve`` costs ~10-20 µs for a 6×6 system, its dispatch more than the
arithmetic; compiled, the whole of it is ~1 µs. ``_tracking.joint_rates`` calls these.
"""

# numba's decorators are untyped for mypy; the kernels are typed by their signatures
# mypy: ignore-errors

from __future__ import annotations

import math

from armature import _jit_cache

_jit_cache.refresh()  # before the kernels below load from numba's cache

import numpy as np  # noqa: E402
from numba import float64, int64, types, void  # noqa: E402

from armature.kinematics._kernels._sig import lazy  # noqa: E402

__all__ = [
    "follow_post",
    "follow_pre",
    "goal_coords",
    "jdot_correct",
    "line_point",
    "pose_of",
    "fd_point",
    "rates_first",
    "rates_second",
    "solve_min_norm",
    "twist",
    "unwrap_shift",
]

_A1 = types.Array(float64, 1, "C")
_A2 = types.Array(float64, 2, "C")
# compiled on first use (``warm_kernels`` readies them before an arm's first cycle);
# numba's default (Python) error model, as these kernels were always built with
_opts = {"nogil": True, "error_model": "python"}


@lazy(void(_A2, _A1, _A1, _A1, _A1, _A1), **_opts)
def twist(R0, x, xd, xdd, v, a):
    """``v = [ṗ; R0·Jl(φ)·φ̇]`` and ``a = [p̈; R0·Jl(φ)·φ̈]`` for ``x = [p, φ]``."""
    px, py, pz = x[3], x[4], x[5]
    th2 = px * px + py * py + pz * pz
    if th2 < 1e-8:  # series: the closed form loses its digits
        c1 = 0.5 - th2 / 24.0
        c2 = 1.0 / 6.0 - th2 / 120.0
    else:
        th = math.sqrt(th2)
        c1 = (1.0 - math.cos(th)) / th2
        c2 = (th - math.sin(th)) / (th2 * th)
    for src, dst in ((xd, v), (xdd, a)):
        wx, wy, wz = src[3], src[4], src[5]
        # Jl·w = w + c1·(φ×w) + c2·(φ×(φ×w))
        cx, cy, cz = py * wz - pz * wy, pz * wx - px * wz, px * wy - py * wx
        dx, dy, dz = py * cz - pz * cy, pz * cx - px * cz, px * cy - py * cx
        jx, jy, jz = wx + c1 * cx + c2 * dx, wy + c1 * cy + c2 * dy, wz + c1 * cz + c2 * dz
        for k in range(3):
            dst[k] = src[k]
            dst[3 + k] = R0[k, 0] * jx + R0[k, 1] * jy + R0[k, 2] * jz


@lazy(void(_A2, _A2, _A1, float64, _A1), **_opts)
def jdot_correct(J, J2, qd, h, a):
    """``a −= (J2 − J)·q̇ / h``: the ``J̇·q̇`` term by a finite difference along q̇."""
    m, n = J.shape
    for r in range(m):
        s = 0.0
        for c in range(n):
            s += (J2[r, c] - J[r, c]) * qd[c]
        a[r] -= s / h


@lazy(void(_A2, _A1, _A1), **_opts)
def solve_min_norm(J, b, out):
    """``out = J⁺·b``: the solution of ``J·x = b`` (m = n), or of least norm (m < n).

    Gaussian elimination with partial pivoting on ``J`` (square) or on ``J·Jᵀ``; a
    singular system gives NaN (the safety gate refuses it), never an exception.
    """
    m, n = J.shape
    M = np.empty((m, m))
    y = np.empty(m)
    square = m == n
    for r in range(m):
        y[r] = b[r]
        for c in range(m):
            if square:
                M[r, c] = J[r, c]
            else:
                s = 0.0
                for k in range(n):
                    s += J[r, k] * J[c, k]
                M[r, c] = s
    scale = 0.0
    for r in range(m):
        for c in range(m):
            scale = max(scale, abs(M[r, c]))
    for col in range(m):
        p = col
        for r in range(col + 1, m):
            if abs(M[r, col]) > abs(M[p, col]):
                p = r
        if abs(M[p, col]) <= 1e-14 * scale:
            for k in range(n):
                out[k] = math.nan
            return
        if p != col:
            for c in range(m):
                M[col, c], M[p, c] = M[p, c], M[col, c]
            y[col], y[p] = y[p], y[col]
        for r in range(col + 1, m):
            f = M[r, col] / M[col, col]
            for c in range(col, m):
                M[r, c] -= f * M[col, c]
            y[r] -= f * y[col]
    for r in range(m - 1, -1, -1):
        s = y[r]
        for c in range(r + 1, m):
            s -= M[r, c] * y[c]
        y[r] = s / M[r, r]
    if square:
        for k in range(n):
            out[k] = y[k]
    else:
        for k in range(n):
            s = 0.0
            for r in range(m):
                s += J[r, k] * y[r]
            out[k] = s


@lazy(float64(_A2, _A1, _A2, _A1, _A1, _A1), **_opts)
def rates_first(R0, s, J, v, a, qd):
    """``twist`` of ``s = [x, ẋ, ẍ]`` (18,) into ``v``, ``a``, then ``qd = J⁺·v``.

    Returns ``max |qd|`` (NaN when a component is NaN): the step of the ``J̇·q̇`` finite
    difference. One call for what ``joint_rates`` did in three (each call from Python
    costs more than its arithmetic).
    """
    twist(R0, s[0:6], s[6:12], s[12:18], v, a)
    solve_min_norm(J, v, qd)
    sp = 0.0
    for k in range(qd.shape[0]):
        x = abs(qd[k])
        if math.isnan(x):
            return math.nan
        sp = max(sp, x)
    return sp


@lazy(void(_A2, _A2, _A1, float64, _A1, _A1), **_opts)
def rates_second(J, J2, qd, h, a, qdd):
    """``a −= (J2 − J)·q̇ / h`` where ``h > 0`` (``jdot_correct``), then ``qdd = J⁺·a``."""
    if h > 0.0:
        jdot_correct(J, J2, qd, h, a)
    solve_min_norm(J, a, qdd)


@lazy(void(_A2, _A1, _A2), **_opts)
def pose_of(R0, s, T):
    """``T[:3] = [R0·exp(s[3:6]) | s[:3]]``, the last row of ``T`` kept.

    ``_scalar.exp_pose`` compiled, operation for operation in its order (no fast-math: the
    same IEEE results, bit for bit; the tests compare the two).
    """
    x, y, z = s[3], s[4], s[5]
    th2 = x * x + y * y + z * z
    if th2 < 1e-12:  # second-order series: exact to rounding below 1e-6 rad
        a = 1.0 - th2 / 6.0
        b = 0.5 - th2 / 24.0
    else:
        th = math.sqrt(th2)
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
    e00 = 1.0 - b * (y * y + z * z)
    e01 = b * x * y - a * z
    e02 = b * x * z + a * y
    e10 = b * x * y + a * z
    e11 = 1.0 - b * (x * x + z * z)
    e12 = b * y * z - a * x
    e20 = b * x * z - a * y
    e21 = b * y * z + a * x
    e22 = 1.0 - b * (x * x + y * y)
    for k in range(3):
        r0, r1, r2 = R0[k, 0], R0[k, 1], R0[k, 2]
        T[k, 0] = r0 * e00 + r1 * e10 + r2 * e20
        T[k, 1] = r0 * e01 + r1 * e11 + r2 * e21
        T[k, 2] = r0 * e02 + r1 * e12 + r2 * e22
        T[k, 3] = s[k]


@lazy(void(_A1, _A1, _A1, _A1, _A1, _A1, _A1), **_opts)
def unwrap_shift(q, q0, revolute, lower, upper, delta, out):
    """``out = unwrap(q[:n], q0) + delta`` (n = ``out``'s length): ``_scalar.unwrap``, compiled.

    A revolute joint (``revolute`` nonzero) more than π from ``q0`` moves by 2πk to the
    nearest value, where that stays inside its limits; then ``delta`` is added.
    """
    pi = math.pi
    two_pi = 2.0 * math.pi
    for j in range(out.shape[0]):
        x = q[j]
        b = q0[j]
        d = x - b
        if not (-pi <= d <= pi):
            near = b + (d + pi) % two_pi - pi
            if revolute[j] != 0.0 and lower[j] <= near <= upper[j]:
                x = near
        out[j] = x + delta[j]


@lazy(void(_A1, _A1, float64, _A1), **_opts)
def fd_point(q, qd, h, q2):
    """``q2 = q + h·q̇``: where ``joint_rates`` takes the second Jacobian (its operations)."""
    for k in range(q.shape[0]):
        q2[k] = q[k] + h * qd[k]


@lazy(void(_A1, _A1, float64, float64, float64, _A1), **_opts)
def line_point(q0, d, sp, sv, sa, block):
    """``block = [q0 + d·s, d·ṡ, d·s̈]``: a joint line's command at path state (s, ṡ, s̈)."""
    n = q0.shape[0]
    for i in range(n):
        block[i] = q0[i] + d[i] * sp
        block[n + i] = d[i] * sv
        block[2 * n + i] = d[i] * sa


@lazy(void(_A1, float64, _A1), **_opts)
def follow_pre(v, dt, out):
    """The moving-goal law's inputs (``_Follower.follow``), operation for operation.

    ``v = [g1, prev, vlim, vmax, x, xd]`` (n each); writes ``out = [vg1, x − prev,
    xd − vg1, max(vmax − |vg1|, 0.05·vmax)]`` with ``vg1 = min(max((g1 − prev)/dt, −vlim),
    vlim)``, Python's ``min``/``max`` order kept (a NaN passes through as it does there).
    """
    n = v.shape[0] // 6
    for i in range(n):
        g, p, lim, m = v[i], v[n + i], v[2 * n + i], v[3 * n + i]
        x, xd = v[4 * n + i], v[5 * n + i]
        vg = (g - p) / dt
        if -lim > vg:  # max(vg, -lim)
            vg = -lim
        if lim < vg:  # min(., lim)
            vg = lim
        out[i] = vg
        out[n + i] = x - p
        out[2 * n + i] = xd - vg
        a = m - abs(vg)
        b = 0.05 * m
        out[3 * n + i] = b if b > a else a  # max(a, b)


@lazy(int64(_A1, _A1, _A1, float64, float64, _A1), **_opts)
def follow_post(v, pre, e, tol_p, tol_v, block):
    """The moving-goal law's state after Ruckig's step (``_Follower.follow``), in one call.

    ``v`` and ``pre`` are :func:`follow_pre`'s input and output, ``e = [e, ė, ë]`` Ruckig's
    new error state (n each); writes ``block = [g1 + e, vg1 + ė, ë]`` and returns 1 when
    the goal is reached: ``max(map(abs, e)) < tol_p and max(map(abs, ė)) < tol_v``, Python's
    ``max`` order kept (a NaN counts only where it is first, as there).
    """
    n = e.shape[0] // 3
    mp = abs(e[0])
    mv = abs(e[n])
    for i in range(n):
        block[i] = v[i] + e[i]
        block[n + i] = pre[i] + e[n + i]
        block[2 * n + i] = e[2 * n + i]
        a = abs(e[i])
        if a > mp:
            mp = a
        b = abs(e[n + i])
        if b > mv:
            mv = b
    return 1 if mp < tol_p and mv < tol_v else 0


@lazy(int64(_A2, _A2, _A1), **_opts)
def goal_coords(R0, G, g):
    """``g = _scalar.log_rel(R0, G)`` (the same operations); 0 near π (``g`` unwritten).

    Where the rotation is within ~0.14 rad of π (``c < −0.99``) the careful formula of
    ``spatial.so3_log`` is needed: the caller takes ``log_rel`` itself.
    """
    m = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            m[r, c] = R0[0, r] * G[0, c] + R0[1, r] * G[1, c] + R0[2, r] * G[2, c]
    cth = 0.5 * (m[0, 0] + m[1, 1] + m[2, 2] - 1.0)
    if cth < -0.99:
        return 0
    sx = (m[2, 1] - m[1, 2]) * 0.5
    sy = (m[0, 2] - m[2, 0]) * 0.5
    sz = (m[1, 0] - m[0, 1]) * 0.5
    sn = math.sqrt(sx * sx + sy * sy + sz * sz)
    cm = cth if cth < 1.0 else 1.0  # min(1.0, c)
    th = math.atan2(sn, cm)
    k = 1.0 + th * th / 6.0 if sn < 1e-8 else th / sn
    g[0] = G[0, 3]
    g[1] = G[1, 3]
    g[2] = G[2, 3]
    g[3] = sx * k
    g[4] = sy * k
    g[5] = sz * k
    return 1


def kernels() -> tuple:
    """``(twist, jdot_correct, solve_min_norm)``: their compiled entry points, ready.

    Compiled here, or loaded from numba's cache, on the first call (``warm_kernels``
    makes that call before an arm's first cycle).
    """
    from armature.kinematics._kernels._sig import entry

    return entry(twist), entry(jdot_correct), entry(solve_min_norm)


def fused() -> tuple:
    """``(rates_first, rates_second)``: their compiled entry points, ready."""
    from armature.kinematics._kernels._sig import entry

    return entry(rates_first), entry(rates_second)


def cart() -> tuple:
    """``(pose_of, unwrap_shift, fd_point, line_point)``: the cycle's own kernels, ready.

    The first three a Cartesian cycle's (with :func:`fused`'s), the last a joint line's.
    """
    from armature.kinematics._kernels._sig import entry

    return entry(pose_of), entry(unwrap_shift), entry(fd_point), entry(line_point)


def follow() -> tuple:
    """``(follow_pre, goal_coords, follow_post)``: a moving goal's per-cycle kernels, ready."""
    from armature.kinematics._kernels._sig import entry

    return entry(follow_pre), entry(goal_coords), entry(follow_post)
