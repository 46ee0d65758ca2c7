"""The compiled rest-to-rest paths (``_kernels.jerk_rest_plan``, ``quintic_rest_plan``).

``plan_joint(profile="jerk")`` from rest to rest plans ruckig's time-synchronised profile in
closed form, in one compiled call. These properties compare it with the general path
(ruckig itself, taken here by passing zero boundary velocities, which the fast path does
not take): the same duration, the same motion for every joint that moves more than 1e-4
(below that ruckig's own root finding drops to lower-jerk profiles of the same duration),
and for every joint: within every limit, starting at the start and ending at rest on the
goal. A fast path that returned a motion that never moves, or stops short of its goal,
fails here.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import armature as am
from armature.trajectory import _joint, min_time_jerk, plan_joint, resolve_limits
from armature.trajectory._kernels import jerk_rest_plan, quintic_rest_plan
from armature.trajectory._trajectory import Trajectory, planned, trusted

SET = settings(max_examples=150, deadline=None, derandomize=True,
               suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
DOF = 4


def _limits(lo, hi):
    return arrays(np.float64, DOF, elements=st.floats(lo, hi))


def _log_limits(lo, hi):
    return _limits(np.log10(lo), np.log10(hi)).map(lambda x: 10.0**x)


@st.composite
def _moves(draw):
    q0 = draw(arrays(np.float64, DOF, elements=st.floats(-2.4, 2.4)))
    scale = draw(st.sampled_from([1e-9, 1e-6, 1e-3, 0.1, 1.0, 3.0]))
    step = draw(arrays(np.float64, DOF, elements=st.floats(1e-3, 1.0)))
    sign = draw(arrays(np.bool_, DOF))
    still = draw(arrays(np.bool_, DOF))  # joints that do not move
    q1 = np.clip(q0 + np.where(still, 0.0, scale * np.where(sign, step, -step)), -2.5, 2.5)
    return q0, q1


def _general(robot, q0, q1, **kw):
    """The same plan through ruckig (zero boundary velocities bypass the fast path)."""
    return plan_joint(robot, q0, q1, "jerk", v_start=np.zeros(len(q0)), **kw)


def _uses_fast_path(robot, q0, q1, **kw):
    lim, mim = resolve_limits(robot, **kw)
    pack, finite, _ = _joint._rest_pack(robot, lim, mim)
    if pack is None or not finite:
        return False
    n = len(q0)
    return jerk_rest_plan(q0, q1, pack, np.empty(10 * n + 1), np.empty((10 * n, 4, n))) > 0


@SET
@given(_moves(), _log_limits(0.1, 10.0), _log_limits(0.1, 30.0), _log_limits(0.1, 1e4))
def test_fast_path_is_ruckigs_profile(make_chain, move, v, a, j):
    q0, q1 = move
    r = make_chain(DOF)
    kw = {"v_max": v, "a_max": a, "j_max": j}
    fast = plan_joint(r, q0, q1, "jerk", **kw)
    if not np.any(q1 != q0):  # nothing moves: a hold at the start
        np.testing.assert_array_equal(fast.position([0.0, fast.duration]), [q0, q0])
        return
    assert _uses_fast_path(r, q0, q1, **kw)
    ref = _general(r, q0, q1, **kw)
    # time-optimal: the slowest joint's closed-form minimum, ruckig's duration
    T = float(min_time_jerk(q1 - q0, v, a, j).max())
    assert fast.duration == pytest.approx(T, rel=1e-13, abs=1e-15)
    assert fast.duration == pytest.approx(ref.duration, rel=1e-12, abs=1e-15)
    t = np.unique(np.concatenate([np.linspace(0.0, fast.duration, 401), fast.breaks]))
    q, qd, qdd = fast.sample(t)
    # the goal, at rest, and the start (not only the limits: a motion that never moves
    # respects every limit)
    np.testing.assert_allclose(q[0], q0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(q[-1], q1, rtol=0, atol=1.5e-15 * max(1.0, np.abs(q1).max()))
    assert np.abs(qd[[0, -1]]).max() <= 1e-12 and np.abs(qdd[[0, -1]]).max() <= 1e-9
    # within every limit (velocity, acceleration, jerk inside every piece; position)
    rel = 1e-9
    assert np.all(np.abs(qd) <= v * (1 + rel) + 1e-15)
    assert np.all(np.abs(qdd) <= a * (1 + rel) + 1e-15)
    mid = 0.5 * (fast.breaks[1:] + fast.breaks[:-1])
    assert np.all(np.abs(fast.jerk(mid)) <= j * (1 + rel))
    lo, hi = np.minimum(q0, q1), np.maximum(q0, q1)  # rest to rest: never past either end
    assert np.all(q >= lo - 1e-15) and np.all(q <= hi + 1e-15)
    # ruckig's motion, joint by joint, where ruckig's own solver is exact enough
    qr, vr, ar = ref.sample(t)
    big = np.abs(q1 - q0) > 1e-4
    s = max(1.0, fast.duration)
    np.testing.assert_allclose(q[:, big], qr[:, big], rtol=0, atol=1e-10 * s)
    np.testing.assert_allclose(qd[:, big], vr[:, big], rtol=0, atol=1e-9 * s)
    np.testing.assert_allclose(qdd[:, big], ar[:, big], rtol=0, atol=1e-7 * s)


@pytest.mark.parametrize(
    "kw",
    [{"j_max": np.inf}, {"a_max": np.inf, "j_max": 50.0}, {"a_max": np.inf, "j_max": np.inf}],
    ids=["jerk inf", "acceleration inf", "both inf"],
)
def test_infinite_limits_take_ruckigs_path_and_reach_the_goal(make_chain, kw):
    """ruckig plans steps of acceleration (or velocity) there: not this profile family."""
    r = make_chain(DOF)
    q0 = np.array([0.1, -0.4, 0.7, 0.0])
    q1 = np.array([1.2, 0.3, -0.5, 0.0])
    assert not _uses_fast_path(r, q0, q1, **kw)
    tr = plan_joint(r, q0, q1, "jerk", **kw)
    np.testing.assert_allclose(tr.position(tr.duration), q1, atol=1e-9)
    np.testing.assert_allclose(tr.position(0.0), q0, atol=1e-12)
    assert tr.duration > 0.1  # it moves


def test_bad_input_still_reported_by_the_general_path(make_chain):
    r = make_chain(DOF)
    with pytest.raises(am.JointLimitError):
        plan_joint(r, np.zeros(DOF), np.full(DOF, 3.0), "jerk", j_max=100.0)
    with pytest.raises(am.InputError, match="q_goal"):
        plan_joint(r, np.zeros(DOF), np.full(DOF, np.nan), "jerk", j_max=100.0)
    with pytest.raises(am.InputError, match="j_max"):
        plan_joint(r, np.zeros(DOF), np.full(DOF, 1.0), "jerk", j_max=-1.0)


def test_mimic_and_soft_limits_take_the_general_path(make_chain):
    q0, q1 = np.zeros(3), np.array([0.5, -0.3, 0.2])
    for r in (make_chain(3, mimic=True), make_chain(3, safety=True)):
        assert not _uses_fast_path(r, q0, q1, j_max=100.0)
        tr = plan_joint(r, q0, q1, "jerk", j_max=100.0)
        np.testing.assert_allclose(tr.position(tr.duration), q1, atol=1e-9)


def test_planned_sets_every_field_as_trusted_does(make_chain):
    r = make_chain(DOF)
    lim, _ = resolve_limits(r)
    b, c = np.array([0.0, 1.0]), np.zeros((1, 4, DOF))
    a = planned(b.copy(), c.copy(), r.joint_names, lim, r, "jerk")
    t = trusted(b.copy(), c.copy(), r.joint_names, limits=lim, robot=r, profile="jerk")
    for f in Trajectory.__dataclass_fields__:
        x, y = getattr(a, f), getattr(t, f)
        assert np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y, f
    assert not a.breaks.flags.writeable and not a.coefs.flags.writeable


def _uses_quintic_path(robot, q0, q1, T_req=0.0, **kw):
    lim, mim = resolve_limits(robot, **kw)
    pack, _, _ = _joint._rest_pack(robot, lim, mim)
    if pack is None:
        return False
    out = np.empty((1, 6, len(q0)))
    return quintic_rest_plan(q0, q1, pack, T_req, np.empty(2), out) > 0


@SET
@given(
    _moves(),
    _log_limits(0.1, 10.0),
    _log_limits(0.1, 30.0),
    _log_limits(0.1, 1e4),
    st.sampled_from([None, 0.5, 2.0, 20.0]),
    st.sampled_from([0.5, 1.0]),
)
def test_quintic_fast_path_is_the_general_plan(make_chain, move, v, a, j, duration, scale):
    """Same duration, same coefficients, same refusals as the general (numpy) path."""
    q0, q1 = move
    r = make_chain(DOF)
    kw = {"v_max": v, "a_max": a, "j_max": j, "speed_scale": scale, "duration": duration}
    try:
        ref = plan_joint(r, q0, q1, "quintic", v_start=np.zeros(DOF), **kw)
    except am.LimitError as exc:  # too short: the same refusal, naming the same joint
        with pytest.raises(type(exc)) as info:
            plan_joint(r, q0, q1, "quintic", **kw)
        assert info.value.joint == exc.joint
        return
    fast = plan_joint(r, q0, q1, "quintic", **kw)
    if not np.any(q1 != q0):
        np.testing.assert_array_equal(fast.position([0.0, fast.duration]), [q0, q0])
        return
    T_req = 0.0 if duration is None else duration / scale
    assert _uses_quintic_path(r, q0, q1, T_req, v_max=v, a_max=a, j_max=j, speed_scale=scale)
    assert fast.profile == ref.profile == "quintic"
    assert fast.duration == pytest.approx(ref.duration, rel=1e-15)
    np.testing.assert_allclose(fast.coefs, ref.coefs, rtol=1e-14, atol=0)
    # the goal at rest and the start: a plan that never moves respects every limit
    q, qd, qdd = fast.sample([0.0, fast.duration])
    np.testing.assert_allclose(q, [q0, q1], rtol=0, atol=1e-13 * max(1.0, np.abs(q1).max()))
    assert np.abs(qd).max() <= 1e-12 and np.abs(qdd).max() <= 1e-9
    t = np.linspace(0.0, fast.duration, 401)
    _, qd, qdd = fast.sample(t)
    assert np.all(np.abs(qd) <= v * scale * (1 + 1e-9)) and np.all(
        np.abs(qdd) <= a * scale**2 * (1 + 1e-9)
    )
    assert np.all(np.abs(fast.jerk(t)) <= j * scale**3 * (1 + 1e-9))


def test_quintic_without_rate_limits_needs_a_duration(make_chain):
    r = make_chain(DOF)
    inf = np.full(DOF, np.inf)
    q0, q1 = np.zeros(DOF), np.full(DOF, 0.5)
    with pytest.raises(am.LimitError, match="neither a velocity nor an acceleration"):
        plan_joint(r, q0, q1, "quintic", v_max=inf, a_max=inf)
    tr = plan_joint(r, q0, q1, "quintic", v_max=inf, a_max=inf, duration=1.5)
    assert tr.duration == 1.5 and _uses_quintic_path(r, q0, q1, 1.5, v_max=inf, a_max=inf)
    np.testing.assert_allclose(tr.position(1.5), q1, atol=1e-15)


def test_each_kernel_compiles_its_one_signature_on_first_use(make_chain):
    """Nothing compiles at import; a first call compiles the declared signature only."""
    from armature.trajectory import _kernels as k

    r = make_chain(DOF)
    plan_joint(r, np.zeros(DOF), np.full(DOF, 0.3), "jerk", j_max=50.0).at_rate(100.0)
    names = k.compile_all()
    assert {"jerk_rest_plan", "quintic_rest_plan", "eval_pp", "merge_ruckig"} <= set(names)
    for d in k._KERNELS:  # callers' arrays (writable, views) converted, not recompiled for
        assert len(d.signatures) == 1 and not d._can_compile, d.py_func.__name__
