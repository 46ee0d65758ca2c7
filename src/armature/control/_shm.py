"""Shared-memory layout between the user's process and the loop's process.

``state``: float64, shape (1 + MAX_ARMS, ROW). Row 0 is the loop's header, row 1 + i is
arm i. A sequence counter (odd while the loop writes) lets readers take a consistent copy.
``vars``: float64, shape (MAX_VARS, 17): a sequence counter and the 16 entries of a
variable transform (written by ``Transform.set`` in the user's process).
"""

from __future__ import annotations

__all__ = [
    "ARM_BUSY",
    "ARM_DOF",
    "ARM_ERROR",
    "ARM_ESTOP",
    "ARM_LATCHED",
    "ARM_Q",
    "ARM_QCMD",
    "ARM_QD",
    "ARM_STATE",
    "HDR_ALIVE",
    "HDR_CYCLE",
    "HDR_SEQ",
    "HDR_TIME",
    "MAX_ARMS",
    "MAX_DOF",
    "MAX_VARS",
    "ROW",
]

MAX_ARMS = 16
MAX_DOF = 16
MAX_VARS = 256
ROW = 6 + 3 * MAX_DOF

HDR_SEQ = 0  # sequence counter of the whole block
HDR_CYCLE = 1  # cycles run
HDR_TIME = 2  # controller time [s]
HDR_ALIVE = 3  # the loop's heartbeat: its monotonic clock at its last cycle or wake-up [s]

ARM_BUSY = 0  # 1 while the arm has work queued, running or braking
ARM_ERROR = 1  # 1 while an error waits for wait()
ARM_ESTOP = 2  # 1 while the emergency stop is active
ARM_DOF = 3
ARM_STATE = 4  # the arm's ArmState
ARM_LATCHED = 5  # 1 while a driver fault is latched (until reset)
ARM_Q = 6  # measured q
ARM_QD = 6 + MAX_DOF  # measured qd
ARM_QCMD = 6 + 2 * MAX_DOF  # commanded q
