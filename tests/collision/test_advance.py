"""Certified edges (conservative advancement): the motion bounds hold, and edges are exact.

The bounds are checked against FK: sampled points of every link's geometry move no more
than the bound says, and every pair's distance changes no faster. Edges: a segment that
grazes an obstacle between samples is caught; a certified path is free under a check far
denser than the edge step; the first hit is the first contact.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import armature as am
from armature.collision import plan_path
from armature.collision._advance import rates, terms
from armature.collision._kernels import _advance as A
from armature.collision._kernels import _plan
from armature.collision._kernels import _scene as K
from tests.collision._reference import PANDA, PANDA_SRDF, UR5, UR5_SRDF, robot, tabletop_scene


@pytest.fixture(scope="module")
def scenes() -> dict[str, Any]:
    return {
        "panda": tabletop_scene(PANDA, PANDA_SRDF, "panda_link0"),
        "ur5": tabletop_scene(UR5, UR5_SRDF, "base_link"),
    }


def _points(P: Any) -> list[np.ndarray]:
    """World points of each robot object's geometry at the posed configuration."""
    S = P.kernel_args()
    W_sh = S[23]
    out = []
    for o in range(P.n_robot):
        pts = []
        for s in range(P.ob_i[o, 1], P.ob_i[o, 1] + P.ob_i[o, 2]):
            v = P.shapes[s].hull
            if v is None:
                pts.append(W_sh[s, :, 3][None])
            else:
                pts.append(v @ W_sh[s, :, :3].T + W_sh[s, :, 3])
        out.append(np.vstack(pts) if pts else np.zeros((0, 3)))
    return out


def _pair_distances(S: Any, n_pairs: int) -> np.ndarray:
    """Each pair's exact distance at the posed configuration (inf where it has none)."""
    rows = np.zeros((4096, 4))
    wit = np.zeros((4096, 6))
    n = K.distances(S, np.inf, rows, wit)
    assert n <= len(rows)
    d = np.full(n_pairs, np.inf)
    for p, _, _, dist in rows[:n]:
        d[int(p)] = min(d[int(p)], dist)
    return d


unit = hnp.arrays(np.float64, 9, elements=st.floats(0.0, 1.0))
signs = hnp.arrays(np.float64, 9, elements=st.floats(-1.0, 1.0))


@pytest.mark.parametrize("which", ["panda", "ur5"])
@settings(max_examples=25, deadline=None, derandomize=True)
@given(u=unit, v=signs, size=st.sampled_from([0.01, 0.1, 0.5]), h=st.floats(0.05, 1.0))
def test_the_motion_bounds_hold_against_fk(scenes, which, u, v, size, h) -> None:
    """Points move, and pair distances change, no more than the static and posed bounds."""
    scene = scenes[which]
    r = scene.robot
    P = scene._packed()
    S = P.kernel_args()
    C = rates(P, r)
    T = terms(P, r)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    qa = lo + u[: r.dof] * (hi - lo)
    qb = np.clip(qa + size * v[: r.dof] * (hi - lo), lo, hi)
    dq = np.abs(qb - qa)
    ti, tf, tg, _ = T
    wu = tf[:, 0] * dq[ti[:, 3]]
    gu = tg @ dq
    n_pairs = len(P.pairs)
    Av, Bv = np.zeros(n_pairs), np.zeros(n_pairs)
    K.pose_robot(S, np.ascontiguousarray(qa))
    A.pair_rates(S, T, wu, gu, Av, Bv)
    pa = _points(P)
    da = _pair_distances(S, n_pairs)
    qh = qa + h * (qb - qa)
    K.pose_robot(S, np.ascontiguousarray(qh))
    ph = _points(P)
    dh = _pair_distances(S, n_pairs)
    static = C @ dq * h
    posed = Av * h + 0.5 * Bv * h * h
    tol = 1e-7
    for p, (a, b) in enumerate(P.pairs):
        # a pair's distance changes no faster than its bound
        if np.isfinite(da[p]) and np.isfinite(dh[p]):
            change = abs(dh[p] - da[p])
            assert change <= static[p] + tol, (p, change, static[p])
            assert change <= posed[p] + tol, (p, change, posed[p])
        # against a fixed object, every point of the moving one moves no more
        if a < P.n_robot and b >= P.n_robot and len(pa[a]):
            moved = np.linalg.norm(ph[a] - pa[a], axis=1).max()
            assert moved <= static[p] + tol, (p, moved, static[p])
            assert moved <= posed[p] + tol, (p, moved, posed[p])


