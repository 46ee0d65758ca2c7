"""A scene packed into the flat arrays its compiled checks read, with their work arrays."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armature.collision._boxes import BOX_COLUMNS, node_boxes
from armature.collision._hull_table import hull_table
from armature.collision._kernels._gjk import BOX, HULL, POINT, SEGMENT
from armature.collision._shapes import Shape

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["Pack", "pack"]


@dataclass(eq=False)
class Pack:
    """The arrays of :mod:`armature.collision._kernels._scene` for one scene state.

    ``names[o]`` is object o's name (a link, or a scene object), ``shapes[s]`` the
    :class:`Shape` of row s; ``pair_names[p]`` the two names of checked pair p.
    """

    tree: tuple[NDArray[Any], ...]
    T_wr: NDArray[np.float64]
    ob_i: NDArray[np.int64]
    ob_b: NDArray[np.float64]
    sh_i: NDArray[np.int64]
    sh_f: NDArray[np.float64]
    sh_T: NDArray[np.float64]
    sh_b: NDArray[np.float64]
    sh_x: NDArray[np.int64]
    px_i: NDArray[np.int64]
    px_f: NDArray[np.float64]
    px_T: NDArray[np.float64]
    verts: NDArray[np.float64]
    pairs: NDArray[np.int64]
    n_robot: int
    names: tuple[str, ...]
    shapes: tuple[Shape, ...]
    # work arrays: poses of the tree's segments, objects and shapes; world sphere centres
    frames: NDArray[np.float64]
    W_ob: NDArray[np.float64]
    W_sh: NDArray[np.float64]
    W_px: NDArray[np.float64]
    c_sh: NDArray[np.float64]
    c_ob: NDArray[np.float64]
    # the non-convex meshes' triangles (see _kernels._mesh)
    tri_i: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros((1, 3), np.int64))
    tri_f: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros((1, 4)))
    tri_b: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros((1, 4)))
    grp: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros((1, 2), np.int64))
    grp_b: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros((1, 4)))
    sh_m: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros((1, 3), np.int64))
    # the hulls' and meshes' sphere covers and inner spheres (see _cover): spheres (C, 4)
    # in the object's frame, (first, cover count, inner count) per shape (0: none); work:
    # world centres, per-shape stamp of the check that posed them, and the check counter
    cv: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros((1, 4)))
    sh_c: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros((1, 3), np.int64))
    cv_w: NDArray[np.float64] = dataclasses.field(default_factory=lambda: np.zeros((1, 3)))
    cv_t: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros(1, np.int64))
    tick: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros(1, np.int64))
    # each mesh's binary sphere tree over its triangles (see _tree): nodes (N, 3) int
    # (first triangle, count, right child), their bounds (N, 19) in the shape frame (a
    # sphere (4), then a box (15, see _boxes)), and (root, node count) per shape (count 0:
    # no mesh)
    nd_i: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros((1, 3), np.int64))
    nd_b: NDArray[np.float64] = dataclasses.field(
        default_factory=lambda: np.zeros((1, 4 + BOX_COLUMNS))
    )
    sh_n: NDArray[np.int64] = dataclasses.field(default_factory=lambda: np.zeros((1, 2), np.int64))
    # checks a second the planner measured on this pack (0: none yet; see _planning._measured)
    plan_rate: float = 0.0
    _S: tuple[Any, ...] | None = None
    _B: tuple[NDArray[Any], ...] | None = None
    # each checked pair's motion rates per joint (see _advance.rates), once computed
    _C: NDArray[np.float64] | None = None
    _terms: tuple[NDArray[Any], ...] | None = None

    @property
    def any_inexact(self) -> bool:
        """Whether some shape is a hull standing in for a non-convex mesh."""
        return bool(self.sh_x.any())

    def pair_names(self, p: int) -> tuple[str, str]:
        """The names of checked pair p."""
        return self.names[int(self.pairs[p, 0])], self.names[int(self.pairs[p, 1])]

    def kernel_args(self) -> tuple[Any, ...]:
        """The packed scene as the kernels' one tuple argument (see ``_kernels._scene``)."""
        if self._S is None:
            self._S = (
                *self.tree, self.T_wr, self.ob_i, self.ob_b, self.sh_i, self.sh_f, self.sh_T,
                self.sh_b, self.sh_x, self.px_i, self.px_f, self.px_T, self.verts, self.pairs,
                self.n_robot, self.frames, self.W_ob, self.W_sh, self.W_px, self.c_sh,
                self.c_ob, self.tri_i, self.tri_f, self.tri_b, self.grp, self.grp_b, self.sh_m,
                self.cv, self.sh_c, self.cv_w, self.cv_t, self.tick, self.nd_i, self.nd_b,
                self.sh_n,
            )  # fmt: skip
        return self._S

    def block_args(self) -> tuple[NDArray[Any], ...]:
        """The spheres of the block checks (see ``_kernels._block``): (b_sph, b_T, b_sh, b_so).

        Each shape's outer spheres then its inner ones, in its owner's frame: a hull's or
        mesh's cover and inner spheres; a sphere primitive is both its own; a link's box
        has its box's (see :func:`box_spheres`); other primitives have none (their closed
        forms decide).
        """
        if self._B is None:
            n = len(self.sh_i)
            b_so = np.zeros(max(n, 1), dtype=np.int64)
            for o, (_, lo, count) in enumerate(self.ob_i):
                b_so[lo : lo + count] = o
            rows: list[NDArray[np.float64]] = []
            b_sh = np.zeros((max(n, 1), 3), dtype=np.int64)
            first = 0
            for s in range(n):
                c0, n_out, n_in = (int(x) for x in self.sh_c[s])  # sh_c has max(S, 1) rows
                if n_out > 0:
                    sph = self.cv[c0 : c0 + n_out + n_in]
                elif self.sh_i[s, 0] == POINT:
                    sph = np.array([[*self.sh_T[s, :, 3], self.sh_f[s, 0]]] * 2)
                    n_out, n_in = 1, 1
                elif self.sh_i[s, 0] == BOX and b_so[s] < self.n_robot:
                    out, ins = box_spheres(self.shapes[s])
                    sph = np.concatenate([out, ins])
                    n_out, n_in = len(out), len(ins)
                else:
                    continue
                b_sh[s] = (first, n_out, n_in)
                rows.append(sph)
                first += len(sph)
            b_sph = np.ascontiguousarray(np.concatenate(rows) if rows else np.zeros((1, 4)))
            self._B = (b_sph, np.ascontiguousarray(b_sph.T), b_sh, b_so)
        return self._B


