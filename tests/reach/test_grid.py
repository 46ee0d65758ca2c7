"""The grid, the orientation sets and the plane of a planar arm."""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature.reach._grid import (
    grid_from_bounds,
    planar_orientations,
    plane_of,
    reach_ball,
    so3_orientations,
)


def _angle(A, B):
    tr = np.einsum("...ij,...ij->...", A, B)
    return np.arccos(np.clip(0.5 * (tr - 1.0), -1.0, 1.0))


def test_so3_set_is_rotations_deterministic_and_covers_so3():
    R = so3_orientations(64)
    assert R.shape == (64, 3, 3)
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    assert np.array_equal(R, so3_orientations(64))
    # covering: every rotation is near one of the set (a ball of radius 0.67 rad holds 1/64
    # of SO(3), (r - sin r) / pi; the spiral's worst probe here is ~1 rad, a clumped set's
    # far more)
    rng = np.random.default_rng(0)
    q = rng.normal(size=(2000, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    probe = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)  # fmt: skip
    nearest = _angle(R[None], probe[:, None]).min(axis=1)
    assert nearest.max() < 1.1 and nearest.mean() < 0.6
    # and no two members almost coincide
    pair = _angle(R[:, None], R[None])
    assert pair[~np.eye(64, dtype=bool)].min() > 0.5


def test_planar_set_turns_about_z():
    R0 = am.models.planar3r().fk(np.zeros(3))[:3, :3]
    R = planar_orientations(8, R0)
    np.testing.assert_allclose(_angle(R[1:], R[:-1]), 2 * np.pi / 8, atol=1e-12)
    np.testing.assert_allclose(R[:, 2, 2], 1.0)


def test_plane_of_planar_and_spatial_arms():
    p = plane_of(am.models.planar3r())
    assert p is not None and p.z == pytest.approx(0.0, abs=1e-12)
    assert plane_of(am.models.ur5()) is None
    assert plane_of(am.models.panda()) is None


def test_grid_from_bounds_and_bad_bounds():
    g = grid_from_bounds([[0, 0, 0], [1.0, 0.5, 0]], 0.25)
    assert g.shape == (5, 3, 1)
    c = g.centres()
    assert c.shape == (15, 3)
    np.testing.assert_allclose(c[-1], [1.0, 0.5, 0.0])
    with pytest.raises(am.InputError, match="bounds"):
        grid_from_bounds([[0, 0, 0], [-1, 1, 1]], 0.1)
    with pytest.raises(am.InputError, match="shape"):
        grid_from_bounds([0, 0, 0], 0.1)


@pytest.mark.parametrize("name", ["planar3r", "puma560", "ur5", "panda", "iiwa14_urdf",
                                  "kuka_kr6", "stanford"])  # fmt: skip
def test_reach_ball_holds_every_tool_position(name):
    """The ball is a bound, not a sample: 20,000 random configurations (and the stretched
    planar arm, which touches it) stay inside."""
    robot = am.models.get(name)
    centre, radius = reach_ball(robot)
    p = robot.fk(robot.random_q(20000, seed=7))[:, :3, 3]
    d = np.linalg.norm(p - centre, axis=1)
    assert d.max() <= radius * (1 + 1e-12)
    if name == "planar3r":  # all links in a line: the bound is met
        assert np.linalg.norm(robot.fk(np.zeros(3))[:3, 3] - centre) == pytest.approx(radius)


def test_pruning_changes_no_closed_form_bit(monkeypatch):
    """Pruned targets are ones IK cannot reach: the closed-form UR5's map is the same with
    the ball as without it (the closed form has no seeds to shift)."""
    import armature.reach._api as api

    robot = am.models.ur5()
    kw = {"voxel": 0.2, "orientations": 8, "client": "local-process", "progress": False}
    pruned = am.reachability(robot, **kw)
    monkeypatch.setattr(api, "reach_ball", lambda robot: None)
    full = am.reachability(robot, **kw)
    assert np.array_equal(pruned.bits, full.bits) and pruned.scores.max() == 1.0
    centre, radius = reach_ball(robot)
    far = np.linalg.norm(pruned.centres() - centre, axis=-1) > radius
    assert far.sum() > 100  # the default box's corners are pruned
