"""Compiled IK kernels: damped least squares (numeric) and subproblem closed forms.

This is the one module of ``armature.ik`` that imports numba. Kernels take only arrays and
scalars and write into caller-allocated outputs. They call the FK/Jacobian kernels of
:mod:`armature.kinematics._kernels` (``fk_into``, ``jac_into``) on the packed chain.

Closed forms work on the product-of-exponentials (POE) geometry of the chain at zero joint
values: unit axes ``H[i]``, a point on each axis ``P[i]`` (world frame) and the home pose
``M``, so that ``T(θ) = exp(ξ1 θ1) ... exp(ξ6 θ6) M`` with ``θ_i = m_i q_i + o_i``. The
subproblems (Paden–Kahan 1–3, IK-Geo 4) are solved on 3-tuples, which numba keeps in
registers.
"""

from __future__ import annotations

import numpy as np
from numba import float64, int64, njit, prange, types, void

from armature.kinematics._kernels import _sincos, fk_into, jac_into

_opts = {"cache": True, "nogil": True, "error_model": "numpy"}

TWO_PI = 2.0 * np.pi


def ready(kernel, sig):  # type: ignore[no-untyped-def]
    """Compile a lazily typed kernel for its one signature on first use, then freeze it.

    The parallel batch kernels are compiled only when a batch is first solved (not at
    import), and, like the kernels with a signature in the decorator, exactly once.
    """
    if not kernel.signatures:
        kernel.compile(sig)
        kernel.disable_compile()
    return kernel


# closed-form kinds (see armature.ik._analysis)
KIND_SW_PARALLEL = 1  # axes 4,5,6 intersect; axes 2,3 parallel (PUMA, ABB IRB, KUKA KR)
KIND_SW_INTERSECT = 2  # axes 4,5,6 intersect; axes 1,2 intersect
KIND_THREE_PARALLEL = 3  # axes 2,3,4 parallel; axes 5,6 intersect (UR family)

# ------------------------------------------------------------------ 3-vector helpers


@njit(**_opts)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(**_opts)
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(**_opts)
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(**_opts)
def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(**_opts)
def _scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@njit(**_opts)
def _perp(k, a):
    """Component of a perpendicular to the unit vector k."""
    d = _dot(k, a)
    return (a[0] - d * k[0], a[1] - d * k[1], a[2] - d * k[2])


@njit(**_opts)
def _rot(k, c, s, v):
    """Rodrigues: rotate v about unit k by the angle with cosine c, sine s."""
    kv = _cross(k, v)
    d = _dot(k, v) * (1.0 - c)
    return (
        v[0] * c + kv[0] * s + k[0] * d,
        v[1] * c + kv[1] * s + k[1] * d,
        v[2] * c + kv[2] * s + k[2] * d,
    )


@njit(**_opts)
def _sc(x):
    """(cos x, sin x), compiled once (inlining the polynomial everywhere costs compile time)."""
    return _sincos(x)


@njit(**_opts)
def _rota(k, th, v):
    c, s = _sc(th)
    return _rot(k, c, s, v)


@njit(**_opts)
def _row(A, i):
    return (A[i, 0], A[i, 1], A[i, 2])


@njit(**_opts)
def _matvec(R, v):
    """R (3x3 as a (4,4) or (3,3) array) @ v."""
    return (
        R[0, 0] * v[0] + R[0, 1] * v[1] + R[0, 2] * v[2],
        R[1, 0] * v[0] + R[1, 1] * v[1] + R[1, 2] * v[2],
        R[2, 0] * v[0] + R[2, 1] * v[1] + R[2, 2] * v[2],
    )


@njit(**_opts)
def _matTvec(R, v):
    return (
        R[0, 0] * v[0] + R[1, 0] * v[1] + R[2, 0] * v[2],
        R[0, 1] * v[0] + R[1, 1] * v[1] + R[2, 1] * v[2],
        R[0, 2] * v[0] + R[1, 2] * v[1] + R[2, 2] * v[2],
    )


@njit(**_opts)
def _apply(T, v):
    """T (4,4) applied to the point v."""
    return (
        T[0, 0] * v[0] + T[0, 1] * v[1] + T[0, 2] * v[2] + T[0, 3],
        T[1, 0] * v[0] + T[1, 1] * v[1] + T[1, 2] * v[2] + T[1, 3],
        T[2, 0] * v[0] + T[2, 1] * v[1] + T[2, 2] * v[2] + T[2, 3],
    )


# ------------------------------------------------------------------ subproblems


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
def _sp1(k, p, q):
    """Subproblem 1: θ with R(k, θ) p = q (least squares). Returns (θ, |p⊥|·|q⊥|)."""
    pp = _perp(k, p)
    qp = _perp(k, q)
    return np.arctan2(_dot(k, _cross(pp, qp)), _dot(pp, qp)), np.sqrt(_dot(pp, pp) * _dot(qp, qp))


@njit(**_opts)
def _sp4(h, k, p, d, tol):
    """Subproblem 4: θ with hᵀ R(k, θ) p = d (0, 1, 2 or 3 = every θ)."""
    pp = _perp(k, p)
    a = _dot(h, pp)
    b = _dot(h, _cross(k, p))
    c = d - _dot(k, p) * _dot(k, h)
    return trig_solve(a, b, c, tol)


@njit(**_opts)
def _sp3(k, p, q, dist, tol):
    """Subproblem 3: θ with |R(k, θ) p − q| = dist, k through the origin."""
    kp = _dot(k, p)
    kq = _dot(k, q)
    pp = _perp(k, p)
    a = _dot(q, pp)
    b = _dot(q, _cross(k, p))
    c = 0.5 * (_dot(p, p) + _dot(q, q) - dist * dist) - kp * kq
    return trig_solve(a, b, c, tol)


# ------------------------------------------------------------------ closed-form 6R
#
# The subproblems below return (cos θ, sin θ) pairs rather than angles: a joint's motion is
# then applied with its cosine and sine as they come out of the algebra, and each angle
# costs one arctan2, when it is written out. (An angle, then its sine and cosine back,
# costs ~40 ns per joint and branch; the 8 solutions of a 6R arm need ~60 of them.)


