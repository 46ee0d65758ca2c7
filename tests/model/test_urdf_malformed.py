"""A table of malformed URDFs, made by mutating one valid template.

Under ``strict=True`` each case must raise ``URDFError`` (never a borrowed exception) whose
fields and message name the element, its ``name`` and the attribute at fault, with the right
line for >= 95% of the table. Without ``strict``, the cases in ``SOFT`` (defects that do not
change the kinematics) load with a ``URDFWarning`` carrying the same message, and every other
case raises the same error. The table is also run under ``python -O`` and under a
comma-decimal locale.
"""

from __future__ import annotations

import locale
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armature._errors import URDFError, URDFWarning
from armature.model._urdf_parse import parse_urdf

TEMPLATE = """<?xml version="1.0"?>
<robot name="t" version="1.2">
  <material name="red">
    <color rgba="1 0 0 1"/>
  </material>
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
    <visual name="v">
      <origin xyz="0 0 0"/>
      <geometry><box size="1 1 1"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.1" length="1"/></geometry>
    </collision>
  </link>
  <link name="l1"/>
  <link name="l2"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
    <dynamics damping="0.1"/>
    <safety_controller k_velocity="1"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="l1"/>
    <child link="l2"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" effort="10" velocity="1"/>
    <mimic joint="j1" multiplier="2" offset="0.1"/>
  </joint>
</robot>
"""

ROBOT = '<robot name="t" version="1.2">'
INERTIA = '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>'
BOX = '<box size="1 1 1"/>'
CYL = '<cylinder radius="0.1" length="1"/>'
J1_ORIGIN = '<origin xyz="0 0 1" rpy="0 0 0"/>'
J1_LIMIT = '<limit lower="-1" upper="1" effort="10" velocity="2"/>'
J2_LIMIT = '<limit lower="0" upper="0.5" effort="10" velocity="1"/>'
MIMIC = '<mimic joint="j1" multiplier="2" offset="0.1"/>'
J1 = '<joint name="j1" type="revolute">'

