"""The viewer's geometry layer: URDF visuals/collisions and DH robots as link-frame meshes."""

from __future__ import annotations

import shutil
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import armature as am
from armature._errors import ArmatureError, FrameError, InputError
from armature.model._description import Mesh
from armature.viz import _geometry
from armature.viz._geometry import GeometryWarning, Part, link_poses, robot_parts
from tests._shared import ROBOTS

R2D2_STL = ROBOTS / "r2d2_pybullet" / "r2d2.urdf"
R2D2_DAE = ROBOTS / "r2d2_urdf_tutorial.urdf"
PACKAGES = ROBOTS / "packages"
PANDA = ROBOTS / "franka_panda.urdf"


def _urdf(tmp_path: Path, body: str, name: str = "robot.urdf", version: str = "1.0") -> Path:
    """A one-link-plus-child URDF file around ``body`` (the base link's elements)."""
    text = f"""<robot name="t" version="{version}">
  <material name="red"><color rgba="0.9 0.1 0.1 1"/></material>
  <link name="base">{body}</link>
  <link name="child"/>
  <joint name="j" type="revolute">
    <parent link="base"/><child link="child"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>"""
    path = tmp_path / name
    path.write_text(text)
    return path


def _quiet_parts(robot, kind="visual", **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GeometryWarning)
        return robot_parts(robot, kind, **kw)


def _bounds(part: Part) -> np.ndarray:
    return np.stack([part.vertices.min(axis=0), part.vertices.max(axis=0)])


# ---------------------------------------------------------------------- URDF geometry
def test_r2d2_stl_meshes_and_primitives():
    robot = am.Robot.from_urdf(R2D2_STL)
    parts = robot_parts(robot)
    sources = {p.source.split(":")[0] for p in parts}
    assert {"box", "cylinder", "sphere", "mesh"} <= sources
    meshes = [p for p in parts if p.source.startswith("mesh:")]
    # every visual mesh (two grippers: finger and tip each), read from the URDF's folder
    written = [v for lk in robot.description.links for v in lk.visuals
               if isinstance(v.geometry, Mesh)]  # fmt: skip
    assert len(meshes) == len(written) == 4
    assert all(p.source.endswith((".stl", ".STL")) for p in meshes)
    assert all(Path(p.source[5:]).is_file() for p in meshes)
    links = set(robot.links)
    for p in parts:
        assert p.kind == "visual" and p.link in links
        assert p.vertices.dtype == np.float32 and p.vertices.ndim == 2
        assert p.vertices.shape[1] == 3
        assert p.faces.dtype == np.uint32 and p.faces.shape[1] == 3
        assert int(p.faces.max()) < len(p.vertices)
        assert p.normals is not None and p.normals.shape == p.vertices.shape
        assert not p.vertices.flags.writeable and not p.faces.flags.writeable
        assert all(0.0 <= c <= 1.0 for c in p.rgba)


def test_r2d2_dae_meshes_through_package_uri():
    robot = am.Robot.from_urdf(R2D2_DAE, package_roots=[PACKAGES])
    parts = robot_parts(robot, package_roots=[PACKAGES])
    dae = [p for p in parts if p.source.endswith(".dae")]
    assert len(dae) == 4
    assert all(str(PACKAGES.resolve()) in p.source for p in dae)
    # the same finger as the pybullet copy's STL: the DAE is read with its units and axes
    stl = {
        p.link: p for p in robot_parts(am.Robot.from_urdf(R2D2_STL)) if "l_finger.stl" in p.source
    }
    for p in dae:
        if p.source.endswith("l_finger.dae") and p.link == "left_gripper":
            b_dae, b_stl = _bounds(p), _bounds(stl["left_gripper"])
            size = float(np.max(b_stl[1] - b_stl[0]))
            np.testing.assert_allclose(b_dae, b_stl, atol=0.02 * size)
            break
    else:
        pytest.fail("no l_finger.dae on left_gripper")


def test_robot_level_named_material_gives_the_colour():
    robot = am.Robot.from_urdf(R2D2_DAE, package_roots=[PACKAGES])
    parts = robot_parts(robot, package_roots=[PACKAGES])
    base = [p for p in parts if p.link == "base_link"]
    assert base and all(p.rgba == (0.0, 0.0, 0.8, 1.0) for p in base)  # <material name="blue"/>
    head = [p for p in parts if p.link == "head" and p.source == "sphere"]
    assert head and head[0].rgba == (1.0, 1.0, 1.0, 1.0)