# fdlibm's atan kernel (|x| <= 1 after the octant reduction): inlined, no libm call
_ATANHI0 = 4.63647609000806093515e-01  # atan(0.5)
_ATANHI1 = 7.85398163397448278999e-01  # atan(1)
_ATANLO0 = 2.26987774529616870924e-17
_ATANLO1 = 3.06161699786838301793e-17
_AT0 = 3.33333333333329318027e-01
_AT1 = -1.99999999998764832476e-01
_AT2 = 1.42857142725034663711e-01
_AT3 = -1.11111104054623557880e-01
_AT4 = 9.09088713343650656196e-02
_AT5 = -7.69187620504482999495e-02
_AT6 = 6.66107313738753120669e-02
_AT7 = -5.83357013379057348645e-02
_AT8 = 4.97687799461593236017e-02
_AT9 = -3.65315727442169155270e-02
_AT10 = 1.62858201153657823623e-02
_PI = 3.14159265358979311600e00
_PI_LO = 1.2246467991473531772e-16
_PIO2_HI = 1.57079632679489655800e00
_PIO2_LO = 6.12323399573676603587e-17


@njit(inline="always")
def _atan2(y, x):
    """arctan2(y, x) for finite y, x to ~1 ulp (fdlibm's atan on the octant), inlined.

    A libm call per angle stops the compiler from overlapping independent angles; the
    closed forms need ~30 of them per target. (0, 0) gives 0, (0, x < 0) gives π.
    """
    ax = abs(x)
    ay = abs(y)
    swap = ay > ax
    num = ax if swap else ay
    den = ay if swap else ax
    t = 0.0 if den == 0.0 else num / den  # in [0, 1]
    if t < 0.4375:
        u = t
        hi = 0.0
        lo = 0.0
    elif t < 0.6875:
        u = (2.0 * t - 1.0) / (2.0 + t)
        hi = _ATANHI0
        lo = _ATANLO0
    else:
        u = (t - 1.0) / (t + 1.0)
        hi = _ATANHI1
        lo = _ATANLO1
    z = u * u
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    a = hi - ((u * (s1 + s2) - lo) - u)
    if swap:
        a = _PIO2_HI - (a - _PIO2_LO)
    if x < 0.0:
        a = _PI - (a - _PI_LO)
    return -a if y < 0.0 else a


@njit(**_opts)
def trig_cs(a, b, c, tol):
    """:func:`trig_solve` as (cos, sin) pairs: ``(n, c_a, s_a, c_b, s_b)``.

    With r = √(a² + b²), (a, b) = r (cos φ, sin φ) and x = c / r, the roots are φ ± arccos x:
    their cosines and sines follow from cos φ, sin φ, x and √(1 − x²) without any trig call.
    n = 3 ("every θ") and n = 0 return (1, 0) pairs.
    """
    r = np.sqrt(a * a + b * b)
    if r <= tol:
        if abs(c) <= tol:
            return 3, 1.0, 0.0, 1.0, 0.0
        return 0, 1.0, 0.0, 1.0, 0.0
    cp = a / r
    sp = b / r
    x = c / r
    if x > 1.0:
        if x - 1.0 > tol:
            return 0, 1.0, 0.0, 1.0, 0.0
        return 1, cp, sp, cp, sp
    if x < -1.0:
        if -1.0 - x > tol:
            return 0, 1.0, 0.0, 1.0, 0.0
        return 1, -cp, -sp, -cp, -sp
    sd = np.sqrt((1.0 - x) * (1.0 + x))
    if x > 0.0 and sd < 1e-12:
        return 1, cp, sp, cp, sp
    return 2, cp * x - sp * sd, sp * x + cp * sd, cp * x + sp * sd, sp * x - cp * sd


@njit(**_opts)
def _sp1cs(k, p, q):
    """Subproblem 1 as (cos θ, sin θ, |p⊥|·|q⊥|); (1, 0, 0) when either is on the axis."""
    pp = _perp(k, p)
    qp = _perp(k, q)
    x = _dot(pp, qp)
    y = _dot(k, _cross(pp, qp))
    r = np.sqrt(x * x + y * y)
    if r == 0.0:
        return 1.0, 0.0, 0.0
    return x / r, y / r, r


@njit(**_opts)
def _sp4cs(h, k, p, d, tol):
    """Subproblem 4 (hᵀ R(k, θ) p = d) as :func:`trig_cs` pairs."""
    a = _dot(h, _perp(k, p))
    b = _dot(h, _cross(k, p))
    return trig_cs(a, b, d - _dot(k, p) * _dot(k, h), tol)


@njit(**_opts)
def _sp3cs(k, p, q, dist, tol):
    """Subproblem 3 (|R(k, θ) p − q| = dist, k through the origin) as :func:`trig_cs` pairs."""
    a = _dot(q, _perp(k, p))
    b = _dot(q, _cross(k, p))
    c = 0.5 * (_dot(p, p) + _dot(q, q) - dist * dist) - _dot(k, p) * _dot(k, q)
    return trig_cs(a, b, c, tol)


@njit(**_opts)
def _expcs(h, p, c, s, x):
    """exp(ξ θ) x for the revolute axis h through p, θ given by (cos, sin)."""
    return _add(p, _rot(h, c, s, _sub(x, p)))


@njit(**_opts)
def _exp_point(H, P, i, th, x):
    """exp(ξ_i θ) x for a revolute axis through P[i]."""
    p = _row(P, i)
    return _add(p, _rota(_row(H, i), th, _sub(x, p)))


@njit(**_opts)
def _arm_bits(h1, p1, h2, p2, p3, w):
    """Configuration bits 0 (arm) and 1 (elbow), in the frame before joint 1 moves.

    ``p3`` and ``w`` are a point on axis 3 and the wrist point (wrist centre, or the point
    on axis 4 for the UR family) moved by joint 2 and 3 only: rotating everything back
    about axis 1 leaves the sign tests below unchanged. bit 0: right (shoulder offset
    along axis 2, arm to the right of the reach) or front (wrist on the side of the
    shoulder offset); bit 1: elbow above the shoulder–wrist line (along axis 1).
    """
    d = _sub(w, p1)
    o = _scale(_dot(d, h2), h2)
    f = _perp(h2, _perp(h1, d))
    code = 0
    if _dot(o, o) > 1e-12:
        if _dot(_cross(o, f), h1) > 0.0:
            code |= 1
    else:
        s = _perp(h2, _perp(h1, _sub(p2, p1)))
        if _dot(f, s) >= 0.0:
            code |= 1
    a = _perp(h2, _sub(p3, p2))
    b = _perp(h2, _sub(w, p2))
    bb = _dot(b, b)
    if bb > 0.0:
        oe = _sub(a, _scale(_dot(a, b) / bb, b))
        if _dot(oe, h1) > 0.0:
            code |= 2
    return code


