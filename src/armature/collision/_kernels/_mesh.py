"""Exact checks of non-convex meshes: their triangles, culled by a two-level sphere tree.

A non-convex mesh is its closed triangle surface and what it encloses. Its hull (a
conservative stand-in) culls first, in ``_scene``; where the hull is within reach this
module decides: the distance of the surface is the smallest over its triangles (each a
three-vertex ``HULL`` for GJK, posed by the mesh's world pose), with groups of triangles
and triangles skipped by bounding spheres; and, since two shapes whose surfaces stay apart
may still be one inside the other, a point of each is tested against the other (by ray
parity against a closed mesh, by GJK against a convex shape).

Mesh arrays (part of the packed scene): ``tri_i`` (N, 3) int ``(HULL, first vertex, 3)``,
``tri_f`` (N, 4) zeros, ``tri_b`` (N, 4) each triangle's bounding sphere in its mesh's
frame, ``grp`` (G, 2) int ``(first triangle, count)``, ``grp_b`` (G, 4) each group's sphere,
``sh_m`` (S, 3) int ``(first group, group count, closed)`` per shape (count 0: convex;
closed 1 where every edge joins two faces, so the mesh encloses a solid).
"""

import math

import numpy as np
from numba import njit

from armature.collision._kernels._gjk import BOX, CYLINDER, HULL, POINT, SEGMENT, gjk2

__all__ = ["gap", "mesh_distance", "mesh_within", "mesh_within_bare", "mesh_work"]

_OPTS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
_BARE = {**_OPTS, "_nrt": False}  # allocates nothing: no reference counting (see _scene)
_MAX_GROUP = 16  # triangles per group at most (``_pack._GROUP``)
_STACK = 512  # node pairs a tree search keeps waiting at most
_PROBES = 8  # hull vertices a containment test tries against the other's cover
_INLINE = {"inline": "always", "boundscheck": False, "error_model": "numpy"}
# [m] a triangle and a box closer than this to touching are left to GJK (its tolerance)
_SAT_TOL = 1e-9
_SAT_TINY = 1e-12  # [m^2] a separating axis this short (an edge parallel to an axis) is none

# an irrational-ish ray direction for parity: unlikely to graze an edge or a vertex
_RX = 0.5773502691896258
_RY = 0.5773472691896258
_RZ = 0.5773532691896258
_RN = math.sqrt(_RX * _RX + _RY * _RY + _RZ * _RZ)
RAY_X = _RX / _RN
RAY_Y = _RY / _RN
RAY_Z = _RZ / _RN


@njit(**_INLINE)
def _to_local(T, t, x, y, z):
    # world point into the frame of pose T[t]: R^T (p - o)
    dx = x - T[t, 0, 3]
    dy = y - T[t, 1, 3]
    dz = z - T[t, 2, 3]
    return (
        T[t, 0, 0] * dx + T[t, 1, 0] * dy + T[t, 2, 0] * dz,
        T[t, 0, 1] * dx + T[t, 1, 1] * dy + T[t, 2, 1] * dz,
        T[t, 0, 2] * dx + T[t, 1, 2] * dy + T[t, 2, 2] * dz,
    )


@njit(**_INLINE)
def _to_world(T, t, x, y, z):
    return (
        T[t, 0, 0] * x + T[t, 0, 1] * y + T[t, 0, 2] * z + T[t, 0, 3],
        T[t, 1, 0] * x + T[t, 1, 1] * y + T[t, 1, 2] * z + T[t, 1, 3],
        T[t, 2, 0] * x + T[t, 2, 1] * y + T[t, 2, 2] * z + T[t, 2, 3],
    )


@njit(**_INLINE)
def _sph(b, i, x, y, z):
    # distance from a point to sphere b[i] (<0 inside)
    dx = x - b[i, 0]
    dy = y - b[i, 1]
    dz = z - b[i, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) - b[i, 3]


@njit(**_INLINE)
def gap(x, sh_i, sh_f, W_sh, c_sh, sh_b, wx, wy, wz, r):
    """A lower bound of the distance from the sphere (w, r) (world) to shape x.

    Exact for a box, a cylinder, a sphere or a capsule x (closed forms, swept radius
    included); x's bounding sphere otherwise.
    """
    kind = sh_i[x, 0]
    if kind == BOX or kind == CYLINDER or kind <= SEGMENT:
        lx, ly, lz = _to_local(W_sh, x, wx, wy, wz)
        if kind == BOX:
            ex = max(abs(lx) - sh_f[x, 1], 0.0)
            ey = max(abs(ly) - sh_f[x, 2], 0.0)
            ez = max(abs(lz) - sh_f[x, 3], 0.0)
            return math.sqrt(ex * ex + ey * ey + ez * ez) - sh_f[x, 0] - r
        if kind == CYLINDER:
            er = max(math.sqrt(lx * lx + ly * ly) - sh_f[x, 1], 0.0)
            ez = max(abs(lz) - sh_f[x, 2], 0.0)
            return math.sqrt(er * er + ez * ez) - sh_f[x, 0] - r
        h = sh_f[x, 1] if kind == SEGMENT else 0.0
        ez = max(abs(lz) - h, 0.0)
        return math.sqrt(lx * lx + ly * ly + ez * ez) - sh_f[x, 0] - r
    dx = wx - c_sh[x, 0]
    dy = wy - c_sh[x, 1]
    dz = wz - c_sh[x, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) - sh_b[x, 3] - r


