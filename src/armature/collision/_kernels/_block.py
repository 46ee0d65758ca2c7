"""Block checks: ``LANES`` configurations at once, structure-of-arrays over the lanes.

After VAMP (Thomason et al. 2024): a block of configurations is posed together (FK of the
tree, then each robot shape's bounding centre, each quantity an array over the lanes, so
the compiler vectorises the lane loops). A near phase then tests every checked pair in
all lanes at once: the objects' bounding spheres, or for a world object of one box,
cylinder or capsule the robot object's ball against its closed form (``_lanes.ball_near``:
a table's bounding sphere holds most links). Each pair near in a lane is decided there,
the pairs most often in contact first (a contact ends the lane), by the proxies' closed
forms (``_lanes``: a hull's bounding capsule, boxes' axes; a proxy posed in a lane the
first time a pair of its shape passes the bounding spheres there) and by spheres:

* apart, when the outer spheres (covers holding the solids, ``_cover``) of one shape are
  all farther than the margin from the other's (or from a primitive, in closed form):
  exact, the covers hold the shapes;
* within the margin, when spheres inside the shapes (or a sphere inside one and a
  primitive) are: exact, the spheres lie inside the shapes.

A lane that leaves some shape pairs undecided gets the poses of those pairs' objects and
shapes written into the pack's work arrays (:func:`_load_rows`, as ``_scene.pose_robot``
writes them) and those pairs only are checked exactly, by ``_scene``'s exact steps (GJK,
triangles): the answer is the per-configuration check's.

Measured (1000 random configurations, one core, A/B in one process): ~1.6 µs a
configuration (Panda) and ~2.6 µs (UR5), against ~1.8 and ~2.9 before the plane
rotations of the FK, the proxies posed per lane, the open rows' poses only and the
pairs' order by contacts. Of the Panda's: the block's FK and centres ~0.4 µs, the near
phase ~0.2, the lanes' culls and spheres ~0.55, GJK of the pairs left open ~0.4 (323
shape pairs of 1000 configurations, three quarters of them apart). The FK's lane loops
vectorised since (see ``_fk_block``): the Panda's check 13% faster again, the UR5's 6%
(4000 random configurations, A/B in one process).

Block arrays (``B``, see ``Pack.block_args``): ``b_sph`` (K, 4) each shape's outer spheres,
then its inner ones (its owner's frame: a link's, or the world); ``b_sh`` (S, 3) int
``(first, outer count, inner count)`` (a sphere primitive is its own outer and inner
sphere; primitives of other kinds have none: their closed forms are used); ``b_so`` (S,)
int the object of each shape.
"""

import math

import numpy as np
from numba import njit

from armature.collision._kernels._gjk import BOX, CYLINDER, SEGMENT, gjk
from armature.collision._kernels._lanes import ball_near, box_apart, capsules_apart
from armature.collision._kernels._mesh import mesh_work
from armature.collision._kernels._scene import (
    _BARE,
    _INLINE,
    _LATER,
    _OPTS,
    FREE,
    HIT,
    _pose_cover,
    _triangle_stage,
)

__all__ = ["FREE", "HIT", "LANES", "check_block", "decided", "sincos"]

LANES = 8  # two AVX2 vectors of float64 per lane loop
_APART = 0
_NEAR = 2  # not decided by spheres: the exact check decides


# sin and cos by Cody-Waite reduction to [-pi/4, pi/4] and fdlibm's kernel polynomials:
# branch-free over the lanes, so the compiler vectorises them (libm's are one call per
# value: most of the block's FK). Error ~1e-16 absolute for |x| < 1e5 (the reduction's
# three parts of pi/2), libm beyond.
_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00  # the first 33 bits of pi/2: k * _PIO2_1 is exact
_PIO2_2 = 6.07710050630396597660e-11  # the next 33
_PIO2_3 = 2.02226624879595063154e-21  # the rest
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(**_BARE)
def sincos(v, cs, sn):
    """The cosine and sine of every entry of v (n,) [rad] into cs and sn (n,), to ~1e-16."""
    for k in range(v.shape[0]):
        x = v[k]
        kf = math.floor(x * _TWO_OVER_PI + 0.5)
        y = ((x - kf * _PIO2_1) - kf * _PIO2_2) - kf * _PIO2_3
        z = y * y
        s = y + y * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
        c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
        q = np.int64(kf) & 3
        odd = (q & 1) != 0
        sv = c if odd else s
        cv = s if odd else c
        sn[k] = -sv if (q & 2) != 0 else sv
        cs[k] = -cv if ((q + 1) & 2) != 0 else cv
    for k in range(v.shape[0]):
        if not abs(v[k]) < 1e5:  # a far or non-finite angle: libm's reduction
            cs[k] = math.cos(v[k])
            sn[k] = math.sin(v[k])


