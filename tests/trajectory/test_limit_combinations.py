"""Every planner on real URDFs under every mix of finite and infinite limits (issue 18).

``plan_joint(..., profile="jerk")`` once returned motions that never moved whenever a jerk
limit was infinite (every URDF: URDF has no jerk field), and ``check_trajectory`` let them
through because it never compared the end state with the goal. These properties check the
planners from outside, by sampling: for every combination of finite / infinite velocity,
acceleration and jerk limits × every profile × rest to rest, via points and non-zero
boundary states, the trajectory starts at q0, ends at the goal, passes its via points (LSPB
within its documented blend distance of them) and respects every finite limit — or the
planner refuses with a :class:`~armature.LimitError` that names a joint, and only where a
limit the profile needs is missing. No planner emits a numpy ``RuntimeWarning``.
"""

from __future__ import annotations

import functools
import itertools
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armature as am
from armature.trajectory import PROFILES, plan_joint, resolve_limits
from tests._shared import ROBOTS, stress_n

# examples per combination: 10 locally (93 combinations), ARMATURE_STRESS_N in CI
SET = settings(max_examples=stress_n(10), deadline=None, derandomize=True, database=None,
               suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
URDFS = ("ur5.urdf", "franka_panda.urdf", "kuka_lbr_iiwa_14_r820.urdf", "abb_irb2400.urdf",
         "puma560.urdf")  # fmt: skip
FLAGS = list(itertools.product((True, False), repeat=3))  # (v, a, j) finite?
MODES = ("rest", "via", "boundary")
# relative tolerance of the sampled checks: far above rounding (~1e-15 of the motion's
# scale), far below any real miss (a planner bug leaves errors of the motion's size)
RTOL = 1e-9


@functools.cache
def robot(name: str) -> am.Robot:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", am.URDFWarning)  # implausible inertias, velocity 0
        return am.Robot.from_urdf(ROBOTS / name)


def _needs_met(profile: str, v: bool, a: bool, j: bool) -> bool:
    """Whether the profile has the limits it needs to set a duration (plan_joint docs)."""
    if profile == "jerk":
        return v
    if profile == "trapezoid":
        return v and a
    if profile == "cubic":
        return v or a
    return v or a or j


@st.composite
def problems(draw, profile: str, flags: tuple[bool, bool, bool], mode: str):
    """(URDF name, points (M, dof), limits (v, a, j), boundary states or None)."""
    name = draw(st.sampled_from(URDFS))
    r = robot(name)
    lim, _ = resolve_limits(r)
    n = r.dof
    lo = np.maximum(lim.lower, -3.0)
    hi = np.minimum(lim.upper, 3.0)
    m = 2 if mode != "via" else draw(st.integers(3, 4))
    u = np.array(draw(st.lists(st.floats(0.05, 0.95), min_size=m * n, max_size=m * n)))
    Q = lo + (hi - lo) * u.reshape(m, n)
    # the mimic joints' own ranges bound their source: keep the draw inside them
    for mj in r.mimic_joints:
        s = mj.source
        b = sorted([(mj.lower - mj.offset) / mj.multiplier, (mj.upper - mj.offset) / mj.multiplier])
        lo_s, hi_s = max(lo[s], b[0]), min(hi[s], b[1])
        Q[:, s] = lo_s + (hi_s - lo_s) * u.reshape(m, n)[:, s]
    if draw(st.booleans()):  # a joint that does not move
        c = draw(st.integers(0, n - 1))
        Q[:, c] = Q[0, c]
    fv, fa, fj = flags
    v = np.array(draw(st.lists(st.floats(0.3, 4.0), min_size=n, max_size=n))) if fv else None
    a = np.array(draw(st.lists(st.floats(0.5, 20.0), min_size=n, max_size=n))) if fa else None
    j = np.array(draw(st.lists(st.floats(3.0, 2000.0), min_size=n, max_size=n))) if fj else None
    V = np.full(n, np.inf) if v is None else v
    A = np.full(n, np.inf) if a is None else a
    states = None
    if mode == "boundary":
        # inside the limits (half of each finite one), or ±1 where there is none
        sv = np.where(np.isfinite(V), 0.5 * V, 1.0)
        sa = np.where(np.isfinite(A), 0.5 * A, 1.0)
        unit = lambda: np.array(draw(st.lists(st.floats(-1, 1), min_size=n, max_size=n)))  # noqa: E731
        states = (unit() * sv, unit() * sv, unit() * sa, unit() * sa)
    J = np.full(n, np.inf) if j is None else j
    return name, Q, (V, A, J), states


def _times(tr) -> np.ndarray:
    b = tr.breaks
    return np.unique(
        np.concatenate([np.linspace(0.0, tr.duration, 4001), b, 0.5 * (b[1:] + b[:-1])])
    )


def _check(tr, r, Q, lims, states, profile):
    """Independent checks by sampling (not through check_trajectory)."""
    v, a, j = lims
    lim, _ = resolve_limits(r, v_max=v, a_max=a, j_max=j)
    assert np.isfinite(tr.duration) and tr.duration > 0
    t = _times(tr)
    q, qd, qdd = tr.sample(t)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd))
    v0, v1, a0, a1 = states if states is not None else (0.0,) * 4
    T = tr.duration
    # the scale of a position error: the positions, plus what the boundary rates move in T
    scale = 1.0 + np.abs(Q).max() + (np.max(np.abs(v0)) + np.max(np.abs(v1))) * T
    pos_tol = RTOL * scale
    np.testing.assert_allclose(q[0], Q[0], rtol=0, atol=pos_tol, err_msg="start position")
    np.testing.assert_allclose(q[-1], Q[-1], rtol=0, atol=pos_tol, err_msg="goal position")
    # a velocity can step where the acceleration (and jerk) are unlimited, an acceleration
    # where the jerk is: the rates are compared only where the limits make them continuous
    vel_ok = np.isfinite(lim.acceleration) | np.isfinite(lim.jerk)
    acc_ok = np.isfinite(lim.jerk)
    vscale = 1.0 + np.max(np.abs(qd))
    for k, want in ((0, v0), (-1, v1)):
        w = np.broadcast_to(want, qd[k].shape)
        assert np.all(np.abs(qd[k] - w)[vel_ok] <= RTOL * vscale), ("boundary velocity", k)
    if profile in ("jerk", "quintic"):
        ascale = 1.0 + np.max(np.abs(qdd))
        for k, want in ((0, a0), (-1, a1)):
            w = np.broadcast_to(want, qdd[k].shape)
            assert np.all(np.abs(qdd[k] - w)[acc_ok] <= RTOL * ascale), ("boundary accel", k)
    # every finite limit (position, velocity, acceleration, jerk), by sampling
    span = lim.upper - lim.lower
    slack = RTOL * np.where(np.isfinite(span), 1.0 + np.abs(span), 1.0)
    assert np.all(q >= lim.lower - slack) and np.all(q <= lim.upper + slack), "position limit"
    assert np.all(np.abs(qd) <= lim.velocity * (1 + RTOL) + 1e-12), "velocity limit"
    assert np.all(np.abs(qdd) <= lim.acceleration * (1 + RTOL) + 1e-12), "acceleration limit"
    if profile in ("jerk", "quintic"):
        mid = 0.5 * (tr.breaks[1:] + tr.breaks[:-1])
        jk = tr.jerk(np.concatenate([t, mid]))
        assert np.all(np.abs(jk) <= lim.jerk * (1 + RTOL) + 1e-12), "jerk limit"
    # via points, in order: exactly for the profiles that pass through them, within the
    # documented blend distance v²/(2a) for LSPB
    if len(Q) > 2:
        if profile == "trapezoid":
            with np.errstate(invalid="ignore"):  # inf/inf: a joint that holds still
                blend = lim.velocity**2 / (2.0 * lim.acceleration)
            allowed = np.where(np.isfinite(blend), blend, 0.0) + pos_tol
        else:
            allowed = np.full(r.dof, pos_tol)
        dense = np.linspace(0.0, T, 20001)
        qq = tr.position(np.unique(np.concatenate([dense, tr.breaks])))
        k0 = 0
        for m, p in enumerate(Q[1:-1]):
            hit = np.flatnonzero(np.all(np.abs(qq[k0:] - p) <= allowed, axis=1))
            assert hit.size, f"via point {m} not passed"
            k0 += int(hit[0])


