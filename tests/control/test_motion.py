"""Motions on the kinematic simulator: errors before motion, halts, guards, preemption."""

from __future__ import annotations

import time

import numpy as np
import pytest

import armature as am
from armature.control import ControlError, EStopError, TransformError
from armature.spatial import transl
from tests.control.conftest import check_stream, puma

DT = 0.002


def test_bad_input_is_refused_before_anything_moves(ctl):
    arm = puma(ctl)
    q0 = arm.q
    with pytest.raises(am.InputError, match=r"expected shape \(6,\)"):
        arm.movej(np.zeros(5))
    with pytest.raises(am.InputError, match=r"target\[2\]"):
        arm.movej([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(am.InputError, match="inf"):
        arm.movej([0, 0, 0, np.inf, 0, 0])
    with pytest.raises(am.InputError, match="unknown named position 'rcclpark'.*'park'"):
        arm.movej("rcclpark")
    with pytest.raises(am.InputError, match="speed"):
        arm.movej("park", speed=1.5)
    with pytest.raises(am.InputError, match="mode"):
        arm.mode = "polar"
    with pytest.raises(am.InputError, match="seconds"):
        arm.stop(-1.0)
    with pytest.raises(am.InputError, match="Position"):
        arm.move(arm.q)
    other = ctl.attach(am.models.ur5(), name="ur5")
    pos_other = am.Position("p", lhs=[other.T6], rhs=[am.Transform.const("P", np.eye(4))])
    with pytest.raises(am.InputError, match="not an equation of puma.T6"):
        arm.move(pos_other)
    with pytest.raises(am.InputError, match="already attached"):
        ctl.attach(am.models.ur5(), name="ur5")
    arm.wait()
    assert np.array_equal(arm.q, q0)


def test_target_outside_the_joint_limits_names_the_joint(ctl):
    arm = ctl.attach(am.models.panda(), name="panda")
    q = am.models.panda().named_positions["ready"].copy()
    q[3] = 0.5
    with pytest.raises(am.JointLimitError, match="panda_joint4"):
        arm.movej(q)


def test_unreachable_goal_is_rejected_before_motion(ctl):
    arm = puma(ctl)
    far = am.Transform.const("far", transl(3.0, 0.0, 0.0))
    pos = am.Position("far", lhs=[arm.T6], rhs=[far])
    q0 = arm.q
    for mode in ("joint", "cartesian"):
        arm.move(pos, mode=mode)
        arm.movej("park")  # queued after the failure: dropped with it
        with pytest.raises(am.UnreachableError, match="out of reach|leaves the workspace"):
            arm.wait()
        assert np.array_equal(arm.q, q0)
        assert np.all(arm.log().qd == 0.0)
    arm.movej("park")  # the arm works again afterwards
    arm.wait()


def test_transform_function_errors_stop_the_segment(ctl):
    arm = puma(ctl)
    T0 = arm.pose

    def flaky(t):
        if t > 0.3:
            raise RuntimeError("sensor lost")
        return T0 @ transl(0.0, 0.0, -0.1 * t)

    arm.move(am.Position("f", lhs=[arm.T6], rhs=[am.Transform.func("belt", flaky)]))
    with pytest.raises(TransformError, match="belt.*sensor lost"):
        arm.wait()
    arm.move(am.Position("g", lhs=[arm.T6], rhs=[am.Transform.func("bad", lambda t: np.eye(3))]))
    with pytest.raises(TransformError, match=r"'bad'.*\(4, 4\)"):
        arm.wait()
    log = arm.log()
    check_stream(log, arm.limits, arm.robot)
    assert np.abs(log.qd[-1]).max() == 0.0  # stopped


def test_halt_reacts_in_one_cycle_stays_on_the_path_and_within_limits(ctl):
    arm = puma(ctl)
    q0 = arm.q
    q1 = q0 + np.array([0.8, -0.4, 0.5, 0.6, -0.5, 0.9])
    arm.movej(q1)
    ctl.sleep(0.5)
    n_halt = len(arm.log().t)
    arm.halt()
    arm.wait()
    log = arm.log()
    check_stream(log, arm.limits, arm.robot)
    # the stop starts in the halt's cycle: the acceleration along the path falls from then
    acc = _acc_along(log)
    assert acc[n_halt] < acc[n_halt - 1]
    speed = np.linalg.norm(log.qd, axis=1)
    assert speed[-1] == 0.0
    # the path is the straight joint line q0 -> q1 (phase synchronised): stays on it
    d = (q1 - q0) / np.linalg.norm(q1 - q0)
    off = (log.q - q0) - np.outer((log.q - q0) @ d, d)
    assert np.abs(off).max() < 1e-6
    assert not np.allclose(arm.q, q1) and np.all(arm.qd == 0)
    arm.wait()  # a halt is not an error


def _acc_along(log):
    """The commanded acceleration along the commanded velocity, per cycle."""
    sp = np.linalg.norm(log.qd, axis=1)
    return np.einsum("ij,ij->i", log.qdd, log.qd) / np.where(sp > 0, sp, 1.0)


def test_stop_holds_and_queue_runs_in_order(ctl):
    arm = puma(ctl)
    q0 = arm.q
    a, b = q0 + 0.2, q0 - 0.1
    arm.movej(a)
    arm.stop(0.5)
    arm.movej(b)
    arm.wait()
    log = arm.log()
    at_a = np.flatnonzero(np.abs(log.q - a).max(axis=1) < 1e-12)
    assert at_a.size >= int(0.5 / DT)  # held for the stop's duration
    assert np.abs(arm.q - b).max() < 1e-12


def test_conveyor_is_tracked_with_bounded_error(ctl):
    arm = puma(ctl)
    T0 = arm.pose
    v = 0.05  # m/s, along -x (toward the robot: it stays in reach)

    def belt(t):
        return transl(-v * t, 0.0, -0.03) @ T0

    conveyor = am.Transform.func("conveyor", belt)
    pos = am.Position("on_belt", lhs=[arm.T6], rhs=[conveyor])
    for mode in ("joint", "cartesian"):
        arm.move(pos, mode=mode)
        arm.stop(1.0)
        arm.wait()
        # after the approach the tool rides on the moving goal
        t = ctl.time
        err = np.linalg.norm(arm.pose[:3, 3] - belt(t)[:3, 3])
        assert err < v * DT  # within one cycle's travel
        arm.movej(arm.q)
        arm.wait()
    check_stream(arm.log(), arm.limits, arm.robot, acc_tol=1e-3)


def test_variable_transform_set_reaches_the_loop(ctl):
    arm = puma(ctl)
    T0 = arm.pose
    V = am.Transform.var("V", T0 @ transl(0.0, 0.05, 0.0))
    pos = am.Position("v", lhs=[arm.T6], rhs=[V])
    arm.move(pos, mode="cartesian")
    arm.wait()
    assert np.linalg.norm(arm.pose[:3, 3] - V.value[:3, 3]) < 1e-6
    V.set(T0 @ transl(0.05, 0.0, 0.0))
    arm.move(pos, mode="cartesian")
    arm.wait()
    assert np.linalg.norm(arm.pose[:3, 3] - V.value[:3, 3]) < 1e-6


def test_cartesian_move_is_a_straight_line(ctl):
    arm = puma(ctl)
    T0 = arm.pose
    G = transl(-0.08, 0.05, -0.04) @ T0
    arm.move(am.Position("g", lhs=[arm.T6], rhs=[am.Transform.const("G", G)]), mode="cartesian")
    arm.wait()
    P = arm.robot.fk(arm.log().q)[:, :3, 3]
    a, b = T0[:3, 3], G[:3, 3]
    d = (b - a) / np.linalg.norm(b - a)
    off = (P - a) - np.outer((P - a) @ d, d)
    assert np.abs(off).max() < 1e-6  # IK tolerance
    assert np.linalg.norm(P[-1] - b) < 1e-6


def test_guarded_motion_stops_when_the_condition_holds(ctl):
    arm = puma(ctl)
    T0 = arm.pose
    z_stop = T0[2, 3] - 0.03  # a table 3 cm below the start; the goal is 10 cm below
    G = am.Transform.const("down", transl(0, 0, -0.1) @ T0)
    guard = am.control.until_predicate(lambda m: m.pose[2, 3] < z_stop, "below the table")
    arm.move(am.Position("g", lhs=[arm.T6], rhs=[G]), mode="cartesian", until=guard, speed=0.5)
    arm.movej("park")  # the queue goes on after the guard
    arm.wait()
    log = arm.log()
    z = arm.robot.fk(log.q)[:, 2, 3]
    assert z.min() < z_stop and z.min() > T0[2, 3] - 0.1 + 0.01  # stopped well before the goal
    check_stream(log, arm.limits, arm.robot, acc_tol=1e-3)
    assert np.abs(arm.q - arm.positions["park"]).max() < 1e-9


def test_force_guard_reads_the_driver_wrench(ctl):
    q_park = np.array(arm_park())
    # a spring that joint 2 meets 0.1 rad past park: 100 N per rad of penetration
    wall = q_park[1] + 0.1

    def spring(q):
        return np.array([0.0, 0.0, 100.0 * max(0.0, q[1] - wall), 0.0, 0.0, 0.0])

    arm = puma(ctl, driver=am.drivers.SimDriver(wrench=spring))
    q_goal = q_park + np.array([0, 0.8, 0, 0, 0, 0])
    G = am.Transform.const("G", arm.robot.fk(q_goal))
    arm.move(
        am.Position("g", lhs=[arm.T6], rhs=[G]), mode="joint", until=am.control.until_force(2.0)
    )
    arm.wait()
    # stopped past the 2 N contact (0.02 rad into the spring) and far short of the goal;
    # a controlled stop from <= 1 rad/s at 4 rad/s², 40 rad/s³ needs < 0.35 rad
    assert wall + 0.02 < arm.q[1] < wall + 0.02 + 0.35 < q_goal[1]
    check_stream(arm.log(), arm.limits, arm.robot)


def arm_park():
    from armature.cli._demo import PARK

    return PARK["puma560"]


def test_preemption_has_no_velocity_jump(ctl):
    arm = puma(ctl)
    q0 = arm.q
    arm.movej(q0 + 0.6)
    ctl.sleep(0.4)
    arm.movej(q0 - 0.3, replace=True)
    arm.wait()
    log = arm.log()
    dv = np.abs(np.diff(log.qd, axis=0))
    assert np.all(dv <= arm.limits.acceleration * DT * (1 + 1e-6) + 1e-12)
    assert np.abs(arm.q - (q0 - 0.3)).max() < 1e-12
    assert np.abs(log.q - q0).max() < 0.6  # q0 + 0.6 was never reached


def test_reduced_speed_keeps_the_tool_under_250_mm_s(ctl):
    arm = puma(ctl, tool=transl(0, 0, 0.15))
    arm.set_limits(tool_speed=0.25)
    q0 = arm.q
    arm.movej(q0 + np.array([1.0, -0.3, 0.4, 0.8, 0.6, 1.0]))
    G = am.Transform.const("G", arm.robot.fk(q0) @ transl(0.1, 0.1, -0.05))
    arm.move(am.Position("g", lhs=[arm.T6], rhs=[G]), mode="cartesian")
    arm.wait()
    log = arm.log()
    P = (arm.robot.fk(log.q) @ transl(0, 0, 0.15))[:, :3, 3]
    speed = np.linalg.norm(np.diff(P, axis=0), axis=1) / DT
    assert speed.max() < 0.25
    assert speed.max() > 0.1  # it did move, not crawl


def test_estop_holds_until_reset_and_reset_does_not_move(ctl):
    arm = puma(ctl)
    q0 = arm.q
    arm.movej(q0 + 0.5)
    ctl.sleep(0.3)
    ctl.estop()
    with pytest.raises(EStopError):
        arm.movej("park")
    with pytest.raises(EStopError):
        arm.wait()
    ctl.sleep(1.0)
    q_stopped = arm.q
    ctl.sleep(0.5)
    assert np.array_equal(arm.q, q_stopped)
    check_stream(arm.log(), arm.limits, arm.robot)
    ctl.reset()
    ctl.sleep(0.5)
    assert np.array_equal(arm.q, q_stopped)  # a reset alone does not move
    arm.movej("park")
    arm.wait()
    assert np.abs(arm.q - arm.positions["park"]).max() < 1e-12


def test_fault_stops_its_stop_group_only(ctl):
    a = puma(ctl, "a", stop_group="cell")
    b = puma(ctl, "b", stop_group="cell", base=transl(1.5, 0, 0))
    c = puma(ctl, "c", base=transl(-1.5, 0, 0))
    for arm in (a, b, c):
        arm.movej(arm.q + 0.4)
    ctl.sleep(0.2)
    n = len(a.log().t)
    far = am.Transform.const("far", transl(5, 0, 0))
    a.move(am.Position("far", lhs=[a.T6], rhs=[far]), replace=True)
    with pytest.raises(am.UnreachableError):
        a.wait()
    with pytest.raises(ControlError, match="stop group 'cell'"):
        b.wait()
    c.wait()
    assert np.abs(c.q - (c.positions["park"] + 0.4)).max() < 1e-12
    for arm in (a, b):
        acc = _acc_along(arm.log())
        # the stop starts within one cycle of the fault: the acceleration along the motion
        # falls from then on (jerk-limited: it cannot drop at once)
        assert acc[n + 1] < acc[n] and np.all(np.diff(acc[n : n + 20]) < 0)
        assert not np.allclose(arm.q, arm.positions["park"] + 0.4)


def test_distance_guard_and_a_torque_guard_without_torque_sensing(ctl):
    arm = puma(ctl)
    T0 = arm.pose
    G = transl(0.0, 0.0, -0.1) @ T0
    marker = am.Transform.const("marker", transl(0.0, 0.0, -0.05) @ T0)  # half way down
    guard = am.control.until_distance(marker, 0.01)
    arm.move(am.Position("g", lhs=[arm.T6], rhs=[am.Transform.const("G", G)]), mode="cartesian",
             until=guard)  # fmt: skip
    arm.wait()
    z = arm.pose[2, 3]
    # stopped once within 1 cm of the marker, short of the goal
    assert T0[2, 3] - 0.05 + 0.01 >= arm.robot.fk(arm.log().q)[:, 2, 3].min() > G[2, 3]
    assert z > G[2, 3] + 1e-3
    # the kinematic simulator measures no torque: a torque guard never fires
    arm.move(am.Position("g2", lhs=[arm.T6], rhs=[am.Transform.const("G", G)]), mode="cartesian",
             until=am.control.until_torque(1, 1e-9))  # fmt: skip
    arm.wait()
    assert np.linalg.norm(arm.pose[:3, 3] - G[:3, 3]) < 1e-6
    with pytest.raises(am.InputError, match="threshold"):
        am.control.until_force(-1.0)
    with pytest.raises(am.InputError, match="joint"):
        am.control.until_torque(-1, 1.0)


def test_on_error_callback_hears_a_failed_segment_at_once(ctl):
    arm = puma(ctl)
    heard = []
    arm.on_error = heard.append
    far = am.Transform.const("far", transl(3.0, 0.0, 0.0))
    arm.move(am.Position("far", lhs=[arm.T6], rhs=[far]))
    with pytest.raises(am.UnreachableError):
        arm.wait()
    for _ in range(500):  # the callback runs in the reply thread: give it its turn
        if heard:
            break
        time.sleep(0.01)
    assert len(heard) == 1 and isinstance(heard[0], am.UnreachableError)


_SOFT = """<robot name="soft"><link name="b"/><link name="l1"/><link name="l2"/>
<joint name="j1" type="revolute"><parent link="b"/><child link="l1"/><axis xyz="0 0 1"/>
  <limit lower="-2" upper="2" effort="1" velocity="1"/>
  <safety_controller soft_lower_limit="-1" soft_upper_limit="1" k_position="10" k_velocity="1"/>
</joint>
<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>
  <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>"""


def test_movej_holds_the_limits_plan_joint_holds_soft_limits_included(ctl):
    robot = am.Robot.from_urdf_string(_SOFT)
    plan_lim, _ = am.trajectory._limits.resolve_limits(robot)
    arm = ctl.attach(robot, name="soft", q0=np.zeros(2))
    # one set of limits: the controller's are the trajectory layer's
    assert np.array_equal(arm.limits.lower, plan_lim.lower)
    assert np.array_equal(arm.limits.upper, plan_lim.upper)
    assert arm.limits.upper[0] == 1.0  # the soft limit, inside the hard 2.0
    with pytest.raises(am.JointLimitError, match="j1"):
        arm.movej([1.5, 0.0])  # inside the hard limit, beyond the soft one
    arm.movej([0.99, 1.5])
    arm.wait()
    log = arm.log()
    assert np.all(log.q[:, 0] <= 1.0 + 1e-12) and np.abs(arm.q - [0.99, 1.5]).max() < 1e-12


def test_moves_of_exactly_ruckigs_boundary_distance_succeed(ctl):
    # 2·a³/j² for the default limits: ruckig 0.19.4 fails on its own at this distance
    arm = puma(ctl)
    lim = arm.limits
    lin_a, lin_j = lim.linear[1], lim.linear[2]
    ang_a, ang_j = lim.angular[1], lim.angular[2]
    d_lin = 2 * lin_a**3 / lin_j**2
    d_ang = 2 * ang_a**3 / ang_j**2
    d_joint = 2 * lim.acceleration[0] ** 3 / lim.jerk[0] ** 2
    T0 = arm.pose
    for G in (transl(d_lin, 0, 0) @ T0, T0 @ am.spatial.trotz(d_ang)):
        arm.move(am.Position("b", lhs=[arm.T6], rhs=[am.Transform.const("G", G)]), mode="cartesian")
        arm.wait()
        assert np.abs(arm.pose - G).max() < 1e-9
        arm.movej("park")
        arm.wait()
    q1 = arm.q.copy()
    q1[0] += d_joint
    arm.movej(q1)
    arm.wait()
    assert np.abs(arm.q - q1).max() < 1e-9


@pytest.mark.parametrize("mode", ["joint", "cartesian"])
def test_a_move_to_the_pose_the_arm_holds_is_no_motion(ctl, mode):
    """IK for the held pose answers q plus rounding (~1e-16 rad): that is no motion.

    Along the joint line the limit ratio V / |Δq| was ~1e16 there and ruckig refused it
    (a LimitError for a move that goes nowhere).
    """
    arm = puma(ctl)
    T = arm.robot.fk(np.array([0.1, -0.7, -0.8, 0.1, 0.7, 0.1]))
    pos = am.Position("held", lhs=[arm.T6], rhs=[am.Transform.const("G", T)])
    arm.move(pos, mode="cartesian")
    arm.wait()
    q_held = arm.q.copy()
    arm.move(pos, mode=mode)
    arm.wait()
    assert np.abs(arm.q - q_held).max() < 1e-9
    arm.movej(q_held + 1e-15)  # a joint move of rounding size, likewise
    arm.wait()
    assert np.abs(arm.q - q_held).max() < 1e-9
    check_stream(arm.log(), arm.limits, arm.robot)


def test_a_cartesian_pre_check_sees_the_tool_its_segment_runs_under():
    """Real clock: the pre-check runs in the planner thread before the segment begins.

    It must check the path under the tool the segment was queued under (and the limits
    set last): here the new tool, set while a joint move runs, puts the goal 3 m out of
    reach, so the Cartesian move is refused at rest before it moves. Checked under the
    old tool, the path passed and the arm moved until IK failed mid-path.
    """
    with am.Controller(rate=500, clock="real", response_timeout=10.0) as ctl:
        arm = ctl.attach(am.models.ur5(), name="ur5")
        q_mid = arm.q + 0.05
        T_goal = arm.robot.fk(arm.q + 0.1)
        goal = am.Position("goal", lhs=[arm.T6], rhs=[am.Transform.const("G", T_goal)])
        arm.movej(q_mid)  # running while the tool changes: the tool waits for later motions
        arm.set_tool(transl(0.0, 0.0, 3.0))
        arm.move(goal, mode="cartesian")
        with pytest.raises(am.ArmatureError):
            arm.wait()
        log = arm.log()
        assert np.abs(arm.q - q_mid).max() < 1e-9
        # nothing moved past the joint move's goal
        done = int(np.flatnonzero(np.abs(log.q - q_mid).max(axis=1) < 1e-9)[0])
        assert np.abs(log.q[done:] - q_mid).max() < 1e-9
