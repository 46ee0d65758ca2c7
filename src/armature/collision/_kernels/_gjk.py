"""GJK on sphere-swept convex shapes: exact distance, witness points and a fast overlap test.

A shape is a convex *core* swept by a sphere of radius ``r`` (``Shape.radius``): a sphere is
a point core, a capsule a segment, a box, a cylinder and a convex mesh have ``r = 0``. GJK
runs on the cores; the swept radii are subtracted at the end, which is exact (the distance
between two swept shapes is the cores' distance minus both radii, while positive, and so
is the penetration depth while the cores stay apart).

Shapes are described by one row of ``ints`` ``(kind, first vertex, vertex count)`` and one
of ``floats`` ``(radius, p0, p1, p2)``; a shape's world pose is a 3x4 ``[R | t]``. Kinds:

* ``POINT``: the origin;
* ``SEGMENT``: from ``-p0`` to ``+p0`` along z;
* ``BOX``: half extents ``(p0, p1, p2)``;
* ``CYLINDER``: radius ``p0``, half height ``p1``, along z;
* ``HULL``: the convex hull of ``verts[first : first + count]``; a row with a fourth int,
  a table row ``>= 0``, has its vertices' neighbour table there (``_hull_table``): its
  support point is found by climbing, else by scanning every vertex.

The simplex step is the closest point of a point, segment, triangle or tetrahedron to the
origin by Voronoi regions (Ericson, *Real-Time Collision Detection*, 5.1), keeping the
barycentric weights, so the witness points on both shapes come with the distance.
"""

import math

import numpy as np
from numba import njit

__all__ = [
    "BOX",
    "CYLINDER",
    "HULL",
    "POINT",
    "SEGMENT",
    "capsule_gap",
    "gjk",
    "gjk2",
    "work",
]

POINT = 0
SEGMENT = 1
BOX = 2
CYLINDER = 3
HULL = 4

_OPTS = {"cache": True, "boundscheck": False, "error_model": "numpy"}
# helpers that take arrays are inlined by numba: a call with array arguments costs reference
# counting (atomic operations), which was most of a GJK iteration
_INLINE = {"inline": "always", "boundscheck": False, "error_model": "numpy"}
# the rare branches of the simplex's reduction are calls, not inlined: numba's inlining copies
# a function's IR at each use (the tetrahedron's case, with its four faces' triangle code,
# cost ~4 s of the compile of _gjk on an empty cache, 12 -> 8 s) and they run only near
# contact (the same speed, A/B over the Panda's shape pairs)
_CALLED = {"cache": True, "boundscheck": False, "error_model": "numpy", "_nrt": False}
_MAX_ITER = 96
# [m] distances are exact to this: GJK stops when its upper and lower bounds are this close
TOL = 1e-9
_TINY = 1e-30
_HEAD = 10  # _hull_table.HEAD: rows before the per-vertex rows of a hull's table
_CENTRE = 9  # _hull_table.CENTRE: the row of a hull's centre in its table
_TAN_HALF = math.tan(math.pi / 8)  # a component this share of the largest counts (grid)


