"""Quaternions (w, x, y, z): conversions, Shepperd robustness, products, slerp."""

from __future__ import annotations

import os

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import armature.spatial as sp
from armature._errors import InputError

SETTINGS = settings(
    derandomize=True,
    max_examples=int(os.environ.get("ARMATURE_HYPOTHESIS_EXAMPLES", "40")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
BATCHES = st.sampled_from([(), (1,), (3, 2)])


def unit_quats(batches=BATCHES):
    return (
        batches.flatmap(lambda b: hnp.arrays(np.float64, b + (4,), elements=st.floats(-1, 1)))
        .filter(lambda q: np.all(np.linalg.norm(q, axis=-1) > 0.1))
        .map(lambda q: q / np.linalg.norm(q, axis=-1, keepdims=True))
    )


def same_rotation(q, p, atol):
    """q and p equal up to sign."""
    d = np.minimum(np.linalg.norm(q - p, axis=-1), np.linalg.norm(q + p, axis=-1))
    np.testing.assert_allclose(d, 0.0, atol=atol)


@SETTINGS
@given(q=unit_quats())
def test_quat_to_rotation_matches_scipy(q):
    R = sp.quat_to_rotation(q)
    ref = Rotation.from_quat(sp.quat_to_xyzw(q).reshape(-1, 4)).as_matrix().reshape(R.shape)
    np.testing.assert_allclose(R, ref, atol=1e-14)
    assert np.all(sp.is_rotation(R, tol=1e-12))


@SETTINGS
@given(q=unit_quats())
def test_quat_round_trip_is_canonical(q):
    R = sp.quat_to_rotation(q)
    p = sp.rotation_to_quat(R)
    assert p.shape == q.shape
    np.testing.assert_allclose(np.linalg.norm(p, axis=-1), 1.0, atol=1e-15)
    assert np.all(p[..., 0] >= 0)
    same_rotation(p, q, atol=1e-14)
    np.testing.assert_allclose(sp.quat_to_rotation(p), R, atol=1e-14)
    ref = sp.quat_from_xyzw(Rotation.from_matrix(R.reshape(-1, 3, 3)).as_quat()).reshape(q.shape)
    same_rotation(p, ref, atol=1e-14)


@pytest.mark.parametrize(
    "R",
    [
        np.diag([1.0, -1.0, -1.0]),
        np.diag([-1.0, 1.0, -1.0]),
        np.diag([-1.0, -1.0, 1.0]),
        np.eye(3),
        sp.axis_angle_to_rotation([1.0, 2.0, 3.0], np.pi),
        sp.axis_angle_to_rotation([-1.0, 0.2, 0.1], np.pi - 1e-9),
        sp.axis_angle_to_rotation([0.3, -0.2, 1.0], 1e-9),
    ],
)
def test_shepperd_half_turns_and_identity(R):
    q = sp.rotation_to_quat(R)
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=1e-15)
    np.testing.assert_allclose(sp.quat_to_rotation(q), R, atol=1e-14)
    assert q[0] >= 0
    if q[0] == 0.0:
        assert q[1 + np.argmax(np.abs(q[1:]))] > 0


@SETTINGS
@given(q1=unit_quats(), q2=unit_quats())
def test_multiply_composes_like_matrices(q1, q2):
    if q1.shape != q2.shape:
        q1 = q1.reshape(-1, 4)[0]  # one quaternion against a batch: broadcasting
    q = sp.quat_multiply(q1, q2)
    np.testing.assert_allclose(
        sp.quat_to_rotation(q), sp.quat_to_rotation(q1) @ sp.quat_to_rotation(q2), atol=1e-14
    )
    ident = sp.quat_multiply(q2, sp.quat_conjugate(q2))
    np.testing.assert_allclose(ident, np.broadcast_to([1.0, 0, 0, 0], ident.shape), atol=1e-15)
    np.testing.assert_allclose(
        sp.quat_to_rotation(sp.quat_conjugate(q2)),
        np.swapaxes(sp.quat_to_rotation(q2), -1, -2),
        atol=1e-15,
    )


def geodesic(q0, q1, s):
    R0, R1 = sp.quat_to_rotation(q0), sp.quat_to_rotation(q1)
    w = sp.so3_log(np.swapaxes(R0, -1, -2) @ R1)
    return R0 @ sp.so3_exp(np.asarray(s)[..., None] * w)


@SETTINGS
@given(q0=unit_quats(st.just((3, 2))), q1=unit_quats(st.just((3, 2))), s=st.floats(0.0, 1.0))
def test_slerp_follows_the_shortest_geodesic(q0, q1, s):
    q = sp.quat_slerp(q0, q1, s)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)
    # Skip near-antipodal rotations (180° apart), where the shortest arc is not unique.
    far = np.abs(np.sum(q0 * q1, axis=-1)) < 1e-6
    np.testing.assert_allclose(sp.quat_to_rotation(q)[~far], geodesic(q0, q1, s)[~far], atol=1e-12)
    same_rotation(sp.quat_slerp(q0, -q1, s), q, atol=1e-15)
    same_rotation(sp.quat_slerp(q0, q1, 0.0), q0, atol=1e-15)
    same_rotation(sp.quat_slerp(q0, q1, 1.0), q1, atol=1e-14)


@pytest.mark.parametrize("eps", [0.0, 1e-15, 1e-9, 1e-6])
def test_slerp_stable_for_nearly_equal_quaternions(eps):
    q0 = sp.quat_normalize([0.3, -0.4, 0.5, 0.7])
    q1 = sp.quat_normalize(q0 + eps * np.array([0.1, 1.0, -0.5, 0.2]))
    s = np.linspace(0.0, 1.0, 11)
    q = sp.quat_slerp(q0, q1, s)
    assert q.shape == (11, 4)
    assert np.all(np.isfinite(q))
    lin = sp.quat_normalize((1 - s)[:, None] * q0 + s[:, None] * q1)
    np.testing.assert_allclose(q, lin, atol=1e-15 + eps**2)


def test_xyzw_round_trip():
    q = sp.quat_normalize(np.arange(24.0).reshape(3, 2, 4) + 1.0)
    xyzw = sp.quat_to_xyzw(q)
    np.testing.assert_array_equal(xyzw[..., 3], q[..., 0])
    np.testing.assert_array_equal(sp.quat_from_xyzw(xyzw), q)


def test_non_unit_and_zero_quaternions_raise():
    with pytest.raises(InputError, match="unit quaternion"):
        sp.quat_to_rotation([1.0, 1.0, 0.0, 0.0])
    with pytest.raises(InputError, match="zero quaternion"):
        sp.quat_normalize(np.zeros((2, 4)))
    # within QUAT_NORM_TOL it is renormalised
    R = sp.quat_to_rotation([1.0 + 1e-8, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(R, np.eye(3), atol=1e-15)
