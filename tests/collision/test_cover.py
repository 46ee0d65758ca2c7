"""The fast paths of the checks change no answer: sphere covers, split triangles, trees.

* a cover holds its shape: every point of the solid (surface samples, and points inside
  it by an independent winding number) lies in one of its spheres;
* an inner sphere is inside its shape (every facet plane's inner side; for a mesh, the
  winding number, and no closer to the surface than its radius);
* splitting a non-convex mesh's long triangles keeps its surface (same area, every piece
  inside a triangle of the original);
* each node sphere and box of a mesh's tree holds its triangles;
* checks with the covers and trees answer as the checks without them (which search every
  triangle group), at random configurations and at configurations bisected to within
  1e-4 rad of a contact, at margin 0 and at a margin; and the trees' distances are the
  group search's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from armature.collision._cover import cover
from armature.collision._kernels import _scene as K
from armature.collision._pack import _subdivided, pack
from armature.collision._shapes import hull_of
from tests.collision._reference import (
    PANDA,
    PANDA_SRDF,
    UR5,
    UR5_SRDF,
    tabletop_scene,
    winding_number,
)


@pytest.fixture(scope="module")
def panda() -> Any:
    return tabletop_scene(PANDA, PANDA_SRDF, "panda_link0")


@pytest.fixture(scope="module")
def ur5() -> Any:
    return tabletop_scene(UR5, UR5_SRDF, "base_link")


def _solid_points(v: np.ndarray, f: np.ndarray, hull: np.ndarray, n: int, seed: int) -> Any:
    """Points of the closed solid (v, f): vertices, surface samples, and inner points."""
    rng = np.random.default_rng(seed)
    T = v[f]
    w = rng.dirichlet(np.ones(3), size=(len(f), 4))
    surface = np.einsum("fkj,fjd->fkd", w, T).reshape(-1, 3)
    # points of the hull (convex combinations), kept where the winding number says inside
    cand = rng.dirichlet(np.full(len(hull), 0.05), size=n) @ hull
    inner = np.array([p for p in cand if winding_number(p, v, f) > 0.5]).reshape(-1, 3)
    return np.vstack([v, surface, inner])


def _held(points: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[:, None, :] - spheres[None, :, :3], axis=2) - spheres[None, :, 3]
    return d.min(axis=1)


def _mesh_shapes(scene: Any) -> list[Any]:
    return [s for n in scene.links for s in scene.shapes(n) if s.hull is not None]


@pytest.mark.parametrize("which", ["panda", "ur5"])
def test_cover_holds_the_links(which: str, request: Any) -> None:
    scene = request.getfixturevalue(which)
    for s in _mesh_shapes(scene):
        spheres = s.cover()
        assert spheres is not None, s.source
        if s.mesh is not None:
            v, f = s.mesh
        else:
            from scipy.spatial import ConvexHull

            v, f = s.hull, ConvexHull(s.hull).simplices
        pts = _solid_points(v, f, s.hull, 600, seed=1)
        pts = pts @ s.T[:3, :3].T + s.T[:3, 3]  # the cover is in the owner's frame
        worst = float(_held(pts, spheres).max())
        assert worst <= 0.0, f"{s.source}: a point {worst:.3g} m outside its cover"


@pytest.mark.parametrize("which", ["panda", "ur5"])
def test_inner_spheres_are_inside(which: str, request: Any) -> None:
    from scipy.spatial import ConvexHull

    scene = request.getfixturevalue(which)
    rng = np.random.default_rng(4)
    n_inner = 0
    for s in _mesh_shapes(scene):
        spheres = s.inner_spheres()
        n_inner += len(spheres)
        T_inv = np.linalg.inv(s.T)
        for c, r in zip(spheres[:, :3], spheres[:, 3], strict=True):
            # points on the sphere and inside it, back in the shape frame
            d = rng.normal(size=(64, 3))
            d /= np.linalg.norm(d, axis=1)[:, None]
            pts = c + d * (r * np.r_[np.ones(48), rng.uniform(0, 1, 16)])[:, None]
            pts = pts @ T_inv[:3, :3].T + T_inv[:3, 3]
            if s.mesh is None:
                eq = ConvexHull(s.hull).equations
                assert np.all(pts @ eq[:, :3].T + eq[:, 3] <= 1e-12), s.source
            else:
                v, f = s.mesh
                assert all(winding_number(p, v, f) > 0.5 for p in pts[::4]), s.source
                # and apart from the surface: the sphere's boundary does not cross it
                from armature.collision._cover import _surface_distance

                centre = (c - s.T[:3, 3]) @ s.T[:3, :3]
                assert _surface_distance(centre, v[f]) >= r
    assert n_inner > 0


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    hnp.arrays(np.float64, (12, 3), elements=st.floats(-0.3, 0.3, allow_subnormal=False)),
    st.integers(2, 24),
)
def test_cover_holds_a_random_convex_hull(points: np.ndarray, count: int) -> None:
    from scipy.spatial import ConvexHull, QhullError

    try:
        H = ConvexHull(points)
    except QhullError:
        return  # flat: no cover (the checks use the capsule and GJK)
    if H.volume < 1e-9:
        return
    s = hull_of(points)
    spheres = cover(s.hull, ConvexHull(s.hull).simplices, s.hull, count)
    assert spheres is not None and len(spheres) <= count
    pts = _solid_points(s.hull, ConvexHull(s.hull).simplices, s.hull, 300, seed=2)
    assert float(_held(pts, spheres).max()) <= 0.0


@settings(max_examples=15, deadline=None, derandomize=True)
@given(
    hnp.arrays(np.float64, (10, 3), elements=st.floats(-0.3, 0.3, allow_subnormal=False)),
    st.integers(0, 9),
    st.floats(1e-6, 0.05),
)
def test_covers_made_before_are_the_inputs_own(points: np.ndarray, i: int, dx: float) -> None:
    # cover() keeps what it made by its inputs' bytes: a repeat is the fresh computation's
    # answer, a caller's edit of it changes nothing kept, and one moved vertex is new input
    from scipy.spatial import ConvexHull, QhullError

    from armature.collision._cover import _cover

    try:
        f = ConvexHull(points).simplices
    except QhullError:
        return
    first = cover(points, f, points, 8)
    if first is None:
        return
    first[:] = np.nan
    again = cover(points, f, points, 8)
    assert again is not None and np.array_equal(again, _cover(points, f, points, 8))
    moved = points.copy()
    moved[i, 0] += dx
    try:
        g = ConvexHull(moved).simplices
    except QhullError:
        return
    got, fresh = cover(moved, g, moved, 8), _cover(moved, g, moved, 8)
    assert (got is None and fresh is None) or np.array_equal(got, fresh)


@settings(max_examples=20, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1))
def test_subdivision_keeps_the_surface(seed: int) -> None:
    def area(T: np.ndarray) -> np.ndarray:
        return 0.5 * np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1)

    P = np.random.default_rng(seed).uniform(-0.2, 0.2, (5, 3, 3))
    assume(bool(np.all(area(P) > 1e-6)))
    Q = _subdivided(P)
    assert len(Q) > len(P)  # edges up to 0.7 m: split
    assert abs(area(Q).sum() - area(P).sum()) <= 1e-9 * area(P).sum()
    # each piece lies in an original triangle (barycentric weights in [0, 1]) with the
    # same winding (the parity test and the crossing tests depend on neither)
    for T in Q:
        ok = False
        for A in P:
            M = np.column_stack([A[1] - A[0], A[2] - A[0]])
            uv, *_ = np.linalg.lstsq(M, (T - A[0]).T, rcond=None)
            inside = np.all(uv >= -1e-9) and np.all(uv.sum(axis=0) <= 1 + 1e-9)
            if inside and np.allclose(A[0] + (M @ uv).T, T, atol=1e-12):
                n_a = np.cross(A[1] - A[0], A[2] - A[0])
                n_t = np.cross(T[1] - T[0], T[2] - T[0])
                ok = float(n_a @ n_t) > 0
                break
        assert ok, T


@pytest.mark.parametrize("which", ["ur5"])
def test_tree_spheres_hold_their_triangles(which: str, request: Any) -> None:
    P = request.getfixturevalue(which)._packed()
    assert len(P.nd_i) > 1
    for k in range(len(P.shapes)):
        root, count = P.sh_n[k]
        if count == 0:
            continue
        for a in range(root, root + count):
            first, n, right = P.nd_i[a]
            corners = P.verts[P.tri_i[first : first + n, 1][:, None] + np.arange(3)].reshape(-1, 3)
            d = np.linalg.norm(corners - P.nd_b[a, :3], axis=1)
            assert d.max() <= P.nd_b[a, 3]
            if right >= 0:  # the children split the node's triangles
                assert (
                    P.nd_i[a + 1, 0] == first and P.nd_i[right, 0] + P.nd_i[right, 1] == first + n
                )


@pytest.mark.parametrize("which", ["ur5"])
def test_tree_boxes_hold_their_triangles(which: str, request: Any) -> None:
    # every node's box (centre, orthonormal axes, half extents) holds its triangles'
    # corners, and is thin where the patch is flat: a leaf's box no thicker than its
    # triangles' spread off their mean plane allows
    P = request.getfixturevalue(which)._packed()
    box = P.nd_b[:, 4:]
    assert box.shape[1] == 15
    for k in range(len(P.shapes)):
        root, count = P.sh_n[k]
        for a in range(root, root + count):
            first, n, right = P.nd_i[a]
            corners = P.verts[P.tri_i[first : first + n, 1][:, None] + np.arange(3)].reshape(-1, 3)
            U = box[a, 3:12].reshape(3, 3)
            np.testing.assert_allclose(U @ U.T, np.eye(3), atol=1e-12)
            local = (corners - box[a, :3]) @ U.T
            assert np.all(np.abs(local) <= box[a, 12:15]), (k, a)
            if right < 0 and n == 1:  # one triangle: its box is flat
                assert box[a, 12:15].min() <= 1e-9 * (1 + np.abs(corners).max())


def _near_contact(scene: Any, n: int, seed: int) -> np.ndarray:
    """Configurations within 1e-4 rad (max norm) of a change of the check's answer."""
    r = scene.robot
    rng = np.random.default_rng(seed)
    Q = rng.uniform(r.lower, r.upper, (4 * n, r.dof))
    hit = scene.in_collision(Q)
    free, coll = Q[~hit], Q[hit]
    out = []
    for a, b in zip(free[:n], coll[:n], strict=False):
        for _ in range(20):
            mid = 0.5 * (a + b)
            if scene.in_collision(mid):
                b = mid
            else:
                a = mid
            if np.abs(a - b).max() < 1e-4:
                break
        out += [a, b, 0.5 * (a + b)]
    return np.array(out)