@pytest.fixture(scope="module")
def ur5_hull() -> Any:
    return tabletop_scene(UR5, UR5_SRDF, "base_link", meshes="hull")


@pytest.mark.parametrize("which", ["panda", "ur5-hull"])
@settings(max_examples=12, deadline=None, derandomize=True)
@given(u=unit, v=signs, size=st.sampled_from([0.05, 0.3, 1.0]), room=st.sampled_from([0.003, 0.03]))
def test_the_separating_planes_horizon_holds_against_fk(
    scenes, ur5_hull, which, u, v, size, room
) -> None:
    """Up to its horizon, each pair of a moving and a fixed object keeps the margin.

    The margin is set ``room`` below the pair's distance, so the horizon is where the
    bound says the pair may first have closed that much: were the approach along the
    plane's normal under-estimated (a sign, a missing term), the distance would fall
    below the margin before it. (The UR5's meshes as hulls: exact distances of its
    non-convex meshes are too slow for this many; the planes are the hulls' either way.)
    """
    scene = ur5_hull if which == "ur5-hull" else scenes[which]
    r = scene.robot
    P = scene._packed()
    S = P.kernel_args()
    T = terms(P, r)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    qa = lo + u[: r.dof] * (hi - lo)
    qb = np.clip(qa + size * v[: r.dof] * (hi - lo), lo, hi)
    dq = np.ascontiguousarray(qb - qa)
    ti, tf, _, _ = T
    wu = tf[:, 0] * np.abs(dq[ti[:, 3]])
    n_pairs = len(P.pairs)
    K.pose_robot(S, np.ascontiguousarray(qa))
    d0 = _pair_distances(S, n_pairs)
    horizon = {}
    for p in range(n_pairs):
        if np.isfinite(d0[p]) and d0[p] > room:
            H = A.slab_horizon(S, T, p, dq, wu, d0[p] - room, np.empty((p + 1, 8, 3)), True)
            if H > 0.0:
                horizon[p] = min(H, 1.0)
    moving = sum((P.ob_i[a, 0] >= 0) != (P.ob_i[b, 0] >= 0) for a, b in P.pairs)
    assert moving > 0 and len(horizon) > 0  # the bound applies to such pairs
    # each pair up to its own horizon (the last sample at it)
    for p, H in horizon.items():
        for h in np.linspace(0.0, H, 9)[1:]:
            K.pose_robot(S, np.ascontiguousarray(qa + h * dq))
            d = _pair_distances(S, n_pairs)[p]
            assert d >= d0[p] - room - 1e-7, (p, h, H, d0[p], d)


@pytest.mark.parametrize("which", ["panda", "ur5-hull"])
@settings(max_examples=10, deadline=None, derandomize=True)
@given(u=unit, v=signs, w=signs, size=st.sampled_from([0.05, 0.3, 1.0]),
       back=st.floats(0.005, 0.05), room=st.sampled_from([0.003, 0.03]))  # fmt: skip
