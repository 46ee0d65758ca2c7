"""Whole-scene checks: the robot's shapes posed by FK, the checked pairs culled, then GJK.

A packed scene (built by :mod:`armature.collision._pack`) is a handful of arrays:

* ``sh_i`` (S, 4) int: ``(kind, first vertex, vertex count, table row)`` of each shape
  (see ``_gjk``; the table row of a hull's vertex neighbours, ``-1`` for none);
  ``sh_f`` (S, 4): ``(radius, p0, p1, p2)``; ``sh_T`` (S, 3, 4): the shape's pose in its
  object's frame; ``sh_b`` (S, 4): its bounding sphere (centre in that frame, radius);
  ``sh_x`` (S,) int: 1 where the shape is the convex hull of a non-convex mesh (a
  conservative stand-in whose contacts the exact mesh check must confirm);
* ``ob_i`` (O, 3) int: ``(segment, first shape, shape count)`` of each object, segment
  ``>= 0`` a link frame of the robot's tree, ``-1`` the root link, ``-2`` the world;
  ``ob_b`` (O, 4): its bounding sphere;
* ``pairs`` (P, 2) int: the object pairs checked (the allowed-collision matrix applied);
* the tree's arrays and ``T_wr``, the root's pose in the world (base frame).

Poses are written into caller-allocated work arrays (``frames``, ``W_sh``, ``c_sh``,
``c_ob``); world objects' poses are written once by :func:`pose_world`.

Covers (see :mod:`armature.collision._cover`): ``cv`` (C, 4) spheres in their object's
frame holding a hull or a mesh, then spheres inside it, ``sh_c`` (S, 3) int ``(first,
cover count, inner count)`` per shape; ``cv_w``
(C, 3) their world centres, posed by a check when it first needs them (``cv_t`` (S,) the
stamp ``tick`` of the check that posed them).

Status codes: ``FREE`` 0, ``HIT`` 1 (non-convex meshes are decided here, by their
triangles: ``_mesh``).
"""

import math

import numpy as np
from numba import njit

from armature.collision._kernels._gjk import (
    BOX,
    CYLINDER,
    HULL,
    POINT,
    SEGMENT,
    capsule_gap,
    gjk,
)
from armature.collision._kernels._mesh import (
    gap,
    mesh_distance,
    mesh_within,
    mesh_within_bare,
    mesh_work,
)
from armature.collision._kernels._mesh_tree import tree_distance

__all__ = [
    "FREE",
    "HIT",
    "box_gap",
    "check",
    "check_batch",
    "distances",
    "min_distance",
    "pose_robot",
]

FREE = 0
HIT = 1

_OPTS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
_INLINE = {"inline": "always", "boundscheck": False, "error_model": "numpy"}  # see _gjk
# kernels that allocate nothing and are compiled without numba's reference
# counting: every array a call or an inlined helper touches costs atomic increments and
# decrements otherwise, measured at ~40% of a Panda check (perf: two hot `lock` instructions)
_BARE = {**_OPTS, "_nrt": False}
_LATER = 64  # deferred (pair, shape, shape) rows a check starts with; doubled when short