@njit(**_INLINE)
def _coordinate_axis(ux, uy, uz):
    # j when the unit axis (ux, uy, uz) is +-e_j exactly, else -1
    if ux == 0.0 and uy == 0.0:
        return 2
    if uy == 0.0 and uz == 0.0:
        return 0
    if ux == 0.0 and uz == 0.0:
        return 1
    return -1


@njit(**_INLINE)
def _fk_block(tree_p, tree_T, tree_c, tree_a, qidx, mult, offset, T_wr, Qb, F, v, cs, sn):
    # every segment's world pose (T_wr applied at the roots), F (segments, 12, LANES). The
    # lanes' count read from F, not the constant: a loop of a known 8 trips is unrolled
    # before the vectoriser sees it, and the unrolled code stays scalar (measured: the
    # block's FK 28% faster, the Panda's whole block check 13%). Only here: read so in
    # the other lane loops it gained nothing measurable, and their vector and scalar
    # copies cost 8-13 s more of the planner's first compile (an empty cache)
    nl = F.shape[2]
    for i in range(tree_p.shape[0]):
        p = tree_p[i]
        if p < 0:
            for a in range(3):
                for b in range(4):
                    acc = T_wr[a, 3] if b == 3 else 0.0
                    for c in range(3):
                        acc += T_wr[a, c] * tree_T[i, c, b]
                    for k in range(nl):
                        F[i, 4 * a + b, k] = acc
        else:
            for a in range(3):
                for b in range(4):
                    t0 = tree_T[i, 0, b]
                    t1 = tree_T[i, 1, b]
                    t2 = tree_T[i, 2, b]
                    w = 1.0 if b == 3 else 0.0
                    e = 4 * a
                    for k in range(nl):
                        F[i, e + b, k] = (F[p, e, k] * t0 + F[p, e + 1, k] * t1
                                          + F[p, e + 2, k] * t2 + w * F[p, e + 3, k])  # fmt: skip
        cd = tree_c[i]
        if cd == 0:
            continue
        j = qidx[i]
        m = mult[i] if j >= 0 else 0.0
        jj = max(j, 0)
        for k in range(nl):
            v[k] = offset[i] + m * Qb[jj, k]
        ux = tree_a[i, 0]
        uy = tree_a[i, 1]
        uz = tree_a[i, 2]
        if cd == 1:
            sincos(v, cs, sn)
            j = _coordinate_axis(ux, uy, uz)
            if j >= 0:
                # about +-axis j: a plane rotation of the other two columns (the general
                # form's with its zero terms left out, to round-off: a third of the flops)
                ca = (j + 1) % 3
                cb = (j + 2) % 3
                sg = ux + uy + uz  # the axis' sign
                for a in range(3):
                    e = 4 * a
                    for k in range(nl):
                        s = sg * sn[k]
                        xa = F[i, e + ca, k]
                        xb = F[i, e + cb, k]
                        F[i, e + ca, k] = xa * cs[k] + xb * s
                        F[i, e + cb, k] = xb * cs[k] - xa * s
                continue
            for a in range(3):
                e = 4 * a
                for k in range(nl):
                    c = cs[k]
                    s = sn[k]
                    t = 1.0 - c
                    x0 = F[i, e, k]
                    x1 = F[i, e + 1, k]
                    x2 = F[i, e + 2, k]
                    F[i, e, k] = (x0 * (c + ux * ux * t) + x1 * (uy * ux * t + uz * s)
                                  + x2 * (uz * ux * t - uy * s))  # fmt: skip
                    F[i, e + 1, k] = (x0 * (ux * uy * t - uz * s) + x1 * (c + uy * uy * t)
                                      + x2 * (uz * uy * t + ux * s))  # fmt: skip
                    F[i, e + 2, k] = (x0 * (ux * uz * t + uy * s) + x1 * (uy * uz * t - ux * s)
                                      + x2 * (c + uz * uz * t))  # fmt: skip
        else:
            for a in range(3):
                e = 4 * a
                for k in range(nl):
                    F[i, e + 3, k] += v[k] * (F[i, e, k] * ux + F[i, e + 1, k] * uy
                                              + F[i, e + 2, k] * uz)  # fmt: skip


