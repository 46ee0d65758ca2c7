"""Certified edge checks by conservative advancement.

Along a straight joint-space edge ``q(s) = qa + s (qb - qa)``, ``s`` in [0, 1], no point of
a link's geometry moves faster than ``sum_j C[p, j] |qb_j - qa_j|`` per unit ``s``
relative to the other object of checked pair ``p`` (``C`` from
:func:`armature.collision._advance.rates`: for a revolute joint the farthest the pair's
moving geometry can lie from its axis, for a prismatic one its axis' length, times the
mimic multiplier; joints that move both objects of a pair rigidly together left out). So a
pair ``d`` apart at ``s`` (any lower bound of its distance serves) is at least ``margin``
apart over the next ``(d - margin) / L`` of the edge. A query takes the least of these over
the pairs and jumps there: the edge is answered for every point of it, not only at samples.

A pair's lower bound is refined only as far as the jump needs: bounding spheres, then GJK
(early exit once above what is needed, else the exact distance), for a non-convex mesh its
hull's distance and its sphere cover's, and only where those would step less than the
sampled check's ``resolution`` the triangles (:func:`._mesh.mesh_distance`). Where a
pair's clearance beyond ``margin`` is at most ``STEP_TOL`` the exact check decides the
configuration (a contact found there is the answer) and the jump is ``STEP_TOL`` of motion,
so advancement always progresses: a passage within ``STEP_TOL`` (1 µm) of ``margin``
between two such queries is the one thing it may not see.
"""

import math

import numpy as np
from numba import njit

from armature.collision._kernels._gjk import HULL, gjk, support
from armature.collision._kernels._mesh import gap, mesh_distance, mesh_within
from armature.collision._kernels._mesh_tree import tree_distance
from armature.collision._kernels._scene import HIT, _pose_cover, box_gap, check, pose_robot

__all__ = [
    "PAUSED",
    "STEP_TOL",
    "advance",
    "advance_until_clear",
    "pair_rates",
    "path_hit",
    "slab_horizon",
    "static_rate",
]

_OPTS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
_INLINE = {"inline": "always", "boundscheck": False, "error_model": "numpy"}  # see _gjk

STEP_TOL = 1e-6  # [m] clearance beyond the margin below which a query steps this much motion
_EPS = 1e-8  # [m] allowance for GJK's convergence tolerance (1e-9 relative to the distance)
_SHARE = 0.7  # a lower bound of this share of a found distance ends its refinement
_REACH = 16  # a query tries to certify at most this many sampled steps ahead

FREE_EDGE = -1.0
OUT_OF_BUDGET = -2.0
PAUSED = -3.0  # advance_until_clear's answer PAUSED - s: in the clear at s, the rest left
# queries in a row whose step nothing limited (the longest asked) before advancement
# hands the rest of an edge back to the block checks (see advance_until_clear)
_CLEAR_RUN = 2


@njit(**_OPTS)
def _cover_bound(m, om, x, ox, t, sh_i, sh_f, W_ob, W_sh, c_sh, sh_b, cv, sh_c, cv_w, cv_t):
    # a lower bound of the distance from mesh shape m (held by its cover spheres) to shape x
    # (held by its cover, else bounded by _mesh.gap: exact for primitives, its sphere else)
    _pose_cover(m, om, t, W_ob, cv, sh_c, cv_w, cv_t)
    nx = sh_c[x, 1]
    if nx > 0:
        _pose_cover(x, ox, t, W_ob, cv, sh_c, cv_w, cv_t)
    best = np.inf
    for i in range(sh_c[m, 0], sh_c[m, 0] + sh_c[m, 1]):
        if nx > 0:
            for k in range(sh_c[x, 0], sh_c[x, 0] + nx):
                dx = cv_w[i, 0] - cv_w[k, 0]
                dy = cv_w[i, 1] - cv_w[k, 1]
                dz = cv_w[i, 2] - cv_w[k, 2]
                d = math.sqrt(dx * dx + dy * dy + dz * dz) - cv[i, 3] - cv[k, 3]
                if d < best:
                    best = d
        else:
            d = gap(x, sh_i, sh_f, W_sh, c_sh, sh_b, cv_w[i, 0], cv_w[i, 1], cv_w[i, 2],
                    cv[i, 3])  # fmt: skip
            if d < best:
                best = d
    return best


