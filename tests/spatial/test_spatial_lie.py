"""SO(3)/SE(3) exp/log, hat/vee, adjoints, left Jacobian; cross-checked against Pinocchio."""

from __future__ import annotations

import os

import hypothesis.extra.numpy as hnp
import numpy as np
import pinocchio as pin
import scipy.linalg
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import armature.spatial as sp

SETTINGS = settings(
    derandomize=True,
    max_examples=int(os.environ.get("ARMATURE_HYPOTHESIS_EXAMPLES", "40")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
BATCHES = st.sampled_from([(), (1,), (3, 2)])
PI = np.pi
# Angle scales that exercise each branch: Taylor (tiny), generic, and near π.
ANGLES = st.one_of(
    st.floats(0.0, 1e-6),
    st.floats(1e-6, PI - 1e-3),
    st.floats(PI - 1e-3, PI - 1e-12),
    st.sampled_from([0.0, 1e-7, 1e-4, 1e-2, PI / 2, PI - 1e-7]),
)


def rotation_vectors(angles=ANGLES):
    def one(b):
        axes = (
            hnp.arrays(np.float64, b + (3,), elements=st.floats(-1, 1))
            .filter(lambda a: np.all(np.linalg.norm(a, axis=-1) > 0.1))
            .map(lambda a: a / np.linalg.norm(a, axis=-1, keepdims=True))
        )
        return st.tuples(axes, hnp.arrays(np.float64, b, elements=angles)).map(
            lambda t: t[0] * t[1][..., None]
        )

    return BATCHES.flatmap(one)


def twists():
    return rotation_vectors().flatmap(
        lambda w: hnp.arrays(
            np.float64, w.shape, elements=st.floats(-2, 2, allow_subnormal=False)
        ).map(lambda v: np.concatenate([v, w], axis=-1))
    )


def transforms():
    return twists().map(sp.se3_exp)


def flat(a, tail):
    return np.reshape(a, (-1,) + tail)


@SETTINGS
@given(w=rotation_vectors(st.floats(-10, 10)))
def test_hat_vee(w):
    W = sp.hat(w)
    np.testing.assert_array_equal(W, -np.swapaxes(W, -1, -2))
    np.testing.assert_array_equal(sp.vee(W), w)
    u = np.array([0.3, -1.0, 2.0])
    np.testing.assert_allclose(W @ u, np.cross(w, u), atol=1e-14)
    xi = np.concatenate([u * np.ones_like(w), w], axis=-1)
    np.testing.assert_array_equal(sp.se3_vee(sp.se3_hat(xi)), xi)


@SETTINGS
@given(w=rotation_vectors())
def test_so3_exp_log_round_trip(w):
    R = sp.so3_exp(w)
    assert np.all(sp.is_rotation(R, tol=1e-12))
    ref = Rotation.from_rotvec(flat(w, (3,))).as_matrix().reshape(R.shape)
    np.testing.assert_allclose(R, ref, atol=1e-14)
    w2 = sp.so3_log(R)
    np.testing.assert_allclose(w2, w, atol=1e-12, rtol=1e-9)
    np.testing.assert_allclose(sp.so3_exp(w2), R, atol=1e-14)


@SETTINGS
@given(w=rotation_vectors())
def test_so3_matches_pinocchio(w):
    R = sp.so3_exp(w)
    logs = sp.so3_log(R)
    for wi, Ri, li in zip(flat(w, (3,)), flat(R, (3, 3)), flat(logs, (3,)), strict=True):
        np.testing.assert_allclose(pin.exp3(wi), Ri, atol=1e-14)
        # pinocchio's log3 is accurate to ~1e-9 relative near π; compare rotations there
        np.testing.assert_allclose(pin.exp3(pin.log3(Ri)), sp.so3_exp(li), atol=1e-12)
        if np.linalg.norm(wi) < PI - 1e-3:
            np.testing.assert_allclose(pin.log3(Ri), li, atol=1e-13)


def test_so3_log_near_pi_keeps_sign():
    # Regression: arccos-based logs lose the axis sign and half the digits near π.
    rng = np.random.default_rng(42)
    a = rng.standard_normal((100, 3))
    a /= np.linalg.norm(a, axis=-1, keepdims=True)
    for eps in (1e-4, 1e-7, 1e-10):
        w = (PI - eps) * a
        np.testing.assert_allclose(sp.so3_log(sp.so3_exp(w)), w, atol=1e-9)
    w = sp.so3_log(sp.so3_exp(PI * a))
    np.testing.assert_allclose(np.linalg.norm(w, axis=-1), PI, atol=1e-12)
    np.testing.assert_allclose(sp.so3_exp(w), sp.so3_exp(PI * a), atol=1e-14)


def test_so3_log_exact_half_turns():
    for R in (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])):
        w = sp.so3_log(R)
        assert np.isclose(np.linalg.norm(w), PI)
        assert w[np.argmax(np.abs(w))] > 0
        np.testing.assert_allclose(sp.so3_exp(w), R, atol=1e-15)