def test_the_horizon_by_planes_kept_from_elsewhere_holds_against_fk(
    scenes, ur5_hull, which, u, v, w, size, back, room
) -> None:
    """Planes whose normals were found at another configuration bound the pair too.

    Advancement keeps each pair's normals along an edge and tries them at later queries;
    the gap along a kept normal is measured afresh by the shapes' supports. Here the normals
    come from a configuration ``back`` of the range away, and the horizon they give at qa
    must hold against FK as a fresh one does (a gap not measured afresh, or a normal of the
    wrong shape pair or sign, breaks it or finds no horizon at all).
    """
    scene = ur5_hull if which == "ur5-hull" else scenes[which]
    r = scene.robot
    P = scene._packed()
    S = P.kernel_args()
    T = terms(P, r)
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    qa = lo + u[: r.dof] * (hi - lo)
    qb = np.clip(qa + size * v[: r.dof] * (hi - lo), lo, hi)
    q_back = np.clip(qa + back * w[: r.dof] * (hi - lo), lo, hi)
    dq = np.ascontiguousarray(qb - qa)
    ti, tf, _, _ = T
    wu = tf[:, 0] * np.abs(dq[ti[:, 3]])
    n_pairs = len(P.pairs)
    nrm = np.zeros((n_pairs, 8, 3))
    K.pose_robot(S, np.ascontiguousarray(q_back))
    d_back = _pair_distances(S, n_pairs)
    kept = [p for p in range(n_pairs) if np.isfinite(d_back[p]) and d_back[p] > room
            and A.slab_horizon(S, T, p, dq, wu, d_back[p] - room, nrm, True) > 0.0]  # fmt: skip
    K.pose_robot(S, np.ascontiguousarray(qa))
    d0 = _pair_distances(S, n_pairs)
    horizon = {}
    for p in kept:
        if d0[p] > room:
            H = A.slab_horizon(S, T, p, dq, wu, d0[p] - room, nrm, False)
            if H > 0.0:
                horizon[p] = min(H, 1.0)
    assert kept and horizon  # the kept planes still bound some of the pairs
    for p, H in horizon.items():
        for h in np.linspace(0.0, H, 9)[1:]:
            K.pose_robot(S, np.ascontiguousarray(qa + h * dq))
            d = _pair_distances(S, n_pairs)[p]
            assert d >= d0[p] - room - 1e-7, (p, h, H, d0[p], d)


def _free(scene: Any, n: int, seed: int) -> np.ndarray:
    r = scene.robot
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    Q = np.random.default_rng(seed).uniform(lo, hi, (n, r.dof))
    return Q[~scene.in_collision(Q)]


def test_a_graze_between_samples_is_caught() -> None:
    """An obstacle the links pass through between two samples: certified checks see it."""
    scene = am.Scene(robot(PANDA, PANDA_SRDF))
    r = scene.robot
    qa = np.zeros(r.dof)
    qa[:7] = [-1.2, 0.3, 0.0, -1.8, 0.0, 2.0, 0.8]
    qb = qa.copy()
    qb[0] = 1.2
    # a 5 mm ball where the hand's geometry centre is at s = 0.3 of the edge
    P = scene._packed()
    S = P.kernel_args()
    K.pose_robot(S, np.ascontiguousarray(qa + 0.3 * (qb - qa)))
    hand = P.names.index("panda_hand")
    s0 = int(P.ob_i[hand, 1])
    T = np.eye(4)
    T[:3, 3] = S[25][s0]  # the world centre of the hand's first shape's bounding sphere
    assert scene.in_collision(qa + 0.3 * (qb - qa)) is False  # no ball yet
    scene.add_sphere("ball", 0.005, T)
    assert scene.in_collision(qa + 0.3 * (qb - qa))
    Q = np.vstack([qa, qb])
    # sampled at 1.2 rad: s = 0, 0.5 and 1 are checked, all free, and the graze is missed
    assert not scene.in_collision(np.vstack([qa, 0.5 * (qa + qb), qb])).any()
    assert scene.check_path(Q, resolution=1.2, continuous=False) is None
    got = scene.check_path(Q, resolution=1.2, continuous=True)
    assert got is not None
    assert "ball" in (got.a, got.b)
    assert scene.in_collision(got.q)
    # the first contact: everything before it is free (densely), and it is before s = 0.3
    s_hit = float(np.abs(got.q - qa).max() / np.abs(qb - qa).max())
    assert got.fraction == pytest.approx(s_hit)
    assert s_hit <= 0.3 + 1e-9
    before = qa + np.linspace(0.0, s_hit, 4000)[:-1, None] * (qb - qa)
    assert not scene.in_collision(before).any()
    # the planner's edge check says blocked too, at the same coarse resolution
    T_args = terms(P := scene._packed(), r)
    hit = np.empty(3, dtype=np.int64)
    q = np.empty(r.dof)
    counter = np.array([0, 2**62], dtype=np.int64)
    assert not _plan.edge_free(P.kernel_args(), P.block_args(), T_args, qa, qb, 0.0, 1.2, hit, q,
                               counter)  # fmt: skip


