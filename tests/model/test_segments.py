"""robot.segments: the public, read-only view of the compiled tree (issue 18).

Other layers (the MuJoCo driver, reach maps) read a robot's chain through this view, never
through its private fields; composing the view must give what the kinematics computes.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import armature as am
from armature.model import JointCode, Segment
from tests._shared import ROBOTS, fk_tol

pytestmark = pytest.mark.filterwarnings("ignore::armature.URDFWarning")

# a floating and a planar joint (multi-DOF components) and a mimic, in one small file
_MULTI = """<robot name="multi">
  <link name="world"/><link name="body"/><link name="sled"/><link name="arm"/><link name="twin"/>
  <joint name="free" type="floating"><parent link="world"/><child link="body"/>
    <origin xyz="0.1 0 0.2" rpy="0.1 0.2 0.3"/></joint>
  <joint name="plane" type="planar"><parent link="body"/><child link="sled"/>
    <origin xyz="0 0.3 0"/><axis xyz="0 0 1"/></joint>
  <joint name="j" type="revolute"><parent link="sled"/><child link="arm"/>
    <origin xyz="0.5 0 0" rpy="0 0.3 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="m" type="prismatic"><parent link="arm"/><child link="twin"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 1 0"/><mimic joint="j" multiplier="0.5" offset="0.1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>"""


def _robots():
    yield am.models.panda()  # DH
    yield am.models.get("panda_urdf")
    yield am.Robot.from_urdf(ROBOTS / "franka_panda.urdf")  # with a mimic finger
    yield am.Robot.from_urdf(ROBOTS / "pr2.urdf", tip="r_gripper_tool_frame")
    yield am.Robot.from_urdf(ROBOTS / "pr2.urdf")  # a tree
    yield am.Robot.from_urdf_string(_MULTI, tip="twin")
    base = np.eye(4)
    base[:3, 3] = [1.0, -0.5, 0.25]
    tool = np.eye(4)
    tool[2, 3] = 0.1
    yield am.models.ur5().with_base(base).with_tool(tool)


def _link_poses(robot, q):
    """Every link's pose composed from robot.segments alone."""
    segs = robot.segments
    T_seg = []
    for s in segs:
        T_parent = robot.root_pose if s.parent < 0 else T_seg[s.parent]
        T_seg.append(T_parent @ s.transform(q))
    out = {robot.links[0]: robot.root_pose}
    out.update({s.link: T_seg[i] for i, s in enumerate(segs) if s.link is not None})
    return out


@pytest.mark.parametrize("robot", list(_robots()), ids=lambda r: f"{r.name}:{r.tip_link}")
def test_composing_the_segments_is_fk_all_and_fk(robot):
    rng = np.random.default_rng(18)
    for _ in range(5):
        q = robot.random_q(seed=rng)
        want = robot.fk_all(q)
        got = _link_poses(robot, q)
        assert set(got) == set(want) == set(robot.links)
        for link, T in want.items():
            np.testing.assert_allclose(got[link], T, atol=fk_tol(robot), err_msg=link)
        if robot.tip_link is not None:
            # the chain from the base link's pose down to the tip, then the tool
            T = want[robot.base_link]
            for i in robot.chain_segments:
                T = T @ robot.segments[i].transform(q)
            np.testing.assert_allclose(T @ robot.tool, robot.fk(q), atol=fk_tol(robot))


@pytest.mark.parametrize("robot", list(_robots()), ids=lambda r: f"{r.name}:{r.tip_link}")
def test_every_active_joint_is_driven_once_by_a_non_mimic_segment(robot):
    segs = robot.segments
    drivers = [s for s in segs if s.moves and not s.mimic]
    on_chain = set(robot.chain_segments)
    drivers = [s for s in drivers if segs.index(s) in on_chain]
    assert sorted(s.q_index for s in drivers) == list(range(robot.dof))
    for s in drivers:
        assert s.name == robot.joint_names[s.q_index]
        assert (s.multiplier, s.offset) == (1.0, 0.0)
    for s in segs:
        assert isinstance(s.code, JointCode)
        assert s.code in (JointCode.FIXED, JointCode.REVOLUTE, JointCode.PRISMATIC)
        assert s.parent < segs.index(s)
        if s.code == JointCode.FIXED:
            assert s.q_index == -1 and not s.moves


def test_mimic_and_multi_dof_components():
    robot = am.Robot.from_urdf_string(_MULTI, tip="twin")
    by_name = {s.name: s for s in robot.segments}
    assert [s.name for s in robot.segments if s.joint == "free"] == [
        "free/x", "free/y", "free/z", "free/yaw", "free/pitch", "free/roll",
    ]  # fmt: skip
    assert by_name["free/x"].link is None and by_name["free/roll"].link == "body"
    m = by_name["m"]
    assert m.mimic and m.code == JointCode.PRISMATIC
    assert m.q_index == robot.joint_names.index("j")
    assert (m.multiplier, m.offset) == (0.5, 0.1)
    np.testing.assert_allclose(m.axis, np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0))
    q = robot.random_q(seed=3)
    assert m.value(q) == pytest.approx(0.5 * q[robot.joint_names.index("j")] + 0.1)


def test_the_view_is_read_only_and_cached():
    robot = am.Robot.from_urdf(ROBOTS / "franka_panda.urdf")
    segs = robot.segments
    assert segs is robot.segments  # derived once, kept with the robot
    s = segs[1]
    assert isinstance(s, Segment)
    for arr in (s.T_fixed, s.axis):
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.q_index = 3  # type: ignore[misc]
    pose = robot.root_pose
    pose[0, 3] = 9.0
    assert robot.root_pose[0, 3] == 0.0


def test_a_chain_from_an_inner_base_and_a_tree():
    pr2 = am.Robot.from_urdf(ROBOTS / "pr2.urdf")
    arm = pr2.chain("r_gripper_tool_frame", base="torso_lift_link")
    chain = arm.chain_segments
    assert arm.segments[chain[0]].parent == arm.segments.index(
        next(s for s in arm.segments if s.link == "torso_lift_link")
    )
    assert arm.segments[chain[-1]].link == "r_gripper_tool_frame"
    # a tree: every segment below the root
    assert pr2.chain_segments == tuple(range(len(pr2.segments)))