@njit(**_OPTS)
def _mesh_near(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp,
               grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam, wit):  # fmt: skip
    # whether mesh m and shape x are within margin, exactly (as _scene's _mesh_within; the
    # covers posed by _cover_bound)
    if sh_c[m, 1] > 0 and (sh_m[x, 1] == 0 or sh_c[x, 1] > 0):
        return mesh_within(m, x, margin, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f,
                           tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam,
                           wit)  # fmt: skip
    d = mesh_distance(m, x, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b, grp,
                      grp_b, sh_m, margin, False, np.inf, W, lam, wit, cv, sh_c, cv_w,
                      False)  # fmt: skip
    return d <= margin


@njit(**_OPTS)
def _query(
    S,
    T,
    A,
    B,
    step,
    s_fine,
    margin,
    t,
    W,
    lam,
    w6,
    s,
    mem,
    lead,
    dq,
    wu,
    gu,
    hz,
    st,
    ou,
    reach_of,
    reach_t,
    nrm,
    has_n,
):
    """The step (in s) certified from the posed configuration, and whether a pair is near.

    Also returns the pair that limited the step. Each pair's lower bound of distance is
    refined only until it allows the step asked (``step``, shrinking as pairs limit it);
    ``near``: some pair's clearance beyond ``margin`` is at most ``STEP_TOL`` (its allowed
    step then that much motion).

    ``mem`` (4, P) carries each pair's bound along the edge: a lower bound ``mem[0]`` found
    at ``s = mem[1]``, where the pair's motion rates were ``mem[2]``, ``mem[3]`` (its A, B),
    is still a lower bound at ``s`` less the motion since (at most ``A h + B h^2 / 2``,
    ``h = s - mem[1]``): where that already allows the step, the pair costs no
    refinement; one that allows it at its static rate ``st`` (P,) costs not even its
    rates (``A``, ``B`` (P,) are written for the pairs whose rates were computed, ``ou``
    and ``reach_of`` / ``reach_t`` being :func:`_pair_rate`'s work). Pairs are taken
    from ``lead`` on (the pair that limited the last query's
    step first: the step shrinks early, so the other pairs need less refinement).

    A pair of a moving object and a fixed one that would limit the step is also bounded
    by separating planes (:func:`_slab_horizon`: only the motion toward the fixed object
    counts); ``hz`` (P,) holds the ``s`` up to which that keeps each pair clear. The planes'
    normals found are kept (``nrm`` (P, 8, 3), ``has_n`` (P,) where set): a pair that would
    need refining tries them first at the posed configuration (two supports a shape pair,
    no GJK), and one whose kept planes clear the step costs nothing more.
    """
    (_, _, _, _, _, _, _, _, ob_i, ob_b, sh_i, sh_f, _, sh_b, sh_x, px_i, px_f, _, verts, pairs,
     _, _, W_ob, W_sh, W_px, c_sh, c_ob, tri_i, tri_f, tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w,
     cv_t, _, _, _, _) = S  # fmt: skip
    near = False
    n_pairs = pairs.shape[0]
    limiting = lead
    for k in range(n_pairs):
        p = lead + k
        if p >= n_pairs:
            p -= n_pairs
        if hz[p] >= s + step:
            continue  # its separating planes keep it clear past this step
        h0 = s - mem[1, p]
        best = mem[0, p] - (mem[2, p] + 0.5 * mem[3, p] * h0) * h0
        if best >= margin + st[p] * step + STEP_TOL:
            continue  # clear past this step even at its static rate: no rate needed
        if has_n[p]:
            # the planes found earlier on this edge, moved to the posed configuration: any
            # plane between the two serves, and a normal changes little over a few steps
            H = _slab_horizon(S, T, p, dq, wu, margin, W, lam, w6, nrm, False)
            if s + H > hz[p]:
                hz[p] = s + H
            if hz[p] >= s + step:
                continue
        # pair p moves at most A h + B h^2 / 2 over a step h (its rates, computed now)
        a, b = _pair_rate(S, T, p, wu, gu, ou, reach_of, reach_t, t)
        A[p] = a
        B[p] = b
        b *= 0.5
        need = margin + (a + b * step) * step + STEP_TOL  # the clearance certifying the step
        if best < need:
            # below this the mesh's triangles are worth their cost: the cheaper bounds
            # would step less than the sampled check does
            h = min(s_fine, step)
            fine = margin + (a + b * h) * h + STEP_TOL
            oa = pairs[p, 0]
            ob = pairs[p, 1]
            dx = c_ob[oa, 0] - c_ob[ob, 0]
            dy = c_ob[oa, 1] - c_ob[ob, 1]
            dz = c_ob[oa, 2] - c_ob[ob, 2]
            best = math.sqrt(dx * dx + dy * dy + dz * dz) - ob_b[oa, 3] - ob_b[ob, 3]
            if best < need:
                best = np.inf
                for sa in range(ob_i[oa, 1], ob_i[oa, 1] + ob_i[oa, 2]):
                    for sb in range(ob_i[ob, 1], ob_i[ob, 1] + ob_i[ob, 2]):
                        lim = need if need < best else best
                        d = _shape_bound(S, sa, oa, sb, ob, lim, fine, t, W, lam, w6)
                        if d < best:
                            best = d
            mem[0, p] = best
            mem[1, p] = s
            mem[2, p] = A[p]
            mem[3, p] = B[p]
        c = best - margin
        close = c <= STEP_TOL
        if close:
            c = STEP_TOL
        if (a + b * step) * step > c:
            # the root of a h + b h^2 = c (a, b >= 0, not both 0)
            h = 2.0 * c / (a + math.sqrt(a * a + 4.0 * b * c))
            # only the motion toward a fixed object counts: moving along it, the planes
            # that separate them allow far longer steps than the speed does
            H = _slab_horizon(S, T, p, dq, wu, margin, W, lam, w6, nrm, True)
            has_n[p] = H > 0.0
            if H > 0.0:
                if s + H > hz[p]:
                    hz[p] = s + H
                close = False
                if H > h:
                    h = H
            if h < step:
                step = h
                limiting = p
        if close:
            near = True
    return step, near, limiting


