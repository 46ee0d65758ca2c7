"""DH tables: validation names the row and column; conventions; description layout."""

from __future__ import annotations

import math

import numpy as np
import pytest

import armature as am
from armature.model._dh import DH, DHRow

GOOD = [{"a": 0.1, "alpha": math.pi / 2, "d": 0.2, "theta": 0.0}, {"a": 0.3}]

BAD = [
    ([{"a": "x"}], 0, "a"),
    ([{"a": 0.1}, {"alpha": None}], 1, "alpha"),
    ([{"d": float("nan")}], 0, "d"),
    ([{"theta": float("inf")}], 0, "theta"),
    ([{"a": 1}, {"a": 2}, {"type": "spherical"}], 2, "type"),
    ([{"qlim": (1.0, -1.0)}], 0, "qlim"),
    ([{"qlim": (1.0,)}], 0, "qlim"),
    ([{"qlim": ("a", 1)}], 0, "qlim"),
    ([{"type": "prismatic"}], 0, "qlim"),
    ([{"velocity": -1.0}], 0, "velocity"),
    ([{"velocity": 0.0}], 0, "velocity"),
    ([{"effort": "much"}], 0, "effort"),
    ([{"bogus": 1.0}], 0, "bogus"),
    ([{"a": True}], 0, "a"),
    ([{"name": ""}], 0, "name"),
    ([{"name": "j"}, {"name": "j"}], 1, "name"),
    ([(0.1, 0.2, 0.3)], 0, None),
    (["row"], 0, None),
    ([{"acceleration": float("nan")}], 0, "acceleration"),
    ([{"jerk": -5}], 0, "jerk"),
]


@pytest.mark.parametrize(("rows", "row", "column"), BAD)
@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_bad_entry_named_by_row_and_column(rows, row, column, convention):
    with pytest.raises(am.DHError) as e:
        DH.build(rows, convention)
    assert e.value.row == row
    assert e.value.column == column
    assert f"row {row}" in str(e.value)
    if column:
        assert column in str(e.value)


def test_table_level_errors():
    with pytest.raises(am.DHError, match="convention"):
        DH.build(GOOD, "craig")
    with pytest.raises(am.DHError, match="at least one row"):
        DH.standard([])
    with pytest.raises(am.DHError, match="base"):
        DH.standard(GOOD, base=np.eye(3))
    with pytest.raises(am.DHError, match="named"):
        DH.standard(GOOD, named={"home": [0.0]})


def test_rows_as_rowobjects_mappings_and_tuples_agree():
    a = am.Robot.from_dh(DH.standard([DHRow(a=0.1, alpha=0.2, d=0.3, theta=0.4), DHRow(a=0.5)]))
    b = am.Robot.from_dh(
        DH.standard([{"a": 0.1, "alpha": 0.2, "d": 0.3, "theta": 0.4}, {"a": 0.5}])
    )
    c = am.Robot.from_dh(DH.standard([(0.1, 0.2, 0.3, 0.4), (0.5, 0, 0, 0)]))
    q = np.array([0.3, -0.2])
    np.testing.assert_array_equal(a.fk(q), b.fk(q))
    np.testing.assert_array_equal(a.fk(q), c.fk(q))


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_offsets_prismatic_base_tool(convention):
    rows = [
        DHRow(a=0.2, alpha=0.3, d=0.1, theta=0.5, qlim=(-1, 1)),
        DHRow(type="prismatic", a=0.1, alpha=-0.4, d=0.2, theta=0.25, qlim=(0, 1)),
        DHRow(a=0.05, alpha=1.0, d=-0.1, theta=-0.3),
    ]
    base = np.eye(4)
    base[:3, 3] = [1, 2, 3]
    tool = np.eye(4)
    tool[2, 3] = 0.1
    table = DH.build(rows, convention, base=base, tool=tool)
    robot = am.Robot.from_dh(table)
    assert robot.joint_types == ("revolute", "prismatic", "continuous")
    np.testing.assert_array_equal(robot.lower[:2], [-1, 0])
    assert np.isinf(robot.lower[2])
    for q in robot.random_q(100, seed=0):
        np.testing.assert_allclose(robot.fk(q), table.fk_reference(q), atol=1e-14)


def test_modified_link_frames_are_dh_frames():
    table = am.models.puma560_dh("craig")
    robot = am.Robot.from_dh(table)
    q = robot.random_q(seed=1)
    poses = robot.fk_all(q)
    partial = DH.modified(table.rows[:3])
    np.testing.assert_allclose(poses["link3"], partial.fk_reference(q[:3]), atol=1e-14)


def test_standard_link_frames_are_dh_frames():
    table = am.models.puma560_dh("corke")
    robot = am.Robot.from_dh(table)
    q = robot.random_q(seed=1)
    poses = robot.fk_all(q)
    partial = DH.standard(table.rows[:4])
    np.testing.assert_allclose(poses["link4"], partial.fk_reference(q[:4]), atol=1e-14)