# (id, [(old, new), ...], element, name, attribute-substring, line). The first `old` of
# each case must occur in the template; each replacement hits its first occurrence.
CASES: list[tuple[str, list[tuple[str, str]], str | None, str | None, str | None, int | None]] = [
    ("robot_no_name", [(ROBOT, '<robot version="1.2">')], "robot", None, "name", 2),
    ("robot_empty_name", [(ROBOT, '<robot name="" version="1.2">')], "robot", "", "name", 2),
    ("version_malformed", [('version="1.2"', 'version="1.x"')], "robot", "t", "version", 2),
    ("version_too_high", [('version="1.2"', 'version="3.0"')], "robot", "t", "version", 2),
    ("version_too_low", [('version="1.2"', 'version="0.5"')], "robot", "t", "version", 2),
    ("version_three_parts", [('version="1.2"', 'version="1.0.0"')], "robot", "t", "version", 2),
    ("root_not_robot", [(ROBOT, '<robt name="t">'), ("</robot>", "</robt>")], "robt", "t", None, 2),
    (
        "two_roots",
        [('<link name="l2"/>', '<link name="l2"/>\n  <link name="extra"/>')],
        "link",
        "extra",
        None,
        23,
    ),
    (
        "duplicate_link",
        [('<link name="l2"/>', '<link name="l2"/><link name="l1"/>')],
        "link",
        "l1",
        "name",
        22,
    ),
    (
        "duplicate_joint",
        [('<joint name="j2"', '<joint name="j1"'), ('joint="j1"', 'joint="j9"')],
        "joint",
        "j1",
        "name",
        32,
    ),
    (
        "duplicate_material",
        [("</material>", '</material><material name="red"><color rgba="0 0 0 1"/></material>')],
        "material",
        "red",
        "name",
        5,
    ),
    ("global_material_no_color", [('<color rgba="1 0 0 1"/>', "")], "material", "red", None, 3),
    (
        "undefined_material",
        [('<material name="red"/>', '<material name="blue"/>')],
        "link",
        "base",
        "visual/material/@name",
        15,
    ),
    ("rgba_three", [('rgba="1 0 0 1"', 'rgba="1 0 0"')], "material", "red", "color/@rgba", 4),
    ("rgba_out_of_range", [('rgba="1 0 0 1"', 'rgba="2 0 0 1"')], "material", "red", "rgba", 4),
    (
        "texture_no_filename",
        [('<color rgba="1 0 0 1"/>', '<color rgba="1 0 0 1"/><texture/>')],
        "material",
        "red",
        "texture/@filename",
        4,
    ),
    ("link_no_name", [('<link name="l1"/>', "<link/>")], "link", None, "name", 21),
    ("link_empty_name", [('<link name="l1"/>', '<link name=""/>')], "link", "", "name", 21),
    (
        "mass_negative",
        [('<mass value="1"/>', '<mass value="-1"/>')],
        "link",
        "base",
        "inertial/mass/@value",
        9,
    ),
    (
        "mass_nan",
        [('<mass value="1"/>', '<mass value="nan"/>')],
        "link",
        "base",
        "inertial/mass/@value",
        9,
    ),
    (
        "mass_inf",
        [('<mass value="1"/>', '<mass value="inf"/>')],
        "link",
        "base",
        "inertial/mass/@value",
        9,
    ),
    (
        "mass_overflow",
        [('<mass value="1"/>', '<mass value="1e999"/>')],
        "link",
        "base",
        "mass/@value",
        9,
    ),
    ("mass_missing", [('<mass value="1"/>', "")], "link", "base", "inertial/mass", 7),
    (
        "mass_no_value",
        [('<mass value="1"/>', "<mass/>")],
        "link",
        "base",
        "inertial/mass/@value",
        9,
    ),
    ("inertia_missing", [(INERTIA, "")], "link", "base", "inertial/inertia", 7),
    ("inertia_no_ixx", [('ixx="0.1" ', "")], "link", "base", "inertial/inertia/@ixx", 10),
    (
        "inertia_negative_diag",
        [('ixx="0.1"', 'ixx="-0.1"')],
        "link",
        "base",
        "inertial/inertia",
        10,
    ),
    ("inertia_not_psd", [('ixy="0"', 'ixy="5"')], "link", "base", "inertial/inertia", 10),
    ("inertia_nan", [('iyz="0"', 'iyz="nan"')], "link", "base", "inertia/@iyz", 10),
    ("inertia_comma_decimal", [('izz="0.1"', 'izz="0,1"')], "link", "base", "inertia/@izz", 10),
    (
        "inertial_origin_two",
        [('<origin xyz="0 0 0" rpy="0 0 0"/>', '<origin xyz="0 0" rpy="0 0 0"/>')],
        "link",
        "base",
        "inertial/origin/@xyz",
        8,
    ),
    (
        "inertial_origin_rpy_nan",
        [('rpy="0 0 0"/>\n      <mass', 'rpy="0 nan 0"/>\n      <mass')],
        "link",
        "base",
        "inertial/origin/@rpy",
        8,
    ),
    (
        "two_inertials",
        [("</inertial>", f'</inertial><inertial><mass value="1"/>{INERTIA}</inertial>')],
        "link",
        "base",
        "inertial",
        11,
    ),
    (
        "visual_no_geometry",
        [(f"<geometry>{BOX}</geometry>", "")],
        "link",
        "base",
        "visual/geometry",
        12,
    ),
    (
        "geometry_empty",
        [(f"<geometry>{BOX}</geometry>", "<geometry></geometry>")],
        "link",
        "base",
        "visual/geometry",
        14,
    ),
    (
        "geometry_two_shapes",
        [(BOX, BOX + '<sphere radius="1"/>')],
        "link",
        "base",
        "visual/geometry/sphere",
        14,
    ),
    (
        "geometry_unknown",
        [(BOX, '<torus radius="1"/>')],
        "link",
        "base",
        "visual/geometry/torus",
        14,
    ),
    ("box_no_size", [(BOX, "<box/>")], "link", "base", "visual/geometry/box/@size", 14),
    ("box_size_two", [(BOX, '<box size="1 1"/>')], "link", "base", "box/@size", 14),
    ("box_negative", [(BOX, '<box size="1 -1 1"/>')], "link", "base", "box/@size", 14),
    (
        "cylinder_no_radius",
        [(CYL, '<cylinder length="1"/>')],
        "link",
        "base",
        "collision/geometry/cylinder/@radius",
        18,
    ),
    (
        "cylinder_negative_length",
        [(CYL, '<cylinder radius="0.1" length="-1"/>')],
        "link",
        "base",
        "cylinder/@length",
        18,
    ),
    ("sphere_negative", [(BOX, '<sphere radius="-0.5"/>')], "link", "base", "sphere/@radius", 14),
    ("sphere_no_radius", [(BOX, "<sphere/>")], "link", "base", "sphere/@radius", 14),
    ("mesh_no_filename", [(BOX, "<mesh/>")], "link", "base", "mesh/@filename", 14),
    ("mesh_empty_filename", [(BOX, '<mesh filename=""/>')], "link", "base", "mesh/@filename", 14),
    (
        "mesh_bad_scale",
        [(BOX, '<mesh filename="a.stl" scale="1 1"/>')],
        "link",
        "base",
        "mesh/@scale",
        14,
    ),
    (
        "capsule_in_1_0",
        [('version="1.2"', 'version="1.0"'), (BOX, '<capsule radius="1" length="1"/>')],
        "link",
        "base",
        "visual/geometry/capsule",
        14,
    ),
    (
        "quat_in_1_0",
        [('version="1.2"', 'version="1.0"'), (J1_ORIGIN, '<origin quat_xyzw="0 0 0 1"/>')],
        "joint",
        "j1",
        "origin/@quat_xyzw",
        26,
    ),
    (
        "quat_and_rpy",
        [(J1_ORIGIN, '<origin xyz="0 0 1" rpy="0 0 0" quat_xyzw="0 0 0 1"/>')],
        "joint",
        "j1",
        "origin/@quat_xyzw",
        26,
    ),
    (
        "quat_zero",
        [(J1_ORIGIN, '<origin quat_xyzw="0 0 0 0"/>')],
        "joint",
        "j1",
        "origin/@quat_xyzw",
        26,
    ),
    (
        "quat_three",
        [(J1_ORIGIN, '<origin quat_xyzw="0 0 1"/>')],
        "joint",
        "j1",
        "origin/@quat_xyzw",
        26,
    ),
    (
        "acceleration_in_1_1",
        [('version="1.2"', 'version="1.1"'), ('velocity="2"', 'velocity="2" acceleration="1"')],
        "joint",
        "j1",
        "limit/@acceleration",
        28,
    ),
    (
        "acceleration_negative",
        [('velocity="2"', 'velocity="2" acceleration="-1"')],
        "joint",
        "j1",
        "limit/@acceleration",
        28,
    ),
    ("jerk_nan", [('velocity="2"', 'velocity="2" jerk="nan"')], "joint", "j1", "limit/@jerk", 28),
    (
        "joint_no_name",
        [(J1, '<joint type="revolute">'), ('joint="j1"', 'joint="j2"')],
        "joint",
        None,
        "name",
        23,
    ),
    ("joint_empty_name", [(J1, '<joint name="" type="revolute">')], "joint", "", "name", 23),
    ("joint_no_type", [(J1, '<joint name="j1">')], "joint", "j1", "type", 23),
    ("joint_unknown_type", [(J1, '<joint name="j1" type="ball">')], "joint", "j1", "type", 23),
    ("joint_no_parent", [('<parent link="base"/>', "")], "joint", "j1", "parent", 23),
    ("joint_no_child", [('<child link="l1"/>', "")], "joint", "j1", "child", 23),
    (
        "joint_two_children",
        [('<child link="l1"/>', '<child link="l1"/><child link="l2"/>')],
        "joint",
        "j1",
        "child",
        25,
    ),
    ("parent_no_link", [('<parent link="base"/>', "<parent/>")], "joint", "j1", "parent/@link", 24),
    (
        "parent_unknown",
        [('<parent link="base"/>', '<parent link="nope"/>')],
        "joint",
        "j1",
        "parent/@link",
        24,
    ),
    (
        "child_unknown",
        [('<child link="l1"/>', '<child link="nope"/>')],
        "joint",
        "j1",
        "child/@link",
        25,
    ),
    (
        "joint_self_loop",
        [('<child link="l1"/>', '<child link="base"/>')],
        "joint",
        "j1",
        "child",
        23,
    ),
    (
        "link_two_parents",
        [
            ('<parent link="l1"/>', '<parent link="base"/>'),
            ('<child link="l2"/>', '<child link="l1"/>'),
        ],
        "joint",
        "j2",
        "child/@link",
        34,
    ),
    (
        "kinematic_loop",
        [('<parent link="base"/>', '<parent link="l2"/>')],
        "joint",
        "j1",
        "child",
        23,
    ),
    ("revolute_no_limit", [(J1_LIMIT, "")], "joint", "j1", "limit", 23),
    ("prismatic_no_limit", [(J2_LIMIT, "")], "joint", "j2", "limit", 32),
    (
        "limit_no_effort",
        [('effort="10" velocity="2"', 'velocity="2"')],
        "joint",
        "j1",
        "limit/@effort",
        28,
    ),
    (
        "limit_no_velocity",
        [('effort="10" velocity="2"', 'effort="10"')],
        "joint",
        "j1",
        "limit/@velocity",
        28,
    ),
    (
        "limit_effort_negative",
        [('effort="10" velocity="2"', 'effort="-10" velocity="2"')],
        "joint",
        "j1",
        "limit/@effort",
        28,
    ),
    (
        "limit_velocity_negative",
        [('velocity="2"', 'velocity="-2"')],
        "joint",
        "j1",
        "limit/@velocity",
        28,
    ),
    (
        "limit_lower_gt_upper",
        [('lower="-1" upper="1"', 'lower="2" upper="1"')],
        "joint",
        "j1",
        "limit/@lower",
        28,
    ),
    ("limit_upper_nan", [('upper="1"', 'upper="nan"')], "joint", "j1", "limit/@upper", 28),
    (
        "limit_velocity_word",
        [('velocity="2"', 'velocity="fast"')],
        "joint",
        "j1",
        "limit/@velocity",
        28,
    ),
    (
        "limit_lower_two_numbers",
        [('lower="-1"', 'lower="-1 0"')],
        "joint",
        "j1",
        "limit/@lower",
        28,
    ),
    (
        "axis_zero_revolute",
        [('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>')],
        "joint",
        "j1",
        "axis/@xyz",
        27,
    ),
    (
        "axis_zero_prismatic",
        [('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>')],
        "joint",
        "j2",
        "axis/@xyz",
        35,
    ),
    ("axis_two", [('<axis xyz="0 0 1"/>', '<axis xyz="0 1"/>')], "joint", "j1", "axis/@xyz", 27),
    (
        "axis_nan",
        [('<axis xyz="0 0 1"/>', '<axis xyz="0 0 nan"/>')],
        "joint",
        "j1",
        "axis/@xyz",
        27,
    ),
    ("axis_no_xyz", [('<axis xyz="0 0 1"/>', "<axis/>")], "joint", "j1", "axis/@xyz", 27),
    ("origin_xyz_four", [(J1_ORIGIN, '<origin xyz="0 0 1 1"/>')], "joint", "j1", "origin/@xyz", 26),
    (
        "origin_xyz_word",
        [(J1_ORIGIN, '<origin xyz="0 zero 1"/>')],
        "joint",
        "j1",
        "origin/@xyz",
        26,
    ),
    ("origin_xyz_inf", [(J1_ORIGIN, '<origin xyz="0 0 inf"/>')], "joint", "j1", "origin/@xyz", 26),
    ("origin_xyz_hex", [(J1_ORIGIN, '<origin xyz="0x1 0 0"/>')], "joint", "j1", "origin/@xyz", 26),
    (
        "origin_xyz_underscore",
        [(J1_ORIGIN, '<origin xyz="1_0 0 0"/>')],
        "joint",
        "j1",
        "origin/@xyz",
        26,
    ),
    ("origin_rpy_nan", [(J1_ORIGIN, '<origin rpy="NaN 0 0"/>')], "joint", "j1", "origin/@rpy", 26),
    ("two_origins", [(J1_ORIGIN, J1_ORIGIN + J1_ORIGIN)], "joint", "j1", "origin", 26),
    (
        "dynamics_empty",
        [('<dynamics damping="0.1"/>', "<dynamics/>")],
        "joint",
        "j1",
        "dynamics",
        29,
    ),
    ("dynamics_word", [('damping="0.1"', 'damping="x"')], "joint", "j1", "dynamics/@damping", 29),
    (
        "safety_no_k_velocity",
        [('<safety_controller k_velocity="1"/>', '<safety_controller k_position="1"/>')],
        "joint",
        "j1",
        "safety_controller/@k_velocity",
        30,
    ),
    ("mimic_no_joint", [(MIMIC, '<mimic multiplier="2"/>')], "joint", "j2", "mimic/@joint", 37),
    ("mimic_unknown", [(MIMIC, '<mimic joint="jX"/>')], "joint", "j2", "mimic/@joint", 37),
    ("mimic_self", [(MIMIC, '<mimic joint="j2"/>')], "joint", "j2", "mimic/@joint", 37),
    (
        "mimic_cycle",
        [
            (
                '<safety_controller k_velocity="1"/>',
                '<safety_controller k_velocity="1"/><mimic joint="j2"/>',
            )
        ],
        "joint",
        "j1",
        "mimic/@joint",
        30,
    ),
    (
        "mimic_multiplier_nan",
        [(MIMIC, '<mimic joint="j1" multiplier="nan"/>')],
        "joint",
        "j2",
        "mimic/@multiplier",
        37,
    ),
    (
        "calibration_word",
        [('<dynamics damping="0.1"/>', '<dynamics damping="0.1"/><calibration rising="x"/>')],
        "joint",
        "j1",
        "calibration/@rising",
        29,
    ),
    ("xml_unclosed_root", [("</robot>", "")], None, None, "not well-formed", 40),
    (
        "xml_bad_quote",
        [('<link name="l1"/>', '<link name="l1/>')],
        None,
        None,
        "not well-formed",
        21,
    ),
    ("xml_mismatched_tag", [("</inertial>", "</inertia>")], None, None, "not well-formed", 11),
    (
        "xml_undefined_entity",
        [('<link name="l1"/>', '<link name="&foo;"/>')],
        None,
        None,
        "not well-formed",
        21,
    ),
    ("xml_two_roots", [("</robot>\n", "</robot>\n<robot/>")], None, None, "not well-formed", 40),
]


