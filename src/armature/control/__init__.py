"""Motion control in the spirit of RCCL: position equations, move/movej/stop/wait, many robots.

* :class:`Controller` — one fixed-rate loop (its own process) for every attached robot;
* :class:`Manipulator` — an attached robot: ``movej``, ``move``, ``stop``, ``wait``,
  ``halt``, ``log``; ``servo``, ``jog``, ``play``, ``set_tool``, ``set_payload``;
* :class:`Transform`, :class:`Position` — named transforms and position equations;
* :func:`until_force`, :func:`until_torque`, :func:`until_distance`,
  :func:`until_predicate` — guards of ``move(..., until=...)``;
* :class:`Log`, :class:`Timing`, :class:`Limits`, :class:`Payload` — what it reports,
  respects and carries.
"""

from __future__ import annotations

from armature.control._controller import Controller
from armature.control._errors import (
    ControlError,
    ControlTimeoutError,
    DriverError,
    EStopError,
    TransformError,
)
from armature.control._limits import Limits
from armature.control._manipulator import Manipulator
from armature.control._records import Log, Payload, Timing
from armature.control._segments import (
    Condition,
    Measured,
    until_distance,
    until_force,
    until_predicate,
    until_torque,
)
from armature.control._state import ArmState
from armature.control._transform import Position, Transform

__all__ = [
    "ArmState",
    "Condition",
    "ControlError",
    "ControlTimeoutError",
    "Controller",
    "DriverError",
    "EStopError",
    "Limits",
    "Log",
    "Manipulator",
    "Measured",
    "Payload",
    "Position",
    "Timing",
    "Transform",
    "TransformError",
    "until_distance",
    "until_force",
    "until_predicate",
    "until_torque",
]
