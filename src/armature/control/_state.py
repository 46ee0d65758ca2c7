"""The states of an arm in the loop, and what each allows."""

from __future__ import annotations

import enum

__all__ = ["ArmState"]


class ArmState(enum.IntEnum):
    """One arm's state (the loop's :class:`~armature.control._arm.Arm` alone writes it).

    * ``IDLE`` — at rest (or riding a moving goal), ready for the next motion;
    * ``MOVING`` — a queued motion or a ``stop(d)`` runs;
    * ``STOPPING`` — braking at the full limits (halt, guard, a segment's fault), then
      ``IDLE``;
    * ``FAULTED`` — a driver or measurement fault: braking, then holding; new motions
      are refused until ``reset()``;
    * ``ESTOPPED`` — emergency stop: braking, then holding, until ``reset()``.
    """

    IDLE = 0
    MOVING = 1
    STOPPING = 2
    FAULTED = 3
    ESTOPPED = 4