@njit(**_INLINE)
def _to_obj(Wo, o, k, n_robot, x, y, z):
    # world point (x, y, z) in object o's frame, lane k (a world object's frame is the world)
    if o >= n_robot:
        return x, y, z
    dx = x - Wo[o, 3, k]
    dy = y - Wo[o, 7, k]
    dz = z - Wo[o, 11, k]
    return (Wo[o, 0, k] * dx + Wo[o, 4, k] * dy + Wo[o, 8, k] * dz,
            Wo[o, 1, k] * dx + Wo[o, 5, k] * dy + Wo[o, 9, k] * dz,
            Wo[o, 2, k] * dx + Wo[o, 6, k] * dy + Wo[o, 10, k] * dz)  # fmt: skip


@njit(**_INLINE)
def _to_world(Wo, o, k, n_robot, x, y, z):
    if o >= n_robot:
        return x, y, z
    return (Wo[o, 0, k] * x + Wo[o, 1, k] * y + Wo[o, 2, k] * z + Wo[o, 3, k],
            Wo[o, 4, k] * x + Wo[o, 5, k] * y + Wo[o, 6, k] * z + Wo[o, 7, k],
            Wo[o, 8, k] * x + Wo[o, 9, k] * y + Wo[o, 10, k] * z + Wo[o, 11, k])  # fmt: skip


@njit(**_INLINE)
def _closed(kind):
    # the kinds the spheres meet in closed form (``_gap_near``)
    return kind == BOX or kind == CYLINDER or kind == SEGMENT


@njit(**_INLINE)
def _near_ball(i0, n, b_sph, b_T, cx, cy, cz, rc, out):
    # the spheres of i0.. within rc of the point c (their owner's frame), into out; count.
    # Counted first over the columns b_T (4, K) (a loop the compiler vectorises): most
    # calls find none
    m = 0
    for i in range(i0, i0 + n):
        r = b_T[3, i] + rc
        dx = b_T[0, i] - cx
        dy = b_T[1, i] - cy
        dz = b_T[2, i] - cz
        m += dx * dx + dy * dy + dz * dz <= r * r
    if m == 0:
        return 0
    m = 0
    for i in range(i0, i0 + n):
        r = b_sph[i, 3] + rc
        dx = b_sph[i, 0] - cx
        dy = b_sph[i, 1] - cy
        dz = b_sph[i, 2] - cz
        if dx * dx + dy * dy + dz * dz <= r * r:
            out[m] = i
            m += 1
    return m


@njit(**_BARE)
def _spheres_near(ia, na, ib, nb, sa, oa, sb, ob, b_sph, b_T, sh_b, Wo, Cs, k, n_robot, margin,
                  ca, cb, wb):  # fmt: skip
    # whether some sphere of ia.. (shape sa) is within margin of some sphere of ib.. (sb) in
    # lane k: only spheres within reach of the other's bounding sphere can be (either side),
    # found in their own frames (constants); b's posed into the columns wb (4, K), so that
    # each sphere of a meets them in a loop the compiler vectorises
    xa, ya, za = _to_obj(Wo, oa, k, n_robot, Cs[sb, 0, k], Cs[sb, 1, k], Cs[sb, 2, k])
    ra = sh_b[sb, 3] + margin
    if _near_ball(ia, na, b_sph, b_T, xa, ya, za, ra, ca) == 0:
        return False
    x, y, z = _to_obj(Wo, ob, k, n_robot, Cs[sa, 0, k], Cs[sa, 1, k], Cs[sa, 2, k])
    mb = _near_ball(ib, nb, b_sph, b_T, x, y, z, sh_b[sa, 3] + margin, cb)
    if mb == 0:
        return False
    for w in range(mb):
        j = cb[w]
        wb[0, w], wb[1, w], wb[2, w] = _to_world(Wo, ob, k, n_robot, b_sph[j, 0], b_sph[j, 1],
                                                 b_sph[j, 2])  # fmt: skip
        wb[3, w] = b_sph[j, 3] + margin
    for i in range(ia, ia + na):
        r = b_sph[i, 3] + ra
        dx = b_sph[i, 0] - xa
        dy = b_sph[i, 1] - ya
        dz = b_sph[i, 2] - za
        if dx * dx + dy * dy + dz * dz > r * r:
            continue  # sphere i is clear of b's bounding sphere
        x, y, z = _to_world(Wo, oa, k, n_robot, b_sph[i, 0], b_sph[i, 1], b_sph[i, 2])
        ri = b_sph[i, 3]
        got = 0
        for w in range(mb):
            r = ri + wb[3, w]
            dx = x - wb[0, w]
            dy = y - wb[1, w]
            dz = z - wb[2, w]
            got += dx * dx + dy * dy + dz * dz <= r * r
        if got:
            return True
    return False


