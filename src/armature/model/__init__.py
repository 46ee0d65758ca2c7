"""Robot models: descriptions (URDF, DH), the compiled Robot, URDF reading and writing."""

from armature.model._description import (
    Box,
    Calibration,
    Capsule,
    Collision,
    Cylinder,
    Description,
    Dynamics,
    Inertial,
    Joint,
    JointLimits,
    Link,
    Material,
    Mesh,
    Mimic,
    SafetyController,
    Sphere,
    Visual,
)
from armature.model._dh import DH, DHRow, dh_to_description
from armature.model._robot import MimicJoint, Robot

__all__ = [
    "DH",
    "Box",
    "Calibration",
    "Capsule",
    "Collision",
    "Cylinder",
    "DHRow",
    "Description",
    "Dynamics",
    "Inertial",
    "Joint",
    "JointLimits",
    "Link",
    "Material",
    "Mesh",
    "Mimic",
    "MimicJoint",
    "Robot",
    "SafetyController",
    "Sphere",
    "Visual",
    "dh_to_description",
]
