"""The exact check of non-convex meshes: triangles (coal's BVH), and containment by parity.

The compiled checks see a non-convex mesh as its convex hull, which holds it: a pair whose
hulls stay apart is apart. Where they touch, this module decides with the triangles: the
surfaces' distance from coal (the maintained FCL successor), and — because two surfaces
that do not cross may still be one inside the other — a ray-parity test of one point of
each shape against the other's closed mesh (or, for a convex partner, GJK).
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armature._extras import require
from armature.collision._kernels._gjk import BOX, CYLINDER, HULL, POINT, SEGMENT
from armature.collision._shapes import Shape

__all__ = ["exact_distance", "point_in_mesh"]

# an irrational-ish ray direction: a ray along it through a mesh vertex or edge is unlikely
_RAY = np.array([0.5773502691896258, 0.5773472691896258, 0.5773532691896258])
_RAY /= np.linalg.norm(_RAY)
_GJK_TOLERANCE = 1e-9  # [m] as the compiled GJK's (``_gjk.TOL``)


def _coal() -> Any:
    return require("coal", "collision", "checking non-convex meshes exactly")


# coal's geometry of each shape, built once and dropped with the shape
_GEOMS: weakref.WeakKeyDictionary[Shape, Any] = weakref.WeakKeyDictionary()


def _bvh(coal: Any, v: NDArray[np.float64], f: NDArray[np.int64]) -> Any:
    g = coal.BVHModelOBBRSS()
    g.beginModel(len(f), len(v))
    # coal's addSubModel takes std::vectors only; addVertices/addTriangles take arrays
    g.addVertices(np.ascontiguousarray(v, dtype=np.float64))
    g.addTriangles(np.ascontiguousarray(f, dtype=np.int64))
    g.endModel()
    return g


def _flat_triangles(v: NDArray[np.float64]) -> NDArray[np.int64] | None:
    """A fan over the boundary of coplanar points (None when they span a volume)."""
    c = v - v.mean(axis=0)
    _, sv, Vt = np.linalg.svd(c, full_matrices=False)
    if len(v) >= 4 and sv[-1] > 1e-9 * max(sv[0], 1e-300):
        return None
    if len(v) < 3 or sv[1] <= 1e-9 * max(sv[0], 1e-300):
        return np.zeros((0, 3), dtype=np.int64)  # collinear: see _segment
    from scipy.spatial import ConvexHull

    ring = ConvexHull(c @ Vt[:2].T).vertices  # counter-clockwise in the plane
    return np.array([[ring[0], ring[k], ring[k + 1]] for k in range(1, len(ring) - 1)],
                    dtype=np.int64)  # fmt: skip


def _segment(coal: Any, v: NDArray[np.float64]) -> tuple[Any, NDArray[np.float64]]:
    # collinear points (or one): a capsule of radius 0 between the extremes, and its pose
    c = v.mean(axis=0)
    _, _, Vt = np.linalg.svd(v - c, full_matrices=False)
    t = (v - c) @ Vt[0]
    T = np.eye(4)
    z = Vt[0]
    x = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = x - z * float(x @ z)
    x /= np.linalg.norm(x)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = c + 0.5 * (t.min() + t.max()) * z
    return coal.Capsule(0.0, float(t.max() - t.min())), T


def _geometry(s: Shape) -> tuple[Any, NDArray[np.float64] | None]:
    """The coal geometry of s and its pose in the shape's frame (None: the identity)."""
    got = _GEOMS.get(s)
    if got is not None:
        return got  # type: ignore[no-any-return]
    coal = _coal()
    local = None
    p0, p1, p2 = s.params
    if s.mesh is not None:
        g = _bvh(coal, *s.mesh)
    elif s.kind == POINT:
        g = coal.Sphere(s.radius)
    elif s.kind == SEGMENT:
        g = coal.Capsule(s.radius, 2 * p0)
    elif s.kind == BOX:
        g = coal.Box(2 * p0, 2 * p1, 2 * p2)
    elif s.kind == CYLINDER:
        g = coal.Cylinder(p0, 2 * p1)
    else:
        assert s.kind == HULL and s.hull is not None
        flat = _flat_triangles(s.hull)
        if flat is not None and not len(flat):
            g, local = _segment(coal, s.hull)
        elif flat is not None:
            # qhull (inside coal's convexHull) aborts the process on flat points
            g = _bvh(coal, s.hull, flat)
        else:
            pts = coal.StdVec_Vec3s()
            pts.extend([np.array(x) for x in s.hull])
            g = coal.Convex.convexHull(pts, False, "")
    _GEOMS[s] = (g, local)
    return g, local


