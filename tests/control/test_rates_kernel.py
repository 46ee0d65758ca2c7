"""The compiled joint-rate kernels against NumPy and armature.spatial."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from armature import spatial
from armature.control._rates_kernel import jdot_correct, solve_min_norm, twist

_floats = st.floats(-2.0, 2.0)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(st.lists(_floats, min_size=18, max_size=18), st.integers(0, 2**31 - 1))
def test_twist_maps_the_rotation_vector_rate_by_the_left_jacobian(v, seed):
    R0 = np.ascontiguousarray(spatial.so3_exp(np.random.default_rng(seed).normal(size=3)))
    x, xd, xdd = (np.array(v[k : k + 6]) for k in (0, 6, 12))
    out_v, out_a = np.empty(6), np.empty(6)
    twist(R0, x, xd, xdd, out_v, out_a)
    RJ = R0 @ spatial.so3_left_jacobian(x[3:])
    assert np.allclose(out_v, np.r_[xd[:3], RJ @ xd[3:]], rtol=1e-12, atol=1e-12)
    assert np.allclose(out_a, np.r_[xdd[:3], RJ @ xdd[3:]], rtol=1e-12, atol=1e-12)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(st.integers(6, 8), st.integers(0, 2**31 - 1))
def test_solve_is_the_inverse_or_the_least_norm_solution(n, seed):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(6, n))
    b = rng.normal(size=6)
    out = np.empty(n)
    solve_min_norm(J, b, out)
    ref = np.linalg.lstsq(J, b, rcond=None)[0]  # min-norm for n > 6, the solution for 6
    cond = np.linalg.cond(J)
    assert np.abs(out - ref).max() <= 1e-12 * cond * (1 + np.abs(ref).max())
    # a singular system gives NaN (refused by the safety gate), never an exception
    J[:, :] = 0.0
    solve_min_norm(J, b, out)
    assert np.isnan(out).all()


def test_jdot_correction_subtracts_the_jacobian_change_along_qd():
    rng = np.random.default_rng(0)
    J, J2 = rng.normal(size=(6, 7)), rng.normal(size=(6, 7))
    qd, a = rng.normal(size=7), rng.normal(size=6)
    want = a - (J2 - J) @ qd / 1e-3
    jdot_correct(J, J2, qd, 1e-3, a)
    assert np.allclose(a, want, rtol=1e-12, atol=1e-9)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(st.integers(6, 7), st.integers(0, 2**31 - 1), st.booleans())
def test_joint_rates_equal_the_three_kernels_bit_for_bit(n, seed, singular):
    # joint_rates calls two fused kernels (rates_first, rates_second) for what was twist,
    # solve_min_norm, jdot_correct and solve_min_norm again: the same numbers exactly
    from armature.control._tracking import joint_rates

    rng = np.random.default_rng(seed)
    J = np.ascontiguousarray(rng.normal(size=(6, n)))
    if singular:
        J[:, 1] = J[:, 0]
        if n == 7:
            J[:, 2] = J[:, 0]
    J2 = np.ascontiguousarray(J + 1e-7 * rng.normal(size=(6, n)))

    class _Robot:  # a Jacobian that changes along q̇: J at q, J2 anywhere else
        def jacobian(self, q):
            return J if np.array_equal(q, q0) else J2

    q0 = rng.normal(size=n)
    R0 = np.ascontiguousarray(spatial.so3_exp(rng.normal(size=3)))
    x, xd, xdd = (rng.normal(size=6).tolist() for _ in range(3))
    qd, qdd = joint_rates(_Robot(), q0, R0, x, xd, xdd)
    v, a = np.empty(6), np.empty(6)
    twist(R0, np.array(x), np.array(xd), np.array(xdd), v, a)
    ref_qd, ref_qdd = np.empty(n), np.empty(n)
    solve_min_norm(J, v, ref_qd)
    sp = float(np.abs(ref_qd).max())
    if sp > 0.0 and np.isfinite(sp):
        h = 1e-7 / sp
        jdot_correct(J, J2, ref_qd, h, a)
    solve_min_norm(J, a, ref_qdd)
    np.testing.assert_array_equal(qd, ref_qd)
    np.testing.assert_array_equal(qdd, ref_qdd)
