"""The viewer's server side: scene nodes, sliders, IK drag, playback, several robots.

These read the viser server's own handles (what it sends to every browser); the browser
itself is tested in test_browser.py.
"""

from __future__ import annotations

import builtins
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import armature as am
from armature._errors import ArmatureError, InputError
from armature.viz import Samples, Viewer, read_trajectory_json
from armature.viz._panel import slider_range
from armature.viz._scene import pose_args

pytestmark = pytest.mark.filterwarnings("ignore::armature.ArmatureWarning")

Q_PUMA = np.array([0.1, -0.6, 0.9, 0.2, 0.5, -0.3])


@pytest.fixture(scope="module")
def puma() -> am.Robot:
    return am.models.puma560()


@pytest.fixture
def viewer(puma: am.Robot) -> Any:
    with Viewer(puma, port=0, q=Q_PUMA) as v:
        yield v


def _node_pose(node: Any) -> np.ndarray:
    from armature.spatial import quat_to_rotation

    T = np.eye(4)
    T[:3, :3] = quat_to_rotation(np.asarray(node.wxyz, dtype=np.float64))
    T[:3, 3] = np.asarray(node.position, dtype=np.float64)
    return T


def test_one_node_per_link_placed_by_fk(viewer: Viewer, puma: am.Robot) -> None:
    scene = viewer._shown["puma560"].scene
    assert list(scene.nodes) == list(puma.links)
    poses = puma.fk_all(Q_PUMA)
    for link, node in scene.nodes.items():
        assert node.name == f"/puma560/{link}"
        assert np.allclose(_node_pose(node), poses[link], atol=1e-12)
    assert viewer.url == f"http://127.0.0.1:{viewer.port}" and viewer.port > 0


def test_show_moves_nodes_sliders_and_the_ik_target(viewer: Viewer, puma: am.Robot) -> None:
    q = np.array([0.4, -0.2, 0.5, -0.7, 0.9, 1.1])
    viewer.show(q)
    e = viewer._shown["puma560"]
    assert np.array_equal(viewer.q(), q)
    assert np.allclose(e.panel.q(), q, atol=1e-12)
    assert np.allclose(_node_pose(e.scene.nodes["link6"]), puma.fk_all(q)["link6"], atol=1e-12)
    assert np.allclose(e.drag.target(), puma.fk(q), atol=1e-12)
    with pytest.raises(InputError, match="expected shape"):
        viewer.show(q[:5])


def test_slider_moves_the_robot_by_fk(viewer: Viewer, puma: am.Robot) -> None:
    e = viewer._shown["puma560"]
    e.panel.sliders[2].value = 1.25  # as the browser's slider does
    q = Q_PUMA.copy()
    q[2] = 1.25
    assert np.allclose(viewer.q(), q, atol=1e-12)
    assert np.allclose(_node_pose(e.scene.nodes["link6"]), puma.fk_all(q)["link6"], atol=1e-12)
    # the target follows the tool, the status gives the manipulability at the new q
    assert np.allclose(e.drag.target(), puma.fk(q), atol=1e-12)
    assert f"{puma.manipulability(q):.4g}" in e.panel.status.content


def test_slider_ranges_are_the_limits_with_infinite_ones_clamped() -> None:
    panda = am.models.panda()
    lo, hi = slider_range(panda)
    assert np.array_equal(lo, panda.lower) and np.array_equal(hi, panda.upper)
    lo, hi = slider_range(am.models.puma560())  # continuous joints
    assert np.all(lo == -np.pi) and np.all(hi == np.pi)