@njit(**_INLINE)
def _tree_fk(parent, T_fixed, code, axis, qidx, mult, offset, q, out):
    # the pose of every segment of the tree (root frame), as kinematics' tree_fk
    for i in range(parent.shape[0]):
        p = parent[i]
        if p < 0:
            for a in range(3):
                for b in range(4):
                    out[i, a, b] = T_fixed[i, a, b]
        else:
            for a in range(3):
                for b in range(4):
                    acc = out[p, a, 3] if b == 3 else 0.0
                    for c in range(3):
                        acc += out[p, a, c] * T_fixed[i, c, b]
                    out[i, a, b] = acc
        cd = code[i]
        if cd == 0:
            continue
        v = offset[i]
        if qidx[i] >= 0:
            v += mult[i] * q[qidx[i]]
        ux = axis[i, 0]
        uy = axis[i, 1]
        uz = axis[i, 2]
        if cd == 1:
            c = math.cos(v)
            s = math.sin(v)
            t = 1.0 - c
            m00 = c + ux * ux * t
            m01 = ux * uy * t - uz * s
            m02 = ux * uz * t + uy * s
            m10 = uy * ux * t + uz * s
            m11 = c + uy * uy * t
            m12 = uy * uz * t - ux * s
            m20 = uz * ux * t - uy * s
            m21 = uz * uy * t + ux * s
            m22 = c + uz * uz * t
            for a in range(3):
                x0 = out[i, a, 0]
                x1 = out[i, a, 1]
                x2 = out[i, a, 2]
                out[i, a, 0] = x0 * m00 + x1 * m10 + x2 * m20
                out[i, a, 1] = x0 * m01 + x1 * m11 + x2 * m21
                out[i, a, 2] = x0 * m02 + x1 * m12 + x2 * m22
        else:
            for a in range(3):
                out[i, a, 3] += v * (out[i, a, 0] * ux + out[i, a, 1] * uy + out[i, a, 2] * uz)


@njit(**_INLINE)
def _compose(A, i, B, j, out, k):
    # out[k] (3, 4) = A[i] (3, 4) * B[j] (3, 4), as rigid transforms; rows, not views: a
    # view costs reference counting, more than the product
    for a in range(3):
        for b in range(4):
            acc = A[i, a, 3] if b == 3 else 0.0
            for c in range(3):
                acc += A[i, a, c] * B[j, c, b]
            out[k, a, b] = acc


@njit(**_INLINE)
def _centre(T, i, bs, j, out, k):
    for a in range(3):
        out[k, a] = (
            T[i, a, 0] * bs[j, 0] + T[i, a, 1] * bs[j, 1] + T[i, a, 2] * bs[j, 2] + T[i, a, 3]
        )


@njit(**_INLINE)
def _pose_cover(s, o, t, W_ob, cv, sh_c, cv_w, cv_t):
    # the world centres of shape s's cover and inner spheres (object o), once per check
    if cv_t[s] == t:
        return
    cv_t[s] = t
    for i in range(sh_c[s, 0], sh_c[s, 0] + sh_c[s, 1] + sh_c[s, 2]):
        for a in range(3):
            cv_w[i, a] = (W_ob[o, a, 0] * cv[i, 0] + W_ob[o, a, 1] * cv[i, 1]
                          + W_ob[o, a, 2] * cv[i, 2] + W_ob[o, a, 3])  # fmt: skip


@njit(**_INLINE)
def _cover_apart(sa, oa, sb, ob, margin, t, sh_i, sh_f, W_ob, W_sh, c_sh, sh_b, cv, sh_c,
                 cv_w, cv_t):  # fmt: skip
    """True when shapes sa and sb are farther apart than margin, by their covers.

    Conservative (a cover holds its shape): False says nothing. A shape without a cover
    (a primitive) counts by its exact closed form (``_mesh.gap``), else its bounding sphere.
    """
    na = sh_c[sa, 1]
    nb = sh_c[sb, 1]
    if na > 0:
        _pose_cover(sa, oa, t, W_ob, cv, sh_c, cv_w, cv_t)
    if nb > 0:
        _pose_cover(sb, ob, t, W_ob, cv, sh_c, cv_w, cv_t)
    if na == 0 or nb == 0:
        c, x = (sa, sb) if na > 0 else (sb, sa)
        for i in range(sh_c[c, 0], sh_c[c, 0] + sh_c[c, 1]):
            if gap(x, sh_i, sh_f, W_sh, c_sh, sh_b, cv_w[i, 0], cv_w[i, 1], cv_w[i, 2],
                   cv[i, 3]) <= margin:  # fmt: skip
                return False
        return True
    rb = sh_b[sb, 3]
    for i in range(sh_c[sa, 0], sh_c[sa, 0] + sh_c[sa, 1]):
        ri = cv[i, 3] + margin
        dx = cv_w[i, 0] - c_sh[sb, 0]
        dy = cv_w[i, 1] - c_sh[sb, 1]
        dz = cv_w[i, 2] - c_sh[sb, 2]
        r = ri + rb
        if dx * dx + dy * dy + dz * dz > r * r:
            continue  # sphere i is clear of b's bounding sphere
        for j in range(sh_c[sb, 0], sh_c[sb, 0] + sh_c[sb, 1]):
            dx = cv_w[i, 0] - cv_w[j, 0]
            dy = cv_w[i, 1] - cv_w[j, 1]
            dz = cv_w[i, 2] - cv_w[j, 2]
            r = ri + cv[j, 3]
            if dx * dx + dy * dy + dz * dz <= r * r:
                return False
    return True