@njit(**_opts)
def _wrist_cs(H, G, c1, s1, c2, s2, c3, s3, t1, t2, t3, br, lab, rep4, tol, out, k):  # noqa: PLR0913
    """Axes 4, 5, 6 (rotation only): R4 R5 R6 = (R1 R2 R3)ᵀ G; rows k.. of out.

    Joints 1..3 come as (cos, sin) and as angles t1..t3. A wrist singularity (h6 ∥ h4 after
    the motion) is a one-parameter family; its representative keeps θ4 = rep4. Returns
    (next row, singular).
    """
    h1 = _row(H, 0)
    h2 = _row(H, 1)
    h3 = _row(H, 2)
    h4 = _row(H, 3)
    h5 = _row(H, 4)
    h6 = _row(H, 5)
    # u: a unit vector perpendicular to h6
    if abs(h6[0]) < 0.9:
        u = _perp(h6, (1.0, 0.0, 0.0))
    else:
        u = _perp(h6, (0.0, 1.0, 0.0))
    u = _scale(1.0 / np.sqrt(_dot(u, u)), u)
    # target directions of h6 and u in the frame after joints 1..3: (R1 R2 R3)ᵀ G
    v = _matvec(G, h6)
    w = _matvec(G, u)
    v = _rot(h1, c1, -s1, v)
    w = _rot(h1, c1, -s1, w)
    v = _rot(h2, c2, -s2, v)
    w = _rot(h2, c2, -s2, w)
    v = _rot(h3, c3, -s3, v)
    w = _rot(h3, c3, -s3, w)
    # R(h5, θ5) h6 = R(h4, −θ4) v  → SP4 on φ = −θ4: h5ᵀ R(h4, φ) v = h5·h6
    n, ca, sa, cb, sb = _sp4cs(h5, h4, v, _dot(h5, h6), tol)
    sing = 0
    if n == 3:
        sing = 1
        n = 1
        cr, sr = _sc(rep4)
        ca = cr
        sa = -sr
    for j in range(n):
        cphi = ca if j == 0 else cb
        sphi = sa if j == 0 else sb
        r = _rot(h4, cphi, sphi, v)
        c5, s5, _ = _sp1cs(h5, h6, r)
        # R6 u = (R4 R5)ᵀ w
        wt = _rot(h5, c5, -s5, _rot(h4, cphi, sphi, w))
        c6, s6, _ = _sp1cs(h6, u, wt)
        if k < out.shape[0]:
            out[k, 0] = t1
            out[k, 1] = t2
            out[k, 2] = t3
            out[k, 3] = _atan2(-sphi, cphi)
            out[k, 4] = _atan2(s5, c5)
            out[k, 5] = _atan2(s6, c6)
            out[k, 6] = br + 4 * j
            out[k, 7] = lab
            k += 1
    return k, sing


