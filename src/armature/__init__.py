"""armature: robot-agnostic kinematics and motion control in the spirit of RCCL.

Describe a manipulator once (a DH table or a URDF file), then compute forward kinematics and
Jacobians, solve inverse kinematics, plan trajectories and drive robots::

    import armature as am
    robot = am.Robot.from_urdf("panda.urdf", tip="panda_link8")
    T = robot.fk(q); J = robot.jacobian(q)
"""

from __future__ import annotations

import logging

from armature import kinematics, model, models, spatial
from armature._errors import (
    ArmatureError,
    ConfigError,
    DHError,
    FrameError,
    InputError,
    JointLimitError,
    LimitError,
    ModelError,
    SingularityError,
    UnreachableError,
    URDFError,
)
from armature.model import DH, Description, DHRow, Robot

logging.getLogger(__name__).addHandler(logging.NullHandler())

__version__ = "0.1.0"

# The Robot's methods are the kinematics functions themselves (no extra Python frame on
# the hot path): robot.fk(q) is armature.kinematics.fk(robot, q).
Robot.fk = kinematics.fk  # type: ignore[attr-defined]
Robot.fk_all = kinematics.fk_all  # type: ignore[attr-defined]
Robot.jacobian = kinematics.jacobian  # type: ignore[attr-defined]
Robot.jacobian_tool = kinematics.jacobian_tool  # type: ignore[attr-defined]
Robot.jacobian_and_pose = kinematics.jacobian_and_pose  # type: ignore[attr-defined]
Robot.manipulability = kinematics.manipulability  # type: ignore[attr-defined]
Robot.condition_number = kinematics.condition_number  # type: ignore[attr-defined]
Robot.is_singular = kinematics.is_singular  # type: ignore[attr-defined]

__all__ = [
    "DH",
    "ArmatureError",
    "ConfigError",
    "DHError",
    "DHRow",
    "Description",
    "FrameError",
    "InputError",
    "JointLimitError",
    "LimitError",
    "ModelError",
    "Robot",
    "SingularityError",
    "URDFError",
    "UnreachableError",
    "__version__",
    "kinematics",
    "model",
    "models",
    "spatial",
]
