"""Exact distances of non-convex meshes by their trees: branch and bound over node pairs.

:func:`._mesh.mesh_distance` searches a mesh's triangle groups, each against the other
shape's, culled by spheres: near-parallel surfaces (the UR5's forearm and wrist housings)
leave most group and triangle pairs standing. Here the trees of ``_pack`` (a sphere and a
box per node, :mod:`armature.collision._boxes`) are descended together, nearest node pair
first; a node pair whose lower bound (the spheres' gap, and for two meshes the boxes'
widest face-axis gap) is no less than the best distance found, or than ``limit``, holds no
nearer triangles. The leaves' triangle pairs are measured by GJK. The result is the same
minimum over triangle pairs as the group search's (both exact to GJK's tolerance), and, as
there, a shape wholly inside the other is distance 0.
"""

import numpy as np
from numba import njit

from armature.collision._kernels._gjk import gjk2
from armature.collision._kernels._mesh import (
    _boxes_gap,
    _holds,
    _nodes_gap,
    _probe,
    _rel_row,
    _to_world,
    gap,
    mesh_distance,
)

__all__ = ["tree_distance"]

_OPTS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
_STACK = 512  # node pairs waiting at most (a tree of 2**20 triangles is 21 deep: 2 a level)


@njit(**_OPTS)
def tree_distance(m, x, limit, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp,
                  grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam, wit):  # fmt: skip
    """Distance [m] between mesh shape m and shape x (convex, or a mesh with its tree).

    Exact where below ``limit`` (the best distance known elsewhere, or ``inf``); at or
    above it, a value at least ``limit``. ``wit`` gets the witness points (m's, then x's)
    of the distance found. A shape without a tree (``sh_n``) goes to
    :func:`._mesh.mesh_distance`, as does a search whose stack would overflow (never for
    the trees ``_pack`` builds).
    """
    got = -np.inf  # no trees (or, below, a stack too short): the group search's
    if sh_n[m, 1] > 0 and (sh_m[x, 1] == 0 or sh_n[x, 1] > 0):
        got = _search(m, x, limit, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, nd_i,
                      nd_b, sh_n, sh_m, W, lam, wit)  # fmt: skip
    if got == -np.inf:
        return mesh_distance(m, x, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b,
                             grp, grp_b, sh_m, 0.0, True, limit, W, lam, wit, cv, sh_c, cv_w,
                             False)  # fmt: skip
    if got > 0.0 and _holds(m, x, sh_i, sh_f, W_sh, verts, tri_i, tri_b, grp, grp_b, sh_m, W,
                            lam, wit, _probe(), cv, sh_c, cv_w, np.bool_(False)):  # fmt: skip
        return 0.0
    return got


@njit(**_OPTS)
def _search(m, x, limit, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, nd_i, nd_b, sh_n,
            sh_m, W, lam, wit):  # fmt: skip
    # the least triangle distance below limit (inf: none), its witnesses in wit; -inf when
    # the stack is too short
    xm = sh_m[x, 1] > 0
    stack = np.empty((_STACK, 2), dtype=np.int64)
    low = np.empty(_STACK)  # each waiting pair's lower bound, when pushed
    bw = np.empty(6)
    best = np.inf
    r00, r01, r02, ox = _rel_row(W_sh, m, x, 0)
    r10, r11, r12, oy = _rel_row(W_sh, m, x, 1)
    r20, r21, r22, oz = _rel_row(W_sh, m, x, 2)
    a0 = sh_n[m, 0]
    b0 = sh_n[x, 0] if xm else -1
    # the roots go in unbounded: their children's bounds are the first computed
    stack[0, 0] = a0
    stack[0, 1] = b0
    low[0] = -np.inf
    n = 1
    while n > 0:
        n -= 1
        if low[n] >= min(limit, best):
            continue
        a = stack[n, 0]
        b = stack[n, 1]
        leaf_a = nd_i[a, 2] < 0
        leaf_b = not xm or nd_i[b, 2] < 0
        if leaf_a and leaf_b:
            # x's triangle u, or x itself: one GJK call site (each inlined copy costs the
            # first compile)
            u0 = nd_i[b, 0] if xm else x
            nu = nd_i[b, 1] if xm else 1
            Ib = tri_i if xm else sh_i
            Fb = tri_f if xm else sh_f
            for t in range(nd_i[a, 0], nd_i[a, 0] + nd_i[a, 1]):
                for u in range(u0, u0 + nu):
                    d = gjk2(tri_i, tri_f, t, W_sh, m, Ib, Fb, u, W_sh, x, verts, 0.0, True, W,
                             lam, wit)  # fmt: skip
                    if d < best:
                        best = d
                        for k in range(6):
                            bw[k] = wit[k]
            continue
        if n + 2 > _STACK:
            return -np.inf
        if leaf_b or (not leaf_a and nd_b[a, 3] >= nd_b[b, 3]):
            a1, b1, a2, b2 = a + 1, b, nd_i[a, 2], b  # descend the larger sphere
        else:
            a1, b1, a2, b2 = a, b + 1, a, nd_i[b, 2]
        # both children's bounds by one call site of _bound (inlined: each copy costs the
        # first compile)
        g1 = 0.0
        g2 = 0.0
        for c in range(2):
            g = _bound(a1 if c == 0 else a2, b1 if c == 0 else b2, m, x, xm, nd_b, sh_i, sh_f,
                       W_sh, c_sh, sh_b, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy,
                       oz)  # fmt: skip
            if c == 0:
                g1 = g
            else:
                g2 = g
        if g1 < g2:  # the nearer pushed last, searched first
            a1, b1, a2, b2 = a2, b2, a1, b1
            g1, g2 = g2, g1
        cut = min(limit, best)
        if g1 < cut:
            stack[n, 0] = a1
            stack[n, 1] = b1
            low[n] = g1
            n += 1
        if g2 < cut:
            stack[n, 0] = a2
            stack[n, 1] = b2
            low[n] = g2
            n += 1
    for k in range(6):
        wit[k] = bw[k]
    return best


@njit(inline="always", boundscheck=False, error_model="numpy")
def _bound(a, b, m, x, xm, nd_b, sh_i, sh_f, W_sh, c_sh, sh_b, r00, r01, r02, r10, r11, r12,
           r20, r21, r22, ox, oy, oz):  # fmt: skip
    # a lower bound of the distance from node a (mesh m) to node b (mesh x), or to the
    # convex shape x itself (xm false): spheres and boxes, or the closed forms of ``gap``
    if not xm:
        cx, cy, cz = _to_world(W_sh, m, nd_b[a, 0], nd_b[a, 1], nd_b[a, 2])
        return gap(x, sh_i, sh_f, W_sh, c_sh, sh_b, cx, cy, cz, nd_b[a, 3])
    g = _nodes_gap(a, b, nd_b, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz)
    return max(g, _boxes_gap(a, b, nd_b, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz))