@njit(**_opts)
def _cf6(kind, H, P, X, G, rep4, tol, out):  # noqa: PLR0912, PLR0915
    """Raw joint values θ (up to 8 x 6) of a 6R closed form from G = T M⁻¹.

    Rows of ``out`` (8, 8): θ1..θ6 [rad], the branch code (bit 0 shoulder, bit 1 elbow,
    bit 2 wrist) and the configuration bits 0, 1 of :func:`_arm_bits`. Returns
    (count, singular family met).
    """
    k = 0
    sing = 0
    h1 = _row(H, 0)
    h2 = _row(H, 1)
    h3 = _row(H, 2)
    p1 = _row(P, 0)
    p2 = _row(P, 1)
    p3 = _row(P, 2)
    x = (X[0], X[1], X[2])
    if kind == KIND_SW_PARALLEL:
        w = _apply(G, x)  # wrist centre in the world
        n1, ca1, sa1, cb1, sb1 = _sp4cs(h2, h1, _sub(w, p1), _dot(h2, _sub(x, p1)), tol)
        if n1 == 3:  # wrist centre on axis 1 (shoulder singularity): representative
            sing = 1
            n1 = 1
        xp = _perp(h3, _sub(x, p3))
        qp = _perp(h3, _sub(p2, p3))
        for i1 in range(n1):
            cphi = ca1 if i1 == 0 else cb1
            sphi = sa1 if i1 == 0 else sb1
            t1 = _atan2(-sphi, cphi)
            y = _expcs(h1, p1, cphi, sphi, w)
            dy = _perp(h3, _sub(y, p2))
            n3, ca3, sa3, cb3, sb3 = _sp3cs(h3, xp, qp, np.sqrt(_dot(dy, dy)), tol)
            if n3 == 3:
                n3 = 1
                sing = 1
            for i3 in range(n3):
                c3 = ca3 if i3 == 0 else cb3
                s3 = sa3 if i3 == 0 else sb3
                z = _expcs(h3, p3, c3, s3, x)
                c2, s2, _ = _sp1cs(h2, _sub(z, p2), _sub(y, p2))
                lab = _arm_bits(h1, p1, h2, p2, _expcs(h2, p2, c2, s2, p3),
                                _expcs(h2, p2, c2, s2, z))  # fmt: skip
                t2 = _atan2(s2, c2)
                t3 = _atan2(s3, c3)
                k, sg = _wrist_cs(H, G, cphi, -sphi, c2, s2, c3, s3, t1, t2, t3, i1 + 2 * i3, lab,
                                  rep4, tol, out, k)  # fmt: skip
                sing |= sg
        return k, sing
    if kind == KIND_SW_INTERSECT:
        w = _apply(G, x)
        c = (X[3], X[4], X[5])
        dw = _sub(w, c)
        n3, ca3, sa3, cb3, sb3 = _sp3cs(h3, _sub(x, p3), _sub(c, p3), np.sqrt(_dot(dw, dw)), tol)
        if n3 == 3:
            n3 = 1
            sing = 1
        for i3 in range(n3):
            c3 = ca3 if i3 == 0 else cb3
            s3 = sa3 if i3 == 0 else sb3
            z3 = _expcs(h3, p3, c3, s3, x)
            z = _sub(z3, c)
            # R(h2, θ2) z = R(h1, −θ1) dw: SP4 on φ = −θ1
            n1, ca1, sa1, cb1, sb1 = _sp4cs(h2, h1, dw, _dot(h2, z), tol)
            if n1 == 3:
                sing = 1
                n1 = 1
            for i1 in range(n1):
                cphi = ca1 if i1 == 0 else cb1
                sphi = sa1 if i1 == 0 else sb1
                r = _rot(h1, cphi, sphi, dw)
                c2, s2, _ = _sp1cs(h2, z, r)
                lab = _arm_bits(h1, p1, h2, p2, _expcs(h2, p2, c2, s2, p3),
                                _expcs(h2, p2, c2, s2, z3))  # fmt: skip
                k, sg = _wrist_cs(H, G, cphi, -sphi, c2, s2, c3, s3, _atan2(-sphi, cphi),
                                  _atan2(s2, c2), _atan2(s3, c3), i1 + 2 * i3, lab,
                                  rep4, tol, out, k)  # fmt: skip
                sing |= sg
        return k, sing
    if kind == KIND_THREE_PARALLEL:
        h4 = _row(H, 3)
        h5 = _row(H, 4)
        h6 = _row(H, 5)
        p4 = _row(P, 3)
        p5 = _row(P, 4)
        p6 = _row(P, 5)
        w = _apply(G, x)
        # h2·(exp1⁻¹ w) = h2·x : SP4 on φ = −θ1
        n1, ca1, sa1, cb1, sb1 = _sp4cs(h2, h1, _sub(w, p1), _dot(h2, _sub(x, p1)), tol)
        if n1 == 3:
            sing = 1
            n1 = 1
        g6 = _matvec(G, h6)
        xp = _perp(h3, _sub(p4, p3))
        qp = _perp(h3, _sub(p2, p3))
        a5 = _dot(h2, _perp(h5, h6))
        b5 = _dot(h2, _cross(h5, h6))
        d5 = _dot(h5, h6) * _dot(h5, h2)
        if abs(h4[0]) < 0.9:
            e = _perp(h4, (1.0, 0.0, 0.0))
        else:
            e = _perp(h4, (0.0, 1.0, 0.0))
        for i1 in range(n1):
            cphi = ca1 if i1 == 0 else cb1
            sphi = sa1 if i1 == 0 else sb1
            c1 = cphi
            s1 = -sphi
            t1 = _atan2(s1, c1)
            # h2ᵀ R5 h6 = h2ᵀ R1ᵀ g6
            n5, ca5, sa5, cb5, sb5 = trig_cs(a5, b5, _dot(h2, _rot(h1, cphi, sphi, g6)) - d5, tol)
            if n5 == 3:
                sing = 1
                n5 = 1
            gh = _matTvec(G, _rot(h1, c1, s1, h2))
            for i5 in range(n5):
                c5 = ca5 if i5 == 0 else cb5
                s5 = sa5 if i5 == 0 else sb5
                # R6ᵀ R5ᵀ h2 = Gᵀ R1 h2  → θ6 by SP1 on −θ6
                cm, sm, nrm = _sp1cs(h6, _rot(h5, c5, -s5, h2), gh)
                c6 = cm
                s6 = -sm
                if nrm < 1e-9:  # h2 ∥ h6 after θ5: wrist singularity, keep θ6 = 0
                    sing = 1
                    c6 = 1.0
                    s6 = 0.0
                t5 = _atan2(s5, c5)
                t6 = _atan2(s6, c6)
                # exp1⁻¹ g exp6⁻¹ exp5⁻¹ applied to p4 equals exp2 exp3 p4
                y = _expcs(h5, p5, c5, -s5, p4)
                y = _expcs(h6, p6, c6, -s6, y)
                y = _apply(G, y)
                y = _expcs(h1, p1, c1, -s1, y)
                dy = _perp(h2, _sub(y, p2))
                n3, ca3, sa3, cb3, sb3 = _sp3cs(h3, xp, qp, np.sqrt(_dot(dy, dy)), tol)
                if n3 == 3:
                    n3 = 1
                    sing = 1
                # (R5 R6)ᵀ e, then G, then R1ᵀ: shared by both elbows
                v1 = _rot(h6, c6, -s6, _rot(h5, c5, -s5, e))
                v1 = _rot(h1, c1, -s1, _matvec(G, v1))
                for i3 in range(n3):
                    c3 = ca3 if i3 == 0 else cb3
                    s3 = sa3 if i3 == 0 else sb3
                    z = _expcs(h3, p3, c3, s3, p4)
                    c2, s2, _ = _sp1cs(h2, _sub(z, p2), _sub(y, p2))
                    # θ4 from R4 = (R1R2R3)ᵀ G R6ᵀ R5ᵀ applied to e ⟂ h4
                    v = _rot(h3, c3, -s3, _rot(h2, c2, -s2, v1))
                    c4, s4, _ = _sp1cs(h4, e, v)
                    if k < out.shape[0]:
                        out[k, 0] = t1
                        out[k, 1] = _atan2(s2, c2)
                        out[k, 2] = _atan2(s3, c3)
                        out[k, 3] = _atan2(s4, c4)
                        out[k, 4] = t5
                        out[k, 5] = t6
                        out[k, 6] = i1 + 2 * i3 + 4 * i5
                        out[k, 7] = _arm_bits(h1, p1, h2, p2, _expcs(h2, p2, c2, s2, p3),
                                              _expcs(h2, p2, c2, s2, z))  # fmt: skip
                        k += 1
        return k, sing
    return 0, 0


@njit(**_opts)
def _target_g(T, Minv, rev, G):
    """G = T M⁻¹ (rev 0), or T⁻¹ M⁻¹ for a reversed chain (rev 1), into G (4, 4)."""
    if rev == 1:
        # T⁻¹ for a rigid T: (Rᵀ, −Rᵀ p)
        for i in range(3):
            pi = -(T[0, i] * T[0, 3] + T[1, i] * T[1, 3] + T[2, i] * T[2, 3])
            for j in range(4):
                G[i, j] = (T[0, i] * Minv[0, j] + T[1, i] * Minv[1, j] + T[2, i] * Minv[2, j]
                           + pi * Minv[3, j])  # fmt: skip
    else:
        for i in range(3):
            for j in range(4):
                G[i, j] = (T[i, 0] * Minv[0, j] + T[i, 1] * Minv[1, j] + T[i, 2] * Minv[2, j]
                           + T[i, 3] * Minv[3, j])  # fmt: skip
    G[3, 0] = 0.0
    G[3, 1] = 0.0
    G[3, 2] = 0.0
    G[3, 3] = 1.0