# Defects that do not change the kinematics: warnings unless strict.
SOFT = {
    "robot_no_name",
    "robot_empty_name",
    "duplicate_material",
    "global_material_no_color",
    "undefined_material",
    "rgba_three",
    "rgba_out_of_range",
    "texture_no_filename",
    "mass_negative",
    "mass_nan",
    "mass_inf",
    "mass_overflow",
    "mass_missing",
    "mass_no_value",
    "inertia_missing",
    "inertia_no_ixx",
    "inertia_negative_diag",
    "inertia_not_psd",
    "inertia_nan",
    "inertia_comma_decimal",
    "inertial_origin_two",
    "inertial_origin_rpy_nan",
    "two_inertials",
    "visual_no_geometry",
    "geometry_empty",
    "geometry_two_shapes",
    "geometry_unknown",
    "box_no_size",
    "box_size_two",
    "box_negative",
    "cylinder_no_radius",
    "cylinder_negative_length",
    "sphere_negative",
    "sphere_no_radius",
    "mesh_no_filename",
    "mesh_empty_filename",
    "mesh_bad_scale",
    "capsule_in_1_0",
    "acceleration_in_1_1",
    "acceleration_negative",
    "jerk_nan",
    "limit_no_effort",
    "limit_no_velocity",
    "limit_effort_negative",
    "limit_velocity_negative",
    "limit_velocity_word",
    "dynamics_empty",
    "dynamics_word",
    "safety_no_k_velocity",
    "mimic_unknown",
    "calibration_word",
}


