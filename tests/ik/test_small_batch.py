"""Small closed-form batches: the fast path gives what single calls and the checked path give.

``ik(robot, Ts)`` with a few float64 targets skips the Python checks (the kernel checks each
target) and builds its result without one IKResult a target; from 11 targets the batch kernel
runs on the calling thread below 1,000 targets. Each case here compares, field by field and
bit for bit, that result with the checked path (the same call on lists, which the fast path
does not take) and with single calls, and bad input with the checked path's own error.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import armature as am
from armature._errors import InputError
from armature.ik import _cf_kernels as CK
from armature.ik import ik
from armature.ik._closed import closed_form
from armature.kinematics import fk

_ROBOTS = {name: am.models.get(name) for name in ("puma560", "ur5_urdf", "abb_irb2400")}


def _targets(robot, n, seed, far, nudge):
    """n FK targets of random q; rows in ``far`` beyond reach, rows in ``nudge`` not quite
    rotations (the kernel's scalar path)."""
    Q = robot.random_q(n, seed=seed)
    Ts = np.array(fk(robot, Q)).reshape(n, 4, 4)
    for i in far:
        Ts[i % n, :3, 3] *= 40.0
    for i in nudge:
        Ts[i % n, 0, 1] += 1e-10
    return Ts


def _same(B, C):
    """Every field of two batch results equal, bit for bit (errors included)."""
    assert len(B) == len(C)
    np.testing.assert_array_equal(B.q, C.q)
    np.testing.assert_array_equal(B.success, C.success)
    np.testing.assert_array_equal(B.position_error, C.position_error)
    np.testing.assert_array_equal(B.rotation_error, C.rotation_error)
    np.testing.assert_array_equal(B.iterations, C.iterations)
    np.testing.assert_array_equal(B.attempts, C.attempts)
    assert B.q.dtype == C.q.dtype and B.success.dtype == C.success.dtype
    assert B.iterations.dtype == C.iterations.dtype == B.attempts.dtype
    assert (B.solver, B.reason, B.status, B.solvers) == (C.solver, C.reason, C.status, C.solvers)
    assert B.configs == C.configs
    assert not B.q.flags.writeable


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    name=st.sampled_from(sorted(_ROBOTS)),
    n=st.integers(1, 24),
    seed=st.integers(0, 10_000),
    far=st.lists(st.integers(0, 23), max_size=3),
    nudge=st.lists(st.integers(0, 23), max_size=3),
    q0=st.sampled_from(["none", "one", "rows"]),
)
def test_property_small_batch_equals_checked_path_and_single_calls(name, n, seed, far, nudge, q0):
    robot = _ROBOTS[name]
    Ts = _targets(robot, n, seed, far, nudge)
    Q0 = robot.random_q(n, seed=seed + 1)
    if q0 == "none":
        B, C = ik(robot, Ts), ik(robot, Ts.tolist())
        singles = [ik(robot, T) for T in Ts]
    elif q0 == "one":
        B, C = ik(robot, Ts, Q0[0]), ik(robot, Ts.tolist(), Q0[0].tolist())
        singles = [ik(robot, T, Q0[0]) for T in Ts]
    else:
        B, C = ik(robot, Ts, Q0), ik(robot, Ts.tolist(), Q0.tolist())
        singles = [ik(robot, T, q) for T, q in zip(Ts, Q0, strict=True)]
    _same(B, C)
    for i, r in enumerate(singles):
        b = B[i]
        assert (b.status, b.solver, b.reason, b.config) == (r.status, r.solver, r.reason, r.config)
        np.testing.assert_array_equal(b.q, r.q)
        assert b.position_error == r.position_error and b.rotation_error == r.rotation_error


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    n=st.integers(1, 24),
    bad=st.integers(0, 23),
    what=st.sampled_from(["nan", "inf", "scaled", "last_row", "q0_nan", "q0_shape", "T_shape"]),
)
def test_property_small_batch_bad_input_raises_the_checked_error(n, bad, what):
    robot = _ROBOTS["puma560"]
    Ts = _targets(robot, n, 3, [], [])
    Q0 = robot.random_q(n, seed=4)
    i = bad % n
    if what == "nan":
        Ts[i, 1, 3] = np.nan
    elif what == "inf":
        Ts[i, 2, 2] = np.inf
    elif what == "scaled":
        Ts[i, :3, :3] *= 1.01
    elif what == "last_row":
        Ts[i, 3, 0] = 0.5
    elif what == "q0_nan":
        Q0[i, 2] = np.nan
    elif what == "q0_shape":
        Q0 = Q0[:, :5]
    else:
        Ts = Ts[:, :3, :]
    with pytest.raises(InputError) as fast:
        ik(robot, Ts, Q0)
    with pytest.raises(InputError) as checked:
        ik(robot, Ts.tolist(), Q0.tolist())
    assert str(fast.value) == str(checked.value)
    assert fast.value.argument == ("q0" if what.startswith("q0") else "T_target")
    if what in ("nan", "inf", "scaled", "last_row"):
        assert f"index {i}" in str(fast.value)


