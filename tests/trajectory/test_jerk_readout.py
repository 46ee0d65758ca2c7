"""The fast jerk path: durations-and-jerks readout, reused ruckig inputs, fused check."""

from __future__ import annotations

import numpy as np
import pytest
import ruckig

import armature as am
from armature._errors import LimitError
from armature.trajectory import check_trajectory, plan_joint, resolve_limits
from armature.trajectory._jerk import ruckig_pieces, ruckig_plan

PANDA = am.models.panda()
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
Q1 = np.array([1.0, 0.1, 0.2, -1.6, 0.2, 2.2, 1.0])


def _ruckig(q0, q1, v0=None, v1=None, j=200.0):
    inp = ruckig.InputParameter(7)
    inp.current_position, inp.target_position = q0.tolist(), q1.tolist()
    if v0 is not None:
        inp.current_velocity = v0.tolist()
    if v1 is not None:
        inp.target_velocity = v1.tolist()
    inp.max_velocity = PANDA.velocity_limits.tolist()
    inp.max_acceleration = PANDA.acceleration_limits.tolist()
    inp.max_jerk = [j] * 7
    inp.min_position = PANDA.lower.tolist()
    inp.max_position = PANDA.upper.tolist()
    out = ruckig.Trajectory(7)
    ruckig.Ruckig(7).calculate(inp, out)
    return out


def test_rest_kernel_equals_ruckigs_readout():
    """The compiled rest-to-rest plan is ruckig's profile as read out of ruckig."""
    lim, _ = resolve_limits(PANDA, j_max=200.0)
    z = np.zeros(7)
    rt = ruckig_plan(Q0, Q1, z, z, z, z, lim.velocity, lim.acceleration, lim.jerk,
                     lower=lim.lower, upper=lim.upper, at_rest=True)  # fmt: skip
    b_full, c_full = ruckig_pieces(rt, (Q1, z, z))  # reads ruckig's p, v, a as stored
    fast = plan_joint(PANDA, Q0, Q1, "jerk", j_max=200.0)
    assert fast.breaks.shape == b_full.shape
    np.testing.assert_allclose(fast.breaks, b_full, rtol=0, atol=1e-13)
    # closed-form durations against ruckig's: rounding of their own order only
    scale = 1 + np.abs(c_full)
    assert np.all(np.abs(fast.coefs - c_full) <= 1e-11 * scale)


def test_reused_input_resets_boundary_velocities():
    # a call with boundary velocities, then one from rest: the reused ruckig input must
    # not keep the first call's velocities
    v = np.full(7, 0.1)
    with_v = plan_joint(PANDA, Q0, Q1, "jerk", j_max=200.0, v_start=v, v_goal=v)
    ref_v = _ruckig(Q0, Q1, v, v)
    assert with_v.duration == pytest.approx(ref_v.duration, abs=1e-12)
    rest = plan_joint(PANDA, Q0, Q1, "jerk", j_max=200.0)
    ref = _ruckig(Q0, Q1)
    assert rest.duration == pytest.approx(ref.duration, abs=1e-12)
    for t in np.linspace(0.0, ref.duration, 23):
        p, vv, a = ref.at_time(t)
        q, qd, qdd = rest.sample(t)
        np.testing.assert_allclose(q, p, atol=1e-10)
        np.testing.assert_allclose(qd, vv, atol=1e-9)
        np.testing.assert_allclose(qdd, a, atol=1e-8)


def test_reused_input_follows_changed_limits():
    slow = plan_joint(PANDA, Q0, Q1, "jerk", j_max=50.0)
    fast = plan_joint(PANDA, Q0, Q1, "jerk", j_max=200.0)
    assert slow.duration == pytest.approx(_ruckig(Q0, Q1, j=50.0).duration, abs=1e-12)
    assert fast.duration == pytest.approx(_ruckig(Q0, Q1, j=200.0).duration, abs=1e-12)


def test_fused_cubic_check_still_refuses():
    tr = plan_joint(PANDA, Q0, Q1, "jerk", j_max=200.0)
    lim, mim = resolve_limits(PANDA, j_max=200.0)
    check_trajectory(tr, lim, mim)
    tight, _ = resolve_limits(PANDA, j_max=200.0, v_max=0.5 * PANDA.velocity_limits)
    with pytest.raises(LimitError, match="velocity") as info:
        check_trajectory(tr, tight, mim)
    assert info.value.joint in PANDA.joint_names
    low_jerk, _ = resolve_limits(PANDA, j_max=100.0)
    with pytest.raises(LimitError, match="jerk"):
        check_trajectory(tr, low_jerk, mim)


def test_resolved_limits_are_reused_and_still_checked():
    a = resolve_limits(PANDA, j_max=np.full(7, 200.0))
    b = resolve_limits(PANDA, j_max=np.full(7, 200.0))
    assert a[0] is b[0]  # same values: the kept result
    c = resolve_limits(PANDA, j_max=100.0)
    assert c[0].jerk[0] == 100.0 and a[0].jerk[0] == 200.0
    for bad in (float("nan"), -1.0, np.full(3, 1.0)):
        with pytest.raises(am.InputError, match="j_max"):
            resolve_limits(PANDA, j_max=bad)
    with pytest.raises(am.InputError, match="speed_scale"):
        resolve_limits(PANDA, speed_scale=float("nan"))
    with pytest.raises(ValueError, match="read-only"):
        a[0].velocity[0] = 1.0  # shared between plans: immutable
