"""Real URDF / SRDF files from PyPI's example-robot-data 6.0.0 that the parser used to refuse.

Each loads (with the warnings that name its defects), its FK matches Pinocchio's to a bound
derived from the chain (tests._shared.fk_tol), and ``strict=True`` refuses it. Files and
licences: tests/robots/SOURCES.md ("example-robot-data"). TIAGo and TALOS, whose files are
CC BY-NC-ND, are tested from the installed package only: test_example_robot_data_sweep.py.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import armature as am
from armature._errors import URDFError, URDFWarning
from tests._shared import ROBOTS, fk_tol

ERD = Path(__file__).resolve().parents[1] / "robots" / "example_robot_data"
ROMEO = ERD / "romeo_laas_small.urdf"


def _line_of(path: Path, pattern: str, after: str) -> int:
    """1-based line of the first ``pattern`` after the first ``after`` in the file."""
    lines = path.read_text().splitlines()
    start = next(i for i, ln in enumerate(lines) if after in ln)
    return 1 + next(i for i in range(start, len(lines)) if re.search(pattern, lines[i]))


def test_non_psd_inertia_loads_with_a_warning_naming_the_link():
    """Romeo's ``body`` inertia has eigenvalue −0.0213: urdfdom and Pinocchio load it, and so
    do we, with a warning. (TIAGo's antenna, the case first seen, is in the opt-in sweep:
    its file is CC BY-NC-ND and cannot ship here.)"""
    with pytest.warns(URDFWarning) as rec:
        robot = am.Robot.from_urdf(ROMEO)
    ws = [w.message for w in rec if "positive semi-definite" in str(w.message)]
    body = next(w for w in ws if w.name == "body")
    assert body.file == str(ROMEO) and body.element == "link"
    assert body.line == _line_of(ROMEO, "<inertia ", 'link name="body"')
    assert body.attribute == "inertial/inertia"
    assert "-0.0213" in str(body) and "kept as written" in str(body)
    # the warning points at the caller's line, not into armature
    assert rec[0].filename == __file__
    # kept on the description too, and the inertia is the file's
    assert any(str(w) == str(body) for w in robot.description.warnings)
    lk = next(lk for lk in robot.description.links if lk.name == "body")
    assert lk.inertial is not None and lk.inertial.mass == 5.11337
    assert np.linalg.eigvalsh(lk.inertial.inertia)[0] < 0


#: A generated robot whose one defect is TIAGo's: a 1 µg link with a non-PSD inertia.
NON_PSD = """<robot name="antenna">
  <link name="base"/>
  <link name="antenna">
    <inertial>
      <mass value="1e-06"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="-3.5e-08"/>
    </inertial>
  </link>
  <joint name="j" type="fixed"><parent link="base"/><child link="antenna"/></joint>
</robot>
"""


def test_non_psd_inertia_strict_refuses_it(tmp_path):
    path = tmp_path / "antenna.urdf"
    path.write_text(NON_PSD)
    with pytest.warns(URDFWarning, match="not positive semi-definite"):
        am.Robot.from_urdf(path)
    with pytest.raises(URDFError, match="not positive semi-definite") as ei:
        am.Robot.from_urdf(path, strict=True)
    assert (ei.value.name, ei.value.file, ei.value.line) == ("antenna", str(path), 6)


def _pin_q(model, robot: am.Robot, q: np.ndarray) -> np.ndarray:
    qp = pin.neutral(model)
    for i, name in enumerate(robot.joint_names):
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:  # continuous: (cos, sin)
            qp[j.idx_q : j.idx_q + 2] = [np.cos(q[i]), np.sin(q[i])]
        else:
            qp[j.idx_q] = q[i]
    return qp


@pytest.mark.parametrize("name", ["romeo_laas_small.urdf"])
def test_fk_of_every_link_matches_pinocchio(name):
    path = ERD / name
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        robot = am.Robot.from_urdf(path)
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    data = model.createData()
    tol = fk_tol(robot)
    rng = np.random.default_rng(5)
    worst, compared = 0.0, 0
    for _ in range(20):
        q = robot.random_q(seed=rng)
        pin.framesForwardKinematics(model, data, _pin_q(model, robot, q))
        poses = robot.fk_all(q)
        for f in model.frames:
            if f.type == pin.FrameType.BODY and f.name in poses:
                T_pin = data.oMf[model.getFrameId(f.name, pin.FrameType.BODY)].homogeneous
                worst = max(worst, float(np.abs(poses[f.name] - T_pin).max()))
                compared += 1
    assert compared >= 20 * (len(robot.links) - 1)
    assert worst < tol, (worst, tol)


@pytest.mark.parametrize(
    ("name", "link", "reason"),
    [
        ("romeo_laas_small.urdf", None, "missing required attribute 'filename'; the texture"),
    ],
)
def test_visual_defects_warn_and_strict_raises(name, link, reason):
    path = ERD / name
    with pytest.warns(URDFWarning, match=re.escape(reason)) as rec:
        am.Robot.from_urdf(path)
    hits = [w.message for w in rec if reason in str(w.message)]
    assert all(h.file == str(path) and h.line for h in hits)
    if link is not None:
        assert any(h.name == link and h.element == "link" for h in hits)
    with pytest.raises(URDFError, match=re.escape(reason.partition(";")[0])):
        am.Robot.from_urdf(path, strict=True)


def test_file_without_links_is_refused_as_urdfdom_and_pinocchio_do():
    # ur3.urdf of the package: a xacro macro file expanded without a call, no <link> at all
    path = ERD / "ur3_no_links.urdf"
    with pytest.raises(URDFError, match="robot has no links"):
        am.Robot.from_urdf(path)
    with pytest.raises(ValueError):
        pin.buildModelFromUrdf(str(path))


PANDA_DEFAULT = [0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398]


def test_panda_srdf_default_is_a_named_position():
    robot = am.Robot.from_urdf(
        ROBOTS / "franka_panda.urdf", tip="panda_link8", srdf=ERD / "panda.srdf"
    )
    assert set(robot.named_positions) == {"default"}
    np.testing.assert_array_equal(robot.named_positions["default"], PANDA_DEFAULT)
    # with the finger on the chain, the state's finger value is taken too
    finger = am.Robot.from_urdf(
        ROBOTS / "franka_panda.urdf", tip="panda_leftfinger", srdf=ERD / "panda.srdf"
    )
    assert finger.joint_names[-1] == "panda_finger_joint1"
    np.testing.assert_array_equal(finger.named_positions["default"], [*PANDA_DEFAULT, 0.001])
