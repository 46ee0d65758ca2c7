"""Robot configuration files: model, tool, base, named positions, limit overrides, errors."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import armature as am
from tests._shared import ROBOTS

PANDA = """
[robot]
urdf = "franka_panda.urdf"
tip = "panda_link8"

[tool]
xyz = [0.0, 0.0, 0.1034]
rpy = [0.0, 0.0, -0.7853981633974483]

[base]
xyz = [0.0, 0.0, 0.5]

[named]
ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]

[limits."*"]
acceleration = 10.0
jerk = 5000.0

[limits.panda_joint1]
velocity = 1.5
lower = -2.0
"""


@pytest.fixture
def folder(tmp_path):
    shutil.copy(ROBOTS / "franka_panda.urdf", tmp_path)
    return tmp_path


def test_urdf_config(folder):
    (folder / "panda.toml").write_text(PANDA)
    robot = am.Robot.from_config(folder / "panda.toml")
    plain = am.Robot.from_urdf(folder / "franka_panda.urdf", tip="panda_link8")
    q = plain.random_q(seed=1)
    T = robot.fk(q)
    expected = plain.fk(q) @ robot.tool
    expected[2, 3] += 0.5
    np.testing.assert_allclose(T, expected, atol=1e-14)
    assert robot.tool[2, 3] == pytest.approx(0.1034)
    assert robot.velocity_limits[0] == 1.5
    assert robot.velocity_limits[1] == plain.velocity_limits[1]
    assert robot.lower[0] == -2.0
    np.testing.assert_array_equal(robot.acceleration_limits, 10.0)
    np.testing.assert_array_equal(robot.jerk_limits, 5000.0)
    assert "ready" in robot.named_positions


def test_dh_config(tmp_path):
    text = """
[robot]
dh = "standard"
name = "arm"
rows = [{a = 0.5}, {a = 0.4, qlim = [-1.0, 1.0]}]
[named]
home = [0.1, 0.2]
"""
    (tmp_path / "arm.toml").write_text(text)
    robot = am.Robot.from_config(tmp_path / "arm.toml")
    assert robot.name == "arm" and robot.dof == 2
    np.testing.assert_allclose(robot.fk(np.zeros(2))[:3, 3], [0.9, 0, 0], atol=1e-15)


U = "[robot]\nurdf = 'franka_panda.urdf'\n"
UT = U + "tip = 'panda_link8'\n"
BAD = [
    ("[robot]\nurdf = 3", "robot.urdf"),
    (U + "colour = 'red'", "robot"),
    (U + "dh = 'standard'", "robot"),
    ("[robots]\nurdf = 'x'", None),
    ("[tool]\nxyz = [0, 0]", "robot"),
    (UT + "[tool]\nxyz = [0, 0]", "tool.xyz"),
    (UT + "[tool]\nabc = [0, 0, 0]", "tool"),
    (UT + "[named]\nhome = [0, 0]", "named.home"),
    (UT + "[limits.nope]\nvelocity = 1", "limits.nope"),
    (U + "[limits.panda_joint1]\nspeed = 1", "limits.panda_joint1.speed"),
    (U + "[limits.panda_joint1]\nvelocity = -1", "limits.panda_joint1.velocity"),
    (U + "[limits.panda_joint1]\nvelocity = 'fast'", "limits.panda_joint1.velocity"),
    (U + "[limits.panda_joint1]\nlower = 3.0", "limits.panda_joint1"),
    (U + "tip = 'nolink'", "robot"),
    ("[robot]\ndh = 'standard'", "robot.rows"),
    ("this is not toml", None),
]  # fmt: skip


@pytest.mark.parametrize(("text", "key"), BAD)
def test_bad_config_names_file_and_key(folder, text, key):
    path = folder / "bad.toml"
    path.write_text(text)
    with pytest.raises(am.ConfigError) as e:
        am.Robot.from_config(path)
    assert e.value.key == key
    assert "bad.toml" in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(am.ConfigError, match="cannot read"):
        am.Robot.from_config(tmp_path / "none.toml")


def test_bad_dh_rows_raise_dh_error(tmp_path):
    (tmp_path / "x.toml").write_text("[robot]\ndh = 'standard'\nrows = [{a = 'x'}]")
    with pytest.raises(am.DHError, match="row 0"):
        am.Robot.from_config(tmp_path / "x.toml")
