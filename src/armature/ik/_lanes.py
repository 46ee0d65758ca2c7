"""Closed-form 6R solutions with one SIMD lane per branch.

A 6R closed form has at most 8 branches (shoulder x elbow x wrist). Here every branch is a
lane: the same straight-line arithmetic for all, the branch's root signs taken from the
lane index, and validity flags in place of early exits. Eight lanes per target, in blocks
of :data:`LANES`, make one loop that the compiler turns into SIMD code, whether the block
holds one target (``ik_all``) or eight (a batch). The arithmetic is that of the
subproblems (Paden–Kahan 1–3, IK-Geo 4) on the product-of-exponentials geometry of
:mod:`armature.ik._layout`; angles travel as (cos, sin) pairs, and each costs one
arctan2 when it is written out.

Lane ``l`` of a target (0..7) takes the branches in nested order:
kind 1 (i1, i3, j), kind 2 (i3, i1, j), kind 3 (i1, i5, i3), outer bit first: bit 0 of
a branch is the first root (+) of its subproblem.

Kinds: 1, axes 4, 5, 6 intersect at the wrist centre X and axes 2 ∥ 3 (PUMA, ABB IRB,
KUKA KR): θ1 by subproblem 4 on the wrist centre, θ3 by 3, θ2 by 1, then the wrist.
2, a spherical wrist and axes 1, 2 intersecting at X[3:6]: θ3 by 3, θ1 by 4, θ2 by 1.
3, axes 2 ∥ 3 ∥ 4 and 5, 6 intersecting at X (UR): θ1 by 4, θ5 by 4, θ6 by 1, θ3 by 3,
θ2 by 1, θ4 by 1.
"""

from __future__ import annotations

import numpy as np
from numba import float64, int64, njit, types

from armature.ik._layout import (
    CF_H,
    CF_LO,
    CF_MINV,
    CF_MULT,
    CF_OFF,
    CF_P,
    CF_QMAP,
    CF_X,
    KIND_SW_INTERSECT,
    KIND_SW_PARALLEL,
    KIND_THREE_PARALLEL,
)
from armature.kinematics._kernels import _sincos
from armature.kinematics._kernels._sig import Extern, extern_by, helper, lazy, ready

# A lane loop becomes SIMD code only when nothing in its body is left as a call. So no
# helper here is cached (a helper loaded from numba's cache is object code, which LLVM
# cannot inline), and every helper is inlined by LLVM whatever its size (``helper``:
# forceinline, see armature.kinematics._kernels._sig), compiled once, not copied and
# retyped at each call site as numba's own inlining did (most of the ~80 s the three
# families took). The few that take arrays (_inl_arr) are inlined by numba: a call with an
# array argument would add reference counting inside the lane loop.
_il = helper
_inl = helper
_inl_arr = njit(inline="always")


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


@helper
def _atan2(y, x):
    """arctan2(y, x) for finite y, x to ~1 ulp (fdlibm's atan on the octant), branch-free.

    A libm call per angle stops the compiler from overlapping independent angles, and the
    octant tests of a branchy version mispredict on random angles (~25 ns a call); the
    closed forms need ~50 angles per target. Here every test is a select and the octant
    reduction t -> (αt + β)/(γt + δ) with t = num/den is one division. (0, 0) gives 0,
    (0, x < 0) gives π.
    """
    ax = abs(x)
    ay = abs(y)
    swap = ay > ax
    num = ax if swap else ay
    den = ay if swap else ax  # 0 <= num <= den
    r1 = (num >= 0.4375 * den) & (den > 0.0)
    r2 = r1 & (num >= 0.6875 * den)
    al = 1.0 if r2 else (2.0 if r1 else 1.0)
    be = -1.0 if r1 else 0.0
    ga = 1.0 if r1 else 0.0
    de = 1.0 if r2 else (2.0 if r1 else 1.0)
    d = ga * num + de * den
    d = 1.0 if d == 0.0 else d
    u = (al * num + be * den) / d
    hi = _ATANHI1 if r2 else (_ATANHI0 if r1 else 0.0)
    lo = _ATANLO1 if r2 else (_ATANLO0 if r1 else 0.0)
    z = u * u
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    a = hi - ((u * (s1 + s2) - lo) - u)
    a = (_PIO2_HI - (a - _PIO2_LO)) if swap else a
    a = (_PI - (a - _PI_LO)) if x < 0.0 else a
    return -a if y < 0.0 else a


@_il
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@_il
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@_il
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@_il
def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@_il
def _scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@_il
def _perp(k, a):
    """Component of a perpendicular to the unit vector k."""
    d = _dot(k, a)
    return (a[0] - d * k[0], a[1] - d * k[1], a[2] - d * k[2])


@_il
def _rot(k, c, s, v):
    """Rodrigues: rotate v about unit k by the angle with cosine c, sine s."""
    kv = _cross(k, v)
    d = _dot(k, v) * (1.0 - c)
    return (
        v[0] * c + kv[0] * s + k[0] * d,
        v[1] * c + kv[1] * s + k[1] * d,
        v[2] * c + kv[2] * s + k[2] * d,
    )


