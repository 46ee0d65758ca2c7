"""Unbounded and unspecified rate limits in URDF, written and read (issue 18).

``to_urdf()`` wrote an infinite limit as ``1.7976931348623157e+308``, a number other readers
take for a real limit; and a ``velocity="0"`` (the bundled PUMA 560, as upstream) read as 0
by the planner and as "not given" by the controller. One reading now: a URDF's 0 effort or
velocity is "not given" (as ROS tools read it), and the writer says "not given" so.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

import armature as am
from armature.model._description import JointLimits
from armature.model._urdf_parse import parse_urdf
from armature.model._urdf_write import write_urdf
from tests._shared import ROBOTS


def _chain(limit: str) -> str:
    return (
        '<robot name="r"><link name="a"/><link name="b"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        f'<axis xyz="0 0 1"/>{limit}</joint></robot>'
    )


def test_dh_model_without_rate_limits_writes_no_stand_in_number():
    robot = am.Robot.from_dh(am.DH.standard([[0, 0.3, 0, 0], [0, 0.2, 0, 0]]))
    assert np.all(np.isinf(robot.velocity_limits))
    text = robot.to_urdf()
    assert "e+308" not in text
    limits = [ln.strip() for ln in text.splitlines() if "<limit" in ln]
    assert limits and all('effort="0" velocity="0"' in ln for ln in limits)
    assert not any("acceleration" in ln or "jerk" in ln for ln in limits)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # reading armature's own file says nothing
        back = am.Robot.from_urdf_string(text, tip=robot.tip_link)
    for k in ("velocity_limits", "acceleration_limits", "jerk_limits"):
        assert np.all(np.isinf(getattr(back, k))), k
    assert back.to_urdf() == text  # a fixed point


def test_finite_limits_round_trip_exactly_and_unbounded_ones_stay_unbounded():
    lim = JointLimits(-1.0, 2.0, effort=math.inf, velocity=1.5, acceleration=math.inf, jerk=7.0)
    desc = parse_urdf(_chain('<limit effort="1" velocity="1"/>'))
    j = desc.joints[0]
    d = dataclasses.replace(desc, joints=(dataclasses.replace(j, limits=lim),), version="1.2")
    text = write_urdf(d)
    assert 'effort="0" velocity="1.5"' in text and 'jerk="7.0"' in text
    assert "acceleration" not in text
    assert parse_urdf(text).joints[0].limits == lim


@pytest.mark.parametrize(
    ("limit", "warns"),
    [('<limit lower="-1" upper="1" effort="10" velocity="0"/>', True),
     ('<limit lower="-1" upper="1" effort="0" velocity="0"/>', False),
     ('<limit lower="-1" upper="1" effort="10" velocity="2"/>', False)],
)  # fmt: skip
def test_velocity_zero_reads_as_unspecified(limit, warns):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = am.Robot.from_urdf_string(_chain(limit))
    got = [w for w in caught if issubclass(w.category, am.URDFWarning)]
    assert len(got) == int(warns), [str(w.message) for w in got]
    if warns:
        msg = str(got[0].message)
        assert "'j'" in msg and "velocity" in msg and "unspecified" in msg
    v = float(robot.velocity_limits[0])
    assert v == (2.0 if 'velocity="2"' in limit else math.inf)
    # legitimate files: strict mode does not refuse them
    am.Robot.from_urdf_string(_chain(limit), strict=True)


def test_puma560_urdf_one_warning_per_joint_and_no_limits():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = am.Robot.from_urdf(ROBOTS / "puma560.urdf")
    zero = [str(w.message) for w in caught if "velocity limit 0" in str(w.message)]
    assert len(zero) == robot.dof
    assert all(f"'{n}'" in m for n, m in zip(robot.joint_names, zero, strict=True))
    assert np.all(np.isinf(robot.velocity_limits))
    assert "e+308" not in robot.to_urdf()
