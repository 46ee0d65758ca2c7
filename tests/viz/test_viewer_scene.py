"""The viewer draws a collision scene and colours the links and obstacles in contact."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import armature as am
from armature._errors import InputError
from armature.collision import Scene
from armature.viz import Viewer
from armature.viz._scene import CONTACT_RGB, OBSTACLE_RGB, shape_mesh
from tests._shared import ROBOTS

pytestmark = pytest.mark.filterwarnings("ignore::armature.ArmatureWarning")

PACKAGES = ROBOTS / "packages"
SRDF = PACKAGES / "example-robot-data/robots/panda_description/srdf/panda.srdf"
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02])
INTO_BALL = np.array([0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.02])


def _at(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


@pytest.fixture(scope="module")
def scene() -> Scene:
    robot = am.Robot.from_urdf(ROBOTS / "franka_panda.urdf", srdf=SRDF, package_roots=[PACKAGES])
    s = Scene(robot)
    s.add_box("table", (0.8, 1.2, 0.04), _at(0.6, 0.0, -0.02))
    s.add_sphere("ball", 0.06, _at(0.45, 0.35, 0.2))
    s.add_capsule("rail", 0.02, 0.6, _at(0.75, 0.0, 0.25))
    s.add_cylinder("post", 0.04, 0.4, _at(0.45, -0.3, 0.2))
    s.add_points("cloud", [[1.0, 1.0, 1.0], [1.0, 1.0, 1.1]], radius=0.01)
    return s


@pytest.fixture
def viewer(scene: Scene) -> Any:
    with Viewer(scene=scene, port=0, q=READY, package_roots=[PACKAGES]) as v:
        yield v


def _red(handles: list[Any]) -> list[bool]:
    return [tuple(h.color) == CONTACT_RGB for h in handles]


def test_obstacles_are_drawn_in_the_robots_frame(viewer: Viewer, scene: Scene) -> None:
    e = viewer._shown["panda"]
    assert e.obstacles is not None
    assert set(e.obstacles.handles) == set(scene.objects)
    (table,) = e.obstacles.handles["table"]
    assert table.name == "/panda/__scene__/table_0"
    v = np.asarray(table.vertices)
    assert np.allclose(v.min(axis=0), [0.2, -0.6, -0.04], atol=1e-6)
    assert np.allclose(v.max(axis=0), [1.0, 0.6, 0.0], atol=1e-6)
    (cloud,) = e.obstacles.handles["cloud"]
    assert np.asarray(cloud.points).shape == (2, 3) and cloud.point_size == pytest.approx(0.02)
    assert viewer.contacts() == []


@pytest.mark.parametrize("name", ["ball", "rail", "post"])
def test_primitive_meshes_match_their_shapes(scene: Scene, name: str) -> None:
    (sh,) = scene.shapes(name)
    v, f = shape_mesh(sh)
    c = sh.T[:3, 3]
    # every vertex on the shape's surface (distance from the core = the swept radius)
    if name == "ball":
        assert np.allclose(np.linalg.norm(v - c, axis=1), 0.06, atol=1e-6)
    elif name == "rail":
        z = np.clip(v[:, 2] - c[2], -0.3, 0.3)
        d = np.linalg.norm(v - (c + np.c_[0 * z, 0 * z, z]), axis=1)
        assert np.allclose(d, 0.02, atol=1e-6)
    else:
        assert np.allclose(np.ptp(v, axis=0), [0.08, 0.08, 0.4], atol=1e-3)
    assert f.max() < len(v)


def test_links_and_obstacles_in_contact_turn_red_and_back(viewer: Viewer, scene: Scene) -> None:
    e = viewer._shown["panda"]
    ball = e.obstacles.handles["ball"]
    hand = e.scene._by_link["panda_hand"]
    assert not any(_red(hand)) and not any(_red(ball))
    viewer.show(INTO_BALL)
    contacts = viewer.contacts()
    names = {n for c in contacts for n in (c.a, c.b)}
    assert (
        contacts
        and "ball" in names
        and names == {n for c in scene.contacts(INTO_BALL) for n in (c.a, c.b)}
    )
    assert all(_red(hand)) and all(_red(ball))
    assert e.scene.highlighted == names - {"ball"}
    assert not any(_red(e.scene._by_link["panda_link1"]))
    assert not any(_red(e.obstacles.handles["table"]))
    assert "in contact: panda_" in e.panel.status.content
    viewer.show(READY)
    assert viewer.contacts() == []
    assert not any(_red(hand)) and not any(_red(ball))
    assert tuple(ball[0].color) == OBSTACLE_RGB
    assert "in contact" not in e.panel.status.content


def test_collision_meshes_shown_later_are_highlighted_too(viewer: Viewer) -> None:
    viewer.show(INTO_BALL)
    viewer.set_display(collision=True)
    e = viewer._shown["panda"]
    hand = [h for h in e.scene._by_link["panda_hand"] if "collision" in h.name]
    assert hand and all(_red(hand))


def test_the_point_cloud_turns_red(viewer: Viewer, scene: Scene) -> None:
    e = viewer._shown["panda"]
    e.obstacles.highlight(["cloud"])
    (cloud,) = e.obstacles.handles["cloud"]
    assert np.all(np.asarray(cloud.colors) == CONTACT_RGB)
    e.obstacles.highlight([])
    assert np.all(np.asarray(cloud.colors) == OBSTACLE_RGB)


def test_show_scene_replaces_and_removes(viewer: Viewer, scene: Scene) -> None:
    small = Scene(scene.robot)
    small.add_sphere("ball", 0.06, _at(0.45, 0.35, 0.2))
    viewer.show(INTO_BALL)
    viewer.show_scene(small)
    e = viewer._shown["panda"]
    assert set(e.obstacles.handles) == {"ball"} and viewer.contacts()
    viewer.show_scene(None)
    assert e.obstacles is None and viewer.contacts() == [] and not e.scene.highlighted
    viewer.show(READY)  # no scene: nothing checked
    assert viewer.contacts() == []


def test_a_change_of_the_scene_is_drawn_as_it_is_made(viewer: Viewer, scene: Scene) -> None:
    live = Scene(scene.robot)
    viewer.show(INTO_BALL)
    viewer.show_scene(live)
    e = viewer._shown["panda"]
    assert set(e.obstacles.handles) == set() and viewer.contacts() == []
    live.add_sphere("ball", 0.06, _at(0.45, 0.35, 0.2))  # no call to the viewer
    assert set(e.obstacles.handles) == {"ball"} and viewer.contacts()
    assert all(_red(e.obstacles.handles["ball"]))
    live.set_pose("ball", _at(0.45, 0.35, 1.5))  # moved away: drawn there, not red
    (ball,) = e.obstacles.handles["ball"]
    assert np.allclose(np.asarray(ball.vertices).mean(axis=0), [0.45, 0.35, 1.5], atol=0.01)
    assert viewer.contacts() == [] and not any(_red([ball]))
    viewer.show_scene(None)  # no longer shown: its changes are not drawn
    live.add_sphere("other", 0.06, _at(0.0, 0.0, 2.0))
    assert e.obstacles is None and not list(live._watchers)


def test_a_scene_of_another_robot_is_refused(viewer: Viewer) -> None:
    with pytest.raises(InputError, match="a scene of puma560"):
        viewer.show_scene(Scene(am.models.puma560()))
    with pytest.raises(InputError, match="expected an armature.collision.Scene"):
        viewer.show_scene("table.toml")


def test_a_held_object_is_drawn_under_its_link(viewer: Viewer, scene: Scene) -> None:
    held = Scene(scene.robot)
    T_hand = scene.robot.fk_all(READY)["panda_hand"]
    held.add_sphere("part", 0.02, T_hand @ _at(0.0, 0.0, 0.15))
    held.attach("part", "panda_hand", READY)
    viewer.show_scene(held)
    (h,) = viewer._shown["panda"].obstacles.handles["part"]
    assert h.name == "/panda/panda_hand/__held__/part_0"
    # in the hand's frame: it moves with the hand's node
    assert np.allclose(np.asarray(h.vertices).mean(axis=0), [0.0, 0.0, 0.15], atol=1e-3)
    held.detach("part", READY)  # back in the world, where the hand held it
    (h,) = viewer._shown["panda"].obstacles.handles["part"]
    assert h.name == "/panda/__scene__/part_0"
    expect = (T_hand @ _at(0.0, 0.0, 0.15))[:3, 3]
    assert np.allclose(np.asarray(h.vertices).mean(axis=0), expect, atol=1e-3)


def test_obstacles_are_drawn_from_one_state_of_a_scene_edited_meanwhile(
    viewer: Viewer, scene: Scene, monkeypatch: pytest.MonkeyPatch
) -> None:
    # another thread edits the scene while it is drawn: an object listed then removed
    # raised FrameError out of the viewer (and left the redraw half done)
    import threading

    from armature.viz._scene import ObstacleNodes

    live = Scene(scene.robot)
    live.add_sphere("ball", 0.06, _at(0.45, 0.35, 1.5))
    live.add_box("crate", (0.1, 0.1, 0.1), _at(0.0, 0.8, 0.5))
    real, edits = Scene.shapes, []

    def shapes_with_an_edit(self: Scene, name: str) -> Any:
        if not edits:
            edits.append(th := threading.Thread(target=live.remove, args=("crate",)))
            th.start()
            th.join(0.3)  # an unlocked edit is done by now; a locked one waits
        return real(self, name)

    monkeypatch.setattr(Scene, "shapes", shapes_with_an_edit)
    nodes = ObstacleNodes(viewer.server, live, "/probe")
    edits[0].join()
    assert set(nodes.handles) == {"ball", "crate"}  # as it was when listed
    nodes.remove()