_opts = {"cache": True, "nogil": True, "error_model": "numpy"}

LANES = 64  # lanes per block: 8 targets
TWO_PI = 2.0 * np.pi
_INV_TWO_PI = 1.0 / TWO_PI
# rows of a block (see solve_block): per lane, G = T M⁻¹ (rows 0..2 of the 4x4, row-major),
# cos/sin of q0's θ1 and of q0's free wrist angle (θ4, or θ6 for the UR family), then
# θ1..θ6, branch code, configuration bits, valid, singular, near; then q (dof rows),
# |q − q0|² and q0 (dof rows)
R_REP = 12
R_TH = 16
R_CODE = 22
R_LAB = 23
R_OK = 24
R_SING = 25
R_NEAR = 26
R_ILL = 27
MAX_DOF = 7  # closed forms: 6R, or 7R with a joint locked
R_Q = 28
# A subproblem that misses its equation by more than this (relative: |x| > 1 + _PROOF in
# :func:`_tcs`) is a proof that its branch has no solution. Rounding moves x by ~1e-16,
# a tangent root upstream by ~1e-8 (√ε): a miss of 1e-6 is neither. A lane that fails
# only by less is "near": the pose may be reachable, and ik falls back to the numeric
# solver there.
_PROOF = 1e-6
R_DIST = R_Q + MAX_DOF
R_Q0 = R_DIST + 1
ROWS = R_Q0 + MAX_DOF


@_il
def _tcs(a, b, c, tol, sg):
    """Root ``sg`` (+1 first, −1 second) of a·cos θ + b·sin θ = c as (cos, sin).

    Returns (cos, sin, solvable, single, degenerate, near, ill): ``single`` when both
    roots coincide (the second lane is then a duplicate), ``degenerate`` for a = b = 0
    (every θ when c = 0, represented by θ = 0), ``near`` when the equation misses by at
    most :data:`_PROOF` (no proof of unsolvability), ``ill`` when √(a² + b²) ≤ _PROOF:
    near a family, where rounding (or a model's axes off by ~1e-9) decides θ, so the
    root says nothing about which angles the target allows. With r = √(a² + b²),
    (a, b) = r (cos φ, sin φ) and x = c / r, the roots are φ ± arccos x: their cosines and
    sines follow from cos φ, sin φ, x and √(1 − x²). |x| up to 1 + tol counts as tangent.
    """
    r = np.sqrt(a * a + b * b)
    deg = r <= tol
    rr = 1.0 if deg else r
    cp = 1.0 if deg else a / rr
    sp = 0.0 if deg else b / rr
    x = c / rr
    ok = (abs(c) <= tol) if deg else (abs(x) <= 1.0 + tol)
    near = (abs(c) <= _PROOF) if deg else (abs(x) <= 1.0 + _PROOF)
    xc = min(1.0, max(-1.0, x))
    sd = np.sqrt((1.0 - xc) * (1.0 + xc))
    cc = cp * xc - sg * sp * sd
    ss = sp * xc + sg * cp * sd
    cc = 1.0 if deg else cc
    ss = 0.0 if deg else ss
    return cc, ss, ok, deg | (sd < 1e-12), deg, near, r <= _PROOF


@_il
def _sp1(k, p, q):
    """Subproblem 1 as (cos θ, sin θ, |p⊥|·|q⊥|); (1, 0, 0) when either is on the axis."""
    pp = _perp(k, p)
    qp = _perp(k, q)
    x = _dot(pp, qp)
    y = _dot(k, _cross(pp, qp))
    r = np.sqrt(x * x + y * y)
    z = r == 0.0
    rr = 1.0 if z else r
    return (1.0 if z else x / rr), (0.0 if z else y / rr), r


@_inl
def _sp4(h, k, p, d, tol, sg):
    """Subproblem 4 (hᵀ R(k, θ) p = d), root sg, as :func:`_tcs`."""
    a = _dot(h, _perp(k, p))
    b = _dot(h, _cross(k, p))
    return _tcs(a, b, d - _dot(k, p) * _dot(k, h), tol, sg)


@_inl
def _sp3(k, p, q, dist, tol, sg):
    """Subproblem 3 (|R(k, θ) p − q| = dist, k through the origin), root sg."""
    a = _dot(q, _perp(k, p))
    b = _dot(q, _cross(k, p))
    c = 0.5 * (_dot(p, p) + _dot(q, q) - dist * dist) - _dot(k, p) * _dot(k, q)
    return _tcs(a, b, c, tol, sg)


@_il
def _exp(h, p, c, s, x):
    """exp(ξ θ) x for the revolute axis h through p, θ given by (cos, sin)."""
    return _add(p, _rot(h, c, s, _sub(x, p)))