def work() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The work arrays :func:`gjk` takes: ``W`` (12, 9), ``lam`` (10,), ``out`` (6,)."""
    return np.empty((12, 9)), np.empty(10), np.empty(6)


@njit(**_INLINE)
def support(Ik, F, r, T, t, verts, dx, dy, dz, out, o, start):
    """World point of the core of shape r (rows of Ik, F; pose T[t]) farthest along d, in out[o].

    Returns the hull vertex's row (``-1`` for other kinds): given back as ``start`` the next
    time, the climb over a hull's table may start there (``-1``: from the table's start
    vertex nearest the direction).
    """
    kind = Ik[r, 0]
    # the direction in the shape's frame: R^T d
    lx = T[t, 0, 0] * dx + T[t, 1, 0] * dy + T[t, 2, 0] * dz
    ly = T[t, 0, 1] * dx + T[t, 1, 1] * dy + T[t, 2, 1] * dz
    lz = T[t, 0, 2] * dx + T[t, 1, 2] * dy + T[t, 2, 2] * dz
    sx = 0.0
    sy = 0.0
    sz = 0.0
    bi = -1
    if kind == SEGMENT:
        sz = F[r, 1] if lz >= 0.0 else -F[r, 1]
    elif kind == BOX:
        sx = F[r, 1] if lx >= 0.0 else -F[r, 1]
        sy = F[r, 2] if ly >= 0.0 else -F[r, 2]
        sz = F[r, 3] if lz >= 0.0 else -F[r, 3]
    elif kind == CYLINDER:
        n = math.sqrt(lx * lx + ly * ly)
        if n > 0.0:
            sx = F[r, 1] * lx / n
            sy = F[r, 1] * ly / n
        sz = F[r, 2] if lz >= 0.0 else -F[r, 2]
    elif kind == HULL:
        tab = Ik[r, 3] if Ik.shape[1] > 3 else -1
        if tab >= 0:
            bi = _climb(verts, Ik[r, 1], tab, lx, ly, lz, start)
        else:
            # the first vertex farthest along l; keeping only its index lets the scan
            # compile to selects, not stores (measured 169 -> 125 ns for 152 vertices)
            best = -np.inf
            bi = Ik[r, 1]
            for i in range(Ik[r, 1], Ik[r, 1] + Ik[r, 2]):
                d = verts[i, 0] * lx + verts[i, 1] * ly + verts[i, 2] * lz
                if d > best:
                    best = d
                    bi = i
        if Ik[r, 2] > 0:
            sx = verts[bi, 0]
            sy = verts[bi, 1]
            sz = verts[bi, 2]
    out[o, 0] = T[t, 0, 0] * sx + T[t, 0, 1] * sy + T[t, 0, 2] * sz + T[t, 0, 3]
    out[o, 1] = T[t, 1, 0] * sx + T[t, 1, 1] * sy + T[t, 1, 2] * sz + T[t, 1, 3]
    out[o, 2] = T[t, 2, 0] * sx + T[t, 2, 1] * sy + T[t, 2, 2] * sz + T[t, 2, 3]
    return bi


@njit(**_INLINE)
def _climb(verts, first, tab, lx, ly, lz, start):
    # the hull's vertex farthest along l, by steepest ascent over its edge graph (a vertex
    # no neighbour beats is the farthest), from the table's vertex farthest along the grid
    # direction nearest l, or from start when that is farther along l
    m = max(abs(lx), abs(ly), abs(lz)) * _TAN_HALF
    c = 13
    if lx > m:
        c += 9
    elif lx < -m:
        c -= 9
    if ly > m:
        c += 3
    elif ly < -m:
        c -= 3
    if lz > m:
        c += 1
    elif lz < -m:
        c -= 1
    cur = int(verts[tab + c // 3, c % 3])
    best = verts[cur, 0] * lx + verts[cur, 1] * ly + verts[cur, 2] * lz
    if start >= 0:
        d = verts[start, 0] * lx + verts[start, 1] * ly + verts[start, 2] * lz
        if d > best:
            best = d
            cur = start
    while True:
        h = tab + _HEAD + cur - first
        r0 = int(verts[h, 0])
        nxt = cur
        for rr in range(r0, r0 + int(verts[h, 1])):
            for col in range(3):
                v = int(verts[rr, col])
                d = verts[v, 0] * lx + verts[v, 1] * ly + verts[v, 2] * lz
                if d > best:
                    best = d
                    nxt = v
        if nxt == cur:
            return cur
        cur = nxt


@njit(**_INLINE)
def _centre(Ik, r, T, t, verts):
    # world centre of shape r: its frame's origin, or a tabled hull's bounding-box centre
    cx = 0.0
    cy = 0.0
    cz = 0.0
    if Ik[r, 0] == HULL and Ik.shape[1] > 3 and Ik[r, 3] >= 0:
        c = Ik[r, 3] + _CENTRE
        cx = verts[c, 0]
        cy = verts[c, 1]
        cz = verts[c, 2]
    return (T[t, 0, 0] * cx + T[t, 0, 1] * cy + T[t, 0, 2] * cz + T[t, 0, 3],
            T[t, 1, 0] * cx + T[t, 1, 1] * cy + T[t, 1, 2] * cz + T[t, 1, 3],
            T[t, 2, 0] * cx + T[t, 2, 1] * cy + T[t, 2, 2] * cz + T[t, 2, 3])  # fmt: skip


@njit(**_INLINE)
def _dot(a, i, b, j):
    return a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]


@njit(**_INLINE)
def _closest(W, n, lam):
    """Closest point of the simplex W[:n] to the origin: weights into lam, returns new n.

    The simplex is reduced to the vertices with non-zero weight (moved to the front, with
    lam). Returns 0 when the origin is inside a tetrahedron (the cores intersect).
    """
    if n == 1:
        lam[0] = 1.0
        return 1
    if n == 2:
        # segment AB, A = W[0]
        abx = W[1, 0] - W[0, 0]
        aby = W[1, 1] - W[0, 1]
        abz = W[1, 2] - W[0, 2]
        t = -(W[0, 0] * abx + W[0, 1] * aby + W[0, 2] * abz)
        dd = abx * abx + aby * aby + abz * abz
        if t <= 0.0 or dd <= _TINY:
            lam[0] = 1.0
            return 1
        if t >= dd:
            _move(W, 1, 0)
            lam[0] = 1.0
            return 1
        lam[1] = t / dd
        lam[0] = 1.0 - lam[1]
        return 2
    if n == 3:
        return _triangle(W, lam)
    return _tetra(W, lam)


@njit(**_INLINE)
def _move(W, src, dst):
    for k in range(9):
        W[dst, k] = W[src, k]


@njit(**_INLINE)
def _triangle(W, lam):
    # Ericson 5.1.5 with P = origin; A, B, C = W[0], W[1], W[2]
    ax, ay, az = W[0, 0], W[0, 1], W[0, 2]
    abx, aby, abz = W[1, 0] - ax, W[1, 1] - ay, W[1, 2] - az
    acx, acy, acz = W[2, 0] - ax, W[2, 1] - ay, W[2, 2] - az
    d1 = -(abx * ax + aby * ay + abz * az)
    d2 = -(acx * ax + acy * ay + acz * az)
    if d1 <= 0.0 and d2 <= 0.0:
        lam[0] = 1.0
        return 1
    bx, by, bz = W[1, 0], W[1, 1], W[1, 2]
    d3 = -(abx * bx + aby * by + abz * bz)
    d4 = -(acx * bx + acy * by + acz * bz)
    if d3 >= 0.0 and d4 <= d3:
        _move(W, 1, 0)
        lam[0] = 1.0
        return 1
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        lam[0] = 1.0 - v
        lam[1] = v
        return 2
    cx, cy, cz = W[2, 0], W[2, 1], W[2, 2]
    d5 = -(abx * cx + aby * cy + abz * cz)
    d6 = -(acx * cx + acy * cy + acz * cz)
    if d6 >= 0.0 and d5 <= d6:
        _move(W, 2, 0)
        lam[0] = 1.0
        return 1
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        _move(W, 2, 1)
        lam[0] = 1.0 - w
        lam[1] = w
        return 2
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        _move(W, 1, 0)
        _move(W, 2, 1)
        lam[0] = 1.0 - w
        lam[1] = w
        return 2
    den = va + vb + vc
    if not den > _TINY:
        # degenerate (collinear) triangle: keep its best edge
        return _best_edge(W, lam)
    v = vb / den
    w = vc / den
    lam[0] = 1.0 - v - w
    lam[1] = v
    lam[2] = w
    return 3


@njit(**_CALLED)
def _best_edge(W, lam):
    # the closest of the three edges of a degenerate triangle
    best = np.inf
    bi = 0
    bj = 1
    bt = 0.0
    for e in range(3):
        i = e
        j = (e + 1) % 3
        dx = W[j, 0] - W[i, 0]
        dy = W[j, 1] - W[i, 1]
        dz = W[j, 2] - W[i, 2]
        dd = dx * dx + dy * dy + dz * dz
        t = 0.0
        if dd > _TINY:
            t = -(W[i, 0] * dx + W[i, 1] * dy + W[i, 2] * dz) / dd
            t = min(max(t, 0.0), 1.0)
        px = W[i, 0] + t * dx
        py = W[i, 1] + t * dy
        pz = W[i, 2] + t * dz
        d = px * px + py * py + pz * pz
        if d < best:
            best = d
            bi = i
            bj = j
            bt = t
    for k in range(9):
        a = W[bi, k]
        b = W[bj, k]
        W[0, k] = a
        W[1, k] = b
    lam[0] = 1.0 - bt
    lam[1] = bt
    return 2


@njit(**_INLINE)
def _side(W, a, b, c, d):
    # sign of the origin's side of plane (a, b, c) times that of d: > 0 when on d's side
    abx = W[b, 0] - W[a, 0]
    aby = W[b, 1] - W[a, 1]
    abz = W[b, 2] - W[a, 2]
    acx = W[c, 0] - W[a, 0]
    acy = W[c, 1] - W[a, 1]
    acz = W[c, 2] - W[a, 2]
    nx = aby * acz - abz * acy
    ny = abz * acx - abx * acz
    nz = abx * acy - aby * acx
    so = -(nx * W[a, 0] + ny * W[a, 1] + nz * W[a, 2])
    sd = nx * (W[d, 0] - W[a, 0]) + ny * (W[d, 1] - W[a, 1]) + nz * (W[d, 2] - W[a, 2])
    return so * sd


@njit(**_INLINE)
def _volume(W):
    # six times the signed volume of the tetrahedron W[0:4]
    abx = W[1, 0] - W[0, 0]
    aby = W[1, 1] - W[0, 1]
    abz = W[1, 2] - W[0, 2]
    acx = W[2, 0] - W[0, 0]
    acy = W[2, 1] - W[0, 1]
    acz = W[2, 2] - W[0, 2]
    adx = W[3, 0] - W[0, 0]
    ady = W[3, 1] - W[0, 1]
    adz = W[3, 2] - W[0, 2]
    return (
        adx * (aby * acz - abz * acy)
        + ady * (abz * acx - abx * acz)
        + adz * (abx * acy - aby * acx)
    )


@njit(**_CALLED)
def _tetra(W, lam):
    # Ericson 5.1.6: the origin is inside unless it lies outside some face; then the closest
    # point is on one of the faces it lies outside of. W (10, 9) and lam (10,) hold the
    # simplex in rows 0-3 and scratch for a face (4-6) and the best face (7-9)
    faces = ((0, 1, 2, 3), (0, 2, 3, 1), (0, 3, 1, 2), (1, 3, 2, 0))
    best = np.inf
    bn = -1
    tw = W[4:7]
    tl = lam[4:7]
    bw = W[7:10]
    bl = lam[7:10]
    inside = True
    # a flat tetrahedron (the new point in the plane of the triangle) says nothing of
    # inside: then every face is a candidate
    scale = 0.0
    for i in range(1, 4):
        for k in range(3):
            scale = max(scale, abs(W[i, k] - W[0, k]))
    flat = abs(_volume(W)) <= 1e-12 * scale * scale * scale
    for f in faces:
        a, b, c, d = f
        if flat or _side(W, a, b, c, d) < 0.0:
            inside = False
            for k in range(9):
                tw[0, k] = W[a, k]
                tw[1, k] = W[b, k]
                tw[2, k] = W[c, k]
            m = _triangle(tw, tl)
            px = 0.0
            py = 0.0
            pz = 0.0
            for i in range(m):
                px += tl[i] * tw[i, 0]
                py += tl[i] * tw[i, 1]
                pz += tl[i] * tw[i, 2]
            dist = px * px + py * py + pz * pz
            if dist < best:
                best = dist
                bn = m
                for i in range(m):
                    bl[i] = tl[i]
                    for k in range(9):
                        bw[i, k] = tw[i, k]
    if (inside and not flat) or bn < 0:
        return 0
    for i in range(bn):
        lam[i] = bl[i]
        for k in range(9):
            W[i, k] = bw[i, k]
    return bn


@njit(**_INLINE)
def gjk(Ia, Fa, Ta, a, Ib, Fb, Tb, b, verts, margin, want_distance, W, lam, out):
    """:func:`gjk2` of shapes a and b posed by their own rows of Ta and Tb."""
    return gjk2(Ia, Fa, a, Ta, a, Ib, Fb, b, Tb, b, verts, margin, want_distance, W, lam, out)


@njit(**_INLINE)
def gjk2(Ia, Fa, a, Ta, ta, Ib, Fb, b, Tb, tb, verts, margin, want_distance, W, lam, out):
    """Distance between shape a (row a of Ia, Fa, Ta) and shape b (see the module doc).

    Args:
        Ia: (S, 3) int rows ``(kind, first, count)``; shape a is row ``a``.
        Fa: (S, 4) float rows ``(radius, p0, p1, p2)``.
        a: Shape a's row of Ia and Fa.
        Ta: (K, 3, 4) world poses.
        ta: Shape a's row of Ta (a triangle of a mesh is posed by its mesh's row).
        Ib: As Ia, for shape b.
        Fb: As Fa, for shape b.
        b: Shape b's row.
        Tb: As Ta, for shape b.
        tb: Shape b's row of Tb.
        verts: (V, 3) hull vertices of every shape, then the hulls' neighbour tables.
        margin: [m] with ``want_distance`` false, stop as soon as the distance is known to
            be above ``margin`` (returns a lower bound above it) or at most ``margin``.
        want_distance: iterate to the exact distance.
        W: (12, 9) work: the simplex (Minkowski point, point on a, point on b) and scratch
            (see :func:`work`).
        lam: (10,) work: barycentric weights.
        out: (6,) the witness points on a and b (world), written when the distance is.

    Returns:
        The distance [m] (cores' distance minus both radii); ``<= 0`` in contact. While
        the cores overlap it is ``-(ra + rb)`` (no penetration depth for them).
    """
    # bool(): a flag given as a constant is typed Literal[bool], and numba would compile
    # _gjk once per literal (~20 s of CPU each on an empty cache); this way once
    return _gjk(Ia, Fa, a, Ta, ta, Ib, Fb, b, Tb, tb, verts, margin, bool(want_distance), W,
                lam, out)  # fmt: skip


@njit(**_OPTS, _nrt=False)  # allocates nothing: no reference counting (see _scene._BARE)
def _gjk(Ia, Fa, a, Ta, ta, Ib, Fb, b, Tb, tb, verts, margin, want_distance, W, lam, out):
    # gjk2's body (its flag a plain bool)
    ra = Fa[a, 0]
    rb = Fb[b, 0]
    r = ra + rb
    if Ia[a, 0] <= SEGMENT and Ib[b, 0] <= SEGMENT:
        return _segments(Fa, a, Ta, ta, Fb, b, Tb, tb, out) - r
    # start from the centres' difference: a direction into the Minkowski difference
    ax, ay, az = _centre(Ia, a, Ta, ta, verts)
    bx, by, bz = _centre(Ib, b, Tb, tb, verts)
    vx = ax - bx
    vy = ay - by
    vz = az - bz
    if vx * vx + vy * vy + vz * vz <= _TINY:
        vx = 1.0
    n = 0
    upper = np.inf
    # each hull's last support vertex: the next climb starts there (the direction turns
    # a little an iteration)
    va = -1
    vb = -1
    for _ in range(_MAX_ITER):
        va = support(Ia, Fa, a, Ta, ta, verts, -vx, -vy, -vz, W, 10, va)
        vb = support(Ib, Fb, b, Tb, tb, verts, vx, vy, vz, W, 11, vb)
        wx = W[10, 0] - W[11, 0]
        wy = W[10, 1] - W[11, 1]
        wz = W[10, 2] - W[11, 2]
        vv = vx * vx + vy * vy + vz * vz
        vw = vx * wx + vy * wy + vz * wz
        nv = math.sqrt(vv)
        if n > 0:
            upper = nv
            # vw / |v| is a lower bound of the cores' distance
            if not want_distance and vw > 0.0 and vw / nv - r > margin:
                return vw / nv - r
            if vv - vw <= TOL * nv:
                break
        W[n, 0] = wx
        W[n, 1] = wy
        W[n, 2] = wz
        W[n, 3] = W[10, 0]
        W[n, 4] = W[10, 1]
        W[n, 5] = W[10, 2]
        W[n, 6] = W[11, 0]
        W[n, 7] = W[11, 1]
        W[n, 8] = W[11, 2]
        n = _closest(W, n + 1, lam)
        if n == 0:
            return -r
        vx = 0.0
        vy = 0.0
        vz = 0.0
        for i in range(n):
            vx += lam[i] * W[i, 0]
            vy += lam[i] * W[i, 1]
            vz += lam[i] * W[i, 2]
        nn = vx * vx + vy * vy + vz * vz
        if nn <= 1e-24:
            return -r
        if not want_distance and math.sqrt(nn) - r <= margin:
            return math.sqrt(nn) - r
        if nn >= vv and n > 0 and upper < np.inf:
            # no progress (round-off at convergence)
            break
    d = math.sqrt(vx * vx + vy * vy + vz * vz)
    # witness points: the weighted support points, moved out to the swept surfaces
    pax = 0.0
    pay = 0.0
    paz = 0.0
    pbx = 0.0
    pby = 0.0
    pbz = 0.0
    for i in range(n):
        pax += lam[i] * W[i, 3]
        pay += lam[i] * W[i, 4]
        paz += lam[i] * W[i, 5]
        pbx += lam[i] * W[i, 6]
        pby += lam[i] * W[i, 7]
        pbz += lam[i] * W[i, 8]
    if d > 0.0:
        ux = vx / d
        uy = vy / d
        uz = vz / d
        pax -= ra * ux
        pay -= ra * uy
        paz -= ra * uz
        pbx += rb * ux
        pby += rb * uy
        pbz += rb * uz
    out[0] = pax
    out[1] = pay
    out[2] = paz
    out[3] = pbx
    out[4] = pby
    out[5] = pbz
    return d - r


@njit(**_INLINE)
def _segments(Fa, a, Ta, ta, Fb, b, Tb, tb, out):
    # the cores' distance of two points or capsules
    return _segment_pair(Fa[a, 1], Fa[a, 0], Ta, ta, Fb[b, 1], Fb[b, 0], Tb, tb, out)


@njit(**_INLINE)
def _holding_capsule(Ik, F, a):
    # (half length, radius) of a capsule along a's z that holds a point, capsule or cylinder
    k = Ik[a, 0]
    if k == CYLINDER:
        return F[a, 2], F[a, 0] + F[a, 1]
    if k == SEGMENT:
        return F[a, 1], F[a, 0]
    return 0.0, F[a, 0]


@njit(**_INLINE)
def capsule_gap(Ik, F, T, a, b, out):
    """A lower bound [m] of the distance between shapes a and b (points, capsules, cylinders).

    A cylinder lies inside the capsule of its axis and radius, so the distance of the
    holding capsules (closed form) is at most the shapes'; exact for points and capsules.
    ``-inf`` for other kinds. ``out`` (6,): scratch.
    """
    ka = Ik[a, 0]
    kb = Ik[b, 0]
    if (ka > SEGMENT and ka != CYLINDER) or (kb > SEGMENT and kb != CYLINDER):
        return -np.inf
    ha, ra = _holding_capsule(Ik, F, a)
    hb, rb = _holding_capsule(Ik, F, b)
    return _segment_pair(ha, ra, T, a, hb, rb, T, b, out) - ra - rb


@njit(**_INLINE)
def _segment_pair(ha, ra, Ta, ta, hb, rb, Tb, tb, out):
    # closest points of two segments of half lengths ha, hb along their poses' z (a point is
    # a segment of length 0), Ericson 5.1.9; witnesses moved out by the radii ra, rb
    # a's segment: p1 + s d1, s in [0, 1]; the z axis of its pose, centred
    d1x = 2 * ha * Ta[ta, 0, 2]
    d1y = 2 * ha * Ta[ta, 1, 2]
    d1z = 2 * ha * Ta[ta, 2, 2]
    p1x = Ta[ta, 0, 3] - 0.5 * d1x
    p1y = Ta[ta, 1, 3] - 0.5 * d1y
    p1z = Ta[ta, 2, 3] - 0.5 * d1z
    d2x = 2 * hb * Tb[tb, 0, 2]
    d2y = 2 * hb * Tb[tb, 1, 2]
    d2z = 2 * hb * Tb[tb, 2, 2]
    p2x = Tb[tb, 0, 3] - 0.5 * d2x
    p2y = Tb[tb, 1, 3] - 0.5 * d2y
    p2z = Tb[tb, 2, 3] - 0.5 * d2z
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
    cax = p1x + s * d1x
    cay = p1y + s * d1y
    caz = p1z + s * d1z
    cbx = p2x + t * d2x
    cby = p2y + t * d2y
    cbz = p2z + t * d2z
    dx = cax - cbx
    dy = cay - cby
    dz = caz - cbz
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d > 0.0:
        ux = dx / d
        uy = dy / d
        uz = dz / d
        cax -= ra * ux
        cay -= ra * uy
        caz -= ra * uz
        cbx += rb * ux
        cby += rb * uy
        cbz += rb * uz
    out[0] = cax
    out[1] = cay
    out[2] = caz
    out[3] = cbx
    out[4] = cby
    out[5] = cbz
    return d