@njit(**_INLINE)
def _inner_hit(sa, oa, sb, ob, margin, t, sh_i, sh_f, W_ob, W_sh, c_sh, sh_b, cv, sh_c, cv_w,
               cv_t):  # fmt: skip
    """True when shapes sa and sb are within margin, by spheres inside them (exact).

    A sphere inside one within margin of the other (its closed form, or a sphere inside
    it) puts the shapes within margin; False says nothing.
    """
    ia = sh_c[sa, 2]
    ib = sh_c[sb, 2]
    if ia == 0 and ib == 0:
        return False
    if ia > 0:
        _pose_cover(sa, oa, t, W_ob, cv, sh_c, cv_w, cv_t)
    if ib > 0:
        _pose_cover(sb, ob, t, W_ob, cv, sh_c, cv_w, cv_t)
    for c, x in ((sa, sb), (sb, sa)):
        if sh_c[c, 2] == 0 or sh_i[x, 0] == HULL:
            continue  # gap is exact for the primitives only
        i0 = sh_c[c, 0] + sh_c[c, 1]
        for i in range(i0, i0 + sh_c[c, 2]):
            if gap(x, sh_i, sh_f, W_sh, c_sh, sh_b, cv_w[i, 0], cv_w[i, 1], cv_w[i, 2],
                   cv[i, 3]) <= margin:  # fmt: skip
                return True
    if ia > 0 and ib > 0:
        a0 = sh_c[sa, 0] + sh_c[sa, 1]
        b0 = sh_c[sb, 0] + sh_c[sb, 1]
        for i in range(a0, a0 + ia):
            for j in range(b0, b0 + ib):
                dx = cv_w[i, 0] - cv_w[j, 0]
                dy = cv_w[i, 1] - cv_w[j, 1]
                dz = cv_w[i, 2] - cv_w[j, 2]
                r = cv[i, 3] + cv[j, 3] + margin
                if dx * dx + dy * dy + dz * dz <= r * r:
                    return True
    return False


# the packed scene, as one tuple argument (see Pack.kernel_args):
# (tree_p, tree_T, tree_c, tree_a, qidx, mult, offset, T_wr, ob_i, ob_b, sh_i, sh_f, sh_T,
#  sh_b, sh_x, px_i, px_f, px_T, verts, pairs, n_robot, frames, W_ob, W_sh, W_px, c_sh, c_ob,
#  tri_i, tri_f, tri_b, grp, grp_b, sh_m,  -- the meshes' triangles (see _mesh)
#  cv, sh_c, cv_w, cv_t, tick,  -- the sphere covers
#  nd_i, nd_b, sh_n)  -- the meshes' binary sphere trees


@njit(**_BARE)
def pose_robot(S, q):
    """World poses of the robot's objects (the first ``n_robot``), shapes and proxies."""
    (tree_p, tree_T, tree_c, tree_a, qidx, mult, offset, T_wr, ob_i, ob_b, _, _, sh_T, sh_b,
     _, _, _, px_T, _, _, n_robot, frames, W_ob, W_sh, W_px, c_sh, c_ob, _, _, _, _, _,
     _, _, _, _, _, _, _, _, _) = S  # fmt: skip
    if tree_p.shape[0]:
        _tree_fk(tree_p, tree_T, tree_c, tree_a, qidx, mult, offset, q, frames)
    for o in range(n_robot):
        seg = ob_i[o, 0]
        if seg >= 0:
            for a in range(3):
                for b in range(4):
                    acc = T_wr[a, 3] if b == 3 else 0.0
                    for c in range(3):
                        acc += T_wr[a, c] * frames[seg, c, b]
                    W_ob[o, a, b] = acc
        else:
            for a in range(3):
                for b in range(4):
                    W_ob[o, a, b] = T_wr[a, b]
        _centre(W_ob, o, ob_b, o, c_ob, o)
        for s in range(ob_i[o, 1], ob_i[o, 1] + ob_i[o, 2]):
            _compose(W_ob, o, sh_T, s, W_sh, s)
            _compose(W_ob, o, px_T, s, W_px, s)
            _centre(W_ob, o, sh_b, s, c_sh, s)  # sh_b is in the object's frame