@_il
def _gapply(g, v):
    """G v for the point v, G given as its 12 top entries (row-major)."""
    return (
        g[0] * v[0] + g[1] * v[1] + g[2] * v[2] + g[3],
        g[4] * v[0] + g[5] * v[1] + g[6] * v[2] + g[7],
        g[8] * v[0] + g[9] * v[1] + g[10] * v[2] + g[11],
    )


@_il
def _grot(g, v):
    """R_G v (the rotation part only)."""
    return (
        g[0] * v[0] + g[1] * v[1] + g[2] * v[2],
        g[4] * v[0] + g[5] * v[1] + g[6] * v[2],
        g[8] * v[0] + g[9] * v[1] + g[10] * v[2],
    )


@_il
def _grotT(g, v):
    """R_Gᵀ v."""
    return (
        g[0] * v[0] + g[4] * v[1] + g[8] * v[2],
        g[1] * v[0] + g[5] * v[1] + g[9] * v[2],
        g[2] * v[0] + g[6] * v[1] + g[10] * v[2],
    )


@_inl
def _arm_bit(h1, p1, h2, p2, w):
    """Configuration bit 0 (arm): right, or front.

    Right: the shoulder offset along axis 2, the arm to the right of the reach; front:
    the wrist on the side of the shoulder offset. ``w`` is the wrist point (wrist
    centre, or the point on axis 4 for the UR family) moved by joints 2 and 3 only, in
    the frame before joint 1 moves: rotating everything back about axis 1 leaves the
    sign tests unchanged.
    """
    d = _sub(w, p1)
    o = _scale(_dot(d, h2), h2)
    f = _perp(h2, _perp(h1, d))
    s = _perp(h2, _perp(h1, _sub(p2, p1)))
    b0 = (_dot(_cross(o, f), h1) > 0.0) if _dot(o, o) > 1e-12 else (_dot(f, s) >= 0.0)
    return 1.0 if b0 else 0.0


@_inl
def _elbow_bit(h1, h2, p2, p3, w):
    """Configuration bit 1 (as 0 or 2): elbow above the shoulder–wrist line (along axis 1)."""
    a = _perp(h2, _sub(p3, p2))
    b = _perp(h2, _sub(w, p2))
    bb = _dot(b, b)
    bs = bb if bb > 0.0 else 1.0
    oe = _sub(a, _scale(_dot(a, b) / bs, b))
    return 2.0 if (bb > 0.0) & (_dot(oe, h1) > 0.0) else 0.0


@_il
def _kept(solvable, single, bit):
    """A root's lane is valid: solvable, and for the second root (bit 1) not a duplicate."""
    return solvable & ((bit == 0) | (not single))


@_inl
def _labels(h1, p1, h2, p2, p3, c2, s2, x):
    """Configuration bits 0, 1 with joint 2 at (c2, s2) moving p3 and the wrist point x."""
    pw = _exp(h2, p2, c2, s2, x)
    return _arm_bit(h1, p1, h2, p2, pw) + _elbow_bit(h1, h2, p2, _exp(h2, p2, c2, s2, p3), pw)


@_inl
def _wrist(h, g, c1, s1, c2, s2, c3, s3, cr, sr, sg, tol):  # noqa: PLR0913
    """Axes 4, 5, 6 (rotation only), R4 R5 R6 = (R1 R2 R3)ᵀ G, for root sg.

    Joints 1..3 come as (cos, sin). θ5 follows from subproblem 4 on φ = −θ4:
    h5ᵀ R(h4, φ) v = h5·h6 with v the target direction of h6; then θ5 and θ6 by 1.

    Returns (θ4, θ5, θ6, solvable, single, degenerate, near, ill); a degenerate (singular)
    wrist keeps θ4 = q0's, given as its (cos, sin) = (cr, sr).
    """
    h1, h2, h3, h4, h5, h6, u = h
    v = _grot(g, h6)
    w = _grot(g, u)
    v = _rot(h3, c3, -s3, _rot(h2, c2, -s2, _rot(h1, c1, -s1, v)))
    w = _rot(h3, c3, -s3, _rot(h2, c2, -s2, _rot(h1, c1, -s1, w)))
    ca, sa, ok, one, deg, near, ill = _sp4(h5, h4, v, _dot(h5, h6), tol, sg)
    ca = cr if deg else ca
    sa = -sr if deg else sa
    r = _rot(h4, ca, sa, v)
    c5, s5, _ = _sp1(h5, h6, r)
    wt = _rot(h5, c5, -s5, _rot(h4, ca, sa, w))
    c6, s6, _ = _sp1(h6, u, wt)
    return _atan2(-sa, ca), _atan2(s5, c5), _atan2(s6, c6), ok, one, deg, near, ill


