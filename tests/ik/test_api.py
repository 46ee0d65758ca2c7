"""ik's one explicit way: solver choice, options a solver does not use, one result type."""

import dataclasses
import gc

import numpy as np
import pytest

import armature as am
from armature.ik import IKBatchResult, IKResult, IKStatus, ik, ik_all
from armature.kinematics import fk

Q_PUMA = np.array([0.3, -0.5, 0.7, 0.2, 0.4, 0.1])


def test_solver_names(models):
    """'closed' and its old spelling 'closed-form' are the same solver; others are refused."""
    robot = models("puma560")
    T = fk(robot, Q_PUMA)
    a = ik(robot, T, Q_PUMA, solver="closed")
    b = ik(robot, T, Q_PUMA, solver="closed-form")
    c = ik(robot, T, Q_PUMA)
    for r in (a, b, c):
        assert r.solver == "closed-form" and r.status is IKStatus.SOLVED
        np.testing.assert_array_equal(r.q, a.q)
    with pytest.raises(am.InputError, match="solver"):
        ik(robot, T, solver="analytic")
    with pytest.raises(am.UnreachableError, match="closed form"):
        ik(models("panda"), fk(models("panda"), np.zeros(7)), solver="closed")


@pytest.mark.parametrize(
    ("kw", "named"),
    [
        ({"solver": "closed", "max_iter": 10}, "max_iter"),
        ({"solver": "closed", "seed": 1, "nullspace": 0.5}, "seed, nullspace"),
        ({"solver": "closed", "time_budget": 0.1}, "time_budget"),
        ({"config": "run", "max_restarts": 3}, "max_restarts"),
        ({"config": "run", "solver": "numeric"}, "config"),
        ({"config": "run", "mask": [1, 1, 1, 0, 0, 0]}, "config"),
    ],
)
def test_unused_options_raise(models, kw, named):
    """An option the chosen solver does not use raises, naming it, instead of being ignored."""
    robot = models("puma560")
    T = fk(robot, Q_PUMA)
    with pytest.raises(am.InputError) as ei:
        ik(robot, T, Q_PUMA, **kw)
    assert ei.value.argument == named, ei.value


def test_config_on_a_numeric_robot_raises(models):
    robot = models("panda")
    T = fk(robot, robot.random_q(seed=1))
    with pytest.raises(am.InputError, match="config"):
        ik(robot, T, config="run")


def test_numeric_options_with_auto_reach_the_fallback(models):
    """With solver='auto' the numeric options are used (by the fallback): no error."""
    robot = models("puma560")
    T = fk(robot, Q_PUMA)
    r = ik(robot, T, Q_PUMA, max_restarts=0, nullspace=0.0, seed=3, max_iter=5)
    assert r.status is IKStatus.SOLVED and r.solver == "closed-form"


@pytest.mark.parametrize("name", ["puma560", "panda"])
def test_mask_of_ones_is_no_mask(models, name):
    """mask=np.ones(6) gives exactly the result of no mask (the closed form included)."""
    robot = models(name)
    q = robot.random_q(seed=3)
    T = fk(robot, q)
    q0 = robot.random_q(seed=4)
    a = ik(robot, T, q0)
    b = ik(robot, T, q0, mask=np.ones(6))
    assert (a.status, a.solver, a.reason, a.iterations) == (b.status, b.solver, b.reason,
                                                            b.iterations)  # fmt: skip
    np.testing.assert_array_equal(a.q, b.q)
    Ts = np.stack([T, fk(robot, q0)])
    A, B = ik(robot, Ts, q0), ik(robot, Ts, q0, mask=[1.0] * 6)
    np.testing.assert_array_equal(A.q, B.q)
    assert A.status == B.status and A.solver == B.solver


def test_one_result_type(models):
    """A single call, an item of a batch and an item of ik_all are the same frozen type."""
    robot = models("puma560")
    T = fk(robot, Q_PUMA)
    r = ik(robot, T, Q_PUMA)
    B = ik(robot, np.stack([T, T]), Q_PUMA)
    S = ik_all(robot, T, Q_PUMA)
    assert isinstance(B, IKBatchResult) and B.status == (IKStatus.SOLVED,) * 2
    items = [r, B[0], S[0], next(iter(S))]
    for x in items:
        assert type(x) is IKResult and x.status is IKStatus.SOLVED and x.success
        assert not x.q.flags.writeable
        np.testing.assert_allclose(fk(robot, x.q), T, atol=1e-9)
    np.testing.assert_array_equal(r.q, B[0].q)
    np.testing.assert_array_equal(S[0].q, S.q[0])
    assert S[0].config == S.config[0] and len(list(S)) == len(S)
    with pytest.raises(IndexError):
        S[len(S)]
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.q = np.zeros(6)  # type: ignore[misc]
    with pytest.raises(TypeError, match="success"):
        bool(r)  # the old tuple was truthy on success: ambiguous now, not silently True
    assert {f.name for f in dataclasses.fields(IKResult)} >= {"q", "status", "reason", "solver"}