@njit(**_opts)
def cf_raw(kind, H, P, X, Minv, T, rep4, tol, sols, branch, singular):  # noqa: PLR0913
    """Raw joint values θ (up to 8 x 6) of a 6R closed form; returns how many.

    Args:
        kind: ``KIND_*`` code.
        H: (6, 3) unit axes at zero joint values, world frame.
        P: (6, 3) a point on each axis.
        X: (6,) the special point: wrist centre (kinds 1, 2) or the axes-5/6 intersection
            (kind 3). For kind 2, ``X[3:6]`` is the axes-1/2 intersection.
        Minv: (4, 4) inverse home pose.
        T: (4, 4) target.
        rep4: θ4 [rad] of the representative of a wrist-singular family.
        tol: tolerance of the trigonometric solver.
        sols: (8, 6) output θ [rad].
        branch: (8,) output branch codes (bit 0 shoulder, bit 1 elbow, bit 2 wrist).
        singular: (1,) set to 1 on a singular family.
    """
    G = np.empty((4, 4))
    _target_g(T, Minv, 0, G)
    out = np.empty((8, 8))
    n, sing = _cf6(kind, H, P, X, G, rep4, tol, out)
    for s in range(n):
        for i in range(6):
            sols[s, i] = out[s, i]
        branch[s] = int(out[s, 6])
    singular[0] = sing
    return n


# ------------------------------------------------------------------ shared numeric pieces


@njit(**_opts)
def _rot_error(Rt, T, w):
    """Write log(Rt Rᵀ) (rotation vector, world axes) into w (3,); return its angle."""
    # Re = Rt @ R.T
    r00 = Rt[0, 0] * T[0, 0] + Rt[0, 1] * T[0, 1] + Rt[0, 2] * T[0, 2]
    r01 = Rt[0, 0] * T[1, 0] + Rt[0, 1] * T[1, 1] + Rt[0, 2] * T[1, 2]
    r02 = Rt[0, 0] * T[2, 0] + Rt[0, 1] * T[2, 1] + Rt[0, 2] * T[2, 2]
    r10 = Rt[1, 0] * T[0, 0] + Rt[1, 1] * T[0, 1] + Rt[1, 2] * T[0, 2]
    r11 = Rt[1, 0] * T[1, 0] + Rt[1, 1] * T[1, 1] + Rt[1, 2] * T[1, 2]
    r12 = Rt[1, 0] * T[2, 0] + Rt[1, 1] * T[2, 1] + Rt[1, 2] * T[2, 2]
    r20 = Rt[2, 0] * T[0, 0] + Rt[2, 1] * T[0, 1] + Rt[2, 2] * T[0, 2]
    r21 = Rt[2, 0] * T[1, 0] + Rt[2, 1] * T[1, 1] + Rt[2, 2] * T[1, 2]
    r22 = Rt[2, 0] * T[2, 0] + Rt[2, 1] * T[2, 1] + Rt[2, 2] * T[2, 2]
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


@njit(**_opts)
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


@njit(**_opts)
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


@njit(**_opts)
def _wrap(x):
    """Wrap x into [−π, π)."""
    return x - TWO_PI * np.floor((x + np.pi) / TWO_PI)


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
_LM_SIG = void(
    _LB, _LB, _LB, _LB, _LT, _LQ, _LB, float64, float64, int64, int64, int64, int64,
    float64, float64, float64[::1], float64[::1],
)  # fmt: skip
_LM_BATCH_SIG = void(
    _LB, _LB, _LB, _LB, _LTT, _LQQ, _LI, _LB, float64, float64, int64, int64, int64, int64,
    float64, float64, float64[:, ::1], float64[:, ::1],
)  # fmt: skip