@_inl
def _sw_finish(h, g, cr, sr, tol, cphi, sphi, c2, s2, c3, s3, lab, code, first, second, j):  # noqa: PLR0913
    """A spherical-wrist lane's outputs, joints 1..3 known: the wrist (root j) and flags.

    Validity, singularity and nearness follow the subproblems in the order they were
    solved: ``first``, ``second``, each (solvable, single, degenerate, root bit, near,
    ill).
    """
    sg = 1.0 - 2.0 * j
    t4, t5, t6, ok4, one4, deg4, near4, ill4 = _wrist(h, g, cphi, -sphi, c2, s2, c3, s3, cr,
                                                      sr, sg, tol)  # fmt: skip
    va = _kept(first[0], first[1], first[3])
    vb = va & _kept(second[0], second[1], second[3])
    ok = vb & _kept(ok4, one4, j)
    sing = first[2] | (va & second[2]) | (vb & deg4)
    na = _kept(first[4], first[1], first[3])
    nb = na & _kept(second[4], second[1], second[3])
    near = nb & _kept(near4, one4, j)
    ill = first[5] | second[5] | ill4
    return (_atan2(-sphi, cphi), _atan2(s2, c2), _atan2(s3, c3), t4, t5, t6, code + 4 * j, lab,
            ok, sing, near, ill)  # fmt: skip


@_inl
def _lane_sw_parallel(h, p, x, g, c1r, s1r, cr, sr, ln, tol):  # noqa: PLR0913
    """Kind 1 (axes 4, 5, 6 intersect, 2 ∥ 3): lane ln = 4 i1 + 2 i3 + j.

    A wrist centre on axis 1 (shoulder singularity) keeps θ1 = q0's, (c1r, s1r).
    """
    x = (x[0], x[1], x[2])
    h1, h2, h3 = h[0], h[1], h[2]
    p1, p2, p3 = p[0], p[1], p[2]
    i1 = (ln >> 2) & 1
    i3 = (ln >> 1) & 1
    j = ln & 1
    w = _gapply(g, x)
    cphi, sphi, ok1, one1, deg1, near1, ill1 = _sp4(h2, h1, _sub(w, p1), _dot(h2, _sub(x, p1)), tol,
                                              1.0 - 2.0 * i1)  # fmt: skip
    cphi = c1r if deg1 else cphi  # φ = −θ1
    sphi = -s1r if deg1 else sphi
    y = _exp(h1, p1, cphi, sphi, w)
    dy = _perp(h3, _sub(y, p2))
    xp = _perp(h3, _sub(x, p3))
    qp = _perp(h3, _sub(p2, p3))
    c3, s3, ok3, one3, deg3, near3, ill3 = _sp3(h3, xp, qp, np.sqrt(_dot(dy, dy)), tol,
                                          1.0 - 2.0 * i3)  # fmt: skip
    z = _exp(h3, p3, c3, s3, x)
    c2, s2, _ = _sp1(h2, _sub(z, p2), _sub(y, p2))
    lab = _labels(h1, p1, h2, p2, p3, c2, s2, z)
    return _sw_finish(h, g, cr, sr, tol, cphi, sphi, c2, s2, c3, s3, lab, i1 + 2 * i3,
                      (ok1, one1, deg1, i1, near1, ill1), (ok3, one3, deg3, i3, near3, ill3),
                      j)  # fmt: skip


@_inl
def _lane_sw_intersect(h, p, x, g, c1r, s1r, cr, sr, ln, tol):  # noqa: PLR0913
    """Kind 2 (axes 4, 5, 6 intersect, 1 and 2 intersect): lane ln = 4 i3 + 2 i1 + j.

    A degenerate θ1 subproblem keeps θ1 = q0's, (c1r, s1r).
    """
    h1, h2, h3 = h[0], h[1], h[2]
    p1, p2, p3 = p[0], p[1], p[2]
    i3 = (ln >> 2) & 1
    i1 = (ln >> 1) & 1
    j = ln & 1
    xw = (x[0], x[1], x[2])
    c = (x[3], x[4], x[5])
    w = _gapply(g, xw)
    dw = _sub(w, c)
    c3, s3, ok3, one3, deg3, near3, ill3 = _sp3(
        h3, _sub(xw, p3), _sub(c, p3), np.sqrt(_dot(dw, dw)), tol, 1.0 - 2.0 * i3
    )
    z3 = _exp(h3, p3, c3, s3, xw)
    z = _sub(z3, c)
    cphi, sphi, ok1, one1, deg1, near1, ill1 = _sp4(h2, h1, dw, _dot(h2, z), tol, 1.0 - 2.0 * i1)
    cphi = c1r if deg1 else cphi  # φ = −θ1
    sphi = -s1r if deg1 else sphi
    r = _rot(h1, cphi, sphi, dw)
    c2, s2, _ = _sp1(h2, z, r)
    lab = _labels(h1, p1, h2, p2, p3, c2, s2, z3)
    return _sw_finish(h, g, cr, sr, tol, cphi, sphi, c2, s2, c3, s3, lab, i1 + 2 * i3,
                      (ok3, one3, deg3, i3, near3, ill3), (ok1, one1, deg1, i1, near1, ill1),
                      j)  # fmt: skip


