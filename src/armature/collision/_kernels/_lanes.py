"""The block checks' closed-form culls, reading poses laid out lanes last.

A block (``_block``) keeps each shape's pose as ``X[s, 4a + b, k]``: entry (a, b) of the
3x4 transform in lane k, so posing a block is a loop over the lanes the compiler
vectorises. These are ``_scene``'s box and capsule culls (``box_gap``, ``capsule_gap``)
on that layout, with the capsules' test squared (no root, no witness points): the same
decisions, to round-off, without copying every pose into ``_scene``'s layout first.

Which columns a pose needs (:func:`pose_cols`): a box's all four; a point's, a
capsule's (a hull's bounding capsule) and a cylinder's only its z axis and origin (the
culls read no other: see ``box_gap``), half the work of posing them.
"""

import math

import numpy as np
from numba import njit

from armature.collision._kernels._gjk import BOX, CYLINDER, POINT, SEGMENT

__all__ = ["box_apart", "capsules_apart", "pose_cols"]

_INLINE = {"inline": "always", "boundscheck": False, "error_model": "numpy"}
_TINY = 1e-30  # as _gjk's: a segment shorter than this is a point


@njit(**_INLINE)
def pose_cols(Wo, o, T, s, out, c0):
    """out[4a + b, k] = (object o's pose in lane k) * T[s] (3, 4), columns b >= c0 only."""
    LANES = out.shape[1]
    for a in range(3):
        e = 4 * a
        for b in range(c0, 4):
            t0 = T[s, 0, b]
            t1 = T[s, 1, b]
            t2 = T[s, 2, b]
            w = 1.0 if b == 3 else 0.0
            for k in range(LANES):
                out[e + b, k] = (Wo[o, e, k] * t0 + Wo[o, e + 1, k] * t1
                                 + Wo[o, e + 2, k] * t2 + w * Wo[o, e + 3, k])  # fmt: skip


@njit(**_INLINE)
def _box_gap(Ik, F, X, k, a, b):
    # _scene.box_gap on the lanes-last poses X, lane k
    if Ik[b, 0] != BOX:
        return -np.inf
    ka = Ik[a, 0]
    if ka != SEGMENT and ka != BOX and ka != CYLINDER and ka != POINT:
        return -np.inf
    r = F[a, 0] + F[b, 0]
    best = -np.inf
    for c in range(3):
        # a's centre and half extent along box axis c
        d = 0.0
        e0 = 0.0
        e1 = 0.0
        e2 = 0.0
        for m in range(3):
            u = X[b, 4 * m + c, k]
            d += (X[a, 4 * m + 3, k] - X[b, 4 * m + 3, k]) * u
            if ka == BOX:
                e0 += X[a, 4 * m, k] * u
                e1 += X[a, 4 * m + 1, k] * u
            e2 += X[a, 4 * m + 2, k] * u
        if ka == SEGMENT:
            ext = abs(e2) * F[a, 1]
        elif ka == BOX:
            ext = abs(e0) * F[a, 1] + abs(e1) * F[a, 2] + abs(e2) * F[a, 3]
        elif ka == CYLINDER:
            ext = math.sqrt(max(1.0 - e2 * e2, 0.0)) * F[a, 1] + abs(e2) * F[a, 2]
        else:
            ext = 0.0
        g = abs(d) - ext - r - F[b, 1 + c]
        if g > best:
            best = g
    return best


@njit(**_INLINE)
def box_apart(Ik, F, X, k, a, b, margin):
    """Shapes a and b farther apart than margin along one of a box's axes (either's)."""
    return _box_gap(Ik, F, X, k, a, b) > margin or _box_gap(Ik, F, X, k, b, a) > margin


@njit(**_INLINE)
def _holding(Ik, F, a):
    # (half length, radius) of a capsule along a's z holding a point, capsule or cylinder
    kind = Ik[a, 0]
    if kind == CYLINDER:
        return F[a, 2], F[a, 0] + F[a, 1]
    if kind == SEGMENT:
        return F[a, 1], F[a, 0]
    return 0.0, F[a, 0]


