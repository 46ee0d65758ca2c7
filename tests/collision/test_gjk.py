"""The compiled GJK: properties of a distance, and agreement with coal on random primitive pairs.

Shapes are drawn as (kind, dimensions, pose); coal gets the same shape built from the same
dimensions (not from our ``Shape``), with its GJK stopped at 1e-10 m absolute.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armature.collision._kernels._gjk import gjk
from armature.collision._shapes import Shape, box, capsule, cylinder, hull_of, sphere

coal = pytest.importorskip("coal")

# [m] both sides stop within 1e-9 m (ours) and 1e-10 m (coal, as set here) of the distance
NUMERIC = 1e-8
# [m] a contact decision may differ where the shapes are this close to touching
TOUCH = 1e-7

dims = st.floats(0.02, 0.3)
unit = st.floats(-1.0, 1.0)


@st.composite
def posed(draw: Any) -> tuple[str, tuple[float, ...], np.ndarray]:
    kind = draw(st.sampled_from(["sphere", "capsule", "box", "cylinder", "hull"]))
    if kind == "hull":
        d: tuple[float, ...] = tuple(draw(st.lists(unit, min_size=18, max_size=18)))
    else:
        d = (draw(dims), draw(dims), draw(dims))
    q = np.array([draw(unit) for _ in range(4)])
    if np.linalg.norm(q) < 1e-3:
        q = np.array([1.0, 0, 0, 0])
    T = np.eye(4)
    T[:3, :3] = _rot(q)
    T[:3, 3] = [draw(st.floats(-0.4, 0.4)) for _ in range(3)]
    return kind, d, T


def _rot(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _points(d: tuple[float, ...]) -> np.ndarray:
    # six points in a 0.3 m box around a small tetrahedron: a random hull, never flat
    # (coal's Convex.convexHull crashes the process on coincident or coplanar points)
    tetra = 0.03 * np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    return np.vstack([tetra, 0.15 * np.array(d).reshape(6, 3)])


def ours(spec: tuple[str, tuple[float, ...], np.ndarray]) -> Shape:
    kind, d, T = spec
    if kind == "sphere":
        return sphere(d[0], T)
    if kind == "capsule":
        return capsule(d[0], 2 * d[1], T)
    if kind == "box":
        return box(d, T)
    if kind == "cylinder":
        return cylinder(d[0], 2 * d[1], T)
    return hull_of(_points(d), T)


def theirs(spec: tuple[str, tuple[float, ...], np.ndarray]) -> tuple[Any, Any]:
    kind, d, T = spec
    if kind == "sphere":
        g = coal.Sphere(d[0])
    elif kind == "capsule":
        g = coal.Capsule(d[0], 2 * d[1])
    elif kind == "box":
        g = coal.Box(*d)
    elif kind == "cylinder":
        g = coal.Cylinder(d[0], 2 * d[1])
    else:
        pts = coal.StdVec_Vec3s()
        pts.extend(list(_points(d)))
        g = coal.Convex.convexHull(pts, False, "")
    return g, coal.Transform3s(T[:3, :3].copy(), T[:3, 3].copy())


def distance(a: Shape, b: Shape, margin: float = 0.0, want: bool = True) -> float:
    """The compiled GJK on two shapes (world poses = their T)."""
    verts = np.zeros((1, 3))
    rows = []
    for s in (a, b):
        first, count = 0, 0
        if s.hull is not None:
            first, count = len(verts), len(s.hull)
            verts = np.vstack([verts, s.hull])
        rows.append(
            (np.array([s.kind, first, count]), np.array([s.radius, *s.params]), s.T[:3].copy())
        )
    W, lam, out = np.empty((12, 9)), np.empty(10), np.empty(6)
    Id = np.array([r[0] for r in rows])
    Fd = np.array([r[1] for r in rows])
    Td = np.ascontiguousarray([r[2] for r in rows])
    return float(gjk(Id, Fd, Td, 0, Id, Fd, Td, 1, verts, margin, want, W, lam, out))


def coal_distance(sa: Any, sb: Any) -> tuple[float, bool]:
    ga, ta = theirs(sa)
    gb, tb = theirs(sb)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-10
    req.gjk_convergence_criterion_type = coal.GJKConvergenceCriterionType.Absolute
    d = coal.distance(ga, ta, gb, tb, req, res)
    creq, cres = coal.CollisionRequest(), coal.CollisionResult()
    return float(d), coal.collide(ga, ta, gb, tb, creq, cres) > 0


@settings(max_examples=300, deadline=None, derandomize=True)
@given(posed(), posed())
def test_distance_is_coal_s_and_its_sign_is_contact(sa: Any, sb: Any) -> None:
    d = distance(ours(sa), ours(sb))
    dc, hit = coal_distance(sa, sb)
    if abs(d) > TOUCH:
        assert (d <= 0) == hit, (d, dc)
    if d > 0 and dc > 0:
        assert abs(d - dc) <= NUMERIC, (d, dc)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(posed(), posed(), posed())
def test_symmetric_and_invariant_under_a_common_motion(sa: Any, sb: Any, motion: Any) -> None:
    a, b = ours(sa), ours(sb)
    d = distance(a, b)
    assert abs(distance(b, a) - d) <= NUMERIC or max(d, distance(b, a)) <= 0
    M = motion[2]
    dm = distance(a.moved(M), b.moved(M))
    assert abs(dm - d) <= NUMERIC or max(d, dm) <= 0


@settings(max_examples=200, deadline=None, derandomize=True)
@given(posed(), posed(), st.floats(0.0, 0.2))
def test_the_early_exit_check_decides_as_the_distance(sa: Any, sb: Any, margin: float) -> None:
    a, b = ours(sa), ours(sb)
    d = distance(a, b)
    quick = distance(a, b, margin, want=False)
    if abs(d - margin) > TOUCH:
        assert (quick <= margin) == (d <= margin), (d, quick, margin)


def _box_gap(a: Shape, b: Shape) -> float:
    from armature.collision._kernels._scene import box_gap

    Id = np.array([[a.kind, 0, 0], [b.kind, 0, 0]])
    Fd = np.array([[a.radius, *a.params], [b.radius, *b.params]])
    Td = np.ascontiguousarray([a.T[:3], b.T[:3]])
    return float(box_gap(Id, Fd, Td, 0, 1))


primitive = posed().filter(lambda s: s[0] != "hull")


@settings(max_examples=400, deadline=None, derandomize=True)
@given(primitive, posed().filter(lambda s: s[0] == "box"))
def test_the_box_axis_gap_never_exceeds_the_distance(sa: Any, sb: Any) -> None:
    # the checks' cull (a pair apart along a box's axes is apart): a lower bound, and for
    # shapes well apart along an axis of the box nearly the distance
    a, b = ours(sa), ours(sb)
    g = _box_gap(a, b)
    d = distance(a, b)
    assert g <= max(d, 0.0) + NUMERIC, (g, d)
    assert g > -np.inf


def test_the_box_axis_gap_is_tight_along_an_axis() -> None:
    # a box 0.1 m above another along its z: the gap is the distance, for every kind above
    Tb = np.eye(4)
    Tb[:3, :3] = _rot(np.array([0.9, 0.1, -0.3, 0.2]))
    up = Tb[:3, 2]
    # each kind's half extent along its z (ours() of dimensions 0.2)
    for kind, ext in (("sphere", 0.2), ("capsule", 0.4), ("box", 0.1), ("cylinder", 0.2)):
        T = np.eye(4)
        T[:3, :3] = Tb[:3, :3]
        T[:3, 3] = up * (0.05 + 0.1 + ext)
        a = ours((kind, (0.2, 0.2, 0.2), T))
        b = box((0.2, 0.2, 0.1), Tb)
        assert abs(_box_gap(a, b) - distance(a, b)) <= NUMERIC, kind


def _capsule_gap(a: Shape, b: Shape) -> float:
    from armature.collision._kernels._gjk import capsule_gap

    Id = np.array([[a.kind, 0, 0], [b.kind, 0, 0]])
    Fd = np.array([[a.radius, *a.params], [b.radius, *b.params]])
    Td = np.ascontiguousarray([a.T[:3], b.T[:3]])
    return float(capsule_gap(Id, Fd, Td, 0, 1, np.empty(6)))


round_ = posed().filter(lambda s: s[0] in ("sphere", "capsule", "cylinder"))


@settings(max_examples=300, deadline=None, derandomize=True)
@given(round_, round_)
def test_the_capsule_gap_never_exceeds_the_distance(sa: Any, sb: Any) -> None:
    # the checks' cull (a cylinder as the capsule holding it): a lower bound of the exact
    # distance, and the distance itself for spheres and capsules
    a, b = ours(sa), ours(sb)
    g = _capsule_gap(a, b)
    d = distance(a, b)
    assert g <= max(d, 0.0) + NUMERIC, (g, d)
    if "cylinder" not in (sa[0], sb[0]):
        assert abs(g - d) <= NUMERIC or max(g, d) <= 0, (g, d)
    else:
        # a cylinder's holding capsule reaches at most its radius beyond its ends
        reach = sum(s[1][0] for s in (sa, sb) if s[0] == "cylinder")
        assert g >= d - reach - NUMERIC or d <= 0, (g, d, reach)
