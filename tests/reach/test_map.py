"""Maps in this process: the planar 3R against its analytic workspace, queries, files."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import armature as am
from armature.reach import MapFileError

L1, L2, L3 = 1.0, 0.6, 0.3
K = 12


@pytest.fixture(scope="module")
def planar():
    robot = am.models.planar3r(L1, L2, L3)
    m = am.reachability(robot, voxel=0.2, orientations=K, client="local-process",
                        progress=False)  # fmt: skip
    return robot, m


@pytest.fixture(scope="module")
def ur5_map():
    robot = am.models.ur5()
    m = am.reachability(robot, voxel=0.2, orientations=16, client="local-process",
                        progress=False)  # fmt: skip
    return robot, m


def _wrist_radius(m):
    """|wrist| of every (voxel, planar angle) target: tip minus l3 along the tool x axis."""
    c = m.centres()[..., :2].reshape(-1, 2)
    phi = 2 * np.pi * np.arange(K) / K
    w = c[:, None, :] - L3 * np.stack([np.cos(phi), np.sin(phi)], axis=-1)[None]
    return np.linalg.norm(w, axis=-1)


def test_planar_3r_matches_its_analytic_workspace(planar):
    """The planar 3R (unbounded joints) reaches a tip pose (p, phi) iff its wrist p - l3 e(phi)
    lies in the 2R annulus |l1 - l2| <= r <= l1 + l2: every bit of the map is that rule,
    except targets within 1 mm of the annulus's circles (singular, fully stretched or
    folded: left out as boundary cases)."""
    _, m = planar
    assert m.meta["planar"] and m.shape[2] == 1 and m.n_orientations == K
    rw = _wrist_radius(m)
    analytic = (rw >= abs(L1 - L2)) & (rw <= L1 + L2)
    got = m.reached().reshape(-1, K)
    edge = (np.abs(rw - abs(L1 - L2)) < 1e-3) | (np.abs(rw - (L1 + L2)) < 1e-3)
    assert analytic.sum() > 1000 and (~analytic).sum() > 1000
    wrong = (got != analytic) & ~edge
    assert not wrong.any(), f"{wrong.sum()} bits differ from the analytic rule"
    # the annuli of the tip: reachable in some orientation for r in [0.1, 1.9], in every
    # orientation (dexterous) for r in [l1 - l2 + l3, l1 + l2 - l3] = [0.7, 1.3]
    r = np.linalg.norm(m.centres()[..., :2], axis=-1)
    s = m.scores
    inner, outer = abs(L1 - L2) - L3, L1 + L2 + L3
    dex_in, dex_out = abs(L1 - L2) + L3, L1 + L2 - L3
    assert (s[(r < inner) | (r > outer)] == 0).all() and (r > outer).sum() > 50
    well = (r > dex_in + 1e-3) & (r < dex_out - 1e-3)
    assert well.sum() > 20 and (s[well] == 1).all()
    dex = np.linalg.norm(m.dexterous()[:, :2], axis=-1)
    assert dex.size and dex.min() >= dex_in - m.voxel and dex.max() <= dex_out + m.voxel
    reach = np.linalg.norm(m.reachable()[:, :2], axis=-1)
    assert reach.max() <= outer and reach.min() >= inner


def test_score_of_points(planar):
    _, m = planar
    c = m.centres().reshape(-1, 3)
    np.testing.assert_array_equal(m.score(c), m.scores.reshape(-1))
    # a point inside a voxel has that voxel's score; off the grid (beside, above) scores 0
    jitter = np.array([0.4, -0.4, 0.3]) * m.voxel
    np.testing.assert_array_equal(m.score(c + jitter), m.scores.reshape(-1))
    assert m.score([10.0, 0.0, 0.0]) == 0.0
    assert m.score([1.0, 0.0, 0.5]) == 0.0
    assert m.score([1.0, 0.0, 0.0]) == 1.0
    with pytest.raises(am.InputError, match="xyz"):
        m.score([1.0, 2.0])


def test_pose_reached_at_the_nearest_orientation(planar):
    """A pose near a voxel centre, turned less than half the set's spacing from one member,
    is looked up as that (voxel, orientation) bit."""
    _, m = planar
    rng = np.random.default_rng(3)
    flat = rng.integers(0, np.prod(m.shape), 300)
    k = rng.integers(0, K, 300)
    turn = rng.uniform(-0.4, 0.4, 300) * (2 * np.pi / K)
    c, s = np.cos(turn), np.sin(turn)
    Rz = np.zeros((300, 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s, s, c, 1
    Ts = np.tile(np.eye(4), (300, 1, 1))
    Ts[:, :3, :3] = Rz @ m.orientations[k]
    shift = rng.uniform(-0.4, 0.4, (300, 3)) * [m.voxel, m.voxel, 0.0]
    Ts[:, :3, 3] = m.centres().reshape(-1, 3)[flat] + shift
    want = m.reached().reshape(-1, K)[flat, k]
    assert want.any() and not want.all()
    np.testing.assert_array_equal(m.pose_reached(Ts), want)
    assert m.pose_reached(Ts[0]) == want[0]
    far = Ts.copy()
    far[:, 0, 3] += 10.0
    assert not m.pose_reached(far).any()


def test_slices_and_plots(planar, tmp_path):
    _, m = planar
    s = m.slice(z=0.0)
    assert s.values.shape == m.shape[:2] and s.axes == ("x", "y") and s.fixed[0] == "z"
    ax = s.plot(path=tmp_path / "slice.png")
    assert ax.get_xlabel() == "x [m]" and len(ax.images) == 1
    assert (tmp_path / "slice.png").stat().st_size > 1000
    sx = m.slice(x=1.0)
    assert sx.values.shape == (m.shape[1], 1) and sx.axes == ("y", "z")
    ax3 = m.plot3d(path=tmp_path / "cloud.png")
    assert ax3.get_zlabel() == "z [m]"
    with pytest.raises(am.InputError, match="off the grid"):
        m.slice(z=0.5)
    with pytest.raises(am.InputError, match="exactly one"):
        m.slice(x=0.0, z=0.0)


def test_save_load_round_trip(planar, tmp_path):
    _, m = planar
    path = m.save(tmp_path / "map.npz")
    back = am.ReachabilityMap.load(path)
    assert np.array_equal(back.bits, m.bits) and np.array_equal(back.scores, m.scores)
    np.testing.assert_array_equal(back.origin, m.origin)
    assert back.voxel == m.voxel and back.shape == m.shape and back.meta == m.meta
    np.testing.assert_array_equal(back.orientations, m.orientations)
    with np.load(path) as z:  # the documented fields, plain arrays
        for k in ("scores", "counts", "origin", "voxel", "shape", "orientations", "robot",
                  "robot_hash", "solver", "tol_pos", "tol_rot", "seed", "version"):  # fmt: skip
            assert k in z.files


def test_load_rejects_corrupt_and_foreign_files(planar, tmp_path):
    _, m = planar
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file at all")
    with pytest.raises(MapFileError, match="junk.npz"):
        am.ReachabilityMap.load(junk)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.zeros(3))
    with pytest.raises(MapFileError, match="foreign.npz.*missing"):
        am.ReachabilityMap.load(foreign)
    with pytest.raises(MapFileError, match="no such file"):
        am.ReachabilityMap.load(tmp_path / "absent.npz")
    good = m.save(tmp_path / "good.npz")
    with np.load(good) as z:
        d = {k: z[k] for k in z.files}
    d["counts"] = d["counts"] + 1
    bad = tmp_path / "tampered.npz"
    np.savez_compressed(bad, **d)
    with pytest.raises(MapFileError, match="tampered.npz.*counts"):
        am.ReachabilityMap.load(bad)
    d["counts"] = d["counts"] - 1
    d["bits"] = np.array([object()], dtype=object)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, **d)
    with pytest.raises(MapFileError, match="pickled.npz"):
        am.ReachabilityMap.load(pickled)


def test_best_base_positions(ur5_map):
    robot, m = ur5_map
    b0 = np.array([0.4, -0.2, 0.0])
    q = np.array([[0.3, -1.2, 1.3, -0.4, 1.2, 0.2], [-0.4, -1.0, 1.0, -0.5, 1.4, -0.3],
                  [0.1, -1.4, 1.6, -0.9, 1.1, 0.6]])  # fmt: skip
    Ts = robot.fk(q)
    Ts[:, :3, 3] += b0  # the task poses of a robot standing at b0
    cands = np.array([b0 + [5.0, 0, 0], b0, b0 + [0.0, 0.0, 3.0]])
    bp = m.best_base_positions(Ts, candidates=cands, top=3, verify=True, robot=robot)
    np.testing.assert_array_equal(bp.positions[0], b0)
    assert bp.scores[0] > 0 and bp.verified is not None and bp.verified[0]
    assert (bp.scores[1:] == 0).all() and not bp.reachable[1:].any() and not bp.verified[1:].any()
    # the default candidates: a grid in the plane z = 0, best first
    best = m.best_base_positions(Ts, top=5)
    assert best.positions.shape == (5, 3) and (best.positions[:, 2] == 0).all()
    assert best.reachable[0] and (np.diff(best.scores[best.reachable]) <= 0).all()
    with pytest.raises(am.InputError, match="robot"):
        m.best_base_positions(Ts, verify=True)
    with pytest.raises(am.InputError, match="not the kinematics"):
        m.best_base_positions(Ts, top=1, verify=True, robot=am.models.puma560())


def test_bad_arguments():
    r = am.models.planar3r()
    with pytest.raises(am.InputError, match="voxel"):
        am.reachability(r, voxel=0.0, client="local-process")
    with pytest.raises(am.InputError, match="solver"):
        am.reachability(r, solver="magic", client="local-process")
    with pytest.raises(am.InputError, match="orientations"):
        am.reachability(r, orientations=np.ones((2, 3, 3)), client="local-process")
    with pytest.raises(am.InputError, match="chunk_size"):
        am.reachability(r, chunk_size=0, client="local-process")


def test_progress_bar_on_stderr(capsys):
    m = am.reachability(am.models.planar3r(), voxel=0.5, orientations=4, chunk_size=10,
                        client="local-process", progress=True)  # fmt: skip
    err = capsys.readouterr().err
    n = -(-int(np.prod(m.shape)) // 10)
    assert "planar3r" in err and f"{n}/{n}" in err and "chunks" in err