@njit(**_INLINE)
def _far(c, i, j, ri, rj, margin):
    dx = c[i, 0] - c[j, 0]
    dy = c[i, 1] - c[j, 1]
    dz = c[i, 2] - c[j, 2]
    r = ri + rj + margin
    return dx * dx + dy * dy + dz * dz > r * r


@njit(**_INLINE)
def box_gap(Ik, F, T, a, b):
    """A lower bound [m] of the distance from shape a to box b: the widest gap along b's axes.

    Shape a a point, segment (swept by its radius), box or cylinder; ``-inf`` for other
    kinds (a hull: pass its proxy). Two convex shapes are at least as far apart as their
    projections on any unit axis, and a shape's projection on an axis is its centre's
    plus its half extent along it (``sum h_m |a_m . u|`` for a box, ``R sqrt(1 - (z.u)^2)
    + h |z.u|`` for a cylinder), widened by the swept radii.
    """
    if Ik[b, 0] != BOX:
        return -np.inf
    ka = Ik[a, 0]
    if ka != SEGMENT and ka != BOX and ka != CYLINDER and ka != POINT:
        return -np.inf
    r = F[a, 0] + F[b, 0]
    best = -np.inf
    for k in range(3):
        # a's centre and half extent along box axis k
        c = 0.0
        e0 = 0.0
        e1 = 0.0
        e2 = 0.0
        for m in range(3):
            u = T[b, m, k]
            c += (T[a, m, 3] - T[b, m, 3]) * u
            e0 += T[a, m, 0] * u
            e1 += T[a, m, 1] * u
            e2 += T[a, m, 2] * u
        if ka == SEGMENT:
            ext = abs(e2) * F[a, 1]
        elif ka == BOX:
            ext = abs(e0) * F[a, 1] + abs(e1) * F[a, 2] + abs(e2) * F[a, 3]
        elif ka == CYLINDER:
            ext = math.sqrt(max(1.0 - e2 * e2, 0.0)) * F[a, 1] + abs(e2) * F[a, 2]
        else:
            ext = 0.0
        g = abs(c) - ext - r - F[b, 1 + k]
        if g > best:
            best = g
    return best


@njit(**_INLINE)
def _box_apart(Ik, F, T, a, b, margin):
    # shapes a and b apart by more than margin along one of a box's axes (either's)?
    return box_gap(Ik, F, T, a, b) > margin or box_gap(Ik, F, T, b, a) > margin


@njit(**_OPTS)
def check(S, margin, hit):
    """Whether any checked pair is within ``margin`` [m] at the posed configuration.

    Returns ``FREE`` or ``HIT`` (``hit`` = (pair, shape a, shape b) of the first contact).
    Pairs are culled by bounding spheres, then by the hulls' and meshes' sphere covers
    (conservative: a pair they call apart is apart), then decided by GJK; a non-convex mesh
    by its triangles (:mod:`._mesh`) where its hull is within the margin.
    """
    W = np.empty((12, 9))
    lam = np.empty(10)
    wit = np.empty(6)
    later = np.empty((_LATER, 3), dtype=np.int64)
    n, later = _convex_all(S, margin, hit, W, lam, wit, later)
    if n == 0:
        return FREE
    if n > later.shape[0]:
        return HIT
    # the triangles' work only where they decide (the planners call this per configuration)
    return _triangle_stage(S, margin, hit, W, lam, wit, later, n, mesh_work())


