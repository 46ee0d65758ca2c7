"""The planner's block checks (``_plan._any_blocked``): a block's first row in contact.

The planner's sampled checks go ``LANES`` configurations at a time to the block check. Its
answer must be the single check's, row by row, in order: the first row in contact (the one
the planner remembers), or none. One set of work arrays serves every block of a kernel
call, so the blocks here share theirs: what one block leaves posed must not decide the next.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from armature.collision._kernels import _plan
from armature.collision._kernels._block import LANES
from tests.collision._reference import PANDA, PANDA_SRDF, UR5, UR5_SRDF
from tests.collision.test_block import _near_contact, _scene


@pytest.fixture(scope="module")
def scenes() -> dict[str, Any]:
    return {
        "panda": _scene(PANDA, PANDA_SRDF, "panda_link0"),
        "ur5": _scene(UR5, UR5_SRDF, "base_link"),
    }


@cache
def _pool(scene: Any, margin: float) -> tuple[np.ndarray, np.ndarray]:
    # random configurations and pairs either side of contact, with the single check's verdicts
    robot = scene.robot
    Q = np.random.default_rng(3).uniform(robot.lower, robot.upper, (160, robot.dof))
    Q = np.vstack([Q, _near_contact(scene, Q, margin)])
    return Q, np.array([scene.in_collision(q, margin) for q in Q])


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    name=st.sampled_from(["panda", "ur5"]),
    margin=st.sampled_from([0.0, 0.005]),
    blocks=st.lists(
        st.lists(st.tuples(st.booleans(), st.integers(0, 10**6)), min_size=1, max_size=LANES),
        min_size=1,
        max_size=4,
    ),
)
def test_a_block_answers_its_first_row_in_contact(
    scenes: dict[str, Any], name: str, margin: float, blocks: list[list[tuple[bool, int]]]
) -> None:
    scene = scenes[name]
    Q, hit = _pool(scene, margin)
    free_rows, hit_rows = np.flatnonzero(~hit), np.flatnonzero(hit)
    P = scene._packed()
    S, B = P.kernel_args(), P.block_args()
    L = _plan.lanes(S, B)
    for picks in blocks:
        # mostly free rows, so that the rows after the first are decided too
        rows = [
            hit_rows[i % len(hit_rows)] if in_contact else free_rows[i % len(free_rows)]
            for in_contact, i in picks
        ]
        R = np.ascontiguousarray(Q[rows])
        first = np.flatnonzero(hit[rows])
        want = int(first[0]) if len(first) else -1
        mg = np.full(S[19].shape[0], margin)
        assert _plan._any_blocked(S, B, L, R, mg, np.empty(3, np.int64)) == want


def _own_margin_contacts(scene: Any, Q: np.ndarray, mg: np.ndarray) -> np.ndarray:
    # whether some checked pair p of each row is within its own margin mg[p], by the exact
    # distances of every shape pair within the largest margin
    P = scene._packed()
    out = np.zeros(len(Q), dtype=bool)
    for r, q in enumerate(Q):
        scene._pose(P, np.array(q))
        rows, _ = scene._distance_rows(P, float(mg.max()))
        out[r] = any(d <= mg[int(p)] for p, _, _, d in rows)
    return out


@settings(max_examples=12, deadline=None, derandomize=True)
@given(
    name=st.sampled_from(["panda", "ur5"]),
    seed=st.integers(0, 2**31 - 1),
    levels=st.sampled_from([(0.0, 0.01), (0.0, 0.003, 0.03), (0.001, 0.02)]),
)
def test_a_block_takes_each_pair_at_its_own_margin(
    scenes: dict[str, Any], name: str, seed: int, levels: tuple[float, ...]
) -> None:
    """The lifted checks give each pair its own margin: no row answered free has a pair
    within its own, and a row answered in contact has one within the largest.

    Exactly the answers of the pairs' own margins on the Panda (convex shapes only); the
    UR5's non-convex meshes go to the triangles at the largest margin (conservative).
    """
    scene = scenes[name]
    P = scene._packed()
    S, B = P.kernel_args(), P.block_args()
    L = _plan.lanes(S, B)
    rng = np.random.default_rng(seed)
    n = S[19].shape[0]
    mg = np.where(rng.random(n) < 0.6, levels[0], rng.choice(levels, n))
    pool, hit = _pool(scene, 0.0)
    # mostly rows free at no margin, so that the pairs' margins decide them
    free = rng.choice(np.flatnonzero(~hit), 5 * LANES)
    rows = np.concatenate([free, rng.choice(len(pool), LANES)])
    Q = pool[rng.permutation(rows)]
    own = _own_margin_contacts(scene, Q, mg)
    top = np.array([scene.in_collision(q, float(mg.max())) for q in Q])
    # only a draw that tests both answers (the UR5's forearm and second wrist, about 14 mm
    # apart wherever the arm is, drawn a 2-3 cm margin put every row in contact: seed 420)
    assume(own.any() and not own.all())
    for k0 in range(0, len(Q), LANES):
        R = np.ascontiguousarray(Q[k0 : k0 + LANES])
        got = _plan._any_blocked(S, B, L, R, mg, np.empty(3, np.int64))
        end = got if got >= 0 else len(R)
        assert not own[k0 : k0 + end].any()  # answered free: free at the pairs' own margins
        if got >= 0:
            assert top[k0 + got]
            if name == "panda":
                assert own[k0 + got]


def test_the_sampled_check_compiles_once_for_both_ends(scenes: dict[str, Any]) -> None:
    """The tree's growth checks an edge with its end, the edge checks without: one copy.

    Passed as a constant, the flag would be typed as a literal and each value would compile
    its own ``_sampled`` (with the block check inside it: seconds on an empty cache). The
    two callers are compiled afresh here (not loaded from the cache, which leaves their
    callees untyped), so that their calls type ``_sampled``.
    """
    from numba import njit, types

    from armature.collision._advance import terms

    scene = scenes["panda"]
    robot = scene.robot
    dof = robot.dof
    P = scene._packed()
    S, B = P.kernel_args(), P.block_args()
    L = _plan.lanes(S, B)
    qa, qb = robot.lower + 0.4 * (robot.upper - robot.lower), np.zeros(dof)
    hit, q = np.empty(3, np.int64), np.empty(dof)
    counter = np.array([0, 2**62], dtype=np.int64)
    memo, nb = np.empty((0, dof)), np.zeros(1, dtype=np.int64)
    tree = np.zeros((2, 4, dof))
    tree[:, 0] = qa
    parent, flags = np.full((2, 4), -1, np.int64), np.zeros((2, 4), np.int8)
    count = np.ones(2, np.int64)
    extend = njit(cache=False)(_plan._extend.py_func)
    extend(S, B, L, tree, parent, flags, count, 0, qb, 0.5, 0.0, 0.01, hit, np.empty(dof),
           q, counter, memo, nb)  # fmt: skip
    edge = njit(cache=False)(_plan._edge_free.py_func)
    edge(S, B, L, terms(P, robot), qa, qb, 0.0, 0.01, hit, q, counter, memo, nb)
    sigs = _plan._sampled.signatures
    lit = [(i, t) for sig in sigs for i, t in enumerate(sig) if isinstance(t, types.Literal)]
    assert sigs and not lit, lit
    assert len({sig[-1] for sig in sigs}) == 1
