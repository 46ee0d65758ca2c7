import argparse
import json

import numpy as np
import pytest

import armature as am
from armature.cli import _ik
from armature.ik import workspace


def test_workspace_planar():
    """The lecture's planar 3R (1, 0.8, 0.3): reachable within 2.1 m; dexterous (every
    in-plane orientation) exactly the annulus 0.2 + 0.3 ≤ |p| ≤ 1.8 − 0.3."""
    robot = am.models.planar3r(1.0, 0.8, 0.3)
    ws = workspace(robot, n=20_000, seed=0)
    r = np.linalg.norm(ws.points[:, :2], axis=1)
    assert r.max() <= 2.1 + 1e-9 and np.abs(ws.points[:, 2]).max() < 1e-12
    assert ws.coverage.shape[0] == ws.voxel_centres.shape[0]
    assert ws.orientations.shape == (24, 3, 3)
    rd = np.linalg.norm(ws.dexterous[:, :2], axis=1)
    assert len(rd) > 50 and rd.min() >= 0.5 - 1e-6 and rd.max() <= 1.5 + 1e-6
    rc = np.linalg.norm(ws.voxel_centres[:, :2], axis=1)
    inside = (rc > 0.55) & (rc < 1.45)
    assert (ws.coverage[inside] == 1.0).mean() >= 0.95  # a few restarts a probe: an estimate
    assert (ws.coverage[rc > 1.5 + 1e-6] < 1.0).all()


def test_workspace_spatial_and_plot(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from armature.ik import plot_workspace

    robot = am.models.ur5()
    ws = workspace(robot, n=20_000, seed=1)
    R = ws.orientations
    assert np.allclose(R @ R.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert ((ws.coverage >= 0) & (ws.coverage <= 1)).all() and len(ws.dexterous) > 0
    reach = np.linalg.norm(ws.points, axis=1).max()
    assert np.linalg.norm(ws.dexterous, axis=1).max() < reach
    assert len(ws.dexterous) < len(ws.voxel_centres)  # the rim is reachable, not dexterous
    ax = plot_workspace(ws)
    ax.figure.savefig(tmp_path / "ws.png")
    assert (tmp_path / "ws.png").stat().st_size > 1000
    with pytest.raises(am.InputError):
        workspace(robot, n=10, threshold=0.0)


def test_workspace_deterministic():
    robot = am.models.ur5()
    a = workspace(robot, n=2000, seed=3)
    b = workspace(robot, n=2000, seed=3)
    assert np.array_equal(a.points, b.points)


def _run(argv, capsys):
    p = argparse.ArgumentParser()
    _ik.register(p.add_subparsers())
    ns = p.parse_args(argv)
    rc = ns.func(ns)
    return rc, capsys.readouterr()


def test_cli_all_json(capsys):
    robot = am.models.puma560()
    T = robot.fk(np.array([0.2, 0.5, -0.9, 0.4, 0.6, -0.3]))
    rc, out = _run(["ik", "puma560", "--matrix", *map(str, T.ravel()), "--all", "--json"], capsys)
    assert rc == 0
    data = json.loads(out.out)
    assert data["solutions"] and len(data["solutions"][0]["config"]) == 3


def test_cli_pose_numeric(capsys):
    rc, out = _run(["ik", "panda", "--pose", "0.4", "0.2", "0.4", "3.14", "0", "0"], capsys)
    assert rc == 0 and "solved" in out.out


def test_cli_unreachable_exit_code(capsys):
    rc, out = _run(["ik", "ur5", "--pose", "5", "0", "0", "0", "0", "0"], capsys)
    assert rc == 1
    rc, out = _run(["ik", "ur5", "--pose", "5", "0", "0", "0", "0", "0", "--json"], capsys)
    data = json.loads(out.out)
    assert rc == 1 and data["status"] == "unreachable" and not data["success"]


def test_cli_bad_robot(capsys):
    # bad input is turned into one line and exit 2 by the command line's main()
    from armature.cli import main

    rc = main(["ik", "no_such_robot", "--pose", "0", "0", "0", "0", "0", "0"])
    err = capsys.readouterr().err
    assert rc == 2 and "no_such_robot" in err and err.startswith("armature: error:")
    assert len(err.strip().splitlines()) == 1
