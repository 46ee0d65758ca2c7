"""Several robots in one loop, synchronised motions, hung drivers, threads, the real clock."""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest

import armature as am
from armature.control import ArmState, ControlTimeoutError, DriverError
from armature.drivers import SimDriver
from armature.spatial import transl
from tests.control.conftest import check_stream, puma


def test_two_arms_move_at_once_and_independently(ctl):
    a = puma(ctl, "left")
    b = ctl.attach(am.models.panda(), name="right", base=transl(1.0, 0, 0))
    qa = a.q + 0.3
    qb = b.positions["ready"] + 0.2
    a.movej(qa)
    b.movej(qb, speed=0.5)
    ctl.wait_all()
    la, lb = a.log(), b.log()
    assert np.abs(a.q - qa).max() < 1e-12 and np.abs(b.q - qb).max() < 1e-12
    # both moved in the same cycles from the start
    assert np.linalg.norm(la.qd[5]) > 0 and np.linalg.norm(lb.qd[5]) > 0
    check_stream(la, a.limits, a.robot)
    check_stream(lb, b.limits, b.robot)
    assert np.allclose(b.pose, transl(1.0, 0, 0) @ b.robot.fk(b.q))
    # the base and tool given to attach, as copies (the arm's own stay as attached)
    assert np.array_equal(b.base, transl(1.0, 0, 0)) and np.array_equal(b.tool, np.eye(4))
    b.base[0, 3] = 9.0
    assert b.base[0, 3] == 1.0


def test_sync_starts_and_ends_in_the_same_cycle(ctl):
    a = puma(ctl, "a")
    b = ctl.attach(am.models.ur5(), name="b", base=transl(1.0, 0, 0))
    a.movej(a.q + 0.05)  # a is busy first: b's synchronised motion must wait for it
    with ctl.sync([a, b]):
        a.movej(a.positions["park"] + 0.6)
        b.movej(np.full(6, 0.3))
    ctl.wait_all()
    la, lb = a.log(), b.log()
    ma = np.linalg.norm(la.qd, axis=1) > 0
    mb = np.linalg.norm(lb.qd, axis=1) > 0
    # the synchronised segment: the last run of motion on each
    start_a = np.flatnonzero(~ma[:-1] & ma[1:])[-1] + 1
    start_b = np.flatnonzero(~mb[:-1] & mb[1:])[-1] + 1
    end_a, end_b = np.flatnonzero(ma)[-1], np.flatnonzero(mb)[-1]
    assert la.t[start_a] == lb.t[start_b] and la.t[end_a] == lb.t[end_b]
    with pytest.raises(am.InputError, match="two or more"):
        with ctl.sync([a]):
            pass


def test_sync_is_atomic_whatever_happens_inside_the_block(ctl):
    a = puma(ctl, "a")
    b = ctl.attach(am.models.ur5(), name="b", base=transl(1.0, 0, 0))
    qa, qb = a.q.copy(), b.q.copy()
    # unequal counts: nothing is queued, nothing is left busy
    with pytest.raises(am.InputError, match="same number of motions"):
        with ctl.sync([a, b]):
            a.movej(qa + 0.2)
            a.movej(qa + 0.1)
            b.movej(qb + 0.2)
    ctl.sleep(0.5)
    assert not a.busy and not b.busy
    assert np.array_equal(a.q, qa) and np.array_equal(b.q, qb)
    # an exception inside the block propagates as itself, and queues nothing
    with pytest.raises(ZeroDivisionError):
        with ctl.sync([a, b]):
            a.movej(qa + 0.2)
            b.movej(qb + 0.2)
            1 / 0  # noqa: B018
    ctl.sleep(0.5)
    assert np.array_equal(a.q, qa) and np.array_equal(b.q, qb)
    # and the arms still take motions afterwards
    a.movej(qa + 0.1)
    b.movej(qb + 0.1)
    ctl.wait_all(timeout=30.0)
    assert np.abs(a.q - qa - 0.1).max() < 1e-12 and np.abs(b.q - qb - 0.1).max() < 1e-12


def test_attaching_under_the_real_clock_does_not_stall_the_arms_already_moving():
    with am.Controller(rate=500, clock="real", response_timeout=5.0) as ctl:
        a = ctl.attach(am.models.ur5(), name="a")
        for k in range(20):
            a.movej(np.full(6, 0.3 if k % 2 == 0 else -0.3))
        ctl.timing(reset=True)
        ctl.attach(am.models.panda(), name="b", base=transl(1.0, 0, 0))
        tm = ctl.timing()
        a.halt()
    # the old attach opened the driver and loaded the kernels inside the cycle: 380-500
    # cycles missed (~0.9 s). Now it runs beside the loop, which keeps its deadlines: what
    # is left is the machine's own jitter, well under a tenth of that on a loaded machine
    assert tm.cycles > 0
    assert tm.missed < 40, tm


def test_link_frame_of_another_arm_is_a_goal(ctl):
    leader = puma(ctl, "leader")
    follower = puma(ctl, "follower", base=transl(0.0, 0.05, 0.0))
    with pytest.raises(am.FrameError):
        leader.link_frame("no_such_link")
    flange = leader.link_frame(leader.robot.tip_link)
    offset = am.Transform.const("offset", transl(0, 0, -0.05))
    # the follower's tool goes 5 cm back along the leader's flange z, wherever the leader is
    pos = am.Position("meet", lhs=[follower.T6], rhs=[flange, offset])
    follower.move(pos, mode="joint")
    follower.wait()
    expect = leader.robot.fk(leader.q, link=leader.robot.tip_link) @ transl(0, 0, -0.05)
    assert np.linalg.norm(follower.pose[:3, 3] - expect[:3, 3]) < 1e-6