@pytest.mark.parametrize("name", sorted(_ROBOTS))
def test_batch_kernel_one_thread_equals_the_pool(name):
    """The batch kernel on the calling thread and on numba's pool: the same rows, bit for bit
    (a chunk's size follows the thread count; each target's result must not)."""
    robot = _ROBOTS[name]
    N = 301
    Ts = _targets(robot, N, 9, range(0, N, 17), range(5, N, 23))
    Q0 = robot.random_q(N, seed=10)
    sv = closed_form(robot).solver
    kernel = CK.kernels(sv.kind, "batch")
    width = sv.dof + 7
    one, pool = np.empty((N, width)), np.empty((N, width))
    from armature.ik import _kernels as K

    K.on_this_thread(kernel, sv.blob, Ts, Q0, 1e-9, 1, CK.ALL_CONFIGS, one)
    kernel(sv.blob, Ts, Q0, 1e-9, max(2, K.threads()), CK.ALL_CONFIGS, pool)
    np.testing.assert_array_equal(one, pool)
    assert K.threads() >= 1  # the thread count is back after the one-thread call


@pytest.mark.parametrize("n", [5, 24])  # single calls in a loop; the dispatched batch kernel
def test_numeric_batch_equals_single_calls_seeded_by_index(n):
    """A numeric batch (one thread or the pool, as the dispatcher finds faster) gives target
    i what a single call seeded ``7919 * i`` gives, bit for bit."""
    robot = am.models.get("ur5_urdf")
    Ts = np.array(fk(robot, robot.random_q(n, seed=31))).reshape(n, 4, 4)
    Ts[::7, :3, 3] *= 3.0  # out of reach: every restart spent
    B = ik(robot, Ts, solver="numeric", max_restarts=3)
    for i in range(n):
        r = ik(robot, Ts[i], solver="numeric", max_restarts=3, seed=7919 * i)
        np.testing.assert_array_equal(B.q[i], r.q)
        assert (B.status[i], B.reason[i]) == (r.status, r.reason), i
        assert B.iterations[i] == r.iterations and B.attempts[i] == r.attempts, i
        assert B.position_error[i] == r.position_error, i


def test_numeric_batch_kernel_one_thread_equals_the_pool():
    from armature.ik import _kernels as K
    from armature.ik import _numeric as NM

    robot = am.models.get("ur5_urdf")
    n = 33
    Ts = np.array(fk(robot, robot.random_q(n, seed=41)))
    Q0 = np.ascontiguousarray(np.broadcast_to(NM.numeric_bounds(robot).mid, (n, 6)))
    opts = NM._numeric_options(1e-6, 1e-6, None, 2, None, None, None, None)
    todo = np.arange(n, dtype=np.int64)
    from armature.kinematics._kernels import ready

    lm = ready(K.lm_batch)
    outs = []
    for one in (True, False):
        Q, infos = np.zeros((n, 6)), np.zeros((n, K.INFO_WIDTH))
        args = (robot._chain, NM.numeric_bounds(robot).packed, Ts, Q0, todo, NM._ONES, opts, Q,
                infos)  # fmt: skip
        K.on_this_thread(lm, *args) if one else lm(*args)
        outs.append((Q, infos))
    np.testing.assert_array_equal(outs[0][0], outs[1][0])
    np.testing.assert_array_equal(outs[0][1], outs[1][1])
