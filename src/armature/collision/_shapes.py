"""Collision shapes: URDF geometry and scene objects as sphere-swept convex cores.

Each :class:`Shape` is what the compiled checks see (a kind of core, its parameters, its
pose in its owner's frame, a bounding sphere) plus, for a mesh that is not convex, the mesh
itself for the exact check (its triangles, :mod:`armature.collision._kernels._mesh`). A
mesh counts as convex when its convex hull adds at most :data:`CONVEX_GAP` of average
thickness (hull volume minus mesh volume, over the hull's area): the Panda's collision
meshes are convex in that sense, the UR5's are not (the upper arm's hull is 46% larger).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armature._errors import InputError
from armature.collision._kernels._gjk import BOX, CYLINDER, HULL, POINT, SEGMENT

__all__ = [
    "CONVEX_GAP",
    "Shape",
    "box",
    "capsule",
    "cylinder",
    "hull_of",
    "mesh_shape",
    "sphere",
]

CONVEX_GAP = 1e-4  # [m] average thickness a hull may add to a mesh that counts as convex
COVER_SPHERES = 16  # spheres in a hull's or mesh's conservative cover (see _cover)


@dataclasses.dataclass(frozen=True, eq=False)
class Shape:
    """One convex core swept by a sphere, in its owner's frame (a link, or the world).

    Attributes:
        kind: ``POINT``, ``SEGMENT``, ``BOX``, ``CYLINDER`` or ``HULL`` (see ``_gjk``).
        radius: Swept radius [m].
        params: ``(p0, p1, p2)``: half length (segment), half extents (box), radius and
            half height (cylinder).
        T: (4, 4) pose in the owner's frame.
        hull: (V, 3) hull vertices in the shape frame (``HULL`` only).
        mesh: ``(vertices (V, 3), faces (F, 3))`` in the shape frame when the hull stands in
            for a non-convex mesh, else ``None``.
        source: What it was made from, for messages (``"box"``, ``"mesh:/path/link1.stl"``).
    """

    kind: int
    radius: float
    params: tuple[float, float, float]
    T: NDArray[np.float64]
    hull: NDArray[np.float64] | None = None
    mesh: tuple[NDArray[np.float64], NDArray[np.int64]] | None = None
    source: str = ""
    # covers and mesh arrays computed so far (by what they depend on), shape frame: shared by
    # the copies ``moved`` and ``dataclasses.replace`` make (same hull, same mesh)
    _covers: dict[tuple[Any, ...], Any] = dataclasses.field(default_factory=dict, repr=False)

    @property
    def exact(self) -> bool:
        """True when the core is the geometry itself (not a hull standing in for a mesh)."""
        return self.mesh is None

    def closed(self) -> bool:
        """True for a mesh whose every edge joins two faces (it encloses a solid)."""
        if self.mesh is None:
            return False
        key = ("closed",)
        if key not in self._covers:
            self._covers[key] = _closed(self.mesh[1])
        return bool(self._covers[key])

    def bounding_sphere(self) -> tuple[NDArray[np.float64], float]:
        """Centre (3,) in the owner's frame and radius [m] of a sphere holding the shape."""
        p0, p1, p2 = self.params
        if self.kind == POINT:
            c, r = np.zeros(3), 0.0
        elif self.kind == SEGMENT:
            c, r = np.zeros(3), p0
        elif self.kind == BOX:
            c, r = np.zeros(3), float(np.sqrt(p0 * p0 + p1 * p1 + p2 * p2))
        elif self.kind == CYLINDER:
            c, r = np.zeros(3), float(np.hypot(p0, p1))
        else:
            assert self.hull is not None
            lo, hi = self.hull.min(axis=0), self.hull.max(axis=0)
            c = (lo + hi) / 2
            r = float(np.max(np.linalg.norm(self.hull - c, axis=1)))
        centre = self.T[:3, :3] @ c + self.T[:3, 3]
        # a hair more than the exact radius: the spheres only cull, round-off must not
        return centre, r * (1 + 1e-9) + 1e-12 + self.radius

    def cover(self, count: int = COVER_SPHERES) -> NDArray[np.float64] | None:
        """Spheres (K, 4) ``(centre, radius)`` [m] in the owner's frame holding the shape.

        A conservative broad phase (see :mod:`armature.collision._cover`): for a hull,
        its solid; for a closed non-convex mesh, the mesh's solid; for a mesh that is not
        closed (its inside is not defined), its hull's solid. ``None`` for the primitives
        (their own closed forms are exact) and a flat hull.
        """
        if self.kind != HULL or self.hull is None:
            return None
        got = self._local_cover(count)
        if got is None:
            return None
        out = got.copy()
        out[:, :3] = got[:, :3] @ self.T[:3, :3].T + self.T[:3, 3]
        out[:, 3] += self.radius
        return out

    def _local_cover(self, count: int) -> NDArray[np.float64] | None:
        # the cover in the shape's own frame, computed once per count
        from armature.collision._cover import cover

        assert self.hull is not None  # a HULL shape's, as cover() and inner_spheres() check
        key = (count, self.mesh is not None)  # a mesh, or its hull ("hull" scenes)
        if key not in self._covers:
            mesh = self.mesh if self.closed() else None
            v, f = mesh if mesh is not None else (self.hull, _hull_faces(self.hull))
            self._covers[key] = None if f is None else cover(v, f, self.hull, count)
        return self._covers[key]

    def inner_spheres(self, count: int = COVER_SPHERES) -> NDArray[np.float64]:
        """Spheres (K, 4) [m] in the owner's frame inside the shape (K may be 0).

        A quick exact test of contact: a sphere inside the shape within the margin of the
        other shape means the pair is. Centred where the cover's spheres are (see
        :func:`armature.collision._cover.inner`); none for the primitives, a flat hull, or
        a mesh that is not closed.
        """
        none = np.zeros((0, 4))
        if self.kind != HULL or self.hull is None:
            return none
        from armature.collision._cover import inner

        key = ("inner", count, self.mesh is not None)
        if key not in self._covers:
            got = none
            mesh = self.mesh
            closed = self.closed()
            faces = _hull_faces(self.hull)
            if faces is not None and (mesh is None or closed):
                v, f = mesh if mesh is not None else (self.hull, faces)
                # the cover's centres: the same solid as cover()'s (a closed mesh, or the
                # hull), so its cached cover serves
                c = self._local_cover(count)
                if c is not None:
                    got = inner(v, f, self.hull, mesh is None, c[:, :3])
            self._covers[key] = got
        got = self._covers[key]
        out = got.copy()
        out[:, :3] = got[:, :3] @ self.T[:3, :3].T + self.T[:3, 3]
        out[:, 3] += self.radius
        return out

    def moved(self, T: NDArray[np.float64]) -> Shape:
        """The same shape with pose ``T @ self.T``."""
        return dataclasses.replace(self, T=np.asarray(T, dtype=np.float64) @ self.T)


