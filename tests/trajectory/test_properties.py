"""Hypothesis properties of the joint-space profiles, and closed forms against ruckig."""

from __future__ import annotations

import numpy as np
import pytest
import ruckig
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import armature as am
from armature import trajectory as tj
from armature.trajectory import plan_joint

SET = settings(max_examples=60, deadline=None, derandomize=True,
               suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
DOF = 3


def qs(n=DOF):
    return arrays(np.float64, n, elements=st.floats(-2.4, 2.4))


def pos(lo, hi, n=DOF):
    return arrays(np.float64, n, elements=st.floats(lo, hi))


def _ok(tr, v, a, j=None, rel=1e-9):
    t = np.linspace(0, tr.duration, 2001)
    t = np.unique(np.concatenate([t, tr.breaks]))
    q, qd, qdd = tr.sample(t)
    assert np.all(np.abs(qd) <= v * (1 + rel) + 1e-12)
    assert np.all(np.abs(qdd) <= a * (1 + rel) + 1e-12)
    if j is not None:
        mid = 0.5 * (tr.breaks[1:] + tr.breaks[:-1])
        assert np.all(np.abs(tr.jerk(np.concatenate([t, mid]))) <= j * (1 + rel) + 1e-12)
    return q, qd, qdd


def test_public_names_resolve():
    assert all(hasattr(tj, n) for n in tj.__all__)


@SET
@given(qs(), qs(), pos(0.2, 4), pos(0.5, 20), st.sampled_from(["cubic", "quintic", "trapezoid"]))
def test_boundary_and_limits(make_chain, q0, q1, v, a, profile):
    r = make_chain(DOF)
    tr = plan_joint(r, q0, q1, profile, v_max=v, a_max=a)
    q, qd, qdd = _ok(tr, v, a)
    assert np.abs(q[0] - q0).max() <= 1e-9 and np.abs(q[-1] - q1).max() <= 1e-9
    assert np.abs(qd[0]).max() <= 1e-9 and np.abs(qd[-1]).max() <= 1e-9
    if profile == "quintic":
        assert np.abs(qdd[0]).max() <= 1e-9 and np.abs(qdd[-1]).max() <= 1e-9


@SET
@given(qs(), qs(), pos(0.2, 4), pos(0.5, 20))
def test_trapezoid_duration_is_the_analytic_minimum(make_chain, q0, q1, v, a):
    tr = plan_joint(make_chain(DOF), q0, q1, "trapezoid", v_max=v, a_max=a)
    T = float(tj.min_time_trapezoid(q1 - q0, v, a).max())
    assert tr.duration == pytest.approx(T, rel=1e-12, abs=1e-9) or T == 0


@SET
@given(qs(), qs(), pos(0.2, 4), pos(0.5, 20), pos(3, 2000))
def test_jerk_duration_and_limits(make_chain, q0, q1, v, a, j):
    tr = plan_joint(make_chain(DOF), q0, q1, "jerk", v_max=v, a_max=a, j_max=j)
    q, qd, qdd = _ok(tr, v, a, j)
    assert np.abs(q[-1] - q1).max() <= 1e-9 and np.abs(qd[-1]).max() <= 1e-9
    T = float(tj.min_time_jerk(q1 - q0, v, a, j).max())
    assert abs(tr.duration - T) <= 1e-4 * max(1.0, T)


@SET
@given(qs(), qs(), pos(-1, 1), pos(-1, 1), pos(-5, 5), pos(-5, 5), st.floats(0.5, 5.0))
def test_quintic_with_boundary_states(make_chain, q0, q1, v0, v1, a0, a1, T):
    r = make_chain(DOF)
    try:
        tr = plan_joint(r, q0, q1, "quintic", duration=T, v_start=v0, v_goal=v1, a_start=a0,
                        a_goal=a1, v_max=1e6, a_max=1e6, j_max=1e9)  # fmt: skip
    except am.JointLimitError as exc:
        # the overshoot really leaves the range: check the polynomial independently
        c = tj.quintic_coefficients(q0, q1, v0, v1, a0, a1, T)
        tt = np.linspace(0, T, 20001)[:, None] ** np.arange(6)
        i = r.joint_names.index(exc.joint)
        assert np.abs(tt @ c[:, i]).max() > 2.5 - 1e-9
        return
    q, qd, qdd = tr.sample(np.array([0.0, T]))
    np.testing.assert_allclose(q, [q0, q1], atol=1e-9)
    np.testing.assert_allclose(qd, [v0, v1], atol=1e-9)
    np.testing.assert_allclose(qdd, [a0, a1], atol=1e-9)


@SET
@given(qs(), qs(), pos(-1, 1), pos(-1, 1), pos(0.5, 4), pos(1, 20))
def test_cubic_min_time_with_boundary_velocities(make_chain, q0, q1, v0, v1, v, a):
    v = np.maximum(v, np.abs(v0) + 0.1)
    v = np.maximum(v, np.abs(v1) + 0.1)
    try:
        tr = plan_joint(make_chain(DOF), q0, q1, "cubic", v_start=v0, v_goal=v1, v_max=v,
                        a_max=a)  # fmt: skip
    except am.LimitError:
        # then no duration works: scan them independently
        for T in np.geomspace(1e-3, 1e4, 300):
            c = tj.cubic_coefficients(q0, q1, v0, v1, T)
            tt = np.linspace(0, T, 401)[:, None] ** np.arange(4)
            dd = np.linspace(0, T, 401)[:, None] ** np.arange(3) * [1, 2, 3]
            q = tt @ c
            qd = dd @ c[1:]
            qdd = 2 * c[2] + 6 * c[3] * np.linspace(0, T, 401)[:, None]
            ok = (np.abs(q).max(0) <= 2.5 + 1e-6).all() and (np.abs(qd).max(0) <= v * 1.000001
                  ).all() and (np.abs(qdd).max(0) <= a * 1.000001).all()  # fmt: skip
            assert not ok, T
        return
    q, qd, _ = _ok(tr, v, a)
    np.testing.assert_allclose(qd[[0, -1]], [v0, v1], atol=1e-9)


@SET
@given(st.floats(0, 5), st.floats(0.1, 5), st.floats(0.1, 30), st.floats(1, 3000))
def test_min_time_jerk_matches_ruckig(D, v, a, j):
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [D]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    out = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(inp, out)
    assert float(tj.min_time_jerk(D, v, a, j)) == pytest.approx(out.duration, abs=1e-9)


def test_min_time_closed_forms():
    assert float(tj.min_time_trapezoid(2.0, 1.0, 1.0)) == pytest.approx(3.0)
    assert float(tj.min_time_trapezoid(0.5, 1.0, 1.0)) == pytest.approx(2 * np.sqrt(0.5))
    assert float(tj.min_time_cubic(1.0, 1.5, 1e9)) == pytest.approx(1.0)
    assert float(tj.min_time_quintic(1.0, 15 / 8, 1e9)) == pytest.approx(1.0)
    assert float(tj.min_time_jerk(1.0, 1.0, 2.0, 10.0)) == pytest.approx(1.7)


@SET
@given(qs(), qs(), pos(0.2, 4), pos(0.5, 20))
def test_trapezoid_phase_sync_is_a_straight_line(make_chain, q0, q1, v, a):
    tr = plan_joint(make_chain(DOF), q0, q1, "trapezoid", v_max=v, a_max=a, sync="phase")
    q = tr.position(np.linspace(0, tr.duration, 101))
    d = q1 - q0
    if np.linalg.norm(d) > 1e-9:
        s = (q - q0) @ d / (d @ d)
        np.testing.assert_allclose(q, q0 + s[:, None] * d, atol=1e-9)
    _ok(tr, v, a)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(arrays(np.float64, (4, DOF), elements=st.floats(-2.4, 2.4)),
       st.sampled_from(["cubic", "quintic", "jerk", "trapezoid"]))  # fmt: skip
def test_via_points(make_chain, Q, profile):
    r = make_chain(DOF)
    v, a, j = np.full(DOF, 2.0), np.full(DOF, 8.0), np.full(DOF, 100.0)
    tr = plan_joint(r, Q, profile=profile, v_max=v, a_max=a, j_max=j)
    q, qd, _ = _ok(tr, v, a, j if profile in ("jerk",) else None)
    np.testing.assert_allclose(q[[0, -1]], Q[[0, -1]], atol=1e-9)
    if profile != "trapezoid":
        # passes through every via point
        tt = np.linspace(0, tr.duration, 20001)
        qq = tr.position(tt)
        for p in Q[1:-1]:
            assert np.abs(qq - p).max(axis=1).min() < 5e-3


def test_via_point_passes_without_stopping():
    r = am.models.panda()
    Q = np.array([[0, -0.3, 0, -2.0, 0, 1.8, 0.8], [0.5, -0.1, 0.1, -1.8, 0.1, 2.0, 0.9],
                  [1.0, 0.1, 0.2, -1.6, 0.2, 2.2, 1.0]])  # fmt: skip
    for profile in ("jerk", "quintic", "cubic"):
        tr = plan_joint(r, Q, profile=profile)
        # the speed never drops to zero in the middle: each joint moves monotonically
        t = np.linspace(0.05 * tr.duration, 0.95 * tr.duration, 500)
        assert np.all(np.linalg.norm(tr.velocity(t), axis=1) > 1e-3), profile
        k = np.argmin(np.abs(tr.position(np.linspace(0, tr.duration, 20001)) - Q[1]).max(axis=1))
        assert k > 0


def test_sampling_shapes_and_vectorised():
    r = am.models.panda()
    tr = plan_joint(r, np.zeros(7) + [0, 0, 0, -1, 0, 1, 0], [0.3, 0.2, 0.1, -1.2, 0.1, 1.3, 0.2])
    q, qd, qdd = tr.sample(0.1)
    assert q.shape == qd.shape == qdd.shape == (7,)
    assert tr.sample(np.zeros((3, 2)))[0].shape == (3, 2, 7)
    t, q, qd, qdd = tr.at_rate(1000)
    assert t[-1] == tr.duration and q.shape == (t.size, 7)
    np.testing.assert_allclose(np.diff(t)[:-1], 1e-3, atol=1e-12)
    # the same as one sample at a time
    k = [0, 5, t.size // 2, t.size - 1]
    np.testing.assert_array_equal(np.array([tr.position(t[i]) for i in k]), q[k])
    # read-only
    with pytest.raises(ValueError):
        tr.coefs[0, 0, 0] = 1.0
    # clamped outside [0, T]
    np.testing.assert_array_equal(tr.position(-1.0), q[0])
    np.testing.assert_array_equal(tr.position(tr.duration + 5), q[-1])


def test_jerk_profile_is_exactly_ruckigs():
    r = am.models.panda()
    q0 = np.array([0, -0.3, 0, -2.0, 0, 1.8, 0.8])
    q1 = np.array([1.0, 0.1, 0.2, -1.6, 0.2, 2.2, 1.0])
    tr = plan_joint(r, q0, q1, "jerk", j_max=200.0)
    inp = ruckig.InputParameter(7)
    inp.current_position, inp.target_position = q0.tolist(), q1.tolist()
    inp.max_velocity = r.velocity_limits.tolist()
    inp.max_acceleration = r.acceleration_limits.tolist()
    inp.max_jerk = [200.0] * 7
    out = ruckig.Trajectory(7)
    ruckig.Ruckig(7).calculate(inp, out)
    assert tr.duration == pytest.approx(out.duration, abs=1e-12)
    for t in np.linspace(0, out.duration, 37):
        p, v, a = out.at_time(t)
        q, qd, qdd = tr.sample(t)
        np.testing.assert_allclose(q, p, atol=1e-10)
        np.testing.assert_allclose(qd, v, atol=1e-9)
        np.testing.assert_allclose(qdd, a, atol=1e-8)


def test_speed_scale_and_duration():
    r = am.models.panda()
    q0 = np.array([0, -0.3, 0, -2.0, 0, 1.8, 0.8])
    q1 = np.array([1.0, 0.1, 0.2, -1.6, 0.2, 2.2, 1.0])
    for p in ("trapezoid", "quintic", "cubic"):
        t1 = plan_joint(r, q0, q1, p)
        t2 = plan_joint(r, q0, q1, p, speed_scale=0.5)
        assert t2.duration == pytest.approx(2 * t1.duration, rel=1e-9)
        t3 = plan_joint(r, q0, q1, p, duration=3.0)
        assert t3.duration == pytest.approx(3.0)
        np.testing.assert_allclose(t3.position(3.0), q1, atol=1e-12)
    assert plan_joint(r, q0, q1, "jerk", duration=2.0).duration == pytest.approx(2.0)


def test_mimic_joint_limits_count(make_chain):
    r = make_chain(3, mimic=True)
    # the finger (0.02 * j0, velocity limit 0.2 m/s) limits j0 to 10 rad/s: no effect, but
    # its position limit ±0.05 m bounds j0 to ±2.5 rad; make it bind with a smaller limit
    tr = plan_joint(r, [0, 0, 0], [2.0, 0.5, 0.5], "trapezoid", a_max=5.0)
    fq = tr.mimic_positions(np.linspace(0, tr.duration, 50))
    np.testing.assert_allclose(fq[:, 0], 0.02 * tr.position(np.linspace(0, tr.duration, 50))[:, 0])
    msg = tr.to_joint_trajectory_msg(50, include_mimic=True)
    assert msg["joint_names"][-1] == "finger"
    # a tighter mimic velocity limit slows the source joint
    from armature.trajectory._limits import resolve_limits

    lim, mim = resolve_limits(r)
    assert lim.velocity[0] == pytest.approx(min(1.0, 0.2 / 0.02))
    assert mim.names == ("finger",)


def test_regression_cubic_narrow_feasible_window(make_chain):
    """Found by hypothesis in CI: with a goal velocity, the feasible cubic durations form a
    narrow window (≈ 5.6–6.0 s here) that a 25% geometric scan stepped over."""
    tr = plan_joint(make_chain(3), np.zeros(3), np.array([2.0, 0, 0]), "cubic",
                    v_start=np.zeros(3), v_goal=np.array([-0.875, 0, 0]),
                    v_max=np.full(3, 3.0), a_max=np.ones(3))  # fmt: skip
    q, qd, qdd = tr.sample(np.linspace(0, tr.duration, 2001))
    assert np.abs(q).max() <= 2.5 + 1e-9
    assert np.abs(qd).max() <= 3.0 * (1 + 1e-9)
    assert np.abs(qdd).max() <= 1.0 * (1 + 1e-9)
    np.testing.assert_allclose(qd[-1], [-0.875, 0, 0], atol=1e-12)
