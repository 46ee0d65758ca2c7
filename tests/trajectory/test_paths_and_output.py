"""toppra paths, soft limits, export formats, plots and the CLI command."""

from __future__ import annotations

import json

import numpy as np
import pytest
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint

import armature as am
from armature.trajectory import plan_joint, plan_path

PANDA = am.models.panda()


def _waypoints(n, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = PANDA.lower + 0.3, PANDA.upper - 0.3
    return rng.uniform(lo, hi, (n, 7))


def test_plan_path_limits_and_matches_toppra():
    Q = _waypoints(6)
    tr = plan_path(PANDA, Q)
    t = np.linspace(0, tr.duration, 5001)
    q, qd, qdd = tr.sample(t)
    v, a = PANDA.velocity_limits, PANDA.acceleration_limits
    assert np.all(np.abs(qd) <= v * (1 + 1e-9))
    assert np.all(np.abs(qdd) <= a * (1 + 1e-9))
    np.testing.assert_allclose(q[[0, -1]], Q[[0, -1]], atol=1e-9)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-9)
    # the same answer as toppra's own trajectory (up to the uniform correction factor)
    ss = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    path = ta.SplineInterpolator(ss / ss[-1], Q, bc_type="clamped")
    inst = algo.TOPPRA([constraint.JointVelocityConstraint(np.column_stack([-v, v])),
                        constraint.JointAccelerationConstraint(np.column_stack([-a, a]))],
                       path, parametrizer="ParametrizeConstAccel")  # fmt: skip
    ref = inst.compute_trajectory(0, 0)
    assert tr.duration == pytest.approx(ref.duration, rel=2e-2)
    # passes through every waypoint
    for p in Q:
        assert np.abs(tr.position(np.linspace(0, tr.duration, 20001)) - p).max(1).min() < 5e-3


def test_plan_path_20_waypoints():
    tr = plan_path(PANDA, _waypoints(20, seed=3))
    assert tr.duration > 0 and tr.profile == "toppra"


def test_soft_limits_from_safety_controller(make_chain):
    r = make_chain(2, safety=True)
    # soft limits ±1.5 inside hard ±2.5: a goal beyond the soft limit is refused
    with pytest.raises(am.JointLimitError) as info:
        plan_joint(r, [0, 0], [2.0, 0], "trapezoid", a_max=2.0)
    assert info.value.joint == "j0" and info.value.upper == 1.5
    assert plan_joint(r, [0, 0], [2.0, 0], "trapezoid", a_max=2.0, soft_limits=False)
    # near the soft limit the velocity stays within k_position * (soft_upper - q)
    tr = plan_joint(r, [0, 0], [1.45, 0], "jerk", a_max=5.0, j_max=50.0)
    t = np.linspace(0, tr.duration, 5001)
    q, qd = tr.position(t)[:, 0], tr.velocity(t)[:, 0]
    assert np.all(qd <= 5.0 * (1.5 - q) + 1e-9)
    assert np.all(qd >= -5.0 * (q + 1.5) - 1e-9)


def test_soft_limits_pr2(robots_dir):
    pr2 = am.Robot.from_urdf(robots_dir / "pr2.urdf", tip="r_gripper_palm_link",
                             base="torso_lift_link")  # fmt: skip
    sc = {j.name: j.safety for j in pr2.description.joints if j.safety is not None}
    i = next(k for k, n in enumerate(pr2.joint_names) if n in sc and np.isfinite(pr2.upper[k]))
    name = pr2.joint_names[i]
    q0 = np.clip(np.zeros(pr2.dof), pr2.lower + 0.2, pr2.upper - 0.2)
    for k, n in enumerate(pr2.joint_names):
        if n in sc:
            q0[k] = np.clip(q0[k], sc[n].soft_lower_limit + 0.05, sc[n].soft_upper_limit - 0.05)
    q1 = q0.copy()
    q1[i] = sc[name].soft_upper_limit - 0.01
    tr = plan_joint(pr2, q0, q1, "quintic", v_max=1.0, a_max=2.0)
    t = np.linspace(0, tr.duration, 5001)
    q, qd = tr.position(t)[:, i], tr.velocity(t)[:, i]
    kp = sc[name].k_position
    assert np.all(q <= sc[name].soft_upper_limit + 1e-12)
    assert np.all(qd <= kp * (sc[name].soft_upper_limit - q) + 1e-9)


def test_exports(tmp_path):
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    tr = plan_joint(PANDA, q0, q0 + 0.2, "jerk")
    d = json.loads(tr.to_json(str(tmp_path / "t.json"), hz=100))
    assert d["joint_names"] == list(PANDA.joint_names)
    assert len(d["positions"]) == len(d["t"]) and d["t"][-1] == tr.duration
    csv = tr.to_csv(str(tmp_path / "t.csv"), hz=100).splitlines()
    assert csv[0].startswith("t,q_panda_joint1") and len(csv) == len(d["t"]) + 1
    msg = tr.to_joint_trajectory_msg(hz=100)
    assert msg["joint_names"] == list(PANDA.joint_names)
    p = msg["points"][-1]
    assert set(p) >= {"positions", "velocities", "accelerations", "time_from_start"}
    tfs = p["time_from_start"]
    assert tfs["sec"] + tfs["nanosec"] * 1e-9 == pytest.approx(tr.duration, abs=1e-9)
    np.testing.assert_allclose(p["positions"], q0 + 0.2, atol=1e-9)


def test_plots(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    tr = plan_joint(PANDA, q0, q0 + 0.2, "jerk")
    tr.plot(str(tmp_path / "p.png"))
    tr.plot_path_3d(str(tmp_path / "p3.png"))
    assert (tmp_path / "p.png").stat().st_size > 1000
    assert (tmp_path / "p3.png").stat().st_size > 1000


def _cli(argv):
    from armature.cli import main

    return main(argv)


def test_cli(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    out = tmp_path / "o.png"
    rc = _cli(["plan", "panda", "--from", "0", "0", "0", "-1", "0", "1", "0", "--to", "0.5",
               "0.2", "0", "-1.5", "0", "1.5", "0.3", "--plot", str(out), "--json",
               str(tmp_path / "o.json"), "--csv", str(tmp_path / "o.csv")])  # fmt: skip
    assert rc == 0 and out.exists() and (tmp_path / "o.csv").exists()
    capsys.readouterr()
    # a goal outside joint 4's range: bad input, one line naming the joint (tests/cli too)
    rc = _cli(["plan", "panda", "--from", "0", "0", "0", "-1", "0", "1", "0", "--to", "0", "0",
               "0", "1.5", "0", "1", "0"])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and "panda_joint4" in err and "Traceback" not in err
    assert err.startswith("armature: error:") and err.count("\n") == 1
    assert _cli(["plan", "panda", "--from", "0", "--to", "1"]) == 2