@njit(**_BARE)
def inside_mesh(m, W_sh, verts, tri_i, tri_b, grp, grp_b, sh_m, px, py, pz):
    """Whether world point p is inside closed mesh shape m, by the parity of a ray's hits."""
    lx, ly, lz = _to_local(W_sh, m, px, py, pz)
    hits = 0
    for g in range(sh_m[m, 0], sh_m[m, 0] + sh_m[m, 1]):
        # the ray misses a group whose sphere it does not cross
        cx = grp_b[g, 0] - lx
        cy = grp_b[g, 1] - ly
        cz = grp_b[g, 2] - lz
        along = cx * RAY_X + cy * RAY_Y + cz * RAY_Z
        r = grp_b[g, 3]
        cc = cx * cx + cy * cy + cz * cz
        if cc - along * along > r * r or (along < -r and cc > r * r):
            continue
        for t in range(grp[g, 0], grp[g, 0] + grp[g, 1]):
            v0 = tri_i[t, 1]
            ax, ay, az = verts[v0, 0], verts[v0, 1], verts[v0, 2]
            e1x = verts[v0 + 1, 0] - ax
            e1y = verts[v0 + 1, 1] - ay
            e1z = verts[v0 + 1, 2] - az
            e2x = verts[v0 + 2, 0] - ax
            e2y = verts[v0 + 2, 1] - ay
            e2z = verts[v0 + 2, 2] - az
            hx = RAY_Y * e2z - RAY_Z * e2y
            hy = RAY_Z * e2x - RAY_X * e2z
            hz = RAY_X * e2y - RAY_Y * e2x
            det = e1x * hx + e1y * hy + e1z * hz
            if abs(det) < 1e-300:
                continue
            inv = 1.0 / det
            sx = lx - ax
            sy = ly - ay
            sz = lz - az
            u = inv * (sx * hx + sy * hy + sz * hz)
            if u < 0.0 or u > 1.0:
                continue
            qx = sy * e1z - sz * e1y
            qy = sz * e1x - sx * e1z
            qz = sx * e1y - sy * e1x
            w = inv * (RAY_X * qx + RAY_Y * qy + RAY_Z * qz)
            if w < 0.0 or u + w > 1.0:
                continue
            if inv * (e2x * qx + e2y * qy + e2z * qz) > 0.0:
                hits += 1
    return hits % 2 == 1


@njit(**_BARE)
def _a_point(x, sh_i, W_sh, verts, tri_i, sh_m, grp):
    # one point of shape x, in the world: a vertex for a mesh or hull, else its centre
    if sh_m[x, 1] > 0:
        v = tri_i[grp[sh_m[x, 0], 0], 1]
        return _to_world(W_sh, x, verts[v, 0], verts[v, 1], verts[v, 2])
    if sh_i[x, 0] == HULL:
        v = sh_i[x, 1]
        return _to_world(W_sh, x, verts[v, 0], verts[v, 1], verts[v, 2])
    return W_sh[x, 0, 3], W_sh[x, 1, 3], W_sh[x, 2, 3]


@njit(**_INLINE)
def _probe():
    # a point shape for GJK (rows of Ik, F, T), posed where it is to be tested
    probe_i = np.zeros((1, 3), dtype=np.int64)
    probe_i[0, 0] = POINT
    probe_T = np.zeros((1, 3, 4))
    probe_T[0, 0, 0] = 1.0
    probe_T[0, 1, 1] = 1.0
    probe_T[0, 2, 2] = 1.0
    return probe_i, np.zeros((1, 4)), probe_T


@njit(**_INLINE)
def mesh_work():
    """Work arrays of :func:`mesh_within_bare`: triangle corners, the trees' stack, a probe."""
    return np.empty((3, 3)), np.empty((3, 3)), np.empty((_STACK, 2), dtype=np.int64), _probe()


@njit(**_BARE)
def _in_convex(x, sh_i, sh_f, W_sh, verts, px, py, pz, W, lam, wit, pw):
    # whether a world point is inside convex shape x (GJK of the point probe pw)
    probe_i, probe_f, probe_T = pw
    probe_T[0, 0, 3] = px
    probe_T[0, 1, 3] = py
    probe_T[0, 2, 3] = pz
    # the probe's row as an int64, not a literal 0: a literal argument makes numba compile
    # gjk2 once more for it (its shape rows are int64 everywhere else)
    o = np.int64(0)
    d = gjk2(probe_i, probe_f, o, probe_T, o, sh_i, sh_f, x, W_sh, x, verts, 0.0, False, W,
             lam, wit)  # fmt: skip
    return d <= 0.0


@njit(**_INLINE)
def mesh_distance(m, x, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp, grp_b,
                  sh_m, margin, want_distance, bound, W, lam, wit, cv, sh_c, cv_w,
                  covered):  # fmt: skip
    """Distance [m] between mesh shape m and shape x (convex or a mesh), exactly.

    Without ``want_distance`` it stops at the first triangle within ``margin`` (returning
    its distance) and otherwise returns a value above ``margin``. With it, triangles whose
    spheres are farther than ``bound`` (the best distance known elsewhere) are skipped, so
    the result is exact when below ``bound``. One inside the other is distance 0. The
    witness points of the closest triangle are in ``wit``. With ``covered``, groups and
    triangles that reach no sphere of the other shape's cover are skipped (the covers
    ``cv``, ``sh_c`` posed into ``cv_w``; see ``mesh_within``).
    """
    # bool(): one compile, not one per literal value of the flags (see _gjk.gjk2)
    return _mesh_distance(m, x, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp,
                          grp_b, sh_m, margin, bool(want_distance), bound, W, lam, wit, cv,
                          sh_c, cv_w, bool(covered))  # fmt: skip


