"""Collision-aware motion in the controller (issue 20): pre-checks, per-cycle checks, avoid=True.

The Panda from its URDF (collision meshes, SRDF pairs), simulated clock: every figure is
the same bit for bit on a rerun.
"""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature.spatial import transl
from tests._shared import PANDA_READY, panda_hand
from tests.control.conftest import RESPONSE, check_stream

Q0 = PANDA_READY


@pytest.fixture(scope="module")
def panda():
    return panda_hand()


@pytest.fixture
def ctl():
    with am.Controller(rate=500, clock="sim", response_timeout=RESPONSE) as c:
        yield c


def _scene(robot, wall=True):
    sc = am.Scene(robot)
    sc.add_box("table", size=(1.0, 1.0, 0.04), pose=transl(0.3, 0.0, -0.1))
    if wall:  # in the hand's way when joint 1 turns to +1.5 rad
        sc.add_box("wall", size=(0.12, 0.04, 0.3), pose=transl(0.25, 0.22, 0.45))
    return sc


def _turn(angle):
    q = Q0.copy()
    q[0] = angle
    return q


def test_movej_into_a_box_is_refused_before_anything_moves(ctl, panda):
    sc = _scene(panda)
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=sc)
    arm.movej(_turn(1.5))
    with pytest.raises(am.CollisionError) as ei:
        arm.wait()
    e = ei.value
    assert {e.a, e.b} == {"panda_hand", "wall"}
    assert 0.0 < e.fraction < 1.0
    assert sc.in_collision(e.q)
    assert "fraction" in str(e)
    log = arm.log()
    assert (log.q == Q0).all() and (log.qd == 0).all()  # nothing moved
    assert arm.state == am.control.ArmState.IDLE
    # the arm is not latched: a free motion runs next
    arm.movej(_turn(-0.5))
    arm.wait()
    assert np.array_equal(arm.q_commanded, _turn(-0.5))


def test_a_free_move_passes_and_the_scene_can_be_swapped(ctl, panda):
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=_scene(panda, wall=False))
    arm.movej(_turn(1.5))
    arm.wait()
    assert np.array_equal(arm.q_commanded, _turn(1.5))
    arm.scene = _scene(panda)  # the wall is now between the hand and Q0
    arm.movej(Q0)
    with pytest.raises(am.CollisionError):
        arm.wait()
    arm.scene = None  # checks off
    arm.movej(Q0)
    arm.wait()
    assert np.array_equal(arm.q_commanded, Q0)


def test_a_breach_while_moving_is_a_controlled_stop_before_contact(ctl, panda):
    clearance = 0.05
    sc = _scene(panda, wall=False)
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=sc, clearance=clearance)
    arm.movej(_turn(1.5), speed=0.3)  # the pre-check passes: no wall yet
    ctl.sleep(0.4)
    assert arm.state == am.control.ArmState.MOVING
    # an obstacle appears on the way (a person, a part placed): changed in place, the
    # scene reaches the loop before add_box returns
    sc.add_box("wall", size=(0.12, 0.04, 0.3), pose=transl(0.25, 0.22, 0.45))
    with pytest.raises(am.CollisionError) as ei:
        arm.wait()
    assert {ei.value.a, ei.value.b} == {"panda_hand", "wall"}
    assert "clearance" in str(ei.value)
    log = arm.log()
    check_stream(log, arm.limits, panda)
    assert (log.qd[-1] == 0).all() and arm.state == am.control.ArmState.IDLE
    assert not sc.in_collision(log.q).any()  # stopped inside the clearance, before contact
    assert sc.in_collision(log.q[-1], margin=clearance)
    assert 0.1 < log.q[-1, 0] < 1.0  # stopped on the way, not at the goal


def test_a_cartesian_segment_is_checked_before_it_starts(ctl, panda):
    T0 = panda.fk(Q0)
    T1 = transl(0.0, 0.35, 0.0) @ T0  # the hand straight along +y, through a wall
    sc = _scene(panda, wall=False)
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=sc)
    pos = am.Position("side", lhs=[arm.T6], rhs=[am.Transform.const("P", T1)])
    sc.add_box("plate", size=(0.3, 0.02, 0.12), pose=transl(T0[0, 3], 0.17, T0[2, 3]))
    arm.move(pos, mode="cartesian")
    with pytest.raises(am.CollisionError) as ei:
        arm.wait()
    e = ei.value
    assert {e.a, e.b} == {"panda_hand", "plate"} and "side" in str(e)
    # the hand meets the plate's face (y = 0.16) about 0.16 / 0.35 of the way
    assert 0.05 < e.fraction < 0.46
    assert sc.in_collision(e.q)
    log = arm.log()
    assert (log.q == Q0).all() and (log.qd == 0).all()  # nothing moved
    sc.remove("plate")  # reaches the loop too: the same motion now runs
    arm.move(pos, mode="cartesian")
    arm.wait()
    log = arm.log()
    assert np.abs(panda.fk(log.q[-1]) - T1).max() < 1e-6
    assert not sc.in_collision(log.q).any()
    check_stream(log, arm.limits, panda)


