"""A mesh's triangles against a box by separating axes: the answer GJK gives, or "undecided".

Triangles are drawn near a randomly posed box, often touching or crossing it, with corners
snapped onto its faces, edges parallel to its axes (degenerate separating axes) and
degenerate (collinear) corners.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from armature.collision._kernels._gjk import BOX, HULL, gjk
from armature.collision._kernels._mesh import _tri_box


def _rot(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


@st.composite
def cases(draw: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    h = rng.uniform(0.01, 0.5, 3)
    T = np.eye(4)
    if draw(st.booleans()):
        T[:3, :3] = _rot(rng)
    T[:3, 3] = rng.normal(size=3)
    # corners in the box's frame, then into the world
    local = rng.uniform(-1.6, 1.6, (3, 3)) * h
    how = draw(st.sampled_from(["free", "on a face", "axis edge", "collinear", "tiny"]))
    if how == "on a face":
        axis = int(rng.integers(3))
        local[:, axis] = h[axis] * rng.choice([-1.0, 1.0])
        local[0, axis] += draw(st.sampled_from([0.0, 1e-12, -1e-12, 1e-6, -1e-6]))
    elif how == "axis edge":
        axis = int(rng.integers(3))
        local[1] = local[0]
        local[1, axis] += rng.uniform(0.1, 1.0)
    elif how == "collinear":
        local[2] = local[0] + rng.uniform(-2, 2) * (local[1] - local[0])
    elif how == "tiny":
        local[1:] = local[0] + 1e-7 * rng.normal(size=(2, 3))
    world = local @ T[:3, :3].T + T[:3, 3]
    return world, h, T


@settings(max_examples=400, deadline=None, derandomize=True)
@given(cases())
def test_separating_axes_answer_as_gjk(case: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
    world, h, T = case
    verts = np.vstack([np.zeros((1, 3)), world])
    tri_i = np.array([[HULL, 1, 3]])
    R, t = T[:3, :3], T[:3, 3]
    M = np.ascontiguousarray(R.T)
    o = -R.T @ t
    got = _tri_box(0, tri_i, verts, M, o[0], o[1], o[2], h[0], h[1], h[2])
    rows = np.array([[HULL, 1, 3], [BOX, 0, 0]])
    F = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, *h]])
    P = np.zeros((2, 3, 4))
    P[0, :, :3] = np.eye(3)
    P[1] = T[:3]
    W, lam, out = np.empty((12, 9)), np.empty(10), np.empty(6)
    d = gjk(rows, F, P, 0, rows, F, P, 1, verts, 0.0, True, W, lam, out)
    scale = float(np.abs(world).max() + np.abs(h).max())
    if got == 1:
        assert d <= 1e-12 * scale  # touching (the cores overlap: GJK's distance is 0)
    elif got == 0:
        assert d > 0.0
    else:
        assert got == -1
        # undecided only near touching, or where an edge runs along an axis
        assert abs(d) <= 1e-6 * scale or _has_axis_edge(world, R)


def _has_axis_edge(world: np.ndarray, R: np.ndarray) -> bool:
    e = (np.roll(world, -1, axis=0) - world) @ R  # edges in the box's frame
    n = np.linalg.norm(e, axis=1, keepdims=True)
    unit = np.abs(e / np.maximum(n, 1e-300))
    return bool(np.any(n < 1e-5) or np.any(unit > 1 - 1e-9))