@njit(**_OPTS)
def slab_horizon(S, T, p, dq, wu, margin, nrm, fresh):
    """:func:`_slab_horizon` with its own work arrays (compiled once and cached, for tests).

    ``nrm`` (p + 1, 8, 3): the planes' normals, written (``fresh``) or used.
    """
    return _slab_horizon(S, T, p, dq, wu, margin, np.empty((12, 9)), np.empty(10), np.empty(6),
                         nrm, fresh)  # fmt: skip


@njit(**_INLINE)
def _slab_horizon(S, T, p, dq, wu, margin, W, lam, w6, nrm, fresh):
    """:func:`_horizon` of pair p, given the scene's and the rates' arrays it reads.

    Not inlined (one compiled copy for its two uses in :func:`_query`: inlined, each copy
    cost ~6 s of numba's compile on an empty cache); ``bool`` so that a constant flag does
    not compile it once per literal.
    """
    ti, tf, _, pe = T
    return _horizon(S[0], S[3], S[5], S[7], S[8], S[9], S[10], S[11], S[18], S[19], S[21],
                    S[23], S[26], ti, tf, pe, p, dq, wu, margin, W, lam, w6, nrm,
                    bool(fresh))  # fmt: skip


@njit(**_OPTS, _nrt=False)  # allocates nothing: its 25 array arguments cost no refcounts
def _horizon(parent, axis, mult, T_wr, ob_i, ob_b, sh_i, sh_f, verts, pairs, frames, W_sh, c_ob,
             ti, tf, pe, p, dq, wu, margin, W, lam, w6, nrm, fresh):  # fmt: skip
    """How far along the edge (in s) pair p keeps ``margin`` by separating planes; 0: unknown.

    For a pair of a moving object and a fixed one, of convex shapes (a non-convex mesh by
    its hull, which holds it). Fixed: a scene object, a link no joint moves, or one rigid
    in the frame of the joints above both objects (in a serial chain, the nearer the base
    of a self pair), those joints moving both together: the velocities below are the moving
    object's in that frame, taken at the posed configuration. Each shape pair's
    plane through the fixed shape's closest point (GJK's witnesses give its normal n, the
    shapes' supports its gap g exactly). A point x of the moving object's bounding sphere
    (centre c, radius r) moves toward the plane at ``-(v_c . n) + r |w x n|`` per unit s
    now (v_c, w: the centre's and the link's velocities over the edge ``dq``), and that
    rate changes by at most ``2 b`` per unit s (``b <= 1.5 W A``; W: the sum of the
    joints' turns, A: of their turns times their static reaches; revolute joints only):
    the pair keeps ``margin`` while ``(-(v_c . n) + r |w x n|) h + b h^2 < g - margin``.

    Any unit n serves (g is the shapes' gap along it, from their supports): ``fresh``, n
    comes from GJK and is written to ``nrm[p, k]`` (the k-th shape pair); else ``nrm[p, k]``
    is used as it is (e.g. a normal found a few steps back).
    """
    # the moving object: the one every term of the pair moves (the joints above it, not
    # above both); the other is then rigid in the frame of the joints above both, which
    # move the two together and leave their planes as they are
    if pe[p, 1] == 0:
        return 0.0  # neither moves
    mv = ti[pe[p, 0], 1]
    for e in range(pe[p, 0] + 1, pe[p, 0] + pe[p, 1]):
        if ti[e, 1] != mv:
            return 0.0  # both move
    fx = pairs[p, 1] if pairs[p, 0] == mv else pairs[p, 0]
    if ob_i[mv, 2] * ob_i[fx, 2] > 8:
        return 0.0  # many shapes (a point cloud): one GJK each is too dear
    vx = 0.0
    vy = 0.0
    vz = 0.0
    wx = 0.0
    wy = 0.0
    wz = 0.0
    turns = 0.0
    reach = 0.0
    for e in range(pe[p, 0], pe[p, 0] + pe[p, 1]):
        if tf[e, 1] < 0.0:
            return 0.0  # a prismatic joint: not bounded here
        i = ti[e, 2]
        w = mult[i] * dq[ti[e, 3]]
        # the joint's world origin o and unit axis u (as pair_rates)
        o0 = (T_wr[0, 0] * frames[i, 0, 3] + T_wr[0, 1] * frames[i, 1, 3]
              + T_wr[0, 2] * frames[i, 2, 3] + T_wr[0, 3])  # fmt: skip
        o1 = (T_wr[1, 0] * frames[i, 0, 3] + T_wr[1, 1] * frames[i, 1, 3]
              + T_wr[1, 2] * frames[i, 2, 3] + T_wr[1, 3])  # fmt: skip
        o2 = (T_wr[2, 0] * frames[i, 0, 3] + T_wr[2, 1] * frames[i, 1, 3]
              + T_wr[2, 2] * frames[i, 2, 3] + T_wr[2, 3])  # fmt: skip
        u0 = 0.0
        u1 = 0.0
        u2 = 0.0
        for c in range(3):
            u0 += (T_wr[0, 0] * frames[i, 0, c] + T_wr[0, 1] * frames[i, 1, c]
                   + T_wr[0, 2] * frames[i, 2, c]) * axis[i, c]  # fmt: skip
            u1 += (T_wr[1, 0] * frames[i, 0, c] + T_wr[1, 1] * frames[i, 1, c]
                   + T_wr[1, 2] * frames[i, 2, c]) * axis[i, c]  # fmt: skip
            u2 += (T_wr[2, 0] * frames[i, 0, c] + T_wr[2, 1] * frames[i, 1, c]
                   + T_wr[2, 2] * frames[i, 2, c]) * axis[i, c]  # fmt: skip
        nu = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        if nu <= 0.0:
            return 0.0
        u0 /= nu
        u1 /= nu
        u2 /= nu
        x0 = c_ob[mv, 0] - o0
        x1 = c_ob[mv, 1] - o1
        x2 = c_ob[mv, 2] - o2
        vx += w * (u1 * x2 - u2 * x1)
        vy += w * (u2 * x0 - u0 * x2)
        vz += w * (u0 * x1 - u1 * x0)
        wx += w * u0
        wy += w * u1
        wz += w * u2
        turns += wu[e]
        reach += wu[e] * tf[e, 1]
    # the rate's change: joint i's term turns its axis by the joints above it and moves
    # x against o_i by those and the joints from i down, so |d/ds (v . n)| <= sum_i w_i
    # (2 W_above(i) R_i + A_from(i)) (<= 3 W A); the terms run from the object's segment
    # up (each an ancestor of the one before: checked), else 3 W A
    b = 1.5 * turns * reach
    chain = True
    for e in range(pe[p, 0] + 1, pe[p, 0] + pe[p, 1]):
        i = ti[e - 1, 2]
        while i >= 0 and i != ti[e, 2]:
            i = parent[i]
        if i < 0:
            chain = False
            break
    if chain:
        below_w = 0.0
        below_a = 0.0
        acc = 0.0
        for e in range(pe[p, 0], pe[p, 0] + pe[p, 1]):
            below_w += wu[e]
            below_a += wu[e] * tf[e, 1]
            acc += wu[e] * (2.0 * (turns - below_w) * tf[e, 1] + below_a)
        b = 0.5 * acc
    r = ob_b[mv, 3]
    H = np.inf
    k = 0
    for sa in range(ob_i[mv, 1], ob_i[mv, 1] + ob_i[mv, 2]):
        for sb in range(ob_i[fx, 1], ob_i[fx, 1] + ob_i[fx, 2]):
            if fresh:
                d = gjk(sh_i, sh_f, W_sh, sa, sh_i, sh_f, W_sh, sb, verts, 0.0, True, W, lam, w6)
                nx = w6[0] - w6[3]
                ny = w6[1] - w6[4]
                nz = w6[2] - w6[5]
                nn = math.sqrt(nx * nx + ny * ny + nz * nz)
                if d <= margin or nn <= 1e-12:
                    return 0.0
                nx /= nn
                ny /= nn
                nz /= nn
                nrm[p, k, 0] = nx
                nrm[p, k, 1] = ny
                nrm[p, k, 2] = nz
            else:
                nx = nrm[p, k, 0]
                ny = nrm[p, k, 1]
                nz = nrm[p, k, 2]
            k += 1
            # the gap along n from the cores' supports: exact for this n, however GJK's
            # witnesses were rounded
            support(sh_i, sh_f, sa, W_sh, sa, verts, -nx, -ny, -nz, W, 10, -1)
            support(sh_i, sh_f, sb, W_sh, sb, verts, nx, ny, nz, W, 11, -1)
            g = (nx * (W[10, 0] - W[11, 0]) + ny * (W[10, 1] - W[11, 1])
                 + nz * (W[10, 2] - W[11, 2]) - sh_f[sa, 0] - sh_f[sb, 0])  # fmt: skip
            c = g - margin - STEP_TOL
            if c <= 0.0:
                return 0.0
            # toward the plane: the centre's approach and the sphere's turn about it
            cx = wy * nz - wz * ny
            cy = wz * nx - wx * nz
            cz = wx * ny - wy * nx
            a = -(vx * nx + vy * ny + vz * nz) + r * math.sqrt(cx * cx + cy * cy + cz * cz)
            if b > 0.0:
                disc = math.sqrt(a * a + 4.0 * b * c)
                h = (disc - a) / (2.0 * b) if a <= 0.0 else 2.0 * c / (a + disc)
            elif a > 0.0:
                h = c / a
            else:
                h = np.inf
            if h < H:
                H = h
    return H