def test_box_extents_after_origin_transform(tmp_path):
    # a 0.2 x 0.4 x 0.6 box turned 90 deg about z and moved: x and y extents swap
    path = _urdf(
        tmp_path,
        """<visual><origin xyz="0.1 -0.2 0.3" rpy="0 0 1.5707963267948966"/>
           <geometry><box size="0.2 0.4 0.6"/></geometry><material name="red"/></visual>""",
    )
    (part,) = robot_parts(am.Robot.from_urdf(path))
    assert part.source == "box" and part.link == "base"
    lo, hi = _bounds(part)
    np.testing.assert_allclose(hi - lo, [0.4, 0.2, 0.6], atol=1e-6)
    np.testing.assert_allclose(0.5 * (lo + hi), [0.1, -0.2, 0.3], atol=1e-6)
    assert part.rgba == (0.9, 0.1, 0.1, 1.0)


def test_cylinder_sphere_capsule_sizes(tmp_path):
    path = _urdf(
        tmp_path,
        """<visual><geometry><cylinder radius="0.05" length="0.3"/></geometry></visual>
           <visual><origin xyz="1 0 0"/><geometry><sphere radius="0.1"/></geometry></visual>
           <visual><origin xyz="0 0 -1" rpy="1.5707963267948966 0 0"/>
             <geometry><capsule radius="0.05" length="0.3"/></geometry></visual>""",
        version="1.1",
    )
    cyl, sph, cap = robot_parts(am.Robot.from_urdf(path))
    assert (cyl.source, sph.source, cap.source) == ("cylinder", "sphere", "capsule")
    # a capsule's length is its cylinder's; turned about x, it lies along y
    lo, hi = _bounds(cap)
    np.testing.assert_allclose(hi - lo, [0.1, 0.4, 0.1], atol=1e-6)
    np.testing.assert_allclose(0.5 * (lo + hi), [0.0, 0.0, -1.0], atol=1e-6)
    lo, hi = _bounds(cyl)
    np.testing.assert_allclose(hi - lo, [0.1, 0.1, 0.3], atol=1e-6)
    r = np.linalg.norm(sph.vertices - np.array([1.0, 0.0, 0.0], np.float32), axis=1)
    np.testing.assert_allclose(r, 0.1, rtol=1e-5)
    assert cyl.rgba == _geometry.DEFAULT_RGBA  # no material: the default grey


def test_mesh_scale_scales_the_bounding_box(tmp_path):
    shutil.copy(ROBOTS / "r2d2_pybullet" / "l_finger.stl", tmp_path / "finger.stl")
    path = _urdf(
        tmp_path,
        """<visual><geometry><mesh filename="finger.stl"/></geometry></visual>
           <visual><geometry><mesh filename="finger.stl" scale="2 3 0.5"/></geometry></visual>""",
    )
    plain, scaled = robot_parts(am.Robot.from_urdf(path))
    assert plain.source == scaled.source == f"mesh:{(tmp_path / 'finger.stl').resolve()}"
    np.testing.assert_allclose(_bounds(scaled), _bounds(plain) * [2.0, 3.0, 0.5], rtol=1e-5)


def test_obj_mesh_with_origin(tmp_path):
    # a unit tetrahedron written by hand, placed 1 m up and turned 180 deg about x
    (tmp_path / "tet.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    path = _urdf(
        tmp_path,
        """<visual><origin xyz="0 0 1" rpy="3.141592653589793 0 0"/>
           <geometry><mesh filename="tet.obj" scale="0.1 0.1 0.1"/></geometry></visual>""",
    )
    (part,) = robot_parts(am.Robot.from_urdf(path))
    assert part.source.endswith("tet.obj") and len(part.faces) == 4
    expect = {(0.0, 0.0, 1.0), (0.1, 0.0, 1.0), (0.0, -0.1, 1.0), (0.0, 0.0, 0.9)}
    got = {tuple(np.round(v.astype(float), 6) + 0.0) for v in part.vertices}
    assert got == expect


def _outward(part: Part) -> bool:
    v = part.vertices.astype(np.float64)
    f = part.faces.astype(np.int64)
    centre = v.mean(axis=0)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    faces_out = np.einsum("ij,ij->i", n, v[f].mean(axis=1) - centre) > 0
    vertex_out = np.einsum("ij,ij->i", part.normals, v - centre) > 0
    return bool(faces_out.all() and vertex_out.all())


