"""Collision stops as properties over whole logs (issue 20): an obstacle appears on the way.

Hypothesis writes joint moves of the Panda (its URDF meshes, SRDF pairs, a table) at
random speeds and clearances, and while each runs places a box on the way — where the
hand will pass, at a random time, of a random size — by editing the attached scene in
place (as a person or a part entering the cell). Whatever happens:

* every logged command is within the joint, velocity, acceleration and jerk limits, and
  the arm is at rest when the program is done;
* no command the loop accepted after the box appeared comes within the clearance (the
  brake after a breach excepted: a stop is not stopped);
* either the move reached its goal exactly, or ``wait()`` raised the loop's
  ``CollisionError`` naming a pair with the box, for a refused command within the
  clearance, and the stop took the full limits: no longer than Ruckig's time-optimal stop
  from the last accepted state;
* the arm is not latched: with the box gone, it moves back to where it started.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, event, given
from hypothesis import strategies as st

import armature as am
from armature.control import ArmState
from armature.spatial import transl
from tests._shared import PANDA_READY, panda_hand
from tests.control.test_safety_properties import (
    DT,
    RATE,
    SET,
    check_commands,
    movej_duration,
    ruckig_stop_time,
)

Q0 = PANDA_READY


@pytest.fixture(scope="module")
def cell():
    robot = panda_hand()
    sc = am.Scene(robot)
    sc.add_box("table", size=(1.0, 1.0, 0.04), pose=transl(0.3, 0.0, -0.1))
    with am.Controller(rate=RATE, clock="sim", response_timeout=5.0) as ctl:
        arm = ctl.attach(robot, name="panda", q0=Q0, scene=sc)
        yield robot, sc, ctl, arm


@SET(max_examples=12)
@given(
    turn=st.floats(0.4, 1.5).flatmap(lambda a: st.sampled_from([a, -a])),
    bend=st.lists(st.floats(-0.3, 0.3), min_size=6, max_size=6),
    speed=st.floats(0.2, 1.0),
    clearance=st.sampled_from([0.0, 0.02, 0.06]),
    appear=st.floats(0.05, 0.8),  # when the box appears: a share of the move's duration
    where=st.floats(0.1, 1.0),  # where it stands: the hand's place at this path fraction
    size=st.floats(0.03, 0.15),
    lift=st.sampled_from([0.0, 0.0, 0.45]),  # [m] above the hand's way: mostly missed
)
def test_an_obstacle_on_the_way_is_a_controlled_stop(
    cell, turn, bend, speed, clearance, appear, where, size, lift
):
    robot, sc, ctl, arm = cell
    arm.clearance = clearance
    start = Q0
    goal = np.clip(Q0 + np.r_[turn, bend], robot.lower, robot.upper)
    assume(sc.check_path(np.vstack([start, goal]), 0.01, margin=clearance) is None)
    p = robot.fk(start + where * (goal - start))[:3, 3] + [0.0, 0.0, lift]
    t0 = ctl.time
    arm.movej(goal, speed=speed)
    ctl.sleep(appear * movej_duration(start, goal, arm.limits, speed))
    t_box = ctl.time
    sc.add_box("box", size=(size, size, size), pose=transl(*p))  # reaches the loop now
    error = None
    try:
        arm.wait()
    except am.CollisionError as e:
        error = e
    log = arm.log()
    i = int(np.searchsorted(log.t, t0))
    q, qd, qdd, state = log.q[i:], log.qd[i:], log.qdd[i:], log.state[i:]
    check_commands(q, qd, qdd, arm.limits, robot.lower, robot.upper, "panda log")
    assert np.all(qd[-1] == 0.0) and np.all(qdd[-1] == 0.0), "moving at the end"
    after = log.t[i:] > t_box + DT  # the cycles that saw the box
    stopping = state == ArmState.STOPPING
    event("reached" if error is None else "stopped")
    if error is None:
        np.testing.assert_allclose(arm.q_commanded, goal, rtol=0, atol=1e-12)
        assert not sc.in_collision(q[after], margin=clearance).any(), "a breach was missed"
    else:
        assert "box" in (error.a, error.b), (error.a, error.b)
        assert sc.in_collision(error.q, margin=clearance)
        assert stopping[after].any(), "no brake after the breach"
        h = int(np.argmax(stopping & after))  # the first braking row
        # every command accepted before the brake kept the clearance
        assert not sc.in_collision(q[after][: int(np.sum(after[:h]))], margin=clearance).any()
        rest = h + int(np.flatnonzero(np.abs(qd[h:]).max(1) == 0)[0])
        t_stop = (rest - h + 1) * DT
        assert t_stop <= ruckig_stop_time(qd[h - 1], qdd[h - 1], arm.limits) + 2 * DT
    sc.remove("box")
    arm.movej(start)  # not latched: back to the start
    arm.wait()
    np.testing.assert_allclose(arm.q_commanded, start, rtol=0, atol=1e-12)