@njit(**_INLINE)
def _convex_all(S, margin, hit, W, lam, wit, later):
    # the convex stage, with a longer ``later`` while it is too short: (n, later)
    while True:
        n = _convex_stage(S, margin, hit, W, lam, wit, later)
        if n >= 0:
            return n, later
        later = np.empty((2 * later.shape[0], 3), dtype=np.int64)


@njit(**_BARE)
def _convex_stage(S, margin, hit, W, lam, wit, later):
    """Every checked pair but the triangles: culls, inner spheres, GJK (no allocation).

    Returns ``later.shape[0] + 1`` at a contact (``hit`` set), else the number of pairs
    deferred to their triangles (rows of ``later``: pair, shape a, shape b; 0: free), or
    -1 when ``later`` is too short to hold them (call again with a longer one).
    """
    (_, _, _, _, _, _, _, _, ob_i, ob_b, sh_i, sh_f, _, sh_b, sh_x, px_i, px_f, _, verts,
     pairs, _, _, W_ob, W_sh, W_px, c_sh, c_ob, _, _, _, _, _, _, cv, sh_c, cv_w, cv_t, tick,
     _, _, _) = S  # fmt: skip
    tick[0] += 1  # the covers posed by an earlier check are stale
    t = tick[0]
    found = later.shape[0] + 1
    n_later = 0
    for p in range(pairs.shape[0]):
        oa = pairs[p, 0]
        ob = pairs[p, 1]
        if _far(c_ob, oa, ob, ob_b[oa, 3], ob_b[ob, 3], margin):
            continue
        for sa in range(ob_i[oa, 1], ob_i[oa, 1] + ob_i[oa, 2]):
            for sb in range(ob_i[ob, 1], ob_i[ob, 1] + ob_i[ob, 2]):
                if _far(c_sh, sa, sb, sh_b[sa, 3], sh_b[sb, 3], margin):
                    continue
                # the proxies (a hull's bounding capsule) first: cheap, and they hold the shape
                if _box_apart(px_i, px_f, W_px, sa, sb, margin):
                    continue
                # points, capsules, cylinders (as the capsule holding one) and hulls' capsules
                # in closed form: most of the hulls' proxy GJK calls in the tabletop were
                # their capsules against the post
                if capsule_gap(px_i, px_f, W_px, sa, sb, wit) > margin:
                    continue
                mesh = sh_x[sa] != 0 or sh_x[sb] != 0
                if mesh and (sh_c[sa, 1] > 0 or sh_c[sb, 1] > 0):
                    # a non-convex mesh's sphere cover (tighter than its hull): every sphere
                    # apart, the pair is apart; else the triangles decide, below
                    if _cover_apart(sa, oa, sb, ob, margin, t, sh_i, sh_f, W_ob, W_sh, c_sh,
                                    sh_b, cv, sh_c, cv_w, cv_t):  # fmt: skip
                        continue
                elif sh_i[sa, 0] == HULL or sh_i[sb, 0] == HULL:
                    d = gjk(px_i, px_f, W_px, sa, px_i, px_f, W_px, sb, verts, margin, False, W,
                            lam, wit)  # fmt: skip
                    if d > margin:
                        continue
                # near: spheres inside the shapes may show the contact without GJK or
                # triangles
                if _inner_hit(sa, oa, sb, ob, margin, t, sh_i, sh_f, W_ob, W_sh, c_sh, sh_b, cv,
                              sh_c, cv_w, cv_t):  # fmt: skip
                    hit[0] = p
                    hit[1] = sa
                    hit[2] = sb
                    return found
                d = gjk(sh_i, sh_f, W_sh, sa, sh_i, sh_f, W_sh, sb, verts, margin, False, W,
                        lam, wit)  # fmt: skip
                if d > margin:
                    continue
                if mesh:
                    # a hull of a non-convex mesh is within reach: its triangles decide,
                    # after every cheaper pair (any contact ends the check)
                    if n_later == later.shape[0]:
                        return -1
                    later[n_later, 0] = p
                    later[n_later, 1] = sa
                    later[n_later, 2] = sb
                    n_later += 1
                    continue
                hit[0] = p
                hit[1] = sa
                hit[2] = sb
                return found
    return n_later