def test_mirroring_scale_keeps_faces_and_normals_outward(tmp_path):
    (tmp_path / "tet.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    path = _urdf(
        tmp_path,
        """<visual><geometry><mesh filename="tet.obj"/></geometry></visual>
           <visual><geometry><mesh filename="tet.obj" scale="-1 1 1"/></geometry></visual>""",
    )
    plain, mirrored = robot_parts(am.Robot.from_urdf(path))
    assert mirrored.vertices[:, 0].min() == pytest.approx(-1.0)
    assert _outward(plain) and _outward(mirrored)


def test_mesh_file_colour_unless_the_urdf_gives_one(tmp_path):
    (tmp_path / "tet.mtl").write_text("newmtl green\nKd 0.2 0.6 0.3\n")
    (tmp_path / "tet.obj").write_text(
        "mtllib tet.mtl\nusemtl green\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
        "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    path = _urdf(
        tmp_path,
        """<visual><geometry><mesh filename="tet.obj"/></geometry></visual>
           <visual><geometry><mesh filename="tet.obj"/></geometry>
             <material name="red"/></visual>""",
    )
    own, red = robot_parts(am.Robot.from_urdf(path))
    np.testing.assert_allclose(own.rgba[:3], [0.2, 0.6, 0.3], atol=1 / 255)
    assert red.rgba == (0.9, 0.1, 0.1, 1.0)


def test_dae_unit_is_applied(tmp_path):
    text = (PACKAGES / "urdf_tutorial" / "meshes" / "l_finger.dae").read_text()
    assert '<unit name="meter" meter="1"/>' in text
    (tmp_path / "cm.dae").write_text(text.replace('meter="1"/>', 'meter="0.01"/>', 1))
    (tmp_path / "m.dae").write_text(text)
    path = _urdf(
        tmp_path,
        """<visual><geometry><mesh filename="m.dae"/></geometry></visual>
           <visual><geometry><mesh filename="cm.dae"/></geometry></visual>""",
    )
    metres, centimetres = robot_parts(am.Robot.from_urdf(path))
    np.testing.assert_allclose(_bounds(centimetres), 0.01 * _bounds(metres), rtol=1e-5)


# ---------------------------------------------------------------------- bad meshes
def test_panda_missing_meshes_warn_per_file_and_link_and_robot_is_drawn():
    robot = am.Robot.from_urdf(PANDA, tip="panda_link8")
    with pytest.warns(GeometryWarning) as rec:
        parts = robot_parts(robot)
    ours = [w.message for w in rec if isinstance(w.message, GeometryWarning)]
    visual_meshes = [
        (lk.name, v.geometry.filename)
        for lk in robot.description.links
        for v in lk.visuals
        if isinstance(v.geometry, Mesh)
    ]
    assert len(visual_meshes) >= 8
    assert sorted((w.link, w.uri) for w in ours) == sorted(visual_meshes)
    for w in ours:
        text = str(w)
        assert "franka_panda.urdf" in text and f"'{w.link}'" in text and w.uri in text
        assert w.file is not None and w.file.endswith("franka_panda.urdf")
    # the fingers' collision boxes stand in for their visuals; every arm link still drawn
    fingers = [p for p in parts if p.link in ("panda_leftfinger", "panda_rightfinger")]
    assert fingers and all(p.source == "box" and p.kind == "visual" for p in fingers)
    drawn = {p.link for p in parts}
    assert {f"panda_link{i}" for i in range(8)} <= drawn
    assert {p.source for p in parts if p.link == "panda_link3"} <= {"dh-link", "dh-joint"}


def test_unreadable_and_oversized_meshes_warn_and_the_rest_is_drawn(tmp_path, monkeypatch):
    (tmp_path / "junk.stl").write_bytes(b"solid junk\nthis is not an stl file\x00\xff" * 3)
    shutil.copy(ROBOTS / "r2d2_pybullet" / "l_finger_tip.stl", tmp_path / "tip.stl")
    path = _urdf(
        tmp_path,
        """<visual><geometry><mesh filename="junk.stl"/></geometry></visual>
           <visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual>""",
    )
    with pytest.warns(GeometryWarning, match=r"robot\.urdf: link 'base' mesh 'junk\.stl'"):
        parts = robot_parts(am.Robot.from_urdf(path))
    assert [p.source for p in parts] == ["box"]

    big = _urdf(tmp_path, '<visual><geometry><mesh filename="tip.stl"/></geometry></visual>',
                name="big.urdf")  # fmt: skip
    size = (tmp_path / "tip.stl").stat().st_size
    monkeypatch.setattr(_geometry, "MAX_MESH_BYTES", size - 1)
    with pytest.warns(GeometryWarning, match=rf"{size} bytes > {size - 1}"):
        parts = robot_parts(am.Robot.from_urdf(big))
    # nothing of base could be drawn: the synthesised segment to the child stands in
    assert parts and {p.source for p in parts} <= {"dh-link", "dh-joint"}
    assert any(p.link == "base" for p in parts)