class _HangingDriver(SimDriver):
    """Reads hang (forever, as a dead fieldbus would) once the robot has been moved.

    ``inline = False``: a driver that may block runs in a worker thread of its own, under
    its ``watchdog_timeout`` (the simulator itself is called inline).
    """

    inline = False
    watchdog_timeout = 0.1

    def read(self):
        if self._state.time > 0.05:
            time.sleep(3600)
        return super().read()


def test_a_hung_driver_faults_its_arm_alone_and_every_call_returns():
    with am.Controller(rate=500, clock="sim", response_timeout=5.0) as ctl:
        arm = ctl.attach(am.models.ur5(), name="ur5", driver=_HangingDriver())
        other = puma(ctl, "other", base=transl(2.0, 0, 0))
        arm.movej(np.full(6, 0.2))
        with pytest.raises(DriverError, match="did not return within its watchdog_timeout"):
            arm.wait()
        assert arm.state == ArmState.FAULTED
        # the loop goes on: the other arm moves, the hung one's calls answer
        q1 = other.q + 0.1
        other.movej(q1)
        other.wait()
        assert np.abs(other.q - q1).max() < 1e-12
        assert arm.log().t.size > 0 and ctl.timing().cycles > 0
        arm.halt()
        with pytest.raises(DriverError, match="latched|hung"):
            arm.movej(np.zeros(6))
        with pytest.raises(DriverError, match="cannot be reset"):
            arm.reset()
        assert arm.q.shape == (6,)


def test_threads_issuing_commands_keep_a_consistent_state(ctl):
    arms = [puma(ctl, f"p{i}", base=transl(2.0 * i, 0, 0)) for i in range(2)]
    seconds = float(os.environ.get("ARMATURE_STRESS_SECONDS", "2"))
    errors: list[BaseException] = []
    done = [0] * 6
    stop = time.monotonic() + seconds

    def worker(k):
        rng = np.random.default_rng(k)
        arm = arms[k % 2]
        while time.monotonic() < stop:
            op = rng.integers(0, 5)
            try:
                if op == 0:
                    arm.movej(arm.positions["park"] + rng.uniform(-0.2, 0.2, 6), speed=1.0)
                elif op == 1:
                    try:
                        arm.wait(timeout=2.0)
                    except ControlTimeoutError:
                        pass  # another thread kept it busy for 2 s of controller time
                elif op == 2:
                    assert arm.q.shape == (6,) and np.isfinite(arm.q).all()
                elif op == 3:
                    arm.halt()
                else:
                    ctl.sleep(0.01)
            except BaseException as exc:  # noqa: BLE001 - reported below
                errors.append(exc)
                return
            done[k] += 1

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=seconds + 60)
    assert not any(t.is_alive() for t in threads), "deadlock"
    assert not errors, errors
    assert all(n > 0 for n in done)  # every thread got its commands through
    for arm in arms:
        arm.halt()
        arm.wait(timeout=5.0)
        log = arm.log()
        check_stream(log, arm.limits, arm.robot)
        assert np.all(np.diff(log.t) > 0)
        assert np.all(log.qd[-1] == 0)


def test_real_clock_runs_on_its_own_and_reports_timing():
    with am.Controller(rate=500, clock="real", response_timeout=5.0) as ctl:
        arm = ctl.attach(am.models.ur5(), name="ur5")
        goal = np.full(6, 0.1)
        arm.movej(goal)
        arm.wait(timeout=60.0)
        assert np.abs(arm.q - goal).max() < 1e-12
        t1 = ctl.time
        # controller time runs without the program waiting on it (however slow the machine)
        deadline = time.monotonic() + 30.0
        while ctl.time <= t1 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert ctl.time > t1
        tm = ctl.timing()
    # every cycle is either run or counted as missed: together they make the elapsed time
    assert tm.cycles > 0 and tm.missed >= 0
    assert tm.period_mean > 0 and tm.jitter_max >= tm.jitter_p99 >= tm.jitter_p50 >= 0
    assert tm.cost_p99 >= tm.cost_p50 > 0
    assert tm.realtime.startswith(("SCHED_FIFO", "SCHED_OTHER"))


_CAMERA_ARM = """<robot name="cam_arm">
  <link name="base"/><link name="l1"/><link name="flange"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="flange"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <sensor name="camera" type="camera"><parent link="flange"/><origin xyz="0 0 0.05"/>
    <camera><image width="64" height="48" format="R8G8B8" hfov="1.0" near="0.01" far="10"/>
    </camera>
  </sensor>
</robot>"""


def test_a_urdf_sensor_stands_in_a_position_equation(ctl):
    robot = am.Robot.from_urdf_string(_CAMERA_ARM)
    arm = ctl.attach(robot, name="cam", q0=np.array([0.2, 0.3]))
    cam = arm.frame("camera")
    assert np.allclose(cam.value, transl(0, 0, 0.05))
    with pytest.raises(am.FrameError, match="camera"):
        arm.frame("lens")
    with pytest.raises(am.InputError, match="moves relative to T6"):
        arm.frame("l1")
    # the camera's goal: where it would be at q = (0.5, 0.6); the equation solves the flange
    goal = am.Transform.const("G", robot.sensor_pose("camera", np.array([0.5, 0.6])))
    arm.move(am.Position("look", lhs=[arm.T6, cam], rhs=[goal]), mode="joint")
    arm.wait()
    assert np.abs(robot.sensor_pose("camera", arm.q) - goal.value).max() < 1e-6
    assert np.abs(arm.q - [0.5, 0.6]).max() < 1e-5