@pytest.mark.parametrize("which", ["panda", "ur5"])
@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_covers_change_no_answer(which: str, margin: float, request: Any) -> None:
    scene = request.getfixturevalue(which)
    r = scene.robot
    with_covers = scene._packed()
    without = pack(r, scene._links, scene._objects, scene._checked(), covers=False)
    assert with_covers.sh_c[:, 1].any() and not without.sh_c[:, 1].any()
    rng = np.random.default_rng(7)
    Q = np.vstack([rng.uniform(r.lower, r.upper, (300, r.dof)), _near_contact(scene, 40, 8)])
    Q = np.ascontiguousarray(Q)
    got = {}
    for name, P in (("covers", with_covers), ("plain", without)):
        st_ = np.empty(len(Q), dtype=np.int64)
        K.check_batch(P.kernel_args(), Q, margin, st_)
        got[name] = st_
    bad = np.flatnonzero(got["covers"] != got["plain"])
    assert len(bad) == 0, f"{which}: answers differ at {Q[bad[:3]]}"
    # and the exact distance says the same (distance <= margin iff in contact within it)
    for q, s in zip(Q[::25], got["covers"][::25], strict=True):
        assert (scene.distance(q) <= margin) == (s == K.HIT)


@pytest.mark.parametrize("which", ["panda", "ur5"])
@pytest.mark.parametrize("margin", [0.0, 0.01])
def test_every_cull_agrees_with_the_exact_distance(which: str, margin: float, request: Any) -> None:
    # the check's culls (bounding spheres, the gap along a box's axes for boxes, capsules,
    # cylinders and hulls' capsules, the covers) against the exact distance, which uses
    # none of them, at every configuration: random ones and ones within 1e-4 rad of a
    # contact (the Panda's finger boxes against the table among them)
    scene = request.getfixturevalue(which)
    r = scene.robot
    rng = np.random.default_rng(11)
    n = 60 if which == "panda" else 15
    Q = np.vstack([rng.uniform(r.lower, r.upper, (2 * n, r.dof)), _near_contact(scene, n, 12)])
    hit = scene.in_collision(Q, margin)
    exact = np.array([scene.distance(q) <= margin for q in Q])
    bad = np.flatnonzero(hit != exact)
    assert len(bad) == 0, f"{which}: check and distance differ at {Q[bad[:3]]}"