@pytest.mark.parametrize("which", ["panda", "ur5"])
def test_certified_and_dense_checks_agree_on_random_edges(scenes, which) -> None:
    """A certified free edge is free at 1e-3 of its length; a hit is the first contact."""
    scene = scenes[which]
    Q = _free(scene, 120, seed=11)
    rng = np.random.default_rng(5)
    n_free = n_hit = 0
    for k in range(0, len(Q) - 1, 2):
        qa = Q[k]
        qb = qa + rng.uniform(0.05, 0.6) * (Q[k + 1] - qa)
        got = scene.check_path(np.vstack([qa, qb]), resolution=0.005, continuous=True)
        dense = qa + np.linspace(0.0, 1.0, 1001)[:, None] * (qb - qa)
        hits = scene.in_collision(dense)
        if got is None:
            n_free += 1
            assert not hits.any(), (k, int(np.argmax(hits)))
        else:
            n_hit += 1
            assert scene.in_collision(got.q)
            s_hit = float(np.abs(got.q - qa).max() / np.abs(qb - qa).max())
            first = int(np.argmax(hits)) if hits.any() else len(dense)
            # nothing the dense check sees comes before the certified first contact
            assert s_hit <= first / 1000 + 1e-9, (k, s_hit, first)
    assert n_free > 3 and n_hit > 3


@pytest.mark.parametrize("which", ["panda", "ur5-hull"])
def test_planned_paths_are_free_under_a_dense_check(which) -> None:
    """Certified plans, checked at 2e-4 rad (25x finer than the edge step of 0.005)."""
    if which == "panda":
        scene = tabletop_scene(PANDA, PANDA_SRDF, "panda_link0")
    else:
        scene = tabletop_scene(UR5, UR5_SRDF, "base_link", meshes="hull")
    Q = _free(scene, 60, seed=3)
    done = 0
    for k in range(0, len(Q) - 1, 2):
        qa, qb = Q[k], Q[k + 1]
        if scene.check_path(np.vstack([qa, qb]), 0.005, continuous=False) is None:
            continue  # the straight line is free: not a planning problem
        res = plan_path(scene, qa, qb, timeout=2.0, seed=k, resolution=0.005, continuous=True)
        if not res.success:
            continue
        dense = _dense(res.q, 2e-4)
        assert not scene.in_collision(dense).any(), k
        done += 1
        if done == 4:
            break
    assert done >= 2


