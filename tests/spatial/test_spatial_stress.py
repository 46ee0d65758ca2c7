"""Stress corpus for every rotation conversion (STYLE 13).

Seed 42; the count comes from ``ARMATURE_STRESS_N`` (small by default, larger in CI). The
corpus mixes uniform rotations with the pathological ones: identity, tiny angles, half
turns, π - ε, and RPY / ZYZ gimbal lock. Invariants: no NaN, every output rotation
orthonormal to 1e-12, every round trip back to the same matrix. A failure prints the input.
"""

from __future__ import annotations

import os

import numpy as np

import armature.spatial as sp

N = int(os.environ.get("ARMATURE_STRESS_N", "2000"))
PI = np.pi


def corpus(n: int) -> np.ndarray:
    rng = np.random.default_rng(42)
    q = rng.standard_normal((n, 4))
    uniform = sp.quat_to_rotation(q / np.linalg.norm(q, axis=-1, keepdims=True))
    axes = rng.standard_normal((n, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angle_sets = [
        10.0 ** rng.uniform(-16, -3, n),
        PI - 10.0 ** rng.uniform(-16, -3, n),
        np.full(n, PI),
    ]
    special = [sp.axis_angle_to_rotation(axes, a) for a in angle_sets]
    yaw, roll = rng.uniform(-PI, PI, (2, n))
    lock = np.where(rng.random(n) < 0.5, PI / 2, -PI / 2) + rng.choice([0, 1e-15, 1e-9], n)
    special.append(sp.rpy_to_rotation(np.stack([roll, lock, yaw], axis=-1)))
    theta = rng.choice([0.0, 1e-15, 1e-9, PI - 1e-9, PI], n)
    special.append(sp.zyz_to_rotation(np.stack([yaw, theta, roll], axis=-1)))
    exact = np.stack([np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1])])
    return np.concatenate([uniform, *special, exact])


def check(name: str, R: np.ndarray, back: np.ndarray, atol: float = 1e-12) -> None:
    err = np.max(np.abs(back - R), axis=(-2, -1))
    bad = ~(err <= atol) | ~sp.is_rotation(back, tol=1e-12)
    if np.any(bad):
        i = int(np.argwhere(bad)[0, 0])
        raise AssertionError(
            f"{name}: {int(bad.sum())} failures; first R = {R[i].tolist()!r}, err = {err[i]:.3g}"
        )


def test_stress_round_trips():
    R = corpus(N)
    assert np.all(sp.is_rotation(R, tol=1e-12))
    check("rpy", R, sp.rpy_to_rotation(sp.rotation_to_rpy(R)))
    both = sp.rotation_to_rpy_all(R)
    check("rpy branch 2", R, sp.rpy_to_rotation(both[:, 1]))
    check("zyz", R, sp.zyz_to_rotation(sp.rotation_to_zyz(R)))
    check("zyz branch 2", R, sp.zyz_to_rotation(sp.rotation_to_zyz_all(R)[:, 1]))
    q = sp.rotation_to_quat(R)
    assert np.all(q[:, 0] >= 0)
    check("quat", R, sp.quat_to_rotation(q))
    check("so3", R, sp.so3_exp(sp.so3_log(R)))
    axis, angle = sp.rotation_to_axis_angle(R)
    assert np.all((angle >= 0) & (angle <= PI))
    check("axis-angle", R, sp.axis_angle_to_rotation(axis, angle))
    axes, angles = sp.rotation_to_axis_angle_all(R)
    check("axis-angle 2", R, sp.axis_angle_to_rotation(axes[:, 1], angles[:, 1]))
    T = sp.transform(R, np.ones(3))
    check("se3", T[:, :3, :3], sp.se3_exp(sp.se3_log(T))[:, :3, :3])
    np.testing.assert_allclose(sp.se3_exp(sp.se3_log(T))[:, :3, 3], 1.0, atol=1e-12)
