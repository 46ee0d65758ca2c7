"""SRDF group states as named positions: parsing, unknown joints (file and line), merging
with the URDF's model states and a robot config's ``[named]`` table."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import armature as am
from armature._errors import URDFError
from armature.model._srdf import load_srdf, parse_srdf
from tests._shared import ROBOTS

ERD = Path(__file__).resolve().parents[1] / "robots" / "example_robot_data"

ARM = """<robot name="arm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="g"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
    <limit lower="0.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="grip" type="prismatic">
    <parent link="l2"/><child link="g"/><limit lower="0" upper="0.04" effort="1" velocity="1"/>
  </joint>
  <model_state name="home"><joint_state joint="j1" position="0.1"/></model_state>
  <model_state name="urdf_only"><joint_state joint="j1" position="0.2"/></model_state>
</robot>
"""

SRDF = """<?xml version="1.0"?>
<robot name="arm">
  <virtual_joint name="world_joint" type="fixed" parent_frame="world" child_link="base"/>
  <group name="arm"><joint name="j1"/><joint name="j2"/></group>
  <group_state name="home" group="arm">
    <joint name="j1" value="0.5"/>
    <joint name="j2" value="1.0"/>
  </group_state>
  <group_state name="home" group="hand">
    <joint name="grip" value="0.03"/>
  </group_state>
  <group_state name="open" group="hand">
    <joint name="grip" value="0.04"/>
    <joint name="world_joint" value="0"/>
  </group_state>