@njit(**_INLINE)
def _shape_bound(S, sa, oa, sb, ob, lim, fine, t, W, lam, w6):
    """A lower bound [m] of shapes sa, sb's distance, refined until it passes lim or is exact.

    ``fine``: below this a non-convex mesh's triangles decide (exact below lim). Inlined,
    so the scene's tuple is not copied per call (a call of more than 30 arguments cannot
    be inlined: CPython passes them as a tuple).
    """
    (_, _, _, _, _, _, _, _, _, _, sh_i, sh_f, _, sh_b, sh_x, px_i, px_f, _, verts, _, _, _,
     W_ob, W_sh, W_px, c_sh, _, tri_i, tri_f, tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, cv_t, _,
     nd_i, nd_b, sh_n) = S  # fmt: skip
    dx = c_sh[sa, 0] - c_sh[sb, 0]
    dy = c_sh[sa, 1] - c_sh[sb, 1]
    dz = c_sh[sa, 2] - c_sh[sb, 2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz) - sh_b[sa, 3] - sh_b[sb, 3]
    if d >= lim:
        return d
    # a hull's proxy (its bounding capsule) holds it; against a box, the gap along the
    # box's axes bounds the distance in closed form
    e = box_gap(px_i, px_f, W_px, sa, sb)
    g = box_gap(px_i, px_f, W_px, sb, sa)
    if g > e:
        e = g
    if e > d:
        d = e
    if d >= lim:
        return d
    if sh_i[sa, 0] == HULL or sh_i[sb, 0] == HULL:
        # the proxies' distance: a cheap lower bound
        # (builtin max and min do not inline: explicit comparisons)
        e = gjk(px_i, px_f, W_px, sa, px_i, px_f, W_px, sb, verts, lim, False, W, lam, w6)
        if e <= lim:
            e = gjk(px_i, px_f, W_px, sa, px_i, px_f, W_px, sb, verts, 0.0, True, W, lam,
                    w6) - _EPS  # fmt: skip
        if e > d:
            d = e
        if d >= lim:
            return d
    # GJK stops once its lower bound passes lim; else the exact distance
    e = gjk(sh_i, sh_f, W_sh, sa, sh_i, sh_f, W_sh, sb, verts, lim, False, W, lam, w6)
    if e <= lim:
        # e is a distance found (an upper bound): a lower bound of most of it serves
        # (GJK stops early again), else the exact distance
        half = _SHARE * e
        e = -np.inf
        if half > 0.0:
            e = gjk(sh_i, sh_f, W_sh, sa, sh_i, sh_f, W_sh, sb, verts, half, False, W, lam, w6)
        if e <= half:
            e = gjk(sh_i, sh_f, W_sh, sa, sh_i, sh_f, W_sh, sb, verts, 0.0, True, W, lam,
                    w6) - _EPS  # fmt: skip
    if e > d:
        d = e
    if d >= lim or (sh_x[sa] == 0 and sh_x[sb] == 0):
        return d
    # a hull standing in for a non-convex mesh: its distance is a lower bound; the
    # cover's may be tighter, the triangles' is exact
    m = sa if sh_x[sa] != 0 else sb
    x = sb if sh_x[sa] != 0 else sa
    om = oa if sh_x[sa] != 0 else ob
    ox = ob if sh_x[sa] != 0 else oa
    if sh_c[m, 1] > 0:
        e = _cover_bound(m, om, x, ox, t, sh_i, sh_f, W_ob, W_sh, c_sh, sh_b, cv, sh_c, cv_w,
                         cv_t)  # fmt: skip
        if e > d:
            d = e
    if d < lim and d < fine:
        # the exact yes-or-no first (it stops at the first triangle within): apart by
        # more than lim, lim is the bound; else halfway; else the exact distance
        near = _mesh_near(m, x, lim, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b,
                          grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam,
                          w6)  # fmt: skip
        if not near:
            return lim
        mid = 0.5 * (d + lim)
        if mid > 0.0:
            near = _mesh_near(m, x, mid, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f,
                              tri_b, grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W,
                              lam, w6)  # fmt: skip
            if not near:
                return mid
        e = tree_distance(m, x, lim, sh_i, sh_f, W_sh, c_sh, sh_b, verts, tri_i, tri_f, tri_b,
                          grp, grp_b, sh_m, cv, sh_c, cv_w, nd_i, nd_b, sh_n, W, lam,
                          w6)  # fmt: skip
        # exact below lim; at or above it, lim is a lower bound
        if e > lim:
            e = lim
        if e - _EPS > d:
            d = e - _EPS
    return d


