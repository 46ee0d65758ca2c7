"""Elementary rotations, transforms, checks, and the public surface of armature.spatial."""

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


def arrays(tail, lo, hi):
    elems = st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)
    return BATCHES.flatmap(lambda b: hnp.arrays(np.float64, b + tail, elements=elems))


def unit_quats():
    return (
        arrays((4,), -1.0, 1.0)
        .filter(lambda q: np.all(np.linalg.norm(q, axis=-1) > 0.1))
        .map(lambda q: q / np.linalg.norm(q, axis=-1, keepdims=True))
    )


def rotations():
    return unit_quats().map(sp.quat_to_rotation)


def transforms():
    return rotations().flatmap(
        lambda R: hnp.arrays(
            np.float64, R.shape[:-2] + (3,), elements=st.floats(-2.0, 2.0, allow_subnormal=False)
        ).map(lambda p: sp.transform(R, p))
    )


def test_public_names_resolve():
    assert all(hasattr(sp, n) for n in sp.__all__)
    assert len(set(sp.__all__)) == len(sp.__all__)
    public = {n for n in dir(sp) if not n.startswith("_") and callable(getattr(sp, n))}
    assert public <= set(sp.__all__) | {"annotations"}


@pytest.mark.parametrize(("fn", "axis"), [(sp.rotx, "x"), (sp.roty, "y"), (sp.rotz, "z")])
@SETTINGS
@given(a=BATCHES.flatmap(lambda b: hnp.arrays(np.float64, b, elements=st.floats(-7.0, 7.0))))
def test_elementary_rotations_match_scipy(fn, axis, a):
    R = fn(a)
    assert R.shape == np.shape(a) + (3, 3)
    ref = Rotation.from_euler(axis, np.reshape(a, (-1, 1))).as_matrix().reshape(R.shape)
    np.testing.assert_allclose(R, ref, atol=1e-15)
    assert np.all(sp.is_rotation(R, tol=1e-12))


@pytest.mark.parametrize(
    ("tfn", "rfn"), [(sp.trotx, sp.rotx), (sp.troty, sp.roty), (sp.trotz, sp.rotz)]
)
def test_homogeneous_elementary_rotations(tfn, rfn):
    a = np.array([[0.3, -2.0], [1.0, 3.1], [0.0, -0.5]])
    T = tfn(a)
    assert T.shape == (3, 2, 4, 4)
    np.testing.assert_array_equal(T[..., :3, :3], rfn(a))
    np.testing.assert_array_equal(T[..., :3, 3], 0.0)
    np.testing.assert_array_equal(T[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (3, 2, 4)))


def test_transl_scalars_and_broadcast():
    T = sp.transl(1.0, 2.0, 3.0)
    assert T.shape == (4, 4)
    np.testing.assert_array_equal(T, [[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]])
    x = np.arange(6.0).reshape(3, 2)
    Ts = sp.transl(x, 0.5, [1.0, -1.0])
    assert Ts.shape == (3, 2, 4, 4)
    np.testing.assert_array_equal(sp.pos_of(Ts)[..., 0], x)
    np.testing.assert_array_equal(sp.pos_of(Ts)[..., 2], np.broadcast_to([1.0, -1.0], (3, 2)))
    np.testing.assert_array_equal(sp.rot_of(Ts), np.broadcast_to(np.eye(3), (3, 2, 3, 3)))


@SETTINGS
@given(T=transforms())
def test_inverse_is_rigid_inverse(T):
    Ti = sp.inv(T)
    eye = np.broadcast_to(np.eye(4), T.shape)
    np.testing.assert_allclose(Ti @ T, eye, atol=1e-14)
    np.testing.assert_allclose(T @ Ti, eye, atol=1e-14)
    np.testing.assert_allclose(Ti, np.linalg.inv(T), atol=1e-13)
    assert np.all(sp.is_transform(Ti, tol=1e-12))


@SETTINGS
@given(T=transforms())
def test_transform_split_and_points(T):
    np.testing.assert_array_equal(sp.transform(sp.rot_of(T), sp.pos_of(T)), T)
    pts = np.array([[0.1, -0.2, 0.3], [1.0, 2.0, -3.0]])
    batch = T.shape[:-2]
    P = np.broadcast_to(pts, batch + (2, 3)) if batch else pts
    out = sp.transform_points(T[..., None, :, :], P) if batch else sp.transform_points(T, P)
    homog = np.concatenate([P, np.ones(P.shape[:-1] + (1,))], axis=-1)
    ref = (T[..., None, :, :] @ homog[..., None])[..., :3, 0] if batch else (homog @ T.T)[:, :3]
    np.testing.assert_allclose(out, ref, atol=1e-14)


def test_transform_broadcasts_rotation_against_translations():
    p = np.arange(15.0).reshape(5, 3)
    T = sp.transform(sp.rotz(0.4), p)
    assert T.shape == (5, 4, 4)
    np.testing.assert_array_equal(sp.pos_of(T), p)


def test_is_rotation_rejects_scaled_reflected_and_nan():
    R = sp.rotx(0.7)
    assert sp.is_rotation(R)
    assert not sp.is_rotation(1.001 * R)
    assert not sp.is_rotation(-R)  # det -1
    bad = R.copy()
    bad[0, 0] = np.nan
    assert not sp.is_rotation(bad)
    batch = np.stack([R, 2 * R, bad])
    np.testing.assert_array_equal(sp.is_rotation(batch), [True, False, False])


@SETTINGS
@given(
    R=rotations(),
    noise=st.floats(1e-9, 1e-2),
)
def test_normalize_rotation_repairs_drift(R, noise):
    rng = np.random.default_rng(42)
    M = R + noise * rng.standard_normal(R.shape)
    Rn = sp.normalize_rotation(M)
    assert np.all(sp.is_rotation(Rn, tol=1e-12))
    # Polar factor: Rnᵀ M is symmetric positive definite (nearest rotation).
    S = np.swapaxes(Rn, -1, -2) @ M
    np.testing.assert_allclose(S, np.swapaxes(S, -1, -2), atol=1e-12)
    assert np.all(np.linalg.eigvalsh(0.5 * (S + np.swapaxes(S, -1, -2))) > 0)
    np.testing.assert_allclose(sp.normalize_rotation(R), R, atol=1e-14)


def test_normalize_rotation_of_reflection_is_proper():
    Rn = sp.normalize_rotation(np.diag([1.0, 1.0, -1.0]))
    assert sp.is_rotation(Rn, tol=1e-12)


def test_normalize_transform():
    T = sp.transform(sp.roty(0.2), [1.0, 2.0, 3.0])
    M = T.copy()
    M[:3, :3] *= 1.0001
    M[3] = [1e-9, 0.0, 0.0, 1.0]
    Tn = sp.normalize_transform(M)
    assert sp.is_transform(Tn, tol=1e-12)
    np.testing.assert_allclose(Tn, T, atol=1e-12)


@pytest.mark.parametrize(
    ("fn", "arg"),
    [
        (sp.rotx, np.linspace(0, 1, 6).reshape(3, 2)),
        (sp.inv, sp.transform(sp.rotx(np.arange(6.0).reshape(3, 2)), np.ones(3))),
        (sp.normalize_rotation, sp.rotz(np.arange(6.0).reshape(3, 2)) * 1.01),
    ],
)
def test_batch_equals_loop(fn, arg):
    out = fn(arg)
    for idx in np.ndindex(*out.shape[:(2)]):
        np.testing.assert_allclose(out[idx], fn(arg[idx]), atol=1e-15)