def test_mesh_outside_the_robot_roots_is_refused(tmp_path):
    inner = tmp_path / "inner"
    inner.mkdir()
    shutil.copy(ROBOTS / "r2d2_pybullet" / "l_finger.stl", tmp_path / "outside.stl")
    path = _urdf(inner, '<visual><geometry><mesh filename="../outside.stl"/></geometry></visual>')
    with pytest.warns(GeometryWarning, match="outside the robot's roots"):
        parts = robot_parts(am.Robot.from_urdf(path))
    assert not any(p.source.startswith("mesh:") for p in parts)


def test_collision_kind_and_cache_and_bad_kind():
    robot = am.Robot.from_urdf(R2D2_STL)
    col = robot_parts(robot, "collision")
    assert col and all(p.kind == "collision" for p in col)
    assert all(p.rgba == _geometry.DEFAULT_COLLISION_RGBA for p in col)
    assert robot_parts(robot, "collision") is col  # kept with the robot
    with pytest.raises(InputError, match="kind"):
        robot_parts(robot, "visuals")


def test_missing_trimesh_names_the_extra(monkeypatch):
    robot = am.Robot.from_urdf(R2D2_STL)
    monkeypatch.setitem(sys.modules, "trimesh", None)
    with pytest.raises(ArmatureError, match=r"armature\[viz\]"):
        robot_parts(robot)


# ---------------------------------------------------------------------- DH robots
def test_puma560_dh_stick_model():
    robot = am.models.puma560()
    parts = robot_parts(robot)
    assert parts and all(p.kind == "frame-model" for p in parts)
    joints = [p for p in parts if p.source == "dh-joint"]
    assert sorted(p.link for p in joints) == sorted(j.child for j in robot.description.joints)
    segs = {p.link: p for p in parts if p.source == "dh-link" and p.link != robot.links[0]}
    offsets = {j.parent: j.origin[:3, 3] for j in robot.description.joints
               if np.linalg.norm(j.origin[:3, 3]) > 1e-9}  # fmt: skip
    # one segment per link with an offset to its child, spanning parent origin -> child origin
    assert set(segs) == set(offsets)
    reach = sum(float(np.linalg.norm(d)) for d in offsets.values())
    r = 0.035 * reach
    for link, d in offsets.items():
        v = segs[link].vertices.astype(float)
        u = d / np.linalg.norm(d)
        along = v @ u
        radial = np.linalg.norm(v - np.outer(along, u), axis=1)
        assert along.min() == pytest.approx(0.0, abs=1e-6)
        assert along.max() == pytest.approx(np.linalg.norm(d) + r, rel=1e-5)
        assert radial.max() == pytest.approx(r, rel=1e-5)


def test_ur5_dh_model_is_drawn_on_every_link():
    robot = am.models.ur5()
    parts = robot_parts(robot)
    assert len([p for p in parts if p.source == "dh-joint"]) == robot.dof
    poses = link_poses(robot, robot.q_zero)
    assert {p.link for p in parts} <= set(poses)