def _plan(r, Q, lims, states, profile):
    v, a, j = lims
    kw = dict(v_max=v, a_max=a, j_max=j)
    if states is not None:
        kw.update(v_start=states[0], v_goal=states[1])
        if profile in ("jerk", "quintic"):
            kw.update(a_start=states[2], a_goal=states[3])
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # numpy's, over infinite limits
        if len(Q) == 2:
            return plan_joint(r, Q[0], Q[1], profile, **kw)
        return plan_joint(r, Q, profile=profile, **kw)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize(
    "flags", FLAGS, ids=lambda f: "".join("vaj"[i] if x else "-" for i, x in enumerate(f))
)
@pytest.mark.parametrize("profile", PROFILES)
def test_every_limit_combination(profile, flags, mode):
    if mode == "boundary" and profile == "trapezoid":
        pytest.skip("trapezoid is rest to rest (test_trapezoid_refuses_boundary_states)")

    @SET
    @given(problems(profile, flags, mode))
    def prop(problem):
        name, Q, lims, states = problem
        r = robot(name)
        moving = bool(np.any(Q[1:] != Q[:-1])) or states is not None
        try:
            tr = _plan(r, Q, lims, states, profile)
        except am.LimitError as exc:
            # refused: only for a reason that names a joint, and never when the profile
            # has what it needs for a motion from rest (boundary states may be infeasible
            # within the position range: a LimitError is the honest answer there)
            assert exc.joint in r.joint_names, exc
            assert mode == "boundary" or not _needs_met(profile, *flags) or not moving, exc
            return
        _check(tr, r, Q, lims, states, profile)

    prop()


