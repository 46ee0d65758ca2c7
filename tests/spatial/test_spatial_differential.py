"""Paul's differential motion: Δ, frame changes of Δ, Δ from two poses, Jacobian frames."""

from __future__ import annotations

import os

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armature.spatial as sp
from armature._errors import InputError

SETTINGS = settings(
    derandomize=True,
    max_examples=int(os.environ.get("ARMATURE_HYPOTHESIS_EXAMPLES", "40")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
BATCHES = st.sampled_from([(), (1,), (3, 2)])


def vectors(batch, lo=-1.0, hi=1.0):
    return hnp.arrays(np.float64, batch + (3,), elements=st.floats(lo, hi, allow_subnormal=False))


def poses(batch):
    xi = hnp.arrays(np.float64, batch + (6,), elements=st.floats(-3, 3, allow_subnormal=False))
    return xi.map(sp.se3_exp)


def cases():
    """(T, d, δ) sharing a batch shape."""
    return BATCHES.flatmap(lambda b: st.tuples(poses(b), vectors(b), vectors(b)))


@SETTINGS
@given(c=cases())
def test_delta_matrix_and_differential_transform(c):
    T, d, delta = c
    D = sp.delta_matrix(d, delta)
    np.testing.assert_array_equal(D, sp.se3_hat(np.concatenate([d, delta], axis=-1)))
    np.testing.assert_array_equal(D[..., 3, :], 0.0)
    np.testing.assert_allclose(sp.differential_transform(T, d, delta), D @ T, atol=1e-15)
    np.testing.assert_allclose(sp.tool_differential_transform(T, d, delta), T @ D, atol=1e-15)


@SETTINGS
@given(c=cases())
def test_delta_in_frame_is_similarity(c):
    T, d, delta = c
    dT, deltaT = sp.delta_in_frame(T, d, delta)
    assert dT.shape == d.shape and deltaT.shape == delta.shape
    D = sp.delta_matrix(d, delta)
    np.testing.assert_allclose(sp.delta_matrix(dT, deltaT), sp.inv(T) @ D @ T, atol=1e-13)
    # Same as the inverse adjoint on the twist (d, δ).
    xi = np.concatenate([d, delta], axis=-1)
    np.testing.assert_allclose(
        np.concatenate([dT, deltaT], axis=-1),
        (sp.adjoint_inv(T) @ xi[..., None])[..., 0],
        atol=1e-13,
    )
    # Both forms give the same dT.
    np.testing.assert_allclose(
        sp.tool_differential_transform(T, dT, deltaT),
        sp.differential_transform(T, d, delta),
        atol=1e-13,
    )
    back = sp.delta_from_frame(T, dT, deltaT)
    np.testing.assert_allclose(back[0], d, atol=1e-13)
    np.testing.assert_allclose(back[1], delta, atol=1e-13)


@SETTINGS
@given(c=cases())
def test_delta_from_transforms_exact_and_first_order(c):
    T0, d, delta = c
    # Exactly: T1 = exp(Δ) T0 gives back (d, δ) (angles < π).
    T1 = sp.se3_exp(np.concatenate([d, delta], axis=-1)) @ T0
    d2, delta2 = sp.delta_from_transforms(T0, T1)
    np.testing.assert_allclose(d2, d, atol=1e-12)
    np.testing.assert_allclose(delta2, delta, atol=1e-12)
    # First order: T1 - T0 = Δ T0 + O(ε²), for a small motion of size ε.
    errs = []
    for eps in (1e-3, 1e-4):
        T1 = sp.se3_exp(eps * np.concatenate([d, delta], axis=-1)) @ T0
        ds, dels = sp.delta_from_transforms(T0, T1)
        np.testing.assert_allclose(ds, eps * d, atol=1e-14 * (1.0 + np.max(np.abs(T0))))
        first = sp.differential_transform(T0, ds, dels)
        errs.append(np.max(np.abs((T1 - T0) - first)))
    scale = 1.0 + np.max(np.abs(T0))
    assert errs[0] <= 10 * scale * 1e-6
    assert errs[1] <= 10 * scale * 1e-8


@SETTINGS
@given(c=cases())
def test_tool_delta_from_transforms(c):
    T0, d, delta = c
    T1 = T0 @ sp.se3_exp(np.concatenate([d, delta], axis=-1))
    dT, deltaT = sp.tool_delta_from_transforms(T0, T1)
    np.testing.assert_allclose(dT, d, atol=1e-12)
    np.testing.assert_allclose(deltaT, delta, atol=1e-12)
    via_base = sp.delta_in_frame(T0, *sp.delta_from_transforms(T0, T1))
    np.testing.assert_allclose(via_base[0], dT, atol=1e-12)
    np.testing.assert_allclose(via_base[1], deltaT, atol=1e-12)


def test_delta_in_frame_closed_form_example():
    # Paul's textbook form: ᵀδ = Rᵀδ, ᵀd = Rᵀ(δ × p + d).
    T = sp.transform(sp.rotz(np.pi / 2), [10.0, 5.0, 0.0])
    d, delta = np.array([1.0, 0.0, 0.5]), np.array([0.0, 0.0, 0.1])
    dT, deltaT = sp.delta_in_frame(T, d, delta)
    R, p = T[:3, :3], T[:3, 3]
    np.testing.assert_allclose(deltaT, R.T @ delta, atol=1e-15)
    np.testing.assert_allclose(dT, R.T @ (np.cross(delta, p) + d), atol=1e-15)


@SETTINGS
@given(
    c=BATCHES.flatmap(
        lambda b: st.tuples(
            poses(b),
            hnp.arrays(np.float64, b + (6, 4), elements=st.floats(-2, 2, allow_subnormal=False)),
            vectors(b),
        )
    )
)
def test_jacobian_frame_change(c):
    T, J, shift = c
    R = T[..., :3, :3]
    # Rotate only: rows [v; w] both rotated.
    Jr = sp.jacobian_frame_change(J, R)
    np.testing.assert_allclose(Jr[..., :3, :], R @ J[..., :3, :], atol=1e-14)
    np.testing.assert_allclose(Jr[..., 3:, :], R @ J[..., 3:, :], atol=1e-14)
    # Shift: v of the point o + shift is v + w × shift, column by column.
    Js = sp.jacobian_frame_change(J, np.broadcast_to(np.eye(3), R.shape), shift)
    v, w = J[..., :3, :], J[..., 3:, :]
    expect = v + np.swapaxes(np.cross(np.swapaxes(w, -1, -2), shift[..., None, :]), -1, -2)
    np.testing.assert_allclose(Js[..., :3, :], expect, atol=1e-14)
    np.testing.assert_array_equal(Js[..., 3:, :], w)
    # Base → tool axes agrees with delta_in_frame on each column's differential motion:
    # a column [v_tip; w] is the motion d = v_tip - w × p of the base origin.
    p = T[..., :3, 3]
    Jt = sp.jacobian_frame_change(J, np.swapaxes(R, -1, -2))
    for k in range(J.shape[-1]):
        d = v[..., k] - np.cross(w[..., k], p)
        dT, deltaT = sp.delta_in_frame(T, d, w[..., k])
        np.testing.assert_allclose(Jt[..., :3, k], dT, atol=1e-12)
        np.testing.assert_allclose(Jt[..., 3:, k], deltaT, atol=1e-13)


def test_jacobian_frame_change_broadcasts_one_rotation():
    J = np.arange(5 * 6 * 2, dtype=float).reshape(5, 6, 2)
    out = sp.jacobian_frame_change(J, sp.rotx(0.3))
    assert out.shape == (5, 6, 2)
    with pytest.raises(InputError, match="6, n"):
        sp.jacobian_frame_change(J[..., :5, :], sp.rotx(0.3))
