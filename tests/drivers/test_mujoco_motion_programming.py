"""Motion programming (issue 21) on MuJoCo: blends, servo and its deadman, jog and halt, the
speed slider, replay, and the payload, with real physics under the simulated clock.

Every commanded log is held to the limits with the safety properties' whole-log check; every
goal is reached within the driver's settle tolerance (``wait()`` itself refuses to return
before, and raises when the arm does not settle); the measured joints stay inside the limits.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import armature as am  # noqa: E402
from armature._errors import URDFWarning  # noqa: E402
from armature.control import ArmState  # noqa: E402
from armature.drivers._mujoco import MujocoDriver  # noqa: E402
from tests.control.test_safety_properties import check_commands  # noqa: E402

PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
TOL = 1e-3  # the MuJoCo driver's default settle tolerance [rad]
RESPONSE = 10.0


@pytest.fixture(autouse=True)
def _no_mesh_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)  # the bundled URDFs' meshes are absent
        yield


@pytest.fixture
def ctl():
    with am.Controller(rate=500, clock="sim", response_timeout=RESPONSE) as c:
        yield c


def panda(ctl, **kw):
    return ctl.attach(
        am.models.get("panda_urdf"), name="panda", driver="mujoco", q0=PANDA_READY, **kw
    )


def check_log(arm, t0):
    """The commanded log from t0 within every limit; the measured joints inside the range."""
    log = arm.log()
    i = max(int(np.searchsorted(log.t, t0)) - 1, 0)
    lim = arm.limits
    check_commands(log.q[i:], log.qd[i:], log.qdd[i:], lim, lim.lower, lim.upper, arm.name)
    qm = log.q_measured[i:]
    assert (qm >= lim.lower - TOL).all() and (qm <= lim.upper + TOL).all()
    return log, i


def at(arm, q):
    """Settled at q: measured within the tolerance, the command exactly there."""
    np.testing.assert_array_equal(arm.q_commanded, q)
    assert np.abs(arm.q - q).max() <= TOL


STEPS = [np.array([0.2, 0.15, -0.2, 0.2, 0.2, -0.15, 0.2]) * k for k in (1, 2, 3)]


def test_a_blended_sequence_flows_through_and_settles_at_its_last_goal(ctl):
    arm = panda(ctl)
    t0 = ctl.time
    for d in STEPS[:-1]:
        arm.movej(PANDA_READY + d, blend=0.05)
    arm.movej(PANDA_READY + STEPS[-1])
    arm.wait()
    at(arm, PANDA_READY + STEPS[-1])
    log, i = check_log(arm, t0)
    qd = log.qd[i:]
    moving = np.abs(qd).max(axis=1) > 0
    first, last = np.argmax(moving), len(moving) - 1 - np.argmax(moving[::-1])
    assert moving[first : last + 1].all()  # never at rest on the way
    for d in STEPS[:-1]:  # within the blend zone of each via
        assert np.abs(log.q[i:] - (PANDA_READY + d)).max(axis=1).min() <= 0.05


def test_servo_tracks_a_stream_and_its_deadman_brings_it_to_rest(ctl):
    arm = panda(ctl)
    t0 = ctl.time
    w = np.linspace(0.2, -0.2, 7)  # rad/s per joint
    for _ in range(50):  # 0.5 s at 100 Hz
        arm.servo(q=PANDA_READY + w * (ctl.time - t0))
        ctl.sleep(0.01)
    assert arm.state == ArmState.MOVING
    arm.wait()  # the stream stopped: the deadman's controlled stop, then settled
    assert arm.state == ArmState.IDLE
    np.testing.assert_array_equal(arm.log().qd[-1], 0.0)
    assert np.abs(arm.q - arm.q_commanded).max() <= TOL
    log, i = check_log(arm, t0)
    # it followed the stream: the measured joints close to the streamed line while streaming
    t = log.t[i:]
    streaming = t < t0 + 0.45
    err = np.abs(log.q_measured[i:][streaming] - (PANDA_READY + w * (t[streaming, None] - t0)))
    assert err[-10:].max() < 0.01
    assert log.t[-1] - t0 < 0.5 + 0.1 + 0.5 + arm.robot.dof  # came to rest soon after


def test_jog_then_halt_comes_to_rest_under_control(ctl):
    arm = panda(ctl)
    t0 = ctl.time
    arm.jog(qd=np.array([0.3, 0, 0, 0, 0, -0.3, 0]))
    ctl.sleep(0.6)
    np.testing.assert_allclose(arm.log().qd[-1], [0.3, 0, 0, 0, 0, -0.3, 0], atol=1e-12)
    assert np.abs(arm.qd[0] - 0.3) < 0.02  # the physics moves at the jogged speed
    arm.jog(twist=np.array([0.0, 0.0, 0.03, 0.0, 0.0, 0.0]), frame="tool")
    ctl.sleep(0.4)
    arm.halt()
    arm.wait()
    assert arm.state == ArmState.IDLE
    np.testing.assert_array_equal(arm.log().qd[-1], 0.0)
    assert np.abs(arm.q - arm.q_commanded).max() <= TOL
    check_log(arm, t0)


def test_the_speed_slider_doubles_the_time_on_the_same_goal(ctl):
    arm = panda(ctl)
    goal = PANDA_READY + STEPS[1]
    t0 = ctl.time
    arm.movej(goal)
    arm.wait()
    at(arm, goal)
    arm.movej(PANDA_READY)
    arm.wait()
    full = arm.log()
    t_full = _motion_time(full, t0, goal)
    ctl.speed = 0.5
    t1 = ctl.time
    arm.movej(goal)
    arm.wait()
    at(arm, goal)
    t_half = _motion_time(arm.log(), t1, goal)
    assert t_half == pytest.approx(2 * t_full, abs=0.01)
    # moved down mid-motion and back: within the limits, at the goal
    ctl.speed = 1.0
    arm.movej(PANDA_READY)
    arm.wait()
    t2 = ctl.time
    arm.movej(goal)
    ctl.sleep(0.2)
    arm.speed_override = 0.3
    ctl.sleep(0.4)
    arm.speed_override = 1.0
    arm.wait()
    at(arm, goal)
    check_log(arm, t2)


def _motion_time(log, t0, goal):
    """From t0 to the first cycle whose command is the goal [s]."""
    rows = np.flatnonzero((log.t > t0) & (np.abs(log.q - goal).max(axis=1) == 0))
    return float(log.t[rows[0]] - t0)


def test_a_recorded_motion_replays_under_the_slider_and_settles(ctl):
    arm = panda(ctl)
    goal = PANDA_READY + STEPS[0]
    t0 = ctl.time
    arm.movej(goal, speed=0.8)
    arm.wait()
    log = arm.log()
    i = max(int(np.searchsorted(log.t, t0)) - 1, 0)
    rec = am.control.Log(
        log.t[i:], log.q[i:], log.qd[i:], log.qdd[i:], log.q_measured[i:], log.state[i:],
        log.joint_names,
    )  # fmt: skip
    traj = am.Trajectory.from_log(rec)
    arm.movej(PANDA_READY)
    arm.wait()
    t1 = ctl.time
    ctl.speed = 0.6
    arm.play(traj)
    ctl.sleep(0.3)
    ctl.speed = 0.9  # while it plays
    arm.wait()
    ctl.speed = 1.0
    at(arm, goal)
    check_log(arm, t1)
    log2 = arm.log()
    j = int(np.searchsorted(log2.t, t1))
    assert log2.t[-1] - t1 > traj.duration + 0.1  # slower than recorded
    # on the recorded joint line (a movej from rest is one): the same path
    u = STEPS[0] / np.linalg.norm(STEPS[0])
    e = log2.q[j:] - PANDA_READY
    assert np.abs(e - np.outer(e @ u, u)).max() < 1e-9


# ---------------------------------------------------------------------------- payload
def test_a_2kg_payload_on_a_panda_still_settles_to_the_tolerance(ctl):
    arm = panda(ctl)
    box = np.diag([0.004, 0.004, 0.002])  # a 2 kg box 5 cm below the flange
    arm.set_payload(2.0, [0.0, 0.0, 0.05], box)
    t0 = ctl.time
    for d in STEPS:
        arm.movej(PANDA_READY + d)
        arm.wait()  # wait() returns only once settled (and raises after settle_timeout)
        at(arm, PANDA_READY + d)
    # set while it moves: the physics and the feed-forward take it at once
    arm.movej(PANDA_READY)
    ctl.sleep(0.3)
    arm.set_payload(0.5, [0.0, 0.02, 0.03])
    arm.wait()
    at(arm, PANDA_READY)
    arm.movej(PANDA_READY + STEPS[0])
    arm.wait()
    at(arm, PANDA_READY + STEPS[0])
    check_log(arm, t0)
    assert arm.payload.mass == 0.5


def _hold(drv, q, seconds):
    errs = []
    for _ in range(int(round(seconds / 0.002))):
        drv.write(q, np.zeros(q.size), np.zeros(q.size))
        drv.advance(0.002)
        errs.append(float(np.abs(drv.read().q - q).max()))
    return errs


def test_the_payload_is_in_the_physics_and_in_the_feedforward():
    """Declared, a 2 kg payload is carried (the wrist sensor weighs it, the joints hold it)
    within the tolerance; the same load undeclared (a force the model does not know) sags."""
    robot = am.models.get("panda_urdf")
    g = 9.81
    drv = MujocoDriver()
    drv.open(robot, PANDA_READY, 0.002)
    _hold(drv, PANDA_READY, 0.2)
    f0 = drv.sensor_wrench()[:3].copy()
    tau0 = drv.read().tau.copy()
    drv.set_payload(2.0, [0.0, 0.0, 0.05], None)
    errs = _hold(drv, PANDA_READY, 1.0)
    assert max(errs) <= TOL
    # the wrist sensor (tool side) now weighs 2 kg more
    df = drv.sensor_wrench()[:3] - f0
    assert np.linalg.norm(df) == pytest.approx(2.0 * g, rel=0.02)
    # and the joints carry its gravity torque, J_com^T (0, 0, m g), J_com the Jacobian of
    # its centre of mass (the Panda's tool is its flange, panda_link8: J is the flange's)
    assert np.array_equal(robot.tool, np.eye(4))
    r = robot.fk(PANDA_READY)[:3, :3] @ np.array([0.0, 0.0, 0.05])
    J = robot.jacobian(PANDA_READY)
    Jv = J[:3] - np.cross(r, J[3:].T).T  # v_com = v + w x r
    np.testing.assert_allclose(drv.read().tau - tau0, Jv.T @ [0.0, 0.0, 2.0 * g], atol=0.05)
    drv.close()
    # the same 2 kg as an undeclared external force at the flange: the servos alone sag
    drv = MujocoDriver()
    drv.open(robot, PANDA_READY, 0.002)
    d, mm = drv.data, drv.mapping
    body = mm.link_bodies[robot.tip_link]
    d.xfrc_applied[body, :3] = [0.0, 0.0, -2.0 * g]
    errs = _hold(drv, PANDA_READY, 1.0)
    assert errs[-1] > 3 * TOL
    drv.close()


def test_set_payload_on_the_driver_is_checked_and_in_its_model():
    drv = MujocoDriver()
    with pytest.raises(am.InputError, match="not open"):
        drv.set_payload(1.0, np.zeros(3), None)
    drv.open(am.models.get("panda_urdf"), PANDA_READY, 0.002)
    with pytest.raises(am.InputError, match="mass"):
        drv.set_payload(-2.0, np.zeros(3), None)
    with pytest.raises(am.InputError, match="semi-definite"):
        drv.set_payload(1.0, np.zeros(3), -np.eye(3))
    drv.set_payload(1.0, np.zeros(3), np.eye(3) * 1e-3)
    b = drv.mapping.payload_body
    assert drv.model.body_mass[b] == 1.0
    m2 = mujoco.MjModel.from_xml_string(drv.to_xml())  # the model in use, payload included
    np.testing.assert_allclose(m2.body_mass, drv.model.body_mass, rtol=1e-5)
    drv.set_payload(0.0, np.zeros(3), None)  # nothing: the compiler's 1 mg floor
    assert drv.model.body_mass[b] == 1e-6
    drv.close()