def test_many_deferred_pairs_answer_as_the_distance(ur5: Any) -> None:
    # 200-odd points 13-20 mm off the UR5 upper arm's surface, outside it, within its hull
    # and near its cover: each point's pair goes to the triangles, more than the 64 rows the
    # check starts with, so it grows its list and starts again; the answers at margins on
    # either side of the true distance are the exact distance's
    from armature.collision._cover import _surface_distance

    scene = ur5  # its meshes' arrays are built: a new scene would build them again (~3 s)
    r = scene.robot
    Q = np.random.default_rng(2).uniform(r.lower, r.upper, (200, r.dof))
    # every other pair farther than the margins tried below (one self pair stays 19.8 mm apart)
    q0 = next(q for q in Q if scene.distance(q) > 0.014)
    s = scene.shapes("upper_arm_link")[0]
    assert s.mesh is not None
    v, f = s.mesh
    tri = v[f]
    rng = np.random.default_rng(3)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = np.linalg.norm(normal, axis=1)
    k = rng.choice(len(tri), size=300, p=area / area.sum())
    p = np.einsum("kj,kjd->kd", rng.dirichlet(np.ones(3), size=300), tri[k])
    p += normal[k] / area[k, None] * rng.uniform(0.014, 0.02, (300, 1))
    keep = np.array([x for x in p if _surface_distance(x, tri) > 0.013
                     and winding_number(x, v, f) < 0.5])  # fmt: skip
    T = r.fk_all(q0)["upper_arm_link"] @ s.T
    scene.add_points("cloud", keep @ T[:3, :3].T + T[:3, 3], radius=0.001)
    try:
        for link in scene.links:
            if link != "upper_arm_link":
                scene.allow(link, "cloud")
        S = scene._packed().kernel_args()
        K.pose_robot(S, q0)
        W, lam, wit = np.empty((12, 9)), np.empty(10), np.empty(6)
        hit = np.empty(3, dtype=np.int64)
        rows = np.empty((64, 3), dtype=np.int64)
        assert K._convex_stage(S, 0.01, hit, W, lam, wit, rows) == -1  # too short a list
        d = scene.distance(q0)
        assert 0.012 < d < 0.0125, d
        for margin in (0.01, d - 1e-6, d + 1e-6, 0.013):
            single = scene.in_collision(q0, margin)
            assert single == scene.in_collision(q0[None], margin)[0] == (d <= margin), margin
    finally:
        scene.remove("cloud")  # and the allowed pairs naming it