def test_ik_drag_solves_and_draws_the_other_solutions_as_ghosts(
    viewer: Viewer, puma: am.Robot
) -> None:
    q_goal = np.array([0.3, -0.4, 0.7, 0.2, 0.6, -0.3])
    T = puma.fk(q_goal)
    res = viewer.solve_ik(T)
    assert res.success and res.solver == "closed-form"
    q = viewer.q()
    assert np.allclose(puma.fk(q), T, atol=1e-9)
    every = puma.ik_all(T)
    ghosts = viewer.ik_ghosts()
    assert len(ghosts) == len(every.q) - 1
    e = viewer._shown["puma560"]
    shown = [g for g in e.drag.ghosts if g.root_node.visible]
    assert len(shown) == len(ghosts)
    for g, qg in zip(shown, ghosts, strict=True):
        assert np.allclose(_node_pose(g.nodes["link6"]), puma.fk_all(qg)["link6"], atol=1e-9)
    status = e.panel.status.content
    assert "solved" in status and " / ".join(res.config) in status
    assert "manipulability" in status and "residual" in status
    # the sliders took the solution
    assert np.allclose(e.panel.q(), q, atol=1e-12)


def test_failed_ik_keeps_the_last_good_configuration(viewer: Viewer, puma: am.Robot) -> None:
    before = viewer.q()
    T = np.eye(4)
    T[:3, 3] = [5.0, 0.0, 0.0]  # far outside the puma's reach
    res = viewer.solve_ik(T)
    assert not res.success
    assert np.array_equal(viewer.q(), before)
    status = viewer._shown["puma560"].panel.status.content
    assert res.status.value in status and "kept the last good configuration" in status
    assert viewer.ik_ghosts() == []


def test_toggles_show_collision_frames_and_joint_axes(viewer: Viewer, puma: am.Robot) -> None:
    scene = viewer._shown["puma560"].scene
    assert scene.axes is None and scene.joint_axes is None  # built on first use
    viewer.set_display(frames=True, joint_axes=True, collision=True)
    assert scene.axes is not None and len(scene.axes) == len(puma.links)
    assert all(h.visible for h in scene.axes)
    movable = [j for j in puma.description.joints if j.type != "fixed"]
    assert scene.joint_axes is not None and len(scene.joint_axes) == len(movable)
    assert scene.collision is not None and all(h.visible for h in scene.collision)
    viewer.set_display(frames=False, joint_axes=False, collision=False)
    assert not any(h.visible for h in scene.axes + scene.joint_axes + scene.collision)


def _samples(robot: am.Robot, n: int = 50) -> Samples:
    t = np.linspace(0.0, 0.5, n)
    q = Q_PUMA + np.outer(t, np.linspace(0.2, 0.7, robot.dof))
    return Samples(t, q, tuple(robot.joint_names))


def test_play_runs_to_the_end_and_draws_the_tool_path(viewer: Viewer, puma: am.Robot) -> None:
    s = _samples(puma)
    pb = viewer.play(s, speed=4.0)
    assert pb.wait(timeout=30.0)
    assert not pb.playing and pb.time == pytest.approx(s.duration)
    assert np.allclose(viewer.q(), s.q[-1], atol=1e-12)
    # the panel caught up with the last frame
    assert np.allclose(viewer._shown["puma560"].panel.q(), s.q[-1], atol=1e-9)
    segs = np.asarray(pb.path.points)
    tool = puma.fk(s.q)[:, :3, 3]
    assert segs.shape == (len(s.t) - 1, 2, 3)
    assert np.allclose(segs[0, 0], tool[0], atol=1e-6)
    assert np.allclose(segs[-1, 1], tool[-1], atol=1e-6)
    pb.seek(0.25)
    assert np.allclose(viewer.q(), s.at(0.25), atol=1e-12)


def _until(condition: Any, what: str) -> None:
    deadline = time.monotonic() + 30.0
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"never happened: {what}")
        time.sleep(0.01)


def test_the_ik_target_hides_while_a_motion_plays(viewer: Viewer, puma: am.Robot) -> None:
    handle = viewer._shown["puma560"].drag.handle
    assert handle.visible
    pb = viewer.play(_samples(puma), loop=True)
    _until(lambda: not handle.visible, "hidden while playing")
    pb.pause()
    assert handle.visible  # at rest: draggable again, at the tool
    assert np.allclose(_node_pose(handle), puma.fk(viewer.q()), atol=1e-9)
    pb.resume()
    _until(lambda: not handle.visible, "hidden again once resumed")
    pb.stop()
    assert handle.visible


