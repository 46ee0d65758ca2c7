"""Hull neighbour tables: the support found by climbing them is the scan's, and so is GJK's answer.

The hulls are drawn to be hard for a climb: points on a sphere (every vertex a local
maximum of some direction), on a cylinder and a box's faces (many coplanar vertices, where
a direction has ties), and stretched clouds. The directions include the axes and the
27-direction grid the climb starts from.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from armature.collision._hull_table import CENTRE, HEAD, MIN_VERTICES, STARTS, hull_table
from armature.collision._kernels import _gjk
from armature.collision._kernels._gjk import HULL, gjk, support
from armature.collision._shapes import hull_of

FIRST = 7  # the hull's first row in verts: tables must address vertices by their own rows


@st.composite
def clouds(draw: Any) -> np.ndarray:
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    n = draw(st.integers(MIN_VERTICES, 260))
    kind = draw(st.sampled_from(["sphere", "cylinder", "box", "stretched"]))
    if kind == "sphere":
        p = rng.normal(size=(n, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
    elif kind == "cylinder":
        a = rng.uniform(0, 2 * np.pi, n)
        p = np.column_stack([np.cos(a), np.sin(a), rng.choice([-1.0, 1.0], n)])
    elif kind == "box":
        p = rng.uniform(-1, 1, (n, 3))
        axis = rng.integers(0, 3, n)
        p[np.arange(n), axis] = rng.choice([-1.0, 1.0], n)
    else:
        p = rng.normal(size=(n, 3))
    scale = np.array([draw(st.floats(0.01, 0.5)) for _ in range(3)])
    return p * scale


def _packed(hull: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """verts (pad rows, the hull, its table), and its rows with and without the table."""
    tab = hull_table(hull, FIRST, FIRST + len(hull))
    if tab is None:
        return None
    verts = np.vstack([np.full((FIRST, 3), 9.0), hull, tab])
    on = np.array([[HULL, FIRST, len(hull), FIRST + len(hull)]])
    off = np.array([[HULL, FIRST, len(hull), -1]])
    return verts, on, off


def _directions(rng: np.random.Generator) -> np.ndarray:
    grid = np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"), -1)
    grid = grid.reshape(27, 3)[np.any(grid.reshape(27, 3) != 0, axis=1)]
    return np.vstack([grid, rng.normal(size=(40, 3)), 1e-3 * rng.normal(size=(5, 3))])


@settings(max_examples=60, deadline=None, derandomize=True)
@given(clouds(), st.integers(0, 2**31))
def test_the_climb_finds_the_farthest_vertex(points: np.ndarray, seed: int) -> None:
    hull = hull_of(points).hull
    assert hull is not None
    got = _packed(hull)
    if got is None:
        assert len(hull) < MIN_VERTICES
        return
    verts, on, off = got
    F = np.zeros((1, 4))
    T = np.zeros((1, 3, 4))
    T[0, :, :3] = np.eye(3)
    W = np.empty((12, 9))
    rng = np.random.default_rng(seed)
    scale = float(np.abs(hull).max())
    for d in _directions(rng):
        along = hull @ d
        for start in (-1, FIRST + int(rng.integers(len(hull))), FIRST + int(np.argmin(along))):
            v = support(on, F, 0, T, 0, verts, *d, W, 10, start)
            assert FIRST <= v < FIRST + len(hull)
            assert np.array_equal(W[10, :3], verts[v])
            # the farthest, to round-off of the dot products (ties: any of them)
            assert along[v - FIRST] >= along.max() - 1e-13 * scale * np.linalg.norm(d)
        w = support(off, F, 0, T, 0, verts, *d, W, 11, -1)
        assert along[w - FIRST] == along.max()


@settings(max_examples=30, deadline=None, derandomize=True)
@given(clouds())
def test_the_table_holds_the_hull_s_edges(points: np.ndarray) -> None:
    hull = hull_of(points).hull
    assert hull is not None
    got = _packed(hull)
    if got is None:
        return
    verts, _, _ = got
    n = len(hull)
    edges: dict[int, set[int]] = {j: set() for j in range(n)}
    for a, b, c in ConvexHull(hull).simplices:
        for x, y in ((a, b), (b, c), (c, a)):
            edges[x].add(int(y))
            edges[y].add(int(x))
    tab = FIRST + n
    for j in range(n):
        r0, rows = int(verts[tab + HEAD + j, 0]), int(verts[tab + HEAD + j, 1])
        cells = verts[r0 : r0 + rows].reshape(-1).astype(int) - FIRST
        assert set(cells.tolist()) - {j} == edges[j]
    # the starts: the farthest vertex along each grid direction
    grid = np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"), -1)
    starts = verts[tab : tab + STARTS].reshape(-1).astype(int) - FIRST
    along = hull @ grid.reshape(27, 3).T
    assert np.allclose(along[starts, np.arange(27)], along.max(axis=0), rtol=0, atol=1e-15)
    # made once per process: another placement is the same table moved
    moved = hull_table(hull.copy(), 3, 50)
    assert moved is not None
    mine = verts[tab:]
    body = np.r_[0:STARTS, HEAD + n : len(mine)]
    assert np.array_equal(moved[CENTRE], mine[CENTRE])
    assert np.allclose(mine[CENTRE], (hull.min(axis=0) + hull.max(axis=0)) / 2, rtol=0, atol=0)
    assert np.array_equal(moved[body] - 3, mine[body] - FIRST)
    assert np.array_equal(moved[HEAD : HEAD + n, 0] - 50, mine[HEAD : HEAD + n, 0] - tab)
    assert np.array_equal(moved[HEAD : HEAD + n, 1:], mine[HEAD : HEAD + n, 1:])


def test_the_kernel_reads_the_table_s_layout() -> None:
    # the kernels keep the layout's constants as their own (numba freezes module globals)
    assert (_gjk._HEAD, _gjk._CENTRE) == (HEAD, CENTRE)
    assert STARTS * 3 == 27 and CENTRE >= STARTS


def _rot(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(clouds(), clouds(), st.integers(0, 2**31))
def test_gjk_answers_the_same_with_the_tables(pa: np.ndarray, pb: np.ndarray, seed: int) -> None:
    ha, hb = hull_of(pa).hull, hull_of(pb).hull
    assert ha is not None and hb is not None
    ta = hull_table(ha, 1, 1 + len(ha) + len(hb))
    tb_row = 1 + len(ha) + len(hb) + (0 if ta is None else len(ta))
    tb = hull_table(hb, 1 + len(ha), tb_row)
    verts = np.vstack([np.zeros((1, 3)), ha, hb, *(t for t in (ta, tb) if t is not None)])
    rows_on = np.array([
        [HULL, 1, len(ha), -1 if ta is None else 1 + len(ha) + len(hb)],
        [HULL, 1 + len(ha), len(hb), -1 if tb is None else tb_row],
    ])  # fmt: skip
    rows_off = rows_on.copy()
    rows_off[:, 3] = -1
    F = np.zeros((2, 4))
    rng = np.random.default_rng(seed)
    reach = float(np.abs(ha).max() + np.abs(hb).max())
    W, lam, out = np.empty((12, 9)), np.empty(10), np.empty(6)
    for _ in range(20):
        T = np.zeros((2, 3, 4))
        T[0, :, :3], T[1, :, :3] = _rot(rng), _rot(rng)
        T[1, :, 3] = rng.normal(size=3) * reach
        d_on = gjk(rows_on, F, T, 0, rows_on, F, T, 1, verts, 0.0, True, W, lam, out)
        d_off = gjk(rows_off, F, T, 0, rows_off, F, T, 1, verts, 0.0, True, W, lam, out)
        # both converge to within GJK's tolerance (1e-9 of the distance) of the distance
        assert abs(d_on - d_off) <= 1e-8 * max(reach, abs(d_off))
        if abs(d_off) > 1e-8 * reach:
            hit_on = gjk(rows_on, F, T, 0, rows_on, F, T, 1, verts, 0.0, False, W, lam, out)
            assert (hit_on <= 0.0) == (d_off <= 0.0)
