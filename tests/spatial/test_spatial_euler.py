"""RPY (URDF rpy) and ZYZ Euler angles: round trips, both branches, gimbal lock."""

from __future__ import annotations

import os

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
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


def angle_triples(lo, hi):
    """Arrays (..., 3) with per-column bounds lo, hi (3-sequences)."""

    def one(b):
        cols = [
            hnp.arrays(np.float64, b, elements=st.floats(lo[k], hi[k], allow_subnormal=False))
            for k in range(3)
        ]
        return st.tuples(*cols).map(lambda c: np.stack(c, axis=-1))

    return BATCHES.flatmap(one)


def rotations():
    q = (
        BATCHES.flatmap(lambda b: hnp.arrays(np.float64, b + (4,), elements=st.floats(-1, 1)))
        .filter(lambda q: np.all(np.linalg.norm(q, axis=-1) > 0.1))
        .map(lambda q: q / np.linalg.norm(q, axis=-1, keepdims=True))
    )
    return q.map(sp.quat_to_rotation)


def wrapped_close(a, b, atol):
    np.testing.assert_allclose(np.angle(np.exp(1j * (a - b))), 0.0, atol=atol)


# ------------------------------------------------------------------ RPY


@SETTINGS
@given(rpy=angle_triples((-7, -7, -7), (7, 7, 7)))
def test_rpy_matches_scipy_and_urdf_convention(rpy):
    R = sp.rpy_to_rotation(rpy)
    assert R.shape == rpy.shape[:-1] + (3, 3)
    ref = Rotation.from_euler("xyz", rpy.reshape(-1, 3)).as_matrix().reshape(R.shape)
    np.testing.assert_allclose(R, ref, atol=1e-14)
    expl = sp.rotz(rpy[..., 2]) @ sp.roty(rpy[..., 1]) @ sp.rotx(rpy[..., 0])
    np.testing.assert_allclose(R, expl, atol=1e-15)
    assert np.all(sp.is_rotation(R, tol=1e-12))


@SETTINGS
@given(rpy=angle_triples((-3.1, -1.5, -3.1), (3.1, 1.5, 3.1)))
def test_rpy_principal_recovers_angles(rpy):
    out = sp.rotation_to_rpy(sp.rpy_to_rotation(rpy))
    np.testing.assert_allclose(out, rpy, atol=1e-12)


@SETTINGS
@given(R=rotations())
def test_rpy_both_branches_map_back(R):
    both = sp.rotation_to_rpy_all(R)
    assert both.shape == R.shape[:-2] + (2, 3)
    for k in range(2):
        np.testing.assert_allclose(sp.rpy_to_rotation(both[..., k, :]), R, atol=1e-13)
    assert np.all(np.abs(both[..., 0, 1]) <= PI / 2)
    assert np.all((both > -PI) & (both <= PI))
    np.testing.assert_array_equal(both[..., 0, :], sp.rotation_to_rpy(R))
    deg = sp.rpy_is_degenerate(R)  # hypothesis does find exact gimbal lock (q = (1, 0, 1, 0)/√2)
    np.testing.assert_array_equal(both[deg][..., 0, :], both[deg][..., 1, :])


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("offset", [0.0, 1e-9, -1e-9, 1e-14])
def test_rpy_near_gimbal_lock_round_trips(sign, offset):
    rng = np.random.default_rng(42)
    rpy = np.stack(
        [rng.uniform(-PI, PI, 50), np.full(50, sign * (PI / 2 + offset)), rng.uniform(-PI, PI, 50)],
        axis=-1,
    )
    R = sp.rpy_to_rotation(rpy)
    both = sp.rotation_to_rpy_all(R)
    for k in range(2):
        np.testing.assert_allclose(sp.rpy_to_rotation(both[:, k]), R, atol=1e-13)
    wrapped_close(both[:, 0, 1], rpy[:, 1], atol=1e-8)
    # Only yaw ∓ roll is determined there (yaw - roll at +90°, yaw + roll at -90°).
    wrapped_close(both[:, 0, 2] - sign * both[:, 0, 0], rpy[:, 2] - sign * rpy[:, 0], atol=1e-6)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rpy_exact_gimbal_lock_sets_roll_zero(sign):
    rpy = np.array([[0.4, sign * PI / 2, -1.1], [-2.0, sign * PI / 2, 3.0]])
    R = sp.rpy_to_rotation(rpy)
    assert np.all(sp.rpy_is_degenerate(R))
    out = sp.rotation_to_rpy(R)
    np.testing.assert_array_equal(out[:, 0], 0.0)
    np.testing.assert_allclose(sp.rpy_to_rotation(out), R, atol=1e-14)
    wrapped_close(out[:, 2], rpy[:, 2] - sign * rpy[:, 0], atol=1e-14)
    both = sp.rotation_to_rpy_all(R)
    np.testing.assert_array_equal(both[:, 0], both[:, 1])