@_inl
def _flat_theta6(h, p, g, c1, s1, c5, s5, cr, sr):  # noqa: PLR0913
    """θ6 of a flat UR wrist (axis 6 ∥ axes 2, 3, 4): the member nearest q0's that the arm reaches.

    With axis 6 parallel to the arm's axes, θ6 is free up to the arm: it sets where the
    point p4 of axis 4 lies, on a circle about axis 6 (in the plane of the arm), and
    θ2, θ3, θ4 follow. The arm reaches p4 when its distance D from axis 2 lies in
    [|r1 − r2|, r1 + r2] (r1, r2 the two link lengths of subproblem 3). On the circle,
    D² = |C|² + ρ² + 2 R cos(θ6 − β), so the reachable θ6 form an arc about β; q0's
    θ6, (cr, sr), is moved to the nearest end of it when outside. All in (cos, sin):
    clamping |θ6 − β| ∈ [0, π] is clamping its cosine. A circle out of reach leaves the
    end nearest reach, where subproblem 3 then fails by the true margin.
    """
    h1, h2, h3, h4, h5, h6, e = h
    p1, p2, p3, p4, p5, p6 = p
    z = _exp(h5, p5, c5, -s5, p4)
    d = _sub(z, p6)
    hd = _dot(h6, d)
    # y(θ6) = Y0 + cos θ6 U − sin θ6 V: p4 after the wrist, mapped back through G and θ1
    Y0 = _exp(h1, p1, c1, -s1, _gapply(g, _add(p6, _scale(hd, h6))))
    U = _perp(h2, _rot(h1, c1, -s1, _grot(g, _perp(h6, d))))
    V = _perp(h2, _rot(h1, c1, -s1, _grot(g, _cross(h6, d))))
    C = _perp(h2, _sub(Y0, p2))
    A = _dot(C, U)
    B = -_dot(C, V)
    R = np.sqrt(A * A + B * B)
    rho2 = 0.5 * (_dot(U, U) + _dot(V, V))
    xp = _perp(h3, _sub(p4, p3))
    qp = _perp(h3, _sub(p2, p3))
    r1 = np.sqrt(_dot(xp, xp))
    r2 = np.sqrt(_dot(qp, qp))
    base = _dot(C, C) + rho2
    tiny = R <= 1e-15  # D does not depend on θ6: keep q0's
    RR = 1.0 if tiny else R
    lo = ((r1 - r2) * (r1 - r2) - base) / (2.0 * RR)
    hi = ((r1 + r2) * (r1 + r2) - base) / (2.0 * RR)
    cb = A / RR
    sb = B / RR
    c0 = cr * cb + sr * sb  # cos, sin of θ6_ref − β
    s0 = sr * cb - cr * sb
    cp = max(-1.0, min(1.0, min(max(c0, lo), hi)))
    moved = cp != c0
    sq = np.sqrt(max(0.0, (1.0 - cp) * (1.0 + cp)))
    sp = (sq if s0 >= 0.0 else -sq) if moved else s0
    c6 = cb * cp - sb * sp
    s6 = sb * cp + cb * sp
    return (cr if tiny else c6), (sr if tiny else s6)


