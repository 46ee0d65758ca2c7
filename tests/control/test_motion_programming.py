"""Motion programming (issue 21): blends, servo and jog, the speed slider, record and replay.

Simulated clock throughout: every figure is the same bit for bit on every run. Each log is
held to the limits with the whole-log check of the safety properties.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import armature as am
from armature.control import ArmState, EStopError, Position, Transform
from armature.spatial import transl
from tests.control.test_safety_properties import check_commands

UR5_HOME = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
RESPONSE = 10.0


@pytest.fixture
def ctl():
    with am.Controller(rate=500, clock="sim", response_timeout=RESPONSE) as c:
        yield c


def ur5(ctl, **kw):
    return ctl.attach(am.models.ur5(), name="ur5", q0=UR5_HOME, **kw)


def rows_from(arm, t0):
    log = arm.log()
    i = max(int(np.searchsorted(log.t, t0)) - 1, 0)
    return log, i


def check_all(arm, t0=0.0):
    log, i = rows_from(arm, t0)
    lim = arm.limits
    check_commands(log.q[i:], log.qd[i:], log.qdd[i:], lim, lim.lower, lim.upper, arm.name)
    return log, i


def three_moves(ctl, blend):
    arm = ctl.arms[0]
    t0 = ctl.time
    arm.movej(UR5_HOME + 0.3, blend=blend)
    arm.movej(UR5_HOME + 0.6, blend=blend)
    arm.movej(UR5_HOME + 0.9)
    arm.wait()
    return ctl.time - t0, t0


# ---------------------------------------------------------------------------- blends
def test_a_blended_sequence_is_faster_continuous_and_within_the_limits(ctl):
    arm = ur5(ctl)
    t_stop, _ = three_moves(ctl, 0.0)
    arm.movej(UR5_HOME)
    arm.wait()
    t_blend, t0 = three_moves(ctl, 0.05)
    assert t_blend < t_stop - 0.3, (t_blend, t_stop)
    log, i = check_all(arm, t0)  # |Δq̇| ≤ a·dt and |Δq̈| ≤ j·dt: continuous in v and a
    q, qd = log.q[i:], log.qd[i:]
    for via in (UR5_HOME + 0.3, UR5_HOME + 0.6):
        assert np.abs(q - via).max(axis=1).min() <= 0.05  # passed within the blend zone
    # it never stopped on the way
    moving = np.abs(qd[1:]).max(axis=1) > 0  # the rows of this program
    first, last = np.argmax(moving), len(moving) - 1 - np.argmax(moving[::-1])
    assert moving[first : last + 1].all()
    np.testing.assert_array_equal(arm.q_commanded, UR5_HOME + 0.9)  # exactly the last goal


def test_blends_are_bit_for_bit():
    logs = []
    for _ in range(2):
        with am.Controller(rate=500, clock="sim", response_timeout=RESPONSE) as c:
            arm = ur5(c)
            three_moves(c, 0.05)
            logs.append(arm.log())
    for k in ("q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(logs[0], k), getattr(logs[1], k))


def test_stop_still_comes_to_rest_and_arm_blend_is_rccl_style(ctl):
    arm = ur5(ctl)
    arm.blend = 0.05  # RCCL: every motion transitions, unless a stop says otherwise
    t0 = ctl.time
    arm.movej(UR5_HOME + 0.3)
    arm.stop(0.1)
    arm.movej(UR5_HOME + 0.6)
    arm.movej(UR5_HOME + 0.9)
    arm.wait()
    log, i = check_all(arm, t0)
    q, qd = log.q[i:], log.qd[i:]
    at_via = np.flatnonzero((q == UR5_HOME + 0.3).all(axis=1))
    assert at_via.size >= 0.1 * 500 - 1  # held at the first goal for the stop, at rest
    assert np.all(qd[at_via] == 0.0)
    never_at = np.abs(q - (UR5_HOME + 0.6)).max(axis=1).min()
    assert 0 < never_at <= 0.05  # blended through the second
    with pytest.raises(am.InputError):
        arm.blend = -1.0


def test_a_cartesian_blend_passes_within_blend_metres_of_the_via(ctl):
    arm = ur5(ctl, tool=transl(0, 0, 0.1))
    arm.mode = "cartesian"
    T0 = arm.pose
    via = transl(0.05, 0.0, 0.0) @ T0
    goal = transl(0.05, 0.05, 0.0) @ T0
    t0 = ctl.time
    arm.move(Position("via", lhs=[arm.T6], rhs=[Transform.const("v", via)]), blend=0.01)
    arm.move(Position("goal", lhs=[arm.T6], rhs=[Transform.const("g", goal)]))
    arm.wait()
    log, i = check_all(arm, t0)
    r = arm.robot
    E = arm.tool
    p = np.array([(r.fk(q) @ E)[:3, 3] for q in log.q[i:]])
    d = np.linalg.norm(p - via[:3, 3], axis=1)
    assert 0 < d.min() <= 0.01 + 1e-9
    np.testing.assert_allclose(arm.pose, goal, atol=1e-6)
    assert np.abs(log.qd[i:]).max(axis=1)[1:-1].min() > 0  # no stop at the via


def test_a_moving_goal_blends_into_the_next_motion(ctl):
    arm = ur5(ctl)
    T0 = arm.pose

    def belt(t, T0=T0, t0=ctl.time):
        return transl(0.05 * (t - t0), 0.0, 0.0) @ T0

    pos = Position("belt", lhs=[arm.T6], rhs=[Transform.func("belt", belt)])
    t0 = ctl.time
    arm.move(pos, mode="joint", blend=0.002)
    arm.movej(UR5_HOME)
    arm.wait(timeout=5.0)
    check_all(arm, t0)
    np.testing.assert_array_equal(arm.q_commanded, UR5_HOME)


# ---------------------------------------------------------------------------- servo
def test_servo_tracks_a_steady_stream_without_lag_and_the_deadman_stops(ctl):
    arm = ur5(ctl)
    t0 = ctl.time
    for _ in range(100):  # 100 Hz, 0.2 rad/s on every joint
        arm.servo(q=UR5_HOME + 0.2 * (ctl.time - t0))
        ctl.sleep(0.01)
    log, i = check_all(arm, t0)
    err = np.abs(log.q[i:] - (UR5_HOME + 0.2 * (log.t[i:, None] - t0))).max(axis=1)
    assert err[-50:].max() < 1e-12
    assert arm.state == ArmState.MOVING
    arm.wait()  # the stream stopped: the deadman (0.1 s) brings it to rest
    assert arm.state == ArmState.IDLE
    np.testing.assert_array_equal(arm.qd, 0.0)
    check_all(arm, t0)
    log, _ = rows_from(arm, t0)
    assert log.t[-1] - t0 < 1.0 + 0.1 + 0.5  # stopped soon after the stream did


def test_servo_pose_a_queued_motion_takes_over_and_estop_refuses(ctl):
    arm = ur5(ctl, tool=transl(0, 0, 0.1))
    T0 = arm.pose
    t0 = ctl.time
    for k in range(30):
        arm.servo(pose=transl(0.001 * k, 0.0, 0.0) @ T0)
        ctl.sleep(0.01)
    arm.movej(UR5_HOME)  # from the moving state, no stop first
    arm.wait()
    check_all(arm, t0)
    np.testing.assert_array_equal(arm.q_commanded, UR5_HOME)
    with pytest.raises(am.InputError):
        arm.servo()
    arm.estop()
    with pytest.raises(EStopError):
        arm.servo(q=UR5_HOME)
    arm.reset()


# ---------------------------------------------------------------------------- jog
def test_jog_holds_a_velocity_a_twist_and_stops_before_a_limit(ctl):
    arm = ur5(ctl, tool=transl(0, 0, 0.1))
    t0 = ctl.time
    arm.jog(qd=np.array([0.5, 0, 0, 0, 0, 0]))
    ctl.sleep(1.0)
    np.testing.assert_allclose(arm.log().qd[-1], [0.5, 0, 0, 0, 0, 0], atol=1e-12)
    arm.jog(twist=np.array([0.0, 0.0, 0.05, 0.0, 0.0, 0.0]))  # up, in the base frame
    ctl.sleep(0.6)
    p0 = arm.pose[:3, 3]
    ctl.sleep(0.2)
    np.testing.assert_allclose((arm.pose[:3, 3] - p0) / 0.2, [0, 0, 0.05], atol=2e-3)
    arm.jog()  # to rest at the jog's limits
    arm.wait()
    assert arm.state == ArmState.IDLE
    arm.jog(qd=np.array([0, 0, 3.0, 0, 0, 0]))  # the elbow into its upper limit
    ctl.sleep(3.0)
    assert arm.state == ArmState.IDLE  # stopped before the limit by itself, no fault
    up = arm.limits.upper[2]
    assert up - 0.05 < arm.q_commanded[2] < up
    arm.wait()
    check_all(arm, t0)
    arm.jog(qd=np.array([0, 0, -0.5, 0, 0, 0]))
    ctl.sleep(0.3)
    arm.halt()  # a controlled stop at the full limits
    arm.wait()
    check_all(arm, t0)


# ---------------------------------------------------------------------------- speed
def test_the_speed_slider_scales_time_and_keeps_the_path(ctl):
    arm = ur5(ctl)
    goal = UR5_HOME + np.array([0.5, -0.3, 0.4, 0.2, -0.1, 0.3])
    arm.movej(goal)
    arm.wait()
    arm.movej(UR5_HOME)
    arm.wait()
    t0 = ctl.time
    arm.movej(goal)
    arm.wait()
    full = ctl.time - t0
    arm.movej(UR5_HOME)
    arm.wait()
    ctl.speed = 0.5
    assert ctl.speed == 0.5
    t0 = ctl.time
    arm.movej(goal)
    arm.wait()
    half = ctl.time - t0
    assert half == pytest.approx(2 * full, abs=0.01)
    ctl.speed = 1.0
    arm.movej(UR5_HOME)
    arm.wait()
    # changed mid-motion, down then up: smooth (the whole-log steps), on the joint line
    t0 = ctl.time
    arm.movej(goal)
    ctl.sleep(0.2)
    arm.speed_override = 0.3
    ctl.sleep(0.5)
    arm.speed_override = 1.0
    arm.wait()
    slowed = ctl.time - t0
    # slower, though less than 0.3 for 0.5 s would give: mid-motion, the acceleration
    # limits come down only as far as the arm can still stop at its goal (an accelerating
    # arm cannot have them cut to 0.3² at once without running past it)
    assert slowed > full + 0.05
    log, i = check_all(arm, t0)
    e = log.q[i:] - UR5_HOME
    u = (goal - UR5_HOME) / np.linalg.norm(goal - UR5_HOME)
    off = np.abs(e - np.outer(e @ u, u)).max()
    assert off < 1e-9  # the path is unchanged
    np.testing.assert_array_equal(arm.q_commanded, goal)
    with pytest.raises(am.InputError):
        arm.speed_override = 0.0
    with pytest.raises(am.InputError):
        ctl.speed = 1.5


# ---------------------------------------------------------------------------- replay
def test_a_recorded_program_replayed_reproduces_its_log(ctl):
    arm = ur5(ctl)
    t0 = ctl.time
    arm.movej(UR5_HOME + 0.3, blend=0.05)
    arm.movej(UR5_HOME - 0.2)
    arm.wait()
    log, i = rows_from(arm, t0)
    rec = am.control.Log(
        log.t[i:], log.q[i:], log.qd[i:], log.qdd[i:], log.q_measured[i:], log.state[i:],
        log.joint_names,
    )  # fmt: skip
    traj = am.Trajectory.from_log(rec)
    assert traj.joint_names == tuple(arm.robot.joint_names)
    arm.movej(UR5_HOME + 0.1)  # elsewhere: play approaches the start first
    arm.wait()
    t1 = ctl.time
    arm.play(traj)
    arm.wait()
    log2, j = check_all(arm, t1)
    start = np.flatnonzero((log2.q[j:] == rec.q[0]).all(axis=1))[0] + j
    n = len(rec.t)
    for k in ("q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(log2, k)[start : start + n], getattr(rec, k))


def test_play_refuses_a_trajectory_beyond_the_limits_before_moving(ctl):
    arm = ur5(ctl)
    coefs = np.stack([UR5_HOME, np.full(6, 10.0)])[None]  # 10 rad/s: beyond every joint's
    fast = am.Trajectory(np.array([0.0, 0.05]), coefs, tuple(arm.robot.joint_names))
    q0 = arm.q_commanded
    arm.play(fast)
    with pytest.raises(am.LimitError, match="not started"):
        arm.wait()
    np.testing.assert_array_equal(arm.q_commanded, q0)
    with pytest.raises(am.InputError):
        arm.play(am.Trajectory(np.array([0.0, 1.0]), coefs, tuple("abcdef")))  # not its joints


def test_trajectory_from_log_is_exact_at_its_samples():
    t = np.arange(5) * 0.002
    q = np.array([[0.0], [0.001], [0.003], [0.004], [0.0045]])
    qd = np.array([[0.0], [0.7], [0.8], [0.4], [0.0]])
    qdd = np.array([[0.0], [10.0], [-5.0], [-20.0], [0.0]])
    log = am.control.Log(t, q, qd, qdd, q, np.zeros(5, np.int8))
    tr = am.Trajectory.from_log(log)
    qs, vs, as_ = tr.sample(t)
    np.testing.assert_allclose(qs, q, atol=1e-15)
    np.testing.assert_allclose(vs, qd, atol=1e-12)
    np.testing.assert_allclose(as_, qdd, atol=1e-9)
    assert math.isclose(tr.duration, 0.008)


# ---------------------------------------------------------------------------- replay, slowed
def record(ctl, speed=1.0):
    """A blended UR5 program (at full speed: its accelerations at the limits), as a trajectory."""
    arm = ctl.arms[0]
    t0 = ctl.time
    arm.movej(UR5_HOME + 0.3, blend=0.05, speed=speed)
    arm.movej(UR5_HOME - 0.2, speed=speed)
    arm.wait()
    log, i = rows_from(arm, t0)
    rec = am.control.Log(
        log.t[i:], log.q[i:], log.qd[i:], log.qdd[i:], log.q_measured[i:], log.state[i:],
        log.joint_names,
    )  # fmt: skip
    return am.Trajectory.from_log(rec), rec


def off_path(traj, q):
    """The largest distance of the rows of q from the trajectory's path [rad]."""
    t = np.linspace(0.0, traj.duration, int(traj.duration / 2e-5) + 1)
    P = traj.sample(t)[0]
    worst = 0.0
    for row in q:
        k = int(np.argmin(np.abs(P - row).max(axis=1)))
        best = np.inf
        for a, b in ((max(k - 1, 0), k), (k, min(k + 1, len(P) - 1))):
            d = P[b] - P[a]
            u = 0.0 if not d.any() else float(np.clip((row - P[a]) @ d / (d @ d), 0, 1))
            best = min(best, float(np.abs(row - P[a] - u * d).max()))
        worst = max(worst, best)
    return worst