def test_rpy_wider_tol_flags_and_bounds_error():
    rpy = np.array([0.7, PI / 2 - 1e-9, 0.2])
    R = sp.rpy_to_rotation(rpy)
    assert not sp.rpy_is_degenerate(R)
    assert sp.rpy_is_degenerate(R, tol=1e-6)
    out = sp.rotation_to_rpy(R, tol=1e-6)
    assert out[0] == 0.0
    np.testing.assert_allclose(sp.rpy_to_rotation(out), R, atol=1e-8)


# ------------------------------------------------------------------ ZYZ


@SETTINGS
@given(zyz=angle_triples((-7, -7, -7), (7, 7, 7)))
def test_zyz_matches_scipy(zyz):
    R = sp.zyz_to_rotation(zyz)
    ref = Rotation.from_euler("ZYZ", zyz.reshape(-1, 3)).as_matrix().reshape(R.shape)
    np.testing.assert_allclose(R, ref, atol=1e-14)
    assert np.all(sp.is_rotation(R, tol=1e-12))


@SETTINGS
@given(zyz=angle_triples((-3.1, 0.01, -3.1), (3.1, 3.13, 3.1)))
def test_zyz_principal_recovers_angles(zyz):
    out = sp.rotation_to_zyz(sp.zyz_to_rotation(zyz))
    np.testing.assert_allclose(out, zyz, atol=1e-11)


@SETTINGS
@given(R=rotations())
def test_zyz_both_branches_map_back(R):
    both = sp.rotation_to_zyz_all(R)
    assert both.shape == R.shape[:-2] + (2, 3)
    for k in range(2):
        np.testing.assert_allclose(sp.zyz_to_rotation(both[..., k, :]), R, atol=1e-13)
    assert np.all((both[..., 0, 1] >= 0) & (both[..., 0, 1] <= PI))
    deg = sp.zyz_is_degenerate(R)  # both rows are the principal triple there
    assert np.all(both[~deg][..., 1, 1] <= 0)
    np.testing.assert_array_equal(both[deg][..., 0, :], both[deg][..., 1, :])


@pytest.mark.parametrize("theta", [0.0, 1e-9, PI - 1e-9, PI, 1e-14])
def test_zyz_near_gimbal_lock_round_trips(theta):
    rng = np.random.default_rng(42)
    zyz = np.stack(
        [rng.uniform(-PI, PI, 50), np.full(50, theta), rng.uniform(-PI, PI, 50)], axis=-1
    )
    R = sp.zyz_to_rotation(zyz)
    both = sp.rotation_to_zyz_all(R)
    for k in range(2):
        np.testing.assert_allclose(sp.zyz_to_rotation(both[:, k]), R, atol=1e-13)
    if theta in (0.0, PI):
        assert np.all(sp.zyz_is_degenerate(R))
        np.testing.assert_array_equal(both[:, 0, 2], 0.0)
        np.testing.assert_array_equal(both[:, 0], both[:, 1])
        # Only φ + ψ (θ = 0) or φ - ψ (θ = π) is determined.
        s = 1.0 if theta == 0.0 else -1.0
        wrapped_close(both[:, 0, 0], zyz[:, 0] + s * zyz[:, 2], atol=1e-13)


def test_zyz_wider_tol():
    R = sp.zyz_to_rotation([0.3, 1e-9, -0.8])
    assert not sp.zyz_is_degenerate(R)
    assert sp.zyz_is_degenerate(R, tol=1e-6)
    out = sp.rotation_to_zyz(R, tol=1e-6)
    assert out[2] == 0.0
    np.testing.assert_allclose(sp.zyz_to_rotation(out), R, atol=1e-8)