@_inl
def _lane_three_parallel(h, p, x, g, c1r, s1r, cr, sr, ln, tol):  # noqa: PLR0913
    """Kind 3 (axes 2, 3, 4 parallel, 5 and 6 intersect): lane ln = 4 i1 + 2 i5 + i3.

    Singular members keep q0's angle: θ1 = (c1r, s1r) when its subproblem degenerates,
    and a flat wrist (axis 6 ∥ axis 2) takes the θ6 of :func:`_flat_theta6`.
    """
    x = (x[0], x[1], x[2])
    h1, h2, h3, h4, h5, h6, e = h
    p1, p2, p3, p4, p5, p6 = p
    i1 = (ln >> 2) & 1
    i5 = (ln >> 1) & 1
    i3 = ln & 1
    w = _gapply(g, x)
    cphi, sphi, ok1, one1, deg1, near1, ill1 = _sp4(h2, h1, _sub(w, p1), _dot(h2, _sub(x, p1)), tol,
                                              1.0 - 2.0 * i1)  # fmt: skip
    c1 = c1r if deg1 else cphi
    s1 = s1r if deg1 else -sphi
    cphi = c1
    sphi = -s1
    g6 = _grot(g, h6)
    a5 = _dot(h2, _perp(h5, h6))
    b5 = _dot(h2, _cross(h5, h6))
    d5 = _dot(h5, h6) * _dot(h5, h2)
    c5, s5, ok5, one5, deg5, near5, ill5 = _tcs(
        a5, b5, _dot(h2, _rot(h1, cphi, sphi, g6)) - d5, tol, 1.0 - 2.0 * i5
    )
    gh = _grotT(g, _rot(h1, c1, s1, h2))
    cm, sm, nrm = _sp1(h6, _rot(h5, c5, -s5, h2), gh)
    flat = nrm < 1e-9  # h2 ∥ h6 after θ5: wrist singularity, θ6 free up to the arm
    cf, sf = _flat_theta6(h, p, g, c1, s1, c5, s5, cr, sr)
    c6 = cf if flat else cm
    s6 = sf if flat else -sm
    y = _exp(h6, p6, c6, -s6, _exp(h5, p5, c5, -s5, p4))
    y = _exp(h1, p1, c1, -s1, _gapply(g, y))
    dy = _perp(h2, _sub(y, p2))
    xp = _perp(h3, _sub(p4, p3))
    qp = _perp(h3, _sub(p2, p3))
    c3, s3, ok3, one3, deg3, near3, ill3 = _sp3(h3, xp, qp, np.sqrt(_dot(dy, dy)), tol,
                                          1.0 - 2.0 * i3)  # fmt: skip
    v1 = _rot(h6, c6, -s6, _rot(h5, c5, -s5, e))
    v1 = _rot(h1, c1, -s1, _grot(g, v1))
    z = _exp(h3, p3, c3, s3, p4)
    c2, s2, _ = _sp1(h2, _sub(z, p2), _sub(y, p2))
    v = _rot(h3, c3, -s3, _rot(h2, c2, -s2, v1))
    c4, s4, _ = _sp1(h4, e, v)
    # labels from the point of axis 4 level with X along the parallel axes: any point of
    # axis 4 gives the same elbow, but only X's shoulder offset is the model's, whatever
    # point of axis 4 its frames (DH or URDF) happened to give
    zl = _add(z, _scale(_dot(_sub(x, p4), h2), h2))
    lab = _labels(h1, p1, h2, p2, p3, c2, s2, zl)
    va = _kept(ok1, one1, i1)
    vb = va & _kept(ok5, one5, i5)
    ok = vb & _kept(ok3, one3, i3)
    sing = deg1 | (va & (deg5 | flat)) | (vb & deg3)
    na = _kept(near1, one1, i1)
    nb = na & _kept(near5, one5, i5)
    near = nb & _kept(near3, one3, i3)
    ill = ill1 | ill5 | (nrm <= _PROOF) | ill3
    code = i1 + 2 * i3 + 4 * i5
    return (_atan2(s1, c1), _atan2(s2, c2), _atan2(s3, c3), _atan2(s4, c4), _atan2(s5, c5),
            _atan2(s6, c6), code, lab, ok, sing, near, ill)  # fmt: skip


@_inl_arr
def _joint_rows(blob, W, m):
    """Q rows of the lanes: joint map, offsets, wrap, nearest in-limit 2π-equivalent."""
    rev = int(blob[1])
    dof = int(blob[2])
    rd = R_DIST
    for ln in range(m):
        W[rd, ln] = 0.0 if W[R_OK, ln] != 0.0 else np.inf
    # one pass a joint, in q order (so that |q − q0|² sums in a fixed order)
    for i in range(dof):
        lo = blob[CF_LO + i]
        hi = blob[CF_LO + dof + i]
        r = R_Q + i
        r0 = R_Q0 + i
        j = -1  # the θ row of joint i; -1: locked, from the template
        for jj in range(6):
            j = jj if int(blob[CF_QMAP + jj]) == i else j
        bounded = np.isfinite(lo) and np.isfinite(hi)
        if j < 0:
            v = blob[CF_LO + 2 * dof + i]
            for ln in range(m):
                x = bounded_equiv(v, lo, hi, W[r0, ln]) if bounded else v
                W[r, ln] = x
                e = x - W[r0, ln]
                W[rd, ln] += e * e
            continue
        row = R_TH + (5 - j if rev == 1 else j)
        inv = 1.0 / blob[CF_MULT + j]
        of = blob[CF_OFF + j]
        if bounded:
            for ln in range(m):
                x = bounded_equiv(_wrap((W[row, ln] - of) * inv), lo, hi, W[r0, ln])
                W[r, ln] = x
                e = x - W[r0, ln]
                W[rd, ln] += e * e
        else:
            for ln in range(m):
                x = _wrap((W[row, ln] - of) * inv)
                W[r, ln] = x
                e = x - W[r0, ln]
                W[rd, ln] += e * e
    for ln in range(m):
        d = W[rd, ln]
        W[rd, ln] = d if d < np.inf else np.inf  # NaN (outside the limits) -> inf


@_il
def _wrap(x):
    """X wrapped into [−π, π)."""
    return x - TWO_PI * np.floor((x + np.pi) * _INV_TWO_PI)


@_il
def bounded_equiv(v, lo, hi, ref):
    """The 2π-equivalent of v inside [lo, hi] (finite) nearest ref; NaN when none is."""
    x = v + TWO_PI * np.floor((ref - v) * _INV_TWO_PI + 0.5)
    x = x - TWO_PI * np.ceil((x - hi) * _INV_TWO_PI) if x > hi else x
    x = x + TWO_PI * np.ceil((lo - x) * _INV_TWO_PI) if x < lo else x
    return x if (x >= lo) & (x <= hi) else np.nan


