"""What crosses the process boundary: typed commands in, typed replies and events out.

The user's process sends ``(request id, command)``; the loop looks the command's type up
in its handler table. Replies carry the request id; an arm's fault is pushed as a
:class:`FaultEvent` as it happens (the ``on_error`` callback). Every record is frozen:
once sent, nothing changes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from armature.control._limits import Limits
    from armature.control._records import Payload
    from armature.control._segments import Segment
    from armature.drivers import Driver
    from armature.model import Robot

__all__ = [
    "Attach",
    "Close",
    "Command",
    "EStop",
    "FaultEvent",
    "GetLog",
    "GetTiming",
    "Halt",
    "Jog",
    "Ping",
    "Push",
    "PushSync",
    "Reply",
    "Reset",
    "Servo",
    "SetSpeed",
    "SetLimits",
    "SetPayload",
    "SetScene",
    "SetTool",
    "Sleep",
    "Wait",
]

FloatArray = NDArray[np.float64]


class Command:
    """Base of every command (one handler each in the loop)."""

    __slots__ = ()


@dataclass(frozen=True, slots=True)
class Attach(Command):
    """Add an arm to the loop (opened off the cycle under the real clock)."""

    rid: int
    name: str
    robot: Robot
    driver: Driver
    base: FloatArray
    tool: FloatArray
    q0: FloatArray
    limits: Limits
    stop_group: str | None
    log_seconds: float
    following_error: FloatArray
    scene: Any = None  # an armature.collision.Scene, or None
    clearance: float = 0.0


@dataclass(frozen=True, slots=True)
class Push(Command):
    """Queue one segment of one arm (``replace``: preempt what runs)."""

    rid: int
    segment: Segment
    replace: bool = False


@dataclass(frozen=True, slots=True)
class PushSync(Command):
    """The motions of a ``sync`` block: queued together or not at all."""

    segments: tuple[tuple[int, Segment], ...]


@dataclass(frozen=True, slots=True)
class Servo(Command):
    """A streamed target (joints ``q``, or a world ``pose`` of the tool), from the next cycle."""

    rid: int
    q: FloatArray | None
    pose: FloatArray | None
    timeout: float


@dataclass(frozen=True, slots=True)
class Jog(Command):
    """A held joint velocity ``qd`` or tool ``twist`` (in ``frame``); both None: stop jogging."""

    rid: int
    qd: FloatArray | None
    twist: FloatArray | None
    frame: str


@dataclass(frozen=True, slots=True)
class SetSpeed(Command):
    """Speed override factors in (0, 1] of arms, from the next cycle."""

    factors: tuple[tuple[int, float], ...]


@dataclass(frozen=True, slots=True)
class Halt(Command):
    rids: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class EStop(Command):
    rids: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class Reset(Command):
    rids: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class SetLimits(Command):
    rid: int
    limits: Limits


@dataclass(frozen=True, slots=True)
class SetTool(Command):
    """An arm's tool transform E (T6 -> tool), from its next segment."""

    rid: int
    tool: FloatArray


@dataclass(frozen=True, slots=True)
class SetPayload(Command):
    """An arm's payload, handed to its driver at once (answered when the driver took it)."""

    rid: int
    payload: Payload


@dataclass(frozen=True, slots=True)
class SetScene(Command):
    """An arm's collision scene (or None) and clearance, from the next cycle."""

    rid: int
    scene: Any
    clearance: float


@dataclass(frozen=True, slots=True)
class Wait(Command):
    """Answer when every arm is done (``timeout`` in controller time [s], or None)."""

    rids: tuple[int, ...]
    timeout: float | None


@dataclass(frozen=True, slots=True)
class Sleep(Command):
    seconds: float


@dataclass(frozen=True, slots=True)
class GetLog(Command):
    rid: int


@dataclass(frozen=True, slots=True)
class GetTiming(Command):
    reset: bool = False


@dataclass(frozen=True, slots=True)
class Close(Command):
    """Brake every arm to rest, hold and close each driver, then end the loop."""


@dataclass(frozen=True, slots=True)
class Ping(Command):
    pass


@dataclass(frozen=True, slots=True)
class Reply:
    """The answer to request ``req``: a payload, or an error (``ok`` False)."""

    req: int
    ok: bool
    payload: Any


@dataclass(frozen=True, slots=True)
class FaultEvent:
    """Arm ``rid`` faulted (pushed at once, for its ``on_error`` callback)."""

    rid: int
    error: Any
