"""Opt-in sweep of every URDF in PyPI's example-robot-data (131 MB, so not a test dependency).

Runs when the package is installed (``pip install example-robot-data``), or with
``ARMATURE_EXAMPLE_ROBOT_DATA`` set to its ``robots`` folder (e.g. an unzipped wheel's
``.../cmeel.prefix/share/example-robot-data/robots``); skipped otherwise. Every URDF must
load (warnings allowed) except the one without links, and FK of every link must match
Pinocchio's to ``tests._shared.fk_tol``. (6.0.0: 68 of 69 load; the worst FK gap was 1.5% of
the bound.)

The defects of TIAGo and TALOS are tested here and only here: their files carry a
CC BY-NC-ND 3.0 header, so no copy ships with armature (BSD-3-Clause).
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
from tests._shared import example_robot_data_dir, fk_tol
from tests.model.test_example_robot_data import _line_of, _pin_q

ROOT = example_robot_data_dir()
FILES = sorted(ROOT.rglob("*.urdf")) if ROOT else []
# Not a robot: a xacro macro file expanded without a call (urdfdom and Pinocchio refuse it)
NO_LINKS = {"ur_description/urdf/ur3.urdf"}

pytestmark = pytest.mark.skipif(
    not FILES, reason="example-robot-data not installed (nor ARMATURE_EXAMPLE_ROBOT_DATA set)"
)


def _pinocchio(path: Path):
    try:
        return pin.buildModelFromUrdf(str(path), mimic=True), True
    except ValueError:  # Pinocchio's mimic support refuses some trees (Romeo)
        return pin.buildModelFromUrdf(str(path)), False


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_loads_and_fk_matches_pinocchio(path):
    rel = str(path.relative_to(ROOT))
    if rel in NO_LINKS:
        with pytest.raises(URDFError, match="no links"):
            am.Robot.from_urdf(path)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        robot = am.Robot.from_urdf(path)
    model, with_mimic = _pinocchio(path)
    data = model.createData()
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(5):
        q = robot.random_q(seed=rng)
        qp = _pin_q(model, robot, q)
        if not with_mimic:  # followers set by hand, as Pinocchio then sees free joints
            for m in robot.mimic_joints:
                qp[model.joints[model.getJointId(m.name)].idx_q] = (
                    m.multiplier * q[m.source] + m.offset
                )
        pin.framesForwardKinematics(model, data, qp)
        poses = robot.fk_all(q)
        for f in model.frames:
            if f.type == pin.FrameType.BODY and f.name in poses:
                T = data.oMf[model.getFrameId(f.name, pin.FrameType.BODY)].homogeneous
                worst = max(worst, float(np.abs(poses[f.name] - T).max()))
    assert worst < fk_tol(robot), (worst, fk_tol(robot))


def _package_file(rel: str) -> Path:
    assert ROOT is not None
    path = ROOT / rel
    assert path.is_file(), f"{rel} is not in this example-robot-data"
    return path


def test_tiago_loads_with_the_antenna_inertia_warning():
    tiago = _package_file("tiago_description/robots/tiago.urdf")
    with pytest.warns(URDFWarning) as rec:
        robot = am.Robot.from_urdf(tiago)
    ws = [w.message for w in rec if "positive semi-definite" in str(w.message)]
    antenna = next(w for w in ws if w.name == "base_antenna_left_link")
    assert antenna.file == str(tiago) and antenna.element == "link"
    assert antenna.line == _line_of(tiago, "<inertia ", 'link name="base_antenna_left_link"')
    assert "-3.53" in str(antenna) and "kept as written" in str(antenna)
    lk = next(lk for lk in robot.description.links if lk.name == "base_antenna_left_link")
    assert lk.inertial is not None and lk.inertial.mass == 1e-6
    with pytest.raises(URDFError, match="not positive semi-definite"):
        am.Robot.from_urdf(tiago, strict=True)


def test_tiago_transmissions_typed():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        d = am.Robot.from_urdf(_package_file("tiago_description/robots/tiago.urdf")).description
    assert len(d.transmissions) == 47
    t = next(t for t in d.transmissions if t.name == "wheel_right_trans")
    assert (t.type, t.legacy) == ("transmission_interface/SimpleTransmission", False)
    assert [(a.name, a.mechanical_reduction) for a in t.actuators] == [("wheel_right_motor", 1.0)]
    assert [(j.name, j.hardware_interfaces) for j in t.joints] == [
        ("wheel_right_joint", ("hardware_interface/VelocityJointInterface",))
    ]
    joints = {j.name for j in d.joints}
    assert all(tj.name in joints for tr in d.transmissions for tj in tr.joints)


def test_talos_undefined_material_warns_and_strict_raises():
    path = _package_file("talos_data/robots/talos_reduced_corrected.urdf")
    with pytest.warns(URDFWarning, match=re.escape("undefined material")) as rec:
        am.Robot.from_urdf(path)
    hits = [w.message for w in rec if "undefined material" in str(w.message)]
    assert any(h.name == "wrist_right_ft_tool_link" and h.element == "link" for h in hits)
    with pytest.raises(URDFError, match="undefined material"):
        am.Robot.from_urdf(path, strict=True)


def test_talos_srdf_joint_the_urdf_lacks_is_an_error_with_file_and_line():
    # TALOS's SRDF names Pinocchio's free-flyer 'root_joint', which no URDF has
    srdf = _package_file("talos_data/srdf/talos.srdf")
    with pytest.raises(URDFError) as ei:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", URDFWarning)
            am.Robot.from_urdf(
                _package_file("talos_data/robots/talos_reduced_corrected.urdf"), srdf=srdf
            )
    e = ei.value
    assert (e.file, e.element, e.name) == (str(srdf), "group_state", "half_sitting")
    assert e.line == _line_of(srdf, 'name="root_joint"', 'group_state name="half_sitting"')