</robot>
"""


@pytest.fixture
def files(tmp_path):
    (tmp_path / "arm.urdf").write_text(ARM)
    (tmp_path / "arm.srdf").write_text(SRDF)
    return tmp_path


def test_parse_srdf():
    s = parse_srdf(SRDF, file="a.srdf")
    assert s.name == "arm" and s.virtual_joints == ("world_joint",)
    assert [(g.name, g.group, g.line) for g in s.group_states] == [
        ("home", "arm", 5),
        ("home", "hand", 9),
        ("open", "hand", 12),
    ]
    (jn, v), _ = s.group_states[0].joints
    assert jn == "j1" and v.tolist() == [0.5] and not v.flags.writeable
    assert s.group_states[0].lines == (6, 7)


def test_srdf_states_named_positions_over_model_states(files):
    robot = am.Robot.from_urdf(files / "arm.urdf", tip="g", srdf=files / "arm.srdf")
    named = robot.named_positions
    # 'home' for the arm and for the hand add up; the SRDF wins over the URDF's model_state
    np.testing.assert_array_equal(named["home"], [0.5, 1.0, 0.03])
    # j2 not given: nearest 0 inside [0.5, 1.5]; the virtual joint is ignored
    np.testing.assert_array_equal(named["open"], [0.0, 0.5, 0.04])
    np.testing.assert_array_equal(named["urdf_only"], [0.2, 0.5, 0.0])
    # a chain without the gripper: hand-only states name none of its joints
    arm = am.Robot.from_urdf(files / "arm.urdf", tip="l2", srdf=files / "arm.srdf")
    assert set(arm.named_positions) == {"home", "urdf_only"}
    np.testing.assert_array_equal(arm.named_positions["home"], [0.5, 1.0])


def test_from_urdf_string_with_srdf(files):
    robot = am.Robot.from_urdf_string(ARM, tip="g", srdf=files / "arm.srdf")
    np.testing.assert_array_equal(robot.named_positions["open"], [0.0, 0.5, 0.04])


@pytest.mark.parametrize(
    ("old", "new", "line", "reason"),
    [
        ('<joint name="j2" value="1.0"/>', '<joint name="j9" value="1.0"/>', 7, "'j9'"),
        ('<joint name="j2" value="1.0"/>', '<joint name="j2" value="x"/>', 7, "numbers"),
        ('<joint name="j2" value="1.0"/>', '<joint name="j2"/>', 7, "'value'"),
        ('<joint name="j2" value="1.0"/>', '<joint name="j1" value="1"/>', 7, "twice"),
        ('<group_state name="open" group="hand">', '<group_state group="hand">', 12, "name"),
    ],
)
def test_bad_srdf_is_an_error_with_file_and_line(files, old, new, line, reason):
    bad = files / "bad.srdf"
    bad.write_text(SRDF.replace(old, new, 1))
    with pytest.raises(URDFError, match=reason) as ei:
        am.Robot.from_urdf(files / "arm.urdf", tip="g", srdf=bad)
    assert ei.value.file == str(bad) and ei.value.line == line
    assert f"{bad}:{line}" in str(ei.value)


def test_srdf_value_count_must_match_dof(files):
    bad = files / "bad.srdf"
    bad.write_text(SRDF.replace('value="0.5"', 'value="0.5 0.1"'))
    with pytest.raises(URDFError, match="joint 'j1' has 1 DOF, got 2 values") as ei:
        am.Robot.from_urdf(files / "arm.urdf", tip="g", srdf=bad)
    assert ei.value.line == 6


def test_srdf_is_read_safely(tmp_path):
    p = tmp_path / "x.srdf"
    p.write_text('<!DOCTYPE r [<!ENTITY a "b">]><robot name="r"/>')
    with pytest.raises(URDFError, match="DTD"):
        load_srdf(p)
    with pytest.raises(URDFError, match="cannot read"):
        load_srdf(tmp_path / "none.srdf")
    with pytest.raises(URDFError, match="not <robot>"):
        parse_srdf("<model/>")


def test_real_panda_srdf_against_its_urdf():
    s = load_srdf(ERD / "panda.srdf")
    assert [g.name for g in s.group_states] == ["default"]


def test_config_srdf_and_named_merge(files):
    (files / "arm.toml").write_text(
        '[robot]\nurdf = "arm.urdf"\ntip = "g"\nsrdf = "arm.srdf"\n\n'
        "[named]\nopen = [1.0, 1.0, 0.01]\nmine = [0.0, 0.5, 0.0]\n"
    )
    robot = am.Robot.from_config(files / "arm.toml")
    named = robot.named_positions
    assert set(named) == {"home", "open", "urdf_only", "mine"}
    np.testing.assert_array_equal(named["open"], [1.0, 1.0, 0.01])  # [named] wins
    np.testing.assert_array_equal(named["home"], [0.5, 1.0, 0.03])  # SRDF over model_state


def test_config_strict_and_bad_srdf(files):
    (files / "arm.toml").write_text('[robot]\nurdf = "arm.urdf"\nsrdf = 3\n')
    with pytest.raises(am.ConfigError, match="robot.srdf"):
        am.Robot.from_config(files / "arm.toml")
    (files / "arm.toml").write_text('[robot]\nurdf = "arm.urdf"\nstrict = "yes"\n')
    with pytest.raises(am.ConfigError, match="robot.strict"):
        am.Robot.from_config(files / "arm.toml")
    shutil.copy(ERD / "romeo_laas_small.urdf", files / "romeo.urdf")
    (files / "t.toml").write_text('[robot]\nurdf = "romeo.urdf"\nstrict = true\n')
    with pytest.raises(URDFError, match="missing required attribute 'filename'"):
        am.Robot.from_config(files / "t.toml")


def test_dh_robot_takes_an_srdf(tmp_path):
    robot = am.models.puma560()
    p = tmp_path / "p.srdf"
    names = robot.joint_names
    p.write_text(
        '<robot name="p"><group_state name="up" group="arm">'
        + "".join(f'<joint name="{n}" value="0.25"/>' for n in names)
        + "</group_state></robot>"
    )
    np.testing.assert_array_equal(robot.with_srdf(p).named_positions["up"], [0.25] * 6)
    assert set(robot.named_positions) <= set(robot.with_srdf(p).named_positions)


def test_shared_panda_config_still_loads(tmp_path):
    shutil.copy(ROBOTS / "franka_panda.urdf", tmp_path)
    shutil.copy(ERD / "panda.srdf", tmp_path)
    (tmp_path / "p.toml").write_text(
        '[robot]\nurdf = "franka_panda.urdf"\ntip = "panda_link8"\nsrdf = "panda.srdf"\n'
    )
    robot = am.Robot.from_config(tmp_path / "p.toml")
    assert robot.named_positions["default"][3] == -2.35619
