import argparse
import json

import numpy as np

import armature as am
from armature.cli import _ik
from armature.ik import workspace


def test_workspace_planar():
    robot = am.models.planar3r(1.0, 0.8, 0.3)
    ws = workspace(robot, n=20_000, seed=0)
    r = np.linalg.norm(ws.points[:, :2], axis=1)
    assert r.max() <= 2.1 + 1e-9 and np.abs(ws.points[:, 2]).max() < 1e-12
    assert ws.coverage.shape[0] == ws.voxel_centres.shape[0]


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


def test_cli_bad_robot(capsys):
    rc, out = _run(["ik", "no_such_robot", "--pose", "0", "0", "0", "0", "0", "0"], capsys)
    assert rc == 2 and "no_such_robot" in out.err