@njit(**_INLINE)
def _rel(Wo, o, Ps, x, k, n_robot, a, b):
    # entry (a, b) of shape x's pose inverted times object o's (the world's: identity),
    # lane k: the transform from o's frame into x's
    acc = 0.0
    for e in range(3):
        if o >= n_robot:
            w = (1.0 if e == b else 0.0) if b < 3 else -Ps[x, 4 * e + 3, k]
        elif b < 3:
            w = Wo[o, 4 * e + b, k]
        else:
            w = Wo[o, 4 * e + 3, k] - Ps[x, 4 * e + 3, k]
        acc += Ps[x, 4 * e + a, k] * w
    return acc


@njit(**_BARE)
def _gap_near(i0, n, oc, x, b_T, sh_f, kind, Wo, Ps, k, n_robot, margin):
    # whether some sphere i0.. (of a shape of object oc) is within margin of primitive x
    # (box, cylinder, capsule) in lane k, by the closed forms of ``_mesh.gap``: every sphere
    # counted, in x's frame by one composed transform, a loop over the columns b_T the
    # compiler vectorises (a bounding-sphere prefilter first was the dearer: most spheres
    # of a link are within a table's bounding sphere)
    m00 = _rel(Wo, oc, Ps, x, k, n_robot, 0, 0)
    m01 = _rel(Wo, oc, Ps, x, k, n_robot, 0, 1)
    m02 = _rel(Wo, oc, Ps, x, k, n_robot, 0, 2)
    m03 = _rel(Wo, oc, Ps, x, k, n_robot, 0, 3)
    m10 = _rel(Wo, oc, Ps, x, k, n_robot, 1, 0)
    m11 = _rel(Wo, oc, Ps, x, k, n_robot, 1, 1)
    m12 = _rel(Wo, oc, Ps, x, k, n_robot, 1, 2)
    m13 = _rel(Wo, oc, Ps, x, k, n_robot, 1, 3)
    m20 = _rel(Wo, oc, Ps, x, k, n_robot, 2, 0)
    m21 = _rel(Wo, oc, Ps, x, k, n_robot, 2, 1)
    m22 = _rel(Wo, oc, Ps, x, k, n_robot, 2, 2)
    m23 = _rel(Wo, oc, Ps, x, k, n_robot, 2, 3)
    rx = sh_f[x, 0] + margin
    p1 = sh_f[x, 1]
    p2 = sh_f[x, 2]
    p3 = sh_f[x, 3]
    got = 0
    if kind == BOX:
        for i in range(i0, i0 + n):
            cx = b_T[0, i]
            cy = b_T[1, i]
            cz = b_T[2, i]
            ex = max(abs(m00 * cx + m01 * cy + m02 * cz + m03) - p1, 0.0)
            ey = max(abs(m10 * cx + m11 * cy + m12 * cz + m13) - p2, 0.0)
            ez = max(abs(m20 * cx + m21 * cy + m22 * cz + m23) - p3, 0.0)
            r = b_T[3, i] + rx
            got += ex * ex + ey * ey + ez * ez <= r * r
    elif kind == CYLINDER:
        for i in range(i0, i0 + n):
            cx = b_T[0, i]
            cy = b_T[1, i]
            cz = b_T[2, i]
            lx = m00 * cx + m01 * cy + m02 * cz + m03
            ly = m10 * cx + m11 * cy + m12 * cz + m13
            ex = max(math.sqrt(lx * lx + ly * ly) - p1, 0.0)
            ez = max(abs(m20 * cx + m21 * cy + m22 * cz + m23) - p2, 0.0)
            r = b_T[3, i] + rx
            got += ex * ex + ez * ez <= r * r
    else:  # a segment of half length p1
        for i in range(i0, i0 + n):
            cx = b_T[0, i]
            cy = b_T[1, i]
            cz = b_T[2, i]
            ex = m00 * cx + m01 * cy + m02 * cz + m03
            ey = m10 * cx + m11 * cy + m12 * cz + m13
            ez = max(abs(m20 * cx + m21 * cy + m22 * cz + m23) - p1, 0.0)
            r = b_T[3, i] + rx
            got += ex * ex + ey * ey + ez * ez <= r * r
    return got > 0