def mutate(replacements: list[tuple[str, str]]) -> str:
    text = TEMPLATE
    for old, new in replacements:
        if old not in text:
            raise RuntimeError(f"table error: {old!r} not in template")
        text = text.replace(old, new, 1)
    return text


def check_case(case) -> tuple[bool, str]:
    """Run one case: (line correct, message). Fails with AssertionError on a wrong error."""
    cid, reps, element, name, attribute, _line = case
    text = mutate(reps)
    try:
        parse_urdf(text, file="case.urdf", strict=True)
    except URDFError as e:
        err = e
    except Exception as e:  # any other type is a failure of the parser
        raise AssertionError(f"{cid}: raised {type(e).__name__}: {e}") from e
    else:
        raise AssertionError(f"{cid}: parsed without error")
    msg = str(err)
    problems = [
        (err.element != element, f"element {err.element!r} != {element!r}"),
        (element is not None and f"<{element}" not in msg, "element not in message"),
        (err.name != name, f"name {err.name!r} != {name!r}"),
        (bool(name) and f"'{name}'" not in msg, "name not in message"),
        (attribute is not None and attribute not in msg, f"{attribute!r} not in message"),
        ("case.urdf" not in msg, "file not in message"),
    ]
    for bad, what in problems:
        if bad:
            raise AssertionError(f"{cid}: {what}: {msg}")
    return err.line == _line, msg


