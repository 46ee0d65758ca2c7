"""Conservative sphere covers of convex hulls and meshes: a broad phase that never misses.

A cover is a few spheres whose union holds the whole shape (its solid, not only its
surface). When every sphere of a shape's cover is farther than the margin from the other
shape, the pair is apart by more than the margin, exactly: no GJK, no triangles.

Construction (once, when a scene is packed): the shape's points are put in their
principal frame; the box around them is split in two, again and again (the piece whose
sphere is largest, along its widest extent), and each piece's sphere holds the solid's
part inside that box. That part is a polyhedron whose corners are (i) vertices of the
solid inside the box, (ii) crossings of the solid's edges with the box's faces, (iii)
crossings of the solid's faces with the box's edges, and (iv) corners of the box inside
the solid; a sphere holding all of them holds their convex hull, hence the part. For (iv)
"inside the convex hull" is used (a superset for a non-convex mesh: still conservative).
"""

from __future__ import annotations

import heapq

import numpy as np
from numpy.typing import NDArray

from armature.collision._memo import Memo

__all__ = ["cover", "inner"]

# box edges: (axis along the edge, the other two axes)
_OTHER = ((1, 2), (0, 2), (0, 1))


def _bounding_sphere(P: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """A small sphere holding every point of P (n, 3): Badoiu-Clarkson from the box centre."""
    c = 0.5 * (P.min(axis=0) + P.max(axis=0))
    for i in range(1, 40):
        far = P[np.argmax(np.einsum("ij,ij->i", P - c, P - c))]
        c = c + (far - c) / (i + 1)
    r = float(np.sqrt(np.einsum("ij,ij->i", P - c, P - c).max()))
    return c, r


def _piece_points(
    V: NDArray[np.float64],
    E: NDArray[np.float64],
    T: NDArray[np.float64],
    planes: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    eps: float,
) -> NDArray[np.float64]:
    """Points whose convex hull holds the solid's part inside the box [lo, hi].

    V (n, 3) vertices, E (m, 2, 3) edges, T (f, 3, 3) faces of the solid's boundary;
    ``planes`` (k, 4) the convex hull's facets ``n . x + d <= 0`` inside.
    """
    lo_e, hi_e = lo - eps, hi + eps
    out = [V[np.all((V >= lo_e) & (V <= hi_e), axis=1)]]
    a, b = E[:, 0], E[:, 1]
    d = b - a
    for k in range(3):
        dk = d[:, k]
        ok = np.abs(dk) > 1e-300
        for c in (lo[k], hi[k]):
            t = np.where(ok, (c - a[:, k]) / np.where(ok, dk, 1.0), -1.0)
            sel = (t >= 0.0) & (t <= 1.0)
            p = a[sel] + t[sel, None] * d[sel]
            p[:, k] = c
            out.append(p[np.all((p >= lo_e) & (p <= hi_e), axis=1)])
    # the box's 12 edges against the faces (2D barycentric test in the edge's cross-section)
    A, B, C = T[:, 0], T[:, 1], T[:, 2]
    for k in range(3):
        j, m = _OTHER[k]
        u1, v1 = B[:, j] - A[:, j], B[:, m] - A[:, m]
        u2, v2 = C[:, j] - A[:, j], C[:, m] - A[:, m]
        det = u1 * v2 - u2 * v1
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        for cj in (lo[j], hi[j]):
            for cm in (lo[m], hi[m]):
                pj, pm = cj - A[:, j], cm - A[:, m]
                s = (pj * v2 - pm * u2) * inv
                t = (pm * u1 - pj * v1) * inv
                sel = ok & (s >= -1e-12) & (t >= -1e-12) & (s + t <= 1 + 1e-12)
                z = A[sel, k] + s[sel] * (B[sel, k] - A[sel, k]) + t[sel] * (C[sel, k] - A[sel, k])
                z = z[(z >= lo_e[k]) & (z <= hi_e[k])]
                p = np.empty((len(z), 3))
                p[:, k] = z
                p[:, j] = cj
                p[:, m] = cm
                out.append(p)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])  # fmt: skip
    inside = np.all(corners @ planes[:, :3].T + planes[:, 3] <= eps, axis=1)
    out.append(corners[inside])
    return np.concatenate(out)


# covers made so far in this process: a cover is ~30-60 ms of numpy for one of the Panda's
# links, and every Scene of a robot loads its meshes afresh
_MADE: Memo[NDArray[np.float64] | None] = Memo()


def cover(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    hull: NDArray[np.float64],
    count: int = 16,
) -> NDArray[np.float64] | None:
    """Spheres (K, 4) ``(centre, radius)`` whose union holds the closed solid (vertices, faces).

    ``hull`` (H, 3) are the solid's convex hull vertices. For a convex shape pass the
    hull's own triangles as the faces. ``None`` when the solid is flat (no hull).
    """
    got = _MADE.get((count, vertices, faces, hull), lambda: _cover(vertices, faces, hull, count))
    return None if got is None else got.copy()