@njit(**_BARE)
def _decide(sa, oa, sb, ob, k, n_robot, margin, sh_i, sh_b, sh_f, b_sph, b_T, b_sh, Wo, Cs, Ps, ca,
            cb, wb):  # fmt: skip
    """Shapes sa and sb in lane k: ``_APART``, ``HIT`` (by spheres inside them) or ``_NEAR``."""
    na = b_sh[sa, 1]
    nb = b_sh[sb, 1]
    # a primitive's closed form where one has them (tighter than its spheres), else spheres
    if na > 0 and _closed(sh_i[sb, 0]):
        c, oc, x = sa, oa, sb
    elif nb > 0 and _closed(sh_i[sa, 0]):
        c, oc, x = sb, ob, sa
    elif na > 0 and nb > 0:
        if not _spheres_near(b_sh[sa, 0], na, b_sh[sb, 0], nb, sa, oa, sb, ob, b_sph, b_T, sh_b, Wo,
                             Cs, k, n_robot, margin, ca, cb, wb):  # fmt: skip
            return _APART
        ia = b_sh[sa, 2]
        ib = b_sh[sb, 2]
        if ia > 0 and ib > 0 and _spheres_near(b_sh[sa, 0] + na, ia, b_sh[sb, 0] + nb, ib, sa,
                                               oa, sb, ob, b_sph, b_T, sh_b, Wo, Cs, k, n_robot,
                                               margin, ca, cb, wb):  # fmt: skip
            return HIT
        return _NEAR
    else:
        return _NEAR  # no spheres against a hull without a cover (flat) or two primitives
    kind = sh_i[x, 0]
    if not _gap_near(b_sh[c, 0], b_sh[c, 1], oc, x, b_T, sh_f, kind, Wo, Ps, k, n_robot, margin):
        return _APART
    i0 = b_sh[c, 0] + b_sh[c, 1]
    if b_sh[c, 2] > 0 and _gap_near(i0, b_sh[c, 2], oc, x, b_T, sh_f, kind, Wo, Ps, k, n_robot,
                                    margin):  # fmt: skip
        return HIT
    return _NEAR


@njit(**_BARE)
def _gjk_within(sh_i, sh_f, W_sh, sa, sb, verts, margin, W, lam, wit):
    # GJK compiled once here (it is inlined where it is called otherwise)
    return gjk(sh_i, sh_f, W_sh, sa, sh_i, sh_f, W_sh, sb, verts, margin, False, W, lam,
               wit) <= margin  # fmt: skip


@njit(**_BARE)
def _exact_pairs(S, mg, rows, n, hit, W, lam, wit, later):
    """GJK on the shape pairs ``rows[:n]`` (pair, shape a, shape b) the spheres left open.

    Pair p is a contact within ``mg[p]`` [m] (see :func:`_spheres_phase`).

    The spheres (``_decide``) ran the culls of ``_scene._convex_stage`` on these (bounding
    spheres, proxies, covers, spheres inside), so only its exact steps are left: GJK
    within the margin is a contact, or for a non-convex mesh's hull a deferral to the
    triangles (its covers posed for them, as the culls would have). Returns
    ``later.shape[0] + 1`` at a contact (``hit`` set), else the number of rows deferred
    into ``later``, or -1 when ``later`` is too short.
    """
    (_, _, _, _, _, _, _, _, _, _, sh_i, sh_f, _, _, sh_x, _, _, _, verts, pairs, _, _, W_ob,
     W_sh, _, _, _, _, _, _, _, _, _, cv, sh_c, cv_w, cv_t, tick, _, _, _) = S  # fmt: skip
    tick[0] += 1  # the covers posed by an earlier check are stale
    t = tick[0]
    found = later.shape[0] + 1
    n_later = 0
    for q in range(n):
        p = rows[q, 0]
        sa = rows[q, 1]
        sb = rows[q, 2]
        if not _gjk_within(sh_i, sh_f, W_sh, sa, sb, verts, mg[p], W, lam, wit):
            continue
        if sh_x[sa] != 0 or sh_x[sb] != 0:
            if n_later == later.shape[0]:
                return -1
            _pose_cover(sa, pairs[p, 0], t, W_ob, cv, sh_c, cv_w, cv_t)
            _pose_cover(sb, pairs[p, 1], t, W_ob, cv, sh_c, cv_w, cv_t)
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


