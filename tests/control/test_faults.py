"""Driver faults: each faults its own arm under control, latches until reset, and says why."""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature.control import ArmState, ControlError, DriverError
from armature.drivers import SimDriver
from armature.spatial import transl
from tests.control.conftest import check_stream, puma


class FaultyDriver(SimDriver):
    """A simulator that misbehaves once, from driver time ``at`` on.

    ``kind``: ``"raise"`` (write raises), ``"nan"`` (a non-finite reading), ``"jump"``
    (the reading jumps 1 rad), ``"lag"`` (the robot falls behind its command). The
    fault fires once per open (its state lives in the loop's process).
    """

    def __init__(self, kind: str, at: float = 0.1) -> None:
        super().__init__()
        self.kind, self.at = kind, at
        self.fired = False

    def _due(self) -> bool:
        if not self.fired and self._state.time >= self.at:
            self.fired = True
            return True
        return False

    def write(self, q, qd, qdd):
        if self.kind == "raise" and self._due():
            raise RuntimeError("fieldbus frame lost")
        super().write(q, qd, qdd)

    def read(self):
        st = super().read()
        if self.kind == "nan" and self._due():
            st.q[2] = np.nan
        elif self.kind == "jump" and self._due():
            st.q[1] += 1.0
        elif self.kind == "lag" and self._state.time >= self.at:
            # the measured state stops following: a brake engaged, a collision
            if not self.fired:
                self.fired, self._stuck = True, st.q.copy()
            st.q[:] = self._stuck
        return st


@pytest.mark.parametrize(
    ("kind", "match"),
    [
        ("raise", r"write\(\) raised RuntimeError: fieldbus frame lost"),
        ("nan", "measured joint 'joint3' as q = nan"),
        ("jump", "measured joint 'joint2' jumping"),
        ("lag", "following error of joint"),
    ],
)
def test_a_driver_fault_stops_its_arm_under_control_and_latches(kind, match):
    with am.Controller(rate=500, clock="sim", response_timeout=5.0) as ctl:
        bad = puma(ctl, "bad", driver=FaultyDriver(kind))
        good = puma(ctl, "good", base=transl(2.0, 0, 0))
        q_goal = bad.q + 0.6
        bad.movej(q_goal)
        good.movej(good.q + 0.6)
        with pytest.raises(DriverError, match=match) as e:
            bad.wait()
        if kind == "raise":  # the driver's own exception, across the process boundary
            assert isinstance(e.value.__cause__, RuntimeError)
            assert "fieldbus" in str(e.value.__cause__)
        assert bad.state == ArmState.FAULTED
        log = bad.log()
        check_stream(log, bad.limits, bad.robot)
        # braked to rest at the arm's limits, short of the goal, and held there
        assert np.all(log.qd[-1] == 0) and np.abs(log.q[-1] - q_goal).max() > 0.1
        # latched: motions are refused until reset, also after the error was reported
        with pytest.raises(DriverError):
            bad.movej(bad.q)
        with pytest.raises(DriverError):
            bad.wait()
        # the other arm was never disturbed
        good.wait()
        assert np.abs(good.q - (good.positions["park"] + 0.6)).max() < 1e-12
        bad.reset()
        assert bad.state == ArmState.IDLE
        if kind != "lag":  # a lagging robot stays stuck: it would fault again
            back = bad.q - 0.2
            bad.movej(back)
            bad.wait()
            assert np.abs(bad.q - back).max() < 1e-12


def test_a_fault_stops_the_arms_of_its_stop_group():
    with am.Controller(rate=500, clock="sim", response_timeout=5.0) as ctl:
        a = puma(ctl, "a", driver=FaultyDriver("raise", at=0.2), stop_group="cell")
        b = puma(ctl, "b", base=transl(2.0, 0, 0), stop_group="cell")
        c = puma(ctl, "c", base=transl(4.0, 0, 0))
        goals = {arm.name: arm.q + 0.8 for arm in (a, b, c)}
        for arm in (a, b, c):
            arm.movej(goals[arm.name])
        with pytest.raises(DriverError):
            a.wait()
        with pytest.raises(ControlError, match="stop group 'cell'"):
            b.wait()
        c.wait()
        assert np.abs(c.q - goals["c"]).max() < 1e-12
        for arm in (a, b):
            log = arm.log()
            check_stream(log, arm.limits, arm.robot)
            assert np.all(log.qd[-1] == 0) and np.abs(arm.q - goals[arm.name]).max() > 0.1
        # b was stopped, not faulted: it moves again without a reset
        b.movej(b.positions["park"])
        b.wait()


def test_a_runaway_goal_stops_under_control():
    # issue 17's runaway: a goal moving away through the UR5's shoulder singularity
    with am.Controller(rate=500, clock="sim", response_timeout=5.0) as ctl:
        arm = ctl.attach(
            am.models.ur5(), q0=[0, -1.57, 1.57, -1.57, -1.57, 0], tool=transl(0, 0, 0.1)
        )
        G = arm.pose @ transl(0, 0, 0.05)
        away = am.Transform.func("away", lambda t: transl(t, 0, 0) @ G)
        arm.move(am.Position("run", lhs=[arm.T6], rhs=[away]), mode="cartesian")
        with pytest.raises(am.ArmatureError):
            arm.wait(timeout=10.0)
        log = arm.log()
        check_stream(log, arm.limits, arm.robot)
        assert np.all(log.qd[-1] == 0)
        # the next command works: nothing queued behind a runaway
        arm.movej(np.array([0, -1.57, 1.57, -1.57, -1.57, 0]))
        arm.wait(timeout=30.0)
        # halt and estop answer at once
        arm.movej(arm.q + 0.5)
        ctl.sleep(0.2)
        arm.estop()
        assert arm.state in (ArmState.ESTOPPED,)
        with pytest.raises(am.control.EStopError):
            arm.wait()
        arm.reset()
        log = arm.log()
        check_stream(log, arm.limits, arm.robot)
        assert np.all(log.qd[-1] == 0)


def test_attaching_a_robot_without_joints_is_an_input_error(ctl):
    robot = am.Robot.from_urdf_string(
        '<robot name="rigid"><link name="a"/><link name="b"/>'
        '<joint name="f" type="fixed"><parent link="a"/><child link="b"/></joint></robot>'
    )
    with pytest.raises(am.InputError, match="no joints"):
        ctl.attach(robot)
    puma(ctl).movej("park")  # the loop is unharmed