def test_the_called_kernels_compile_once_whatever_their_flags(scenes) -> None:
    """The plane horizon and GJK are calls given flags: one specialisation for both values.

    Their callers pass the flags as constants; typed as literals, each value would compile
    its own copy of the kernel (seconds each on an empty cache). Two small kernels pass
    each value: the called kernels must be typed (compiled, or loaded from the cache) once.
    """
    from numba import njit, types

    from armature.collision._kernels import _gjk

    scene = scenes["panda"]
    r = scene.robot
    P = scene._packed()
    S = P.kernel_args()
    T = terms(P, r)
    dq = np.full(r.dof, 0.1)
    ti, tf, _, _ = T
    wu = tf[:, 0] * np.abs(dq[ti[:, 3]])
    K.pose_robot(S, np.zeros(r.dof))
    W, lam, w6 = np.empty((12, 9)), np.empty(10), np.empty(6)
    nrm = np.zeros((len(P.pairs), 8, 3))
    slab = A._slab_horizon
    gjk = _gjk.gjk

    # only the flags are constants (the pair, shapes and margin are arguments)
    @njit(cache=False)
    def with_flag_on(S, T, p, a, b, margin, dq, wu, W, lam, w6, nrm):
        return (slab(S, T, p, dq, wu, margin, W, lam, w6, nrm, True),
                gjk(S[10], S[11], S[23], a, S[10], S[11], S[23], b, S[18], margin, True, W,
                    lam, w6))  # fmt: skip

    @njit(cache=False)
    def with_flag_off(S, T, p, a, b, margin, dq, wu, W, lam, w6, nrm):
        return (slab(S, T, p, dq, wu, margin, W, lam, w6, nrm, False),
                gjk(S[10], S[11], S[23], a, S[10], S[11], S[23], b, S[18], margin, False, W,
                    lam, w6))  # fmt: skip

    args = (S, T, 0, 0, 1, 0.0, dq, wu, W, lam, w6, nrm)
    with_flag_on(*args)
    called = (A._horizon, _gjk._gjk)
    before = [list(k.signatures) for k in called]
    assert all(before)
    with_flag_off(*args)
    for k, sigs in zip(called, before, strict=True):
        assert list(k.signatures) == sigs, (k.py_func.__name__, k.signatures)
        assert not any(isinstance(t, types.Literal) for sig in sigs for t in sig), sigs


def _dense(Q: np.ndarray, step: float) -> np.ndarray:
    return am.Scene.path_samples(Q, step)[:, 1:].copy()


def test_the_same_seed_gives_the_same_certified_path(scenes) -> None:
    scene = scenes["panda"]
    Q = _free(scene, 40, seed=9)
    for k in range(0, len(Q) - 1, 2):
        qa, qb = Q[k], Q[k + 1]
        if scene.check_path(np.vstack([qa, qb]), 0.005) is not None:
            a = plan_path(scene, qa, qb, timeout=2.0, seed=4, continuous=True)
            b = plan_path(scene, qa, qb, timeout=2.0, seed=4, continuous=True)
            assert a.success == b.success
            np.testing.assert_array_equal(a.q, b.q)
            return
    pytest.fail("no blocked straight line among the samples")


@pytest.mark.parametrize("margin", [0.0, 0.02])
def test_long_certified_edges_agree_with_a_dense_check(scenes, margin) -> None:
    """Edges across the whole space, where each pair's bound is carried over many queries.

    A query skips a pair whose bound from an earlier query, less the motion since, still
    allows its step: were the carried bound wrong (not lessened by the motion), a free
    answer here would hide a contact the dense check (1e-3 of the edge) sees.
    """
    scene = scenes["panda"]
    Q = _free(scene, 160, seed=21)
    n_free = n_hit = 0
    for k in range(0, len(Q) - 1, 2):
        qa, qb = Q[k], Q[k + 1]
        got = scene.check_path(np.vstack([qa, qb]), resolution=0.005, margin=margin,
                               continuous=True)  # fmt: skip
        dense = qa + np.linspace(0.0, 1.0, 1001)[:, None] * (qb - qa)
        hits = scene.in_collision(dense, margin)
        if got is None:
            n_free += 1
            assert not hits.any(), (k, int(np.argmax(hits)))
        else:
            n_hit += 1
            assert scene.in_collision(got.q, margin)
            s_hit = float(np.abs(got.q - qa).max() / np.abs(qb - qa).max())
            first = int(np.argmax(hits)) if hits.any() else len(dense)
            assert s_hit <= first / 1000 + 1e-9, (k, s_hit, first)
    assert n_free > 2 and n_hit > 2