def test_scene_changes_reach_the_loop_until_it_is_detached(ctl, panda):
    sc = _scene(panda, wall=False)
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=sc)
    sc.add_box("wall", size=(0.12, 0.04, 0.3), pose=transl(0.25, 0.22, 0.45))
    arm.movej(_turn(1.5))
    with pytest.raises(am.CollisionError):
        arm.wait()
    sc.set_pose("wall", transl(0.25, -0.22, 0.45))  # moved to the other side
    arm.movej(_turn(1.5))
    arm.wait()
    assert np.array_equal(arm.q_commanded, _turn(1.5))
    # back through the wall's new place: each refusal names a pair, allowed at once
    allowed = []
    for _ in range(8):
        arm.movej(_turn(-1.5))
        try:
            arm.wait()
            break
        except am.CollisionError as e:
            assert (e.a, e.b) not in allowed
            allowed.append((e.a, e.b))
            sc.allow(e.a, e.b)
    assert allowed and np.array_equal(arm.q_commanded, _turn(-1.5))
    for a, b in allowed:
        sc.disallow(a, b)
    arm.movej(_turn(0.0))
    with pytest.raises(am.CollisionError):
        arm.wait()
    other = _scene(panda, wall=False)
    arm.scene = other  # sc no longer the arm's: its changes are not sent (sent, its wall
    sc.add_sphere("ball", 0.05, transl(2.0, 2.0, 2.0))  # would refuse the move below)
    assert arm.scene is other and not list(sc._watchers)
    arm.movej(_turn(0.0))
    arm.wait()
    assert np.array_equal(arm.q_commanded, _turn(0.0))


def test_edits_in_an_editing_block_reach_the_loop_once_at_its_end(ctl, panda, monkeypatch):
    sc = _scene(panda, wall=False)
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=sc)
    sent = []
    real = type(arm)._scene_changed
    monkeypatch.setattr(type(arm), "_scene_changed", lambda a, s: sent.append(1) or real(a, s))
    with sc.editing():  # e.g. a depth camera's boxes: one send, not one per box
        for i in range(10):
            sc.add_box(f"far{i}", size=(0.05, 0.05, 0.05), pose=transl(1.5, -1.0 + 0.2 * i, 1.0))
        sc.add_box("wall", size=(0.12, 0.04, 0.3), pose=transl(0.25, 0.22, 0.45))
        assert not sent
    assert len(sent) == 1
    arm.movej(_turn(1.5))
    with pytest.raises(am.CollisionError) as ei:
        arm.wait()
    assert "wall" in (ei.value.a, ei.value.b)


def test_a_held_part_is_checked_as_the_arm_moves_it(ctl, panda):
    def hand(q):
        return panda.fk_all(q)["panda_hand"]

    sc = _scene(panda, wall=False)
    # a bar just below the fingertips (0.11 m below the hand), 0.12-0.34 m, as a magnet holds it
    sc.add_box("bar", (0.03, 0.03, 0.22), hand(Q0) @ transl(0.0, 0.0, 0.23))
    # where the bar's lower end, not the fingers, will be once the hand carries it there
    sc.add_box("post", (0.06, 0.06, 0.06), hand(_turn(0.8)) @ transl(0.0, 0.0, 0.31))
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=sc)
    arm.movej(_turn(0.8))
    arm.wait()  # the bar stays where it lies: the hand passes over the post
    arm.movej(Q0)
    arm.wait()
    sc.attach("bar", "panda_hand", Q0)
    arm.movej(_turn(0.8))  # now the hand carries the bar into the post
    with pytest.raises(am.CollisionError) as ei:
        arm.wait()
    assert {ei.value.a, ei.value.b} == {"bar", "post"}
    assert np.array_equal(arm.q_commanded, Q0)
    sc.detach("bar", Q0)
    arm.movej(_turn(0.8))
    arm.wait()
    assert np.array_equal(arm.q_commanded, _turn(0.8))