@njit(**_OPTS)
def _mesh_distance(m, x, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp, grp_b,
                   sh_m, margin, want_distance, bound, W, lam, wit, cv, sh_c, cv_w,
                   covered):  # fmt: skip
    # mesh_distance's body (its flags plain bools)
    limit = margin if not want_distance else bound
    best = np.inf
    bw = np.empty(6)
    xm = sh_m[x, 1] > 0
    xc = covered and sh_c[x, 1] > 0  # x's cover culls m's groups and triangles
    # x's bounding sphere in m's frame
    cx, cy, cz = _to_local(W_sh, m, c_sh[x, 0], c_sh[x, 1], c_sh[x, 2])
    rx = sh_b[x, 3]
    if xm:
        best = _mesh_mesh(m, x, tri_i, tri_f, tri_b, grp, grp_b, sh_m, W_sh, c_sh, sh_b, verts,
                          margin, want_distance, limit, W, lam, wit, cv, sh_c, cv_w,
                          covered)  # fmt: skip
        for k in range(6):
            bw[k] = wit[k]
        if not want_distance and best <= margin:
            return best
    for g in range(sh_m[m, 0], sh_m[m, 0] + sh_m[m, 1] if not xm else sh_m[m, 0]):
        if _sph(grp_b, g, cx, cy, cz) - rx > min(limit, best):
            continue
        gx, gy, gz = _to_world(W_sh, m, grp_b[g, 0], grp_b[g, 1], grp_b[g, 2])
        if gap(x, sh_i, sh_f, W_sh, c_sh, sh_b, gx, gy, gz, grp_b[g, 3]) > min(limit, best):
            continue
        if xc and not _near_cover(cv, sh_c, cv_w, x, gx, gy, gz, grp_b[g, 3] + limit):
            continue
        for t in range(grp[g, 0], grp[g, 0] + grp[g, 1]):
            if _sph(tri_b, t, cx, cy, cz) - rx > min(limit, best):
                continue
            tx, ty, tz = _to_world(W_sh, m, tri_b[t, 0], tri_b[t, 1], tri_b[t, 2])
            if gap(x, sh_i, sh_f, W_sh, c_sh, sh_b, tx, ty, tz, tri_b[t, 3]) > min(limit, best):
                continue
            if xc and not _near_cover(cv, sh_c, cv_w, x, tx, ty, tz, tri_b[t, 3] + limit):
                continue
            d = gjk2(tri_i, tri_f, t, W_sh, m, sh_i, sh_f, x, W_sh, x, verts, margin,
                     want_distance, W, lam, wit)  # fmt: skip
            if not want_distance and d <= margin:
                return d
            if d < best:
                best = d
                for k in range(6):
                    bw[k] = wit[k]
    for k in range(6):
        wit[k] = bw[k]
    if best > 0.0 and _holds(m, x, sh_i, sh_f, W_sh, verts, tri_i, tri_b, grp, grp_b, sh_m, W,
                             lam, wit, _probe(), cv, sh_c, cv_w, covered):  # fmt: skip
        return 0.0
    return best


@njit(**_INLINE)
def _in_cover(cv, sh_c, cv_w, sh_m, x, px, py, pz):
    # whether a world point may be inside shape x: in a sphere of its posed cover, which
    # holds its solid; or x has no cover, or is a mesh that is not closed (its cover holds
    # its hull, and a ray's parity is all that defines its inside)
    if sh_c[x, 1] == 0 or (sh_m[x, 1] > 0 and sh_m[x, 2] == 0):
        return True
    for j in range(sh_c[x, 0], sh_c[x, 0] + sh_c[x, 1]):
        dx = px - cv_w[j, 0]
        dy = py - cv_w[j, 1]
        dz = pz - cv_w[j, 2]
        if dx * dx + dy * dy + dz * dz <= cv[j, 3] * cv[j, 3]:
            return True
    return False