def test_play_takes_a_trajectory_and_a_controller_log(viewer: Viewer, puma: am.Robot) -> None:
    traj = am.plan_joint(puma, Q_PUMA, Q_PUMA + 0.2, "quintic", duration=0.3)
    pb = viewer.play(traj, speed=3.0)
    assert pb.wait(timeout=30.0)
    assert np.allclose(viewer.q(), traj.position(traj.duration), atol=1e-12)
    log = am.control.Log.from_rows(
        np.column_stack([np.linspace(0, 0.2, 11)] + [np.zeros((11, 6))] * 3
                        + [np.tile(Q_PUMA, (11, 1)), np.zeros(11)]),  # last: the arm state
        6,
    )  # fmt: skip
    pb = viewer.play(log, speed=2.0)
    assert pb.wait(timeout=30.0)
    assert np.allclose(viewer.q(), Q_PUMA, atol=1e-12)
    with pytest.raises(InputError, match="joints"):
        viewer.play(Samples(np.zeros(1), np.zeros((1, 6)), ("a", "b", "c", "d", "e", "f")))
    with pytest.raises(InputError, match="speed"):
        viewer.play(traj, speed=0.0)


def test_trajectory_json_of_armature_plan_reads_back(tmp_path: Path, puma: am.Robot) -> None:
    traj = am.plan_joint(puma, Q_PUMA, Q_PUMA + 0.3, "quintic", duration=1.0)
    path = tmp_path / "m.json"
    traj.to_json(str(path), hz=50.0)
    s = read_trajectory_json(path)
    assert s.joint_names == puma.joint_names
    t, q, _, _ = traj.at_rate(50.0)
    assert np.array_equal(s.t, t) and np.array_equal(s.q, q)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"t": [0.0, 1.0], "positions": [[0.0] * 6]}))
    with pytest.raises(InputError, match="bad.json"):
        read_trajectory_json(bad)
    bad.write_text("{")
    with pytest.raises(InputError, match="not JSON"):
        read_trajectory_json(bad)


def test_several_robots_each_under_its_root_at_its_base(puma: am.Robot) -> None:
    Z = np.eye(4)
    Z[:3, 3] = [0.0, 1.2, 0.0]
    with Viewer(puma, port=0) as v:
        name = v.add_robot(am.models.panda(), name="right", base=Z)
        assert v.robots == ("puma560", "right")
        e = v._shown[name]
        assert e.scene.root_node.name == "/right"
        assert np.allclose(_node_pose(e.scene.root_node), Z, atol=1e-12)
        with pytest.raises(InputError, match="name the robot"):
            v.show(np.zeros(6))
        v.show(np.zeros(7) + 0.1, robot="right")
        assert np.allclose(v.q("right"), 0.1)
        with pytest.raises(InputError, match="already shown"):
            v.add_robot(puma)


def test_closed_viewer_refuses_and_closes_twice(puma: am.Robot) -> None:
    v = Viewer(puma, port=0)
    v.close()
    v.close()
    assert v.closed
    with pytest.raises(ArmatureError, match="closed"):
        v.show(np.zeros(6))


def test_without_viser_a_clear_error_names_the_extra(
    monkeypatch: pytest.MonkeyPatch, puma: am.Robot
) -> None:
    real_import = builtins.__import__

    def no_viser(name: str, *a: Any, **k: Any) -> Any:
        if name == "viser" or name.startswith("viser."):
            raise ImportError("No module named 'viser'")
        return real_import(name, *a, **k)

    monkeypatch.delitem(sys.modules, "viser", raising=False)
    monkeypatch.setattr(builtins, "__import__", no_viser)
    with pytest.raises(ArmatureError, match=r"pip install 'armature\[viz\]'"):
        Viewer(puma, port=0)


def test_pose_args_round_trip() -> None:
    T = am.models.puma560().fk(Q_PUMA)
    wxyz, pos = pose_args(T)
    from armature.spatial import quat_to_rotation

    assert np.allclose(quat_to_rotation(wxyz), T[:3, :3], atol=1e-12)
    assert np.array_equal(pos, T[:3, 3])