_BOX_SPHERES = 8  # spheres in a link box's cover (the Panda's finger pads are 2 cm boxes)


def box_spheres(s: Shape) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A box's cover and inner spheres (K, 4) in its owner's frame, as a hull's (``_cover``).

    For the block checks: a link's box against a cylinder or capsule has no closed form
    there, its spheres against their closed forms decide. Cached on the shape.
    """
    key = ("box spheres", _BOX_SPHERES)
    got = s._covers.get(key)
    if got is None:
        h = np.array(s.params)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
        twin = dataclasses.replace(s, kind=HULL, hull=corners, params=(0.0, 0.0, 0.0), _covers={})
        out = twin.cover(_BOX_SPHERES)
        got = (np.zeros((0, 4)), np.zeros((0, 4))) if out is None else (
            out, twin.inner_spheres(_BOX_SPHERES))  # fmt: skip
        s._covers[key] = got
    return got  # type: ignore[no-any-return]


def proxy(s: Shape) -> tuple[int, float, tuple[float, float, float], NDArray[np.float64]]:
    """A cheap convex shape holding s: a hull's bounding capsule, else s itself.

    Returns ``(kind, radius, params, T)`` with T the proxy's pose in the owner's frame. The
    capsule's axis is the hull's principal axis; its radius the farthest vertex from that
    axis; its segment as short as still holds every vertex. A capsule is convex, so holding
    the vertices it holds the hull.
    """
    if s.kind != HULL or s.hull is None or len(s.hull) < 2:
        return s.kind, s.radius, s.params, s.T
    v = s.hull
    c = v.mean(axis=0)
    _, _, Vt = np.linalg.svd(v - c, full_matrices=False)
    ax = Vt[0]
    t = (v - c) @ ax
    perp = np.linalg.norm((v - c) - np.outer(t, ax), axis=1)
    r = float(perp.max()) * (1 + 1e-9) + 1e-12
    reach = np.sqrt(np.maximum(r * r - perp * perp, 0.0))
    # vertex i is within r of the segment [a, b] when a <= t_i + reach_i and b >= t_i - reach_i
    a, b = float(np.min(t + reach)), float(np.max(t - reach))
    if a > b:  # a single point does: the capsule is a sphere
        a = b = 0.5 * (a + b)
    mid, half = 0.5 * (a + b), 0.5 * (b - a)
    T = np.eye(4)
    T[:3, :3] = _frame_z(ax)
    T[:3, 3] = c + mid * ax
    return SEGMENT, r + s.radius, (half, 0.0, 0.0), s.T @ T


def _frame_z(z: NDArray[np.float64]) -> NDArray[np.float64]:
    # a rotation whose third column is the unit vector z
    x = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = x - z * float(x @ z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


_GROUP = 16  # triangles per leaf group of a mesh's sphere tree


def _spheres(P: NDArray[np.float64]) -> NDArray[np.float64]:
    # bounding spheres (K, 4) of point sets P (K, n, 3): centroid and farthest point
    c = P.mean(axis=1)
    r = np.linalg.norm(P - c[:, None, :], axis=2).max(axis=1)
    return np.hstack([c, (r * (1 + 1e-9) + 1e-12)[:, None]])


def _groups(cent: NDArray[np.float64], idx: NDArray[np.int64], out: list[NDArray[np.int64]]):
    # split triangles (by centroid) along their widest axis until groups are small; within
    # a group too, so that halving any range of the final order splits it in space (the
    # binary tree of _tree)
    if len(idx) <= _GROUP:
        leaves: list[NDArray[np.int64]] = []
        _split(cent, idx, 1, leaves)
        out.append(np.concatenate(leaves))
        return
    c = cent[idx]
    axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
    order = idx[np.argsort(c[:, axis], kind="stable")]
    half = len(order) // 2
    _groups(cent, order[:half], out)
    _groups(cent, order[half:], out)


def _split(cent: NDArray[np.float64], idx: NDArray[np.int64], size: int, out: list[Any]) -> None:
    if len(idx) <= size:
        out.append(idx)
        return
    c = cent[idx]
    axis = int(np.argmax(c.max(axis=0) - c.min(axis=0)))
    order = idx[np.argsort(c[:, axis], kind="stable")]
    half = len(order) // 2
    _split(cent, order[:half], size, out)
    _split(cent, order[half:], size, out)


_LEAF = 2  # triangles per leaf of a mesh's binary sphere tree


def _tree(P: NDArray[np.float64], first: int, nodes: list[tuple[int, int, int]],
          spheres: list[tuple[float, ...]], depth: list[int]) -> None:  # fmt: skip
    """A binary sphere tree over triangles P (n, 3, 3) (numbered from ``first``), preorder.

    Node rows ``(first triangle, count, right child)`` (right child -1 at a leaf; the left
    child is the next row), spheres holding their triangles' corners, and depths.
    """

    def build(lo: int, hi: int, d: int) -> None:
        k = len(nodes)
        depth.append(d)
        pts = P[lo:hi].reshape(-1, 3)
        c = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        r = float(np.sqrt(((pts - c) ** 2).sum(axis=1).max()))
        spheres.append((*c, r * (1 + 1e-9) + 1e-12))
        nodes.append((first + lo, hi - lo, -1))
        if hi - lo <= _LEAF:
            return
        mid = (lo + hi) // 2
        build(lo, mid, d + 1)
        right = len(nodes)
        build(mid, hi, d + 1)
        nodes[k] = (first + lo, hi - lo, right)

    build(0, len(P), 0)


_EDGE = 0.02  # [m] a non-convex mesh's triangles are split until their edges are this short
_GROWTH = 16  # ... or until they are this many times as many


def _subdivided(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """Triangles P (F, 3, 3) split at their longest edges' midpoints: the same surface.

    Long thin triangles (a cylinder's sides) have large bounding spheres, which cull
    nothing near them; halves of them cull, so the triangle searches visit fewer pairs.
    """
    cap = _GROWTH * len(P)
    while len(P) < cap:
        e = np.stack([P[:, 1] - P[:, 0], P[:, 2] - P[:, 1], P[:, 0] - P[:, 2]], axis=1)
        length = np.linalg.norm(e, axis=2)
        k = np.argmax(length, axis=1)
        long = length[np.arange(len(P)), k] > _EDGE
        if not long.any():
            break
        idx = np.flatnonzero(long)[: cap - len(P)]
        T = P[idx]
        kk = k[idx]
        # the longest edge runs from corner kk to corner kk + 1; the other corner is kk + 2
        a = T[np.arange(len(T)), kk]
        b = T[np.arange(len(T)), (kk + 1) % 3]
        c = T[np.arange(len(T)), (kk + 2) % 3]
        mid = 0.5 * (a + b)
        first = np.stack([a, mid, c], axis=1)  # both halves keep the winding of a, b, c
        second = np.stack([mid, b, c], axis=1)
        keep = np.ones(len(P), dtype=bool)
        keep[idx] = False
        P = np.concatenate([P[keep], first, second])
    return np.ascontiguousarray(P)


def _mesh_arrays(s: Shape) -> tuple[NDArray[Any], ...]:
    """A non-convex mesh's triangles (split, in group order), groups and tree, shape frame.

    ``(P (F, 3, 3), tri_b (F, 4), grp (G, 2), grp_b (G, 4), nodes (N, 3), bounds (N, 19))``
    with triangle and node numbers local to the mesh; a node's bounds are its sphere (4)
    and its box (15, see :func:`._boxes.node_boxes`). Cached on the shape (its copies that
    ``moved`` makes share it): packing a scene again (an object added, moved) costs no
    rebuild.
    """
    key = ("triangles", _EDGE, _GROUP, _LEAF, "boxes")
    got = s._covers.get(key)
    if got is not None:
        return got  # type: ignore[no-any-return]
    assert s.mesh is not None
    v, f = s.mesh
    P = _subdivided(v[f])  # (F, 3, 3)
    tb = _spheres(P)
    groups: list[NDArray[np.int64]] = []
    _groups(tb[:, :3], np.arange(len(P)), groups)
    order = np.concatenate(groups)
    P, tb = np.ascontiguousarray(P[order]), np.ascontiguousarray(tb[order])
    grp, grp_b = [], []
    first = 0
    for g in groups:
        sph = tb[first : first + len(g)]
        c = (sph[:, :3].min(axis=0) + sph[:, :3].max(axis=0)) / 2
        r = float(np.max(np.linalg.norm(sph[:, :3] - c, axis=1) + sph[:, 3]))
        grp.append((first, len(g)))
        grp_b.append((*c, r * (1 + 1e-9) + 1e-12))
        first += len(g)
    nodes: list[tuple[int, int, int]] = []
    spheres: list[tuple[float, ...]] = []
    depth: list[int] = []
    _tree(P, 0, nodes, spheres, depth)
    nd = np.array(nodes, dtype=np.int64).reshape(-1, 3)
    boxes = node_boxes(P, nd, np.array(depth, dtype=np.int64))
    out = (
        P,
        tb,
        np.array(grp, dtype=np.int64).reshape(-1, 2),
        np.array(grp_b, dtype=np.float64).reshape(-1, 4),
        nd,
        np.ascontiguousarray(np.hstack([np.array(spheres).reshape(-1, 4), boxes])),
    )
    s._covers[key] = out
    return out


def _triangles(rows: list[tuple[Shape, int, int]], nv: int):
    """The meshes' triangle arrays, groups and per-shape ranges; their vertices to append."""
    parts: list[tuple[NDArray[Any], ...]] = []
    sh_m: list[tuple[int, int, int]] = []
    sh_n: list[tuple[int, int]] = []
    n_tri = n_grp = n_nd = 0
    for s, _, _ in rows:
        if s.mesh is None:
            sh_m.append((0, 0, 0))
            sh_n.append((0, 0))
            continue
        P, tb, grp, grp_b, nd, nd_b = _mesh_arrays(s)
        F = len(P)
        tri_i = np.column_stack([np.full(F, HULL), nv + 3 * np.arange(F), np.full(F, 3)])
        g = grp + np.array([n_tri, 0])
        right = np.where(nd[:, 2] >= 0, nd[:, 2] + n_nd, -1)
        nd = np.column_stack([nd[:, 0] + n_tri, nd[:, 1], right])
        parts.append((tri_i, P.reshape(-1, 3), tb, g, grp_b, nd, nd_b))
        sh_m.append((n_grp, len(grp), int(s.closed())))
        sh_n.append((n_nd, len(nd)))
        n_tri += F
        n_grp += len(grp)
        n_nd += len(nd)
        nv += 3 * F
    if not parts:
        return None

    def cat(k: int, dtype: Any) -> NDArray[Any]:
        return np.ascontiguousarray(np.concatenate([p[k] for p in parts]), dtype=dtype)

    return (
        cat(0, np.int64),
        np.zeros((n_tri, 4)),
        cat(2, np.float64),
        cat(3, np.int64),
        cat(4, np.float64),
        np.array(sh_m, dtype=np.int64),
        [p[1] for p in parts],
        cat(5, np.int64),
        cat(6, np.float64),
        np.array(sh_n, dtype=np.int64),
    )


def _bounding(shapes: Sequence[Shape]) -> tuple[NDArray[np.float64], float]:
    cs = [s.bounding_sphere() for s in shapes]
    if len(cs) == 1:
        return cs[0]
    pts = np.array([c for c, _ in cs])
    centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
    r = max(float(np.linalg.norm(c - centre)) + rad for c, rad in cs)
    return centre, r * (1 + 1e-12)


def pack(
    robot: Robot,
    links: dict[str, list[Shape]],
    objects: dict[str, list[Shape]],
    pairs: Sequence[tuple[str, str]],
    *,
    covers: bool = True,
    owners: Mapping[str, str] | None = None,
) -> Pack:
    """Pack a robot's link shapes (link frames) and scene objects (world) with checked pairs.

    ``owners`` names the link of a ``links`` entry that is not a link itself (an object
    the robot holds, its shapes in that link's frame).

    ``covers=False`` leaves out the sphere covers (the checks then cull by bounding spheres
    and capsules only): the same answers, slower; for tests of the covers.
    """
    t = robot._tree
    tree = (
        t.parent, t.T_fixed, t.code, t.axis, robot._qidx, robot._mult, robot._offset,
    )  # fmt: skip
    T_wr = np.ascontiguousarray((robot._base @ np.linalg.inv(robot._T_root_base))[:3])
    names = [*links, *objects]
    index = {n: i for i, n in enumerate(names)}
    owned = dict(owners or {})
    ob_i: list[tuple[int, int, int]] = []
    ob_b: list[tuple[float, ...]] = []
    rows: list[tuple[Shape, int, int]] = []
    verts: list[NDArray[np.float64]] = []
    nv = 0
    for n, shapes in [*links.items(), *objects.items()]:
        seg = t.link_segment.get(owned.get(n, n), -1) if n in links else -2
        ob_i.append((seg, len(rows), len(shapes)))
        c, r = _bounding(shapes)
        ob_b.append((*c, r))
        for s in shapes:
            first, count = 0, 0
            if s.hull is not None:
                first, count = nv, len(s.hull)
                verts.append(s.hull)
                nv += count
            rows.append((s, first, count))
    tris = _triangles(rows, nv)
    if tris is not None:
        verts += tris[6]
    # the hulls' neighbour tables after every vertex (see _hull_table): their rows in sh_i
    nv = sum(len(v) for v in verts)
    tables: list[int] = []
    for s, f, _ in rows:
        tab = hull_table(s.hull, f, nv) if s.hull is not None else None
        tables.append(-1 if tab is None else nv)
        if tab is not None:
            verts.append(tab)
            nv += len(tab)
    S = len(rows)
    sh_i = np.array([(s.kind, f, c, a) for (s, f, c), a in zip(rows, tables, strict=True)],
                    dtype=np.int64).reshape(S, 4)  # fmt: skip
    sh_f = np.array([(s.radius, *s.params) for s, _, _ in rows], dtype=np.float64).reshape(S, 4)
    sh_T = np.ascontiguousarray(np.array([s.T[:3] for s, _, _ in rows]).reshape(S, 3, 4))
    sh_b = np.array([(*c, r) for c, r in (s.bounding_sphere() for s, _, _ in rows)])
    sh_x = np.array([0 if s.exact else 1 for s, _, _ in rows], dtype=np.int64)
    pxs = [proxy(s) for s, _, _ in rows]
    px_i = np.array([(k, 0, 0) for k, _, _, _ in pxs], dtype=np.int64).reshape(S, 3)
    px_f = np.array([(r, *p) for _, r, p, _ in pxs], dtype=np.float64).reshape(S, 4)
    px_T = np.ascontiguousarray(np.array([T[:3] for _, _, _, T in pxs]).reshape(S, 3, 4))
    P = np.array([(index[a], index[b]) for a, b in pairs], dtype=np.int64).reshape(-1, 2)
    n_obj = len(names)
    W_sh = np.zeros((S, 3, 4))
    W_px = np.zeros((S, 3, 4))
    c_sh = np.zeros((S, 3))
    W_ob = np.zeros((n_obj, 3, 4))
    c_ob = np.zeros((n_obj, 3))
    # world objects are posed once: their shapes' poses are already world poses
    for o in range(len(links), n_obj):
        W_ob[o, :, :3] = np.eye(3)
        c_ob[o] = ob_b[o][:3]
        lo, count = ob_i[o][1], ob_i[o][2]
        for k in range(lo, lo + count):
            W_sh[k] = sh_T[k]
            W_px[k] = px_T[k]
            c_sh[k] = sh_b[k, :3]
    # each shape's cover, then its inner spheres (see Shape.cover, Shape.inner_spheres)
    sh_c = np.zeros((max(S, 1), 3), dtype=np.int64)
    blocks: list[NDArray[np.float64]] = []
    n_cv = 0
    for k, (s, _, _) in enumerate(rows):
        sph = s.cover() if covers else None
        if sph is None:
            continue
        ins = s.inner_spheres()
        sh_c[k] = (n_cv, len(sph), len(ins))
        blocks += [sph, ins]
        n_cv += len(sph) + len(ins)
    cv = np.ascontiguousarray(np.concatenate(blocks) if n_cv else np.zeros((1, 4)))
    mesh: dict[str, Any] = {}
    if tris is not None:
        keys = ("tri_i", "tri_f", "tri_b", "grp", "grp_b", "sh_m")
        mesh = dict(zip(keys, tris[:6], strict=True))
        mesh.update(nd_i=tris[7], nd_b=tris[8], sh_n=tris[9])
    else:
        mesh = {"sh_m": np.zeros((max(S, 1), 3), dtype=np.int64),
                "sh_n": np.zeros((max(S, 1), 2), dtype=np.int64)}  # fmt: skip
    return Pack(
        **mesh,
        cv=cv,
        sh_c=sh_c,
        cv_w=np.zeros((max(n_cv, 1), 3)),
        cv_t=np.full(max(S, 1), -1, dtype=np.int64),
        tick=np.zeros(1, dtype=np.int64),
        tree=tree,
        T_wr=T_wr,
        ob_i=np.array(ob_i, dtype=np.int64).reshape(n_obj, 3),
        ob_b=np.array(ob_b, dtype=np.float64).reshape(n_obj, 4),
        sh_i=sh_i,
        sh_f=sh_f,
        sh_T=sh_T,
        sh_b=np.ascontiguousarray(sh_b.reshape(S, 4)),
        sh_x=sh_x,
        px_i=px_i,
        px_f=px_f,
        px_T=px_T,
        verts=np.ascontiguousarray(np.concatenate(verts) if verts else np.zeros((1, 3))),
        pairs=P,
        n_robot=len(links),
        names=tuple(names),
        shapes=tuple(s for s, _, _ in rows),
        frames=np.zeros((max(len(t.parent), 1), 3, 4)),
        W_ob=W_ob,
        W_sh=W_sh,
        W_px=W_px,
        c_sh=c_sh,
        c_ob=c_ob,
    )
