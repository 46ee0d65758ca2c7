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
    scene.add_sphere("grain", 0.002, _grain_at_hand(scene, q, k))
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


def _grain_at_hand(scene: Any, q: np.ndarray, k: int) -> np.ndarray:
    """The pose of a 2 mm grain 1.5 mm out from a vertex of the hand's hull at q."""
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
    return T


def test_advancement_hands_the_clear_rest_back_to_the_blocks_which_still_check_it(
    scenes, pool
) -> None:
    """Edges whose blocks fail early, advancement passes the obstacle, the blocks resume.

    Each such edge (``nb[3]``: advancement's hand-backs) answers as advancement alone, and
    a grain on the hand's hull anywhere past where the first block failed blocks it: were
    the rest after a hand-back not checked, or checked from the wrong place, a grain there
    would pass.
    """
    scene = scenes["panda"]
    Q = pool["panda"]
    # at the planner's resolution (it sets advancement's longest step, so when it is in the
    # clear); whole and half edges between the pool's neighbours: 7 of them hand back
    edges = [(Q[i], Q[i] + t * (Q[(i + 1) % len(Q)] - Q[i])) for t in (1.0, 0.5)
             for i in range(len(Q))]  # fmt: skip
    found = 0
    for qa, qb in edges:
        if found >= 4:
            break
        if scene.in_collision(qb):
            continue
        nb = np.zeros(4, dtype=np.int64)
        free, _ = _edge(scene, qa, qb, 0.0, nb)
        if not free or nb[3] == 0:
            continue
        found += 1
        alone = scene.check_path(np.vstack([qa, qb]), resolution=0.005, continuous=True)
        assert alone is None
        for s in np.linspace(0.3, 0.97, 12):
            q = qa + s * (qb - qa)
            scene.add_sphere("grain", 0.002, _grain_at_hand(scene, q, int(1000 * s)))
            try:
                if scene.in_collision(np.vstack([qa, qb])).any():
                    continue  # the grain touches an end
                assert scene.in_collision(q)
                free, _ = _edge(scene, qa, qb, 0.0, np.zeros(4, dtype=np.int64))
                assert not free, s
            finally:
                scene.remove("grain")
    assert found >= 4, "too few edges with a hand-back among the pool's"
