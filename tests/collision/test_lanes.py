"""The block checks' lanes-last culls (``_kernels._lanes``) decide as ``_scene``'s."""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from armature.collision._kernels._gjk import BOX, CYLINDER, POINT, SEGMENT

LANES = 3
KINDS = (POINT, SEGMENT, BOX, CYLINDER)
dims = st.floats(0.0, 0.3)


@st.composite
def primitive(draw: Any) -> tuple[int, tuple[float, ...], np.ndarray]:
    # (kind, (radius, p0, p1, p2), pose (3, 4)) as the packed scene holds a primitive
    kind = draw(st.sampled_from(KINDS))
    f = (draw(dims), draw(dims), draw(dims), draw(dims))
    if kind in (BOX, CYLINDER):
        f = (0.0, *f[1:])  # boxes and cylinders are not swept
    q = np.array([draw(st.floats(-1, 1)) for _ in range(4)])
    q = q / np.linalg.norm(q) if np.linalg.norm(q) > 1e-3 else np.array([1.0, 0, 0, 0])
    w, x, y, z = q
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    t = [draw(st.floats(-0.5, 0.5)) for _ in range(3)]
    return kind, f, np.column_stack([R, t])


def _lanes(T: np.ndarray, kinds: list[int], lane: int, rng: Any) -> np.ndarray:
    # X (2, 12, LANES): the poses in one lane, garbage in the others and in the columns a
    # block leaves unposed (all but z and the origin, except a box's)
    X = rng.uniform(-10, 10, (2, 12, LANES))
    for s in range(2):
        cols = range(4) if kinds[s] == BOX else (2, 3)
        for a in range(3):
            for b in cols:
                X[s, 4 * a + b, lane] = T[s, a, b]
    return X


@settings(max_examples=300, deadline=None, derandomize=True)
@given(primitive(), primitive(), st.sampled_from([0.0, 0.01, 0.1]), st.integers(0, LANES - 1))
def test_the_lanes_culls_decide_as_the_scenes(sa: Any, sb: Any, margin: float, lane: int) -> None:
    # a cull that called a pair apart when _scene's does not would miss a contact: the
    # decisions must be the same, at a margin drawn and either side of each gap (to 1e-9
    # m: the lanes' gaps are _scene's to round-off, not only on which side of a margin)
    from armature.collision._kernels._gjk import capsule_gap
    from armature.collision._kernels._lanes import box_apart, capsules_apart
    from armature.collision._kernels._scene import box_gap

    Ik = np.array([[sa[0], 0, 0], [sb[0], 0, 0]])
    F = np.array([sa[1], sb[1]], dtype=np.float64)
    T = np.ascontiguousarray([sa[2], sb[2]])
    X = _lanes(T, [sa[0], sb[0]], lane, np.random.default_rng(lane))
    g = max(box_gap(Ik, F, T, 0, 1), box_gap(Ik, F, T, 1, 0))
    c = capsule_gap(Ik, F, T, 0, 1, np.empty(6))
    for gap, apart in ((g, box_apart), (c, capsules_apart)):
        near = [gap - 1e-9, gap + 1e-9] if np.isfinite(gap) else []
        for m in [margin, *near]:
            if abs(gap - m) > 1e-12:
                assert apart(Ik, F, X, lane, 0, 1, m) == (gap > m), (apart, gap, m)


def test_pose_cols_composes_the_columns_asked_for() -> None:
    from armature.collision._kernels._lanes import pose_cols

    rng = np.random.default_rng(0)
    Wo = rng.normal(size=(2, 12, LANES))
    T = rng.normal(size=(3, 3, 4))
    for c0 in (0, 2):
        out = np.full((12, LANES), np.nan)
        pose_cols(Wo, 1, T, 2, out, c0)
        for k in range(LANES):
            W = np.vstack([Wo[1, :, k].reshape(3, 4), [0, 0, 0, 1]])
            want = (W @ np.vstack([T[2], [0, 0, 0, 1]]))[:3]
            got = out[:, k].reshape(3, 4)
            np.testing.assert_allclose(got[:, c0:], want[:, c0:], rtol=0, atol=1e-12)
            assert np.isnan(got[:, :c0]).all()


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    primitive().filter(lambda s: s[0] != POINT),
    st.lists(st.floats(-0.6, 0.6), min_size=3 * LANES, max_size=3 * LANES),
    st.floats(0.0, 0.2),
    st.sampled_from([0.0, 0.01, 0.1]),
)
def test_a_ball_is_near_a_primitive_as_gjk_says(
    sx: Any, centres: list[float], radius: float, margin: float
) -> None:
    # the near phase drops a (robot object, world primitive) pair in a lane where the
    # object's ball is apart from the primitive: exact GJK of the ball (a point swept by
    # its radius) and the primitive must agree, but within GJK's tolerance of the margin
    from armature.collision._kernels._gjk import gjk
    from armature.collision._kernels._lanes import ball_near

    C = np.array(centres).reshape(1, LANES, 3).transpose(0, 2, 1).copy()  # (1, 3, LANES)
    Ik = np.array([[sx[0], 0, 0], [POINT, 0, 0]])
    F = np.array([sx[1], (radius, 0.0, 0.0, 0.0)], dtype=np.float64)
    out = np.zeros((2, LANES), dtype=bool)
    ball_near(C, 0, radius, Ik[:1], F[:1], np.ascontiguousarray([sx[2]]), 0, margin, out, 1)
    W, lam, wit = np.empty((12, 9)), np.empty(10), np.empty(6)
    for k in range(LANES):
        T = np.ascontiguousarray([sx[2], np.column_stack([np.eye(3), C[0, :, k]])])
        d = gjk(Ik, F, T, 0, Ik, F, T, 1, np.zeros((1, 3)), 0.0, True, W, lam, wit)
        if abs(d - margin) > 1e-8:
            assert out[1, k] == (d <= margin), (k, d, margin)
    assert not out[0].any()  # the row asked for only