def played(log, i, rec):
    """The log row where the approach reached the recording's first state (its last rest
    there too: the recording starts moving, so the approach leaves its first point and
    comes back to it at the recording's velocity)."""
    return int(np.flatnonzero((log.q[i:] == rec.q[0]).all(axis=1))[-1]) + i


def play_slowed(ctl, traj, factor, change=None):
    """Play ``traj`` from its start with the slider at ``factor`` (then ``change`` = (after, f))."""
    arm = ctl.arms[0]
    arm.movej(traj.sample(np.array([0.0]))[0][0])
    arm.wait()
    ctl.speed = factor
    t0 = ctl.time
    arm.play(traj)
    if change is not None:
        ctl.sleep(change[0])
        ctl.speed = change[1]
    arm.wait()
    ctl.speed = 1.0
    return t0


def test_play_under_the_speed_slider_keeps_the_path_and_scales_time(ctl):
    arm = ur5(ctl)
    traj, rec = record(ctl)
    t0 = play_slowed(ctl, traj, 0.5)
    log, i = check_all(arm, t0)
    # the approach ends in the trajectory's first state at half speed, exactly
    start = played(log, i, rec)
    np.testing.assert_array_equal(log.qd[start], 0.5 * rec.qd[0])
    q, qd = log.q[start:], log.qd[start:]
    # half speed all along: the trajectory's time advances half a period per cycle, so
    # every second cycle is one of its samples, at half its velocity
    n = len(rec.t)
    np.testing.assert_allclose(q[: 2 * n - 1 : 2], rec.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd[: 2 * n - 1 : 2], 0.5 * rec.qd, rtol=0, atol=1e-9)
    assert len(q) == pytest.approx(2 * n, abs=2)
    assert off_path(traj, q) < 1e-9
    # the slider moved while a trajectory without a rest plays: as recorded to its end
    t1 = play_slowed(ctl, traj, 1.0, change=(0.3, 0.4))
    log, i = check_all(arm, t1)
    start = played(log, i, rec)
    np.testing.assert_array_equal(log.q[start : start + len(rec.t)], rec.q)
    np.testing.assert_array_equal(arm.q_commanded, rec.q[-1])


