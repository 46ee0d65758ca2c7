"""Lazy RRT-Connect: tree edges sampled coarsely, only the path the trees make certified.

A coarse sampling can jump a thin obstacle, so these check that no such edge survives:
``certify`` drops a blocked tree edge with its subtree, a problem a thin wall makes
impossible gets no path, and every path returned is free by the scene's own exact check.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import armature as am
import armature.collision._planning as planning
from armature.collision import plan_path
from armature.collision._advance import terms
from armature.collision._kernels import _plan

# reaching forward at joint 1 = 0 (as test_planning's wall scene)
_POSE = np.array([0.0, 0.6, 0.0, -1.8, 0.0, 2.4, 0.8])


def _thin_wall() -> am.Scene:
    """The Panda with a 1 cm wall in the plane y = 0 in front of it, up to 1 m high."""
    scene = am.Scene(am.models.panda_urdf())
    T = np.eye(4)
    T[:3, 3] = [0.65, 0.0, 0.5]
    scene.add_box("wall", (0.8, 0.01, 1.0), T)
    return scene


@pytest.fixture(scope="module")
def wall() -> am.Scene:
    return _thin_wall()


def _ends(swing: float) -> tuple[np.ndarray, np.ndarray]:
    qa, qb = _POSE.copy(), _POSE.copy()
    qa[0], qb[0] = -swing, swing
    return qa, qb


def test_certify_drops_a_blocked_tree_edge_and_its_subtree(wall) -> None:
    """Trees whose join runs through the wall: that edge's child and its subtree go."""
    P = wall._packed()
    S, B, C = P.kernel_args(), P.block_args(), terms(P, wall.robot)
    qa, qb = _ends(0.8)
    q_left, q_right = _ends(0.6)  # free, either side of the wall (|joint 1| < 0.45 hits)
    assert not wall.in_collision(np.vstack([qa, qb, q_left, q_right])).any()
    assert wall.check_path(np.vstack([q_left, q_right]), 0.005) is not None
    cap, dof = 8, len(qa)
    tree = np.zeros((2, cap, dof))
    parent = np.full((2, cap), -1, dtype=np.int64)
    flags = np.zeros((2, cap), dtype=np.int8)
    # start tree: qa -> q_left -> q_right (through the wall) -> child; goal tree: qb -> q_right
    tree[0, :4] = qa, q_left, q_right, q_right + 0.01
    parent[0, :4] = -1, 0, 1, 2
    tree[1, :2] = qb, q_right
    parent[1, :2] = -1, 0
    count = np.array([4, 2], dtype=np.int64)
    state = np.array([0, 1, 2, 1, 1], dtype=np.int64)  # joined at start node 2, goal node 1
    path = np.zeros((8, dof))
    counter = np.array([0, 2**62], dtype=np.int64)
    memo = np.empty((_plan.MEMO, dof)), np.zeros(1, dtype=np.int64)
    n = _plan.certify(S, B, C, tree, parent, flags, count, state, path, 0.0, 0.005, counter,
                      *memo)  # fmt: skip
    assert n == 0
    dropped = (flags & _plan.DROPPED) != 0
    np.testing.assert_array_equal(dropped[0, :4], [False, False, True, True])
    assert not dropped[1, :2].any()
    # the certified edge before it keeps its flag (not certified again by a later call)
    assert flags[0, 1] & _plan.CERTIFIED
    # the goal tree's edge through the wall (qb -> q_right -> q_left, joined at q_left)
    tree[1, :3] = qb, q_right, q_left
    parent[1, :3] = -1, 0, 1
    count[1] = 3
    state[:] = 0, 1, 1, 2, 1
    n = _plan.certify(S, B, C, tree, parent, flags, count, state, path, 0.0, 0.005, counter,
                      *memo)  # fmt: skip
    assert n == 0
    assert flags[1, 2] & _plan.DROPPED and not flags[1, 1] & _plan.DROPPED
    # on one side of the wall: certified, shortened to the straight line, ends exact
    q_goal = _ends(0.5)[0]
    tree[1, :2] = q_goal, q_left
    parent[1, :2] = -1, 0
    flags[:] = 0
    count[:] = 2, 2
    state[:] = 0, 1, 1, 1, 1
    n = _plan.certify(S, B, C, tree, parent, flags, count, state, path, 0.0, 0.005, counter,
                      *memo)  # fmt: skip
    assert n == 2
    np.testing.assert_array_equal(path[:2], np.vstack([qa, q_goal]))
    assert wall.check_path(path[:2], 0.005, continuous=True) is None


def test_no_path_through_a_thin_wall_the_coarse_growth_jumps(wall, monkeypatch) -> None:
    """Only joint 1 may move (bounds), so the wall makes the problem impossible.

    At a resolution of 0.1 rad the trees' edges are sampled every 3.2 rad, which jumps
    the wall (0.9 rad of joint 1 in contact): the trees meet through it, and ``certify``
    must drop those edges each time.
    """
    qa, qb = _ends(0.8)
    real = planning._kernels()
    results: list[int] = []

    class Spy:
        def __getattr__(self, name: str) -> Any:
            return getattr(real, name)

        def drive(self, op: int, *args: Any) -> int:
            n = real.drive(op, *args)
            if op == real.CERTIFY:
                results.append(n)
            return int(n)

    monkeypatch.setattr(planning, "_kernels", lambda: Spy())
    bounds = (np.r_[-2.5, _POSE[1:]], np.r_[2.5, _POSE[1:]])
    for seed in range(3):
        res = plan_path(wall, qa, qb, timeout=0.2, seed=seed, resolution=0.1, bounds=bounds)
        assert not res.success and res.reason in ("timeout", "iterations"), res.reason
        assert res.q.shape == (0, 7)
    assert 0 in results  # the trees did meet through the wall, and that edge was dropped


unit = hnp.arrays(np.float64, 7, elements=st.floats(0.0, 1.0))


@settings(max_examples=8, deadline=None, derandomize=True)
@given(u=unit, v=unit, continuous=st.booleans())
def test_every_path_is_free_by_the_exact_check_and_joins_the_ends(wall, u, v, continuous) -> None:
    robot = wall.robot
    lo, hi = robot.lower, robot.upper
    # within the limits (lo + 1.0 * (hi - lo) can round past hi)
    qa, qb = np.clip(lo + u * (hi - lo), lo, hi), np.clip(lo + v * (hi - lo), lo, hi)
    # either side of the wall, so that the straight line mostly runs into it
    qa[0], qb[0] = -0.6 - 0.9 * u[0], 0.6 + 0.9 * v[0]
    assume(not wall.in_collision(np.vstack([qa, qb])).any())
    res = plan_path(wall, qa, qb, timeout=1.0, seed=0, resolution=0.01, continuous=continuous)
    if not res.success:
        assert res.reason in ("timeout", "iterations") and res.q.shape == (0, 7)
        return
    np.testing.assert_array_equal(res.q[0], qa)
    np.testing.assert_array_equal(res.q[-1], qb)
    assert np.all(res.q >= lo) and np.all(res.q <= hi)
    # free at the planner's resolution, and (certified) at every point
    assert wall.check_path(res.q, 0.01, continuous=False) is None
    if continuous:
        assert wall.check_path(res.q, 0.01, continuous=True) is None