def run_table() -> float:
    """Check every case; return the fraction with the right line."""
    good = sum(check_case(c)[0] for c in CASES)
    return good / len(CASES)


def test_template_is_valid():
    d = parse_urdf(TEMPLATE)
    assert [j.name for j in d.joints] == ["j1", "j2"]
    assert d.joints[1].mimic is not None


def test_table_size_and_ids_unique():
    assert len(CASES) >= 60
    assert len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_malformed_raises_urdf_error(case):
    check_case(case)


def test_soft_names_are_cases():
    assert SOFT <= {c[0] for c in CASES}


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_without_strict_soft_cases_warn_and_the_rest_raise(case):
    cid, reps = case[0], case[1]
    text = mutate(reps)
    with pytest.raises(URDFError) as strict_err:
        parse_urdf(text, file="case.urdf", strict=True)
    if cid not in SOFT:
        with pytest.raises(URDFError) as ei:
            parse_urdf(text, file="case.urdf")
        assert str(ei.value) == str(strict_err.value)
        return
    with pytest.warns(URDFWarning) as rec:
        d = parse_urdf(text, file="case.urdf")
    # the warning is the strict error's message plus what was done about it
    msgs = [str(w.message) for w in rec]
    assert any(m.startswith(str(strict_err.value) + "; ") for m in msgs), (msgs, strict_err.value)
    assert [str(w) for w in d.warnings] == msgs
    w = next(w.message for w in rec if str(w.message).startswith(str(strict_err.value)))
    assert (w.file, w.line, w.element, w.name) == (
        "case.urdf",
        strict_err.value.line,
        strict_err.value.element,
        strict_err.value.name,
    )
    # the kinematics are the template's: same joints, origins and position limits
    ref = parse_urdf(TEMPLATE)
    assert [(j.name, j.type, j.parent, j.child) for j in d.joints] == [
        (j.name, j.type, j.parent, j.child) for j in ref.joints
    ]
    for a, b in zip(d.joints, ref.joints, strict=True):
        np.testing.assert_array_equal(a.origin, b.origin)
        np.testing.assert_array_equal(a.axis, b.axis)
        assert (a.limits.lower, a.limits.upper) == (b.limits.lower, b.limits.upper)