@pytest.mark.parametrize("name", URDFS)
@pytest.mark.parametrize("profile", PROFILES)
def test_the_urdfs_own_limits(name, profile):
    """The issue's case: a URDF's own limits (velocity only, or none: the PUMA's 0)."""
    r = robot(name)
    lim, _ = resolve_limits(r)
    q0 = np.clip(np.zeros(r.dof), lim.lower, lim.upper)
    q1 = np.clip(q0 + 0.4, lim.lower, lim.upper)
    lims = (lim.velocity, lim.acceleration, lim.jerk)
    flags = tuple(bool(np.all(np.isfinite(x))) for x in lims)
    try:
        tr = _plan(r, np.stack([q0, q1]), lims, None, profile)
    except am.LimitError as exc:
        assert not _needs_met(profile, *flags), exc
        assert exc.joint in r.joint_names and exc.quantity in ("velocity", "acceleration")
        return
    assert _needs_met(profile, *flags)
    _check(tr, r, np.stack([q0, q1]), lims, None, profile)
    # it moves: the peak speed is a real fraction of the limit-bound one
    assert np.max(np.abs(tr.velocity(_times(tr)))) > 0.1


def test_trapezoid_refuses_boundary_states():
    r = robot("ur5.urdf")
    with pytest.raises(am.InputError):
        plan_joint(r, np.zeros(6), np.full(6, 0.3), "trapezoid", v_start=np.full(6, 0.1))


def test_puma560_urdf_velocity_zero_is_a_clear_limit_error():
    """velocity="0" (the bundled PUMA, as upstream): no duration=inf, no RuckigError."""
    r = robot("puma560.urdf")
    assert np.all(np.isinf(r.velocity_limits))  # 0 reads as "not given"
    for profile in PROFILES:
        with pytest.raises(am.LimitError) as ei:
            _plan(r, np.stack([np.zeros(6), np.full(6, 0.3)]), (None, None, None), None, profile)
        assert ei.value.joint == r.joint_names[0] and "limit" in str(ei.value)


@pytest.mark.parametrize("sync", ["time", "phase"])
@pytest.mark.parametrize("profile", PROFILES)
def test_extreme_distances_every_limit_mix(profile, sync):
    """Subnormal to large moves under every limit mix: the goal, or a LimitError; no warning."""
    r = robot("ur5.urdf")
    for D, flags in itertools.product([5e-324, 1e-300, 1e-200, 1e-15, 1e-9, 1.0, 6.0], FLAGS):
        v, a, j = (
            np.full(6, x if f else np.inf) for x, f in zip((2.0, 5.0, 50.0), flags, strict=True)
        )
        q0 = np.full(6, 0.1)
        q1 = q0.copy()
        q1[0] += D
        q1[2] -= D / 2
        kw = dict(v_max=v, a_max=a, j_max=j)
        if profile in ("trapezoid", "jerk"):
            kw["sync"] = sync
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            try:
                tr = plan_joint(r, q0, q1, profile, **kw)
            except am.LimitError as exc:
                assert not _needs_met(profile, *flags), (D, flags, exc)
                continue
        assert np.isfinite(tr.duration), (D, flags)
        # the end to rounding: a few ulp of the positions (Horner over a handful of terms)
        tol = 8 * np.finfo(float).eps * (1.0 + np.abs(q1).max())
        np.testing.assert_allclose(tr.position(tr.duration), q1, rtol=0, atol=tol,
                                   err_msg=f"{D} {flags}")  # fmt: skip
