"""The per-cycle float maths against the array forms of armature.spatial."""

from __future__ import annotations

import numpy as np
import pytest

from armature.control._scalar import exp_pose, log_rel, pose_problem, unwrap
from armature.control._transform import check_pose
from armature.spatial import so3_exp, so3_log

# the float forms do the same operations as the array forms, reordered: a few ulps of the
# unit-sized entries
EPS = 1e-14


def _rotations(rng, n):
    # every regime: tiny (the series), generic, and within 1e-3 of π (the careful branch)
    for th in [0.0, 1e-9, 1e-5, *rng.uniform(0.1, 3.0, n), np.pi - 1e-3, np.pi]:
        a = rng.normal(size=3)
        yield a / np.linalg.norm(a) * th


def test_exp_pose_and_log_rel_match_so3_exp_and_log():
    rng = np.random.default_rng(42)
    for w0 in _rotations(rng, 20):
        R0 = so3_exp(w0)
        for w in _rotations(rng, 5):
            x = [*rng.normal(size=3), *w]
            T = exp_pose(R0.tolist(), x, np.eye(4))
            assert np.allclose(T[:3, :3], R0 @ so3_exp(w), rtol=0, atol=EPS * 10)
            assert np.array_equal(T[:3, 3], x[:3]) and np.array_equal(T[3], [0, 0, 0, 1])
            back = np.array(log_rel(R0.tolist(), T))
            assert np.array_equal(back[:3], x[:3])
            ref = so3_log(R0.T @ T[:3, :3])
            # near π, w and −w are the same rotation: compare the rotations
            assert np.allclose(so3_exp(back[3:]), so3_exp(ref), rtol=0, atol=1e-12)
            if np.linalg.norm(w) < 3.0:
                assert np.allclose(back[3:], ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("A", "why"),
    [
        (np.eye(3), "(4, 4)"),
        (np.where(np.eye(4) > 0, np.nan, 0.0), "non-finite"),
        (np.vstack([np.eye(4)[:3], [0, 0, 0.1, 1]]), "last row"),
        (np.diag([1.0, 1.0, 1.0 + 1e-5, 1.0]), "orthonormal"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "orthonormal"),  # a reflection
    ],
)
def test_pose_problem_names_each_fault(A, why):
    assert why in pose_problem(np.asarray(A, np.float64))


def test_pose_problem_accepts_rotations_within_the_tolerance():
    R = so3_exp(np.array([0.3, -1.2, 2.0]))
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [1.0, 2.0, 3.0]
    assert pose_problem(T) is None
    T[0, 0] += 5e-7  # inside the 1e-6 orthonormality bound
    assert pose_problem(T) is None
    assert check_pose(T, "T") is not T


def test_unwrap_moves_only_revolute_joints_within_limits():
    lo, hi = [-10.0, -10.0, -1.0, -10.0], [10.0, 10.0, 0.55, 10.0]
    rev = [True, False, True, True]
    q0 = [3.0, 3.0, 0.5, 0.0]
    q = [-3.1, -3.1, 0.5 - 2 * np.pi + 0.1, 0.2]
    out = unwrap(list(q), q0, rev, lo, hi)
    assert out[0] == pytest.approx(-3.1 + 2 * np.pi, abs=1e-15)
    assert out[1] == -3.1  # prismatic: left alone
    assert out[2] == q[2]  # the unwrapped value would leave the limits
    assert out[3] == 0.2  # within π of its seed: untouched, bit for bit
