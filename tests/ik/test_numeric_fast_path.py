"""The numeric fast paths of ``ik`` for one target and a few (their checks in the kernel).

A float64 (4, 4) target takes ``_lm_fast``, up to 10 float64 (N, 4, 4) targets take
``_lm_few``; the same targets as nested lists take the general path (its Python checks,
then the same kernel). The two must agree bit for bit, every success must be one by FK,
and bad input must raise the general path's errors.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import armature as am
from armature.ik import ik
from armature.kinematics import fk

_PANDA = am.models.panda()
_UR5 = am.models.ur5()


def _q(robot):
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return arrays(np.float64, robot.dof, elements=st.floats(0, 1)).map(lambda u: lo + u * (hi - lo))


def _same(a, b):
    assert np.array_equal(a.q, b.q)
    assert (a.status, a.iterations, a.attempts, a.reason, a.solver) == (
        b.status, b.iterations, b.attempts, b.reason, b.solver,
    )  # fmt: skip
    assert (a.position_error, a.rotation_error) == (b.position_error, b.rotation_error)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(_q(_PANDA), _q(_PANDA), st.sampled_from(["auto", "numeric"]))
def test_fast_path_is_the_general_path_and_fk_meets_the_target(q, q0, solver):
    T = fk(_PANDA, q)
    r = ik(_PANDA, T, q0, solver=solver)  # fast path
    _same(r, ik(_PANDA, T.tolist(), q0.tolist(), solver=solver))  # general path
    assert r.success and r.solver == "numeric" and not r.q.flags.writeable
    E = fk(_PANDA, r.q)
    assert np.linalg.norm(E[:3, 3] - T[:3, 3]) <= 1e-6
    w = am.spatial.so3_log(T[:3, :3] @ E[:3, :3].T)
    assert np.linalg.norm(w) <= 1e-6 + 1e-8
    assert ((r.q > _PANDA.lower) & (r.q < _PANDA.upper)).all()
    assert abs(r.position_error - np.linalg.norm(E[:3, 3] - T[:3, 3])) <= 1e-12


@settings(max_examples=10, deadline=None, derandomize=True)
@given(_q(_UR5), st.integers(0, 3), st.integers(-(2**40), 2**40), st.sampled_from([0.0, 0.5]))
def test_fast_path_with_options(q, restarts, seed, nullspace):
    T = fk(_UR5, q)
    T[:3, 3] += 0.01  # not the start's own pose
    kw = {"max_restarts": restarts, "seed": seed, "max_iter": 20, "nullspace": nullspace}
    r = ik(_UR5, T, solver="numeric", **kw)
    _same(r, ik(_UR5, T.tolist(), solver="numeric", **kw))
    if r.success:
        assert np.abs(fk(_UR5, r.q)[:3, 3] - T[:3, 3]).max() <= 1e-6
    assert np.all((r.q >= _UR5.lower) & (r.q <= _UR5.upper))


def _same_batch(a, b):
    for f in ("q", "success", "position_error", "rotation_error", "iterations", "attempts"):
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and np.array_equal(x, y), f
    assert (a.reason, a.status, a.solver, a.solvers, a.configs) == (
        b.reason, b.status, b.solver, b.solvers, b.configs,
    )  # fmt: skip


@settings(max_examples=10, deadline=None, derandomize=True)
@given(
    st.integers(1, 10),
    st.integers(0, 2**20),
    st.sampled_from(["none", "one", "rows"]),
    st.sampled_from(["auto", "numeric"]),
)
def test_few_targets_are_the_general_path_and_single_calls(n, seed, start, solver):
    rng = np.random.default_rng(seed)
    Q = _PANDA.lower + rng.random((n, 7)) * (_PANDA.upper - _PANDA.lower)
    Ts = fk(_PANDA, Q)
    Ts[0, :3, 3] += 2.0  # one target out of reach
    q0 = {"none": None, "one": _PANDA.random_q(seed=seed), "rows": Q[::-1].copy()}[start]
    kw = {"solver": solver, "seed": seed, "max_restarts": 3}
    B = ik(_PANDA, Ts, q0, **kw)  # fast path
    lst = None if q0 is None else q0.tolist()
    _same_batch(B, ik(_PANDA, Ts.tolist(), lst, **kw))  # general path
    assert not B.success[0] and not B.q.flags.writeable
    for i in range(n):  # a batch's target i is seeded by seed + 7919 i
        qi = None if q0 is None else (q0[i] if start == "rows" else q0)
        r = ik(_PANDA, Ts[i], qi, solver=solver, seed=seed + 7919 * i, max_restarts=3)
        assert np.array_equal(r.q, B.q[i]) and r.iterations == B.iterations[i]
        if r.success:
            E = fk(_PANDA, r.q)
            assert np.linalg.norm(E[:3, 3] - Ts[i, :3, 3]) <= 1e-6


def test_unreachable_through_the_fast_path():
    T = fk(_PANDA, _PANDA.random_q(seed=3))
    T[:3, 3] = [3.0, 0.0, 0.0]
    r = ik(_PANDA, T, max_restarts=2)
    assert not r.success and r.reason != "converged" and np.isfinite(r.q).all()
    _same(r, ik(_PANDA, T.tolist(), max_restarts=2))


@pytest.mark.parametrize("solver", ["auto", "numeric"])
def test_bad_input_raises_as_the_general_path(solver):
    T = fk(_PANDA, _PANDA.random_q(seed=5))
    bad = [T.copy() for _ in range(4)]
    bad[0][1, 2] = np.nan
    bad[1][:3, :3] *= 1.01  # not orthonormal
    bad[2][3, :] = [0.0, 0.0, 0.1, 1.0]  # last row
    bad[3][:3, 0] *= -1.0  # det -1
    for B in bad:
        with pytest.raises(am.InputError) as fast:
            ik(_PANDA, B, solver=solver)
        with pytest.raises(am.InputError) as slow:
            ik(_PANDA, B.tolist(), solver=solver)
        assert str(fast.value) == str(slow.value)
    for q0 in (np.zeros(3), np.full(7, np.nan), np.zeros((1, 7))):
        with pytest.raises(am.InputError):
            ik(_PANDA, T, q0, solver=solver)
    for kw in ({"seed": 2**60}, {"max_iter": 0}, {"max_restarts": -1}, {"tol_pos": 0.0}):
        with pytest.raises(am.InputError):
            ik(_PANDA, T, solver=solver, **kw)
        with pytest.raises(am.InputError):
            ik(_PANDA, T[None], solver=solver, **kw)
    for B in bad:  # one bad target among a few
        Ts = np.stack([T, B, T])
        with pytest.raises(am.InputError) as fast:
            ik(_PANDA, Ts, solver=solver)
        with pytest.raises(am.InputError) as slow:
            ik(_PANDA, Ts.tolist(), solver=solver)
        assert str(fast.value) == str(slow.value)
    Ts = np.stack([T, T])
    for q0 in (np.zeros(3), np.zeros((3, 7)), np.array([np.zeros(7), np.full(7, np.nan)])):
        with pytest.raises(am.InputError):
            ik(_PANDA, Ts, q0, solver=solver)


def test_the_fast_path_is_taken(monkeypatch):
    """The tests above compare two paths: the array target must take the fast one."""
    from armature.ik import _numeric

    taken = []

    def spy(name):
        fast = getattr(_numeric, name)

        def f(*a, **k):
            r = fast(*a, **k)
            taken.append((name, r is not None))
            return r

        monkeypatch.setattr(_numeric, name, f)

    spy("_lm_fast")
    spy("_lm_few")
    T = fk(_PANDA, _PANDA.random_q(seed=6))
    ik(_PANDA, T)
    ik(_PANDA, T, _PANDA.random_q(seed=7), solver="numeric", seed=4)
    ik(_PANDA, T.tolist())
    ik(_PANDA, np.stack([T, T]))
    ik(_PANDA, np.stack([T, T]), solver="numeric", max_iter=20)
    ik(_PANDA, np.stack([T] * 11))  # more than a few: the general path
    assert taken == [("_lm_fast", True)] * 2 + [("_lm_few", True)] * 2