@njit(_LM_SIG, **_opts)
def lm_solve(  # noqa: PLR0913, PLR0912, PLR0915
    model, lo, hi, wrapmask, Tt, q0, mask, tol_pos, tol_rot, max_iter, attempts_from,
    attempts_to, seed, nullspace, max_step, q_out, info,
):  # fmt: skip
    """Damped least squares with adaptive damping, limits and random restarts.

    Attempt 0 starts from q0 (moved strictly inside the limits); attempt k > 0 from a
    random q inside the limits drawn from a generator seeded by (seed, k), so that results
    do not depend on threads or call order. Writes the converged q, or the best q found,
    into ``q_out`` (dof,) and ``[success, |e_pos|, |e_rot|, iterations, attempts, reason]``
    into ``info`` (6,).

    Args:
        model: packed chain.
        lo: (dof,) strict lower bounds (already inside the limits).
        hi: (dof,) strict upper bounds.
        wrapmask: (dof,) 1.0 for continuous joints (wrapped to [−π, π)).
        Tt: (4, 4) target.
        q0: (dof,) start and null-space goal.
        mask: (6,) error row weights.
        tol_pos: position tolerance [m].
        tol_rot: rotation tolerance [rad].
        max_iter: iterations per attempt.
        attempts_from: first attempt index to run.
        attempts_to: one past the last attempt index.
        seed: seed of the restarts.
        nullspace: gain of the null-space motion toward q0 (0 disables).
        max_step: bound on max |Δq_i| per iteration [rad | m].
        q_out: (dof,) output q.
        info: (6,) output info.
    """
    n = q0.shape[0]
    T = np.empty((4, 4))
    J = np.empty((6, n))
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
    JJ = np.empty((6, 6))
    y = np.empty(6)
    z = np.empty(n)
    free = np.empty(n)
    total = 0
    use_ns = nullspace > 0.0 and n > 6
    for ai in range(attempts_from, attempts_to):
        state = np.uint64(seed) * np.uint64(0x100000001B3) + np.uint64(ai) * np.uint64(0x9E3779B1)
        if ai == 0:
            for i in range(n):
                q[i] = min(max(q0[i], lo[i]), hi[i])
        else:
            for i in range(n):
                state, u = _rand(state)
                a = lo[i] if np.isfinite(lo[i]) else -np.pi
                b = hi[i] if np.isfinite(hi[i]) else np.pi
                q[i] = a + (b - a) * u
        jac_into(model, q, T, J)
        ep, er, E = _pose_error(Tt, T, mask, e)
        lam = 1e-2
        it = 0
        while True:
            if E < best_E:
                best_E = E
                best_ep = ep
                best_er = er
                for i in range(n):
                    best_q[i] = q[i]
            if ep <= tol_pos and er <= tol_rot:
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
            # normal equations with the masked error (J rows scaled by the mask); joints
            # pressed against a limit by the step leave the system (active set), then
            # the step is solved again for the others
            for i in range(n):
                free[i] = 1.0
            mu = lam * E + 1e-12
            solved = True
            for _pass in range(3):
                for i in range(n):
                    s = 0.0
                    for r in range(6):
                        s += J[r, i] * mask[r] * e[r]
                    g[i] = s * free[i]
                    for j in range(i + 1):
                        s = 0.0
                        if free[i] != 0.0 and free[j] != 0.0:
                            for r in range(6):
                                s += J[r, i] * J[r, j] * mask[r] * mask[r]
                        A[i, j] = s
                    A[i, i] += mu if free[i] != 0.0 else 1.0
                for i in range(n):
                    dq[i] = g[i]
                if not _chol_solve(A, dq, n):
                    solved = False
                    break
                changed = False
                for i in range(n):
                    if free[i] != 0.0 and (
                        (q[i] <= lo[i] + 1e-12 and dq[i] < 0.0)
                        or (q[i] >= hi[i] - 1e-12 and dq[i] > 0.0)
                    ):
                        free[i] = 0.0
                        changed = True
                if not changed:
                    break
            if not solved:
                lam *= 10.0
                it += 1
                total += 1
                continue
            if use_ns and ai == 0 and E > 1e-8:
                # dq += (I − J⁺J) k (q0 − q), with J⁺ = Jᵀ (J Jᵀ + εI)⁻¹; only while far
                # from the target, so that the last iterations are pure Gauss–Newton
                for i in range(n):
                    z[i] = nullspace * (q0[i] - q[i]) * free[i]
                for r in range(6):
                    s = 0.0
                    for i in range(n):
                        s += J[r, i] * z[i]
                    y[r] = s
                    for c in range(r + 1):
                        s = 0.0
                        for i in range(n):
                            s += J[r, i] * J[c, i]
                        JJ[r, c] = s
                    JJ[r, r] += 1e-9
                if _chol_solve(JJ, y, 6):
                    for i in range(n):
                        s = z[i]
                        for r in range(6):
                            s -= J[r, i] * y[r]
                        dq[i] += s
            big = 0.0
            for i in range(n):
                big = max(big, abs(dq[i]))
            sc = 1.0 if big <= max_step else max_step / big
            for i in range(n):
                v = q[i] + sc * dq[i]
                if wrapmask[i] != 0.0:
                    v = _wrap(v)
                qn[i] = min(max(v, lo[i]), hi[i])
            fk_into(model, qn, T)
            epn, ern, En = _pose_error(Tt, T, mask, en)
            it += 1
            total += 1
            if En < E:
                for i in range(n):
                    q[i] = qn[i]
                lam = max(lam * 0.3, 1e-9)
                jac_into(model, q, T, J)
                ep, er, E = _pose_error(Tt, T, mask, e)
            else:
                lam *= 8.0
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


@njit(parallel=True, **_opts)
def lm_batch(  # noqa: PLR0913
    model, lo, hi, wrapmask, Tts, Q0, todo, mask, tol_pos, tol_rot, max_iter, attempts_from,
    attempts_to, seed, nullspace, max_step, Q_out, infos,
):  # fmt: skip
    """:func:`lm_solve` for the targets ``Tts[todo[k]]`` (prange), seeded by (seed, index).

    Compiled on first use (:func:`ready`).
    """
    for k in prange(todo.shape[0]):
        i = todo[k]
        lm_solve(
            model, lo, hi, wrapmask, Tts[i], Q0[i], mask, tol_pos, tol_rot, max_iter,
            attempts_from, attempts_to, seed + 7919 * i, nullspace, max_step, Q_out[i],
            infos[i],
        )  # fmt: skip


# ------------------------------------------------------------------ closed form, complete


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


# ------------------------------------------------------------------ closed form, packed
#
# A closed-form solver is one float64 array (built by armature.ik._closed), so that a call
# from Python passes few arguments (numba's dispatch costs ~0.2 µs per argument):
#
#   [0] kind  [1] rev  [2] dof  [3] offset of the packed chain
#   [CF_H:+18] H (6, 3)   [CF_P:+18] P (6, 3)   [CF_X:+6] X   [CF_MINV:+16] Minv (4, 4)
#   [CF_QMAP:+6] qmap   [CF_MULT:+6] mult   [CF_OFF:+6] off
#   [CF_LO:+dof] lower limits, then upper limits, then qtemplate, then the packed chain

CF_H = 8
CF_P = 26
CF_X = 44
CF_MINV = 50
CF_QMAP = 66
CF_MULT = 72
CF_OFF = 78
CF_LO = 84
# status codes returned instead of a count
CF_BAD_T = -1  # target not (4, 4)
CF_NONFINITE_T = -2
CF_BAD_Q0 = -3  # q0 not (dof,)
CF_NONFINITE_Q0 = -4
# columns of a nearest-solution row after q (dof): ep, er, code, found, raw, singular
NEAREST_EXTRA = 6

_B = types.Array(float64, 1, "C", readonly=True)
_T = types.Array(float64, 2, "A", readonly=True)
_TT = types.Array(float64, 3, "A", readonly=True)
_V = types.Array(float64, 1, "A", readonly=True)
_VV = types.Array(float64, 2, "A", readonly=True)


@njit(**_opts)
def _check_inputs(blob, Tt, q0):
    """0, or a CF_* status code for a bad target / q0."""
    if Tt.shape[0] != 4 or Tt.shape[1] != 4:
        return CF_BAD_T
    for i in range(4):
        for j in range(4):
            if not np.isfinite(Tt[i, j]):
                return CF_NONFINITE_T
    if q0.shape[0] != int(blob[2]):
        return CF_BAD_Q0
    for i in range(q0.shape[0]):
        if not np.isfinite(q0[i]):
            return CF_NONFINITE_Q0
    return 0