def _pose(T: Any, argument: str) -> NDArray[np.float64]:
    from armature._checks import as_pose

    return np.array(as_pose(T, argument), dtype=np.float64)


def _positive(value: Any, argument: str, *, zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(argument, f"expected a number, got {value!r}") from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not zero):
        raise InputError(argument, f"expected a finite {'non-negative' if zero else 'positive'} "
                         f"length [m], got {value!r}")  # fmt: skip
    return v


def sphere(radius: Any, T: Any = None, *, argument: str = "radius") -> Shape:
    """A sphere of ``radius`` [m] centred at ``T``'s origin."""
    T = np.eye(4) if T is None else _pose(T, "pose")
    return Shape(POINT, _positive(radius, argument), (0.0, 0.0, 0.0), T, source="sphere")


def capsule(radius: Any, length: Any, T: Any = None) -> Shape:
    """A capsule (URDF 1.1): a ``length`` [m] segment along z, centred, swept by ``radius``."""
    T = np.eye(4) if T is None else _pose(T, "pose")
    h = _positive(length, "length", zero=True) / 2
    return Shape(SEGMENT, _positive(radius, "radius"), (h, 0.0, 0.0), T, source="capsule")


def box(size: Any, T: Any = None) -> Shape:
    """A box of edge lengths ``size`` (x, y, z) [m], centred."""
    T = np.eye(4) if T is None else _pose(T, "pose")
    try:
        s = np.asarray(size, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise InputError("size", f"expected three lengths [m], got {size!r}") from None
    if s.shape != (3,):
        raise InputError("size", f"expected three lengths [m], got {size!r}")
    h = [_positive(x, "size") / 2 for x in s]
    return Shape(BOX, 0.0, (h[0], h[1], h[2]), T, source="box")


def cylinder(radius: Any, length: Any, T: Any = None) -> Shape:
    """A cylinder of ``radius`` and ``length`` [m] along its local z, centred (as URDF)."""
    T = np.eye(4) if T is None else _pose(T, "pose")
    r = _positive(radius, "radius")
    h = _positive(length, "length") / 2
    return Shape(CYLINDER, 0.0, (r, h, 0.0), T, source="cylinder")


def hull_of(points: NDArray[np.float64], T: Any = None, *, source: str = "hull") -> Shape:
    """The convex hull of ``points`` (N, 3) [m] as one exact convex shape."""
    T = np.eye(4) if T is None else _pose(T, "pose")
    v = _hull_vertices(np.asarray(points, dtype=np.float64))
    return Shape(HULL, 0.0, (0.0, 0.0, 0.0), T, hull=v, source=source)


def mesh_shape(vertices: Any, faces: Any, T: Any = None, *, source: str = "mesh") -> Shape:
    """A triangle mesh (vertices (V, 3) [m], faces (F, 3)): its hull, exact when convex.

    A mesh that is not convex (see :data:`CONVEX_GAP`), or not closed, keeps its triangles
    for the exact check; its hull is then a conservative stand-in for the compiled checks.
    """
    T = np.eye(4) if T is None else _pose(T, "pose")
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    hv = _hull_vertices(v)
    exact = _is_convex(v, f, hv)
    return Shape(HULL, 0.0, (0.0, 0.0, 0.0), T, hull=hv,
                 mesh=None if exact else (v, f), source=source)  # fmt: skip


def _hull_vertices(v: NDArray[np.float64]) -> NDArray[np.float64]:
    from scipy.spatial import ConvexHull, QhullError

    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0 or not np.all(np.isfinite(v)):
        raise InputError("points", "expected finite points of shape (N, 3)")
    if len(v) < 4:
        return np.ascontiguousarray(v)
    try:
        h = ConvexHull(v)
    except QhullError:
        # flat (coplanar or collinear) points: every point is kept; support needs no faces
        return np.ascontiguousarray(np.unique(v, axis=0))
    return np.ascontiguousarray(v[h.vertices])


def _is_convex(v: NDArray[np.float64], f: NDArray[np.int64], hv: NDArray[np.float64]) -> bool:
    from scipy.spatial import ConvexHull, QhullError

    if len(f) == 0 or len(hv) < 4:
        return False
    try:
        h = ConvexHull(hv)
    except QhullError:
        return False
    tri = v[f]
    # signed volume of the mesh (divergence theorem); a mesh that is not closed and
    # consistently wound gives a volume that differs from its hull's
    vol = float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0)
    gap = (h.volume - abs(vol)) / max(h.area, 1e-300)
    return bool(abs(gap) <= CONVEX_GAP and _closed(f))


def _hull_faces(hv: NDArray[np.float64]) -> NDArray[np.int64] | None:
    from scipy.spatial import ConvexHull, QhullError

    if len(hv) < 4:
        return None
    try:
        return np.asarray(ConvexHull(hv).simplices, dtype=np.int64)
    except QhullError:
        return None


def _closed(f: NDArray[np.int64]) -> bool:
    # every edge used by exactly two faces, once in each direction
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    fwd = {tuple(x) for x in e.tolist()}
    return len(fwd) == len(e) and all((b, a) in fwd for a, b in fwd)