def test_statuses(models):
    """Each way an IK call ends has its status, the same in a batch as alone."""
    puma, panda = models("puma560"), models("panda")
    far = np.eye(4)
    far[:3, 3] = [5.0, 0.0, 0.0]
    assert ik(puma, far).status is IKStatus.UNREACHABLE
    assert ik_all(puma, far).status is IKStatus.UNREACHABLE
    r = ik(panda, far, max_restarts=1)
    assert r.status in (IKStatus.BUDGET, IKStatus.LIMITS) and not r.success
    assert r.reason.startswith("did not converge")
    q = Q_PUMA.copy()
    q[4] = 0.0  # wrist singular
    Tq = fk(puma, q)
    assert ik(puma, Tq, q).status is IKStatus.SINGULAR
    # a configuration the target has no solution for (the PUMA's left and right arms
    # both reach it; ask for a word of the other slot vocabulary's pair that S lacks)
    # a target whose solutions do not cover every configuration (the joint limits drop
    # some): found among seeded samples, so the branch is always exercised
    every = [(a, e, w) for a in ("left", "right") for e in ("above", "below")
             for w in ("noflip", "flip")]  # fmt: skip
    limited = models("puma560_urdf")  # the URDF's position limits
    rng = np.random.default_rng(0)
    for _ in range(200):
        qs = rng.uniform(np.maximum(limited.lower, -np.pi), np.minimum(limited.upper, np.pi))
        S = ik_all(limited, fk(limited, qs), qs)
        missing = [c for c in every if c not in set(S.config)]
        if len(S.config) and missing:
            break
    assert missing, "no seeded target lacked a configuration"
    c = ik(limited, fk(limited, qs), qs, config=",".join(missing[0]))
    assert c.status is IKStatus.CONFIG and "available" in c.reason
    assert ik(puma, far, config="run").status is IKStatus.UNREACHABLE
    B = ik(puma, np.stack([far, Tq]), q)
    assert B.status == (IKStatus.UNREACHABLE, IKStatus.SINGULAR)
    assert [B[i].status for i in range(2)] == list(B.status)


def test_planar_labels_use_the_elbow_words():
    """The planar 3R arm says above/below for the elbow, as the 6R solvers do, one each.

    Regression: the label tested the sign of the unwrapped root (phi + d may exceed π),
    so both elbows could be called "down".
    """
    robot = am.models.planar3r(1.0, 0.8, 0.3)
    for q in np.random.default_rng(7).uniform(-np.pi, np.pi, (50, 3)):
        S = ik_all(robot, fk(robot, q), q)
        if abs(np.sin(q[1])) < 1e-6:
            continue
        assert sorted(S.config) == [("above",), ("below",)], q.tolist()
        mine = S.config[0]  # nearest q: q itself
        assert mine == (("below",) if np.sin(q[1]) > 0 else ("above",)), q.tolist()


def test_solvers_live_with_their_robot():
    """Derived solvers are held by each robot: a new robot at a reused id gets its own.

    Regression: module caches keyed by id(robot) could hand a new robot (same id after
    garbage collection) the solver of a dead one.
    """
    q = np.array([0.1, 0.2, 0.3])
    solvers = []
    for k in range(6):
        robot = am.models.planar3r(1.0 + 0.1 * k, 0.8, 0.3)
        T = fk(robot, q)
        S = ik_all(robot, T, q)
        assert np.abs(fk(robot, np.asarray(S.q)) - T).max() < 1e-9, k
        r = ik(robot, T, q)
        assert r.success and np.abs(fk(robot, r.q) - T).max() < 1e-6, k
        # the solver is the robot's own (no cache keyed by id), built for its lengths
        solver = robot.derived("ik.closed", lambda r: None)
        assert solver is not None and all(solver is not s for s in solvers)
        solvers.append(solver)
        del robot, S, r
        gc.collect()
    puma = am.models.puma560()
    T = fk(puma, Q_PUMA)
    ik(puma, T, Q_PUMA)
    assert puma.derived("ik.closed", lambda r: None).solver is not None


def test_seed_must_fit_the_option_record(models):
    """The kernels' option record holds the seed as a float64: beyond 2**53 it is refused."""
    robot = models("panda")
    T = fk(robot, robot.random_q(seed=1))
    for bad in (2**53, 0.5, "1"):
        with pytest.raises(am.InputError) as ei:
            ik(robot, T, seed=bad)  # type: ignore[arg-type]
        assert ei.value.argument == "seed"
    a = ik(robot, T, seed=2**53 - 1, max_restarts=2)
    b = ik(robot, T, seed=np.int64(2**53 - 1), max_restarts=2)
    np.testing.assert_array_equal(a.q, b.q)