@njit(**_OPTS)
def _triangle_stage(S, margin, hit, W, lam, wit, later, n, mw):
    # the deferred pairs by their triangles: a mesh against convex shapes first (a triangle
    # search of two meshes is the dearest)
    sh_x = S[14]
    for rnd in range(2):
        for k in range(n):
            sa = later[k, 1]
            sb = later[k, 2]
            both = sh_x[sa] != 0 and sh_x[sb] != 0
            if both != (rnd == 1):
                continue
            if _mesh_within(S, sa, sb, margin, W, lam, wit, mw):
                hit[0] = later[k, 0]
                hit[1] = sa
                hit[2] = sb
                return HIT
    return FREE


@njit(**_OPTS)
def _mesh_within(S, sa, sb, margin, W, lam, wit, mw):
    # whether the pair with a non-convex mesh is within margin, by the triangles
    (_, _, _, _, _, _, _, _, _, _, sh_i, sh_f, _, sh_b, sh_x, _, _, _, verts, _, _, _, _, W_sh,
     _, c_sh, _, tri_i, tri_f, tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, _, _, nd_i, nd_b,
     sh_n) = S  # fmt: skip
    m, x = (sa, sb) if sh_x[sa] != 0 else (sb, sa)
    if sh_c[m, 1] > 0 and (sh_m[x, 1] == 0 or sh_c[x, 1] > 0):
        # the triangles near the overlap of the two covers (posed by this check's culls)
        got = mesh_within_bare(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f,
                               tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W,
                               lam, wit, mw)  # fmt: skip
        if got >= 0:
            return got == 1
        # its stack ran out (never for the trees _pack builds): the wrapper's fallback
        return mesh_within(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f,
                           tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam,
                           wit)  # fmt: skip
    d = mesh_distance(m, x, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp,
                      grp_b, sh_m, margin, False, np.inf, W, lam, wit, cv, sh_c, cv_w,
                      False)  # fmt: skip
    return d <= margin


@njit(**_OPTS)
def check_batch(S, Q, margin, status):
    """:func:`check` of every row of Q (N, dof) into status (N,)."""
    hit = np.empty(3, dtype=np.int64)
    W = np.empty((12, 9))
    lam = np.empty(10)
    wit = np.empty(6)
    later = np.empty((_LATER, 3), dtype=np.int64)
    mw = mesh_work()
    for k in range(Q.shape[0]):
        pose_robot(S, Q[k])
        n, later = _convex_all(S, margin, hit, W, lam, wit, later)
        if n == 0:
            status[k] = FREE
        elif n > later.shape[0]:
            status[k] = HIT
        else:
            status[k] = _triangle_stage(S, margin, hit, W, lam, wit, later, n, mw)