@njit(**_INLINE)
def _joint_axes(S, ou):
    """Each segment's joint origin o and unit axis u in the world, into ``ou`` (n_seg, 6)."""
    axis = S[3]
    T_wr = S[7]
    frames = S[21]
    for i in range(frames.shape[0]):
        nu = 0.0
        for m in range(3):
            ou[i, m] = (T_wr[m, 0] * frames[i, 0, 3] + T_wr[m, 1] * frames[i, 1, 3]
                        + T_wr[m, 2] * frames[i, 2, 3] + T_wr[m, 3])  # fmt: skip
            u = 0.0
            for c in range(3):
                rc = (T_wr[m, 0] * frames[i, 0, c] + T_wr[m, 1] * frames[i, 1, c]
                      + T_wr[m, 2] * frames[i, 2, c])  # fmt: skip
                u += rc * axis[i, c]
            ou[i, 3 + m] = u
            nu += u * u
        nu = 1.0 / math.sqrt(nu) if nu > 0.0 else 0.0
        for m in range(3):
            ou[i, 3 + m] *= nu


@njit(**_INLINE)
def _pair_rate(S, T, p, wu, gu, ou, reach_of, reach_t, t):
    """Pair p's (A, B) at the posed configuration (see :func:`pair_rates`).

    ``reach_of`` caches each (object, segment)'s reach for the configuration stamped ``t``
    (``reach_t``), shared by the pairs of one object.
    """
    ti, tf, _, pe = T
    ob_b = S[9]
    c_ob = S[26]
    a = 0.0
    b = 0.0
    for e in range(pe[p, 0], pe[p, 0] + pe[p, 1]):
        r = tf[e, 1]
        if r < 0.0:
            a += wu[e] * (-r)  # prismatic: its own rate
            continue
        slot = ti[e, 4]
        if reach_t[slot] != t:
            # a point x moves at |u x (x - o)| per radian of the joint: its distance
            # from the axis line, not from o. Joints above move the axis and the object
            # rigidly, the joint itself keeps that distance: only the joints between
            # them change it (the growth gu, as for the distance from o)
            k = ti[e, 1]
            i = ti[e, 2]
            x0 = c_ob[k, 0] - ou[i, 0]
            x1 = c_ob[k, 1] - ou[i, 1]
            x2 = c_ob[k, 2] - ou[i, 2]
            dot = x0 * ou[i, 3] + x1 * ou[i, 4] + x2 * ou[i, 5]
            d2 = x0 * x0 + x1 * x1 + x2 * x2 - dot * dot
            reach_of[slot] = (math.sqrt(d2) if d2 > 0.0 else 0.0) + ob_b[k, 3]
            reach_t[slot] = t
        reach = reach_of[slot]
        if reach < r:
            a += wu[e] * reach
            b += wu[e] * gu[e]
        else:
            a += wu[e] * r
    return a, b


