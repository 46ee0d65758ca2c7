"""The planner's certified edges by lifted block checks (``_plan._certified``).

An edge is cut into intervals whose centres are checked at a margin lifted by the most
any pair can move over half an interval; what they do not clear goes to advancement. Its
answers must be advancement's alone (``scene.check_path(continuous=True)``), and a free
answer free under a check far denser than the intervals, with an obstacle put where the
links pass between two centres.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armature as am
from armature.collision._advance import terms
from armature.collision._kernels import _plan
from armature.collision._kernels import _scene as K
from tests.collision._reference import PANDA, PANDA_SRDF, UR5, UR5_SRDF, robot, tabletop_scene


@pytest.fixture(scope="module")
def scenes() -> dict[str, Any]:
    return {
        "panda": tabletop_scene(PANDA, PANDA_SRDF, "panda_link0"),
        "ur5-hull": tabletop_scene(UR5, UR5_SRDF, "base_link", meshes="hull"),
    }


def _edge(scene: Any, qa: np.ndarray, qb: np.ndarray, margin: float, nb: np.ndarray,
          resolution: float = 0.005) -> tuple[bool, int]:  # fmt: skip
    """The planner's edge check (coarse samples, then ``_certified``) and its count."""
    P = scene._packed()
    counter = np.array([0, 2**62], dtype=np.int64)
    free = _plan._call(_plan.EDGE, P.kernel_args(), P.block_args(), scene.robot.dof,
                       C=terms(P, scene.robot), qa=np.ascontiguousarray(qa),
                       qb=np.ascontiguousarray(qb), margin=margin, resolution=resolution,
                       counter=counter, nb=nb)  # fmt: skip
    return bool(free), int(counter[0])


@pytest.fixture(scope="module")
def pool(scenes) -> dict[str, np.ndarray]:
    """Free configurations of each scene (the planner's edges join free ones)."""
    out = {}
    for name, scene in scenes.items():
        r = scene.robot
        lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
        Q = np.random.default_rng(4).uniform(lo, hi, (600, r.dof))
        out[name] = Q[~scene.in_collision(Q, 0.01)][:100]
        assert len(out[name]) == 100
    return out


index = st.integers(0, 99)


@pytest.mark.parametrize("which", ["panda", "ur5-hull"])
@settings(max_examples=40, deadline=None, derandomize=True)
@given(i=index, j=index, t=st.sampled_from([0.05, 0.15, 0.4, 1.0]),
       margin=st.sampled_from([0.0, 0.01]))  # fmt: skip
def test_lifted_edges_answer_as_advancement_alone(scenes, pool, which, i, j, t, margin) -> None:
    """Free exactly where advancement alone says free, and then free under a dense check."""
    scene = scenes[which]
    qa = pool[which][i]
    qb = qa + t * (pool[which][j] - qa)
    if i == j or scene.in_collision(qb, margin):
        return
    free, _ = _edge(scene, qa, qb, margin, np.zeros(3, dtype=np.int64))
    alone = scene.check_path(np.vstack([qa, qb]), resolution=0.005, margin=margin,
                             continuous=True)  # fmt: skip
    assert free == (alone is None)
    if free:
        dense = qa + np.linspace(0.0, 1.0, 2001)[:, None] * (qb - qa)
        assert not scene.in_collision(dense, margin).any()


@settings(max_examples=60, deadline=None, derandomize=True)
@given(i=index, j=index, t=st.floats(0.05, 0.4), s=st.floats(0.02, 0.98),
       k=st.integers(0, 10**6))  # fmt: skip
def test_a_grain_at_a_corner_of_the_hand_blocks_the_edge(scenes, pool, i, j, t, s, k) -> None:
    """A 2 mm grain on a corner of the hand's hull at s: the edge is blocked, whatever s.

    The grain's centre lies 1.5 mm out from a hull vertex: the hand touches it at s and
    only about there, a brief graze mostly between two intervals' centres, where the
    hand is millimetres to centimetres away. Were the margin not lifted by the links'
    motion over half an interval, or an interval left unchecked, the edge would pass as
    free. Edges are checked at a resolution that leaves them no coarse samples:
    ``_certified`` decides.
    """
    scene = scenes["panda"]
    qa = pool["panda"][i]
    qb = qa + t * (pool["panda"][j] - qa)
    q = qa + s * (qb - qa)
    if i == j or scene.in_collision(np.vstack([qb, q])).any():
        return
    P = scene._packed()
    S = P.kernel_args()
    K.pose_robot(S, np.ascontiguousarray(q))
    hand = P.names.index("panda_hand")
    sh = [m for m in range(P.ob_i[hand, 1], P.ob_i[hand, 1] + P.ob_i[hand, 2])
          if P.shapes[m].hull is not None][0]  # fmt: skip
    W = S[23][sh]
    V = P.shapes[sh].hull @ W[:, :3].T + W[:, 3]
    v = V[k % len(V)]
    out = v - V.mean(axis=0)
    T = np.eye(4)
    T[:3, 3] = v + 0.0015 * out / np.linalg.norm(out)
    scene.add_sphere("grain", 0.002, T)
    try:
        if scene.in_collision(np.vstack([qa, qb])).any():
            return  # the grain touches an end
        assert scene.in_collision(q)
        free, _ = _edge(scene, qa, qb, 0.0, np.zeros(3, dtype=np.int64), resolution=10.0)
        assert not free
    finally:
        scene.remove("grain")


def test_a_plan_whose_lifted_checks_fail_stops_trying_them(scenes) -> None:
    """The tally: past ``2 nb[1] + _LIFT_TRIES`` failures, advancement alone, the same answer."""
    # an edge in open space (the tabletop's pipe is always within 6 cm of the Panda's
    # link 1: its self pairs only): every configuration of it twice the lift clear
    scene = am.Scene(robot(PANDA, PANDA_SRDF))
    r = scene.robot
    lo, hi = np.maximum(r.lower, -np.pi), np.minimum(r.upper, np.pi)
    rng = np.random.default_rng(2)
    for _ in range(500):
        qa = rng.uniform(lo, hi)
        qb = np.clip(qa + rng.uniform(-0.3, 0.3, r.dof), lo, hi)
        dense = qa + np.linspace(0.0, 1.0, 101)[:, None] * (qb - qa)
        if min(scene.distance(q) for q in dense) > 2 * _plan._LIFT:
            break
    else:
        pytest.fail("no edge in open space among the samples")
    fresh = np.zeros(3, dtype=np.int64)
    free_on, n_on = _edge(scene, qa, qb, 0.0, fresh)
    # open space: the blocks alone certified it, and the tally says so
    assert free_on and fresh[1] == 1 and fresh[2] == 0
    failing = np.array([0, 0, _plan._LIFT_TRIES + 1], dtype=np.int64)
    free_off, n_off = _edge(scene, qa, qb, 0.0, failing)
    assert free_off and failing[1] == 0 and failing[2] == _plan._LIFT_TRIES + 1
    assert n_off != n_on  # advancement's queries, not the blocks' lanes
    # a memory of one entry (the tree search's, the tests' wrappers'): no tally kept
    one = np.zeros(1, dtype=np.int64)
    assert _edge(scene, qa, qb, 0.0, one) == (free_on, n_on) and one[0] == 0