@njit(**_opts)
def _pose_err(Tt, T):
    """(|p_t − p|, angle of R_t Rᵀ) without a rotation-vector log (no arctan2 when small)."""
    dx = Tt[0, 3] - T[0, 3]
    dy = Tt[1, 3] - T[1, 3]
    dz = Tt[2, 3] - T[2, 3]
    tr = 0.0
    for i in range(3):
        for j in range(3):
            tr += Tt[i, j] * T[i, j]
    # skew part of Re = Rt Rᵀ: Re[i, j] = Rt[i, :] · R[j, :]
    r21 = Tt[2, 0] * T[1, 0] + Tt[2, 1] * T[1, 1] + Tt[2, 2] * T[1, 2]
    r12 = Tt[1, 0] * T[2, 0] + Tt[1, 1] * T[2, 1] + Tt[1, 2] * T[2, 2]
    r02 = Tt[0, 0] * T[2, 0] + Tt[0, 1] * T[2, 1] + Tt[0, 2] * T[2, 2]
    r20 = Tt[2, 0] * T[0, 0] + Tt[2, 1] * T[0, 1] + Tt[2, 2] * T[0, 2]
    r10 = Tt[1, 0] * T[0, 0] + Tt[1, 1] * T[0, 1] + Tt[1, 2] * T[0, 2]
    r01 = Tt[0, 0] * T[1, 0] + Tt[0, 1] * T[1, 1] + Tt[0, 2] * T[1, 2]
    vx = r21 - r12
    vy = r02 - r20
    vz = r10 - r01
    s2 = np.sqrt(vx * vx + vy * vy + vz * vz)  # 2 sin θ
    c = 0.5 * (tr - 1.0)
    if c > 0.0 and s2 < 1e-4:  # θ = asin(s2 / 2) to ~1e-20
        er = 0.5 * s2 * (1.0 + s2 * s2 * (1.0 / 24.0))
    else:
        er = np.arctan2(0.5 * s2, c)
    return np.sqrt(dx * dx + dy * dy + dz * dz), er


@njit(**_opts)
def _verify(model, q, Tt, T, tol):
    """FK check of q (polished by Gauss–Newton when not exact); returns (ok, ep, er).

    ``T`` (4, 4) is scratch.
    """
    fk_into(model, q, T)
    ep, er = _pose_err(Tt, T)
    if ep > 1e-13 or er > 1e-13:
        n = q.shape[0]
        _polish(model, q, Tt, T, n, 3)
        for i in range(n):
            q[i] = _wrap(q[i])
        fk_into(model, q, T)
        ep, er = _pose_err(Tt, T)
    return ep <= tol and er <= tol, ep, er


@njit(**_opts)
def _solve_raw(blob, Tt, rep4, raw, G):
    """Raw closed-form solutions of Tt into raw (8, 8) (see :func:`_cf6`); G is scratch."""
    H = blob[CF_H : CF_H + 18].reshape((6, 3))
    P = blob[CF_P : CF_P + 18].reshape((6, 3))
    X = blob[CF_X : CF_X + 6]
    Minv = blob[CF_MINV : CF_MINV + 16].reshape((4, 4))
    _target_g(Tt, Minv, int(blob[1]), G)
    return _cf6(int(blob[0]), H, P, X, G, rep4, 1e-9, raw)


@njit(**_opts)
def _q_of(blob, raw, s, q):
    """Raw solution s as q (dof,), joints wrapped to [−π, π); returns its configuration bits."""
    rev = int(blob[1])
    dof = int(blob[2])
    for i in range(dof):
        q[i] = blob[CF_LO + 2 * dof + i]
    for i in range(6):
        t = raw[s, 5 - i] if rev == 1 else raw[s, i]
        q[int(blob[CF_QMAP + i])] = _wrap((t - blob[CF_OFF + i]) / blob[CF_MULT + i])
    if rev == 1:  # reversed chains are labelled by branch
        return int(raw[s, 6])
    return int(raw[s, 7]) | (4 if _wrap(raw[s, 4]) >= 0.0 else 0)


@njit(**_opts)
def _nearest_equiv(v, lo, hi, ref):
    """The 2π-equivalent of v inside [lo, hi] nearest ref, or NaN when none is inside.

    Unbounded joints keep v.
    """
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return v
    best = np.nan
    for kk in range(-3, 4):
        x = v + TWO_PI * kk
        if x >= lo and x <= hi and not (abs(x - ref) >= abs(best - ref)):
            best = x
    return best


@njit(**_opts)
def _nearest_into(blob, Tt, q0, tol, out, raw, G, T, Q, dist):  # noqa: PLR0913
    """:func:`cf_nearest` with caller scratch: raw (8, 8), G, T (4, 4), Q (8, dof), dist (8,).

    Solves every branch, verifies only the nearest (then the next, on failure).
    """
    dof = int(blob[2])
    model = blob[int(blob[3]) :]
    lo = blob[CF_LO : CF_LO + dof]
    hi = blob[CF_LO + dof : CF_LO + 2 * dof]
    bad = _check_inputs(blob, Tt, q0)
    if bad != 0:
        out[dof + 3] = bad
        return
    n, sing = _solve_raw(blob, Tt, q0[int(blob[CF_QMAP + 3])], raw, G)
    for s in range(n):
        q = Q[s]
        raw[s, 6] = _q_of(blob, raw, s, q)
        d2 = 0.0
        for i in range(dof):
            v = _nearest_equiv(q[i], lo[i], hi[i], q0[i])
            q[i] = v
            d2 += (v - q0[i]) * (v - q0[i])
        dist[s] = d2 if np.isfinite(d2) else np.inf
    found = 0
    for _k in range(n):
        best = -1
        for s in range(n):
            if dist[s] < np.inf and (best < 0 or dist[s] < dist[best]):
                best = s
        if best < 0:
            break
        dist[best] = np.inf
        q = Q[best]
        ok, ep, er = _verify(model, q, Tt, T, tol)
        if ok:
            for i in range(dof):
                q[i] = _nearest_equiv(q[i], lo[i], hi[i], q0[i])
            ok = np.isfinite(q.sum())
        if ok:
            for i in range(dof):
                out[i] = q[i]
            out[dof] = ep
            out[dof + 1] = er
            out[dof + 2] = raw[best, 6]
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
    out[dof + 5] = sing