@njit(**_BARE)
def _pokes_out(cv, sh_c, cv_w, sh_m, m, x, sh_i, W_sh, verts):
    # whether shape x is known not to lie inside shape m: some of x's hull vertices (points
    # of x; up to _PROBES of them, spread over the hull) in no sphere of m's posed cover,
    # which holds m's solid (a closed mesh's, or a hull's). A call: inlined at both of its
    # sites it cost the first compile seconds
    if sh_c[m, 1] == 0 or (sh_m[m, 1] > 0 and sh_m[m, 2] == 0) or sh_i[x, 0] != HULL:
        return False
    v0 = sh_i[x, 1]
    nv = sh_i[x, 2]
    stride = max(nv // _PROBES, 1)
    for v in range(v0, v0 + nv, stride):
        px, py, pz = _to_world(W_sh, x, verts[v, 0], verts[v, 1], verts[v, 2])
        if not _in_cover(cv, sh_c, cv_w, sh_m, m, px, py, pz):
            return True
    return False


@njit(**_BARE)
def _holds(m, x, sh_i, sh_f, W_sh, verts, tri_i, tri_b, grp, grp_b, sh_m, W, lam, wit, pw, cv,
           sh_c, cv_w, covered):  # fmt: skip
    # surfaces apart: whether one still holds the other (a point of each inside the other);
    # the point goes into both witnesses. With ``covered`` (the covers posed), a shape with
    # a point in no sphere of the other's cover is not inside it: no ray's parity over every
    # group of triangles (measured on the UR5's planned paths: ~2.7 us a mesh pair found
    # apart, one point tried; a few hull vertices tried, as one alone was often in a cover
    # of the other, ~2.5 us more a pair on its random configurations)
    xm = sh_m[x, 1] > 0
    inner = False
    if not (covered and _pokes_out(cv, sh_c, cv_w, sh_m, m, x, sh_i, W_sh, verts)):
        px, py, pz = _a_point(x, sh_i, W_sh, verts, tri_i, sh_m, grp)
        inner = (not covered or _in_cover(cv, sh_c, cv_w, sh_m, m, px, py, pz)) and inside_mesh(
            m, W_sh, verts, tri_i, tri_b, grp, grp_b, sh_m, px, py, pz
        )
    if not inner and not (covered and _pokes_out(cv, sh_c, cv_w, sh_m, x, m, sh_i, W_sh, verts)):
        px, py, pz = _a_point(m, sh_i, W_sh, verts, tri_i, sh_m, grp)
        if covered and not _in_cover(cv, sh_c, cv_w, sh_m, x, px, py, pz):
            inner = False
        elif xm:
            inner = inside_mesh(x, W_sh, verts, tri_i, tri_b, grp, grp_b, sh_m, px, py, pz)
        else:
            inner = _in_convex(x, sh_i, sh_f, W_sh, verts, px, py, pz, W, lam, wit, pw)
    if inner:
        wit[0] = px
        wit[1] = py
        wit[2] = pz
        wit[3] = px
        wit[4] = py
        wit[5] = pz
    return inner


@njit(**_INLINE)
def _near_cover(cv, sh_c, cv_w, x, wx, wy, wz, r):
    # whether the sphere (w, r) reaches a sphere of x's cover
    for j in range(sh_c[x, 0], sh_c[x, 0] + sh_c[x, 1]):
        dx = wx - cv_w[j, 0]
        dy = wy - cv_w[j, 1]
        dz = wz - cv_w[j, 2]
        rr = r + cv[j, 3]
        if dx * dx + dy * dy + dz * dz <= rr * rr:
            return True
    return False


@njit(**_INLINE)
def _node_gap(a, m, x, xc, margin, sh_i, sh_f, W_sh, c_sh, sh_b, cv, sh_c, cv_w, nd_b):
    # a lower bound of the distance from node a's sphere (mesh m) to the convex shape x, or
    # inf where x's cover (xc: it has one) is farther than margin from that sphere
    ax, ay, az = _to_world(W_sh, m, nd_b[a, 0], nd_b[a, 1], nd_b[a, 2])
    ra = nd_b[a, 3]
    g = gap(x, sh_i, sh_f, W_sh, c_sh, sh_b, ax, ay, az, ra)
    if g <= margin and xc and not _near_cover(cv, sh_c, cv_w, x, ax, ay, az, ra + margin):
        return np.inf
    return g


@njit(**_INLINE)
def _rel_row(W_sh, m, x, i):
    # row i of the pose of m's frame in x's: (R_x^T R_m)[i, :] and (R_x^T (t_m - t_x))[i]
    return (W_sh[x, 0, i] * W_sh[m, 0, 0] + W_sh[x, 1, i] * W_sh[m, 1, 0]
            + W_sh[x, 2, i] * W_sh[m, 2, 0],
            W_sh[x, 0, i] * W_sh[m, 0, 1] + W_sh[x, 1, i] * W_sh[m, 1, 1]
            + W_sh[x, 2, i] * W_sh[m, 2, 1],
            W_sh[x, 0, i] * W_sh[m, 0, 2] + W_sh[x, 1, i] * W_sh[m, 1, 2]
            + W_sh[x, 2, i] * W_sh[m, 2, 2],
            W_sh[x, 0, i] * (W_sh[m, 0, 3] - W_sh[x, 0, 3])
            + W_sh[x, 1, i] * (W_sh[m, 1, 3] - W_sh[x, 1, 3])
            + W_sh[x, 2, i] * (W_sh[m, 2, 3] - W_sh[x, 2, 3]))  # fmt: skip


@njit(**_INLINE)
def _offset(nd_b, a, b, k, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz):
    # node a's point at columns k..k+2 (mesh m's frame) taken into x's frame by (r, o),
    # less node b's (mesh x): a sphere's centre (k = 0) or a box's (k = 4)
    cx = nd_b[a, k]
    cy = nd_b[a, k + 1]
    cz = nd_b[a, k + 2]
    return (r00 * cx + r01 * cy + r02 * cz + ox - nd_b[b, k],
            r10 * cx + r11 * cy + r12 * cz + oy - nd_b[b, k + 1],
            r20 * cx + r21 * cy + r22 * cz + oz - nd_b[b, k + 2])  # fmt: skip


@njit(**_INLINE)
def _nodes_gap(a, b, nd_b, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz):
    # the gap between node a's sphere (mesh m, its centre taken into x's frame by r, o) and
    # node b's (mesh x)
    dx, dy, dz = _offset(nd_b, a, b, 0, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz)
    return math.sqrt(dx * dx + dy * dy + dz * dz) - nd_b[a, 3] - nd_b[b, 3]


@njit(**_INLINE)
def _axis_in(nd_b, a, i, r00, r01, r02, r10, r11, r12, r20, r21, r22, b):
    # node a's box axis i (mesh m's frame) taken into x's frame by r, then into the axes
    # of node b's box (mesh x): its three components there
    u0 = nd_b[a, 7 + 3 * i]
    u1 = nd_b[a, 8 + 3 * i]
    u2 = nd_b[a, 9 + 3 * i]
    w0 = r00 * u0 + r01 * u1 + r02 * u2
    w1 = r10 * u0 + r11 * u1 + r12 * u2
    w2 = r20 * u0 + r21 * u1 + r22 * u2
    return (nd_b[b, 7] * w0 + nd_b[b, 8] * w1 + nd_b[b, 9] * w2,
            nd_b[b, 10] * w0 + nd_b[b, 11] * w1 + nd_b[b, 12] * w2,
            nd_b[b, 13] * w0 + nd_b[b, 14] * w1 + nd_b[b, 15] * w2)  # fmt: skip


@njit(**_BARE)
def _boxes_gap(a, b, nd_b, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz):
    """A lower bound [m] of the distance between two nodes' boxes: their widest face-axis gap.

    Node a of mesh m ((r, o): m's pose in x's frame), node b of mesh x (``_boxes``). A gap
    along a unit axis is a lower bound of the distance (<= 0: the axes part nothing). The
    nine edge-edge axes are left out: on the UR5's planned paths they left 18% fewer node
    pairs to search, for more than twice a test's arithmetic.
    """
    tx, ty, tz = _offset(nd_b, a, b, 4, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz)
    t0 = nd_b[b, 7] * tx + nd_b[b, 8] * ty + nd_b[b, 9] * tz
    t1 = nd_b[b, 10] * tx + nd_b[b, 11] * ty + nd_b[b, 12] * tz
    t2 = nd_b[b, 13] * tx + nd_b[b, 14] * ty + nd_b[b, 15] * tz
    c00, c10, c20 = _axis_in(nd_b, a, 0, r00, r01, r02, r10, r11, r12, r20, r21, r22, b)
    c01, c11, c21 = _axis_in(nd_b, a, 1, r00, r01, r02, r10, r11, r12, r20, r21, r22, b)
    c02, c12, c22 = _axis_in(nd_b, a, 2, r00, r01, r02, r10, r11, r12, r20, r21, r22, b)
    ea0 = nd_b[a, 16]
    ea1 = nd_b[a, 17]
    ea2 = nd_b[a, 18]
    eb0 = nd_b[b, 16]
    eb1 = nd_b[b, 17]
    eb2 = nd_b[b, 18]
    # |C| padded: round-off in the rotation never parts boxes that touch
    a00 = abs(c00) + 1e-12
    a01 = abs(c01) + 1e-12
    a02 = abs(c02) + 1e-12
    a10 = abs(c10) + 1e-12
    a11 = abs(c11) + 1e-12
    a12 = abs(c12) + 1e-12
    a20 = abs(c20) + 1e-12
    a21 = abs(c21) + 1e-12
    a22 = abs(c22) + 1e-12
    g = abs(t0) - (eb0 + ea0 * a00 + ea1 * a01 + ea2 * a02)
    g = max(g, abs(t1) - (eb1 + ea0 * a10 + ea1 * a11 + ea2 * a12))
    g = max(g, abs(t2) - (eb2 + ea0 * a20 + ea1 * a21 + ea2 * a22))
    g = max(g, abs(c00 * t0 + c10 * t1 + c20 * t2) - (ea0 + eb0 * a00 + eb1 * a10 + eb2 * a20))
    g = max(g, abs(c01 * t0 + c11 * t1 + c21 * t2) - (ea1 + eb0 * a01 + eb1 * a11 + eb2 * a21))
    return max(g, abs(c02 * t0 + c12 * t1 + c22 * t2) - (ea2 + eb0 * a02 + eb1 * a12 + eb2 * a22))


@njit(**_OPTS)
def mesh_within(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp,
                grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam, wit):  # fmt: skip
    """``mesh_distance(...) <= margin`` by the meshes' binary sphere trees and covers.

    :func:`mesh_within_bare` with its work arrays allocated here.
    """
    got = mesh_within_bare(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f,
                           tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam,
                           wit, mesh_work())  # fmt: skip
    if got < 0:
        return _fallback(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b,
                         grp, grp_b, sh_m, cv, sh_c, cv_w, W, lam, wit)  # fmt: skip
    return got == 1


@njit(**_BARE)
def mesh_within_bare(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b,
                     grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam, wit,
                     mw):  # fmt: skip
    """1 where mesh m and shape x are within margin, 0 where not; -1: the stack ran out.

    On -1 ``_fallback``'s group search decides (never for the trees ``_pack`` builds).

    m is a mesh; x a convex shape or a mesh. The trees (``nd_i``, ``nd_b``, ``sh_n``) are
    descended together; a node whose sphere is farther than margin from the other's node
    (or, for a convex x, from x itself by its closed form, and from x's cover) holds no
    contact, nor do two meshes' nodes whose boxes a face axis parts (:func:`_boxes_gap`).
    Leaves decide by their triangles (edge crossings, or GJK). Then, as
    ``mesh_distance``, one shape inside the other counts as contact. m's cover and x's,
    where x has one, must be posed (``cv_w``; ``_scene``'s culls pose them). ``mw``: the work of
    :func:`mesh_work`.
    """
    A3, B3, stack, pw = mw
    xm = sh_n[x, 1] > 0
    xc = sh_c[x, 1] > 0
    # nodes are tested as they are pushed, and of two children the nearer is searched first
    # (pushed last): a contact, where there is one, is found sooner; where there is none the
    # same node pairs are visited, in another order
    ra0 = sh_n[m, 0]
    rb0 = sh_n[x, 0]
    if not xm:
        # a box at margin 0: its triangles by separating axes, in its frame (B3 the rotation)
        sat = margin == 0.0 and sh_i[x, 0] == BOX and sh_f[x, 0] == 0.0
        ox = 0.0
        oy = 0.0
        oz = 0.0
        if sat:
            for i in range(3):
                o = 0.0
                for j in range(3):
                    B3[i, j] = (W_sh[x, 0, i] * W_sh[m, 0, j] + W_sh[x, 1, i] * W_sh[m, 1, j]
                                + W_sh[x, 2, i] * W_sh[m, 2, j])  # fmt: skip
                    o += W_sh[x, j, i] * (W_sh[m, j, 3] - W_sh[x, j, 3])
                if i == 0:
                    ox = o
                elif i == 1:
                    oy = o
                else:
                    oz = o
        if _node_gap(ra0, m, x, xc, margin, sh_i, sh_f, W_sh, c_sh, sh_b, cv, sh_c, cv_w,
                     nd_b) <= margin:  # fmt: skip
            stack[0, 0] = ra0
            n = 1
        else:
            n = 0
        while n > 0:
            n -= 1
            a = stack[n, 0]
            if nd_i[a, 2] < 0:
                for t in range(nd_i[a, 0], nd_i[a, 0] + nd_i[a, 1]):
                    if sat:
                        c = _tri_box(t, tri_i, verts, B3, ox, oy, oz, sh_f[x, 1], sh_f[x, 2],
                                     sh_f[x, 3])  # fmt: skip
                        if c == 1:
                            return 1
                        if c == 0:
                            continue
                    d = gjk2(tri_i, tri_f, t, W_sh, m, sh_i, sh_f, x, W_sh, x, verts, margin,
                             False, W, lam, wit)  # fmt: skip
                    if d <= margin:
                        return 1
                continue
            c1 = a + 1
            c2 = nd_i[a, 2]
            g1 = _node_gap(c1, m, x, xc, margin, sh_i, sh_f, W_sh, c_sh, sh_b, cv, sh_c, cv_w,
                           nd_b)  # fmt: skip
            g2 = _node_gap(c2, m, x, xc, margin, sh_i, sh_f, W_sh, c_sh, sh_b, cv, sh_c, cv_w,
                           nd_b)  # fmt: skip
            if n + 2 > stack.shape[0]:
                return -1
            if g1 < g2:
                c1, c2 = c2, c1
                g1, g2 = g2, g1
            if g1 <= margin:
                stack[n, 0] = c1
                n += 1
            if g2 <= margin:
                stack[n, 0] = c2
                n += 1
    else:
        # m's node centres into x's frame (x's are there already): one transform a node
        r00, r01, r02, ox = _rel_row(W_sh, m, x, 0)
        r10, r11, r12, oy = _rel_row(W_sh, m, x, 1)
        r20, r21, r22, oz = _rel_row(W_sh, m, x, 2)
        if (_nodes_gap(ra0, rb0, nd_b, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy, oz)
                <= margin and _boxes_gap(ra0, rb0, nd_b, r00, r01, r02, r10, r11, r12, r20, r21,
                                         r22, ox, oy, oz) <= margin):  # fmt: skip
            stack[0, 0] = ra0
            stack[0, 1] = rb0
            n = 1
        else:
            n = 0
        while n > 0:
            n -= 1
            a = stack[n, 0]
            b = stack[n, 1]
            leaf_a = nd_i[a, 2] < 0
            leaf_b = nd_i[b, 2] < 0
            if leaf_a and leaf_b:
                for t in range(nd_i[a, 0], nd_i[a, 0] + nd_i[a, 1]):
                    for u in range(nd_i[b, 0], nd_i[b, 0] + nd_i[b, 1]):
                        if margin == 0.0:
                            c = _tri_tri(t, m, u, x, tri_i, W_sh, verts, A3, B3)
                            if c == 1:
                                return 1
                            if c == 0:
                                continue
                        d = gjk2(tri_i, tri_f, t, W_sh, m, tri_i, tri_f, u, W_sh, x, verts,
                                 margin, False, W, lam, wit)  # fmt: skip
                        if d <= margin:
                            return 1
                continue
            if n + 2 > stack.shape[0]:
                return -1
            if leaf_b or (not leaf_a and nd_b[a, 3] >= nd_b[b, 3]):
                # descend the larger sphere
                a1, b1, a2, b2 = a + 1, b, nd_i[a, 2], b
            else:
                a1, b1, a2, b2 = a, b + 1, a, nd_i[b, 2]
            g1 = _nodes_gap(a1, b1, nd_b, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy,
                            oz)  # fmt: skip
            g2 = _nodes_gap(a2, b2, nd_b, r00, r01, r02, r10, r11, r12, r20, r21, r22, ox, oy,
                            oz)  # fmt: skip
            # where the spheres meet, the boxes (thin on flat patches) may part the nodes
            if g1 <= margin and _boxes_gap(a1, b1, nd_b, r00, r01, r02, r10, r11, r12, r20, r21,
                                           r22, ox, oy, oz) > margin:  # fmt: skip
                g1 = np.inf
            if g2 <= margin and _boxes_gap(a2, b2, nd_b, r00, r01, r02, r10, r11, r12, r20, r21,
                                           r22, ox, oy, oz) > margin:  # fmt: skip
                g2 = np.inf
            if g1 < g2:
                a1, b1, a2, b2 = a2, b2, a1, b1
                g1, g2 = g2, g1
            if g1 <= margin:
                stack[n, 0] = a1
                stack[n, 1] = b1
                n += 1
            if g2 <= margin:
                stack[n, 0] = a2
                stack[n, 1] = b2
                n += 1
    # np.bool_: a literal flag would compile _holds once more for its Literal[bool] type
    if _holds(m, x, sh_i, sh_f, W_sh, verts, tri_i, tri_b, grp, grp_b, sh_m, W, lam, wit, pw, cv,
              sh_c, cv_w, np.bool_(True)):  # fmt: skip
        return 1
    return 0


@njit(**_OPTS)
def _fallback(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp,
              grp_b, sh_m, cv, sh_c, cv_w, W, lam, wit):  # fmt: skip
    # the trees' stack is full (never for the trees _pack builds): the group search decides
    d = mesh_distance(m, x, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp,
                      grp_b, sh_m, margin, False, np.inf, W, lam, wit, cv, sh_c, cv_w,
                      True)  # fmt: skip
    return d <= margin


@njit(**_INLINE)
def _seg_tri(px, py, pz, qx, qy, qz, A):
    # whether segment p-q crosses triangle A (3, 3) (Moller-Trumbore with t in [0, 1])
    dx = qx - px
    dy = qy - py
    dz = qz - pz
    e1x = A[1, 0] - A[0, 0]
    e1y = A[1, 1] - A[0, 1]
    e1z = A[1, 2] - A[0, 2]
    e2x = A[2, 0] - A[0, 0]
    e2y = A[2, 1] - A[0, 1]
    e2z = A[2, 2] - A[0, 2]
    hx = dy * e2z - dz * e2y
    hy = dz * e2x - dx * e2z
    hz = dx * e2y - dy * e2x
    det = e1x * hx + e1y * hy + e1z * hz
    if abs(det) < 1e-300:
        return False
    inv = 1.0 / det
    sx = px - A[0, 0]
    sy = py - A[0, 1]
    sz = pz - A[0, 2]
    u = inv * (sx * hx + sy * hy + sz * hz)
    if u < 0.0 or u > 1.0:
        return False
    cx = sy * e1z - sz * e1y
    cy = sz * e1x - sx * e1z
    cz = sx * e1y - sy * e1x
    v = inv * (dx * cx + dy * cy + dz * cz)
    if v < 0.0 or u + v > 1.0:
        return False
    t = inv * (e2x * cx + e2y * cy + e2z * cz)
    return 0.0 <= t <= 1.0


@njit(**_INLINE)
def _axis_gap(ax, ay, az, p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z, hx, hy, hz):
    # the gap between a triangle (corners p, box frame) and the centred box (half extents
    # h) along axis a, over |a| (the gap along the unit axis); -inf for a degenerate axis
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n <= _SAT_TINY:
        return -np.inf
    d0 = ax * p0x + ay * p0y + az * p0z
    d1 = ax * p1x + ay * p1y + az * p1z
    d2 = ax * p2x + ay * p2y + az * p2z
    r = hx * abs(ax) + hy * abs(ay) + hz * abs(az)
    return max(min(d0, d1, d2) - r, -r - max(d0, d1, d2)) / n


@njit(**_INLINE)
def _tri_box(t, tri_i, verts, M, ox, oy, oz, hx, hy, hz):
    """1: triangle t and a box touch; 0: they are apart; -1: within round-off, undecided.

    The triangle's vertices are taken into the box's frame by rotation M (3, 3) and offset
    o; the box is centred there with half extents h. Separating axes (Akenine-Möller): the
    box's three faces, the triangle's plane and the nine crosses of its edges with the
    box's axes, exact for two convex polytopes; decided only beyond ``_SAT_TOL`` of
    touching, and never "touch" where an axis was degenerate (an edge parallel to an axis).
    """
    a0 = tri_i[t, 1]
    p0x = M[0, 0] * verts[a0, 0] + M[0, 1] * verts[a0, 1] + M[0, 2] * verts[a0, 2] + ox
    p0y = M[1, 0] * verts[a0, 0] + M[1, 1] * verts[a0, 1] + M[1, 2] * verts[a0, 2] + oy
    p0z = M[2, 0] * verts[a0, 0] + M[2, 1] * verts[a0, 1] + M[2, 2] * verts[a0, 2] + oz
    a1 = a0 + 1
    p1x = M[0, 0] * verts[a1, 0] + M[0, 1] * verts[a1, 1] + M[0, 2] * verts[a1, 2] + ox
    p1y = M[1, 0] * verts[a1, 0] + M[1, 1] * verts[a1, 1] + M[1, 2] * verts[a1, 2] + oy
    p1z = M[2, 0] * verts[a1, 0] + M[2, 1] * verts[a1, 1] + M[2, 2] * verts[a1, 2] + oz
    a2 = a0 + 2
    p2x = M[0, 0] * verts[a2, 0] + M[0, 1] * verts[a2, 1] + M[0, 2] * verts[a2, 2] + ox
    p2y = M[1, 0] * verts[a2, 0] + M[1, 1] * verts[a2, 1] + M[1, 2] * verts[a2, 2] + oy
    p2z = M[2, 0] * verts[a2, 0] + M[2, 1] * verts[a2, 1] + M[2, 2] * verts[a2, 2] + oz
    # the box's faces
    sep = max(min(p0x, p1x, p2x) - hx, -hx - max(p0x, p1x, p2x))
    sep = max(sep, min(p0y, p1y, p2y) - hy, -hy - max(p0y, p1y, p2y))
    sep = max(sep, min(p0z, p1z, p2z) - hz, -hz - max(p0z, p1z, p2z))
    if sep > _SAT_TOL:
        return 0
    e0x, e0y, e0z = p1x - p0x, p1y - p0y, p1z - p0z
    e1x, e1y, e1z = p2x - p1x, p2y - p1y, p2z - p1z
    e2x, e2y, e2z = p0x - p2x, p0y - p2y, p0z - p2z
    g = _axis_gap(e0y * e1z - e0z * e1y, e0z * e1x - e0x * e1z, e0x * e1y - e0y * e1x,
                  p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z, hx, hy, hz)  # fmt: skip
    degenerate = g == -np.inf
    sep = max(sep, g)
    for k in range(3):
        ex, ey, ez = (e0x, e0y, e0z) if k == 0 else ((e1x, e1y, e1z) if k == 1 else
                                                       (e2x, e2y, e2z))  # fmt: skip
        # e x (1, 0, 0), e x (0, 1, 0), e x (0, 0, 1)
        for ax, ay, az in ((0.0, ez, -ey), (-ez, 0.0, ex), (ey, -ex, 0.0)):
            g = _axis_gap(ax, ay, az, p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z, hx, hy, hz)
            degenerate |= g == -np.inf
            sep = max(sep, g)
    if sep > _SAT_TOL:
        return 0
    if sep < -_SAT_TOL and not degenerate:
        return 1
    return -1


@njit(**_BARE)
def _tri_tri(t, m, u, x, tri_i, W_sh, verts, A, B):
    """1: triangles t (of m) and u (of x) touch; 0: they do not; -1: coplanar, undecided.

    A, B (3, 3) are work arrays (the triangles' world corners).
    """
    a0 = tri_i[t, 1]
    b0 = tri_i[u, 1]
    for k in range(3):
        A[k, 0], A[k, 1], A[k, 2] = _to_world(W_sh, m, verts[a0 + k, 0], verts[a0 + k, 1],
                                              verts[a0 + k, 2])  # fmt: skip
        B[k, 0], B[k, 1], B[k, 2] = _to_world(W_sh, x, verts[b0 + k, 0], verts[b0 + k, 1],
                                              verts[b0 + k, 2])  # fmt: skip
    # coplanar (or degenerate): leave it to GJK
    nx = (A[1, 1] - A[0, 1]) * (A[2, 2] - A[0, 2]) - (A[1, 2] - A[0, 2]) * (A[2, 1] - A[0, 1])
    ny = (A[1, 2] - A[0, 2]) * (A[2, 0] - A[0, 0]) - (A[1, 0] - A[0, 0]) * (A[2, 2] - A[0, 2])
    nz = (A[1, 0] - A[0, 0]) * (A[2, 1] - A[0, 1]) - (A[1, 1] - A[0, 1]) * (A[2, 0] - A[0, 0])
    nn = math.sqrt(nx * nx + ny * ny + nz * nz)
    if nn <= 1e-300:
        return -1
    flat = True
    above = 0
    below = 0
    for k in range(3):
        dist = nx * (B[k, 0] - A[0, 0]) + ny * (B[k, 1] - A[0, 1]) + nz * (B[k, 2] - A[0, 2])
        if abs(dist) > 1e-12 * nn:
            flat = False
            if dist > 0.0:
                above += 1
            else:
                below += 1
    if flat:
        return -1
    if above == 3 or below == 3:
        return 0  # B wholly on one side of A's plane: no edge of either crosses the other
    # and A against B's plane, likewise
    mx = (B[1, 1] - B[0, 1]) * (B[2, 2] - B[0, 2]) - (B[1, 2] - B[0, 2]) * (B[2, 1] - B[0, 1])
    my = (B[1, 2] - B[0, 2]) * (B[2, 0] - B[0, 0]) - (B[1, 0] - B[0, 0]) * (B[2, 2] - B[0, 2])
    mz = (B[1, 0] - B[0, 0]) * (B[2, 1] - B[0, 1]) - (B[1, 1] - B[0, 1]) * (B[2, 0] - B[0, 0])
    mm = math.sqrt(mx * mx + my * my + mz * mz)
    if mm > 1e-300:
        above = 0
        below = 0
        for k in range(3):
            dist = mx * (A[k, 0] - B[0, 0]) + my * (A[k, 1] - B[0, 1]) + mz * (A[k, 2] - B[0, 2])
            if dist > 1e-12 * mm:
                above += 1
            elif dist < -1e-12 * mm:
                below += 1
        if above == 3 or below == 3:
            return 0
    for k in range(3):
        j = (k + 1) % 3
        if _seg_tri(B[k, 0], B[k, 1], B[k, 2], B[j, 0], B[j, 1], B[j, 2], A):
            return 1
        if _seg_tri(A[k, 0], A[k, 1], A[k, 2], A[j, 0], A[j, 1], A[j, 2], B):
            return 1
    return 0


@njit(**_OPTS)
def _mesh_mesh(m, x, tri_i, tri_f, tri_b, grp, grp_b, sh_m, W_sh, c_sh, sh_b, verts, margin,
               want_distance, limit, W, lam, wit, cv, sh_c, cv_w, covered):  # fmt: skip
    # surface distance of two meshes: the groups of each near the other's bounding sphere,
    # then group pairs, then triangle pairs, culled by spheres
    best = np.inf
    bw = np.empty(6)
    xc = covered and sh_c[x, 1] > 0  # each shape's groups and triangles culled by the other's
    mc = covered and sh_c[m, 1] > 0
    g0, ng = sh_m[m, 0], sh_m[m, 1]
    h0, nh = sh_m[x, 0], sh_m[x, 1]
    hc = np.empty((nh, 3))  # x's groups near m, their centres in the world
    hi = np.empty(nh, dtype=np.int64)
    n_h = 0
    for h in range(nh):
        wx, wy, wz = _to_world(W_sh, x, grp_b[h0 + h, 0], grp_b[h0 + h, 1], grp_b[h0 + h, 2])
        dx = wx - c_sh[m, 0]
        dy = wy - c_sh[m, 1]
        dz = wz - c_sh[m, 2]
        if math.sqrt(dx * dx + dy * dy + dz * dz) - grp_b[h0 + h, 3] - sh_b[m, 3] > limit:
            continue
        if mc and not _near_cover(cv, sh_c, cv_w, m, wx, wy, wz, grp_b[h0 + h, 3] + limit):
            continue
        hc[n_h, 0] = wx
        hc[n_h, 1] = wy
        hc[n_h, 2] = wz
        hi[n_h] = h
        n_h += 1
    uc = np.empty((_MAX_GROUP, 3))
    u_ok = np.empty(_MAX_GROUP, dtype=np.bool_)
    A3 = np.empty((3, 3))
    B3 = np.empty((3, 3))
    for g in range(g0, g0 + ng):
        gx, gy, gz = _to_world(W_sh, m, grp_b[g, 0], grp_b[g, 1], grp_b[g, 2])
        rg = grp_b[g, 3]
        ex = gx - c_sh[x, 0]
        ey = gy - c_sh[x, 1]
        ez = gz - c_sh[x, 2]
        if math.sqrt(ex * ex + ey * ey + ez * ez) - rg - sh_b[x, 3] > min(limit, best):
            continue
        if xc and not _near_cover(cv, sh_c, cv_w, x, gx, gy, gz, rg + limit):
            continue
        for j in range(n_h):
            h = hi[j]
            dx = gx - hc[j, 0]
            dy = gy - hc[j, 1]
            dz = gz - hc[j, 2]
            rh = grp_b[h0 + h, 3]
            if math.sqrt(dx * dx + dy * dy + dz * dz) - rg - rh > min(limit, best):
                continue
            u0, nu = grp[h0 + h, 0], grp[h0 + h, 1]
            for k in range(nu):
                ux, uy, uz = tri_b[u0 + k, 0], tri_b[u0 + k, 1], tri_b[u0 + k, 2]
                uc[k, 0], uc[k, 1], uc[k, 2] = _to_world(W_sh, x, ux, uy, uz)
                u_ok[k] = not mc or _near_cover(cv, sh_c, cv_w, m, uc[k, 0], uc[k, 1],
                                                uc[k, 2], tri_b[u0 + k, 3] + limit)  # fmt: skip
            for t in range(grp[g, 0], grp[g, 0] + grp[g, 1]):
                tx, ty, tz = _to_world(W_sh, m, tri_b[t, 0], tri_b[t, 1], tri_b[t, 2])
                rt = tri_b[t, 3]
                if xc and not _near_cover(cv, sh_c, cv_w, x, tx, ty, tz, rt + limit):
                    continue
                ex = tx - hc[j, 0]
                ey = ty - hc[j, 1]
                ez = tz - hc[j, 2]
                if math.sqrt(ex * ex + ey * ey + ez * ez) - rt - rh > min(limit, best):
                    continue
                for k in range(nu):
                    if not u_ok[k]:
                        continue
                    fx = tx - uc[k, 0]
                    fy = ty - uc[k, 1]
                    fz = tz - uc[k, 2]
                    u = u0 + k
                    if math.sqrt(fx * fx + fy * fy + fz * fz) - rt - tri_b[u, 3] > min(limit, best):
                        continue
                    if not want_distance and margin == 0.0:
                        # contact only: two triangles touch iff an edge of one crosses the
                        # other (or they are coplanar: GJK below decides those)
                        c = _tri_tri(t, m, u, x, tri_i, W_sh, verts, A3, B3)
                        if c == 1:
                            return 0.0
                        if c == 0:
                            continue
                    d = gjk2(tri_i, tri_f, t, W_sh, m, tri_i, tri_f, u, W_sh, x, verts, margin,
                             want_distance, W, lam, wit)  # fmt: skip
                    if not want_distance and d <= margin:
                        return d
                    if d < best:
                        best = d
                        for q in range(6):
                            bw[q] = wit[q]
    for q in range(6):
        wit[q] = bw[q]
    return best
