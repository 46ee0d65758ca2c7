"""Errors of the control layer, in the project's tree.

::

ArmatureError
├── InputError
│   └── TransformError      a transform function raised or returned a non-pose
└── ControlError            a motion failed or the controller refuses a command
    ├── EStopError          the emergency stop is active (reset first)
    ├── DriverError         a driver raised, hung or measured the impossible (latched)
    └── ControlTimeoutError the loop did not answer in time
"""

from __future__ import annotations

from armature._errors import ArmatureError, InputError

__all__ = ["ControlError", "ControlTimeoutError", "DriverError", "EStopError", "TransformError"]


class ControlError(ArmatureError):
    """A motion failed, or the controller refuses a command.

    Attributes:
        robot: Name of the manipulator, when the error is about one.
        reason: What happened.
    """

    def __init__(self, reason: str, *, robot: str | None = None) -> None:
        self.reason = reason
        self.robot = robot
        super().__init__(reason if robot is None else f"{robot}: {reason}")


class EStopError(ControlError):
    """The emergency stop is active: nothing moves until ``reset()``."""


class DriverError(ControlError):
    """A driver fault: its call raised or hung, or it measured the impossible.

    A non-finite reading, a jump larger than the velocity limit allows in one cycle, or a
    following error above its bound. The arm (and its stop group) stopped under control
    and its driver was told to hold; the fault latches until ``arm.reset()``, as a
    protective stop does on an industrial arm. The driver's own exception, when there is
    one, is the ``__cause__``.
    """


class ControlTimeoutError(ControlError):
    """The control loop (or a driver in it) did not answer within the timeout."""


class TransformError(InputError):
    """A functional transform raised, or returned something that is not a pose.

    Attributes:
        transform: The transform's name.
    """

    def __init__(self, transform: str, reason: str) -> None:
        self.transform = transform
        super().__init__(f"transform {transform!r}", reason)