@njit(void(_B, _T, _V, float64, float64[::1]), **_opts)
def cf_nearest(blob, Tt, q0, tol, out):
    """The FK-verified closed-form solution nearest q0 (2π-equivalents included).

    ``out`` (dof + NEAREST_EXTRA,): q, then |e_pos|, |e_rot|, configuration bits, found
    (1/0, or a negative CF_* status for bad inputs), raw solution count, singular family.
    Without a solution q is q0 and the errors are inf.
    """
    dof = int(blob[2])
    W = np.empty(96 + 9 * dof)
    _nearest_into(blob, Tt, q0, tol, out, W[:64].reshape((8, 8)), W[64:80].reshape((4, 4)),
                  W[80:96].reshape((4, 4)), W[96 : 96 + 8 * dof].reshape((8, dof)),
                  W[96 + 8 * dof :])  # fmt: skip


CF_BATCH_SIG = void(_B, _TT, _VV, float64, float64[:, ::1])


@njit(parallel=True, **_opts)
def cf_batch(blob, Ts, Q0, tol, out):
    """:func:`cf_nearest` for every target Ts[i] from Q0[i] (prange); out (N, dof + 6).

    Targets go in chunks, each with its own scratch: no allocation per target.
    """
    N = Ts.shape[0]
    dof = int(blob[2])
    nch = min(N, 64)
    for c in prange(nch):
        W = np.empty(96 + 9 * dof)
        raw = W[:64].reshape((8, 8))
        G = W[64:80].reshape((4, 4))
        T = W[80:96].reshape((4, 4))
        Q = W[96 : 96 + 8 * dof].reshape((8, dof))
        dist = W[96 + 8 * dof :]
        for i in range(c * N // nch, (c + 1) * N // nch):
            _nearest_into(blob, Ts[i], Q0[i], tol, out[i], raw, G, T, Q, dist)


@njit(int64(_B, _T, _V, float64, int64, float64[::1]), **_opts)
def cf_solve(blob, Tt, q0, tol, equivalents, buf):  # noqa: PLR0912, PLR0915
    """Every closed-form solution of Tt, in limits, FK-verified, sorted by |q − q0|.

    ``equivalents`` 1 adds every 2π-equivalent inside the limits (joints whose range
    exceeds 2π); 0 keeps one value per joint. ``buf`` holds, for a capacity K =
    (len − 4) // (dof + 3): q (K·dof, row-major), configuration bits (K), |e_pos| (K),
    |e_rot| (K), then [raw solutions, singular family, rejected by FK, outside limits].
    Returns the number of solutions, or a negative CF_* status for bad inputs.
    """
    dof = int(blob[2])
    model = blob[int(blob[3]) :]
    lo = blob[CF_LO : CF_LO + dof]
    hi = blob[CF_LO + dof : CF_LO + 2 * dof]
    bad = _check_inputs(blob, Tt, q0)
    if bad != 0:
        return bad
    cap = (buf.shape[0] - 4) // (dof + 3)
    o_code = cap * dof
    o_ep = o_code + cap
    o_er = o_ep + cap
    o_info = buf.shape[0] - 4
    # one scratch block: raw (8, 8), G, T (4, 4), q, candidates (dof, 8), then the unsorted
    # results: q (cap, dof), code, ep, er, |q − q0|² (cap each)
    W = np.empty(96 + 9 * dof + cap * (dof + 4))
    raw = W[:64].reshape((8, 8))
    G = W[64:80].reshape((4, 4))
    T = W[80:96].reshape((4, 4))
    q = W[96 : 96 + dof]
    cand = W[96 + dof : 96 + 9 * dof].reshape((dof, 8))
    u0 = 96 + 9 * dof
    outq = W[u0 : u0 + cap * dof].reshape((cap, dof))
    u1 = u0 + cap * dof
    oc = W[u1 : u1 + cap]
    oep = W[u1 + cap : u1 + 2 * cap]
    oer = W[u1 + 2 * cap : u1 + 3 * cap]
    dist = W[u1 + 3 * cap : u1 + 4 * cap]
    ncand = np.empty(dof, dtype=np.int64)
    n, sing = _solve_raw(blob, Tt, q0[int(blob[CF_QMAP + 3])], raw, G)
    n_fk = 0
    n_lim = 0
    count = 0
    for s in range(n):
        code = _q_of(blob, raw, s, q)
        inside = True
        for i in range(dof):
            if np.isnan(_nearest_equiv(q[i], lo[i], hi[i], q[i])):
                inside = False
        if not inside:
            n_lim += 1
            continue
        ok, ep, er = _verify(model, q, Tt, T, tol)
        if not ok:
            n_fk += 1
            continue
        total = 1
        for i in range(dof):
            m = 0
            if not (np.isfinite(lo[i]) and np.isfinite(hi[i])):
                cand[i, 0] = q[i]
                m = 1
            else:
                for kk in range(-3, 4):
                    v = q[i] + TWO_PI * kk
                    if v >= lo[i] and v <= hi[i] and m < 8 and (equivalents == 1 or m == 0):
                        cand[i, m] = v
                        m += 1
            ncand[i] = m
            total *= m
        if total == 0:  # polishing moved it across a limit
            n_lim += 1
            continue
        for c in range(total):
            if count >= cap:
                break
            r = c
            d2 = 0.0
            for i in range(dof):
                v = cand[i, r % ncand[i]]
                r //= ncand[i]
                outq[count, i] = v
                d2 += (v - q0[i]) * (v - q0[i])
            dist[count] = d2
            oc[count] = code
            oep[count] = ep
            oer[count] = er
            count += 1
    if count <= 16:  # stable insertion sort
        order = np.empty(count, dtype=np.int64)
        for k in range(count):
            j = k
            while j > 0 and dist[order[j - 1]] > dist[k]:
                order[j] = order[j - 1]
                j -= 1
            order[j] = k
    else:
        order = np.argsort(dist[:count], kind="mergesort")
    for k in range(count):
        j = order[k]
        for i in range(dof):
            buf[k * dof + i] = outq[j, i]
        buf[o_code + k] = oc[j]
        buf[o_ep + k] = oep[j]
        buf[o_er + k] = oer[j]
    buf[o_info] = n
    buf[o_info + 1] = sing
    buf[o_info + 2] = n_fk
    buf[o_info + 3] = n_lim
    return count
