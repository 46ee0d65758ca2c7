"""The sampled checks' order by remembered blocked samples: the same answers, fewer checks.

``_plan._sampled`` checks an edge first at the sample nearest a blocked configuration it
remembers, then in bisection order (after the first, ``LANES`` samples a block check):
every inner sample once, so its answer is the plain bisection's
(:func:`_plan.sampled_free`) whatever the memory holds.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import armature as am
from armature.collision._kernels import _plan


@pytest.fixture(scope="module")
def wall() -> am.Scene:
    scene = am.Scene(am.models.panda_urdf())
    T = np.eye(4)
    T[:3, 3] = [0.45, 0.0, 0.25]
    scene.add_box("wall", (0.3, 0.05, 0.5), T)
    return scene


unit = hnp.arrays(np.float64, 7, elements=st.floats(0.0, 1.0))


def _sampled(scene, qa, qb, step, memo, nb, end=False):
    counter = np.array([0, 2**62], dtype=np.int64)
    S, B = scene._packed().kernel_args(), scene._packed().block_args()
    free = _plan._sampled(S, B, _plan.lanes(S, B), qa, qb, 0.0, step, np.empty(3, np.int64),
                          np.empty(7), counter, memo, nb, end)  # fmt: skip
    return free, int(counter[0])


@settings(max_examples=12, deadline=None, derandomize=True)
@given(u=unit, v=unit, others=st.lists(unit, max_size=3), step=st.sampled_from([0.1, 0.25]))
def test_the_memory_orders_the_checks_and_never_changes_the_answer(wall, u, v, others, step):
    robot = wall.robot
    lo, hi = robot.lower, robot.upper
    qa, qb = lo + u * (hi - lo), lo + v * (hi - lo)
    qa[0], qb[0] = -0.9 * u[0], 0.9 * v[0]  # either side of the wall (x = 0.45 m)
    n = int(np.ceil(np.abs(qb - qa).max() / step))
    inner = qa + (np.arange(1, n)[:, None] / n) * (qb - qa)
    bad = wall.in_collision(inner) if n > 1 else np.zeros(0, bool)
    # any remembered configurations: random ones, and a blocked sample of this edge
    rows = [lo + o * (hi - lo) for o in others]
    if bad.any():
        rows.append(inner[np.flatnonzero(bad)[-1]])
    memo = np.zeros((_plan.MEMO, 7))
    if rows:
        memo[: len(rows)] = rows
    nb = np.array([len(rows)], dtype=np.int64)
    before = memo.copy()
    free, checks = _sampled(wall, qa, qb, step, memo, nb)
    P = wall._packed()
    plain = _plan.sampled_free(P.kernel_args(), P.block_args(), qa, qb, 0.0, step,
                               np.empty(3, np.int64), np.empty(7),
                               np.array([0, 2**62], dtype=np.int64))  # fmt: skip
    assert free == plain == (not bad.any())
    # with the end: qb's own verdict too, checked first
    with_end, _ = _sampled(wall, qa, qb, step, np.zeros((0, 7)), np.zeros(1, np.int64), True)
    assert with_end == (plain and not wall.in_collision(qb))
    if free:
        assert checks == max(n - 1, 0)  # every inner sample once
        assert nb[0] == len(rows) and np.array_equal(memo, before)
        return
    # the blocked sample found is remembered: one of the edge's, in contact
    assert nb[0] == len(rows) + 1
    k = np.flatnonzero(np.abs(inner - memo[len(rows)]).max(axis=1) <= 1e-12)
    assert len(k) == 1 and bad[k[0]]
    # the remembered blocked sample of this edge is the one nearest it: checked first,
    # alone (the block checks come after the first _HEAD samples)
    assert checks == _plan._HEAD == 1


def test_an_empty_memory_is_the_bisection(wall) -> None:
    qa = np.array([-0.8, 0.6, 0.0, -1.8, 0.0, 2.4, 0.8])
    qb = qa * np.r_[-1.0, np.ones(6)]
    memo, nb = np.zeros((_plan.MEMO, 7)), np.zeros(1, dtype=np.int64)
    free, checks = _sampled(wall, qa, qb, 0.1, memo, nb)
    # the middle (joint 1 = 0, reaching into the wall) is the bisection's first sample
    assert not free and checks == _plan._HEAD == 1 and nb[0] == 1
    np.testing.assert_allclose(memo[0], 0.5 * (qa + qb))