def point_in_mesh(p: NDArray[np.float64], v: NDArray[np.float64], f: NDArray[np.int64]) -> bool:
    """Whether point p (3,) is inside the closed triangle mesh (v, f), by ray parity."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    e1, e2 = b - a, c - a
    h = np.cross(_RAY, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-300
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = p - a
    u = inv * np.einsum("ij,ij->i", s, h)
    qv = np.cross(s, e1)
    w = inv * (qv @ _RAY)
    t = inv * np.einsum("ij,ij->i", e2, qv)
    hits = ok & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0)
    return bool(np.count_nonzero(hits) % 2)


def _inside(p_world: NDArray[np.float64], s: Shape, T: NDArray[np.float64]) -> bool:
    # whether a world point is inside shape s posed at T (4, 4)
    local = T[:3, :3].T @ (p_world - T[:3, 3])
    if s.mesh is not None:
        v, f = s.mesh
        return point_in_mesh(local, v, f)
    g, gT = _geometry(s)
    coal = _coal()
    probe = coal.Sphere(1e-9)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    d = coal.distance(g, _transform(coal, np.eye(4) if gT is None else gT), probe,
                      coal.Transform3s(np.eye(3), local), req, res)  # fmt: skip
    return bool(d <= 0)


def _transform(coal: Any, T: NDArray[np.float64]) -> Any:
    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _a_point(s: Shape, T: NDArray[np.float64]) -> NDArray[np.float64]:
    # one point of the shape, in the world
    if s.mesh is not None:
        local = s.mesh[0][0]
    elif s.hull is not None:
        local = s.hull.mean(axis=0)
    else:
        local = np.zeros(3)
    return T[:3, :3] @ local + T[:3, 3]


def exact_distance(
    a: Shape, Ta: NDArray[np.float64], b: Shape, Tb: NDArray[np.float64]
) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """Distance [m] between shapes a, b posed at Ta, Tb (4, 4), and witness points (3,).

    ``<= 0`` in contact (including one inside the other); for contact the value is 0 or
    coal's (negative) estimate and the witness points are where the surfaces meet.
    """
    coal = _coal()
    (ga, la), (gb, lb) = _geometry(a), _geometry(b)
    ta = _transform(coal, Ta if la is None else Ta @ la)
    tb = _transform(coal, Tb if lb is None else Tb @ lb)
    creq, cres = coal.CollisionRequest(), coal.CollisionResult()
    if coal.collide(ga, ta, gb, tb, creq, cres) > 0:
        c = cres.getContact(0)
        pa = np.asarray(c.getNearestPoint1(), dtype=np.float64)
        pb = np.asarray(c.getNearestPoint2(), dtype=np.float64)
        return min(0.0, float(cres.distance_lower_bound)), pa, pb
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    # coal's default GJK stop is relative (1e-6 of the squared distance: ~1e-6 m at a
    # metre); the compiled GJK's is 1e-9 m absolute, and so is this one's
    req.gjk_tolerance = _GJK_TOLERANCE
    req.gjk_convergence_criterion_type = coal.GJKConvergenceCriterionType.Absolute
    d = float(coal.distance(ga, ta, gb, tb, req, res))
    pa = np.asarray(res.getNearestPoint1(), dtype=np.float64)
    pb = np.asarray(res.getNearestPoint2(), dtype=np.float64)
    if d > 0 and (_inside(_a_point(b, Tb), a, Ta) or _inside(_a_point(a, Ta), b, Tb)):
        return 0.0, pa, pb
    return d, pa, pb
