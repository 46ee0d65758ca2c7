"""Axis-angle: both solutions, angle ≈ 0 and angle ≈ π."""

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
PI = np.pi


def axes_and_angles(lo=0.0, hi=PI):
    def one(b):
        axes = (
            hnp.arrays(np.float64, b + (3,), elements=st.floats(-1, 1))
            .filter(lambda a: np.all(np.linalg.norm(a, axis=-1) > 0.1))
            .map(lambda a: a / np.linalg.norm(a, axis=-1, keepdims=True))
        )
        return st.tuples(axes, hnp.arrays(np.float64, b, elements=st.floats(lo, hi)))

    return BATCHES.flatmap(one)


@SETTINGS
@given(aa=axes_and_angles(-7.0, 7.0))
def test_axis_angle_matches_scipy(aa):
    axis, angle = aa
    R = sp.axis_angle_to_rotation(axis, angle)
    rotvec = (axis * angle[..., None]).reshape(-1, 3)
    np.testing.assert_allclose(
        R, Rotation.from_rotvec(rotvec).as_matrix().reshape(R.shape), atol=1e-14
    )
    assert np.all(sp.is_rotation(R, tol=1e-12))
    # only the direction counts
    np.testing.assert_allclose(sp.axis_angle_to_rotation(3.0 * axis, angle), R, atol=1e-15)


@SETTINGS
@given(aa=axes_and_angles(1e-6, PI - 1e-6))
def test_round_trip_and_both_solutions(aa):
    axis, angle = aa
    R = sp.axis_angle_to_rotation(axis, angle)
    a, t = sp.rotation_to_axis_angle(R)
    np.testing.assert_allclose(t, angle, atol=1e-12)
    np.testing.assert_allclose(a, axis, atol=1e-9)
    axes, angles = sp.rotation_to_axis_angle_all(R)
    assert axes.shape == R.shape[:-2] + (2, 3) and angles.shape == R.shape[:-2] + (2,)
    for k in range(2):
        np.testing.assert_allclose(
            sp.axis_angle_to_rotation(axes[..., k, :], angles[..., k]), R, atol=1e-13
        )
    assert np.all((angles >= 0) & (angles <= 2 * PI))
    # (-a, -θ) is the same rotation too
    np.testing.assert_allclose(sp.axis_angle_to_rotation(-a, -t), R, atol=1e-14)


def test_identity_returns_x_axis():
    a, t = sp.rotation_to_axis_angle(np.broadcast_to(np.eye(3), (3, 2, 3, 3)))
    np.testing.assert_array_equal(a, np.broadcast_to([1.0, 0.0, 0.0], (3, 2, 3)))
    np.testing.assert_array_equal(t, 0.0)


@pytest.mark.parametrize("angle", [1e-7, 1e-10, PI - 1e-7, PI - 1e-10, PI])
def test_small_and_half_turn_angles(angle):
    rng = np.random.default_rng(42)
    axis = rng.standard_normal((64, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    R = sp.axis_angle_to_rotation(axis, angle)
    a, t = sp.rotation_to_axis_angle(R)
    np.testing.assert_allclose(t, angle, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(sp.axis_angle_to_rotation(a, t), R, atol=1e-14)
    if angle < PI:
        # Below π the sign is determined, and must be recovered even at π - 1e-10.
        np.testing.assert_allclose(a, axis, atol=1e-5 if angle < 1e-6 else 1e-8)
    else:
        # At π both signs are the same rotation; only the line is determined.
        np.testing.assert_allclose(np.abs(np.sum(a * axis, axis=-1)), 1.0, atol=1e-8)


def test_zero_axis_raises():
    with pytest.raises(InputError, match="zero-length axis"):
        sp.axis_angle_to_rotation(np.zeros(3), 0.3)
    with pytest.raises(InputError, match="batch index"):
        sp.axis_angle_to_rotation([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], 0.3)