@njit(**_BARE)
def _spheres_phase(S, B, Q, k0, mg, work):
    """One block's lanes from row k0 posed and decided by spheres (no allocation: bare).

    Sets ``lane_hit[k]`` (lane k decided in contact) and ``rows[k, :n_open[k]]``, the
    pairs the spheres left open in lane k (none: lane k is free); see :func:`_work`.
    ``mg`` (P,) [m] is each checked pair's margin: the same for all in a plain check; the
    planner's lifted checks give each pair its own (``_plan._certified``).
    """
    (F, Wo, Co, Cs, Px, Qb, v, cs, sn, near, lane_hit, n_open, rows, ca, cb, wb, px_at, order,
     hits) = work  # fmt: skip
    (tree_p, tree_T, tree_c, tree_a, qidx, mult, offset, T_wr, ob_i, ob_b, sh_i, sh_f, sh_T,
     sh_b, _, px_i, px_f, px_T, _, pairs, n_robot, _, _, W_sh, _, _, _, _, _, _, _, _, _, _, _,
     _, _, _, _, _, _) = S  # fmt: skip
    b_sph, b_T, b_sh, b_so = B
    n = min(LANES, Q.shape[0] - k0)
    for k in range(LANES):
        row = k0 + (k if k < n else 0)  # spare lanes repeat the first (answers unused)
        for j in range(Q.shape[1]):
            Qb[j, k] = Q[row, j]
    _fk_block(tree_p, tree_T, tree_c, tree_a, qidx, mult, offset, T_wr, Qb, F, v, cs, sn)
    for o in range(n_robot):
        seg = ob_i[o, 0]
        for e in range(12):
            if seg >= 0:
                for k in range(LANES):
                    Wo[o, e, k] = F[seg, e, k]
            else:
                for k in range(LANES):
                    Wo[o, e, k] = T_wr[e // 4, e % 4]
        x = ob_b[o, 0]
        y = ob_b[o, 1]
        z = ob_b[o, 2]
        for a in range(3):
            e = 4 * a
            for k in range(LANES):
                Co[o, a, k] = (Wo[o, e, k] * x + Wo[o, e + 1, k] * y + Wo[o, e + 2, k] * z
                               + Wo[o, e + 3, k])  # fmt: skip
    # every robot shape's bounding centre Cs in every lane (vectorised over the lanes); the
    # proxies' poses Px only where a shape pair passes its bounding spheres (``_pose_px``:
    # ~5 shapes a lane of the Panda's 17). A hull's own pose is needed by the exact check
    # only (``_load_rows``); the world's shapes were posed once (see _work)
    n_rs = ob_i[n_robot - 1, 1] + ob_i[n_robot - 1, 2] if n_robot > 0 else 0
    for s in range(n_rs):
        o = b_so[s]
        for a in range(3):
            e = 4 * a
            x = sh_b[s, 0]
            y = sh_b[s, 1]
            z = sh_b[s, 2]
            for k in range(LANES):
                Cs[s, a, k] = (Wo[o, e, k] * x + Wo[o, e + 1, k] * y + Wo[o, e + 2, k] * z
                               + Wo[o, e + 3, k])  # fmt: skip
    for p in range(pairs.shape[0]):
        oa = pairs[p, 0]
        ob = pairs[p, 1]
        x = ob_i[ob, 1]
        if oa < n_robot and ob >= n_robot and ob_i[ob, 2] == 1 and _closed(sh_i[x, 0]):
            # a world object of one primitive: the robot object's ball against its closed form
            ball_near(Co, oa, ob_b[oa, 3], sh_i, sh_f, W_sh, x, mg[p], near, p)
            continue
        r = ob_b[oa, 3] + ob_b[ob, 3] + mg[p]
        r2 = r * r
        for k in range(LANES):
            dx = Co[oa, 0, k] - Co[ob, 0, k]
            dy = Co[oa, 1, k] - Co[ob, 1, k]
            dz = Co[oa, 2, k] - Co[ob, 2, k]
            near[p, k] = dx * dx + dy * dy + dz * dz <= r2
    for k in range(n):
        lane_hit[k] = False
        n_open[k] = 0
        for i_p in range(pairs.shape[0]):
            p = order[i_p]
            if not near[p, k]:
                continue
            oa = pairs[p, 0]
            ob = pairs[p, 1]
            margin = mg[p]
            for sa in range(ob_i[oa, 1], ob_i[oa, 1] + ob_i[oa, 2]):
                for sb in range(ob_i[ob, 1], ob_i[ob, 1] + ob_i[ob, 2]):
                    r = sh_b[sa, 3] + sh_b[sb, 3] + margin
                    dx = Cs[sa, 0, k] - Cs[sb, 0, k]
                    dy = Cs[sa, 1, k] - Cs[sb, 1, k]
                    dz = Cs[sa, 2, k] - Cs[sb, 2, k]
                    if dx * dx + dy * dy + dz * dz > r * r:
                        continue
                    # the proxies (a hull's bounding capsule) in closed form, as _scene's
                    if sa < n_rs and px_at[sa, k] != k0:
                        _pose_px(Wo, oa, px_T, sa, Px, k, _closed(sh_i[sa, 0]))
                        px_at[sa, k] = k0
                    if sb < n_rs and px_at[sb, k] != k0:
                        _pose_px(Wo, ob, px_T, sb, Px, k, _closed(sh_i[sb, 0]))
                        px_at[sb, k] = k0
                    if box_apart(px_i, px_f, Px, k, sa, sb, margin):
                        continue
                    if capsules_apart(px_i, px_f, Px, k, sa, sb, margin):
                        continue
                    got = _decide(sa, oa, sb, ob, k, n_robot, margin, sh_i, sh_b, sh_f, b_sph,
                                  b_T, b_sh, Wo, Cs, Px, ca, cb, wb)  # fmt: skip
                    if got == HIT:
                        lane_hit[k] = True
                        hits[p] += 1
                        break
                    if got == _NEAR:
                        u = n_open[k]
                        rows[k, u, 0] = p
                        rows[k, u, 1] = sa
                        rows[k, u, 2] = sb
                        n_open[k] = u + 1
                if lane_hit[k]:
                    break
            if lane_hit[k]:
                break
    _by_hits(order, hits)


@njit(**_INLINE)
def _by_hits(order, hits):
    # the lanes scan the pairs most often in contact so far first (a contact ends a lane's
    # scan; the answer does not depend on the order): insertion sort, nearly sorted
    for i in range(1, order.shape[0]):
        p = order[i]
        j = i
        while j > 0 and hits[order[j - 1]] < hits[p]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = p


@njit(**_BARE)
def _pose_px(Wo, o, T, s, Px, k, full):
    # Px[s, :, k] = (object o's pose in lane k) * T[s]: a primitive in full where the
    # spheres meet its closed form (``_decide``), a hull's bounding capsule only the z
    # axis and origin the culls read (``_lanes``)
    for a in range(3):
        e = 4 * a
        w0 = Wo[o, e, k]
        w1 = Wo[o, e + 1, k]
        w2 = Wo[o, e + 2, k]
        if full:
            Px[s, e, k] = w0 * T[s, 0, 0] + w1 * T[s, 1, 0] + w2 * T[s, 2, 0]
            Px[s, e + 1, k] = w0 * T[s, 0, 1] + w1 * T[s, 1, 1] + w2 * T[s, 2, 1]
        Px[s, e + 2, k] = w0 * T[s, 0, 2] + w1 * T[s, 1, 2] + w2 * T[s, 2, 2]
        Px[s, e + 3, k] = w0 * T[s, 0, 3] + w1 * T[s, 1, 3] + w2 * T[s, 2, 3] + Wo[o, e + 3, k]


@njit(**_INLINE)
def _compose_lane(W_ob, o, T, s, out):
    # out[s] = W_ob[o] * T[s], both (3, 4), in the order of the lanes' (pose_cols)
    for a in range(3):
        for b in range(4):
            acc = (W_ob[o, a, 0] * T[s, 0, b] + W_ob[o, a, 1] * T[s, 1, b]
                   + W_ob[o, a, 2] * T[s, 2, b])  # fmt: skip
            if b == 3:
                acc += W_ob[o, a, 3]
            out[s, a, b] = acc


@njit(**_BARE)
def _load_rows(S, work, k):
    """Lane k's poses of its open rows' objects and shapes into the pack's work arrays.

    As ``_scene.pose_robot`` would write them, for what the exact steps of those rows read
    (the objects' poses and centres, the shapes' poses, proxies and centres; the other
    shapes' entries are left as they were: ~3 shapes of the Panda's 17). The same
    transforms composed in another order: equal to round-off (~1e-16 m), far below the
    covers' padding and GJK's tolerance (1e-9 m).
    """
    pairs = S[19]
    sh_T = S[12]
    px_T = S[17]
    n_robot = S[20]
    W_ob = S[22]
    W_sh = S[23]
    W_px = S[24]
    c_sh = S[25]
    c_ob = S[26]
    Wo, Co, Cs = work[1], work[2], work[3]
    rows = work[12]
    for u in range(work[11][k]):
        for side in range(2):
            o = pairs[rows[k, u, 0], side]
            if o >= n_robot:
                continue  # the world's objects were posed when packed
            s = rows[k, u, 1 + side]
            for a in range(3):
                c_ob[o, a] = Co[o, a, k]
                c_sh[s, a] = Cs[s, a, k]
                for b in range(4):
                    W_ob[o, a, b] = Wo[o, 4 * a + b, k]
            _compose_lane(W_ob, o, sh_T, s, W_sh)
            _compose_lane(W_ob, o, px_T, s, W_px)


@njit(**_OPTS)
def _work(S, B):
    # a check's work arrays, shaped for the packed scene S and its spheres B
    n_robot = S[20]
    n_ob = S[8].shape[0]
    n_sh = S[10].shape[0]
    n_pairs = S[19].shape[0]
    c_ob = S[26]
    K = B[0].shape[0]
    ob_i = S[8]
    pairs = S[19]
    n_rows = 0  # shape pairs of the checked pairs: as many as a lane may leave open
    for p in range(n_pairs):
        n_rows += ob_i[pairs[p, 0], 2] * ob_i[pairs[p, 1], 2]
    Co = np.empty((n_ob, 3, LANES))
    Cs = np.empty((n_sh, 3, LANES))
    Px = np.zeros((n_sh, 12, LANES))  # zeros: columns a pose leaves unposed are never read
    W_px = S[24]
    c_sh = S[25]
    for o in range(n_robot, n_ob):  # the world's objects stay where they are
        for a in range(3):
            for k in range(LANES):
                Co[o, a, k] = c_ob[o, a]
        for s in range(S[8][o, 1], S[8][o, 1] + S[8][o, 2]):
            for a in range(3):
                for k in range(LANES):
                    Cs[s, a, k] = c_sh[s, a]
                for b in range(4):
                    for k in range(LANES):
                        Px[s, 4 * a + b, k] = W_px[s, a, b]
    return (
        np.empty((max(S[0].shape[0], 1), 12, LANES)),  # F: the tree's segments
        np.empty((max(n_robot, 1), 12, LANES)),  # Wo: the robot's objects
        Co,  # the objects' bounding centres
        Cs,  # the shapes' bounding centres
        Px,  # the proxies' poses (a primitive's: its pose), lanes last
        np.zeros((max(S[4].shape[0], 1), LANES)),  # Qb: the block's joint values
        np.empty(LANES),
        np.empty(LANES),
        np.empty(LANES),
        np.empty((max(n_pairs, 1), LANES), dtype=np.bool_),  # near: objects' spheres meet
        np.empty(LANES, dtype=np.bool_),  # lane_hit
        np.empty(LANES, dtype=np.int64),  # n_open
        np.empty((LANES, max(n_rows, 1), 3), dtype=np.int64),  # rows: open shape pairs
        np.empty(K, dtype=np.int64),
        np.empty(K, dtype=np.int64),
        np.empty((4, K)),
        np.full((n_sh, LANES), -1, dtype=np.int64),  # px_at: the block (its k0) Px is of
        np.arange(n_pairs),  # order: the lanes' scan of the pairs (see _by_hits)
        np.zeros(n_pairs, dtype=np.int64),  # hits: contacts by spheres so far, per pair
    )


@njit(**_OPTS)
def check_block(S, B, Q, margin, status):
    """Whether each row of Q (N, dof) [rad | m] has a checked pair within ``margin`` [m].

    Writes ``HIT`` or ``FREE`` into status (N,), the answers of ``_scene.check_batch``:
    lanes the spheres decide are decided exactly by them; the others by the exact check
    of the pairs the spheres left open. ``B`` is ``Pack.block_args()``.
    """
    work = _work(S, B)
    lane_hit = work[10]
    n_open = work[11]
    rows = work[12]
    mg = np.full(max(S[19].shape[0], 1), margin)
    hit = np.empty(3, dtype=np.int64)
    W = np.empty((12, 9))
    lam = np.empty(10)
    wit = np.empty(6)
    later = np.empty((_LATER, 3), dtype=np.int64)
    mw = mesh_work()
    for k0 in range(0, Q.shape[0], LANES):
        _spheres_phase(S, B, Q, k0, mg, work)
        for k in range(min(LANES, Q.shape[0] - k0)):
            if lane_hit[k]:
                status[k0 + k] = HIT
            elif n_open[k] == 0:
                status[k0 + k] = FREE
            else:
                _load_rows(S, work, k)
                while True:
                    got = _exact_pairs(S, mg, rows[k], n_open[k], hit, W, lam, wit, later)
                    if got >= 0:
                        break
                    later = np.empty((2 * later.shape[0], 3), dtype=np.int64)
                if got == 0:
                    status[k0 + k] = FREE
                elif got > later.shape[0]:
                    status[k0 + k] = HIT
                else:
                    status[k0 + k] = _triangle_stage(S, margin, hit, W, lam, wit, later, got, mw)


@njit(**_OPTS)
def decided(S, B, Q, margin):
    """The spheres' verdicts alone, per row of Q: (in contact (N,) bool, left open (N,) bool).

    A row neither in contact nor open is free. For tests and for measuring the broad phase.
    """
    work = _work(S, B)
    mg = np.full(max(S[19].shape[0], 1), margin)
    got = np.zeros(Q.shape[0], dtype=np.bool_)
    left = np.zeros(Q.shape[0], dtype=np.bool_)
    for k0 in range(0, Q.shape[0], LANES):
        _spheres_phase(S, B, Q, k0, mg, work)
        for k in range(min(LANES, Q.shape[0] - k0)):
            got[k0 + k] = work[10][k]
            left[k0 + k] = not work[10][k] and work[11][k] > 0
    return got, left