def _posed_covers(P: Any, q: np.ndarray) -> tuple[Any, ...]:
    # the packed scene posed at q with every cover posed, as the checks' culls leave it
    from armature.collision._kernels._scene import _pose_cover, pose_robot

    S = P.kernel_args()
    pose_robot(S, q)
    P.tick[0] += 1
    for o, (_, lo, count) in enumerate(P.ob_i):
        for s in range(lo, lo + count):
            if P.sh_c[s, 1] > 0:
                _pose_cover(s, o, P.tick[0], P.W_ob, P.cv, P.sh_c, P.cv_w, P.cv_t)
    return S


@pytest.mark.parametrize("inner", ["sphere", "mesh"])
def test_a_shape_inside_a_mesh_is_found_by_its_tree(inner: str, ur5: Any, tmp_path: Any) -> None:
    # a small sphere, or a small closed non-convex mesh (a ring), wholly inside the UR5's
    # upper arm, its surface clear of the arm's: only the inside test (a point of each in the
    # other: by the covers, then a ray's parity) sees the contact; moved off the arm, none
    import trimesh

    from armature.collision._kernels._mesh import mesh_within_bare, mesh_work

    scene = ur5
    r = scene.robot
    q = np.zeros(r.dof)
    link = scene.shapes("upper_arm_link")[0]
    ins = link.inner_spheres()
    c_l, r_in = ins[np.argmax(ins[:, 3]), :3], float(ins[:, 3].max())
    P0 = scene._packed()
    o_arm = P0.names.index("upper_arm_link")
    _posed_covers(P0, q)
    centre = P0.W_ob[o_arm, :, :3] @ c_l + P0.W_ob[o_arm, :, 3]
    ring = tmp_path / "ring.stl"
    trimesh.creation.annulus(0.15 * r_in, 0.3 * r_in, 0.3 * r_in).export(ring)
    for offset, inside in ((0.0, True), (0.5, False)):
        T = np.eye(4)
        T[:3, 3] = centre + [0.0, 0.0, offset]
        if inner == "sphere":
            scene.add_sphere("probe", radius=0.3 * r_in, pose=T)
        else:
            scene.add_mesh("probe", ring, pose=T)
        try:
            P = scene._packed()
            S = _posed_covers(P, q)
            m = P.ob_i[o_arm, 1]
            x = P.ob_i[P.names.index("probe"), 1]
            assert P.sh_c[m, 1] > 0 and P.sh_m[m, 2] == 1
            if inner == "mesh":
                assert P.sh_m[x, 1] > 0 and P.sh_m[x, 2] == 1  # checked by its triangles
            args = (S[10], S[11], S[23], S[25], S[13], S[18], S[27], S[28], S[29], S[30],
                    S[31], S[32], S[33], S[34], S[35], S[38], S[39], S[40])  # fmt: skip
            got = mesh_within_bare(m, x, 0.0, *args, np.empty((12, 9)), np.empty(10),
                                   np.empty(6), mesh_work())  # fmt: skip
            assert got == (1 if inside else 0), (inner, offset)
            if inside:  # (moved off, another pair may still touch)
                assert scene.in_collision(q) and scene.distance(q) <= 0.0
        finally:
            scene.remove("probe")