@njit(**_INLINE)
def capsules_apart(Ik, F, X, k, a, b, margin):
    """Whether the capsules holding shapes a and b are farther apart than margin, lane k.

    ``_gjk.capsule_gap(...) > margin`` (the closest points of the two segments, Ericson
    5.1.9), compared squared; False for kinds without a holding capsule.
    """
    ka = Ik[a, 0]
    kb = Ik[b, 0]
    if (ka > SEGMENT and ka != CYLINDER) or (kb > SEGMENT and kb != CYLINDER):
        return False
    ha, ra = _holding(Ik, F, a)
    hb, rb = _holding(Ik, F, b)
    r = ra + rb + margin
    if r < 0.0:
        return True
    d1x = 2 * ha * X[a, 2, k]
    d1y = 2 * ha * X[a, 6, k]
    d1z = 2 * ha * X[a, 10, k]
    p1x = X[a, 3, k] - 0.5 * d1x
    p1y = X[a, 7, k] - 0.5 * d1y
    p1z = X[a, 11, k] - 0.5 * d1z
    d2x = 2 * hb * X[b, 2, k]
    d2y = 2 * hb * X[b, 6, k]
    d2z = 2 * hb * X[b, 10, k]
    p2x = X[b, 3, k] - 0.5 * d2x
    p2y = X[b, 7, k] - 0.5 * d2y
    p2z = X[b, 11, k] - 0.5 * d2z
    rx = p1x - p2x
    ry = p1y - p2y
    rz = p1z - p2z
    A = d1x * d1x + d1y * d1y + d1z * d1z
    E = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    s = 0.0
    t = 0.0
    if A <= _TINY and E <= _TINY:
        pass
    elif A <= _TINY:
        t = min(max(f / E, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if E <= _TINY:
            s = min(max(-c / A, 0.0), 1.0)
        else:
            bb = d1x * d2x + d1y * d2y + d1z * d2z
            den = A * E - bb * bb
            if den > 1e-300:
                s = min(max((bb * f - c * E) / den, 0.0), 1.0)
            t = (bb * s + f) / E
            if t < 0.0:
                t = 0.0
                s = min(max(-c / A, 0.0), 1.0)
            elif t > 1.0:
                t = 1.0
                s = min(max((bb - c) / A, 0.0), 1.0)
    dx = rx + s * d1x - t * d2x
    dy = ry + s * d1y - t * d2y
    dz = rz + s * d1z - t * d2z
    return dx * dx + dy * dy + dz * dz > r * r


@njit(**_INLINE)
def ball_near(C, o, radius, Ik, F, W, x, margin, out, p):
    """out[p, k] = whether the ball (C[o, :, k], radius) is within margin of primitive x.

    x a box, cylinder or capsule (``_closed`` in ``_block``) posed at W[x] (3, 4), the same
    in every lane (a world object's), by the closed forms of ``_mesh.gap``: every lane in
    one loop the compiler vectorises. A ball holding an object's shapes apart from x by
    more than margin holds them all apart (an object's bounding sphere meets a table's
    in most configurations, its box far fewer).
    """
    LANES = out.shape[1]
    kind = Ik[x, 0]
    r = radius + F[x, 0] + margin
    r2 = r * r
    p1 = F[x, 1]
    p2 = F[x, 2]
    p3 = F[x, 3]
    t0 = W[x, 0, 3]
    t1 = W[x, 1, 3]
    t2 = W[x, 2, 3]
    if kind == BOX:
        for k in range(LANES):
            dx = C[o, 0, k] - t0
            dy = C[o, 1, k] - t1
            dz = C[o, 2, k] - t2
            ex = max(abs(W[x, 0, 0] * dx + W[x, 1, 0] * dy + W[x, 2, 0] * dz) - p1, 0.0)
            ey = max(abs(W[x, 0, 1] * dx + W[x, 1, 1] * dy + W[x, 2, 1] * dz) - p2, 0.0)
            ez = max(abs(W[x, 0, 2] * dx + W[x, 1, 2] * dy + W[x, 2, 2] * dz) - p3, 0.0)
            out[p, k] = ex * ex + ey * ey + ez * ez <= r2
    elif kind == CYLINDER:
        for k in range(LANES):
            dx = C[o, 0, k] - t0
            dy = C[o, 1, k] - t1
            dz = C[o, 2, k] - t2
            lx = W[x, 0, 0] * dx + W[x, 1, 0] * dy + W[x, 2, 0] * dz
            ly = W[x, 0, 1] * dx + W[x, 1, 1] * dy + W[x, 2, 1] * dz
            ex = max(math.sqrt(lx * lx + ly * ly) - p1, 0.0)
            ez = max(abs(W[x, 0, 2] * dx + W[x, 1, 2] * dy + W[x, 2, 2] * dz) - p2, 0.0)
            out[p, k] = ex * ex + ez * ez <= r2
    else:  # a segment of half length p1 (swept by F[x, 0], in r)
        for k in range(LANES):
            dx = C[o, 0, k] - t0
            dy = C[o, 1, k] - t1
            dz = C[o, 2, k] - t2
            lx = W[x, 0, 0] * dx + W[x, 1, 0] * dy + W[x, 2, 0] * dz
            ly = W[x, 0, 1] * dx + W[x, 1, 1] * dy + W[x, 2, 1] * dz
            ez = max(abs(W[x, 0, 2] * dx + W[x, 1, 2] * dy + W[x, 2, 2] * dz) - p1, 0.0)
            out[p, k] = lx * lx + ly * ly + ez * ez <= r2
