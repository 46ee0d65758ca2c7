"""Collision-free IK (``free_ik``) and planning to a tool pose (``plan_to_pose``).

Every solution returned is checked by FK against the pose and by the scene; the answer is
checked against what the plain IK gives (the free ones among all of them, nearest first),
and a plan's last waypoint reaches the pose.
"""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature.collision import free_ik, plan_to_pose
from armature.spatial import transl
from tests._shared import PANDA_READY, panda_hand

Q0 = PANDA_READY


@pytest.fixture(scope="module")
def puma():
    robot = am.models.puma560()
    sc = am.Scene(robot)
    sc.add_box("table", (2.0, 2.0, 0.05), transl(0.0, 0.0, -0.7))
    return robot, sc


def _pose_err(robot, q, T):
    return np.abs(robot.fk(q) - T).max()


def test_closed_form_solutions_are_the_free_ones_of_ik_all_nearest_first(puma):
    robot, sc = puma
    q_ref = np.array([0.3, -0.6, 0.4, 0.2, 0.5, -0.3])
    T = robot.fk(q_ref)
    every = np.asarray(robot.ik_all(T, q0=q_ref).q)
    assert len(every) >= 4
    free = every[~sc.in_collision(every)]
    # a post where some of the solutions put the arm, not the one we came from
    hit = [q for q in free if not np.allclose(q, q_ref, atol=1e-6)]
    elbow = robot.fk_all(hit[0])["link3"][:3, 3]
    sc.add_sphere("post", 0.05, transl(*elbow))
    try:
        got = free_ik(sc, T, q_ref, count=50)
        want = every[~sc.in_collision(every)]
        assert 0 < len(got) < len(every)
        assert {tuple(np.round(q, 9)) for q in got} == {tuple(np.round(q, 9)) for q in want}
        d = np.abs(got - q_ref).max(axis=1)
        assert np.all(np.diff(d) >= 0) and d[0] < 1e-6  # q_ref itself is free and first
        assert not sc.in_collision(got).any()
        assert all(_pose_err(robot, q, T) < 1e-9 for q in got)
        assert len(free_ik(sc, T, q_ref, count=2)) == 2
    finally:
        sc.remove("post")


def test_numeric_solutions_of_a_redundant_arm(puma):
    robot = panda_hand()
    sc = am.Scene(robot)
    sc.add_box("table", (1.0, 1.0, 0.04), transl(0.3, 0.0, -0.1))
    T = robot.fk(Q0)
    got = free_ik(sc, T, Q0, attempts=12, seed=3)
    assert len(got) >= 2 and not sc.in_collision(got).any()
    assert all(_pose_err(robot, q, T) < 1e-5 for q in got)
    assert np.abs(got[0] - Q0).max() < 1e-3  # from Q0 itself first: the nearest
    assert np.array_equal(got, free_ik(sc, T, Q0, attempts=12, seed=3))  # seeded
    # out of reach: no solution, not an error
    assert free_ik(sc, transl(3.0, 0.0, 0.0) @ T, Q0, attempts=3).shape == (0, 7)


def test_plan_to_pose_reaches_the_pose_around_an_obstacle(puma):
    robot, sc = puma
    q_a = np.array([-0.8, -0.5, 0.3, 0.0, 0.4, 0.0])
    q_b = np.array([0.8, -0.5, 0.3, 0.0, 0.4, 0.0])
    mid = robot.fk_all(0.5 * (q_a + q_b))["link3"][:3, 3]
    sc.add_sphere("ball", 0.12, transl(*mid))  # on the straight joint line
    try:
        assert sc.check_path(np.vstack([q_a, q_b]), 0.01) is not None
        T = robot.fk(q_b)
        res = plan_to_pose(sc, q_a, T, timeout=10.0, seed=2)
        assert res.success and np.array_equal(res.q[0], q_a)
        assert _pose_err(robot, res.q[-1], T) < 1e-9
        assert sc.check_path(res.q, 0.005) is None
        assert res.time > 0 and res.length > 0
        inside = transl(*mid) @ np.diag([1.0, -1.0, -1.0, 1.0])  # the tool in the ball
        none = plan_to_pose(sc, q_a, inside, timeout=2.0)
        assert not none.success and none.reason == "no collision-free IK solution"
    finally:
        sc.remove("ball")


def test_bad_input(puma):
    robot, sc = puma
    with pytest.raises(am.InputError, match="T_goal"):
        free_ik(sc, np.eye(3))
    with pytest.raises(am.InputError, match="count"):
        free_ik(sc, robot.fk(np.zeros(6)), count=0)
    with pytest.raises(am.InputError, match="q0"):
        free_ik(sc, robot.fk(np.zeros(6)), q0=np.zeros(5))
    with pytest.raises(am.InputError, match="count"):
        free_ik(sc, robot.fk(np.zeros(6)), count=True)
    for bad in (0, "1 s", None):
        with pytest.raises(am.InputError, match="timeout"):
            plan_to_pose(sc, np.zeros(6), robot.fk(np.zeros(6)), timeout=bad)
    with pytest.raises(am.InputError, match="goals"):
        plan_to_pose(sc, np.zeros(6), robot.fk(np.zeros(6)), goals=0)


def test_the_default_q0_is_finite_for_continuous_joints(puma):
    robot, sc = puma  # the PUMA's joints have no finite bounds: the limits' middle is nan
    assert not np.isfinite(robot.lower).any()
    T = robot.fk(np.array([0.3, -0.5, 0.4, 0.2, 0.6, -0.3]))
    got = free_ik(sc, T)
    assert len(got) >= 2 and all(_pose_err(robot, q, T) < 1e-9 for q in got)
    assert np.array_equal(got, free_ik(sc, T, q0=np.zeros(6)))  # near 0 first