@_il
def _target_g(blob, Tt, q0, Gt, k):
    """Column k of Gt: G = T M⁻¹ of Tt (T⁻¹ M⁻¹ when reversed), then the representatives.

    The representatives of singular families are q0's angles (cos, sin): θ1, and the
    free wrist angle, θ4 (spherical wrists) or θ6 (the UR family).
    """
    rev = int(blob[1])
    pi = 0.0
    mi = CF_MINV
    for i in range(3):
        if rev == 1:
            pi = -(Tt[0, i] * Tt[0, 3] + Tt[1, i] * Tt[1, 3] + Tt[2, i] * Tt[2, 3])
        for j in range(4):
            if rev == 1:
                v = (Tt[0, i] * blob[mi + j] + Tt[1, i] * blob[mi + 4 + j]
                     + Tt[2, i] * blob[mi + 8 + j] + pi * blob[mi + 12 + j])  # fmt: skip
            else:
                v = (Tt[i, 0] * blob[mi + j] + Tt[i, 1] * blob[mi + 4 + j]
                     + Tt[i, 2] * blob[mi + 8 + j] + Tt[i, 3] * blob[mi + 12 + j])  # fmt: skip
            Gt[4 * i + j, k] = v
    cr, sr = _sincos(_theta_of(blob, q0, 0))
    Gt[R_REP, k] = cr
    Gt[R_REP + 1, k] = sr
    cr, sr = _sincos(_theta_of(blob, q0, 5 if int(blob[0]) == KIND_THREE_PARALLEL else 3))
    Gt[R_REP + 2, k] = cr
    Gt[R_REP + 3, k] = sr


@_il
def _theta_of(blob, q, k):
    """The solver's angle θ_{k+1} of the configuration q (inverse of :func:`_joint_rows`)."""
    j = 5 - k if int(blob[1]) == 1 else k
    return blob[CF_MULT + j] * q[int(blob[CF_QMAP + j])] + blob[CF_OFF + j]


@_inl_arr
def _g_of(W, i):
    return (W[0, i], W[1, i], W[2, i], W[3, i], W[4, i], W[5, i], W[6, i], W[7, i], W[8, i],
            W[9, i], W[10, i], W[11, i])  # fmt: skip


@_il
def _any_perp(k):
    """k⊥ of the x axis, or of the y axis when k is near x."""
    return _perp(k, (1.0, 0.0, 0.0)) if abs(k[0]) < 0.9 else _perp(k, (0.0, 1.0, 0.0))


@_il
def _unit(v):
    return _scale(1.0 / np.sqrt(_dot(v, v)), v)


@_inl_arr
def _store(W, i, r):
    W[R_TH, i] = r[0]
    W[R_TH + 1, i] = r[1]
    W[R_TH + 2, i] = r[2]
    W[R_TH + 3, i] = r[3]
    W[R_TH + 4, i] = r[4]
    W[R_TH + 5, i] = r[5]
    W[R_CODE, i] = r[6]
    W[R_LAB, i] = r[7]
    W[R_OK, i] = 1.0 if r[8] else 0.0
    W[R_SING, i] = 1.0 if r[9] else 0.0
    W[R_NEAR, i] = 1.0 if r[10] else 0.0
    W[R_ILL, i] = 1.0 if r[11] else 0.0


# one signature for single targets and batches: each family's lane code compiles once
_SOLVE_SIG = types.Array(float64, 2, "C")(
    types.Array(float64, 1, "C", readonly=True),
    types.Array(float64, 3, "A", readonly=True),
    types.Array(float64, 2, "A", readonly=True),
    int64,
    int64,
)