@SETTINGS
@given(xi=twists())
def test_se3_exp_log_round_trip_and_expm(xi):
    T = sp.se3_exp(xi)
    assert np.all(sp.is_transform(T, tol=1e-12))
    for xii, Ti in zip(flat(xi, (6,)), flat(T, (4, 4)), strict=True):
        np.testing.assert_allclose(scipy.linalg.expm(sp.se3_hat(xii)), Ti, atol=1e-12)
    xi2 = sp.se3_log(T)
    np.testing.assert_allclose(sp.se3_exp(xi2), T, atol=1e-13)
    np.testing.assert_allclose(xi2, xi, atol=1e-8)  # near π, v inherits w's conditioning


@SETTINGS
@given(xi=twists())
def test_se3_matches_pinocchio(xi):
    T = sp.se3_exp(xi)
    logs = sp.se3_log(T)
    for xii, Ti, li in zip(flat(xi, (6,)), flat(T, (4, 4)), flat(logs, (6,)), strict=True):
        np.testing.assert_allclose(pin.exp6(pin.Motion(xii)).homogeneous, Ti, atol=1e-13)
        if np.linalg.norm(xii[3:]) < PI - 1e-3:
            np.testing.assert_allclose(pin.log6(pin.SE3(Ti)).vector, li, atol=1e-12)


@SETTINGS
@given(T=transforms(), xi=twists())
def test_adjoint_identities(T, xi):
    A = sp.adjoint(T)
    X = sp.se3_hat(xi)
    Tb = T if T.shape[:-2] == xi.shape[:-1] else T.reshape(-1, 4, 4)[0]
    Ab = A if Tb is T else A.reshape(-1, 6, 6)[0]
    np.testing.assert_allclose(
        sp.se3_hat((Ab @ xi[..., None])[..., 0]), Tb @ X @ sp.inv(Tb), atol=1e-12
    )
    eye = np.broadcast_to(np.eye(6), A.shape)
    np.testing.assert_allclose(sp.adjoint_inv(T) @ A, eye, atol=1e-13)
    np.testing.assert_allclose(sp.adjoint(sp.inv(T)), sp.adjoint_inv(T), atol=1e-14)
    for Ti, Ai in zip(flat(T, (4, 4)), flat(A, (6, 6)), strict=True):
        np.testing.assert_allclose(pin.SE3(Ti).action, Ai, atol=1e-15)


def test_adjoint_of_product():
    T1 = sp.se3_exp([0.1, 0.2, 0.3, 0.4, -0.5, 0.6])
    T2 = sp.se3_exp([-1.0, 0.5, 2.0, 2.0, 0.1, -0.3])
    np.testing.assert_allclose(sp.adjoint(T1 @ T2), sp.adjoint(T1) @ sp.adjoint(T2), atol=1e-14)


@SETTINGS
@given(xi=twists(), eta=twists())
def test_small_adjoint_is_the_bracket(xi, eta):
    if xi.shape != eta.shape:
        eta = eta.reshape(-1, 6)[0]
    X, E = sp.se3_hat(xi), sp.se3_hat(eta)
    lhs = sp.se3_hat((sp.ad(xi) @ np.broadcast_to(eta, xi.shape)[..., None])[..., 0])
    np.testing.assert_allclose(lhs, X @ E - E @ X, atol=1e-12)


@SETTINGS
@given(w=rotation_vectors())
def test_left_jacobian_numerically(w):
    J = sp.so3_left_jacobian(w)
    Ji = sp.so3_left_jacobian_inv(w)
    np.testing.assert_allclose(J @ Ji, np.broadcast_to(np.eye(3), J.shape), atol=1e-12)
    # exp(w + h e_k) ≈ exp(h J e_k) exp(w): central differences on the manifold.
    h = 1e-6
    R = sp.so3_exp(w)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        Rp, Rm = sp.so3_exp(w + e), sp.so3_exp(w - e)
        Rt = np.swapaxes(R, -1, -2)
        num = (sp.so3_log(Rp @ Rt) - sp.so3_log(Rm @ Rt)) / (2 * h)
        np.testing.assert_allclose(num, J[..., :, k], atol=1e-7)
    # It is the V matrix of se3_exp: p = J_l(w) v.
    v = np.array([0.3, -0.7, 1.1])
    T = sp.se3_exp(np.concatenate([np.broadcast_to(v, w.shape), w], axis=-1))
    np.testing.assert_allclose(T[..., :3, 3], J @ v, atol=1e-14)
    for wi, Jr in zip(flat(w, (3,)), flat(sp.so3_left_jacobian(-w), (3, 3)), strict=True):
        np.testing.assert_allclose(pin.Jexp3(wi), Jr, atol=1e-12)  # right Jacobian