# ---------------------------------------------------------------------- poses
def test_link_poses_agree_with_fk_and_move_with_q():
    robot = am.Robot.from_urdf(PANDA, tip="panda_link8")
    rng = np.random.default_rng(3)
    q1, q2 = robot.random_q(seed=rng), robot.random_q(seed=rng)
    p1 = link_poses(robot, q1)
    ref = robot.fk_all(q1)
    assert set(p1) <= set(ref) and "panda_link7" in p1
    for name, T in p1.items():
        np.testing.assert_allclose(T, ref[name], atol=1e-12)
    # the chain kernel (robot.fk with a link) is an independent path to the same frame
    np.testing.assert_allclose(p1["panda_link7"], robot.fk(q1, link="panda_link7"), atol=1e-9)
    p2 = link_poses(robot, q2)
    assert np.linalg.norm(p2["panda_link7"][:3, 3] - p1["panda_link7"][:3, 3]) > 1e-3
    np.testing.assert_allclose(p2["panda_link0"], p1["panda_link0"], atol=1e-12)
    only = link_poses(robot, q1, links=["panda_link3"])
    assert list(only) == ["panda_link3"]
    with pytest.raises(FrameError):
        link_poses(robot, q1, links=["nope"])
    with pytest.raises(InputError):
        link_poses(robot, q1[:3])
    bad = q1.copy()
    bad[2] = np.nan
    with pytest.raises(InputError, match="non-finite"):
        link_poses(robot, bad)


def test_tip_parts_land_where_fk_says():
    robot = am.models.puma560()
    parts = robot_parts(robot)
    tip = [p for p in parts if p.link == robot.tip_link and p.source == "dh-joint"][0]
    rng = np.random.default_rng(7)
    centres = []
    for _ in range(3):
        q = rng.uniform(-2.0, 2.0, robot.dof)
        T = link_poses(robot, q)[robot.tip_link]
        W = tip.world_vertices(T)
        # the joint cylinder is centred on its frame: its centroid is the link origin
        centre = 0.5 * (W.min(axis=0) + W.max(axis=0))
        T_fk = robot.fk(q, link=robot.tip_link)
        extent = float(np.max(W.max(axis=0) - W.min(axis=0)))
        np.testing.assert_allclose(W.mean(axis=0), T_fk[:3, 3], atol=1e-6 * extent + 1e-9)
        centres.append(centre)
    assert np.linalg.norm(centres[0] - centres[1]) > 1e-3


def test_r2d2_gripper_parts_follow_the_prismatic_joint():
    robot = am.Robot.from_urdf(R2D2_STL, tip="left_tip")
    parts = [p for p in robot_parts(robot) if p.link == "left_tip"]
    assert parts
    i = robot.joint_names.index("gripper_extension")
    q0 = np.clip(robot.q_zero, robot.lower, robot.upper)
    q1 = q0.copy()
    q1[i] = robot.lower[i] if robot.lower[i] < q0[i] - 0.05 else robot.upper[i]
    part = parts[0]
    moved = [part.world_vertices(link_poses(robot, q)["left_tip"]).mean(axis=0) for q in (q0, q1)]
    axis_world = robot.fk(q0, link="gripper_pole")[:3, :3] @ np.array([1.0, 0.0, 0.0])
    step = moved[1] - moved[0]
    # a prismatic joint: the tip's parts slide by exactly the joint travel along its axis
    np.testing.assert_allclose(step, (q1[i] - q0[i]) * axis_world, atol=1e-6)


def test_xacro_robot_meshes_resolve_from_its_packages():
    robot = am.Robot.from_urdf(
        ROBOTS / "xacro" / "r2d2_macroed.urdf.xacro", package_roots=[PACKAGES]
    )
    parts = robot_parts(robot, package_roots=[PACKAGES])
    written = [v for lk in robot.description.links for v in lk.visuals
               if isinstance(v.geometry, Mesh)]  # fmt: skip
    assert written and len([p for p in parts if p.source.endswith(".dae")]) == len(written)


def test_geometry_warning_keeps_its_fields_through_pickle():
    import pickle

    w = GeometryWarning("mesh file not found", file="r.urdf", link="l1", uri="package://p/m.stl")
    back = pickle.loads(pickle.dumps(w))
    assert isinstance(back, GeometryWarning) and isinstance(back, am.ArmatureWarning)
    assert (back.file, back.link, back.uri, str(back)) == (w.file, w.link, w.uri, str(w))


def test_a_kind_the_urdf_lacks_gets_the_stick_model(tmp_path):
    path = _urdf(tmp_path, "<collision><geometry><box size='0.1 0.1 0.1'/></geometry></collision>")
    robot = am.Robot.from_urdf(path)
    visual, collision = robot_parts(robot, "visual"), robot_parts(robot, "collision")
    assert [p.source for p in collision] == ["box"]
    assert {p.kind for p in visual} == {"frame-model"}
    assert {p.link for p in visual} == {"base", "child"}  # segment base -> child, joint on child
    poses = link_poses(robot, robot.q_zero)
    assert {p.link for p in visual + collision} <= set(poses)
