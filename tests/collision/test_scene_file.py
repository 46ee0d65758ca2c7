"""Scene files (TOML): every object type, poses, allowed pairs, and the errors of bad input."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import armature as am
from armature._errors import ConfigError, URDFError
from armature.collision import Scene
from armature.collision._scene_file import OBJECT_TYPES, load_scene
from tests._shared import ROBOTS, ROOT

PACKAGES = ROBOTS / "packages"
SRDF = PACKAGES / "example-robot-data/robots/panda_description/srdf/panda.srdf"
EXAMPLE = ROOT / "examples" / "scenes" / "panda_table.toml"
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02])
INTO_BALL = np.array([0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.02])


@pytest.fixture(scope="module")
def panda() -> am.Robot:
    return am.Robot.from_urdf(ROBOTS / "franka_panda.urdf", package_roots=[PACKAGES])


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text), encoding="utf-8")
    return p


def load(tmp_path: Path, panda: am.Robot, text: str) -> Scene:
    return load_scene(write(tmp_path, f'srdf = "{SRDF}"\n' + textwrap.dedent(text)), panda)


def test_the_example_scene_matches_the_same_scene_built_by_hand(panda: am.Robot) -> None:
    scene = load_scene(EXAMPLE, panda, package_roots=[PACKAGES])
    assert scene.objects == ("table", "post", "ball", "rail", "workpiece")
    assert set(scene.allowed) == {("panda_leftfinger", "workpiece"),
                                  ("panda_rightfinger", "workpiece")}  # fmt: skip
    ref = Scene(panda, srdf=SRDF)

    def at(xyz: list[float], rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = am.spatial.rpy_to_rotation(np.array(rpy))
        T[:3, 3] = xyz
        return T

    ref.add_box("table", (0.8, 1.2, 0.04), at([0.6, 0.0, -0.02]))
    ref.add_cylinder("post", 0.04, 0.4, at([0.45, -0.3, 0.2]))
    ref.add_sphere("ball", 0.06, at([0.45, 0.35, 0.2]))
    ref.add_capsule("rail", 0.02, 0.6, at([0.75, 0.0, 0.25], (1.5707963, 0.0, 0.0)))
    ref.add_box("workpiece", (0.04, 0.04, 0.06), at([0.5, 0.0, 0.03]))
    ref.allow("panda_leftfinger", "workpiece")
    ref.allow("panda_rightfinger", "workpiece")
    assert scene.pairs == ref.pairs
    Q = np.vstack([READY, INTO_BALL, panda.random_q(40, seed=3)])
    assert np.array_equal(scene.in_collision(Q), ref.in_collision(Q))
    assert np.allclose(scene.distance(Q[:6]), ref.distance(Q[:6]), atol=1e-12)
    assert not scene.in_collision(READY)
    assert {c.b for c in scene.contacts(INTO_BALL)} == {"ball"}


def test_every_object_type_and_both_pose_forms(tmp_path: Path, panda: am.Robot) -> None:
    trimesh = pytest.importorskip("trimesh")
    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(tmp_path / "block.stl")
    np.save(tmp_path / "cloud.npy", np.array([[0.0, 0.0, 0.0], [0.0, 0.1, 0.0]]))
    (tmp_path / "cloud.xyz").write_text("# x y z\n0 0 0\n0.1, 0, 0\n")
    scene = load(
        tmp_path,
        panda,
        """
        [[object]]
        name = "cube"
        type = "box"
        size = [0.1, 0.1, 0.1]
        matrix = [[0, -1, 0, 1.0], [1, 0, 0, 2.0], [0, 0, 1, 3.0], [0, 0, 0, 1]]

        [[object]]
        name = "s"
        type = "sphere"
        radius = 0.05
        xyz = [1, 0, 0]

        [[object]]
        name = "c"
        type = "cylinder"
        radius = 0.05
        length = 0.4
        rpy = [0.0, 1.5707963267948966, 0.0]

        [[object]]
        name = "k"
        type = "capsule"
        radius = 0.02
        length = 0

        [[object]]
        name = "m"
        type = "mesh"
        path = "block.stl"
        scale = [2, 1, 1]
        xyz = [0, 0, 1]

        [[object]]
        name = "inline"
        type = "points"
        points = [[0, 0, 0], [0, 0, 0.1]]
        xyz = [0.5, 0, 0]
        radius = 0.01

        [[object]]
        name = "npy"
        type = "points"
        path = "cloud.npy"

        [[object]]
        name = "txt"
        type = "points"
        path = "cloud.xyz"
        rpy = [0, 0, 1.5707963267948966]
    """,
    )
    assert scene.objects == ("cube", "s", "c", "k", "m", "inline", "npy", "txt")
    (cube,) = scene.shapes("cube")
    assert np.allclose(cube.T[:3, 3], [1, 2, 3]) and np.allclose(cube.T[:3, 0], [0, 1, 0])
    assert np.allclose(cube.params, [0.05] * 3)
    (c,) = scene.shapes("c")
    assert np.allclose(c.T[:3, 2], [1, 0, 0], atol=1e-12)
    (m,) = scene.shapes("m")
    assert np.allclose(np.ptp(m.hull, axis=0), [0.2, 0.2, 0.3]) and m.T[2, 3] == 1
    inline = [s.T[:3, 3] for s in scene.shapes("inline")]
    assert np.allclose(inline, [[0.5, 0, 0], [0.5, 0, 0.1]])
    assert scene.shapes("inline")[0].radius == 0.01 and scene.shapes("npy")[0].radius == 0.005
    txt = [s.T[:3, 3] for s in scene.shapes("txt")]
    assert np.allclose(txt, [[0, 0, 0], [0, 0.1, 0]], atol=1e-12)  # x turned onto y


def test_package_paths_self_collision_and_an_empty_file(tmp_path: Path, panda: am.Robot) -> None:
    scene = load_scene(write(tmp_path, f"""
        package_roots = ["{PACKAGES}"]
        srdf = "package://example-robot-data/robots/panda_description/srdf/panda.srdf"
        self_collision = false

        [[object]]
        name = "part"
        type = "mesh"
        path = "package://example-robot-data/robots/panda_description/meshes/collision/hand.stl"
    """), panda)  # fmt: skip
    assert scene.objects == ("part",)
    assert all("part" in p for p in scene.pairs)  # no link-link pair
    empty = load_scene(write(tmp_path, "# nothing yet\n", "empty.toml"), panda.with_srdf(SRDF))
    assert empty.objects == () and len(empty.pairs) > 0


def test_an_object_held_by_a_link(tmp_path: Path, panda: am.Robot) -> None:
    scene = load(tmp_path, panda, """
        [[object]]
        name = "cam"
        type = "box"
        size = [0.04, 0.09, 0.03]
        link = "panda_hand"
        xyz = [0.05, 0.0, 0.02]
        touch_links = ["panda_link7"]

        [[object]]
        name = "table"
        type = "box"
        size = [0.8, 1.2, 0.04]
        xyz = [0.6, 0.0, -0.02]

        [[allow]]
        a = "cam"
        b = "table"
        """)  # fmt: skip
    assert scene.held == {"cam": "panda_hand"} and scene.objects == ("table",)
    (box,) = scene.shapes("cam")  # in the hand's frame, as written
    T = np.eye(4)
    T[:3, 3] = [0.05, 0.0, 0.02]
    np.testing.assert_allclose(box.T, T, atol=1e-12)
    ref = Scene(panda, srdf=SRDF)  # the same by hand: placed at READY, handed over there
    ref.add_box("cam", (0.04, 0.09, 0.03), panda.fk_all(READY)["panda_hand"] @ T)
    ref.attach("cam", "panda_hand", READY, touch_links=["panda_link7"])
    ref.add_box("table", (0.8, 1.2, 0.04), _at(0.6, 0.0, -0.02))
    ref.allow("cam", "table")
    assert scene.pairs == ref.pairs and ("panda_link7", "cam") not in scene.pairs
    Q = np.vstack([READY, INTO_BALL, panda.random_q(40, seed=4)])
    assert np.array_equal(scene.in_collision(Q), ref.in_collision(Q))
    assert np.allclose(scene.distance(Q[:6]), ref.distance(Q[:6]), atol=1e-9)


def _at(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


def _error(tmp_path: Path, panda: am.Robot, text: str) -> ConfigError:
    path = write(tmp_path, f'srdf = "{SRDF}"\n' + textwrap.dedent(text))
    with pytest.raises(ConfigError) as info:
        load_scene(path, panda)
    assert str(path) in str(info.value) and info.value.file == str(path)
    return info.value


BOX = '[[object]]\nname = "t"\ntype = "box"\n'


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("objects = []\n", None, "unknown key 'objects'; valid: srdf"),
        ("[[object]]\nname = 't'\ntype = 'box'\nsize = [1, 1, 1]\nxzy = [0, 0, 0]\n",
         "object.t", "unknown key 'xzy'"),
        (BOX + "size = [1, 1, 1]\nradius = 0.1\n", "object.t", "unknown key 'radius'"),
        ("[[object]]\ntype = 'box'\nsize = [1, 1, 1]\n", "object[0]", "missing key 'name'"),
        ("[[object]]\nname = 't'\nsize = [1, 1, 1]\n", "object.t", "missing key 'type'"),
        ("[[object]]\nname = 't'\ntype = 'cube'\n", "object.t.type", "unknown type 'cube'"),
        (BOX, "object.t", "missing key 'size'"),
        (BOX + "size = [1, 1]\n", "object.t.size", "expected 3 numbers"),
        (BOX + "size = [1, -1, 1]\n", "object.t.size", "expected a number > 0"),
        (BOX + "size = [1, 'a', 1]\n", "object.t.size", "expected a number, got 'a'"),
        (BOX + "size = [1, 1, 1]\nxyz = [0, 0, nan]\n", "object.t.xyz", "finite"),
        (BOX + "size = [1, 1, 1]\nrpy = [0, 0]\n", "object.t.rpy", "expected 3 numbers"),
        (BOX + "size = [1, 1, 1]\nxyz = [0, 0, 0]\nmatrix = []\n", "object.t.matrix",
         "not both"),
        (BOX + "size = [1, 1, 1]\nmatrix = [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0],"
         " [0, 0, 0, 1]]\n", "object.t.matrix", "not a pose"),
        ("[[object]]\nname = 's'\ntype = 'sphere'\nradius = true\n", "object.s.radius",
         "expected a number"),
        ("[[object]]\nname = 'c'\ntype = 'cylinder'\nradius = 0.1\n", "object.c",
         "missing key 'length'"),
        ("[[object]]\nname = 'm'\ntype = 'mesh'\npath = 'none.stl'\n", "object.m.path",
         "no such file"),
        ("[[object]]\nname = 'm'\ntype = 'mesh'\npath = 'package://nopkg/a.stl'\n",
         "object.m.path", "package 'nopkg' not found"),
        ("[[object]]\nname = 'p'\ntype = 'points'\n", "object.p", "exactly one of"),
        ("[[object]]\nname = 'p'\ntype = 'points'\npoints = [[0, 0]]\n", "object.p.points",
         "expected 3 numbers"),
        (BOX + "size = [1, 1, 1]\n" + BOX + "size = [1, 1, 1]\n", "object.t.name",
         "a second object named 't'"),
        ("[[object]]\nname = 'panda_hand'\ntype = 'sphere'\nradius = 1\n",
         "object.panda_hand.name", "is a link of panda"),
        ("[object]\nname = 't'\n", "object", "array of tables"),
        (BOX + "size = [1, 1, 1]\n[[allow]]\na = 'panda_hand'\n", "allow[0]", "missing key 'b'"),
        (BOX + "size = [1, 1, 1]\n[[allow]]\na = 'panda_hand'\nb = 'tabel'\n", "allow[0].b",
         "no link or object 'tabel'"),
        (BOX + "size = [1, 1, 1]\n[[allow]]\na = 'panda_hand'\nb = 't'\nc = 1\n", "allow[0]",
         "unknown key 'c'"),
        ("[[allow]]\na = 'panda_hand'\nb = 'panda_hand'\n", "allow[0].b", "twice"),
        ("self_collision = 1\n", "self_collision", "expected true or false"),
        (BOX + "size = [1, 1, 1]\nlink = 'panda_palm'\n", "object.t.link", "no link 'panda_palm'"),
        (BOX + "size = [1, 1, 1]\ntouch_links = ['panda_hand']\n", "object.t.touch_links",
         "without link"),
        (BOX + "size = [1, 1, 1]\nlink = 'panda_hand'\ntouch_links = 'panda_link7'\n",
         "object.t.touch_links", "expected a list"),
        (BOX + "size = [1, 1, 1]\nlink = 'panda_hand'\ntouch_links = ['panda_lnk7']\n",
         "object.t.touch_links[0]", "no link 'panda_lnk7'"),
    ],
)  # fmt: skip
def test_bad_input_names_the_file_and_the_key(
    tmp_path: Path, panda: am.Robot, text: str, key: str | None, words: str
) -> None:
    err = _error(tmp_path, panda, text)
    assert err.key == key, str(err)
    assert words in str(err)


def test_unreadable_files(tmp_path: Path, panda: am.Robot) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_scene(tmp_path / "missing.toml", panda)
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_scene(write(tmp_path, "[[object]\n"), panda)
    (tmp_path / "bad.stl").write_bytes(b"not a mesh at all")
    err = _error(tmp_path, panda, "[[object]]\nname = 'm'\ntype = 'mesh'\npath = 'bad.stl'\n")
    assert err.key == "object.m"
    with pytest.raises(ConfigError, match="no such file"):
        load_scene(write(tmp_path, 'srdf = "none.srdf"\n'), panda)
    (tmp_path / "bad.srdf").write_text("<robot><disable_collisions link1='nope' link2='x'/>"
                                       "</robot>")  # fmt: skip
    with pytest.raises(URDFError):
        load_scene(write(tmp_path, 'srdf = "bad.srdf"\n'), panda)


def test_every_type_is_documented() -> None:
    doc = (ROOT / "docs" / "collision.md").read_text(encoding="utf-8")
    for kind, keys in OBJECT_TYPES.items():
        assert f'"{kind}"' in doc or f"`{kind}`" in doc, kind
        for k in keys:
            assert f"`{k}`" in doc or f"{k} =" in doc, (kind, k)


def test_the_collision_example_runs(tmp_path: Path) -> None:
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "collision_panda.py")],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert p.returncode == 0, p.stderr[-2000:]
    assert "in collision" in p.stdout
