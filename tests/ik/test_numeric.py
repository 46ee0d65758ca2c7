import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import armature as am
from armature.ik import IKBatchResult, IKResult, ik
from armature.kinematics import fk

from .conftest import n_samples

NUMERIC = ["panda", "ur5", "iiwa14_urdf"]


def _rot_angle(Ra, Rb):
    c = (np.einsum("nij,nij->n", Ra, Rb) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def _check_successes(robot, res, Ts, tol=1e-6):
    """Every reported success is one: FK within tol in position and rotation, strictly
    inside the limits, and its reported errors are what FK gives."""
    ok = res.success
    assert np.isfinite(res.q).all()
    Q = res.q[ok]
    E = fk(robot, Q)
    ep = np.linalg.norm(E[:, :3, 3] - Ts[ok, :3, 3], axis=1)
    er = _rot_angle(E[:, :3, :3], Ts[ok, :3, :3])
    assert ep.max(initial=0) <= tol and er.max(initial=0) <= tol + 1e-8  # arccos near 1
    assert np.allclose(res.position_error[ok], ep, atol=1e-12)
    assert ((Q > robot.lower) & (Q < robot.upper)).all()  # strictly inside


@pytest.mark.parametrize("name", NUMERIC)
def test_success_rate_random_reachable(models, name):
    robot = models(name)
    N = n_samples(1000)
    Q = robot.random_q(N, seed=42)
    Ts = fk(robot, Q)
    res = ik(robot, Ts, solver="numeric")
    assert isinstance(res, IKBatchResult)
    bad = np.flatnonzero(~res.success)
    assert res.success_rate >= 0.999, (name, res.success_rate, Q[bad[:3]].tolist())
    _check_successes(robot, res, Ts)


@pytest.mark.parametrize("start", ["fixed", "random per target"])
@pytest.mark.parametrize("name", NUMERIC)
def test_success_from_a_given_start(models, name, start):
    robot = models(name)
    N = n_samples(1000)
    Ts = fk(robot, robot.random_q(N, seed=3))
    q0 = robot.random_q(seed=9) if start == "fixed" else robot.random_q(N, seed=14)
    res = ik(robot, Ts, q0, solver="numeric")
    assert res.success_rate >= 0.999
    _check_successes(robot, res, Ts)


@pytest.mark.parametrize("name", NUMERIC)
def test_unreachable_is_a_result(models, name):
    robot = models(name)
    N = n_samples(1000)
    Ts = fk(robot, robot.random_q(N, seed=4))
    p = Ts[:, :3, 3]
    Ts[:, :3, 3] = 3.0 * p / np.linalg.norm(p, axis=1, keepdims=True)  # 3 m away: beyond reach
    q0 = np.ascontiguousarray(np.broadcast_to(robot.random_q(seed=1), (N, robot.dof)))
    q0.setflags(write=True)
    keep = q0.copy()
    res = ik(robot, Ts, q0, solver="numeric", max_restarts=5)
    assert not res.success.any()
    assert np.isfinite(res.q).all() and np.isfinite(res.position_error).all()
    assert np.isfinite(res.rotation_error).all()
    assert all(r and r != "converged" for r in res.reason)
    assert np.array_equal(q0, keep)
    assert robot.within_limits(res.q).all()


def test_single_result_and_raise(models):
    robot = models("panda")
    T = fk(robot, robot.random_q(seed=1))
    q0 = robot.random_q(seed=2)
    keep = q0.copy()
    r = ik(robot, T, q0)
    assert isinstance(r, IKResult) and r.success and r.solver == "numeric"
    assert np.array_equal(q0, keep)
    T_far = T.copy()
    T_far[:3, 3] = [5.0, 0, 0]
    bad = ik(robot, T_far, q0, max_restarts=2)
    assert not bad.success and bad.reason
    with pytest.raises(am.UnreachableError) as ei:
        bad.raise_if_failed()
    assert ei.value.result is bad


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_deterministic(models, name):
    robot = models(name)
    Ts = fk(robot, robot.random_q(50, seed=8))
    a = ik(robot, Ts, solver="numeric", seed=3)
    b = ik(robot, Ts, solver="numeric", seed=3)
    assert np.array_equal(a.q, b.q)
    # a batch seeds the restarts of its target i by seed + 7919 i (as lm_batch does)
    c = ik(robot, Ts[5], solver="numeric", seed=3 + 7919 * 5)
    assert np.array_equal(c.q, a.q[5])


def test_bounded_step_at_singularity(models):
    robot = models("ur5")
    q_sing = np.zeros(6)  # UR5 at zero: wrist and shoulder singular
    T = fk(robot, q_sing)
    T[:3, 3] += [0.0, 0.0, 0.05]
    r = ik(robot, T, q_sing, solver="numeric", max_iter=1, max_restarts=0, max_step=0.2)
    assert np.isfinite(r.q).all()
    assert np.abs(r.q - q_sing).max() <= 0.2 + 1e-12


@pytest.mark.parametrize("dz", [0.05, 1e-3])
def test_damping_bounds_the_step_at_singularity(models, dz):
    """With the step clamp out of the way, the damping alone keeps the first step
    bounded at a singular pose (an undamped pseudo-inverse step would blow up)."""
    robot = models("ur5")
    q_sing = np.zeros(6)
    T = fk(robot, q_sing)
    T[:3, 3] += [0.0, dz, dz]  # partly along a direction the singular arm cannot move
    r = ik(robot, T, q_sing, solver="numeric", max_iter=1, max_restarts=0, max_step=1e6)
    assert np.isfinite(r.q).all()
    assert np.abs(r.q - q_sing).max() <= 2.0


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_iterates_stay_inside_the_limits(models, name):
    """Stopped after k iterations, the solver's q is strictly inside the limits: the limits
    are respected on the way (active set), not clipped at the end."""
    robot = models(name)
    q0 = robot.lower + 0.02 * (robot.upper - robot.lower)  # start near the lower limits
    Ts = fk(robot, robot.random_q(30, seed=31))
    for k in (1, 2, 3, 5, 8):
        res = ik(robot, Ts, q0, solver="numeric", max_iter=k, max_restarts=0)
        assert ((res.q > robot.lower) & (res.q < robot.upper)).all(), k


def test_position_only_mask(models):
    robot = models("panda")
    q = robot.random_q(seed=11)
    T = fk(robot, q)
    T2 = T.copy()
    T2[:3, :3] = np.eye(3)  # orientation ignored
    r = ik(robot, T2, mask=[1, 1, 1, 0, 0, 0])
    assert r.success
    assert np.linalg.norm(fk(robot, r.q)[:3, 3] - T[:3, 3]) <= 1e-6


def _yaw_free_error(E, T):
    """(position error, rotation error about world x and y) of pose E against T."""
    w = am.spatial.so3_log(T[:3, :3] @ E[:3, :3].T)  # world-frame rotation vector
    return np.linalg.norm(E[:3, 3] - T[:3, 3]), np.hypot(w[0], w[1])


def test_free_yaw_mask(models):
    robot = models("ur5")
    T = fk(robot, robot.random_q(seed=12))
    c, s = np.cos(0.7), np.sin(0.7)
    T2 = T.copy()
    T2[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ T[:3, :3]
    for target in (T, T2):  # the same target, and one yawed about world z
        r = ik(robot, target, mask=[1, 1, 1, 1, 1, 0])
        assert r.success and r.solver == "numeric"
        ep, exy = _yaw_free_error(fk(robot, r.q), target)
        assert ep <= 1e-6 and exy <= 1e-5


def test_five_dof_arm_with_a_mask():
    """A 5-DOF arm (the PUMA without its last joint) meets position and the rotation about
    world x and y; the full 6-DOF target of a yawed pose is reported as a failure."""
    tab = am.models.puma560_dh()
    arm = am.Robot.from_dh(am.DH.modified(tab.rows[:5], name="puma5"))
    assert arm.dof == 5
    q = np.array([0.3, -0.4, 0.5, 0.2, 0.7])
    T = fk(arm, q)
    r = ik(arm, T, np.zeros(5), mask=[1, 1, 1, 1, 1, 0])
    assert r.success
    ep, exy = _yaw_free_error(fk(arm, r.q), T)
    assert ep <= 1e-6 and exy <= 1e-5
    c, s = np.cos(0.7), np.sin(0.7)
    T2 = T.copy()
    T2[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ T[:3, :3]
    full = ik(arm, T2, np.zeros(5), max_restarts=5)  # 6 constraints, 5 joints
    assert not full.success and full.reason and np.isfinite(full.q).all()
    yaw_free = ik(arm, T2, np.zeros(5), mask=[1, 1, 1, 1, 1, 0])
    assert yaw_free.success


def test_continuous_joints_wrapped():
    robot = am.models.planar3r(1.0, 0.8, 0.3)
    T = fk(robot, np.array([2.0, -1.0, 0.5]))
    r = ik(robot, T, np.array([30.0, -20.0, 10.0]), solver="numeric")
    assert r.success and np.abs(r.q).max() <= np.pi


class _Clock:
    """A perf_counter that advances ``step`` seconds per reading (no real time involved)."""

    def __init__(self, step: float) -> None:
        self.t, self.step, self.reads = 0.0, step, 0

    def perf_counter(self) -> float:
        self.reads += 1
        self.t += self.step
        return self.t - self.step


@pytest.mark.parametrize(("budget", "chunks"), [(0.0, 1), (0.015, 2), (0.035, 4), (0.5, 50)])
def test_time_budget_restarts_until_the_clock_says_it_is_spent(models, monkeypatch, budget, chunks):
    """The budget, not the machine's speed, decides (issue 18: this asserted ">= 4 attempts
    within 20 ms"): restarts run in chunks of 4 until the clock passes the budget, at
    least one chunk, and past max_restarts (100) when the budget allows."""
    from armature.ik import _numeric

    robot = models("panda")
    T = fk(robot, robot.random_q(seed=2))
    T[:3, 3] = [3.0, 0, 0]  # out of reach: every start fails
    clock = _Clock(0.01)
    monkeypatch.setattr(_numeric, "time", clock)
    r = ik(robot, T, time_budget=budget)
    assert not r.success
    assert r.attempts == 4 * chunks and clock.reads == chunks + 1
    assert r.attempts <= r.iterations <= 50 * r.attempts  # iterations of every chunk summed


@pytest.mark.parametrize("name", ["panda_urdf", "iiwa14_urdf"])
def test_nullspace_goals(models, name):
    """Redundancy resolution: the self-motion toward q0 ends nearer q0, the one away from
    the limits farther from them, and neither costs a solution or the tolerance."""
    robot = models(name)
    N = n_samples(200)
    lo, hi = robot.lower, robot.upper
    Ts = fk(robot, robot.random_q(N, seed=41))
    q0 = robot.random_q(seed=42)
    base = ik(robot, Ts, q0, solver="numeric")
    near = ik(robot, Ts, q0, solver="numeric", nullspace=0.5)
    away = ik(robot, Ts, q0, solver="numeric", nullspace=0.5, nullspace_goal="limits")
    for res in (base, near, away):
        assert res.success_rate >= 0.995
        _check_successes(robot, res, Ts)
    both = base.success & near.success & away.success

    def dist(res):
        return np.linalg.norm(res.q[both] - q0, axis=1)

    def margin(res):
        Q = res.q[both]
        return (np.minimum(Q - lo, hi - Q) / (hi - lo)).min(axis=1)

    assert dist(near).mean() < 0.97 * dist(base).mean()
    assert (dist(near) <= dist(base) + 1e-9).mean() >= 0.95  # each step is kept only if nearer
    assert margin(away).mean() > 1.2 * margin(base).mean()
    with pytest.raises(am.InputError):
        ik(robot, Ts[0], q0, nullspace=0.5, nullspace_goal="middle")


def test_closed_form_path(models):
    robot = models("puma560")
    q = np.array([0.2, 0.5, -0.9, 0.4, 0.6, -0.3])
    r = ik(robot, fk(robot, q), q)
    assert r.solver == "closed-form" and np.allclose(r.q, q) and r.config is not None
    B = ik(robot, fk(robot, robot.random_q(20, seed=1)))
    assert B.solver == "closed-form" and B.success.all()


def test_bad_inputs(models):
    robot = models("panda")
    with pytest.raises(am.InputError):
        ik(robot, np.eye(3))
    with pytest.raises(am.InputError):
        ik(robot, np.eye(4), np.zeros(3))
    with pytest.raises(am.InputError):
        ik(robot, np.eye(4), mask=[1, 1])
    with pytest.raises(am.InputError):
        ik(robot, np.full((4, 4), np.nan))


_UR5 = am.models.ur5()
_PANDA = am.models.panda()


def _q_strategy(robot):
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return arrays(np.float64, robot.dof, elements=st.floats(0, 1)).map(lambda u: lo + u * (hi - lo))


@settings(max_examples=50, deadline=None, derandomize=True)
@given(_q_strategy(_UR5))
def test_property_closed_form_fk_of_ik(q):
    T = fk(_UR5, q)
    r = ik(_UR5, T, q)
    assert r.success
    assert np.abs(fk(_UR5, r.q) - T).max() < 1e-9


@settings(max_examples=50, deadline=None, derandomize=True)
@given(_q_strategy(_PANDA))
def test_property_numeric_fk_of_ik(q):
    T = fk(_PANDA, q)
    r = ik(_PANDA, T)
    assert r.success
    E = fk(_PANDA, r.q)
    assert np.linalg.norm(E[:3, 3] - T[:3, 3]) <= 1e-6