def test_line_numbers_mostly_right():
    wrong = [c[0] for c in CASES if not check_case(c)[0]]
    ratio = 1 - len(wrong) / len(CASES)
    assert ratio >= 0.95, wrong


_HERE = Path(__file__).resolve().parent
_SRC = _HERE.parents[1] / "src"
_SCRIPT = f"""
import sys
sys.path[:0] = [{str(_SRC)!r}, {str(_HERE)!r}]
{{setup}}
import test_urdf_malformed as t
ratio = t.run_table()
assert ratio >= 0.95, ratio
d = t.parse_urdf('<robot name="r"><link name="a"><inertial><mass value="1.5"/>'
                 '<inertia ixx="0.25" ixy="0" ixz="0" iyy="0.25" iyz="0" izz="0.25"/>'
                 '</inertial></link></robot>')
assert d.links[0].inertial.mass == 1.5, d.links[0].inertial.mass
print("OK", ratio, {{probe}})
"""


def _run(args: list[str], setup: str, probe: str, env: dict[str, str]) -> str:
    code = _SCRIPT.format(setup=setup, probe=probe)
    r = subprocess.run(
        [sys.executable, *args, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "OK" in r.stdout
    return r.stdout


def test_table_under_python_O():
    # -O strips asserts: no check may depend on one. The script's own checks are asserts,
    # so it proves they ran by printing sys.flags.optimize -- we check the result in pytest.
    code_env = dict(os.environ)
    out = _run(["-O"], "", "sys.flags.optimize", code_env)
    assert out.split()[-1] == "1"


def _comma_locale(tmp: Path) -> tuple[str, dict[str, str]] | None:
    """A comma-decimal locale name and the env to use it; compiled with localedef if need be."""
    for name in ("de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "nl_NL.UTF-8", "de_DE"):
        try:
            old = locale.setlocale(locale.LC_NUMERIC)
            locale.setlocale(locale.LC_NUMERIC, name)
            locale.setlocale(locale.LC_NUMERIC, old)
            return name, {}
        except locale.Error:
            continue
    # Not installed: build one into a private LOCPATH (glibc), if the sources exist.
    if Path("/usr/share/i18n/locales/de_DE").exists():
        out = tmp / "loc"
        out.mkdir()
        r = subprocess.run(
            ["localedef", "-i", "de_DE", "-f", "UTF-8", str(out / "de_DE.UTF-8")],
            capture_output=True,
            timeout=60,
        )
        if (out / "de_DE.UTF-8").exists():
            return "de_DE.UTF-8", {"LOCPATH": str(out)}
        del r
    return None


def test_table_under_comma_decimal_locale(tmp_path):
    found = _comma_locale(tmp_path)
    env = dict(os.environ, LC_ALL="de_DE.UTF-8", LC_NUMERIC="de_DE.UTF-8")
    if found is None:
        # without a comma locale the run would be the plain table again: say so, not pass
        pytest.skip("no comma-decimal locale installed, and none can be built here")
    name, extra = found
    env.update(extra, LC_ALL=name, LC_NUMERIC=name)
    setup = (
        "import locale\n"
        f"locale.setlocale(locale.LC_ALL, {name!r})\n"
        "assert locale.localeconv()['decimal_point'] == ','"
    )
    out = _run([], setup, "repr(locale.localeconv()['decimal_point'])", env)
    assert out.split()[-1] == "','"
