"""plan_path and plan_motion: free, exact at the ends, within the limits, seeded, bounded."""

from __future__ import annotations

import time

import numpy as np
import pytest

import armature as am
from armature.collision import PathResult, plan_motion, plan_path


def _wall_scene() -> tuple[am.Scene, np.ndarray, np.ndarray]:
    robot = am.models.panda_urdf()
    scene = am.Scene(robot)
    T = np.eye(4)
    T[:3, 3] = [0.45, 0.0, 0.25]
    scene.add_box("wall", (0.3, 0.05, 0.5), T)
    qa = np.array([-0.8, 0.6, 0.0, -1.8, 0.0, 2.4, 0.8])
    qb = np.array([0.8, 0.6, 0.0, -1.8, 0.0, 2.4, 0.8])
    return scene, qa, qb


@pytest.fixture(scope="module")
def wall() -> tuple[am.Scene, np.ndarray, np.ndarray]:
    return _wall_scene()


def test_a_blocked_line_is_planned_around_free_and_exact_at_both_ends(wall) -> None:
    scene, qa, qb = wall
    assert scene.check_path(np.vstack([qa, qb]), 0.01) is not None  # the line is blocked
    for seed in range(3):
        res = plan_path(scene, qa, qb, timeout=5.0, seed=seed)
        assert isinstance(res, PathResult) and res.success and bool(res), res.reason
        assert res.reason == ""
        np.testing.assert_array_equal(res.q[0], qa)
        np.testing.assert_array_equal(res.q[-1], qb)
        assert len(res.q) >= 3  # not the blocked line
        # free at the planner's own edge sampling, and within the joint limits
        assert scene.check_path(res.q, 0.01) is None
        r = scene.robot
        assert np.all(res.q >= r.lower) and np.all(res.q <= r.upper)
        assert res.length == pytest.approx(np.linalg.norm(np.diff(res.q, axis=0), axis=1).sum())
        assert res.checks > 0


def test_the_same_seed_gives_the_same_path(wall) -> None:
    scene, qa, qb = wall
    a = plan_path(scene, qa, qb, timeout=5.0, seed=7)
    b = plan_path(scene, qa, qb, timeout=5.0, seed=7)
    assert a.success and b.success
    np.testing.assert_array_equal(a.q, b.q)


def test_read_only_ends_plan_as_writable_ones_do(wall) -> None:
    # the kernels get writable copies (numba would type a read-only array apart and compile
    # the planner a second time); the answer is the same
    from armature.collision._planning import _in_limits

    scene, q0, q1 = wall
    r0, r1 = q0.copy(), q1.copy()
    r0.flags.writeable = r1.flags.writeable = False
    assert _in_limits(scene, r0, "q_start").flags.writeable
    a = am.plan_path(scene, q0, q1, seed=3)
    b = am.plan_path(scene, r0, r1, seed=3)
    assert a.success and b.success and np.array_equal(a.q, b.q)
    Q = np.ascontiguousarray(b.q)
    Q.flags.writeable = False
    assert scene.check_path(Q, continuous=True) is None


def test_a_free_line_is_the_path(wall) -> None:
    scene, qa, _ = wall
    qc = qa + np.array([0.1, 0, 0, 0, 0, 0, 0])
    res = plan_path(scene, qa, qc)
    assert res.success
    np.testing.assert_array_equal(res.q, np.vstack([qa, qc]))


def test_a_start_in_collision_is_an_answer_naming_the_pair(wall) -> None:
    scene, _, qb = wall
    robot = scene.robot
    bad = np.array([0.0, 0.6, 0.0, -1.8, 0.0, 2.4, 0.8])  # reaching into the wall
    assert scene.in_collision(bad)
    res = plan_path(scene, bad, qb)
    assert not res.success and res.q.shape == (0, robot.dof)
    assert res.reason.startswith("start in collision: ")
    assert "wall" in res.reason
    with pytest.raises(am.CollisionError) as e:
        plan_motion(scene, bad, qb)
    assert "wall" in (e.value.a, e.value.b)


def test_a_tiny_budget_is_kept_and_answered_as_a_timeout(wall) -> None:
    scene, qa, qb = wall
    res = plan_path(scene, qa, qb, timeout=0.5, seed=0)  # warm: the kernels are loaded
    t = time.perf_counter()
    res = plan_path(scene, qa, qb, timeout=1e-4, seed=0)
    took = time.perf_counter() - t
    # one chunk (about 5 ms of checks) and the greedy pass may end past the budget
    assert took < 0.25, took
    if not res.success:
        assert res.reason == "timeout" and res.q.shape == (0, scene.robot.dof)
    else:  # pragma: no cover - a first chunk that happens to connect
        assert scene.check_path(res.q, 0.01) is None