def _cover(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    hull: NDArray[np.float64],
    count: int,
) -> NDArray[np.float64] | None:
    from scipy.spatial import ConvexHull, QhullError

    try:
        H = ConvexHull(hull)
    except (QhullError, ValueError):
        return None
    mean = hull.mean(axis=0)
    _, _, Rt = np.linalg.svd(hull - mean, full_matrices=False)
    R = Rt.T  # principal axes as columns: x_local = (x - mean) @ R
    V = (vertices - mean) @ R
    T = V[faces]
    E = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    n_loc = H.equations[:, :3] @ R
    planes = np.hstack([n_loc, (H.equations[:, 3] + H.equations[:, :3] @ mean)[:, None]])
    Hl = (hull - mean) @ R
    scale = float(np.abs(Hl).max())
    eps = 1e-9 * scale + 1e-12
    lo0, hi0 = Hl.min(axis=0) - eps, Hl.max(axis=0) + eps

    def piece(lo, hi):
        P = _piece_points(V, E, T, planes, lo, hi, eps)
        if len(P) == 0:
            return None
        c, r = _bounding_sphere(P)
        return (-r, id(P), lo, hi, P, c)

    first = piece(lo0, hi0)
    if first is None:
        return None
    heap = [first]
    while len(heap) < count:
        negr, _, lo, hi, P, c = heapq.heappop(heap)
        ext = P.max(axis=0) - P.min(axis=0)
        k = int(np.argmax(ext))
        if ext[k] <= 4 * eps:
            heapq.heappush(heap, (negr, id(P), lo, hi, P, c))
            break
        cut = 0.5 * (P[:, k].min() + P[:, k].max())
        hi_a, lo_b = hi.copy(), lo.copy()
        hi_a[k] = cut
        lo_b[k] = cut
        for child in (piece(lo, hi_a), piece(lo_b, hi)):
            if child is not None:
                heapq.heappush(heap, child)
    out = np.array([(*(c @ R.T + mean), -negr) for negr, _, _, _, _, c in heap])
    # a hair more than the exact radius: the spheres decide "apart", round-off must not
    out[:, 3] = out[:, 3] * (1 + 1e-9) + 1e-12 + 1e-9 * scale
    return np.ascontiguousarray(out)


def inner(
    vertices: NDArray[np.float64],
    faces: NDArray[np.int64],
    hull: NDArray[np.float64],
    convex: bool,
    centres: NDArray[np.float64],
    least: float = 0.005,
) -> NDArray[np.float64]:
    """Spheres (K, 4) inside the closed solid (vertices, faces): a contact of one is a contact.

    Each candidate centre (e.g. the cover's) inside the solid gets the largest radius the
    solid holds around it: for a convex solid, its distance to the nearest facet plane; for
    a non-convex mesh, its distance to the nearest triangle, the centre inside by the
    winding number. Radii under ``least`` [m] are dropped.
    """
    from scipy.spatial import ConvexHull, QhullError

    if convex:
        try:
            eq = ConvexHull(hull).equations
        except (QhullError, ValueError):
            return np.zeros((0, 4))
        r = -(centres @ eq[:, :3].T + eq[:, 3]).max(axis=1)
    else:
        T = vertices[faces]
        r = np.array([_surface_distance(p, T) for p in centres])
        inside = np.array([_winding(p, T) > 0.5 for p in centres], dtype=bool)
        r = np.where(inside, r, -1.0)
    keep = r >= least
    out = np.column_stack([centres[keep], r[keep]])
    # a hair less than the bound: round-off must not put a sphere's edge outside
    out[:, 3] = out[:, 3] * (1 - 1e-9) - 1e-12
    return np.ascontiguousarray(out)


def _winding(p: NDArray[np.float64], T: NDArray[np.float64]) -> float:
    # the generalised winding number of the closed triangles T (F, 3, 3) at p
    a, b, c = T[:, 0] - p, T[:, 1] - p, T[:, 2] - p
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    num = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (
        la * lb * lc
        + np.einsum("ij,ij->i", a, b) * lc
        + np.einsum("ij,ij->i", b, c) * la
        + np.einsum("ij,ij->i", c, a) * lb
    )
    return float(np.sum(2 * np.arctan2(num, den)) / (4 * np.pi))


def _surface_distance(p: NDArray[np.float64], T: NDArray[np.float64]) -> float:
    """Distance from p to the nearest of triangles T (F, 3, 3) (Ericson 5.1.5, vectorised)."""
    a, b, c = T[:, 0], T[:, 1], T[:, 2]
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        den = va + vb + vc
        v = np.where(den != 0, vb / den, 0.0)
        w = np.where(den != 0, vc / den, 0.0)
        q = a + ab * v[:, None] + ac * w[:, None]  # inside the face
        # the edges and corners, where the face's projection falls outside
        t_ab = np.clip(np.where(d1 - d3 != 0, d1 / (d1 - d3), 0.0), 0.0, 1.0)
        t_ac = np.clip(np.where(d2 - d6 != 0, d2 / (d2 - d6), 0.0), 0.0, 1.0)
        e = (d4 - d3) + (d5 - d6)
        t_bc = np.clip(np.where(e != 0, (d4 - d3) / e, 0.0), 0.0, 1.0)
    cands = np.stack([q, a + ab * t_ab[:, None], a + ac * t_ac[:, None],
                      b + (c - b) * t_bc[:, None]])  # fmt: skip
    inside_face = (va >= 0) & (vb >= 0) & (vc >= 0) & (den > 0)
    dist = np.linalg.norm(cands - p, axis=2)  # (4, F)
    edge = dist[1:].min(axis=0)
    best = np.where(inside_face, np.minimum(dist[0], edge), edge)
    return float(best.min())