@njit(**_INLINE)
def _slots(T):
    ti = T[0]
    n = 0
    for e in range(ti.shape[0]):
        if ti[e, 4] + 1 > n:
            n = ti[e, 4] + 1
    return n


@njit(**_OPTS)
def pair_rates(S, T, wu, gu, A, B):
    """Each pair's motion bound at the posed configuration: at most A h + B h^2 / 2 [m].

    Over a step h (in s) of the edge: ``wu`` (E,) each term's multiplier times its joint's
    travel over the edge, ``gu`` (E,) its rate's growth per unit s (see :func:`advance`).
    A revolute term's rate is the object's bounding sphere's reach from the joint's axis
    line now (no more than its static rate), growing by ``gu`` per unit s. (The
    advancement computes these per pair, only for the pairs a query refines.)
    """
    ou = np.empty((S[21].shape[0], 6))
    _joint_axes(S, ou)
    n_slots = _slots(T)
    reach_of = np.empty(n_slots)
    reach_t = np.full(n_slots, -1, dtype=np.int64)
    for p in range(A.shape[0]):
        A[p], B[p] = _pair_rate(S, T, p, wu, gu, ou, reach_of, reach_t, 0)


@njit(**_INLINE)
def static_rate(T, p, qa, qb):
    """Pair p's bound [m per unit s] of its relative point speed anywhere on qa -> qb.

    The static rates of its terms times their joints' travel over the edge (no
    configuration's rate is larger); ``T``: the pairs' rate terms.
    """
    ti, tf, _, pe = T
    r = 0.0
    for e in range(pe[p, 0], pe[p, 0] + pe[p, 1]):
        r += tf[e, 0] * abs(qb[ti[e, 3]] - qa[ti[e, 3]]) * abs(tf[e, 1])
    return r


