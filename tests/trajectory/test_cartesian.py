"""Cartesian lines, arcs and blended waypoints: on the path, continuous, failures before motion."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armature as am
from armature.spatial import rotz
from armature.trajectory import plan_arc, plan_cartesian, plan_cartesian_waypoints

UR5 = am.models.ur5()
PANDA = am.models.panda()
Q_UR5 = np.array([0.3, -1.2, 1.4, -1.5, -1.4, 0.2])
Q_PANDA = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])


def _dist_to_line(P, p0, p1):
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    d = P - p0
    return np.linalg.norm(d - (d @ u)[:, None] * u, axis=1)


@settings(max_examples=12, deadline=None, derandomize=True)
@given(st.tuples(*[st.floats(-0.12, 0.12)] * 3), st.floats(-0.5, 0.5),
       st.sampled_from(["ur5", "panda"]))  # fmt: skip
def test_line_stays_on_the_line(dp, yaw, name):
    robot, q0 = (UR5, Q_UR5) if name == "ur5" else (PANDA, Q_PANDA)
    dp = np.array(dp)
    if np.linalg.norm(dp) < 1e-3:
        dp = dp + [0.02, 0, 0]
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += dp
    T1[:3, :3] = rotz(yaw) @ T0[:3, :3]
    try:
        tr = plan_cartesian(robot, T0, T1, q0, v_max=0.3, a_max=2.0)
    except (am.UnreachableError, am.SingularityError, am.LimitError):
        return  # reported before motion; the failure tests below check the fields
    P = robot.fk(tr.position(tr.pose_times))
    assert _dist_to_line(P[:, :3, 3], T0[:3, 3], T1[:3, 3]).max() <= 1e-6
    np.testing.assert_allclose(P, tr.poses, atol=1e-6)
    np.testing.assert_allclose(robot.fk(tr.position(tr.duration)), T1, atol=1e-8)
    # the tool speed never exceeds v_max (finite differences at a fine rate)
    t = np.linspace(0, tr.duration, 4001)
    p = robot.fk(tr.position(t))[:, :3, 3]
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(t)
    assert speed.max() <= 0.3 * (1 + 1e-3)


def test_closed_form_keeps_its_configuration():
    T0 = UR5.fk(Q_UR5)
    T1 = T0.copy()
    T1[:3, 3] += [0.1, 0.1, -0.05]
    tr = plan_cartesian(UR5, T0, T1, Q_UR5, v_max=0.2, a_max=1.0)
    Q = tr.position(tr.pose_times)
    assert np.abs(np.diff(Q, axis=0)).max() < 0.05  # no configuration switch
    r0 = am.ik.ik(UR5, T0, q0=Q_UR5)
    r1 = am.ik.ik(UR5, UR5.fk(Q[-1]), q0=Q[-1])
    assert r0.config == r1.config


def test_out_of_reach_reported_with_fraction():
    T0 = UR5.fk(Q_UR5)
    T1 = T0.copy()
    T1[:3, 3] = T0[:3, 3] + 3.0 * T0[:3, 3] / np.linalg.norm(T0[:3, 3])
    with pytest.raises(am.UnreachableError) as info:
        plan_cartesian(UR5, T0, T1, Q_UR5, v_max=0.5, a_max=2.0)
    assert "path fraction" in str(info.value)
    frac = float(str(info.value).split("path fraction ")[1].split(":")[0])
    assert 0.0 < frac < 1.0


def test_singularity_reported_before_motion():
    # UR5: drive the wrist centre through the shoulder axis (a shoulder singularity)
    q0 = np.array([0.0, -1.0, 1.6, -2.2, -1.57, 0.0])
    T0 = UR5.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] = T0[:3, 3] * [-1.0, -1.0, 1.0]  # through the z axis region
    with pytest.raises((am.SingularityError, am.UnreachableError)) as info:
        plan_cartesian(UR5, T0, T1, q0, v_max=0.3, a_max=2.0)
    err = info.value
    if isinstance(err, am.SingularityError):
        assert err.fraction is not None and 0 < err.fraction < 1


def test_arc_through_three_points():
    T0 = PANDA.fk(Q_PANDA)
    p0 = T0[:3, 3]
    pv = p0 + [0.08, 0.08, 0.0]
    T1 = T0.copy()
    T1[:3, 3] = p0 + [0.16, 0.0, 0.0]
    tr = plan_arc(PANDA, T0, pv, T1, Q_PANDA, v_max=0.2, a_max=1.0)
    P = PANDA.fk(tr.position(tr.pose_times))[:, :3, 3]
    c = p0 + [0.08, 0.0, 0.0]
    np.testing.assert_allclose(np.linalg.norm(P - c, axis=1), 0.08, atol=1e-6)
    assert np.linalg.norm(P - pv, axis=1).min() < 1e-3
    with pytest.raises(am.InputError):
        plan_arc(PANDA, T0, p0 + [0.08, 0, 0], T1, Q_PANDA)


def test_blended_waypoints_do_not_stop():
    T0 = PANDA.fk(Q_PANDA)
    Ts = np.stack([T0.copy() for _ in range(4)])
    Ts[1, :3, 3] += [0.1, 0, 0]
    Ts[2, :3, 3] += [0.1, 0.1, 0]
    Ts[3, :3, 3] += [0.0, 0.1, 0.05]
    tr = plan_cartesian_waypoints(PANDA, Ts, Q_PANDA, blend_radius=0.03, v_max=0.2, a_max=1.0)
    t = np.linspace(0.2 * tr.duration, 0.8 * tr.duration, 300)
    p = PANDA.fk(tr.position(t))[:, :3, 3]
    assert np.linalg.norm(np.diff(p, axis=0), axis=1).min() > 0  # keeps moving
    np.testing.assert_allclose(PANDA.fk(tr.position(tr.duration)), Ts[-1], atol=1e-8)
    # near each corner, within the blend distance
    P = PANDA.fk(tr.position(tr.pose_times))[:, :3, 3]
    for k in (1, 2):
        assert np.linalg.norm(P - Ts[k, :3, 3], axis=1).min() < 0.03
    with pytest.raises(am.InputError):
        plan_cartesian_waypoints(PANDA, Ts, Q_PANDA, blend_radius=0.0)


def test_cartesian_input_errors():
    T0 = UR5.fk(Q_UR5)
    with pytest.raises(am.InputError):
        plan_cartesian(UR5, T0, T0, Q_UR5)  # pure rotation / no motion
    with pytest.raises(am.InputError):
        plan_cartesian(UR5, T0, T0, Q_UR5 + 0.1)  # q_start is not at T_start
    with pytest.raises(am.InputError):
        plan_cartesian(UR5, T0, np.eye(3), Q_UR5)
    T1 = T0.copy()
    T1[:3, 3] += 0.05
    with pytest.raises(am.InputError):
        plan_cartesian(UR5, T0, T1, Q_UR5, v_max=-1.0)
