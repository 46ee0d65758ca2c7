"""``JointPlanner``: limits resolved once, the same plans and errors as ``plan_joint``.

The planner's fast path calls the rest-to-rest kernels directly; these properties compare
every plan it makes with ``plan_joint``'s for the same input, bit for bit, and check the
plan itself (start, goal at rest, limits), so a planner that skipped a check, kept stale
limits or returned a motion that never moves fails here.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import armature as am
from armature.trajectory import JointPlanner, plan_joint

SET = settings(max_examples=80, deadline=None, derandomize=True,
               suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
DOF = 4


def _same(a: am.Trajectory, b: am.Trajectory) -> None:
    np.testing.assert_array_equal(a.breaks, b.breaks)
    np.testing.assert_array_equal(a.coefs, b.coefs)
    assert a.joint_names == b.joint_names and a.profile == b.profile
    assert a.limits == b.limits and a.mimic == b.mimic


@st.composite
def _moves(draw):
    q0 = draw(arrays(np.float64, DOF, elements=st.floats(-2.4, 2.4)))
    scale = draw(st.sampled_from([0.0, 1e-6, 1e-3, 0.1, 1.0, 3.0]))
    step = draw(arrays(np.float64, DOF, elements=st.floats(-1.0, 1.0)))
    return q0, np.clip(q0 + scale * step, -2.5, 2.5)


@SET
@given(
    _moves(),
    st.sampled_from(["jerk", "quintic", "cubic", "trapezoid"]),
    st.sampled_from([None, 0.5, 2.0]),
    st.sampled_from([None, 3.0]),
    st.sampled_from([None, 40.0, np.inf]),
    st.sampled_from([1.0, 0.3]),
)
def test_plans_are_plan_joints(make_chain, move, profile, v, a, j, scale):
    q0, q1 = move
    r = make_chain(DOF)
    kw = {"v_max": v, "a_max": a, "j_max": j, "speed_scale": scale}
    planner = JointPlanner(r, profile, **kw)
    try:
        ref = plan_joint(r, q0, q1, profile, **kw)
    except am.ArmatureError as e:  # e.g. a missing limit: the planner raises the same
        with pytest.raises(type(e)):
            planner.plan(q0, q1)
        return
    got = planner.plan(q0, q1)
    _same(got, ref)
    # the plan itself: from the start to the goal, at rest, within the velocity limit
    q, qd, _ = got.sample(np.linspace(0.0, got.duration, 201))
    np.testing.assert_allclose(q[0], q0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(q[-1], q1, rtol=0, atol=1e-9)
    if np.all(np.isfinite(got.limits.acceleration)):  # else a velocity step ends it
        assert np.abs(qd[-1]).max() <= 1e-8
    vmax = got.limits.velocity
    assert np.all(np.abs(qd) <= vmax * (1 + 1e-9) + 1e-15)
    if np.any(q1 != q0):
        assert got.duration > 0.0


def test_reused_planner_keeps_its_limits(make_chain):
    """Plans made one after another do not leak state into each other."""
    r = make_chain(DOF)
    planner = JointPlanner(r, "jerk", j_max=50.0)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q0, q1 = rng.uniform(-2.0, 2.0, (2, DOF))
        _same(planner.plan(q0, q1), plan_joint(r, q0, q1, "jerk", j_max=50.0))
    # lists and other array-likes are taken as plan_joint takes them
    _same(planner.plan([0.0] * DOF, [0.5] * DOF),
          plan_joint(r, [0.0] * DOF, [0.5] * DOF, "jerk", j_max=50.0))  # fmt: skip


def test_bad_input_raises_what_plan_joint_raises(make_chain):
    r = make_chain(DOF)
    planner = JointPlanner(r, "jerk", j_max=100.0)
    with pytest.raises(am.JointLimitError):
        planner.plan(np.zeros(DOF), np.full(DOF, 3.0))
    with pytest.raises(am.InputError, match="q_goal"):
        planner.plan(np.zeros(DOF), np.full(DOF, np.nan))
    with pytest.raises(am.InputError, match="q_start"):
        planner.plan(np.zeros(DOF + 1), np.zeros(DOF))
    with pytest.raises(am.InputError, match="q_start"):
        planner.plan(np.zeros((2, DOF)), np.zeros(DOF))


def test_bad_settings_raise_at_construction(make_chain):
    r = make_chain(DOF)
    with pytest.raises(am.InputError, match="j_max"):
        JointPlanner(r, "jerk", j_max=-1.0)
    with pytest.raises(am.InputError, match="profile"):
        JointPlanner(r, "septic")
    with pytest.raises(am.InputError, match="sync"):
        JointPlanner(r, "jerk", sync="space")
    with pytest.raises(am.InputError, match="speed_scale"):
        JointPlanner(r, "jerk", speed_scale=0.0)


def test_immutable(make_chain):
    planner = JointPlanner(make_chain(DOF), "jerk")
    with pytest.raises(am.InputError, match="immutable"):
        planner.profile = "quintic"  # type: ignore[misc]
    with pytest.raises(am.InputError):
        planner.j_mx = 3.0  # type: ignore[attr-defined]
    assert planner.profile == "jerk" and "JointPlanner" in repr(planner)


def test_soft_and_mimic_limits_take_plan_joints_path(make_chain):
    q0, q1 = np.zeros(3), np.array([0.5, -0.3, 0.2])
    for r in (make_chain(3, mimic=True), make_chain(3, safety=True)):
        planner = JointPlanner(r, "jerk", j_max=100.0)
        _same(planner.plan(q0, q1), plan_joint(r, q0, q1, "jerk", j_max=100.0))


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
@given(st.lists(_moves(), min_size=2, max_size=4))
def test_a_reused_planner_plans_as_a_fresh_one_and_shares_nothing(make_chain, moves):
    """The fast path's outputs are new read-only arrays per plan (the planner keeps no
    buffers): an earlier plan is unchanged by later ones and equals a fresh planner's."""
    from armature.trajectory._kernels import jerk_rest

    r = make_chain(DOF)
    planner = JointPlanner(r, "jerk", a_max=3.0, j_max=60.0)
    plans = [planner.plan(q0, q1) for q0, q1 in moves]
    for (q0, q1), got in zip(moves, plans, strict=True):
        assert type(got) is am.Trajectory
        _same(got, JointPlanner(r, "jerk", a_max=3.0, j_max=60.0).plan(q0, q1))
        assert not got.breaks.flags.writeable and not got.coefs.flags.writeable
        if np.any(q1 != q0):  # the kernel's path, not the general one, made it
            assert jerk_rest(q0, q1, planner._pack)[0] == got.coefs.shape[0]
            np.testing.assert_allclose(got.position(got.duration), q1, rtol=0, atol=1e-12)
    for a in plans:
        for b in plans:
            if a is not b:
                assert not np.shares_memory(a.coefs, b.coefs)
                assert not np.shares_memory(a.breaks, b.breaks)


def test_other_array_likes_plan_as_float64_arrays(make_chain):
    """Lists, int and float32 arrays and strided views go through the conversion."""
    r = make_chain(DOF)
    planner = JointPlanner(r, "jerk", a_max=3.0, j_max=60.0)
    q0 = np.array([0.0, -1.0, 1.0, 0.0])
    q1 = np.array([1.0, 0.0, -1.0, 2.0])
    ref = planner.plan(q0, q1)
    wide = np.zeros((DOF, 2))
    wide[:, 0] = q1
    for a, b in [(q0.tolist(), q1.tolist()), (q0.astype(int), q1.astype(int)),
                 (q0.astype(np.float32), q1), (q0, wide[:, 0])]:  # fmt: skip
        _same(planner.plan(a, b), ref)
    with pytest.raises(am.InputError, match="q_start"):
        planner.plan("abcd", q1)