@njit(**_INLINE)
def advance(S, T, qa, qb, margin, resolution, first, hit, q, counter):
    """The first configuration of the edge qa -> qb (both ends included) within margin.

    With ``first`` false, any configuration of the edge within margin (where the steps
    shrink near an obstacle it looks one ``resolution`` step ahead, as a sampled check
    would, and a contact there is the answer). Returns its ``s`` in [0, 1] (``q`` holds
    it, ``hit`` its (pair, shape a, shape b), as :func:`._scene.check`), ``FREE_EDGE``
    (-1) when the whole edge keeps ``margin`` [m], or ``OUT_OF_BUDGET`` (-2) when
    ``counter[0]`` (queries made, one each) passed ``counter[1]``. ``T``: the pairs'
    rate terms (:func:`armature.collision._advance.terms`); ``resolution``: the sampled
    check's joint step, which sets when a mesh's triangles are worth computing.
    """
    # bool(): one compile for both values of a constant flag (see _gjk.gjk2)
    return _advance(S, T, qa, qb, margin, resolution, bool(first), hit, q, counter, -1.0)


@njit(**_INLINE)
def advance_until_clear(S, T, qa, qb, margin, resolution, hit, q, counter, after):
    """:func:`advance` (any contact), but pausing once in the clear past ``after``.

    Returns as :func:`advance`, or ``PAUSED - s`` (< ``PAUSED``; ``s`` in (``after``, 1))
    once ``_CLEAR_RUN`` queries in a row stepped the longest they are asked (nothing
    limited them) and the edge up to ``s`` is certified: the rest, ``s`` to 1, is the
    caller's to certify. The planner's lifted block checks do that for a stretch in the
    clear at a fraction of a query's cost (a query steps ``_REACH`` sampled steps at most:
    asked for more, each costs more than it saves).
    """
    return _advance(S, T, qa, qb, margin, resolution, np.bool_(False), hit, q, counter,
                    float(after))  # fmt: skip