def test_play_takes_a_slider_moved_while_it_plays_at_its_next_rest(ctl):
    arm = ur5(ctl)
    t0 = ctl.time
    arm.movej(UR5_HOME + 0.3)
    arm.stop(0.4)  # a rest in the recording
    arm.movej(UR5_HOME - 0.2)
    arm.wait()
    log, i = rows_from(arm, t0)
    rec = am.control.Log(
        log.t[i:], log.q[i:], log.qd[i:], log.qdd[i:], log.q_measured[i:], log.state[i:],
        log.joint_names,
    )  # fmt: skip
    traj = am.Trajectory.from_log(rec)
    rest = np.flatnonzero((np.abs(rec.qd).max(axis=1) == 0) & (np.abs(rec.qdd).max(axis=1) == 0))
    first = rec.t[rest[0]] - rec.t[0]  # the first move's time
    t1 = play_slowed(ctl, traj, 1.0, change=(0.3, 0.5))  # moved during the first move
    log, i = check_all(arm, t1)
    start = played(log, i, rec)
    q = log.q[start:]
    assert off_path(traj, q) < 1e-9
    n0 = int(round(first / 0.002))
    np.testing.assert_array_equal(q[: n0 + 1], rec.q[: n0 + 1])  # the first move as recorded
    # from the rest on, half speed: the rest of the recording takes twice its time
    assert log.t[-1] - log.t[start] == pytest.approx(first + 2 * (traj.duration - first), abs=0.01)
    np.testing.assert_array_equal(arm.q_commanded, rec.q[-1])
    # slow, then full speed from the rest: the second move is the recording's, bit for bit
    t2 = play_slowed(ctl, traj, 0.3, change=(0.5, 1.0))
    log, i = check_all(arm, t2)
    assert off_path(traj, log.q[played(log, i, rec) :]) < 1e-9
    m = len(rec.t) - int(rest[-1])
    for k in ("q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(log, k)[-m:], getattr(rec, k)[-m:])


def test_play_under_the_slider_is_bit_for_bit():
    logs = []
    for _ in range(2):
        with am.Controller(rate=500, clock="sim", response_timeout=RESPONSE) as c:
            arm = ur5(c)
            traj, _ = record(c, speed=0.8)
            play_slowed(c, traj, 0.7)
            logs.append(arm.log())
    for k in ("t", "q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(logs[0], k), getattr(logs[1], k))


def test_play_speed_slows_the_playback_on_the_same_path(ctl):
    arm = ur5(ctl)
    traj, rec = record(ctl)
    arm.movej(rec.q[0])
    arm.wait()
    t0 = ctl.time
    arm.play(traj, speed=0.25)
    arm.wait()
    log, i = check_all(arm, t0)
    start = played(log, i, rec)
    assert log.t[-1] - log.t[start] == pytest.approx(traj.duration / 0.25, abs=0.01)
    assert off_path(traj, log.q[start:]) < 1e-9


# ---------------------------------------------------------------------------- tool, payload
def test_set_tool_takes_effect_for_the_segments_queued_after_it(ctl):
    arm = ur5(ctl)
    E1 = transl(0, 0, 0.2)
    arm.movej(UR5_HOME + 0.2)
    T_goal = arm.robot.fk(UR5_HOME)  # the flange at home, as the goal of a tool frame
    goal = am.Position("goal", lhs=[arm.T6], rhs=[Transform.const("G", T_goal)])
    arm.move(goal, mode="joint")  # queued before set_tool: the old tool (identity)
    arm.set_tool(E1)
    np.testing.assert_array_equal(arm.tool, E1)
    arm.move(goal, mode="joint")  # queued after: T6 · E1 = G, the flange 0.2 m back
    arm.wait()
    np.testing.assert_allclose(arm.pose, T_goal, atol=1e-9)  # measured tool at the goal
    flange = arm.robot.fk(arm.q)
    np.testing.assert_allclose(flange @ E1, T_goal, atol=1e-9)
    log = arm.log()
    # the first move ended with the flange at the goal (the old tool): it was at home
    assert np.abs(log.q - UR5_HOME).max(axis=1).min() < 1e-9
    for bad in (np.eye(3), np.full((4, 4), np.nan), np.diag([2.0, 1, 1, 1]), "x"):
        with pytest.raises(am.InputError, match="tool"):
            arm.set_tool(bad)
    np.testing.assert_array_equal(arm.tool, E1)  # a refused tool changes nothing


def test_set_tool_mid_motion_leaves_the_running_segment_alone(ctl):
    arm = ur5(ctl)
    T_goal = arm.robot.fk(UR5_HOME + 0.3)
    goal = am.Position("goal", lhs=[arm.T6], rhs=[Transform.const("G", T_goal)])
    arm.mode = "cartesian"
    arm.move(goal)
    ctl.sleep(0.2)
    arm.set_tool(transl(0.05, 0, 0.1))
    arm.wait()
    check_all(arm)
    np.testing.assert_allclose(arm.robot.fk(arm.q_commanded), T_goal, atol=1e-9)


def test_set_payload_is_checked_recorded_and_refused_by_a_driver_without_one(ctl):
    arm = ur5(ctl)
    assert arm.payload.mass == 0.0 and arm.payload.inertia is None
    I_box = np.diag([0.01, 0.012, 0.015])
    arm.movej(UR5_HOME + 0.3)
    ctl.sleep(0.1)
    arm.set_payload(2.0, [0.0, 0.0, 0.05], I_box)  # mid-motion: at once
    assert arm.payload.mass == 2.0
    np.testing.assert_array_equal(arm.payload.com, [0.0, 0.0, 0.05])
    np.testing.assert_array_equal(arm.payload.inertia, I_box)
    arm.wait()
    np.testing.assert_array_equal(arm.q_commanded, UR5_HOME + 0.3)  # the motion went on
    bad = [
        ((-1.0, [0, 0, 0]), "mass"),
        ((np.inf, [0, 0, 0]), "mass"),
        (("heavy", [0, 0, 0]), "mass"),
        ((1.0, [0, 0]), "com"),
        ((1.0, [0, np.nan, 0]), "com"),
        ((1.0, [0, 0, 0], np.eye(2)), "inertia"),
        ((1.0, [0, 0, 0], [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "symmetric"),
        ((1.0, [0, 0, 0], np.diag([1.0, -0.1, 1.0])), "semi-definite"),
        ((1.0, [0, 0, 0], np.diag([0.1, 0.1, 1.0])), "triangle"),
    ]
    for args, what in bad:
        with pytest.raises(am.InputError, match=what):
            arm.set_payload(*args)
    assert arm.payload.mass == 2.0  # refused: unchanged
    # a driver that does not take a payload says so, naming itself; nothing changes
    other = ctl.attach(am.models.ur5(), name="other", q0=UR5_HOME, driver=NoPayloadDriver())
    with pytest.raises(am.InputError, match="NoPayloadDriver.*does not take a payload"):
        other.set_payload(1.0, [0, 0, 0])
    assert other.payload.mass == 0.0
    with pytest.raises(am.InputError, match="no attribute .paylod."):
        arm.paylod = 3.0  # configured objects refuse unknown attributes


class ThreadedSim(am.drivers.SimDriver):
    """The kinematic simulator called in a worker thread, as hardware drivers are."""

    inline = False


def test_set_payload_reaches_a_driver_in_its_worker_thread_and_servo_pose_uses_the_tool(ctl):
    arm = ctl.attach(am.models.ur5(), name="threaded", q0=UR5_HOME, driver=ThreadedSim())
    arm.set_payload(3.0, [0.0, 0.0, 0.1])
    assert arm.payload.mass == 3.0
    arm.movej(UR5_HOME + 0.1)
    E = transl(0.0, 0.0, 0.2)
    arm.set_tool(E)  # while it moves: the stream that starts after it takes it
    arm.wait()
    T0 = arm.pose  # with the new tool
    t0 = ctl.time
    for k in range(60):  # a stream of tool poses 0.5 mm apart, then held, under the new tool
        arm.servo(pose=transl(0.0005 * min(k, 19), 0.0, 0.0) @ T0)
        ctl.sleep(0.01)
    arm.wait()
    check_all(arm, t0)
    np.testing.assert_allclose(
        arm.robot.fk(arm.q_commanded) @ E, transl(0.0005 * 19, 0.0, 0.0) @ T0, atol=1e-6
    )


class NoPayloadDriver(am.drivers.Driver):
    """A driver that does not override set_payload (the base class refuses a payload)."""

    name = "nopayload"
    inline = True

    def __init__(self):
        self.sim = am.drivers.SimDriver()

    def open(self, robot, q0, period):
        self.sim.open(robot, q0, period)

    def read(self):
        return self.sim.read()

    def write(self, q, qd, qdd):
        self.sim.write(q, qd, qdd)

    def advance(self, dt):
        self.sim.advance(dt)

    def hold(self):
        self.sim.hold()

    def close(self):
        self.sim.close()


def test_the_kinematic_simulator_records_the_payload():
    from armature.drivers import SimDriver

    d = SimDriver()
    robot = am.models.ur5()
    d.open(robot, UR5_HOME, 0.002)
    for _ in range(5):
        d.write(UR5_HOME, np.zeros(6), np.zeros(6))
        d.advance(0.002)
    d.set_payload(1.5, np.array([0.0, 0.01, 0.04]), None)
    m, com, inertia = d.payload
    assert m == 1.5 and inertia is None
    np.testing.assert_array_equal(com, [0.0, 0.01, 0.04])
    assert d.payloads[-1][0] == pytest.approx(0.01)
    with pytest.raises(am.InputError, match="mass"):
        d.set_payload(-1.0, np.zeros(3), None)
