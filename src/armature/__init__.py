"""armature: robot-agnostic kinematics and motion control in the spirit of RCCL.

Describe a manipulator once (a DH table or a URDF file), then compute forward kinematics and
Jacobians, solve inverse kinematics, plan trajectories and drive robots::

    import armature as am
    robot = am.Robot.from_urdf("panda.urdf", tip="panda_link8")
    T = robot.fk(q); J = robot.jacobian(q)
"""

from __future__ import annotations

import logging
import os

# Intel's SVML would give numba vector sin/cos whose last bits differ from libm's scalar
# ones, so a batch (vectorised) and a single call (scalar) would disagree in the last bit
# by CPU vector width. numba reads this once, when it is first imported: set it before.
os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")
from typing import TYPE_CHECKING, Any

from armature._errors import (
    ArmatureError,
    ArmatureWarning,
    BagError,
    CollisionError,
    ConfigError,
    DHError,
    FrameError,
    GeometryWarning,
    InputError,
    JointLimitError,
    LimitError,
    ModelError,
    SingularityError,
    UnreachableError,
    URDFError,
    URDFWarning,
)

if TYPE_CHECKING:  # loaded on first use (``_LAZY``); named here for type checkers
    from armature import kinematics, model, models, spatial
    from armature.model import DH, Description, DHRow, Robot

logging.getLogger(__name__).addHandler(logging.NullHandler())

__version__ = "0.1.0"

# loaded on first use: ``import armature`` costs ~10 ms (numpy and the model layer 0.15-0.2 s
# more), so a command starts its helper processes (the demo's loop server) at once
_LAZY = {
    "kinematics": ("armature.kinematics", None),
    "model": ("armature.model", None),
    "models": ("armature.models", None),
    "spatial": ("armature.spatial", None),
    "DH": ("armature.model", "DH"),
    "Description": ("armature.model", "Description"),
    "DHRow": ("armature.model", "DHRow"),
    "Robot": ("armature.model", "Robot"),
    "ik": ("armature.ik", None),
    "trajectory": ("armature.trajectory", None),
    "IKResult": ("armature.ik", "IKResult"),
    "IKStatus": ("armature.ik", "IKStatus"),
    "analyze": ("armature.ik", "analyze"),
    "workspace": ("armature.ik", "workspace"),
    "plan_joint": ("armature.trajectory", "plan_joint"),
    # plan_path(robot, waypoints) times a path (TOPP-RA); plan_path(scene, q0, q1) plans one
    # around obstacles: one name, dispatched on the first argument
    "plan_path": ("armature.collision._dispatch", "plan_path"),
    "plan_motion": ("armature.collision", "plan_motion"),
    "plan_to_pose": ("armature.collision", "plan_to_pose"),
    "collision": ("armature.collision", None),
    "Scene": ("armature.collision", "Scene"),
    "Contact": ("armature.collision", "Contact"),
    "PathResult": ("armature.collision", "PathResult"),
    "plan_cartesian": ("armature.trajectory", "plan_cartesian"),
    "plan_arc": ("armature.trajectory", "plan_arc"),
    "Trajectory": ("armature.trajectory", "Trajectory"),
    # the control layer: its loop process starts only with a Controller
    "control": ("armature.control", None),
    "drivers": ("armature.drivers", None),
    "Controller": ("armature.control", "Controller"),
    "Manipulator": ("armature.control", "Manipulator"),
    "Position": ("armature.control", "Position"),
    "Transform": ("armature.control", "Transform"),
    # the errors users catch from the control layer and the maps (defined beside their
    # code, in the one tree of armature._errors; loading one loads its layer)
    "ControlError": ("armature.control", "ControlError"),
    "ControlTimeoutError": ("armature.control", "ControlTimeoutError"),
    "DriverError": ("armature.control", "DriverError"),
    "EStopError": ("armature.control", "EStopError"),
    "TransformError": ("armature.control", "TransformError"),
    "MapFileError": ("armature.reach", "MapFileError"),
    # the web viewer and the reachability maps: optional extras, loaded on first use
    "viz": ("armature.viz", None),
    "reach": ("armature.reach", None),
    # ROS 2 bags (the ros extra): recordings and trajectories, written and read back
    "ros": ("armature.ros", None),
    "reachability": ("armature.reach", "reachability"),
    "ReachabilityMap": ("armature.reach", "ReachabilityMap"),
    "ClusterError": ("armature.reach", "ClusterError"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        mod = importlib.import_module(module)
        value = mod if attr is None else getattr(mod, attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'armature' has no attribute {name!r}")


__all__ = [
    "ClusterError",
    "ControlError",
    "ControlTimeoutError",
    "DriverError",
    "EStopError",
    "GeometryWarning",
    "MapFileError",
    "TransformError",
    "ReachabilityMap",
    "reach",
    "reachability",
    "viz",
    "Controller",
    "Manipulator",
    "Position",
    "Transform",
    "control",
    "drivers",
    "DH",
    "ArmatureError",
    "ArmatureWarning",
    "BagError",
    "ros",
    "IKResult",
    "IKStatus",
    "Trajectory",
    "analyze",
    "ik",
    "plan_arc",
    "plan_cartesian",
    "plan_joint",
    "plan_path",
    "plan_motion",
    "plan_to_pose",
    "collision",
    "Scene",
    "Contact",
    "PathResult",
    "CollisionError",
    "trajectory",
    "workspace",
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
    "URDFWarning",
    "UnreachableError",
    "__version__",
    "kinematics",
    "model",
    "models",
    "spatial",
]
