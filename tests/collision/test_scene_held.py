"""Objects the robot holds (``Scene.attach`` / ``detach``), as MoveIt's attached objects.

A long part is grasped between the Panda's fingers. Held, it moves with the hand, is
checked against the scene's objects and the arm's links (not the hand and the fingers
that grasp it), and every consumer sees it: the batch check, the planner, another arm's
cell check. The oracle for a held object is the same part placed as a world object at the
hand's pose (for its pairs with the links) and coal (for its pairs with the objects:
object-object pairs are never checked in a world scene).
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armature as am
from armature.spatial import transl
from tests._shared import PANDA_READY, panda_hand

Q0 = PANDA_READY
FINGERS = ("panda_leftfinger", "panda_rightfinger")
PART = (0.03, 0.03, 0.22)  # [m] a bar along the hand's z, from 0.08 to 0.30 below the hand
IN_HAND = transl(0.0, 0.0, 0.19)
TABLE = (0.3, 0.3, 0.04)  # [m] under the hand, clear of the arm's column


@pytest.fixture(scope="module")
def panda():
    return panda_hand()


def _hand(robot, q):
    return robot.fk_all(q)["panda_hand"]


def _held(robot, table_top=0.33):
    """The part grasped at Q0, a table under it whose top is ``table_top`` [m] high."""
    sc = am.Scene(robot)
    sc.add_box("part", PART, _hand(robot, Q0) @ IN_HAND)
    sc.attach("part", "panda_hand", Q0, touch_links=FINGERS)
    sc.add_box("table", TABLE, transl(0.31, 0.0, table_top - 0.02))
    return sc


def test_a_held_part_moves_with_the_hand_and_only_its_touch_links_may_touch_it(panda):
    sc = am.Scene(panda)
    T_part = _hand(panda, Q0) @ IN_HAND
    sc.add_box("part", PART, T_part)
    names = {n for c in sc.contacts(Q0) for n in (c.a, c.b)}
    assert sc.in_collision(Q0) and names == {"part", *FINGERS}  # lying between the fingers
    sc.attach("part", "panda_hand", Q0, touch_links=FINGERS)
    assert sc.held == {"part": "panda_hand"} and sc.objects == ()
    assert not sc.in_collision(Q0)
    assert all("part" not in p or not set(p) & {"panda_hand", *FINGERS} for p in sc.pairs)
    # a table 4 cm above the part's lower end: the part hits it, the fingers stay clear
    sc.add_box("table", TABLE, transl(0.31, 0.0, 0.31))
    assert sc.in_collision(Q0)
    assert {(c.a, c.b) for c in sc.contacts(Q0)} == {("part", "table")}
    q1 = Q0.copy()
    q1[3] += 0.3  # the elbow opens: hand and part rise clear of the table
    assert _hand(panda, q1)[2, 3] - 0.30 > 0.35 and not sc.in_collision(q1)
    assert sc.check_path(np.vstack([q1, Q0]), 0.01).b == "table"
    sc.detach("part", q1)  # put down where the hand holds it at q1
    (box,) = sc.shapes("part")
    np.testing.assert_allclose(box.T, _hand(panda, q1) @ IN_HAND, atol=1e-12)
    assert sc.held == {} and sc.objects == ("table", "part")


def test_bad_use_is_refused(panda):
    sc = _held(panda)
    with pytest.raises(am.FrameError, match="nope"):
        sc.attach("nope", "panda_hand", Q0)
    sc.add_sphere("ball", 0.05, transl(2.0, 0.0, 0.0))
    with pytest.raises(am.FrameError, match="panda_palm"):
        sc.attach("ball", "panda_palm", Q0)
    with pytest.raises(am.FrameError, match="touch_links"):
        sc.attach("ball", "panda_hand", Q0, touch_links=["panda_finger"])
    with pytest.raises(am.InputError, match="q"):
        sc.attach("ball", "panda_hand", Q0[:6])
    with pytest.raises(am.InputError, match="held by panda_hand"):
        sc.set_pose("part", np.eye(4))
    with pytest.raises(am.FrameError, match="ball"):
        sc.detach("ball", Q0)
    with pytest.raises(am.InputError, match="already"):
        sc.add_box("part", (0.1, 0.1, 0.1))
    assert sc.held == {"part": "panda_hand"} and "ball" in sc.objects  # nothing half-done
    back = pickle.loads(pickle.dumps(sc))
    assert back.held == sc.held and back.pairs == sc.pairs
    sc.remove("part")
    assert sc.held == {} and all("part" not in p for p in sc.pairs)


@pytest.fixture(scope="module")
def both(panda):
    """The held scene, and the same with the part as a world object (moved per example)."""
    world = am.Scene(panda)
    world.add_box("part", PART, _hand(panda, Q0) @ IN_HAND)
    world.add_box("table", TABLE, transl(0.31, 0.0, 0.31))
    for link in ("panda_hand", *FINGERS):
        world.allow(link, "part")
    return _held(panda), world


@settings(max_examples=15, deadline=None, derandomize=True, database=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7))
def test_held_checks_equal_the_part_placed_in_the_world(panda, both, u):
    coal = pytest.importorskip("coal")
    sc, world = both
    q = panda.lower + np.asarray(u) * (panda.upper - panda.lower)
    T = _hand(panda, q) @ IN_HAND
    world.set_pose("part", T)  # where the hand holds it at q
    margin = 0.5
    held = {(c.a, c.b): c.distance for c in sc.contacts(q, margin) if "part" in (c.a, c.b)}
    ref = {(c.a, c.b): c.distance for c in world.contacts(q, margin) if "part" in (c.a, c.b)}
    req = coal.DistanceRequest()
    res = coal.DistanceResult()
    d = coal.distance(
        coal.Box(*PART),
        coal.Transform3s(T[:3, :3], T[:3, 3]),
        coal.Box(*TABLE),
        coal.Transform3s(np.eye(3), np.array([0.31, 0.0, 0.31])),
        req,
        res,
    )
    if d <= margin:
        ref[("part", "table")] = d
    assert held.keys() == ref.keys()
    for k, dk in ref.items():
        if dk > 0:  # while apart, exact distances agree (in contact: each its own depth)
            assert held[k] == pytest.approx(dk, abs=1e-9), k
        else:
            assert held[k] <= 1e-9, k
    Q = np.vstack([q, Q0, q])
    single = [sc.in_collision(x) for x in Q]
    assert list(sc.in_collision(Q)) == single
    # the same pairs but the part's with the table, which coal decides
    assert set(sc.pairs) == set(world.pairs) | {("part", "table")}
    assert single[0] == (world.in_collision(q) or ("part", "table") in ref and d <= 0)


def test_the_planner_and_another_arm_see_the_held_part(panda):
    from armature.collision._others import CellChecker

    sc = _held(panda, table_top=0.20)
    q1 = Q0.copy()
    q1[0] = 1.2
    assert not sc.in_collision(q1)
    res = am.plan_path(sc, Q0, q1, timeout=5.0, seed=1)
    assert res.success and np.array_equal(res.q[0], Q0) and np.array_equal(res.q[-1], q1)
    assert sc.check_path(res.q, 0.005) is None  # the part too, along the whole path
    # another arm's held part is an obstacle for this arm, posed where that hand holds it
    Tb = transl(0.0, 0.6, 0.0)
    ck = CellChecker(am.Scene(panda), [("b", sc, Tb)])
    ck.set_other(0, q1)
    i = ck.pack.names.index("b/part")
    W = np.vstack([ck.pack.W_ob[i], [0.0, 0.0, 0.0, 1.0]])
    np.testing.assert_allclose(W, Tb @ _hand(panda, q1), atol=1e-12)