def test_two_arms_see_each_other(ctl, panda):
    from armature.collision._others import CellChecker

    # b stands 0.6 m along y from a, turned to face it
    Tb = transl(0.0, 0.6, 0.0) @ np.diag([-1.0, -1.0, 1.0, 1.0])
    kw = {"scene": am.Scene(panda), "clearance": 0.05}
    a = ctl.attach(panda, name="a", q0=Q0, **kw)
    b = ctl.attach(panda, name="b", q0=_turn(1.3), base=Tb, **kw)
    a.movej(_turn(1.3))  # into b's hand, which stands there: refused before it starts
    with pytest.raises(am.CollisionError) as ei:
        a.wait()
    assert ei.value.a.startswith("panda_") and ei.value.b.startswith("b/panda_")
    assert (a.log().q == Q0).all()
    b.movej(Q0)
    b.wait()
    n0 = len(a.log().q)
    # both turn toward each other at once: each pre-check sees the other at rest, clear;
    # the per-cycle checks stop them under control, inside the clearance
    a.movej(_turn(1.3), speed=0.5)
    b.movej(_turn(1.3), speed=0.5)
    errors = []
    for arm in (a, b):
        try:
            arm.wait()
        except am.CollisionError as e:
            errors.append(e)
    assert errors and all("clearance" in str(e) for e in errors)
    la, lb = a.log(), b.log()
    check_stream(la, a.limits, panda)
    check_stream(lb, b.limits, panda)
    ck = CellChecker(am.Scene(panda), [("b", am.Scene(panda), Tb)])
    for qa, qb in zip(la.q[n0:], lb.q[n0:], strict=True):
        ck.set_other(0, qb)
        assert ck.first_hit(np.ascontiguousarray(qa), 0.0) is None  # never in contact
    assert la.q[-1, 0] < 1.3 and lb.q[-1, 0] < 1.3


def test_avoid_reaches_the_goal_without_contact(ctl, panda):
    pytest.importorskip("armature.collision._planning", reason="plan_path not yet importable")
    sc = _scene(panda)
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=sc)
    goal = _turn(1.5)
    arm.movej(goal, avoid=True, timeout=20.0)  # the first plan may load the planner's kernels
    arm.wait()
    log = arm.log()
    assert np.array_equal(log.q[-1], goal)
    assert not sc.in_collision(log.q).any()
    check_stream(log, arm.limits, panda)


def test_avoid_to_a_pose_plans_to_a_free_ik_solution(ctl, panda):
    sc = _scene(panda)
    arm = ctl.attach(panda, name="panda", q0=Q0, scene=sc)
    T = panda.fk(_turn(1.5))  # the hand's pose beyond the wall
    pos = am.Position("beyond", lhs=[arm.T6], rhs=[am.Transform.const("P", T)])
    arm.movej(pos, avoid=True, timeout=20.0)
    arm.wait()
    log = arm.log()
    assert np.abs(panda.fk(log.q[-1]) - T).max() < 1e-9
    assert not sc.in_collision(log.q).any()
    check_stream(log, arm.limits, panda)
    belt = am.Transform.func("belt", lambda t: T)
    with pytest.raises(am.InputError, match="moves"):
        arm.movej(am.Position("belt", lhs=[arm.T6], rhs=[belt]), avoid=True)


def test_bad_collision_input_is_refused(ctl, panda):
    with pytest.raises(am.InputError, match="scene"):
        with pytest.warns(am.GeometryWarning):
            ctl.attach(panda, name="x", q0=Q0, scene=am.Scene(am.models.ur5()))
    with pytest.raises(am.InputError, match="clearance"):
        ctl.attach(panda, name="x", q0=Q0, scene=am.Scene(panda), clearance=-1.0)
    arm = ctl.attach(panda, name="panda", q0=Q0)
    with pytest.raises(am.InputError, match="clearance"):
        arm.clearance = float("nan")
    with pytest.raises(am.InputError, match="avoid"):
        arm.movej(_turn(0.3), avoid=True)  # no scene
    arm.scene = am.Scene(panda)
    with pytest.raises(am.InputError, match="avoid"):
        arm.movej(_turn(0.3), avoid=True, replace=True)
    with pytest.raises(am.InputError):
        arm.scene = "table"