@njit(**_OPTS)
def _advance(S, T, qa, qb, margin, resolution, first, hit, q, counter, after):
    # advance's body (its flag a plain bool); after >= 0: advance_until_clear's
    ti, tf, tg, _ = T
    pairs = S[19]
    tick = S[37]
    n_pairs = pairs.shape[0]
    n_terms = ti.shape[0]
    dof = qa.shape[0]
    span = 0.0
    for j in range(dof):
        span = max(span, abs(qb[j] - qa[j]))
    # per term: multiplier x joint travel over the edge, and its rate's growth per unit s
    wu = np.empty(n_terms)
    gu = np.empty(n_terms)
    for e in range(n_terms):
        wu[e] = tf[e, 0] * abs(qb[ti[e, 3]] - qa[ti[e, 3]])
        g = 0.0
        for j in range(dof):
            g += tg[e, j] * abs(qb[j] - qa[j])
        gu[e] = g
    A = np.zeros(n_pairs)
    B = np.zeros(n_pairs)
    s_fine = resolution / span if span > 0.0 else 1.0
    W = np.empty((12, 9))
    lam = np.empty(10)
    w6 = np.empty(6)
    # each pair's lower bound carried along the edge (see _query): none yet
    mem = np.zeros((4, n_pairs))
    for p in range(n_pairs):
        mem[0, p] = -np.inf
    # the s up to which each pair's separating planes keep it clear (see _slab_horizon)
    hz = np.full(n_pairs, -1.0)
    # and the planes' normals found (see _query)
    nrm = np.empty((n_pairs, 8, 3))
    has_n = np.zeros(n_pairs, dtype=np.bool_)
    # each pair's static rate over this edge (no configuration's is larger), and the
    # work of the rates computed per query for the pairs that need them
    st = np.empty(n_pairs)
    for p in range(n_pairs):
        st[p] = static_rate(T, p, qa, qb)
    ou = np.empty((S[21].shape[0], 6))
    n_slots = _slots(T)
    reach_of = np.empty(n_slots)
    reach_t = np.full(n_slots, -1, dtype=np.int64)
    dq = np.empty(dof)
    for j in range(dof):
        dq[j] = qb[j] - qa[j]
    lead = np.int64(0)  # not a literal 0: numba compiled _query once more for it
    s = 0.0
    probed = 0.0
    clear = 0  # the queries in a row that stepped the longest asked
    while True:
        for j in range(dof):
            q[j] = qa[j] + s * (qb[j] - qa[j])
        counter[0] += 1
        if counter[0] > counter[1]:
            return OUT_OF_BUDGET
        pose_robot(S, q)
        tick[0] += 1  # covers posed before are stale
        t = tick[0]
        rem = 1.0 - s
        _joint_axes(S, ou)
        ask = min(rem, _REACH * s_fine)
        step, near, lead = _query(S, T, A, B, ask, s_fine, margin, t, W, lam, w6, s, mem, lead,
                                  dq, wu, gu, hz, st, ou, reach_of, reach_t, nrm,
                                  has_n)  # fmt: skip
        if near and check(S, margin, hit) == HIT:
            return s
        if step >= rem:
            return FREE_EDGE
        if after >= 0.0:
            clear = clear + 1 if step >= ask else 0
            if clear >= _CLEAR_RUN and s + step > after:
                return PAUSED - (s + step)
        if not first and step < s_fine and s + s_fine > probed and s + s_fine < 1.0:
            # near an obstacle the steps shrink toward it: one sampled step ahead, a
            # contact blocks the edge at once (any contact will do when not the first)
            probed = s + s_fine
            for j in range(dof):
                q[j] = qa[j] + probed * (qb[j] - qa[j])
            counter[0] += 1
            pose_robot(S, q)
            if check(S, margin, hit) == HIT:
                return probed
        s += step


@njit(**_OPTS)
def path_hit(S, T, Q, margin, resolution, hit, q, counter):
    """:func:`advance` along the polyline Q (M, dof): (segment, s) of the first contact.

    ``(-1, -1.0)`` when the whole polyline keeps ``margin``; a single waypoint is one
    query. ``q`` holds the configuration found.
    """
    if Q.shape[0] == 1:
        r = advance(S, T, Q[0], Q[0], margin, resolution, True, hit, q, counter)
        return (0, r) if r >= 0.0 else (-1, r)
    for i in range(Q.shape[0] - 1):
        r = advance(S, T, Q[i], Q[i + 1], margin, resolution, True, hit, q, counter)
        if r >= 0.0:
            return i, r
        if r == OUT_OF_BUDGET:
            return -1, r
    return -1, FREE_EDGE
