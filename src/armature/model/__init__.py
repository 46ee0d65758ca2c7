"""Robot models: descriptions (URDF, DH, SRDF), the compiled Robot, URDF reading and writing."""

from armature.model._compile import JointCode, Segment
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
from armature.model._model_state import JointState, ModelState
from armature.model._robot import MimicJoint, Robot
from armature.model._sensors import Camera, Ray, RayScan, Sensor
from armature.model._srdf import SRDF, GroupState, load_srdf, parse_srdf
from armature.model._transmissions import Transmission, TransmissionActuator, TransmissionJoint
from armature.model._urdf_parse import load_urdf, parse_urdf
from armature.model._urdf_write import write_urdf

__all__ = [
    "DH",
    "SRDF",
    "Box",
    "Calibration",
    "Camera",
    "Capsule",
    "Collision",
    "Cylinder",
    "DHRow",
    "Description",
    "Dynamics",
    "GroupState",
    "Inertial",
    "Joint",
    "JointCode",
    "JointLimits",
    "JointState",
    "Link",
    "Material",
    "Mesh",
    "Mimic",
    "MimicJoint",
    "ModelState",
    "Ray",
    "RayScan",
    "Robot",
    "SafetyController",
    "Segment",
    "Sensor",
    "Sphere",
    "Transmission",
    "TransmissionActuator",
    "TransmissionJoint",
    "Visual",
    "dh_to_description",
    "load_srdf",
    "load_urdf",
    "parse_srdf",
    "parse_urdf",
    "write_urdf",
]