@njit(**_OPTS)
def distances(S, cutoff, out, wit):
    """Distance of every shape pair of the checked pairs whose spheres are within cutoff.

    Writes rows ``(pair, shape a, shape b, distance)`` into out (K, 4) and their witness
    points into wit (K, 6); returns the number of rows (capped at K, counted beyond).
    Pairs whose bounding spheres are farther apart than ``cutoff`` [m] are skipped. A pair
    with a non-convex mesh has its exact distance where that is at most ``cutoff``, else
    a lower bound above it (its hull's, or the triangles' spheres').
    """
    (_, _, _, _, _, _, _, _, ob_i, ob_b, sh_i, sh_f, _, sh_b, sh_x, _, _, _, verts, pairs, _,
     _, _, W_sh, _, c_sh, c_ob, tri_i, tri_f, tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, _,
     _, nd_i, nd_b, sh_n) = S  # fmt: skip
    W = np.empty((12, 9))
    lam = np.empty(10)
    w6 = np.empty(6)
    n = 0
    for p in range(pairs.shape[0]):
        oa = pairs[p, 0]
        ob = pairs[p, 1]
        if _far(c_ob, oa, ob, ob_b[oa, 3], ob_b[ob, 3], cutoff):
            continue
        for sa in range(ob_i[oa, 1], ob_i[oa, 1] + ob_i[oa, 2]):
            for sb in range(ob_i[ob, 1], ob_i[ob, 1] + ob_i[ob, 2]):
                if _far(c_sh, sa, sb, sh_b[sa, 3], sh_b[sb, 3], cutoff):
                    continue
                d = gjk(sh_i, sh_f, W_sh, sa, sh_i, sh_f, W_sh, sb, verts, 0.0, True, W, lam,
                        w6)  # fmt: skip
                if (sh_x[sa] != 0 or sh_x[sb] != 0) and d <= cutoff:
                    # the hull's distance is a lower bound: the triangles give the distance
                    m, x = (sa, sb) if sh_x[sa] != 0 else (sb, sa)
                    d = tree_distance(m, x, cutoff, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i,
                                      tri_f, tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i,
                                      nd_b, sh_n, W, lam, w6)  # fmt: skip
                    if m != sa:  # witness points in the pair's order
                        for k in range(3):
                            w6[k], w6[k + 3] = w6[k + 3], w6[k]
                if n < out.shape[0]:
                    out[n, 0] = p
                    out[n, 1] = sa
                    out[n, 2] = sb
                    out[n, 3] = d
                    for k in range(6):
                        wit[n, k] = w6[k]
                n += 1
    return n


@njit(**_OPTS)
def min_distance(S, row, wit):
    """Minimum distance [m] over the checked pairs at the posed configuration.

    Convex pairs first (exact GJK), then the pairs with a non-convex mesh, nearest hull
    first, each by its triangles only while its hull's distance (a lower bound) is below
    the best found. ``row`` (3,) gets (pair, shape a, shape b) of the minimum and ``wit``
    its witness points; returns ``inf`` when nothing is checked.
    """
    (_, _, _, _, _, _, _, _, ob_i, ob_b, sh_i, sh_f, _, sh_b, sh_x, _, _, _, verts, pairs, _,
     _, _, W_sh, _, c_sh, c_ob, tri_i, tri_f, tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, _,
     _, nd_i, nd_b, sh_n) = S  # fmt: skip
    W = np.empty((12, 9))
    lam = np.empty(10)
    w6 = np.empty(6)
    best = np.inf
    row[0] = -1
    cand = [(0.0, 0, 0, 0)]
    cand.pop()
    for p in range(pairs.shape[0]):
        oa = pairs[p, 0]
        ob = pairs[p, 1]
        if _far(c_ob, oa, ob, ob_b[oa, 3], ob_b[ob, 3], best):
            continue
        for sa in range(ob_i[oa, 1], ob_i[oa, 1] + ob_i[oa, 2]):
            for sb in range(ob_i[ob, 1], ob_i[ob, 1] + ob_i[ob, 2]):
                if _far(c_sh, sa, sb, sh_b[sa, 3], sh_b[sb, 3], best):
                    continue
                d = gjk(sh_i, sh_f, W_sh, sa, sh_i, sh_f, W_sh, sb, verts, 0.0, True, W, lam,
                        w6)  # fmt: skip
                if sh_x[sa] != 0 or sh_x[sb] != 0:
                    cand.append((d, p, sa, sb))
                elif d < best:
                    best = d
                    row[0] = p
                    row[1] = sa
                    row[2] = sb
                    for k in range(6):
                        wit[k] = w6[k]
    cand.sort()
    for d0, p, sa, sb in cand:
        if d0 >= best:
            break
        m, x = (sa, sb) if sh_x[sa] != 0 else (sb, sa)
        d = tree_distance(m, x, best, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b,
                          grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam,
                          w6)  # fmt: skip
        if d < best:
            best = d
            row[0] = p
            row[1] = sa
            row[2] = sb
            swap = m != sa
            for k in range(6):
                wit[k] = w6[(k + 3) % 6] if swap else w6[k]
    return best