@pytest.mark.parametrize("limit", [np.inf, 0.02])
def test_tree_distances_are_the_group_searchs(limit: float, ur5: Any) -> None:
    # the trees' branch and bound (spheres and boxes) against the search of every triangle
    # group, on every pair with a mesh: the same distance below the limit (both the least
    # GJK distance over triangle pairs), and both at least the limit above it; random
    # configurations and ones within 1e-4 rad of a contact
    from armature.collision._kernels._mesh import mesh_distance
    from armature.collision._kernels._mesh_tree import tree_distance
    from armature.collision._kernels._scene import pose_robot

    scene = ur5
    r = scene.robot
    P = scene._packed()
    S = P.kernel_args()
    rng = np.random.default_rng(5)
    Q = np.vstack([rng.uniform(r.lower, r.upper, (8, r.dof)), _near_contact(scene, 6, 6)])
    shapes = []
    for a, b in P.pairs:
        sa, sb = P.ob_i[a, 1], P.ob_i[b, 1]
        if P.sh_m[sa, 1] > 0 or P.sh_m[sb, 1] > 0:
            shapes.append((sa, sb) if P.sh_m[sa, 1] > 0 else (sb, sa))
    assert any(P.sh_m[x, 1] > 0 for _, x in shapes) and any(P.sh_m[x, 1] == 0 for _, x in shapes)
    A = (P.sh_i, P.sh_f, P.W_sh, P.c_sh, P.sh_b, P.verts, P.tri_i, P.tri_f, P.tri_b, P.grp,
         P.grp_b, P.sh_m)  # fmt: skip
    W, lam, w1, w2 = np.empty((12, 9)), np.empty(10), np.empty(6), np.empty(6)
    below = 0
    for q in Q:
        pose_robot(S, q)
        for m, x in shapes:
            d1 = mesh_distance(m, x, *A, 0.0, True, limit, W, lam, w1, P.cv, P.sh_c, P.cv_w,
                               False)  # fmt: skip
            d2 = tree_distance(m, x, limit, *A, P.cv, P.sh_c, P.cv_w, P.nd_i, P.nd_b, P.sh_n, W,
                               lam, w2)  # fmt: skip
            if min(d1, d2) < limit:
                below += 1
                assert abs(d1 - d2) <= 1e-9, (q, m, x, d1, d2)
                if d2 > 0:  # the witnesses are as far apart as the group search's
                    g1 = np.linalg.norm(w1[:3] - w1[3:])
                    g2 = np.linalg.norm(w2[:3] - w2[3:])
                    assert abs(g1 - g2) <= 1e-9, (m, x, d1, g1, g2, P.sh_i[x])
            else:
                assert d1 >= limit and d2 >= limit
    assert below > 10