def _block_solver(kind: int):  # type: ignore[no-untyped-def]
    """The block solver of one closed-form family: only that family's lanes are compiled.

    ``kind`` is a constant of the closure, so numba prunes the other families' branches
    before typing: one kernel per family (about a third of the lane code each), compiled
    when a robot of that family first needs it, instead of one kernel holding all three.
    """

    @lazy(_SOLVE_SIG, nogil=True)
    def solve_block(blob, Ts, Q0, t0, m):  # type: ignore[no-untyped-def]
        """Every branch of targets Ts[t0 .. t0+m/8−1] (m ≤ LANES, 8 lanes a target).

        Returns the block W (ROWS, LANES); lane 8k + l is branch l of target t0 + k:
        ``W[R_TH:R_TH+6]`` θ1..θ6 [rad], ``W[R_CODE]`` branch code, ``W[R_LAB]``
        configuration bits 0, 1, ``W[R_OK]`` valid (1/0), ``W[R_SING]`` singular family met
        (1/0), ``W[R_NEAR]`` valid or missing by at most :data:`_PROOF` (1/0), ``W[R_ILL]``
        a subproblem on the lane's way was near a family (see :func:`_tcs`; 1/0);
        ``W[R_Q:R_Q+dof]`` the configuration q of the branch, each joint the 2π-equivalent
        inside its limits nearest Q0 (NaN when none is), ``W[R_DIST]`` |q − q0|² (inf for
        an invalid branch or one outside the limits), ``W[R_Q0:R_Q0+dof]`` q0.

        W is allocated here with a constant shape: the compiler then sees that rows
        cannot overlap and turns the lane loops into SIMD code (with runtime strides it
        would need an overlap check per pair of rows, more than it allows, and gives up).
        """
        # m is the caller's lane count, not 8·nt computed here: a loop count the compiler
        # knows to be a multiple of 8 gets unrolled by 8 (i & 7 then folds) and is no
        # longer SIMD
        nt = m >> 3
        dof = int(blob[2])
        Gt = np.empty((R_TH, LANES // 8))
        for k in range(nt):
            _target_g(blob, Ts[t0 + k], Q0[t0 + k], Gt, k)
        # W is filled by plain loops here: filling it in a helper (even an inlined one)
        # left the lane loops below scalar
        W = np.empty((ROWS, LANES))
        for r in range(R_TH):
            for i in range(m):
                W[r, i] = Gt[r, i >> 3]
        for j in range(dof):
            for i in range(m):
                W[R_Q0 + j, i] = Q0[t0 + (i >> 3), j]
        b = CF_H
        h1 = (blob[b], blob[b + 1], blob[b + 2])
        h2 = (blob[b + 3], blob[b + 4], blob[b + 5])
        h3 = (blob[b + 6], blob[b + 7], blob[b + 8])
        h4 = (blob[b + 9], blob[b + 10], blob[b + 11])
        h5 = (blob[b + 12], blob[b + 13], blob[b + 14])
        h6 = (blob[b + 15], blob[b + 16], blob[b + 17])
        b = CF_P
        p = (
            (blob[b], blob[b + 1], blob[b + 2]),
            (blob[b + 3], blob[b + 4], blob[b + 5]),
            (blob[b + 6], blob[b + 7], blob[b + 8]),
            (blob[b + 9], blob[b + 10], blob[b + 11]),
            (blob[b + 12], blob[b + 13], blob[b + 14]),
            (blob[b + 15], blob[b + 16], blob[b + 17]),
        )
        x6 = (blob[CF_X], blob[CF_X + 1], blob[CF_X + 2], blob[CF_X + 3], blob[CF_X + 4],
              blob[CF_X + 5])  # fmt: skip
        tol = 1e-9
        if kind == KIND_THREE_PARALLEL:
            h = (h1, h2, h3, h4, h5, h6, _any_perp(h4))
            for i in range(m):
                r = _lane_three_parallel(h, p, x6, _g_of(W, i), W[R_REP, i], W[R_REP + 1, i],
                                         W[R_REP + 2, i], W[R_REP + 3, i], i & 7, tol)  # fmt: skip
                _store(W, i, r)
        elif kind == KIND_SW_PARALLEL:
            h = (h1, h2, h3, h4, h5, h6, _unit(_any_perp(h6)))
            for i in range(m):
                r = _lane_sw_parallel(h, p, x6, _g_of(W, i), W[R_REP, i], W[R_REP + 1, i],
                                      W[R_REP + 2, i], W[R_REP + 3, i], i & 7, tol)  # fmt: skip
                _store(W, i, r)
        else:
            h = (h1, h2, h3, h4, h5, h6, _unit(_any_perp(h6)))
            for i in range(m):
                r = _lane_sw_intersect(h, p, x6, _g_of(W, i), W[R_REP, i], W[R_REP + 1, i],
                                       W[R_REP + 2, i], W[R_REP + 3, i], i & 7, tol)  # fmt: skip
                _store(W, i, r)
        _joint_rows(blob, W, m)
        return W

    return solve_block


solve_sw_parallel = _block_solver(KIND_SW_PARALLEL)
solve_sw_intersect = _block_solver(KIND_SW_INTERSECT)
solve_three_parallel = _block_solver(KIND_THREE_PARALLEL)
BLOCK_SOLVERS = {
    KIND_SW_PARALLEL: solve_sw_parallel,
    KIND_SW_INTERSECT: solve_sw_intersect,
    KIND_THREE_PARALLEL: solve_three_parallel,
}


# the entry points (armature.ik._cf_kernels) call their family's solver by symbol: compiled
# once, not linked into (and optimised again in) each of them
SOLVE_EXTERNS = {k: Extern(v, f"armature_cf_solve_block_{k}") for k, v in BLOCK_SOLVERS.items()}
#: ``solve_kind(kind, blob, Ts, Q0, t0, m)``: the block solver of family ``kind``, a
#: compile-time constant of the caller (a closure cell of a per-family kernel)
solve_kind = extern_by(SOLVE_EXTERNS)


def solve_block(blob, Ts, Q0, t0, m):  # type: ignore[no-untyped-def]
    """The block solver of ``blob``'s family, from Python (tests; see :func:`_block_solver`)."""
    return ready(BLOCK_SOLVERS[int(blob[0])])(blob, Ts, Q0, t0, m)