def test_bad_input_is_our_error(wall) -> None:
    scene, qa, qb = wall
    with pytest.raises(am.InputError, match="q_goal"):
        plan_path(scene, qa, qb[:3])
    outside = qb.copy()
    outside[0] = scene.robot.upper[0] + 0.1
    with pytest.raises(am.InputError, match="outside"):
        plan_path(scene, qa, outside)
    with pytest.raises(am.InputError, match="timeout"):
        plan_path(scene, qa, qb, timeout=0.0)
    with pytest.raises(am.InputError, match="resolution"):
        plan_path(scene, qa, qb, resolution=-1.0)
    with pytest.raises(am.InputError, match="bounds"):
        plan_path(scene, qa, qb, bounds=(np.ones(7), np.zeros(7)))
    # None once meant the default; taken as falsy it would silently sample the edges
    with pytest.raises(am.InputError, match="continuous"):
        plan_path(scene, qa, qb, continuous=None)  # type: ignore[arg-type]
    with pytest.raises(am.InputError, match="continuous"):
        scene.check_path(np.array([qa, qb]), continuous=None)  # type: ignore[arg-type]


def test_plan_motion_is_free_timed_within_the_limits_and_ends_at_the_goal(wall) -> None:
    scene, qa, qb = wall
    traj = plan_motion(scene, qa, qb, profile="jerk")
    t = np.linspace(0.0, traj.duration, 2000)
    q, qd, qdd = traj.sample(t)
    np.testing.assert_allclose(q[0], qa, atol=1e-12)
    np.testing.assert_allclose(q[-1], qb, atol=1e-12)
    assert not np.any(scene.in_collision(q))
    r = scene.robot
    assert np.all(np.abs(qd) <= r.velocity_limits * (1 + 1e-9))
    assert np.all(q >= r.lower - 1e-12) and np.all(q <= r.upper + 1e-12)
    am.trajectory.check_trajectory(traj, am.trajectory.resolve_limits(r)[0])


@pytest.mark.parametrize("continuous", [False, True])
def test_a_stall_before_the_first_check_does_not_starve_the_budget(
    wall, monkeypatch, continuous
) -> None:
    """The budget is set from the checks' own rate, not from wall time the plan lost.

    A loaded machine (or a first call that loads kernels) can stall the probe: a rate from
    the time since the plan began would keep every later budget at its floor, each RRT
    iteration cut short and undone, and the plan would time out with time to spare.
    """
    import armature.collision._planning as P

    scene, qa, qb = wall
    assert plan_path(scene, qa, qb, timeout=5.0, seed=0, continuous=continuous).success
    probe = P._check_rate

    def stalled(*args, **kwargs):
        rate = probe(*args, **kwargs)
        time.sleep(1.0)
        return rate / 1000.0  # a probe that ran under a stall

    monkeypatch.setattr(P, "_check_rate", stalled)
    scene._packed().plan_rate = 0.0  # no rate measured yet: the probe sets the budget
    res = plan_path(scene, qa, qb, timeout=3.0, seed=0, continuous=continuous)
    assert res.success, res.reason
    assert scene.check_path(res.q, 0.01) is None


def test_the_time_is_the_whole_calls_and_a_plan_reuses_the_last_plans_rate(
    wall, monkeypatch
) -> None:
    """``PathResult.time`` counts the set-up (the ends' checks, the rate probe), not only
    the search; a plan takes its budget's rate from the last plan of the same scene."""
    import armature.collision._planning as P

    scene, qa, qb = wall
    assert plan_path(scene, qa, qb, timeout=5.0, seed=0).success
    assert scene._packed().plan_rate > 0.0
    probe = P._check_rate

    def slow(*args, **kwargs):
        time.sleep(0.05)
        return probe(*args, **kwargs)

    monkeypatch.setattr(P, "_check_rate", slow)
    scene._packed().plan_rate = 0.0
    res = plan_path(scene, qa, qb, timeout=5.0, seed=0)
    assert res.success and res.time >= 0.05, res.time

    def never(*args, **kwargs):
        raise AssertionError("the probe ran although a rate was measured")

    monkeypatch.setattr(P, "_check_rate", never)
    again = plan_path(scene, qa, qb, timeout=5.0, seed=0)
    assert again.success and np.array_equal(again.q, res.q)


@pytest.mark.parametrize(
    "case", ["nan start", "inf goal", "just outside", "short", "nan bounds", "text"]
)
def test_the_one_comparison_validation_still_names_each_fault(wall, case) -> None:
    """The ends and bounds are validated by one comparison each (a NaN fails it): every
    fault it lets through to the named checks is still an InputError naming its argument."""
    scene, qa, qb = wall
    r = scene.robot
    bounds = None
    a, b = qa.copy(), qb.copy()
    if case == "nan start":
        a[2] = np.nan
        match = "q_start"
    elif case == "inf goal":
        b[0] = np.inf
        match = "q_goal"
    elif case == "just outside":
        b[3] = r.upper[3] + 1e-9
        match = "outside"
    elif case == "short":
        a = a[:-1]
        match = "q_start"
    elif case == "nan bounds":
        bounds = (np.full(r.dof, np.nan), r.upper)
        match = "bounds"
    else:
        a = "not a configuration"  # type: ignore[assignment]
        match = "q_start"
    with pytest.raises(am.InputError, match=match):
        plan_path(scene, a, b, bounds=bounds)
    # and a list is taken as the array it spells
    assert np.array_equal(plan_path(scene, list(qa), list(qb), seed=0).q,
                          plan_path(scene, qa, qb, seed=0).q)  # fmt: skip
